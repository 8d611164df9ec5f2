"""What a fit's residuals say about the fit: their colour (autocorrelation time), whether they are
white (the Ljung–Box test), and each channel's quantisation step.

A model that fits a log between its samples leaves residuals that are the sensors' noise: white,
unless a channel is quantised coarsely for how slowly it moves (an encoder's count persists while the
wheel creeps). Residuals that are not white and larger than the quantisation say that something
the estimator assumes between samples is wrong — most often how the input was applied (held, when it
was applied continuously or faster than logged: ``--input-hold``), or a force the model lacks.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

WHITENESS_P = 1e-6
"""Below this Ljung–Box p-value a channel's residuals are called coloured (a strict level: a trial of a
few seconds at 100 Hz whose hold is wrong gives p < 1e-13, the right hold p > 0.05)."""
QUANTISATION_DOMINATED = 1.5
"""Residuals whose rms is at most this many times the channel's quantisation rms q/√12 are the
quantisation's: their colour is not tested against the hold."""


def quantum(values: np.ndarray) -> float:
    """The smallest step between a channel's logged values (0 for fewer than two different values)
    [the channel's unit]: an encoder's count, a register's least significant bit."""
    x = values[np.isfinite(values)]
    steps = np.abs(np.diff(x))
    return float(steps[steps > 0].min()) if np.any(steps > 0) else 0.0


def second_difference_scatter(x: np.ndarray) -> float:
    """A signal's noise σ [its unit]: the robust scatter (1.4826 × median absolute deviation) of its
    second differences, whose variance is 6σ² for white noise on a signal smooth at the sampling rate
    (0 for fewer than three samples)."""
    d2 = np.diff(x, 2)
    return 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0) if d2.size else 0.0


def autocorrelation_time(r: np.ndarray, lags: int = 50) -> float:
    """1 + 2·Σρ_k over the lags whose autocorrelation ρ_k is positive (stopping at the first that is
    not) [samples]: how many samples of a channel's residuals carry one sample's worth of information.
    An encoder's quantisation error, which persists while the wheel creeps, makes it > 1."""
    r = r - r.mean()
    denominator = float(r @ r)
    if r.size < 10 or denominator == 0.0:
        return 1.0
    total = 1.0
    for k in range(1, min(lags, r.size // 4)):
        rho = float(r[:-k] @ r[k:]) / denominator
        if rho <= 0.0:
            break
        total += 2.0 * rho
    return total


def ljung_box(r: np.ndarray, lags: int | None = None) -> tuple[float, int, float]:
    """(Q, lags, p): the Ljung–Box statistic Q = n(n+2)·Σ_{k≤L} ρ_k²/(n−k) of the residuals ``r`` (NaN
    where not sampled, dropped), with L = min(20, max(5, n/10)) lags unless given, and its p-value
    under white residuals (χ² with L degrees of freedom). Fewer than 20 samples: (nan, 0, nan)."""
    r = r[np.isfinite(r)]
    n = r.size
    if n < 20:
        return math.nan, 0, math.nan
    lags = lags or min(20, max(5, n // 10))
    r = r - r.mean()
    denominator = float(r @ r)
    if denominator == 0.0:
        return 0.0, lags, 1.0
    k = np.arange(1, lags + 1)
    rho = np.array([float(r[:-j] @ r[j:]) / denominator for j in k])
    q = float(n * (n + 2) * np.sum(rho ** 2 / (n - k)))
    return q, lags, float(stats.chi2.sf(q, lags))


def whiteness(fit, channels, logged: dict) -> dict:
    """Per channel of ``channels``: the Ljung–Box test of its residuals (the ``fit`` frame's
    ``<c>_residual``) {q, lags, p}, its residuals' rms and quantisation step [the channel's unit]
    (from ``logged``, channel → the logged values), and ``coloured``: p < WHITENESS_P and an rms above
    QUANTISATION_DOMINATED times the quantisation's."""
    out = {}
    for c in channels:
        r = fit[f"{c}_residual"].to_numpy(float)
        q, lags, p = ljung_box(r)
        rms = float(np.sqrt(np.nanmean(r ** 2))) if np.isfinite(r).any() else 0.0
        step = quantum(logged[c])
        quantised = rms <= QUANTISATION_DOMINATED * step / math.sqrt(12.0)
        out[c] = {"q": q, "lags": lags, "p": p, "rms": rms, "quantum": step,
                  "coloured": bool(math.isfinite(p) and p < WHITENESS_P and not quantised)}
    return out


def whiteness_warnings(report: dict, hold: str) -> list[str]:
    """One warning naming the channels whose residuals ``report`` (``whiteness``) calls coloured, with
    their p-values, and what to try: the other input hold than ``hold``."""
    coloured = [c for c, row in report.items() if row["coloured"]]
    if not coloured:
        return []
    other = "foh" if hold == "zoh" else "zoh"
    listed = ", ".join(f"{c} (Ljung–Box p = {report[c]['p']:.1e} over {report[c]['lags']} lags)" for c in coloured)
    return [f"the residuals of {listed} are not white: the model does not follow the log between samples. "
            f"If the input was {'applied continuously or faster than logged' if hold == 'zoh' else 'held over each sample period'}, "
            f"identify with --input-hold {other}; otherwise a force or a sensor offset is missing from the model (or the "
            "log holds samples the model does not cover, as on four wheels: --from-liftoff), and the intervals are too "
            "narrow"]
