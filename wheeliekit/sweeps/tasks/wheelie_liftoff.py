"""Task wheelie/liftoff: the minimum-effort lift-off of each point (the lift-off OCP, solved by
IPOPT), one NLP per process and each point warm-started from the nearest one that process solved
(``sweeps.liftoff_worker``)."""

from __future__ import annotations

from wheeliekit.sweeps.tasks.wheelie import WheelieTask

LIFTOFF_COLUMNS = {  # the solver's fields are named solver_*: "status" is the point's own column
    "J": ("N²·s", "∫τ² dt of the minimum-effort lift-off; empty when IPOPT failed"),
    "peak_torque": ("N·m", "largest |τ| of the lift-off; empty when IPOPT failed"),
    "rise_time": ("s", "first time |φ| ≤ 5 % of φ0 (LiftoffOptions.rise_fraction); empty when IPOPT failed"),
    "t_final": ("s", "final time of the lift-off; empty when IPOPT failed"),
    "wheel_angle_final": ("rad", "rear wheel angle θ(tf); empty when IPOPT failed"),
    "solver_success": ("-", "IPOPT converged (the numbers above are a solution)"),
    "solver_status": ("-", "IPOPT's return status, e.g. Solve_Succeeded, Infeasible_Problem_Detected; No_Four_Wheel_Rest when φ0 ≤ 0 (not solved)"),
    "solver_iterations": ("-", "IPOPT iterations (every attempt: a failed warm start and the cold solve after it)"),
    "solver_start": ("-", "warm: IPOPT restarted from the nearest point its worker had solved; cold: the "
                          "default start (a worker's first point, or after a restart that failed)"),
}
LIFTOFF_METRICS = tuple(LIFTOFF_COLUMNS)


class WheelieLiftoff(WheelieTask):
    """wheelie/liftoff: metrics LIFTOFF_METRICS of one OCP solve per point."""

    name = "liftoff"

    def metrics(self, spec) -> tuple[str, ...]:
        """LIFTOFF_METRICS: J [N²·s], peak torque [N·m], times [s], final wheel angle [rad], solver fields."""
        return LIFTOFF_METRICS

    def columns(self, spec) -> dict[str, tuple[str, str]]:
        """LIFTOFF_COLUMNS (and a limit search's)."""
        return {**LIFTOFF_COLUMNS, **super().columns(spec)}

    def warm_up(self, spec, ctx) -> None:
        """The models and the lift-off NLP with its warm-start solver, built once before the fork."""
        super().warm_up(spec, ctx)
        from wheeliekit.sweeps.liftoff_worker import problem
        problem()

    def run(self, ctx, inputs: dict, extra: dict | None = None) -> dict:
        """The point's lift-off (no numbers from a failed solve) and the solver's fields."""
        from wheeliekit.sweeps.liftoff_worker import solve_point
        r = solve_point(ctx.spec, ctx.params(inputs, extra), {**inputs, **(extra or {})})
        return {**r.to_dict(), "solver_success": r.success, "solver_status": r.status,
                "solver_iterations": r.iterations, "solver_start": r.start}


TASK = WheelieLiftoff()
