import numpy as np

from wheeliekit.sim import simulate_phase2


def test_unforced_frictionless_phase2_conserves_energy(nominal_body):
    """No seed states it: with τ = F = 0 and no rolling resistance, T + V is constant."""
    tr = simulate_phase2(nominal_body, [0.3, 0.0, 0.0, 0.5], 4.0)
    energy = tr.frame["energy"].to_numpy()
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    print(f"relative energy drift over 4 s: {drift:.2e} (tolerance 1e-8)")
    assert tr.status == "ok"
    assert abs(tr.frame["phi"]).max() > 1.0  # it really fell through large angles
    assert drift < 1e-8


def test_rolling_resistance_dissipates(nominal):
    from wheeliekit.models import compose
    body = compose(nominal.replace(**{"chair.rolling_resistance": 0.02}))
    tr = simulate_phase2(body, [0.0, 0.0, 0.0, 2.0], 1.0, rtol=1e-8, atol=1e-10)
    assert tr.frame["energy"].iloc[-1] < tr.frame["energy"].iloc[0] - 1.0
