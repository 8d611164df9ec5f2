"""Parameter uncertainty: standard uncertainties read from TOML, carried to outcomes by first-order
propagation (closed forms by central differences, the lift-off by its NLP's sensitivity) and checked
by sampling."""

from wheeliekit.uncertainty.spec import Uncertainty, load_uncertainty, uncertainty_from_tables

__all__ = ["Uncertainty", "load_uncertainty", "uncertainty_from_tables"]
