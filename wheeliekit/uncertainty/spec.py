"""Standard uncertainties of parameters: read from a TOML table, validated against a parameter set.

A file (or a measured params file, which carries the same tables) lists one standard deviation per
dotted parameter name, in that parameter's unit, or as a percentage of its value::

    [uncertainty]
    "user.offset" = 0.01           # m
    "chair.frame_inertia" = "10%"  # of the value in the parameter set
    [correlation]
    "user.offset, chair.frame_inertia" = 0.0

Parameters not listed are exact; listed ones are independent unless a correlation is given. The
covariance is Σ = D·C·D (D the standard deviations, C the correlation matrix, checked positive
semi-definite).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wheeliekit.errors import ConfigError, ParameterError
from wheeliekit.params.dotted import numeric_value as nominal_value

TABLE, CORRELATION = "uncertainty", "correlation"


@dataclass(frozen=True)
class Uncertainty:
    """Uncertain parameters: ``names`` (dotted), their ``nominal`` values and standard deviations
    ``sigma`` (each in its parameter's unit) and the correlation matrix ``correlation`` [-]."""

    names: tuple[str, ...]
    nominal: np.ndarray
    sigma: np.ndarray
    correlation: np.ndarray = field(repr=False)

    @property
    def covariance(self) -> np.ndarray:
        """Σ = D·C·D (units: products of the parameters' units)."""
        return self.correlation * np.outer(self.sigma, self.sigma)

    def at(self, params) -> "Uncertainty":
        """The same standard deviations and correlations about the values of the parameter set
        ``params`` (e.g. one row of a fitting table, another offset)."""
        return Uncertainty(self.names, np.array([nominal_value(params, n) for n in self.names]), self.sigma,
                           self.correlation)

    def __len__(self) -> int:
        return len(self.names)

    def to_dict(self) -> dict:
        """name → {value, sigma} and the correlations that are not zero."""
        out = {"parameters": {n: {"value": float(v), "sigma": float(s)}
                              for n, v, s in zip(self.names, self.nominal, self.sigma)}}
        pairs = {f"{a}, {b}": float(self.correlation[i, j]) for i, a in enumerate(self.names)
                 for j, b in enumerate(self.names) if i < j and self.correlation[i, j] != 0.0}
        if pairs:
            out["correlation"] = pairs
        return out


def uncertainty_from_tables(params, data: dict, source: str) -> Uncertainty | None:
    """An Uncertainty from the ``[uncertainty]`` (and ``[correlation]``) tables of parsed TOML
    ``data`` for the parameter set ``params``; None when there is no ``[uncertainty]`` table.
    ``source`` names the file in error messages."""
    table = data.get(TABLE)
    if table is None:
        if data.get(CORRELATION) is not None:
            raise ConfigError(f"{source}: [{CORRELATION}] without [{TABLE}]: correlations need the standard "
                              "deviations they relate")
        return None
    if not isinstance(table, dict) or not table:
        raise ConfigError(f"{source}: [{TABLE}] must be a table of \"name\" = sigma (a number or \"N%\")")
    names, nominal, sigma = [], [], []
    for name, given in table.items():
        try:
            value = nominal_value(params, name)
        except ParameterError as exc:
            raise ConfigError(f"{source}: [{TABLE}] {exc}") from None
        names.append(name)
        nominal.append(value)
        sigma.append(_sigma(name, given, value, source))
    corr = np.eye(len(names))
    for key, rho in (data.get(CORRELATION) or {}).items():
        pair = [part.strip() for part in str(key).split(",")]
        if len(pair) != 2 or not all(p in names for p in pair) or pair[0] == pair[1]:
            raise ConfigError(f"{source}: [{CORRELATION}] key {key!r} must be \"A, B\" with A and B two different "
                              f"names of [{TABLE}]")
        if isinstance(rho, bool) or not isinstance(rho, (int, float)) or not -1.0 <= rho <= 1.0:
            raise ConfigError(f"{source}: [{CORRELATION}] {key} = {rho!r} is not allowed; expected a number in [-1, 1]")
        i, j = names.index(pair[0]), names.index(pair[1])
        corr[i, j] = corr[j, i] = float(rho)
    if np.linalg.eigvalsh(corr).min() < -1e-10:
        raise ConfigError(f"{source}: the correlations of [{CORRELATION}] are not a valid correlation matrix "
                          "(not positive semi-definite)")
    return Uncertainty(tuple(names), np.array(nominal), np.array(sigma), corr)


def _sigma(name: str, given, value: float, source: str) -> float:
    if isinstance(given, str) and given.strip().endswith("%"):
        try:
            share = float(given.strip()[:-1]) / 100.0
        except ValueError:
            share = -1.0
        if not 0.0 <= share < 10.0 or not math.isfinite(share):
            raise ConfigError(f"{source}: {name} = {given!r} is not allowed; expected a percentage such as \"10%\"")
        return abs(value) * share
    if isinstance(given, bool) or not isinstance(given, (int, float)) or not math.isfinite(given) or given < 0:
        raise ConfigError(f"{source}: {name} = {given!r} is not allowed; expected a standard deviation ≥ 0 in the "
                          "parameter's unit, or a percentage such as \"10%\"")
    return float(given)


def merged(base: Uncertainty | None, added: Uncertainty | None) -> Uncertainty | None:
    """``added`` over ``base``: every name of either, each σ and nominal value from ``added`` where it
    names the parameter (its own correlations with it), else from ``base``; the correlations within
    each table kept, none between a name only ``base`` gives and one ``added`` gives."""
    if base is None or added is None:
        return added if base is None else base
    kept = [i for i, n in enumerate(base.names) if n not in added.names]
    names = tuple(base.names[i] for i in kept) + tuple(added.names)
    nominal = np.r_[base.nominal[kept], added.nominal]
    sigma = np.r_[base.sigma[kept], added.sigma]
    corr = np.eye(len(names))
    k = len(kept)
    corr[:k, :k] = base.correlation[np.ix_(kept, kept)]
    corr[k:, k:] = added.correlation
    return Uncertainty(names, nominal, sigma, corr)


def load_uncertainty(path: str | Path, params) -> Uncertainty:
    """The Uncertainty of the TOML file at ``path`` (its ``[uncertainty]`` and ``[correlation]`` tables) for the
    parameter set ``params``; a file without ``[uncertainty]`` is an error."""
    from wheeliekit.params.toml_io import read_toml

    found = uncertainty_from_tables(params, read_toml(path), str(path))
    if found is None:
        raise ConfigError(f"{path}: no [{TABLE}] table (\"name\" = sigma, e.g. \"user.offset\" = 0.01)")
    return found
