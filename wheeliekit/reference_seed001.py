"""Numbers printed by seed 001 (dissertation), for comparison only; never an input to a computation except where a plant named 'thesis-linear' is explicitly the printed model.

Source: J. M. Serafin, "Modelagem, análise e controle de um protótipo de cadeira de rodas
auto-equilibrista", master's dissertation, UFSC, 2019.  Line numbers refer to the plain-text
transcription of it the project was built from.

The numbers are data, in ``wheeliekit/data/seed001_printed.json`` (package data); this module
loads them once and exposes each entry under its name (``TF_POLES_EQ_4_66_73``, ``LQR_K_JOYSTICK``…).

Conventions
-----------
* Matrices and vectors are stored as ``{"__array__": nested list}`` (complex ones as pairs under
  ``"__complex_array__"`` with their ``"shape"``) and come back as NumPy arrays.
* Every entry is a dict with at least "value", "unit" and "where".  Optional keys:
  "note" (what the matrix multiplies, oddities), "printed_factor", "columns".
* Decimal commas of the text are written as decimal points.  Printed rounding is
  kept; nothing here was recomputed.
* When "value" is a dict of quantities with different units, "unit" is a dict with
  the same keys.
* Printed "-" (no value) is stored as None.
* Mode names: "Freerun", "Indoor", "Joystick".  Controllers: "PI", "LQR", "MD"
  (MD = modos deslizantes = sliding mode).
* State order of the linear model (eq 4.62): x = [v, omega, theta3_dot, theta3],
  u = [Va1, Va2] (Va1 = right motor, Va2 = left motor, Table 5.1 lines 2057-2058).
"""

import json
from importlib import resources

import numpy as np


def _decode(value):
    if isinstance(value, dict):
        if "__array__" in value:
            return np.array(value["__array__"], dtype=float)
        if "__complex_array__" in value:
            pairs = np.array(value["__complex_array__"], dtype=float).reshape(-1, 2)
            return (pairs[:, 0] + 1j * pairs[:, 1]).reshape(value["shape"])
        return {k: _decode(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_decode(v) for v in value]
    return value


def _load() -> dict:
    text = resources.files("wheeliekit").joinpath("data/seed001_printed.json").read_text(encoding="utf-8")
    return {name: _decode(entry) for name, entry in json.loads(text).items()}


ENTRIES = _load()
globals().update(ENTRIES)
