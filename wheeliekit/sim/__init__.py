"""Simulation: one accurate trajectory, the hybrid wheelie, scenarios.

The names below load their module on first use (PEP 562), so that importing one simulator (the
batch engine, the firmware chain) does not import the others and SciPy's integrators."""

from importlib import import_module

_HOME = {"HybridOptions": "hybrid", "HybridResult": "hybrid", "simulate_wheelie": "hybrid",
         "Scenario": "scenario", "Step": "scenario", "rise_scenario": "scenario", "seed000_scenario": "scenario",
         "Trajectory": "trajectory", "simulate_phase2": "trajectory"}

__all__ = sorted(_HOME)


def __getattr__(name: str):
    """The public name ``name`` from its module (imported now)."""
    if name not in _HOME:
        raise AttributeError(f"module 'wheeliekit.sim' has no attribute {name!r}")
    return getattr(import_module(f"wheeliekit.sim.{_HOME[name]}"), name)


def __dir__():
    return __all__
