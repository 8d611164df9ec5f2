"""The discrete sliding mode (control.discrete_sliding_mode): the thesis's surfaces, Gao's reaching
law on the ZOH reduced model, and what it buys against the sampled continuous law at 50 Hz."""

import numpy as np
import pytest

from wheeliekit.control.balance_designs import design_balance, linear_plant, plant_params
from wheeliekit.control.discrete_sliding_mode import DEFAULT_TS, boundary_layer_rate, discrete_reduced
from wheeliekit.control.modes import MODES
from wheeliekit.robustness.balance_limits import BalanceCriterion, batch_inputs
from wheeliekit.sim.batch import simulate_batch
from wheeliekit.sweeps.tasks.balance import NOISE_SCALE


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


BOUNDARY_LAYER_RATES = {"derived-fit": (3090.0, 3400.0), "derived": (779.0, 902.0)}  # 1/s, README


@pytest.mark.parametrize("plant", list(BOUNDARY_LAYER_RATES))
@pytest.mark.parametrize("mode", list(MODES))
def test_the_continuous_boundary_layer_is_far_too_fast_for_the_sample(plant, mode):
    """σ̇/σ of the continuous law near its surface, by its own output on the reduced model, is
    −ρ·|SB|/ε (to 1e-4 relative) inside the README's range (derived-fit 3,090–3,400 1/s, derived 780–900);
    q·Ts is then far above the first-order discrete limit 2, and the sampled loop's spectral
    radius is of the order of q·Ts (within 20 %)."""
    from wheeliekit.control.sliding_mode import reduced_model
    from wheeliekit.robustness.discrete_lyapunov import sampled_closed_loop
    smc = design_balance("smc", mode, plant)
    A, B = linear_plant(plant)
    A3, B3 = reduced_model(A, B)
    keep = [[0, 2, 3].index(i) for i in smc.reduced]
    Ar, Br = A3[np.ix_(keep, keep)], B3[keep, 0]
    x = np.zeros(4)
    x[list(smc.reduced)] = 1e-3 * np.linspace(1.0, 2.0, len(smc.reduced))
    z = np.zeros(smc.n_integrators)
    x *= 1e-9 / abs(smc.sigma(x, z))  # |σ| = 1e-9 ≪ ε = 0.01: σ̇/σ is the linear rate to 1e-7
    sigma = smc.sigma(x, z)
    u = smc.output(x, np.zeros(len(smc.mode.outputs)), z)[1][0]  # ω = 0: both motors share u
    n = len(smc.reduced)
    xr = x[list(smc.reduced)]
    xi_dot = -x[list(smc.integrated)]  # ξ̇ = r − y at r = 0
    sigma_dot = float(smc.S[:n] @ (Ar @ xr + Br * u) + smc.S[n:] @ xi_dot)
    q = boundary_layer_rate(smc)
    low, high = BOUNDARY_LAYER_RATES[plant]
    print(f"{plant}/{mode}: σ̇/σ = {sigma_dot / sigma:.1f} 1/s, ρ|SB|/ε = {q:.1f} 1/s (expected {low:g}–{high:g}), "
          f"q·Ts = {q * DEFAULT_TS:.1f}")
    assert -sigma_dot / sigma == pytest.approx(q, rel=1e-4)
    assert low <= q <= high
    assert q * DEFAULT_TS > 15 > 2  # 62–68 on derived-fit, 16–18 on derived
    sampled = design_balance("smc", mode, plant, DEFAULT_TS)
    radius = np.abs(np.linalg.eigvals(sampled_closed_loop(sampled, plant_params(plant)))).max()
    print(f"   sampled loop |z| = {radius:.1f}")
    assert radius == pytest.approx(q * DEFAULT_TS, rel=0.2)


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
