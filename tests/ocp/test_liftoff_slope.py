"""The minimum-effort lift-off on a ramp (1:12, up and down): it ends in the slope's balance, its
energy balance closes, and the exact simulator replays it."""

import numpy as np
import pytest
from scipy.integrate import simpson

from wheeliekit.models import compose
from wheeliekit.models.wheelie import phase2_energy, slope_balance
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.sim import simulate_phase2

RAMP = 0.0831  # rad, a 1:12 ramp


@pytest.fixture(scope="module")
def problem():
    return LiftoffProblem(LiftoffOptions(nodes=100))


@pytest.fixture(scope="module", params=[RAMP, -RAMP], ids=["uphill", "downhill"])
def solved(request, nominal, problem):
    body = compose(nominal.replace(slope=request.param))
    return body, problem.solve(body)


def test_ends_held_still_at_the_slopes_balance(solved):
    body, r = solved
    phi_star, tau_star = slope_balance(body)
    end = r.trajectory.iloc[-1]
    print(f"slope {body.slope:+.4f} rad: J {r.J:.1f} N²·s, φ* {phi_star:+.4f} rad, τ* {tau_star:+.2f} N·m, "
          f"τ(tf) {end['tau']:+.2f} N·m")
    assert r.success and end["phi"] == pytest.approx(phi_star, abs=1e-9)
    assert end["dphi"] == pytest.approx(0, abs=1e-9) and end["dtheta"] == pytest.approx(0, abs=1e-9)
    assert end["tau"] == pytest.approx(tau_star, abs=1e-9)  # the optimum arrives holding the chair


def test_a_ramp_costs_effort_and_downhill_the_most(nominal, problem):
    """Uphill the motor must also hold the chair against the slope (τ* > 0 at the end, the chair
    rolls back otherwise); downhill the upper body starts further ahead of the vertical (φ0 − α is
    larger), so pitching it back over the axle costs the most."""
    efforts = {a: problem.solve(compose(nominal.replace(slope=a))).J for a in (-RAMP, 0.0, RAMP)}
    print(efforts)
    assert efforts[RAMP] > efforts[0.0] and efforts[-RAMP] > efforts[RAMP]


def test_the_work_of_the_motor_is_the_change_of_energy(solved):
    """f_w = 0 in the nominal chair: ∫τ·(θ̇ − φ̇) dt (τ acts on θ and, by reaction, on φ) equals
    E(tf) − E(0), E with the climb along the slope; Simpson's rule on the Hermite–Simpson samples."""
    body, r = solved
    assert body.f_w == 0.0
    f = r.trajectory
    work = simpson(f["tau"] * (f["dtheta"] - f["dphi"]), x=f["t"])
    p = body.to_vector()
    states = f[["phi", "dphi", "theta", "dtheta"]].to_numpy()
    change = float(phase2_energy()(states[-1], p)) - float(phase2_energy()(states[0], p))
    print(f"work {work:.4f} J, energy change {change:.4f} J")
    assert work == pytest.approx(change, rel=2e-3, abs=0.05)


def test_the_exact_simulator_replays_the_optimum_with_light_feedback(solved):
    """τ(t) = τ*(t) + 60 N·m/rad·(φ − φ*(t)) + 10 N·m·s/rad·(φ̇ − φ̇*(t)) in the exact phase-2
    simulator: the chair follows the optimum and ends within 0.02 rad of the slope's balance."""
    body, r = solved
    f = r.trajectory
    t = f["t"].to_numpy()

    def torque(time, x):
        phi, dphi, tau = (np.interp(time, t, f[c]) for c in ("phi", "dphi", "tau"))
        return tau + 60.0 * (x[0] - phi) + 10.0 * (x[1] - dphi)

    run = simulate_phase2(body, [body.phi0, 0, 0, 0], float(t[-1]), torque=torque, samples=201,
                          rtol=1e-7, atol=1e-9)  # far below the 0.02 rad judged
    follow = np.max(np.abs(run.frame["phi"].to_numpy() - np.interp(run.frame["t"], t, f["phi"])))
    print(f"largest |φ − φ*(t)| {follow:.4f} rad, final φ {run.frame['phi'].iloc[-1]:+.4f} rad")
    assert run.status == "ok" and follow < 0.02
    assert run.frame["phi"].iloc[-1] == pytest.approx(slope_balance(body)[0], abs=0.02)


def test_cli_liftoff_on_a_slope_and_its_refusals(capsys, tmp_path):
    import json

    from wheeliekit.cli import main
    assert main(["liftoff", "--slope", str(RAMP), "--nodes", "40", "--json", "--out", str(tmp_path / "ok")]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["params"]["slope"] == RAMP and payload["success"]
    for args in (["--slope", "0.6"], ["--slope", "nan"], ["--slope", "0.05", "--curb-height", "0.1",
                                                          "--curb-distance", "0.3"]):
        code = main(["liftoff", *args, "--out", str(tmp_path / "bad")])
        err = capsys.readouterr().err
        assert code == 2 and len(err.strip().splitlines()) == 1 and not (tmp_path / "bad").exists(), (args, err)
