"""The discrete sliding mode (control.discrete_sliding_mode): the thesis's surfaces, Gao's reaching
law on the ZOH reduced model, and what it buys against the sampled continuous law at 50 Hz."""

import numpy as np
import pytest

from wheeliekit.control.balance_designs import design_balance, linear_plant, plant_params
from wheeliekit.control.discrete_sliding_mode import DEFAULT_TS, discrete_reduced
from wheeliekit.control.modes import MODES
from wheeliekit.robustness.balance_limits import BalanceCriterion, batch_inputs
from wheeliekit.sim.batch import simulate_batch
from wheeliekit.sweeps.tasks import NOISE_SCALE


@pytest.mark.parametrize("plant", ["thesis-linear", "derived", "derived-fit"])
@pytest.mark.parametrize("mode", list(MODES))
def test_surface_is_the_thesis_one_and_the_band_loop_is_stable(plant, mode):
    dsmc = design_balance("dsmc", mode, plant)
    smc = design_balance("smc", mode, plant)
    assert dsmc.Ts == DEFAULT_TS
    print(f"{plant}/{mode}: surface {np.round(dsmc.S, 4)} vs the continuous one {np.round(smc.S, 4)}")
    assert np.allclose(dsmc.S, smc.S, rtol=1e-12)  # the same LQ surface (eqs 5.65–5.79)
    assert max(abs(p) for p in dsmc.meta["band_poles"]) < 1.0
    assert dsmc.meta["band_rate"] == pytest.approx(0.5)
    assert dsmc.phi > dsmc.meta["quasi_sliding_band"]  # wider than Gao's chattering band


def _reduced_discrete(dsmc, plant):
    """Φ, Γ, E of the reduced model the law predicts with, rebuilt here from the plant."""
    from wheeliekit.control.sliding_mode import reduced_model
    A, B = linear_plant(plant)
    A3, B3 = reduced_model(A, B)
    keep = [[0, 2, 3].index(i) for i in dsmc.reduced]
    Ar, Br = A3[np.ix_(keep, keep)], B3[keep, :]
    n, k = len(dsmc.reduced), len(dsmc.integrated)
    if k:
        C = np.array([[1.0 if s == i else 0.0 for s in dsmc.reduced] for i in dsmc.integrated])
        Ar = np.block([[Ar, np.zeros((n, k))], [-C, np.zeros((k, k))]])
        Br = np.vstack([Br, np.zeros((k, 1))])
    return discrete_reduced(Ar, Br, n, dsmc.Ts)


@pytest.mark.parametrize("mode", list(MODES))
def test_the_reaching_law_holds_on_the_reduced_discrete_model(mode):
    """s[k+1] = λs − η·sgn(s) outside the boundary layer and μ·s inside (to rounding)."""
    dsmc = design_balance("dsmc", mode, "derived")
    Phi, Gam, E = _reduced_discrete(dsmc, "derived")
    lam, eta, mu = dsmc.meta["lambda"], dsmc.meta["eta"], dsmc.meta["band_rate"]
    rng = np.random.default_rng(1)
    checked = {"outside": 0, "inside": 0}
    for _ in range(40):
        xa = rng.normal(size=Phi.shape[0]) * rng.choice([0.01, 1.0])
        r = rng.normal(size=len(dsmc.integrated))
        s = float(dsmc.S @ xa)
        Va = float(dsmc.K_lin @ xa) - dsmc.c_sw * np.clip(s / dsmc.phi, -1, 1) + float(dsmc.K_ref @ r if r.size else 0)
        s_next = float(dsmc.S @ (Phi @ xa + Gam.ravel() * Va + dsmc.Ts * (E @ r if r.size else 0)))
        if abs(s) > dsmc.phi:
            expected, where = lam * s - eta * np.sign(s), "outside"
        else:
            expected, where = mu * s, "inside"
        checked[where] += 1
        assert s_next == pytest.approx(expected, abs=1e-9 * max(1.0, abs(s)))
    assert min(checked.values()) > 0, checked


@pytest.mark.parametrize("mode", list(MODES))
def test_dsmc_in_the_batch_matches_the_single_run_simulator(mode):
    from wheeliekit.sim.balance import BalanceOptions, simulate_balance
    from wheeliekit.sim.balance_scenarios import BalanceScenario
    params = plant_params("derived")
    law = design_balance("dsmc", mode, "derived")
    case = {"theta3_0": 0.08}
    res = simulate_batch(law, *batch_inputs(params, mode, [case]), 6.0)  # whole blocks of 100 periods
    # one period more, sampled at Ts: the single run's last row is the state at 6.0 s
    run = simulate_balance(params, law, BalanceScenario("case", 6.02, x0=(0.0, 0.0, 0.0, 0.08)),
                           BalanceOptions(sample_dt=0.02))
    assert not run.reason.startswith("fall") and not res.fell[0]
    single = np.array([run.frame[k].iloc[-1] for k in ("v", "omega", "dtheta3", "theta3")])
    diff = np.max(np.abs(single - res.final[:, 0]))
    print(f"{mode}: batch − single run at 6 s: {diff:.2e} (tolerance 1e-4, as tests/sim/test_batch.py)")
    assert run.frame["t"].iloc[-1] == pytest.approx(6.0)
    assert diff < 1e-4
    assert res.max_abs_theta3[0] == pytest.approx(run.max_abs_theta3, abs=1e-3)


@pytest.mark.parametrize("mode", list(MODES))
def test_the_batch_law_is_the_python_law(mode):
    """The CasADi expression of sim.batch equals output() and integrator_rate() (saturating or not)."""
    import casadi as ca
    from wheeliekit.sim.batch import _law
    law = design_balance("dsmc", mode, "derived")
    x, z, r = ca.SX.sym("x", 4), ca.SX.sym("z", law.n_integrators), ca.SX.sym("r", len(law.mode.outputs))
    f = ca.Function("law", [x, z, r], list(_law(law, x, z, r)))
    rng = np.random.default_rng(0)
    for scale in (0.001, 0.05, 1.0):
        for _ in range(10):
            xs, zs, rs = rng.normal(size=4) * scale, rng.normal(size=law.n_integrators) * scale, rng.normal(size=r.numel()) * scale
            u, u_raw = law.output(xs, rs, zs)
            u_b, u_raw_b, zdot_b = (np.asarray(v).ravel() for v in f(xs, zs, rs))
            assert np.allclose(u_b, u, atol=1e-10) and np.allclose(u_raw_b, u_raw, atol=1e-10)
            assert np.allclose(zdot_b, law.integrator_rate(xs, rs, zs, u, u_raw), atol=1e-9)


def test_dsmc_holds_under_sensor_noise_where_the_sampled_sliding_mode_fails():
    """Table 6.4 condition 2 (10° initial tilt) at the nominal chair, Ts = 20 ms, the noise tables'
    sensor noise: the sampled continuous law fails in every mode, the discrete one holds."""
    params = plant_params("derived-fit")
    crit = BalanceCriterion()
    for mode in MODES:
        cases = [{"theta3_0": np.deg2rad(10.0)}]
        verdict = {}
        for name in ("smc", "dsmc"):
            law = design_balance(name, mode, "derived-fit", 0.02)
            res = simulate_batch(law, *batch_inputs(params, mode, cases), 10.0, None, list(NOISE_SCALE), 0)
            stable, why = crit.judge(res)
            verdict[name] = (bool(stable[0]), str(why[0]))
        print(mode, verdict)
        assert verdict["dsmc"][0], verdict
        assert not verdict["smc"][0], verdict
