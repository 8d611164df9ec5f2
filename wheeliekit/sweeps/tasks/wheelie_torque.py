"""Task wheelie/liftoff-torque: the static lift-off torque of each point (``models.liftoff_torque``):
the torque and acceleration that lift the casters, and the centre of mass they act on."""

from __future__ import annotations

from wheeliekit.sweeps.tasks.wheelie import WheelieTask

TORQUE_METRICS = ("tau_liftoff", "accel_liftoff", "dx_cg", "h_cg")


class WheelieTorque(WheelieTask):
    """wheelie/liftoff-torque: metrics TORQUE_METRICS of one closed-form evaluation per point."""

    name = "liftoff-torque"

    def metrics(self, spec) -> tuple[str, ...]:
        """TORQUE_METRICS: τ at lift-off [N·m], acceleration [m/s²], centre-of-mass offset and height [m]."""
        return TORQUE_METRICS

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """``liftoff_torque`` of the point's parameters."""
        from wheeliekit.models.liftoff_torque import liftoff_torque
        lt = liftoff_torque(ctx.params(inputs, extra))
        return {k: getattr(lt, k) for k in TORQUE_METRICS}


TASK = WheelieTorque()
