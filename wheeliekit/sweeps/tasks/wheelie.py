"""What every wheelie (seed 000) task shares: the preset's parameters set by dotted name, the
controllers paper, tuned, lqr and robust (the K tuned over the study's robust_box), the symbolic
models built before the fork."""

from __future__ import annotations

from wheeliekit.errors import ParameterError
from wheeliekit.sweeps.tasks.base import Task
from wheeliekit.sweeps.tasks.robust_k import robust_box, robust_controller


class WheelieTask(Task):
    """A task on the wheelie plant (seed 000): parameters are the preset's dotted names."""

    plant = "wheelie"
    controllers = ("paper", "tuned", "lqr", "robust")

    def base_params(self, spec):
        """The preset parameters (``wheeliekit.params.preset``)."""
        from wheeliekit.params import preset
        return preset()

    def replace(self, spec, base, values: dict):
        """``base.replace(**values)``; an unknown dotted name raises ParameterError."""
        try:
            return base.replace(**values)
        except KeyError as exc:
            raise ParameterError(".".join(values), exc.args[0], "a dotted parameter name such as "
                                 "user.mass, user.stature, user.offset or chair.frame_mass") from None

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
