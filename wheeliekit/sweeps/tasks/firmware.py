"""The appendix-C firmware in the loop of a balance scenario study (``sim.firmware``): its printed
PI, or the point's design run by it, with the chain elements the study names replaced by their ideal.
Used by task balance/scenario when ``firmware = "appendix-c"``."""

from __future__ import annotations

DESIGN_LAWS = ("pi", "lqr", "robust", "scheduled")  # sampled linear laws the firmware can run


def check_firmware(spec) -> None:
    """Check the firmware options of ``spec``: the firmware is Freerun's (appendix C), so modes
    ``["freerun"]``; the printed law with controller pi, or a sampled design (discrete = Ts [s]) of
    pi, lqr, robust or scheduled; known chain elements. Raises ValueError."""
    from wheeliekit.sim.firmware import CHAIN_ELEMENTS
    if spec.modes != ["freerun"]:
        raise ValueError(f"firmware: the appendix-C firmware runs Freerun; modes = {spec.modes} must be [\"freerun\"]")
    if spec.firmware_law == "printed" and spec.controllers != ["pi"]:
        raise ValueError("firmware_law = \"printed\" runs the firmware's own PI: controllers must be [\"pi\"]")
    if spec.firmware_law == "design" and (spec.discrete is None or any(
            c not in DESIGN_LAWS for c in spec.controllers)):
        raise ValueError("firmware_law = \"design\" runs a sampled linear law (pi, lqr, robust, scheduled) "
                         "with discrete = Ts")
    for name in spec.firmware_ideal:
        if name not in CHAIN_ELEMENTS:
            raise ValueError(f"firmware_ideal: {name!r} is not an element of the chain; expected some of "
                             f"{', '.join(CHAIN_ELEMENTS)}")


def firmware_run(ctx, params, sc, controller: str):
    """The firmware's run of scenario ``sc`` on the chair ``params`` (BalanceParams), for the study
    of ``ctx`` (the chunk's Context): its printed law, or the design of ``controller`` (on the same
    chair, empty or not; once per process) run by it. Returns the BalanceRun."""
    from wheeliekit.sim.firmware import FirmwareChain, FirmwareReading, simulate_firmware
    spec = ctx.spec
    design = None
    if spec.firmware_law == "design":
        def build():
            from wheeliekit.control.balance_designs import design_balance
            base = ctx.base
            if spec.empty_chair:
                from wheeliekit.sim.firmware import empty_chair
                base = empty_chair(base)
            return design_balance(controller, "freerun", spec.design_plant or spec.model, spec.discrete, base)

        design = ctx.design(("firmware-design", controller, spec.empty_chair), build)
        if hasattr(design, "at"):
            design = design.at(params.m4)
    chain = FirmwareChain(**{name: False for name in spec.firmware_ideal})
    return simulate_firmware(params, sc, FirmwareReading(constants=spec.firmware_reading), chain,
                             design=design).run
