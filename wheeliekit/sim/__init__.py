"""Simulation: one accurate trajectory (batches of many parameter points come later)."""

from wheeliekit.sim.trajectory import Trajectory, simulate_phase2

__all__ = ["Trajectory", "simulate_phase2"]
