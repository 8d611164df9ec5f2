"""Raw chair measurements (load cell, plumb lines, oscillation periods) → parameters with standard
uncertainties (seed 000 §3.3)."""
