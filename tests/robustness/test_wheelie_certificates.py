"""Certificates of the wheelie over the §5.3 users (mass, stature, shoulder–axle offset)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wheeliekit.control.wheelie import paper_gains, wheelie_lqr
from wheeliekit.models import compose
from wheeliekit.models.wheelie import phase2
from wheeliekit.params import preset
from wheeliekit.robustness.lyapunov import box_points
from wheeliekit.robustness.wheelie_certificates import (WHEELIE_BOX, certify_wheelie_box, largest_wheelie_box,
                                                        wheelie_nonlinear_region, wheelie_region)

BASE = preset()


def phase2_run(params, K, phi0, torque_max=None, t_end=8.0):
    """The nonlinear phase 2 (eqs 34/38) under τ = sat(−K·(φ, φ̇, θ̇)); stops at touchdown or a fall."""
    body = compose(params)
    f, p = phase2(), body.to_vector()

    def rhs(t, x):
        tau = -float(np.dot(K, x[[0, 1, 3]]))
        if torque_max is not None:
            tau = float(np.clip(tau, -torque_max, torque_max))
        return np.array(f(x, tau, p, [0.0, 0.0])).ravel()

    def down(t, x):
        return body.phi0 - x[0]
    down.terminal = True

    def fall(t, x):
        return x[0] + 0.6
    fall.terminal = True
    sol = solve_ivp(rhs, (0.0, t_end), [phi0, 0.0, 0.0, 0.0], events=[down, fall], rtol=1e-8, atol=1e-10)
    return sol, body


@pytest.fixture(scope="module")
def paper_certificate():
    return certify_wheelie_box(paper_gains())


def test_paper_gains_certified_over_the_users_of_section_5_3(paper_certificate):
    cert = paper_certificate
    print(f"paper K over {cert.box}: α = {cert.alpha:.3f} 1/s, slowest grid mode {cert.worst_grid_eigenvalue:.3f}")
    assert cert.certified and cert.verify() and cert.alpha > 0.5
    assert cert.alpha <= -cert.worst_grid_eigenvalue + 1e-9


def test_certified_user_box_swept_by_simulation_has_no_unstable_point(paper_certificate):
    names = list(WHEELIE_BOX)
    for values in box_points(WHEELIE_BOX, 3)[1]:
        params = BASE.replace(**dict(zip(names, values)))
        sol, _ = phase2_run(params, paper_gains().K, 0.02)
        assert sol.status == 0 and abs(sol.y[0, -1]) < 1e-3, values


def test_largest_user_box_is_certified():
    s, cert = largest_wheelie_box(wheelie_lqr(compose(BASE)), {"user.mass": 10.0}, scale_max=6.0, tol=0.1)
    print(f"LQR baseline: certified for user mass 75 ± {10 * s:.0f} kg")
    assert s >= 1.5 and cert.verify()


@pytest.mark.parametrize("torque_max", [40.0, 100.0])
@pytest.mark.parametrize("region", [wheelie_region, wheelie_nonlinear_region])
def test_wheelie_region_under_the_torque_bound_recovers_without_touchdown(torque_max, region):
    cert = region(paper_gains(), torque_max)
    assert cert.certified and cert.verify()
    print(f"{region.__name__}, |τ| ≤ {torque_max:g} N·m: certified φ(0) = {cert.reach:.3f} rad "
          f"(φ0 = {compose(BASE).phi0:.3f})")
    for sign in (1.0, -1.0):
        sol, body = phase2_run(BASE, paper_gains().K, sign * cert.reach * 0.999, torque_max)
        assert sol.status == 0 and abs(sol.y[0, -1]) < 1e-3  # no touchdown, no fall, back to balance


def test_wheelie_region_over_the_user_box_is_verified():
    cert = wheelie_region(paper_gains(), 100.0, WHEELIE_BOX)
    assert cert.certified and cert.verify()
    assert cert.reach < min(compose(BASE.replace(**{"user.offset": -0.05})).phi0, wheelie_region(paper_gains(), 100.0).reach)
