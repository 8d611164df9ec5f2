import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wheeliekit import reference_seed001 as printed
from wheeliekit.control.balance_designs import FITTED_INERTIAS, thesis_fit_params
from wheeliekit.control.balance_fit import fit_inertias, linear_model
from wheeliekit.models.balance import W_NAMES, energy, mass_matrix, mechanics, to_vector
from wheeliekit.params.balance import prototype_preset


def w_of(**values):
    w = dict.fromkeys(W_NAMES, 0.0)
    w.update(values)
    return [w[n] for n in W_NAMES]


@pytest.mark.parametrize("params", [prototype_preset(), thesis_fit_params()], ids=["geometric", "fit"])
def test_mass_matrix_symmetric_positive_definite_over_operating_range(params):
    p = to_vector(params)
    worst = np.inf
    for th3 in np.linspace(-0.5, 0.5, 7):
        for th4 in np.linspace(-0.3, 0.3, 5):
            for al4 in np.linspace(-0.3, 0.3, 5):
                M = np.asarray(mass_matrix()(th3, p, w_of(theta4=th4, alpha4=al4)))
                assert np.allclose(M, M.T, atol=1e-12)
                worst = min(worst, np.linalg.eigvalsh(M).min())
    print(f"smallest eigenvalue of M over the range: {worst:.4f} kg·m²")
    assert worst > 0


def test_unforced_undamped_model_conserves_energy():
    params = prototype_preset().model_copy(update={"f_R": 0.0})
    p, w = to_vector(params), w_of(theta4=0.05, alpha4=0.02)
    mech, E = mechanics(), energy()
    r, d = params.r, params.d

    def rhs(t, y):  # y = (φ1, φ2, θ3, φ̇1, φ̇2, θ̇3), no motor torque
        M, f = mech(y[:3], y[3:], [0.0, 0.0], p, w)
        return np.concatenate([y[3:], np.linalg.solve(np.asarray(M), np.asarray(f).ravel())])

    y0 = [0, 0, 0.2, 1.0, 0.6, 0.0]
    sol = solve_ivp(rhs, (0, 1.5), y0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    ts = np.linspace(0, sol.t[-1], 200)
    ys = sol.sol(ts)
    x = np.vstack([r * (ys[3] + ys[4]) / 2, r * (ys[3] - ys[4]) / (2 * d), ys[5], ys[2]])
    e = np.array([float(E(x[:, k], p, w)) for k in range(x.shape[1])])
    drift = np.max(np.abs(e - e[0])) / abs(e[0])
    print(f"relative energy drift: {drift:.2e} (tolerance 1e-8); |θ3| reached {np.abs(ys[2]).max():.2f} rad")
    assert np.abs(ys[2]).max() > 0.5 and drift < 1e-8


def test_fitted_inertias_reproduce_eq_4_63():
    A, B = linear_model(thesis_fit_params())
    A_p, B_p = printed.A_EQ_4_63["value"], printed.B_EQ_4_63["value"]
    for (i, j) in [(0, 0), (0, 3), (1, 1), (2, 0), (2, 3)]:
        print(f"A[{i},{j}]: printed {A_p[i, j]}, ours {A[i, j]:.3f}, tolerance 1 %")
        assert A[i, j] == pytest.approx(A_p[i, j], rel=0.01)
    for i in range(3):
        assert B[i, 0] == pytest.approx(np.abs(B_p[i]).mean() * np.sign(B_p[i, 0]), rel=0.01)
    poles = np.sort(np.linalg.eigvals(A).real)
    print("open-loop poles, fit:", poles, "printed:", printed.TF_POLES_EQ_4_66_73["value"])
    assert poles[-1] == pytest.approx(7.814, rel=0.02)  # the unstable pole


def test_stored_fit_is_what_the_fit_computes():
    fit = fit_inertias(prototype_preset(), printed.A_EQ_4_63["value"], printed.B_EQ_4_63["value"])
    for k, v in FITTED_INERTIAS.items():
        assert getattr(fit, k) == pytest.approx(v, rel=1e-3)
    assert fit.max_rel_error < 0.01


def test_geometric_model_is_slower_than_the_thesis_and_still_unstable():
    A, _ = linear_model(prototype_preset())
    poles = np.sort(np.linalg.eigvals(A).real)
    assert 0 < poles[-1] < 7.814  # larger inertias: a slower fall than the thesis's point masses


def test_inductance_model_adds_fast_electrical_poles():
    A4, _ = linear_model(prototype_preset())
    A6, _ = linear_model(prototype_preset(), inductance=True)
    slow = np.sort(np.linalg.eigvals(A6).real)[-4:]
    assert np.sort(np.linalg.eigvals(A4).real) == pytest.approx(slow, rel=0.02, abs=0.02)
    assert np.sort(np.linalg.eigvals(A6).real)[0] < -1000  # R/L ≈ 2158 1/s


def test_symmetric_motors_have_mirrored_inputs():
    _, B = linear_model(prototype_preset())
    assert B[0, 0] == pytest.approx(B[0, 1]) and B[1, 0] == pytest.approx(-B[1, 1])
