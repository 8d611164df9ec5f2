"""wheeliekit: trajectory optimisation and robustness analysis of wheelchairs on two wheels."""

__version__ = "0.2.0"
