"""Software in the loop: a generated C controller drives the derived chair, and the Python law it
was generated from runs alongside on the same samples, with its own integrators; the largest
difference of their voltages over the scenario is the check.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from wheeliekit import files
from wheeliekit.control.export_c import CController, c_controller
from wheeliekit.params.balance import BalanceParams
from wheeliekit.sim.balance import BalanceRun
from wheeliekit.sim.balance_scenarios import BalanceScenario
from wheeliekit.sim.native import load
from wheeliekit.sim.sampled import Sample, SampledOptions, run_sampled

REFERENCE_INDEX = {0: "v_ref", 1: "omega_ref"}  # θ3's reference (Freerun) is 0
SIL_COLUMNS = {"t": ("s", "sample time"), "u_c_1": ("V", "right motor, generated C law"),
               "u_c_2": ("V", "left motor, generated C law"), "u_py_1": ("V", "right motor, Python law"),
               "u_py_2": ("V", "left motor, Python law")}
MCU_FLAGS = ("-ffreestanding", "-DWK_REAL=float")  # a bare-metal build, single precision


def references(law, sample: Sample) -> np.ndarray:
    """The references of ``law``'s mode read from ``sample`` (Sample.references), in the order of its integrated
    outputs (units of those outputs; θ3's is 0)."""
    return np.array([sample.references.get(REFERENCE_INDEX.get(i, ""), 0.0) for i in law.mode.outputs])


class PythonLaw:
    """A designed law stepped as the discrete simulator steps it (sim.balance)."""

    def __init__(self, law):
        self.law = law
        self.z = np.zeros(law.n_integrators)

    def __call__(self, sample: Sample) -> np.ndarray:
        r = references(self.law, sample)
        u, u_raw = self.law.output(sample.x, r, self.z)
        self.z = self.z + self.law.Ts * self.law.integrator_rate(sample.x, r, self.z, u, u_raw)
        return u


class CLaw:
    """The generated C controller ``code`` (a CController) loaded with ctypes: init once (a scheduled law at the
    user's mass ``m4`` [kg]), step once per sample."""

    def __init__(self, code: CController, m4: float | None = None):
        lib = load(code.files)
        self._step = getattr(lib, f"{code.prefix}_step")
        size = getattr(lib, f"{code.prefix}_state_size")
        size.restype = ctypes.c_size_t
        self.state = ctypes.create_string_buffer(size())
        init = getattr(lib, f"{code.prefix}_init")
        if code.scheduled:
            init.argtypes = [ctypes.c_void_p, ctypes.c_double]
            init(self.state, float(m4))
        else:
            init.argtypes = [ctypes.c_void_p]
            init(self.state)
        D = ctypes.POINTER(ctypes.c_double)
        self._step.argtypes = [ctypes.c_void_p, D, D, D]
        self.code = code

    def step(self, x, r) -> np.ndarray:
        """One sample of the C law: the voltages (u1, u2) [V] for the state x = (v, ω, θ̇3, θ3) and the
        references r."""
        xs = np.ascontiguousarray(x, float)
        rs = np.ascontiguousarray(r, float)
        u = np.zeros(2)
        D = ctypes.POINTER(ctypes.c_double)
        self._step(self.state, xs.ctypes.data_as(D), rs.ctypes.data_as(D), u.ctypes.data_as(D))
        return u


@dataclass(frozen=True)
class SilResult:
    """The C law's closed loop and, per sample, both voltages [V]."""

    run: BalanceRun = field(repr=False)
    """The closed loop driven by the C law."""
    trace: pd.DataFrame = field(repr=False)
    """Per sample: t [s], u_c_1, u_c_2 (C) and u_py_1, u_py_2 (Python) [V] (SIL_COLUMNS)."""
    max_abs_diff: float
    """Largest |u_C − u_Python| over the samples [V]."""
    code: CController = field(repr=False)
    """The C code that ran."""

    def to_dict(self) -> dict:
        """The largest |u_C − u_Python| [V], the number of samples, the run's verdict, its scenario and
        largest |V| [V]."""
        return {"sil_max_abs_diff": self.max_abs_diff, "samples": len(self.trace),
                "stable": self.run.stable, "reason": self.run.reason, "scenario": self.run.scenario,
                "max_abs_voltage": self.run.max_abs_voltage}


def sil_check(law, params: BalanceParams, scenario: BalanceScenario, code: CController | None = None,
              options: SampledOptions | None = None) -> SilResult:
    """Run the C code of ``law`` (generated unless given) in the loop over ``scenario`` on the
    chair ``params``; a scheduled law is compared at the chair's user mass. ``options``: the sampled loop's
    substep, fall angle and settled bands (SampledOptions). Returns a SilResult."""
    code = code or c_controller(law)
    python_law = law.at(params.m4) if hasattr(law, "at") else law
    c_law = CLaw(code, params.m4 if code.scheduled else None)
    shadow = PythonLaw(python_law)
    rows = []

    def step(sample: Sample) -> np.ndarray:
        u_c = c_law.step(sample.x, references(python_law, sample))
        u_py = shadow(sample)
        rows.append((sample.t, *u_c, *u_py))
        return u_c

    describe = {**python_law.to_dict(), "implementation": f"C ({code.prefix}.c), software in the loop"}
    run = run_sampled(params, scenario, code.Ts, step, describe, options)
    trace = pd.DataFrame(rows, columns=["t", "u_c_1", "u_c_2", "u_py_1", "u_py_2"])
    diff = np.abs(trace[["u_c_1", "u_c_2"]].to_numpy() - trace[["u_py_1", "u_py_2"]].to_numpy())
    return SilResult(run, trace, float(diff.max()) if diff.size else 0.0, code)


def write_c(code: CController, out) -> list[str]:
    """Write the header and the source of ``code`` into the folder ``out`` (made if missing); their paths."""
    from pathlib import Path
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in code.files.items():
        files.write_text(out / name, text)
        paths.append(str(out / name))
    return paths


def build_checks(code: CController) -> dict:
    """Compile ``code`` as a PC build (-std=c99 -Wall -Wextra -Werror -pedantic) and as a freestanding,
    single-precision one; list the symbols either needs from a library (none expected)."""
    from wheeliekit.sim.native import STRICT_FLAGS, compile_check, undefined_symbols
    compile_check(code.files)
    compile_check(code.files, STRICT_FLAGS, MCU_FLAGS)
    return {"flags": " ".join(STRICT_FLAGS), "mcu_flags": " ".join(STRICT_FLAGS + MCU_FLAGS),
            "undefined_symbols": sorted(set(undefined_symbols(code.files) + undefined_symbols(
                code.files, STRICT_FLAGS, MCU_FLAGS)))}
