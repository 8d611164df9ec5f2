"""An NLP whose cost and constraints are blocks repeated along the mesh, differentiated once per block.

A collocated problem's constraint rows and cost terms come in families — one defect per interval, one
quadrature term per point — that differ only in which variables they read. Handed to ``nlpsol`` as
one SX graph, CasADi differentiates every instance: the lift-off's exact Hessian has 164,000
instructions and takes 0.3–0.5 s to build (the trunk's two-phase problem 2.4 s), more than its
solve; a serialised copy loads no faster, and its generated C (8 MB) compiles in a minute.

``StagedNLP`` instead finds the families (instances whose expressions are the same function of
their own variables), builds each family's gradient, Jacobian and Lagrangian-Hessian kernel once,
on its few variables, and assembles the NLP's functions as a ``map`` of each kernel over the
family's instances with constant scatter matrices: IPOPT gets the same f, g, ∇f, ∂g/∂w and
∇²L (up to rounding), built in milliseconds. Families are verified numerically at a random point;
an instance that does not match becomes the template of a family of its own, so any expression is
handled correctly and the repeated ones efficiently.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

_CHECK_SEED = 20261220  # the random point at which every family is checked against its instances
_CHECK_RTOL = 1e-9
# the kernels' compiler flags: -O1 compiles the trunk problem's 1.2 MB of kernels in 8.6 s against
# 13.1 s at -O3 (2 cores)
KERNEL_FLAGS = ("-O1", "-fno-math-errno", "-fPIC", "-shared")


@dataclass
class _Family:
    """Instances of one kernel: the kernel's variables ``z`` (template's), its expression, the
    w-indices of each instance's variables (n × nz), the g rows of each (n × ng; None for cost)."""

    z: ca.SX
    expr: ca.SX
    index: np.ndarray
    rows: np.ndarray | None


def _sel(n_rows: int, n_cols: int, rows, cols) -> ca.DM:
    """A constant 0/1 matrix with ones at (rows[i], cols[i]); every use has distinct pairs (one of
    rows, cols is a range), so each product either gathers entries or adds them into place."""
    rows, cols = np.asarray(rows, dtype=np.int64).ravel(), np.asarray(cols, dtype=np.int64).ravel()
    return ca.DM(ca.Sparsity.triplet(n_rows, n_cols, rows.tolist(), cols.tolist()), 1.0)


class StagedNLP:
    """min Σ cost terms subject to the rows of g, over the decision vector ``w`` (purely symbolic
    SX) with parameters ``p``: ``add_cost`` and ``add_rows`` take the instances of a block in order;
    ``build`` returns the nlpsol problem (MX) and the derivative options to pass with it."""

    def __init__(self, w: ca.SX, p: ca.SX):
        self.w, self.p = w, p
        self._where = {w[i].element_hash(): i for i in range(w.numel())}
        self._params = {p[i].element_hash() for i in range(p.numel())}
        self._rows: list[list[ca.SX]] = []
        self._cost: list[ca.SX] = []
        self.n_rows = 0

    def add_rows(self, instances) -> None:
        """Append a block of constraint rows: the rows of each of ``instances`` (SX
        expressions), instance after instance."""
        block = [ca.SX(e) for e in instances]
        self._rows.append(block)
        self.n_rows += sum(e.numel() for e in block)

    def add_cost(self, instances) -> None:
        """Add the scalar cost terms ``instances`` (SX; the objective is their sum)."""
        self._cost += [ca.SX(e) for e in instances]

    # -- families --------------------------------------------------------------------------
    def _variables(self, expr: ca.SX) -> tuple[list[ca.SX], list[int]]:
        """The decision variables ``expr`` reads (in CasADi's order) and their places in w."""
        found = [s for s in ca.symvar(expr) if s.element_hash() not in self._params]
        missing = [str(s) for s in found if s.element_hash() not in self._where]
        if missing:
            raise ValueError(f"expression reads symbols that are neither in w nor in p: {missing[:3]}")
        return found, [self._where[s.element_hash()] for s in found]

    def _families(self, instances: list[ca.SX], first_row: list[int] | None) -> list[_Family]:
        """Group ``instances`` into verified families (first_row: each instance's first g row)."""
        reads = [self._variables(e) for e in instances]
        rng = np.random.default_rng(_CHECK_SEED)
        w_val, p_val = rng.uniform(0.5, 1.5, self.w.numel()), rng.uniform(0.5, 1.5, self.p.numel())
        direct = ca.Function("direct", [self.w, self.p], [ca.vertcat(*instances)])
        truth = np.asarray(direct(w_val, p_val)).ravel()
        offsets = np.cumsum([0] + [e.numel() for e in instances])
        todo, families = list(range(len(instances))), []
        while todo:
            head = todo[0]
            z = ca.vertcat(*reads[head][0]) if reads[head][0] else ca.SX(0, 1)
            expr, size = instances[head], instances[head].numel()
            members = [k for k in todo if instances[k].numel() == size and len(reads[k][1]) == z.numel()]
            index = np.array([reads[k][1] for k in members], dtype=np.int64).reshape(len(members), z.numel())
            kernel = ca.Function("kernel", [z, self.p], [expr]).map(len(members))
            values = np.asarray(kernel(w_val[index].T, p_val)).reshape(size, len(members), order="F")
            wanted = np.stack([truth[offsets[k]:offsets[k + 1]] for k in members], axis=1)
            # a NaN never matches (two different expressions could both be NaN at the point): such an
            # instance gets a family of its own, correct if not shared
            same = np.isclose(values, wanted, rtol=_CHECK_RTOL, atol=1e-12).all(axis=0)
            same[0] = True  # the template is its own kernel
            kept = [k for k, ok in zip(members, same) if ok]
            rows = None if first_row is None else np.array([first_row[k] + np.arange(size) for k in kept])
            families.append(_Family(z, expr, index[same], rows))
            done = set(kept)
            todo = [k for k in todo if k not in done]
        return families

    # -- assembly --------------------------------------------------------------------------
    def _kernels(self, families: list[tuple[_Family, bool]]) -> list[dict]:
        """Each family's kernels (SX functions of its z and p): ``eval``; ``grad`` (cost) or ``jac``
        (rows); ``hess`` = triu ∇²(λ·expr) with the multipliers λ (for a cost term, σ) last."""
        out = []
        for i, (fam, is_cost) in enumerate(families):
            kernels = {"eval": ca.Function(f"k{i}_eval", [fam.z, self.p], [fam.expr])}
            if fam.z.numel():
                if is_cost:
                    kernels["grad"] = ca.Function(f"k{i}_grad", [fam.z, self.p], [ca.gradient(fam.expr, fam.z)])
                else:
                    kernels["jac"] = ca.Function(f"k{i}_jac", [fam.z, self.p], [ca.jacobian(fam.expr, fam.z)])
                mult = ca.SX.sym("lam", fam.expr.numel())
                hess = ca.triu(ca.hessian(ca.dot(mult, fam.expr), fam.z)[0])
                if hess.nnz():
                    kernels["hess"] = ca.Function(f"k{i}_hess", [fam.z, self.p, mult], [hess])
            out.append(kernels)
        return out

    def families(self) -> list[tuple[_Family, bool]]:
        """The verified families: (family, is a cost term), cost terms first."""
        instances = [e for block in self._rows for e in block]
        first = np.cumsum([0] + [e.numel() for e in instances])[:-1].tolist()
        costs = self._families(self._cost, None) if self._cost else []
        rows = self._families(instances, first) if instances else []
        return [(c, True) for c in costs] + [(r, False) for r in rows]

    def build(self, compile_as: str | None = None) -> tuple[dict, dict]:
        """({x, p, f, g} in MX, {grad_f, jac_g, hess_lag}) for ``ipopt_solver``. ``compile_as``: a
        name under which the kernels are compiled to native code (sim.codegen's machine cache: the
        first process compiles, every later one loads); None evaluates them as CasADi SX."""
        families = self.families()
        symbolic = self._kernels(families)
        W, P = ca.MX.sym("w", self.w.numel()), ca.MX.sym("p", self.p.numel())
        kernels = symbolic
        if compile_as is not None:
            from wheeliekit.sim.codegen import compiled_library

            flat = [k for group in symbolic for k in group.values()]
            loaded = dict(zip((k.name() for k in flat), compiled_library(compile_as, flat, KERNEL_FLAGS)))
            kernels = [{kind: loaded[k.name()] for kind, k in group.items()} for group in symbolic]
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.n_rows)
        f, g, (grad, jac, hess) = self._assemble(families, kernels, W, P, lam_f, lam_g)
        # IPOPT's oracle, which CasADi differentiates for λ_p: the symbolic kernels (a compiled one has
        # no derivatives); without compiling, the same f and g
        oracle = (f, g) if kernels is symbolic else self._assemble(families, symbolic, W, P, derivatives=False)[:2]
        nlp = {"x": W, "p": P, "f": oracle[0], "g": oracle[1]}
        return nlp, {"grad_f": ca.Function("grad_f", [W, P], [f, grad]),
                     "jac_g": ca.Function("jac_g", [W, P], [g, jac]),
                     "hess_lag": ca.Function("hess_lag", [W, P, lam_f, lam_g], [hess])}

    def _assemble(self, families, kernels, W, P, lam_f=None, lam_g=None, derivatives: bool = True):
        """f, g and (with ``derivatives``) ∇f, ∂g/∂w and triu ∇²L from each family's kernels mapped
        over its instances, gathered from W and scattered into place by constant 0/1 matrices."""
        nw, ng = self.w.numel(), self.n_rows
        f, g, grad = ca.MX(0), ca.MX(ng, 1), ca.MX(nw, 1)
        jac_parts, hess_parts = [], []  # (global rows, global cols, nonzero values MX)
        for (fam, is_cost), kernel in zip(families, kernels):
            n, nz = fam.index.shape
            size = fam.expr.numel()
            Z = ca.reshape(ca.mtimes(_sel(n * nz, nw, np.arange(n * nz), fam.index.ravel()), W), nz, n) \
                if nz else ca.MX(0, n)
            values = kernel["eval"].map(n)(Z, P)
            if is_cost:
                f += ca.sum2(values)
            else:
                g += ca.mtimes(_sel(ng, n * size, fam.rows.ravel(), np.arange(n * size)), ca.vec(values))
            if not derivatives:
                continue
            if is_cost:
                lam = ca.repmat(lam_f, 1, n)
            else:
                lam = ca.reshape(ca.mtimes(_sel(n * size, ng, np.arange(n * size), fam.rows.ravel()), lam_g),
                                 size, n)
            if "grad" in kernel:
                gradient = kernel["grad"].map(n)(Z, P)
                grad += ca.mtimes(_sel(nw, n * nz, fam.index.ravel(), np.arange(n * nz)), ca.vec(gradient))
            if "jac" in kernel and kernel["jac"].sparsity_out(0).nnz():
                r, c = kernel["jac"].sparsity_out(0).get_triplet()
                vals = kernel["jac"].map(n)(Z, P)
                jac_parts.append((fam.rows[:, r].ravel(), fam.index[:, c].ravel(), ca.vec(vals.nz[:])))
            if "hess" in kernel:
                r, c = kernel["hess"].sparsity_out(0).get_triplet()
                vals = kernel["hess"].map(n)(Z, P, lam)
                a, b = fam.index[:, r].ravel(), fam.index[:, c].ravel()
                hess_parts.append((np.minimum(a, b), np.maximum(a, b), ca.vec(vals.nz[:])))
        g, grad = ca.densify(g), ca.densify(grad)  # IPOPT's interface copies them as dense vectors
        return f, g, (grad, self._sparse(ng, nw, jac_parts), self._sparse(nw, nw, hess_parts))

    @staticmethod
    def _sparse(n_rows: int, n_cols: int, parts) -> ca.MX:
        """The sparse matrix whose entries are the sums of every part's (rows, cols, values)."""
        if not parts:
            return ca.MX(n_rows, n_cols)
        rows = np.concatenate([p[0] for p in parts])
        cols = np.concatenate([p[1] for p in parts])
        linear = cols * n_rows + rows
        unique, where = np.unique(linear, return_inverse=True)
        sparsity = ca.Sparsity.triplet(n_rows, n_cols, (unique % n_rows).tolist(), (unique // n_rows).tolist())
        total = sum(values.numel() for *_, values in parts)
        stacked = ca.vertcat(*[values for *_, values in parts])
        nonzeros = ca.mtimes(_sel(len(unique), total, where, np.arange(total)), stacked)
        return ca.MX(sparsity, nonzeros)
