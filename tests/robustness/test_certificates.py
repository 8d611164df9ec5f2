import numpy as np
import pytest

from wheeliekit.control.balance_designs import design_balance, plant_params
from wheeliekit.robustness.balance_limits import BalanceCriterion, batch_inputs
from wheeliekit.robustness.certificates import certify_box, closed_loop
from wheeliekit.sim.batch import simulate_batch

BASE = plant_params("derived")
BOX = {"m4": (60.0, 120.0), "l4": (0.3, 0.45), "l3": (0.15, 0.25)}


@pytest.fixture(scope="module")
def lqr_certificate():
    return certify_box(design_balance("lqr", "joystick"), BASE, BOX, points=4, iterations=8)


def test_certificate_is_verified_independently_in_numpy(lqr_certificate):
    cert = lqr_certificate
    assert cert.certified and cert.alpha > 0.5
    assert np.linalg.eigvalsh(cert.P).min() > 0
    for A in cert.systems:
        assert np.linalg.eigvalsh(A.T @ cert.P + cert.P @ A + 2 * cert.alpha * cert.P).max() <= 0
    assert cert.verify()
    # the decay rate cannot exceed the slowest closed-loop mode it certifies
    assert cert.alpha <= -cert.worst_grid_eigenvalue + 1e-9
    print(f"LQR Joystick certified over {cert.box}: α = {cert.alpha:.3f} 1/s; "
          f"{100 * cert.grid_in_vertex_hull:.0f} % of grid systems inside the vertices' hull")


def test_certified_box_swept_by_simulation_has_no_unstable_point(lqr_certificate):
    controller = design_balance("lqr", "joystick")
    names = list(BOX)
    grid = np.array(np.meshgrid(*[np.linspace(*BOX[n], 6) for n in names])).reshape(len(names), -1).T
    cases = [{**dict(zip(names, row)), "theta3_0": 0.02} for row in grid]
    res = simulate_batch(controller, *batch_inputs(BASE, "joystick", cases), 10.0)
    stable, reason = BalanceCriterion().judge(res)
    assert stable.all(), [(cases[k], reason[k]) for k in np.flatnonzero(~stable)][:3]
    # the linear closed loop at every sampled point decays at least at the certified rate
    for row in grid[::7]:
        A = closed_loop(controller, BASE.model_copy(update=dict(zip(names, map(float, row)))))
        assert np.linalg.eigvals(A).real.max() <= -lqr_certificate.alpha + 1e-9


def test_no_certificate_and_the_destabilising_point_when_the_grid_has_one():
    cert = certify_box(design_balance("pi", "joystick"), BASE, BOX, points=4, iterations=4)
    assert not cert.certified and cert.destabilising_point is not None
    A = closed_loop(design_balance("pi", "joystick"), BASE.model_copy(update=cert.destabilising_point))
    assert np.linalg.eigvals(A).real.max() > 0


def test_certified_table_intervals_swept_by_simulation_have_no_unstable_point():
    """The certified column of Table 6.4: every value of [nominal, certified] is stable in simulation."""
    from wheeliekit.robustness.certificates import certified_parameter_limit
    base = plant_params("derived-fit")
    for name in ("lqr", "scheduled"):
        controller = design_balance(name, "joystick", "derived-fit")
        for param, end in (("m4", 2500.0), ("l3", 3.0)):
            limit = certified_parameter_limit(controller, base, param, end)
            values = np.linspace(getattr(base, param), limit, 8)
            cases = [{param: float(v), "theta3_0": 0.02} for v in values]
            # (the batch simulator gives a scheduled law each point's own gains)
            stable, _ = BalanceCriterion().judge(simulate_batch(controller, *batch_inputs(base, "joystick", cases), 10.0))
            print(f"{name}: {param} certified up to {limit:.3f}; simulated stable on all 8 points: {stable.all()}")
            assert stable.all(), values[~stable]
