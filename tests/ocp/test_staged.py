"""StagedNLP: an NLP assembled from repeated blocks gives the same f, g, ∇f, ∂g/∂w and ∇²L as the
same NLP handed to CasADi whole, and the native kernels the same iterates as the symbolic ones."""

import casadi as ca
import numpy as np
import pytest

from wheeliekit.models import PARAM_NAMES, compose
from wheeliekit.models.wheelie import phase2
from wheeliekit.ocp.liftoff import LiftoffOptions, LiftoffProblem
from wheeliekit.ocp.staged import StagedNLP
from wheeliekit.ocp.transcription import transcribe


def _problem(method: str, N: int = 12):
    """A lift-off-like NLP: defects, φ off the nodes, φ̈ at every sample, ∫τ², a final-time row."""
    p, tf = ca.SX.sym("p", len(PARAM_NAMES)), ca.SX.sym("tf")
    f_model = phase2()

    def f(x, u):
        return f_model(x, u, p, ca.DM.zeros(2))

    col = transcribe(method, f, 4, 1, N, tf)
    w = ca.vertcat(col.variables(), tf)
    nodes = {id(x) for x in col.X}
    blocks = [col.defects, [x[0] for x, _, _ in col.samples() if id(x) not in nodes],
              [f(x, u)[1] for x, u, _ in col.samples()], [tf * col.X[-1][0] ** 2 - col.X[0][2]]]
    cost = col.integral_terms(lambda x, u: u[0] ** 2, tf)
    return w, p, blocks, cost


@pytest.mark.parametrize("method", ["trapezoidal", "hermite-simpson", "radau"])
def test_the_staged_derivatives_are_the_whole_nlps(method):
    w, p, blocks, cost = _problem(method)
    staged = StagedNLP(w, p)
    for block in blocks:
        staged.add_rows(block)
    staged.add_cost(cost)
    nlp, fns = staged.build()
    g, f = ca.vertcat(*[e for b in blocks for e in b]), sum(cost)
    lam_f, lam_g = ca.SX.sym("lf"), ca.SX.sym("lg", g.numel())
    whole = ca.Function("whole", [w, p, lam_f, lam_g],
                        [f, g, ca.gradient(f, w), ca.jacobian(g, w),
                         ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), w)[0])])
    rng = np.random.default_rng(7)
    wv, pv = rng.uniform(0.5, 1.5, w.numel()), rng.uniform(0.5, 1.5, p.numel())
    lf, lg = 0.8, rng.uniform(-1, 1, g.numel())
    want = [np.asarray(ca.DM(v)) for v in whole(wv, pv, lf, lg)]
    f_s, grad_s = fns["grad_f"](wv, pv)
    g_s, jac_s = fns["jac_g"](wv, pv)
    got = [np.asarray(ca.DM(v)) for v in (f_s, g_s, grad_s, jac_s, fns["hess_lag"](wv, pv, lf, lg))]
    for name, a, b in zip(("f", "g", "grad", "jac", "hess"), want, got):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12), name
    oracle = ca.Function("oracle", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])(wv, pv)
    assert np.allclose(float(oracle[0]), want[0].item()) and np.allclose(np.asarray(oracle[1]), want[1])


def test_instances_that_differ_in_a_constant_are_not_one_family():
    x = ca.SX.sym("x", 3)
    staged = StagedNLP(x, ca.SX.sym("p", 0))
    staged.add_rows([2.0 * x[0] ** 2, 2.0 * x[1] ** 2, 3.0 * x[2] ** 2])  # same shape, not the same function
    families = [fam for fam, _ in staged.families()]
    assert sorted(len(fam.index) for fam in families) == [1, 2]
    _, fns = staged.build()
    assert np.allclose(np.asarray(fns["jac_g"]([1.0, 1.0, 1.0], [])[1]), np.diag([4.0, 4.0, 6.0]))


def test_an_expression_of_a_symbol_outside_w_and_p_is_refused():
    x, stray = ca.SX.sym("x", 2), ca.SX.sym("stray")
    staged = StagedNLP(x, ca.SX.sym("p", 0))
    staged.add_rows([x[0] + stray])
    with pytest.raises(ValueError, match="neither in w nor in p"):
        staged.build()


def test_native_kernels_give_the_symbolic_kernels_iterates(monkeypatch, nominal):
    body = compose(nominal)
    monkeypatch.setenv("WHEELIEKIT_NATIVE_OCP", "0")
    symbolic = LiftoffProblem(LiftoffOptions(nodes=20)).solve(body)
    monkeypatch.setenv("WHEELIEKIT_NATIVE_OCP", "1")
    native = LiftoffProblem(LiftoffOptions(nodes=20)).solve(body)
    assert native.success and symbolic.success and native.iterations == symbolic.iterations
    assert native.J == pytest.approx(symbolic.J, rel=1e-12)
    assert np.allclose(native.nlp_solution["x"], symbolic.nlp_solution["x"], rtol=1e-10, atol=1e-12)
