"""Simulation of the chair with unilateral contacts (``models.contact_chair``): smooth motion with a set of
active contacts, a contact lost when its normal force falls to zero, a contact made by a plastic impact
when its gap closes (GAP_SLACK), and the manoeuvre's own events (a tip, a stop, a milestone), located by DOP853
(SciPy ``solve_ivp``) as the hybrid simulator locates lift-off and touchdown.

Which contacts hold is decided as a rigid-contact problem by enumeration (a terrain has at most three
or four contacts touching at once): after an impact, or a lost contact, the largest set of the touching contacts
whose normal forces are ≥ 0 while every touching contact left out separates (its gap's acceleration
≥ 0) (``settle``); at an impact, the set holding the new contact whose normal impulses are ≥ 0 while
every touching contact left out separates (its gap's rate ≥ 0) (``collide``), then, among those and the
contacts it left at a zero rate, the set that holds (``settle``). A run that has
``max_events`` contact events ends as "chatter" (an impact repeated without end is a modelling limit,
not a verdict).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wheeliekit.models.contact_chair import FREE_STATES, ContactChair

Torque = Callable[[float, np.ndarray], float]  # τ = torque(t, y) [N·m], y the state (FREE_STATES)
TOLERANCE = 1e-9
"""|gap| [m] and |rate| [m/s] below which a contact counts as touching; forces [N] and impulses [N·s]
down to −TOLERANCE·1e3 count as ≥ 0."""
SETTLE_SPEED = 1e-3
"""After an impact, a touching contact whose gap opens or closes slower than this [m/s] is stopped with
the contacts held (``merge_slow``): without it a rear wheel and a caster landing together take turns in
impacts without end (each landing of this chair lifts the other contact a little)."""
GAP_SLACK = 1e-7
"""A contact that is not held is made when its gap falls GAP_SLACK [m] below the least of 0 and its gap
at the start of the stretch: a contact left touching (a caster in the corner of the ground and the
block's edge, or lost at zero gap) starts its next stretch at a gap of about 0, which a root of the gap
itself would miss."""

EVENT_COLUMNS = {
    "t": ("s", "when"), "kind": ("-", "impact, lost, or the name of a watch that fired"),
    "detail": ("-", "the contacts after an impact, the contact lost, or the contacts when a watch fired"),
    "y_before": ("FREE_STATES", "an impact's state just before it (None otherwise)"),
    "y_after": ("FREE_STATES", "an impact's state just after it (None otherwise)"),
}
"""The columns of ``ContactRun.events``: name → (unit, meaning)."""


@dataclass(frozen=True)
class Watch:
    """A manoeuvre's event, called ``name``: ``fn(t, y, active)`` crossing zero in ``direction`` (+1 rising,
    −1 falling, 0 either) ends the run (``stop``) or calls the run's ``on_event``."""

    name: str
    fn: Callable
    direction: int = 0
    stop: bool = True


@dataclass(frozen=True)
class ContactOptions:
    """Integration settings (SI)."""

    rtol: float = 1e-9
    """Relative tolerance of DOP853 [-]."""
    atol: float = 1e-11
    """Absolute tolerance, in the states' units."""
    max_step: float = 0.005
    """Largest step [s]."""
    sample_dt: float = 0.002
    """Time between output samples [s]."""
    max_events: int = 200
    """Contact events after which the run ends as "chatter" [-]."""


@dataclass(frozen=True)
class ContactRun:
    """One run of ``simulate_contacts``. ``frame``: samples (t, the state, tau, the active contacts
    joined by "+", each contact's normal force [N] (NaN when not touching), energy [J], caster_x,
    caster_y [m], each contact's gap [m] as ``gap_<contact>``, > 0 apart). ``events``: (t [s], kind, detail) rows: impacts ("impact", the contacts after it),
    contacts lost ("lost", the contact) and the watches that fired. ``end``: the watch that stopped it,
    "chatter" or "end" (t_end reached); ``t_end`` [s]; ``y`` the final state; ``active`` its contacts."""

    frame: pd.DataFrame = field(repr=False)
    events: pd.DataFrame = field(repr=False)
    end: str
    t_end: float
    y: np.ndarray = field(repr=False)
    active: tuple


def _subsets(items, required=()):
    """Every subset of ``items`` holding ``required``, largest first."""
    rest = [i for i in items if i not in required]
    for k in range(len(rest), -1, -1):
        for combo in itertools.combinations(rest, k):
            yield tuple(i for i in items if i in required or i in combo)


def _largest_consistent(chair: ContactChair, s, candidates, required, trial):
    """(active, result) for the largest subset ``active`` of ``candidates`` holding ``required`` whose rows
    are independent at the ContactState ``s`` and whose ``trial(active, out)`` — (the normal forces or
    impulses of ``active``, the rates [m/s or m/s²] of the candidates ``out`` left out, a result) — has
    none of them below −1e3·TOLERANCE: every held contact pushes, every other one separates. None: no
    subset is."""
    for active in _subsets(tuple(candidates), required):
        if not chair.independent(active, s):
            continue
        normal, rates, result = trial(active, [n for n in candidates if n not in active])
        if len(normal) and min(normal) < -1e3 * TOLERANCE:
            continue
        if all(rate >= -1e3 * TOLERANCE for rate in rates):
            return active, result
    return None


def touching(chair: ContactChair, y, valid) -> list[str]:
    """The contacts of ``chair`` (a ContactChair; its ``contacts``) whose gap is within TOLERANCE of 0 at
    the state ``y`` and that ``valid(name, state)`` allows."""
    s = chair.evaluate(y)
    return [n for k, n in enumerate(chair.contacts) if abs(s.gaps[k]) < 1e3 * TOLERANCE and valid(n, s)]


def settle(chair: ContactChair, y, candidates, tau: float = 0.0) -> tuple:
    """The contacts of ``chair`` (a ContactChair) that hold at ``y`` among ``candidates`` (touching, not
    closing) under ``tau`` [N·m]:
    the largest set whose normal forces are ≥ 0 while each candidate left out separates (a set whose
    rows are dependent, ``ContactChair.independent``, is passed over)."""
    s = chair.evaluate(y, tau)
    index = chair.contacts.index

    def trial(active, out):
        zdd, lam = chair.solve(y, active, tau, s)
        rates = (s.J[index(n)] @ zdd + s.drift[index(n)] for n in out)
        return (lam[chair.normal_indices(active)] if active else ()), rates, None

    found = _largest_consistent(chair, s, candidates, (), trial)
    return found[0] if found else tuple(candidates)


def collide(chair: ContactChair, y, candidates, new: str):
    """(y⁺, active, P): a plastic impact of ``chair`` (a ContactChair) at ``y`` of the contact ``new`` with
    the others of ``candidates``
    touching: the largest set holding ``new`` whose normal impulses [N·s] are ≥ 0 while each candidate
    left out separates (a set of dependent rows passed over); y⁺ the state after it, P its impulses
    (ContactChair.impact)."""
    y = np.asarray(y, float)
    s = chair.evaluate(y)

    def trial(active, out):
        zd, P = chair.impact(y, active, s)
        return P[chair.normal_indices(active)], (s.J[chair.contacts.index(n)] @ zd for n in out), (zd, P)

    found = _largest_consistent(chair, s, candidates, (new,), trial)
    active, (zd, P) = found if found else (tuple(candidates), chair.impact(y, tuple(candidates), s))
    return np.concatenate([y[:4], zd]), active, P


def _crossed(watch: Watch, before: float, after: float) -> bool:
    """Whether a jump of ``watch``'s value from ``before`` to ``after`` crosses zero in its direction."""
    rising, falling = before < 0.0 <= after, before > 0.0 >= after
    return rising if watch.direction > 0 else falling if watch.direction < 0 else rising or falling


def merge_slow(chair: ContactChair, y, active, valid) -> tuple:
    """(y, active) after an impact of ``chair`` (a ContactChair) at the state ``y`` holding ``active``: the
    touching contacts (``valid(name, state)`` allowing) whose normal rate is below SETTLE_SPEED [m/s] are
    stopped with the held ones by one more plastic impact. Its impulses may pull (each is at most the
    chair's mass times SETTLE_SPEED): the forces of ``settle`` then decide which of them hold."""
    y = np.asarray(y, float)
    s = chair.evaluate(y)
    slow = [n for n in touching(chair, y, valid)
            if n in active or abs(s.J[chair.contacts.index(n)] @ y[4:]) < SETTLE_SPEED]
    if set(slow) <= set(active) or not chair.independent(tuple(slow), s):
        return y, tuple(active)
    zd, _ = chair.impact(y, tuple(slow), s)
    return np.concatenate([y[:4], zd]), tuple(slow)


def _terminal(fn, direction):
    fn.terminal, fn.direction = True, direction
    return fn


def simulate_contacts(chair: ContactChair, y0, active, torque: Torque, t_end: float, watches=(),
                      valid=lambda name, state: True, on_event=None,
                      options: ContactOptions | None = None) -> ContactRun:
    """Run ``chair`` from the state ``y0`` (FREE_STATES) with the contacts ``active`` (names of its contacts)
    under ``torque(t, y)`` [N·m] to ``t_end`` [s] or the first stopping ``watches`` event (Watch).

    ``valid(name, state)``: whether a contact can be made or held at a ContactState (e.g. the casters'
    ground only before the block); ``on_event(name, t, y, active) -> (y, active)``: what a watch that
    does not stop does; ``options``: ContactOptions. A stopping watch also fires when an impact's jump
    of the state takes its value across zero in its direction. Returns a ContactRun."""
    o = options or ContactOptions()
    y, t, active = np.asarray(y0, float).copy(), 0.0, tuple(active)
    grid = np.arange(0.0, float(t_end) + 0.5 * o.sample_dt, o.sample_dt)
    rows, events, count, end = [], [], 0, "end"
    stops = [w for w in watches if w.stop]

    def tau_of(tt, yy):
        return float(torque(tt, yy))

    def record(ts, ys, act):
        for k, tk in enumerate(ts):
            yk = ys[:, k]
            tau = tau_of(tk, yk)
            s = chair.evaluate(yk, tau)
            _, lam = chair.solve(yk, act, tau, s)
            normals = dict(zip(act, lam[chair.normal_indices(act)])) if act else {}
            rows.append((tk, *yk, tau, "+".join(act), *(normals.get(n, np.nan) for n in chair.contacts), s.energy,
                         *s.points[2], *s.gaps))

    while t < t_end and count <= o.max_events:
        act = active

        def rhs(tt, yy):
            zdd, _ = chair.solve(yy, act, tau_of(tt, yy))
            return np.concatenate([yy[4:], zdd])

        fns, kinds = [], []
        for name in act:
            k = chair.normal_indices(act)[act.index(name)]
            fns.append(_terminal(lambda tt, yy, k=k: float(chair.solve(yy, act, tau_of(tt, yy))[1][k]), -1))
            kinds.append(("lost", name))
        start = chair.evaluate(y).gaps
        for k, name in enumerate(chair.contacts):
            if name in act:
                continue

            def gap(tt, yy, k=k, name=name, floor=min(0.0, float(start[k])) - GAP_SLACK):
                s = chair.evaluate(yy)
                return float(s.gaps[k]) - floor if valid(name, s) else 1.0
            fns.append(_terminal(gap, -1))
            kinds.append(("gap", name))
        for w in watches:
            fns.append(_terminal(lambda tt, yy, w=w: float(w.fn(tt, yy, act)), w.direction))
            kinds.append(("watch", w))
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", events=fns, dense_output=True, rtol=o.rtol,
                        atol=o.atol, max_step=o.max_step)
        inside = grid[(grid >= t) & (grid < sol.t[-1])]
        if inside.size:
            record(inside, sol.sol(inside), act)
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        record([t], y[:, None], act)
        fired = [i for i, te in enumerate(sol.t_events) if te.size]
        if not fired:
            break
        kind, what = kinds[fired[0]]
        if kind == "watch":
            events.append((t, what.name, "+".join(act), None, None))
            if what.stop:
                end = what.name
                break
            y, active = on_event(what.name, t, y, act) if on_event else (y, act)
            continue
        count += 1
        if kind == "lost":
            events.append((t, "lost", what, None, None))
            candidates = [n for n in act if n != what]
            active = settle(chair, y, candidates, tau_of(t, y))
        else:
            candidates = touching(chair, y, valid)
            if what not in candidates:
                candidates.append(what)
            before, y_before = [w.fn(t, y, act) for w in stops], y.copy()
            y, active, _ = collide(chair, y, candidates, what)
            y, active = merge_slow(chair, y, active, valid)
            # a touching contact the impact left out at a zero rate may still be pressed: settle decides
            rates = chair.evaluate(y).J @ y[4:]
            resting = [n for n in touching(chair, y, valid)
                       if n not in active and abs(rates[chair.contacts.index(n)]) < 1e3 * TOLERANCE]
            active = settle(chair, y, [n for n in chair.contacts if n in active or n in resting], tau_of(t, y))
            events.append((t, "impact", "+".join(active), y_before, y.copy()))
            crossed = [w for w, b in zip(stops, before) if _crossed(w, b, w.fn(t, y, active))]
            if crossed:  # the impact itself took the state across a stopping watch
                events.append((t, crossed[0].name, "+".join(active), None, None))
                end = crossed[0].name
                record([t], y[:, None], active)
                break
    else:
        if count > o.max_events:
            end = "chatter"
    columns = ["t", *FREE_STATES, "tau", "active", *(f"N_{n}" for n in chair.contacts), "energy", "caster_x",
               "caster_y", *(f"gap_{n}" for n in chair.contacts)]
    frame = pd.DataFrame(rows, columns=columns).sort_values("t", kind="stable").reset_index(drop=True)
    return ContactRun(frame, pd.DataFrame(events, columns=list(EVENT_COLUMNS)), end, t, y, tuple(active))
