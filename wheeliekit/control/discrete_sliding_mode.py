"""Discrete sliding-mode control designed for the sampling period (seed 001 ch. 8, future work 4).

The thesis designs its sliding mode in continuous time (§5.4) and runs it at 50 Hz on the
prototype; its boundary layer u_un = −ρ·sgn(SB)·σ/(|σ| + ε) (eq 5.83), once u_eq has cancelled the
rest of σ̇, leaves σ̇ = −ρ·|SB|·σ/(|σ| + ε): near the surface it pulls σ in at the rate
q = ρ·|SB|/ε [1/s] (``boundary_layer_rate``), 3,090–3,400 1/s on ``derived-fit`` and 780–900 1/s on
``derived`` (ρ = 24 V, ε = 0.01; the three modes). Sampled at Ts = 20 ms that is q·Ts ≈ 62–68
(16–18 on ``derived``), where the first-order discrete loop σ[k+1] ≈ (1 − q·Ts)·σ[k] is stable only
for q·Ts < 2: inside the layer each sample overshoots the surface and multiplies σ by about
1 − q·Ts (the sampled loop's spectral radius is 62–73 per sample on ``derived-fit``, 16–20 on
``derived``), so the sampled law chatters across the whole layer. This law keeps the thesis's
reduced model (eq 5.57), its integrators (eq 5.86) and its LQ surface S (eqs 5.65–5.79, the Q of
eqs 5.77/5.89/5.95), and replaces the reaching phase by Gao's discrete reaching law (Gao, Wang &
Homaifa 1995, IEEE TIE 42(2)) on the ZOH model of the same reduced system:

    s[k+1] = λ·s[k] − η·sat(s[k]/φ),   λ = 1 − q·Ts,  η = ε·Ts,

solved for the common voltage through the one-step prediction s[k+1] = S(Φ·x̂ + Γ·V_a + Ts·E·r).
Gao's sign law chatters in its quasi-sliding band |s| ≤ Δ = η/(1 + λ) (a 2-cycle); here the
boundary layer φ = η/(λ − μ) > Δ makes the band contractive instead: inside it s[k+1] = μ·s[k],
outside it Gao's law (the two meet at |s| = φ). Defaults sized to the period: μ = ½ (half the
surface error left after a sample, a time constant of 1.4·Ts), q·Ts = ¼ and ε = ρ·|SB| (the
thesis's ρ = 24 V as a surface rate, so the switching step is about ρ volts). ω is left to the
discrete LQR's PI of the same mode (§5.4), as for the continuous sliding mode. The choice of μ:
the noise tables (docs/how-to/firmware.md, "Discrete sliding mode") — μ ≥ 0.8 loses Freerun, μ ≤ 0 amplifies the sensor noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wheeliekit.control.design import LinearController, back_calculation, zoh
from wheeliekit.control.modes import Mode
from wheeliekit.control.sliding_mode import REDUCED, SMC_Q, _NAMES, ReducedSurfaceLaw, lq_surface, reduced_model

DEFAULT_TS = 0.02  # s: the prototype's loop (appendix C, line 3623: `timeChange >= 20` ms)
REACHING_Q_TS = 0.25  # q·Ts: the share of the surface error the reaching law removes per sample
BAND_RATE = 0.5  # μ: s[k+1] = μ·s[k] inside the boundary layer


@dataclass(frozen=True)
class DiscreteSlidingModeController(ReducedSurfaceLaw):
    """u = u_ω + V_a with V_a = K_lin·x̂ − c_sw·sat(s/φ) + K_ref·r (reaching law solved for V_a);
    x̂ = (reduced states, their integrators); integrators: the reduced one (if any), then ω's."""

    mode: Mode
    """The operating mode (its integrated outputs order the references r)."""
    S: np.ndarray
    """The surface s = S·x̂ (the continuous LQ surface, eqs 5.65–5.79)."""
    K_lin: np.ndarray
    """(SΓ)⁻¹·(λS − SΦ) [V per unit of x̂]."""
    K_ref: np.ndarray
    """−(SΓ)⁻¹·Ts·S·E [V per unit of each integrated reference]; empty without integrated reduced outputs."""
    c_sw: float
    """(SΓ)⁻¹·η, the switching step, sign of SΓ included [V]."""
    phi: float
    """φ, the boundary layer of the reaching law, in units of s."""
    reduced: tuple[int, ...]
    """Indices into x = (v, ω, θ̇3, θ3) of the reduced states (REDUCED, eq 5.57)."""
    integrated: tuple[int, ...]
    """Indices into x of the reduced outputs whose error is integrated (eq 5.86; none for Indoor)."""
    omega: LinearController
    """The discrete LQR whose ω column and ω integrator give u_ω."""
    Ts: float = DEFAULT_TS
    """The sampling period the law is designed for [s]."""
    u_max: float = 24.0
    """Saturation of each motor voltage [V]."""
    meta: dict = field(default_factory=dict)
    """The design's numbers (SB, SΓ, λ, q [1/s], η, ε, the band's rate and poles, ρ [V], M) and a note."""

    kind = "dsmc"

    def _refs(self, r) -> np.ndarray:
        r = np.asarray(r, float)
        return np.array([r[self.mode.outputs.index(i)] for i in self.integrated])

    def output(self, x, r, z):
        """(saturated u, unsaturated u) [V] for x = (v, ω, θ̇3, θ3), references r, integrators z."""
        xa = self._xa(x, z)
        s = float(self.S @ xa)
        common = float(self.K_lin @ xa) - self.c_sw * min(max(s / self.phi, -1.0), 1.0)
        if self.integrated:
            common += float(self.K_ref @ self._refs(r))
        k_w, ki_w = self._omega_gains()
        u = common - (k_w * x[1] + ki_w * z[-1])
        return np.clip(u, -self.u_max, self.u_max), u

    def integrator_rate(self, x, r, z, u_sat, u_raw):
        """ξ[k+1] = ξ[k] + Ts·(this): r − y of the reduced output(s) and of ω, with back-calculation, for the
        state ``x`` = (v, ω, θ̇3, θ3), the references r (their units), the integrators ``z`` (unused here) and the
        saturated and unsaturated voltages ``u_sat``, ``u_raw`` [V] of ``output``."""
        refs = np.asarray(r, float)
        rates = [refs[self.mode.outputs.index(i)] - x[i] for i in self.integrated]
        return np.array(rates + [refs[self.mode.outputs.index(1)] - x[1]]) + back_calculation(
            self.Ki_matrix(), u_raw, u_sat)

    def band_gains(self) -> np.ndarray:
        """The law inside the boundary layer (|s| ≤ φ): V_a = (K_lin − c_sw/φ·S)·x̂ + K_ref·r."""
        return self.K_lin - self.c_sw / self.phi * self.S

    def K_matrix(self) -> np.ndarray:
        """Inside the band, the linear part as −K·x over the mode's states (both rows share V_a)."""
        K = np.zeros((2, len(self.mode.states)))
        k_w, _ = self._omega_gains()
        band = self.band_gains()
        for j, s in enumerate(self.mode.states):
            if s in self.reduced:
                K[:, j] = -band[self.reduced.index(s)]
            if s == 1:
                K[:, j] += k_w
        return K

    def Ki_matrix(self) -> np.ndarray:
        """Inside the band, Ki of u = −(K·x + Ki·ξ) (V per unit of each integrator)."""
        _, ki_w = self._omega_gains()
        band = self.band_gains()
        cols = [-np.full(2, band[len(self.reduced) + i]) for i in range(len(self.integrated))]
        return np.column_stack(cols + [ki_w])

    def to_dict(self) -> dict:
        """The law as plain values for JSON: mode, Ts [s], u_max [V], the surface S, K_lin, K_ref, c_sw [V], φ, the
        surface's states, ω's gains, the band's K and Ki, its poles as [real, imaginary] pairs and the design's meta."""
        k_w, ki_w = self._omega_gains()
        return {"kind": "dsmc", "mode": self.mode.name, "Ts": self.Ts, "u_max": self.u_max,
                "surface": self.S.tolist(), "K_lin": self.K_lin.tolist(), "K_ref": self.K_ref.tolist(),
                "c_sw": self.c_sw, "phi": self.phi,
                "surface_states": [_NAMES[i] for i in self.reduced] + [f"xi_{_NAMES[i]}" for i in self.integrated],
                "K_omega": k_w.tolist(), "Ki_omega": ki_w.tolist(),
                "K": self.K_matrix().tolist(), "Ki": self.Ki_matrix().tolist(),
                "poles": [[float(p.real), float(p.imag)] for p in self.meta.get("band_poles", [])],
                **{k: v for k, v in self.meta.items() if k != "band_poles"}}


def boundary_layer_rate(smc) -> float:
    """q = ρ·|SB|/ε [1/s]: the rate at which the boundary layer (eq 5.83) of the continuous sliding mode ``smc``
    (a SlidingModeController) pulls σ to the surface near it (σ̇ = −q·σ for |σ| ≪ ε); a period Ts [s] follows
    it only if q·Ts < 2."""
    return float(smc.rho * abs(smc.meta["SB"]) / smc.eps)


def discrete_reduced(Ar, Br, n_plant: int, Ts: float):
    """ZOH at the period ``Ts`` [s] of the reduced plant part (the first ``n_plant`` states of the continuous,
    augmented ``Ar``, ``Br``, whose last rows are the integrators) and the integrators as the sampled laws run
    them, ξ[k+1] = ξ[k] + Ts·(r − C·x[k]): (Φ, Γ, E) of x̂[k+1] = Φ·x̂ + Γ·V_a + Ts·E·r, V_a [V]."""
    Phi_p, Gam_p = zoh(Ar[:n_plant, :n_plant], Br[:n_plant], Ts)
    k = Ar.shape[0] - n_plant
    C = -Ar[n_plant:, :n_plant]
    Phi = np.block([[Phi_p, np.zeros((n_plant, k))], [-Ts * C, np.eye(k)]])
    Gam = np.vstack([Gam_p, np.zeros((k, 1))])
    E = np.vstack([np.zeros((n_plant, k)), np.eye(k)])
    return Phi, Gam, E


def design_dsmc(A, B, mode: Mode, omega_lqr: LinearController, Ts: float = DEFAULT_TS, Q=None,
                rho: float = 24.0, q_Ts: float = REACHING_Q_TS, band_rate: float = BAND_RATE,
                reduced_AB=None) -> DiscreteSlidingModeController:
    """Discrete sliding mode for the full linear model (x, u of eq 4.62) at period Ts [s];
    ``omega_lqr`` is the discrete LQR of the mode (its ω part), ``reduced_AB`` overrides eq 5.57.

    ``A``, ``B``: the linear model of eq 4.63 (u the two motor voltages [V]); ``Q``: the LQ weights of the surface
    on the reduced, augmented state (default SMC_Q, eqs 5.77/5.89/5.95); ``rho`` [V]: ρ, which sets ε = ρ·|SB|
    and the switching step η = ε·Ts; ``q_Ts`` [-]: q·Ts in (0, 1), the share of the surface error the reaching law
    removes per sample (λ = 1 − q·Ts); ``band_rate`` [-]: μ in (−1, 1 − q·Ts), s[k+1] = μ·s[k] inside the
    boundary layer. Returns a DiscreteSlidingModeController; ValueError when q_Ts or band_rate is out of range."""
    if not 0.0 < q_Ts < 1.0:
        raise ValueError(f"q·Ts = {q_Ts} must lie in (0, 1)")
    if not -1.0 < band_rate < 1.0 - q_Ts:
        raise ValueError(f"band rate μ = {band_rate} must lie in (−1, 1 − q·Ts = {1.0 - q_Ts})")
    reduced, integrated = REDUCED[mode.name]
    A3, B3 = reduced_model(A, B) if reduced_AB is None else map(np.asarray, reduced_AB)
    B3 = B3.reshape(3, 1)
    keep = [[0, 2, 3].index(i) for i in reduced]
    Ar, Br = A3[np.ix_(keep, keep)], B3[keep, :]
    n = len(reduced)
    if integrated:
        C = np.array([[1.0 if s == i else 0.0 for s in reduced] for i in integrated])
        k = len(integrated)
        Ar = np.block([[Ar, np.zeros((n, k))], [-C, np.zeros((k, k))]])
        Br = np.vstack([Br, np.zeros((k, 1))])
    Q = np.diag(SMC_Q[mode.name]) if Q is None else np.asarray(Q)
    S, M, _ = lq_surface(Ar, Br, Q)  # the thesis's continuous surface
    S = S.ravel()
    SB = float(S @ Br.ravel())
    Phi, Gam, E = discrete_reduced(Ar, Br, n, Ts)
    SG = float(S @ Gam.ravel())
    lam = 1.0 - q_Ts
    eta = rho * abs(SB) * Ts  # ε = ρ·|SB|
    phi = eta / (lam - band_rate)
    K_lin = (lam * S - S @ Phi) / SG
    K_ref = -(Ts * S @ E) / SG if integrated else np.zeros(0)
    c_sw = eta / SG
    ctrl = DiscreteSlidingModeController(mode, S, K_lin, K_ref, c_sw, phi, tuple(reduced), tuple(integrated),
                                         omega_lqr, Ts, meta={})
    band = Phi + Gam @ ctrl.band_gains()[None, :]  # reduced loop inside the band
    poles = sorted(np.linalg.eigvals(band), key=lambda p: -abs(p))
    return DiscreteSlidingModeController(
        mode, S, K_lin, K_ref, c_sw, phi, tuple(reduced), tuple(integrated), omega_lqr, Ts,
        meta={"SB": SB, "SGamma": SG, "lambda": lam, "q": q_Ts / Ts, "eta": eta, "epsilon": eta / Ts,
              "quasi_sliding_band": eta / (1.0 + lam), "band_rate": lam - eta / phi, "rho": rho,
              "band_poles": poles, "M": M.ravel().tolist(),
              "note": "discrete reaching law (Gao 1995) on the ZOH reduced model, thesis surface"})
