"""Every LMI problem of the package is a DPP cvxpy problem, built once per shape and re-solved."""

import numpy as np

from wheeliekit.control import lmi
from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.certificates import certify_box
from wheeliekit.robustness.discrete_lyapunov import certify_box_discrete
from wheeliekit.robustness.invariant_ellipsoid import LoopVertex, invariant_ellipsoid
from wheeliekit.robustness.lyapunov import lyapunov_feasible

BOX = {"m4": (70.0, 90.0)}


def _run_every_family():
    """One call into each LMI family: robust synthesis, common P, discrete common P, ellipsoid."""
    base = plant_params("derived-fit")
    law = design_balance("robust", "indoor", "derived-fit")
    certify_box(design_balance("lqr", "indoor", "derived-fit"), base, BOX, points=3, iterations=2)
    certify_box_discrete(design_balance("lqr", "indoor", "derived-fit", Ts=0.02), base, BOX, points=3,
                         iterations=2)
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    loop = LoopVertex(A, B, np.array([[-1.0, -1.5]]))
    for at_least in (None, 0.1):
        invariant_ellipsoid([loop], 1.0, np.array([1.0, 0.0]), [(np.array([1.0, 0.0]), 2.0)],
                            at_least=at_least)
    return law


def test_every_lmi_problem_is_dpp_and_cached():
    _run_every_family()
    keys = lmi.cached_keys()
    families = {k[0] for k in keys}
    assert families >= {"robust_synthesis", "common_lyapunov", "discrete_lyapunov", "invariant_ellipsoid"}
    for key in keys:
        assert lmi._PROBLEMS[key].problem.is_dcp(dpp=True), key
    # the same shapes again, with other data: solved, nothing rebuilt
    builds = lmi.BUILDS["count"]
    _run_every_family()
    base = plant_params("derived-fit")
    certify_box(design_balance("pi", "indoor", "derived-fit"), base, {"m4": (75.0, 95.0)}, points=3,
                iterations=2)
    assert lmi.BUILDS["count"] == builds
    assert lmi.cached_keys() == keys


def test_resolve_with_new_parameters_gives_the_fresh_answer():
    """A cached problem re-solved with new data gives what a freshly built one gives."""
    rng = np.random.default_rng(3)
    systems = [-2.0 * np.eye(3) + 0.3 * rng.standard_normal((3, 3)) for _ in range(4)]
    builds = lmi.BUILDS["count"]
    P1 = lyapunov_feasible(systems, 0.5)
    others = [A - 0.5 * np.eye(3) for A in systems]
    P2 = lyapunov_feasible(others, 0.8)
    assert P1 is not None and P2 is not None
    assert lmi.BUILDS["count"] - builds <= 1  # at most the first build of this shape
    key = ("common_lyapunov", 3, 4)
    cached = lmi._PROBLEMS.pop(key)
    try:
        assert np.allclose(lyapunov_feasible(others, 0.8), P2, rtol=1e-9, atol=1e-12)
    finally:
        lmi._PROBLEMS[key] = cached


def test_lmi_problem_refuses_a_non_dpp_problem():
    import cvxpy as cp
    import pytest
    P = cp.Variable((2, 2), symmetric=True)
    A = cp.Parameter((2, 2))
    problem = cp.Problem(cp.Minimize(cp.trace(P)), [A.T @ P @ A << 0])  # parameter on both sides
    with pytest.raises(ValueError, match="DPP"):
        lmi.LMIProblem(problem, {"A": A}, {"P": P})


_TWO_PROCESSES = """
import json, sys
import numpy as np
from wheeliekit.control import lmi
from wheeliekit.robustness.lyapunov import lyapunov_feasible
rng = np.random.default_rng(5)
systems = [-2.0 * np.eye(3) + 0.3 * rng.standard_normal((3, 3)) for _ in range(5)]
P = lyapunov_feasible(systems, 0.4)
print(json.dumps({"builds": lmi.BUILDS["count"], "loads": lmi.LOADS["count"], "P": P.tolist()}))
"""


def _in_a_process(cache):
    import json
    import os
    import subprocess
    import sys
    env = {**os.environ, "WHEELIEKIT_CACHE": str(cache)}
    done = subprocess.run([sys.executable, "-c", _TWO_PROCESSES], capture_output=True, text=True, env=env,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_second_process_loads_the_compiled_problem_and_gets_the_same_answer(tmp_path):
    first = _in_a_process(tmp_path)
    assert first["builds"] == 1 and first["loads"] == 0
    stored = list(tmp_path.glob("cvxpy-*/lmi-common_lyapunov-*.pkl"))
    assert len(stored) == 1
    second = _in_a_process(tmp_path)
    assert second["builds"] == 0 and second["loads"] == 1
    assert second["P"] == first["P"]  # bit for bit
    stored[0].write_bytes(b"not a pickle")  # a damaged cache file is rebuilt, not trusted
    third = _in_a_process(tmp_path)
    assert third["builds"] == 1 and third["P"] == first["P"]
