"""Simulation: one accurate trajectory, the hybrid wheelie, scenarios."""

from wheeliekit.sim.hybrid import HybridOptions, HybridResult, simulate_wheelie
from wheeliekit.sim.scenario import Scenario, Step, rise_scenario, seed000_scenario
from wheeliekit.sim.trajectory import Trajectory, simulate_phase2

__all__ = ["HybridOptions", "HybridResult", "Scenario", "Step", "Trajectory", "rise_scenario",
           "seed000_scenario", "simulate_phase2", "simulate_wheelie"]
