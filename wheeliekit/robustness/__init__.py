"""Stability criteria, limit searches and parametric tables."""
