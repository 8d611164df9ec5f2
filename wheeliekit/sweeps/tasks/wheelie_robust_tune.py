"""Task wheelie/robust-tune: each point tunes one K over the study's robust_box of users
(``ocp.robust_tuning.robust_tune``), its half-widths scaled by the input ``box_scale`` about the
centre; controllers ``robust-mean`` / ``robust-worst`` name the objective."""

from __future__ import annotations

from wheeliekit.errors import ParameterError
from wheeliekit.sweeps.tasks.base import Input, finite
from wheeliekit.sweeps.tasks.robust_k import robust_box, scaled_box
from wheeliekit.sweeps.tasks.wheelie import WheelieTask

BOX_SCALE = "box_scale"
ROBUST_TUNE_COLUMNS = {  # empty K and J when IPOPT failed, like the lift-off task
    "K_phi": ("N·m/rad", "the robust K's φ gain (τ = −K·(φ, φ̇, θ̇))"),
    "K_dphi": ("N·m·s/rad", "the robust K's φ̇ gain"),
    "K_dtheta": ("N·m·s/rad", "the robust K's θ̇ gain"),
    "J_mean": ("N²·s", "mean over the box's S users of ∫τ² with the robust K"),
    "J_worst": ("N²·s", "largest ∫τ² over the S users with the robust K"),
    "J_mean_paper": ("N²·s", "mean ∫τ² of the paper's K on the same users"),
    "J_worst_paper": ("N²·s", "largest ∫τ² of the paper's K on the same users"),
    "regret_max": ("%", "largest (J_s(robust) − J_s(own K)) / J_s(own K) over the users"),
    "regret_mean": ("%", "mean regret over the users"),
    "paper_settled": ("-", "users on which the paper's K meets the robust problem's constraints"),
    "scenarios": ("-", "S, users of the box in the NLP (grid when S = n^d, else Latin hypercube)"),
    "box": ("-", "the box tuned over, NAME=LOW:HIGH each"),
    "solver_success": ("-", "IPOPT converged (the K and J above are a solution)"),
    "solver_status": ("-", "IPOPT's return status"),
}
ROBUST_TUNE_METRICS = tuple(ROBUST_TUNE_COLUMNS)
BOX_SCALE_COLUMN = ("-", "the robust_box's half-widths × box_scale about its centre")
CONTROLLER_MEANINGS = {  # what each point tunes: one K over its box of users (robust_box × box_scale)
    "robust-mean": "each point tunes one K over its box of users minimising the mean ∫τ² [N²·s] over them",
    "robust-worst": "each point tunes one K over its box of users minimising the largest ∫τ² [N²·s] over them",
}


class WheelieRobustTune(WheelieTask):
    """wheelie/robust-tune: metrics ROBUST_TUNE_METRICS of one robust tuning per point."""

    name = "robust-tune"
    controllers = ("robust-mean", "robust-worst")
    own_controllers = True
    meanings = CONTROLLER_MEANINGS

    def inputs(self, spec) -> dict[str, Input]:
        """box_scale [-]: the robust_box's half-widths × box_scale (default 1)."""
        def check(value: float) -> None:
            finite(BOX_SCALE, value)
            if not 0.0 < value <= 10.0:
                raise ParameterError(BOX_SCALE, value, "a scale of the box's half-widths in (0, 10]")
            try:
                self.check_box(spec, self.base_params(spec), scaled_box(robust_box(spec), value))
            except ParameterError as exc:
                raise ParameterError(BOX_SCALE, value, f"a scale keeping the robust_box allowed ({exc})") from None

        return {BOX_SCALE: Input(1.0, *BOX_SCALE_COLUMN, check)}

    def metrics(self, spec) -> tuple[str, ...]:
        """ROBUST_TUNE_METRICS: the K, its mean and worst ∫τ² [N²·s], the paper's, the regrets [%]."""
        return ROBUST_TUNE_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """box_scale and ROBUST_TUNE_COLUMNS."""
        return {BOX_SCALE: BOX_SCALE_COLUMN, **ROBUST_TUNE_COLUMNS, **super().columns(spec)}

    def uses_robust_k(self, spec) -> bool:
        """Every point tunes over the robust_box."""
        return True

    def check_robust(self, spec) -> None:
        """The objective is named by the controllers, and there is no limit search."""
        if spec.robust_objective is not None:
            raise ValueError("robust_objective: a robust-tune study names its objectives in controllers "
                             f"({', '.join(self.controllers)})")
        if spec.limit is not None:
            raise ValueError("limit: a robust-tune study has no limit search")

    def check_values(self, spec, base) -> None:
        """No swept or fixed parameter lies in the box (the box sets them), and the box is allowed."""
        clash = [n for n in spec.parameter_names() if n in robust_box(spec)]
        if clash:
            raise ParameterError(clash[0], "swept or fixed", "a parameter outside the robust_box",
                                 message=f"{clash[0]}: a robust-tune study's robust_box sets it for each "
                                         "of its users; sweep box_scale, or parameters outside the box")
        super().check_values(spec, base)

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """robust_tune over the scaled box about the point's parameters (base and axes outside the
        box), with each user's own K; K and J empty when IPOPT failed."""
        from wheeliekit.ocp.robust_tuning import robust_tune

        spec = ctx.spec
        values = {**spec.base, **inputs, **(extra or {})}
        objective = values["controller"].split("-", 1)[1]
        box = scaled_box(robust_box(spec), float(values.get(BOX_SCALE, 1.0)))
        S = spec.robust_scenarios
        r = robust_tune(box, S, objective, base=ctx.params(inputs, extra))
        ok = bool(r.success)
        keep = (lambda v: float(v) if ok else None)
        return {"K_phi": keep(r.K[0]), "K_dphi": keep(r.K[1]), "K_dtheta": keep(r.K[2]),
                "J_mean": keep(r.J_mean), "J_worst": keep(r.J_worst), "J_mean_paper": r.J_mean_paper,
                "J_worst_paper": r.J_worst_paper, "regret_max": keep(r.regret_max),
                "regret_mean": keep(r.regret_mean), "paper_settled": r.paper_settled, "scenarios": S,
                "box": " ".join(f"{k}={lo:g}:{hi:g}" for k, (lo, hi) in box.items()),
                "solver_success": ok, "solver_status": r.status}


TASK = WheelieRobustTune()
