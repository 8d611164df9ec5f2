"""What every self-balancing chair (seed 001) task shares: its parameters (BalanceParams of the
study's model), the controllers pi, lqr, smc, dsmc, robust and scheduled designed per operating
mode, the modes and speed conditions that multiply the points, and the initial-state inputs."""

from __future__ import annotations

from wheeliekit.sweeps.tasks.base import Input, Task

MODES = ("freerun", "indoor", "joystick")
CONDITIONS = {"still": (0.0, 0.0), "vmax": (0.5, 0.0), "wmax": (0.0, 0.3), "both": (0.5, 0.3)}  # (v [m/s], ω [rad/s])
INITIAL_INPUTS = {  # initial state and disturbance levels a point may set besides parameters
    "theta3_0": Input(None, "rad", "initial chassis tilt θ3(0)"),
    "theta4": Input(None, "rad", "the user's longitudinal lean θ4"),
    "alpha4": Input(None, "rad", "the user's lateral lean α4"),
}
NOISE_SCALE = (0.01, 0.01, 0.01, 0.002)  # σ of v, ω, θ̇3, θ3 measurement noise per unit sensor_noise
# The thesis's controllers (control.balance_designs): each is designed once per operating mode on the
# design plant (design_plant, else model) with the nominal chair and 80 kg user, and the same law runs
# at every point; ``discrete`` samples it with period Ts.
CONTROLLER_MEANINGS = {
    "pi": "PI state feedback placing the thesis's poles (eqs 5.13–5.15)",
    "lqr": "LQR with integral action (eq 5.37), the thesis's Bryson weights (eqs 5.34–5.36), R = 0.001·I",
    "smc": "sliding-mode control (eqs 5.57–5.97, ρ = 24 V, ε = 0.01); ω by the LQR's PI",
    "dsmc": "discrete sliding mode on the same surfaces, for the sampling period Ts (discrete; 20 ms when "
            "not given)",
    "robust": "guaranteed-cost state feedback (LMIs) over the users m4 60–140 kg × l4 0.30–0.45 m",
    "scheduled": "LQR gains designed on a user-mass grid of 40–300 kg, interpolated at each point's m4",
}


class BalanceTask(Task):
    """A task on the self-balancing chair (seed 001): modes × conditions multiply the points."""

    plant = "balance"
    controllers = ("pi", "lqr", "smc", "dsmc", "robust", "scheduled")
    meanings = CONTROLLER_MEANINGS

    def inputs(self, spec) -> dict[str, Input]:
        """theta3_0, theta4 and alpha4 [rad]: the scenario's initial tilt and the user's leans."""
        return dict(INITIAL_INPUTS)

    def check_modes(self, spec) -> None:
        """At least one mode and one condition, each a known one."""
        if not spec.modes:
            raise ValueError("modes: a balance study needs at least one of " + ", ".join(MODES))
        for m in spec.modes:
            if m not in MODES:
                raise ValueError(f"modes: {m!r} is not allowed; expected one of {', '.join(MODES)}")
        for c in spec.conditions:
            if c not in CONDITIONS:
                raise ValueError(f"conditions: {c!r} is not allowed; expected one of {', '.join(CONDITIONS)}")
        if not spec.conditions:
            raise ValueError("conditions: a balance study needs at least one of " + ", ".join(CONDITIONS))

    def check_options(self, spec) -> None:
        """empty_chair (no user) excludes setting or searching m4; the firmware is refused."""
        if spec.empty_chair and ("m4" in spec.parameter_names()
                                 or (spec.limit is not None and spec.limit.name == "m4")):
            raise ValueError("empty_chair: a balance study without a user cannot also set or search m4")
        self.check_firmware(spec)

    def check_firmware(self, spec) -> None:
        """The appendix-C firmware runs only in balance scenario studies: refused when ``spec`` sets
        it (ValueError)."""
        if spec.firmware is not None:
            raise ValueError("firmware: only balance studies with task = \"scenario\" run the firmware")

    def outer(self, spec) -> list[dict]:
        """Each mode × each speed condition, in the spec's order."""
        return [{"mode": m, "condition": c} for m in spec.modes for c in spec.conditions]

    def base_params(self, spec):
        """The chair's parameters of ``spec.model`` (derived or derived-fit)."""
        from wheeliekit.control.balance_designs import plant_params
        return plant_params(spec.model)

    def replace(self, spec, base, values: dict):
        """BalanceParams with ``values`` set, validated (ParameterError names the field)."""
        from wheeliekit.params.balance import BalanceParams
        from wheeliekit.params.validation import validated
        return validated(BalanceParams, {**base.model_dump(), **values})

    def design(self, spec, name: str, mode: str | None, base):
        """``design_balance`` of controller ``name`` in ``mode`` on the design plant."""
        from wheeliekit.control.balance_designs import design_balance
        return design_balance(name, mode, spec.design_plant or spec.model, spec.discrete, base)

    def warm_up(self, spec, ctx) -> None:
        """Build the chair's symbolic plant and design each controller in each mode."""
        from wheeliekit.models.balance import plant
        plant(False)
        self.warm_designs(spec, ctx)

    def warm_designs(self, spec, ctx) -> None:
        """Design each controller of ``spec`` in each of its modes once, through ``ctx`` (a failing
        design is left to the points)."""
        for name in spec.controllers:
            for mode in spec.modes:
                try:
                    ctx.controller(name, mode)
                except Exception:  # the points record it
                    pass
