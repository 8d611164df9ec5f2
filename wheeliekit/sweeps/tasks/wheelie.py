"""What every wheelie (seed 000) task shares: the preset's parameters set by dotted name, the
controllers paper, tuned, lqr and robust (the K tuned over the study's robust_box), the symbolic
models built before the fork."""

from __future__ import annotations

from wheeliekit.errors import ParameterError
from wheeliekit.sweeps.tasks.base import Task
from wheeliekit.sweeps.tasks.robust_k import robust_box, robust_controller

# The wheelie controllers, τ = −K·(φ, φ̇, θ̇): each is designed once, on preset agile2009-nominal
# (not on the study's base values or a point's user), and the same K runs at every point.
CONTROLLER_MEANINGS = {
    "paper": "the paper's gains (seed 000 §3.2), K = (−346.42, −105.44, −7.6063), tuned there for its "
             "nominal user",
    "tuned": "gains tuned by optimal control (paper §3.2's problem, `wheeliekit tune`) once, for the "
             "nominal user of preset agile2009-nominal, not for each point's user",
    "lqr": "LQR on the balance on the rear wheels linearised at the nominal user, Bryson weights "
           "φ 0.5 rad, φ̇ 1 rad/s, θ̇ 12 rad/s, τ 90 N·m",
    "robust": "one K tuned by optimal control over the study's robust_box of users (default mass 60–90 kg × "
              "stature 1.60–1.90 m × offset −0.05…0.10 m; robust_scenarios users, robust_objective)",
}


class WheelieTask(Task):
    """A task on the wheelie plant (seed 000): parameters are the preset's dotted names."""

    plant = "wheelie"
    controllers = ("paper", "tuned", "lqr", "robust")
    meanings = CONTROLLER_MEANINGS

    def base_params(self, spec):
        """The preset parameters (``wheeliekit.params.preset``)."""
        from wheeliekit.params import preset
        return preset()

    def replace(self, spec, base, values: dict):
        """``base.replace(**values)``; a name that is neither a parameter nor one of the task's inputs
        raises ParameterError listing the inputs it takes and how parameters are named."""
        try:
            return base.replace(**values)
        except (KeyError, ParameterError) as exc:
            if isinstance(exc, ParameterError) and "is not a parameter" not in str(exc):
                raise
            name = exc.field if isinstance(exc, ParameterError) else ".".join(values)
            inputs = ", ".join(self.inputs(spec)) or "none"
            raise ParameterError(name, values.get(name), "", message=(
                f"{name} is not an input of {self.plant}/{self.name} (its inputs: {inputs}) nor a parameter "
                "(a dotted name such as user.mass, user.stature, user.offset or chair.frame_mass)")) from None

    def design(self, spec, name: str, mode: str | None, base):
        """A wheelie controller by name; "robust" is the K tuned over the study's robust_box."""
        if name == "robust":
            return robust_controller(spec, base)
        from wheeliekit.models import compose
        from wheeliekit.robustness.wheelie_families import wheelie_controller
        return wheelie_controller(name, compose(base))

    def uses_robust_k(self, spec) -> bool:
        """A wheelie study tunes a robust K when it lists controller "robust"."""
        return "robust" in spec.controllers

    def check_box(self, spec, base, box: dict) -> None:
        """Check that every end of ``box`` (name → (low, high)) is an allowed value of its parameter
        when set on ``base`` for ``spec`` (``with_values``; ParameterError names it)."""
        for name, (lo, hi) in box.items():
            for v in (lo, hi):
                self.with_values(spec, base, {name: v})

    def check_values(self, spec, base) -> None:
        """The robust_box, when the study tunes over it, names parameters with allowed ends."""
        if self.uses_robust_k(spec):
            try:
                self.check_box(spec, base, robust_box(spec))
            except ParameterError as exc:
                raise ParameterError("robust_box", {k: list(v) for k, v in robust_box(spec).items()},
                                     "a box of allowed values", message=f"robust_box: {exc}") from None

    def warm_up(self, spec, ctx) -> None:
        """Build the wheelie's symbolic models (phases, normal force, lift-off) once."""
        from wheeliekit.models.wheelie import front_normal_force, liftoff, phase1, phase2
        phase1(), phase2(), front_normal_force(), liftoff()
