"""The seed-000 chair in free planar coordinates with unilateral contacts: the rear wheels and the casters
each touching the ground or an edge, written once as CasADi functions, for manoeuvres whose contacts
change in ways the phase models (``models.wheelie`` phases 1 and 2, ``models.forward_tip`` phase 3) do
not chain, such as the casters meeting a block.

Model. The same two bodies as phases 1–3: the upper body with the frame (mass Mc, inertia Jc about its
centre of mass, l from the rear axle at φ from the ground's normal, φ > 0 forward) and the rear wheels
(mass Mr, inertia JR about their axle, radius R, absolute angle θ, θ > 0 rolling forward); massless
free casters of radius r_c whose axle is rigid on the frame (``caster_position``). The motor torque τ
acts between frame and wheels (+τ on θ, −τ on φ). Rigid tyres; no rolling resistance or drag (f_w and
the drag factor are not used: every contact force is workless, so the energy is conserved with τ = 0,
a test). The ground's frame: x along the slope α (+ uphill ahead), y normal to it; gravity
−g·(sin α, cos α).

Coordinates z = (x_r, y_r, φ, θ) [m, m, rad, rad]: the rear axle, the frame angle, the wheels' angle;
the state is (z, ż). Positions, with the frame pitched nose up by a = φ0 − φ:

    upper body   u = (x_r + l·sin φ, y_r + l·cos φ)
    caster axle  c = (x_r + L·cos a − (r_c − R)·sin a,  y_r + L·sin a + (r_c − R)·cos a)

    T = ½·Mr·|ṙ|² + ½·JR·θ̇² + ½·Mc·|u̇|² + ½·Jc·φ̇²,   V = g·cos α·(Mr·y_r + Mc·u_y) + g·sin α·(Mr·x_r + Mc·u_x)

and Lagrange's equations M(z)·z̈ = F(z, ż, τ) + Jᵀ·λ, F = Q − ∂V/∂z + ∂T/∂z − (∂(∂T/∂ż)/∂z)·ż,
Q = (0, 0, −τ, τ).

Contacts (CONTACTS), each a gap g_k(z) ≥ 0 and, while touching, a normal force λ_k ≥ 0 along ∂g_k/∂z:

- ``rear``: the rear wheels on the ground, g = y_r − R, rolling without slip: the lowest point's
  velocity along the ground ẋ_r − R·θ̇ = 0 (a second, tangential row; its force, the traction, has any
  sign);
- ``caster_ground``: the casters on the ground before the block, g = c_y − r_c;
- ``caster_edge``: the casters on the block's edge E = (x_E, h), g = |c − E| − r_c (the edge pushes
  along E → c: a free caster takes no force along its rim, so it rolls about the edge — the pivot at the
  block's edge);
- ``caster_top``: the casters on the block's top, g = c_y − (h + r_c), once c_x ≥ x_E;
- ``rear_edge``: the rear wheels reaching the block's edge, g = |r − E| − R (a gap only: the runs
  that use this model end there).

Other terrains (``Terrain``, ``terrain_model``): any list of named contacts, each a wheel (the rear
wheels, radius R, or the casters, r_c) on a shape — a ``line`` (through (x, y) at ``angle`` to the
ground), a ``point`` (an edge) or a ``corner`` (the convex quadrant x ≤ x₀, y ≤ y₀: the upper level of a
step with its edge and the face below it, one contact whose distance is C¹ across the edge). Its gap is
the wheel's centre's distance to the shape less the radius; n is the unit vector from the centre to the
nearest point P = centre + ρ·n. A rolling contact (rear wheels only: the casters are massless and free)
adds the row of the rear wheels' material point at P, whose velocity is ṙ + θ̇·R·(n_y, −n_x) (θ̇ > 0
rolling forward): its part along the tangent t = (−n_y, n_x) is t·ṙ − R·θ̇ = 0. On the ground (n = (0, −1))
that is ẋ_r − R·θ̇ (a test: a point below the axle gives the line's row). The block is such a terrain
(``block_terrain``), the step down another (``step_terrain``).

With the active set S, z̈ and λ solve M·z̈ − J_Sᵀ·λ = F, J_S·z̈ = −J̇_S·ż (``ContactChair.solve`` adds a
Baumgarte term for the drift of a long integration). An impact at a closing gap is plastic: M·Δż = J_Sᵀ·P,
J_S·ż⁺ = 0 (``ContactChair.impact``). With S = {rear, caster_ground} this is phase 1 (eq 19), with
{rear} phase 2 (eqs 34/38), with {caster_ground} the forward-tipping phase 3, and the impact of phase 2's
casters on the ground is ``caster_impact``: all tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from wheeliekit.models.caster_geometry import caster_position
from wheeliekit.models.composition import PARAM_NAMES, by_name

FREE_STATES = ("x_r", "y_r", "phi", "theta", "dx_r", "dy_r", "dphi", "dtheta")
"""The state (z, ż) in order: x_r [m], y_r [m], φ [rad], θ [rad] and their rates [m/s, m/s, rad/s, rad/s]."""
CONTACTS = ("rear", "caster_ground", "caster_edge", "caster_top", "rear_edge")
"""The contacts, in the order of the gap and force vectors (module docstring)."""
ROLLING = ("rear",)
"""The contacts that roll without slip (a tangential row besides the normal one)."""
GEOMETRY_ARGS = ("phi0", "L", "r_c", "x_E", "h")
"""The ``geometry`` argument, in order: φ0 [rad], the wheelbase L [m], the caster radius r_c [m], the
block's edge x_E [m] along the ground (from the rear axle's start) and its height h [m]."""


def _points(P, z, geometry):
    """(rear axle, upper body, caster axle) [m] at z; each a 2-vector along and normal to the ground."""
    phi0, L, r_c = geometry[0], geometry[1], geometry[2]
    xr, yr, phi = z[0], z[1], z[2]
    dx, dy = caster_position(phi, ca.SX(0), phi0, P["R"], L, r_c)  # from the axle at (0, R)
    rear = ca.vertcat(xr, yr)
    upper = ca.vertcat(xr + P["l"] * ca.sin(phi), yr + P["l"] * ca.cos(phi))
    caster = ca.vertcat(xr + dx, yr + dy - P["R"])
    return rear, upper, caster


SHAPES = ("line", "point", "corner")
"""The shapes a wheel can touch (module docstring): a line, a point (an edge), a corner (a step's upper
level: its top, its edge and the face below, one convex quadrant)."""
WHEELS = ("rear", "caster")
"""The wheels: the rear wheels (radius R, rolling or not) and the casters (radius r_c, free)."""


@dataclass(frozen=True)
class Contact:
    """One contact of a terrain, called ``name`` (the simulator's and its samples' N_<name>): ``wheel``
    (WHEELS) on ``shape`` (SHAPES) at (``x``, ``y``) [m] along and normal to the ground (a line's point, the
    edge, the corner's edge), a line's ``angle`` [rad] to the ground; ``rolling``: the rear wheels roll on
    it without slip (a tangential row)."""

    name: str
    wheel: str
    shape: str
    x: float = 0.0
    y: float = 0.0
    angle: float = 0.0
    rolling: bool = False

    def __post_init__(self):
        if self.wheel not in WHEELS or self.shape not in SHAPES:
            raise ValueError(f"contact {self.name!r}: wheel {self.wheel!r} or shape {self.shape!r} not known")
        if self.rolling and self.wheel != "rear":
            raise ValueError(f"contact {self.name!r}: only the rear wheels roll without slip (free casters)")


@dataclass(frozen=True)
class Terrain:
    """The contacts a chair can make (Contact, names distinct), in the order of the gap and force vectors;
    the rolling rows follow the normal rows in the same order."""

    contacts: tuple

    @property
    def names(self) -> tuple:
        """The contacts' names, in order."""
        return tuple(c.name for c in self.contacts)

    @property
    def rolling(self) -> tuple:
        """The names of the contacts that roll without slip, in order."""
        return tuple(c.name for c in self.contacts if c.rolling)

    @property
    def kinds(self) -> tuple:
        """(wheel, shape, rolling) of each contact: what ``terrain_model`` is built for."""
        return tuple((c.wheel, c.shape, c.rolling) for c in self.contacts)

    @property
    def values(self) -> list:
        """(x [m], y [m], angle [rad]) of each contact, flat: ``terrain_model``'s ``terrain`` argument."""
        return [float(v) for c in self.contacts for v in (c.x, c.y, c.angle)]


def block_terrain(x_E: float, h: float) -> Terrain:
    """The downhill block's contacts (CONTACTS, module docstring): the ground y = 0, the block's edge
    (``x_E``, ``h``) [m] and its top y = ``h``."""
    return Terrain((Contact("rear", "rear", "line", rolling=True), Contact("caster_ground", "caster", "line"),
                    Contact("caster_edge", "caster", "point", x_E, h), Contact("caster_top", "caster", "line", 0.0, h),
                    Contact("rear_edge", "rear", "point", x_E, h)))


STEP_CONTACTS = ("rear_upper", "rear_lower", "caster_upper", "caster_lower")
"""The step down's contacts (``step_terrain``): each wheel on the upper level (its ground, its edge and the
face below, a corner) and on the lower ground."""


def step_terrain(x_S: float, depth: float) -> Terrain:
    """A step down at ``x_S`` [m] along the ground, ``depth`` [m] deep (STEP_CONTACTS): the upper level
    x ≤ x_S, y ≤ 0 as a corner with its edge at (x_S, 0) — the rear wheels roll on its ground and about
    its edge without slip, the casters free — and the lower ground y = −depth."""
    d = -float(depth)
    return Terrain((Contact("rear_upper", "rear", "corner", x_S, 0.0, rolling=True),
                    Contact("rear_lower", "rear", "line", 0.0, d, rolling=True),
                    Contact("caster_upper", "caster", "corner", x_S, 0.0),
                    Contact("caster_lower", "caster", "line", 0.0, d)))


def _distance(shape, q, x0, y0, angle):
    """(distance [m], n): the distance of the point ``q`` from the ``shape`` at (x0, y0) (a line at
    ``angle``) and the unit vector from q to the shape's nearest point."""
    if shape == "line":
        normal = ca.vertcat(-ca.sin(angle), ca.cos(angle))
        return ca.dot(normal, q - ca.vertcat(x0, y0)), -normal
    if shape == "point":
        d = q - ca.vertcat(x0, y0)
        dist = ca.norm_2(d)
        return dist, -d / dist
    dx, dy = q[0] - x0, q[1] - y0  # corner: above its top, beyond its edge, or beside its face
    r = ca.sqrt(dx ** 2 + dy ** 2)
    dist = ca.if_else(dx <= 0, dy, ca.if_else(dy >= 0, r, dx))
    nx = ca.if_else(dx <= 0, 0, ca.if_else(dy >= 0, -dx / r, -1))
    ny = ca.if_else(dx <= 0, -1, ca.if_else(dy >= 0, -dy / r, 0))
    return dist, ca.vertcat(nx, ny)


@lru_cache(maxsize=None)
def terrain_model(kinds: tuple) -> ca.Function:
    """(M, F, gaps, J, drift, E, points) = f(z, ż, τ, p, geometry, terrain): everything the contact
    simulator needs at one state of the chair on a terrain whose contacts are of ``kinds``
    (``Terrain.kinds``; module docstring).

    z, ż as in FREE_STATES; τ [N·m]; p the body's parameter vector (PARAM_NAMES); ``geometry`` (φ0 [rad],
    L [m], r_c [m]); ``terrain`` the contacts' places (``Terrain.values``). Outputs: M (4×4) the mass
    matrix [kg, kg·m, kg·m²]; F (4) the generalised forces and velocity terms; gaps, one per contact [m];
    J their normal rows ∂g_k/∂z, then the rolling rows t·ṙ − R·θ̇ of the rolling contacts; drift J̇·ż for
    every row, so that a row's acceleration is J·z̈ + drift; E the energy T + V [J]; points (6) the rear
    axle, the upper body's centre of mass and the caster axle [m]."""
    n = len(kinds)
    z, zd = ca.SX.sym("z", 4), ca.SX.sym("zd", 4)
    u, p = ca.SX.sym("tau"), ca.SX.sym("p", len(PARAM_NAMES))
    geometry, terrain = ca.SX.sym("geometry", 3), ca.SX.sym("terrain", 3 * n)
    P = by_name(p)
    rear, upper, caster = _points(P, z, geometry)
    vr, vu = ca.jtimes(rear, z, zd), ca.jtimes(upper, z, zd)
    T = (0.5 * P["Mr"] * ca.dot(vr, vr) + 0.5 * P["JR"] * zd[3] ** 2 + 0.5 * P["Mc"] * ca.dot(vu, vu)
         + 0.5 * P["Jc"] * zd[2] ** 2)
    slope, g = P["slope"], P["g"]
    V = (g * ca.cos(slope) * (P["Mr"] * rear[1] + P["Mc"] * upper[1])
         + g * ca.sin(slope) * (P["Mr"] * rear[0] + P["Mc"] * upper[0]))
    dT = ca.gradient(T, zd)
    M = ca.jacobian(dT, zd)
    Q = ca.vertcat(0, 0, -u, u)
    F = Q - ca.gradient(V, z) + ca.gradient(T, z) - ca.jacobian(dT, z) @ zd
    gaps, rolling = [], []
    for k, (wheel, shape, rolls) in enumerate(kinds):
        centre, radius = (rear, P["R"]) if wheel == "rear" else (caster, geometry[2])
        dist, normal = _distance(shape, centre, terrain[3 * k], terrain[3 * k + 1], terrain[3 * k + 2])
        gaps.append(dist - radius)
        if rolls:  # the material point at P = r + R·n: its velocity along t = (−n_y, n_x) is t·ṙ − R·θ̇
            rolling.append(ca.horzcat(-normal[1], normal[0], 0, -P["R"]))
    gaps = ca.vertcat(*gaps)
    J_normal = ca.jacobian(gaps, z)
    J = ca.vertcat(J_normal, *rolling)
    drift = ca.jtimes(J @ zd, z, zd)
    points = ca.vertcat(rear, upper, caster)
    return ca.Function("terrain_chair", [z, zd, u, p, geometry, terrain], [M, F, gaps, J, drift, T + V, points],
                       ["z", "zd", "tau", "p", "geometry", "terrain"],
                       ["M", "F", "gaps", "J", "drift", "E", "points"])


@lru_cache(maxsize=None)
def _flat_model(kinds: tuple) -> ca.Function:
    """``terrain_model(kinds)`` with its outputs in one column (M, J column-major): one conversion a call."""
    f = terrain_model(kinds)
    args = [ca.SX.sym(f.name_in(i), f.size_in(i)) for i in range(f.n_in())]
    return ca.Function("terrain_chair_flat", args, [ca.vertcat(*(ca.vec(v) for v in f(*args)))])


def _rows(active, names=CONTACTS, rolling=ROLLING) -> list[int]:
    """The rows of J of the contacts ``active`` among ``names`` (those of ``rolling`` roll): each one's
    normal row, and its rolling row after it."""
    rows = []
    for name in active:
        rows.append(names.index(name))
        if name in rolling:
            rows.append(len(names) + rolling.index(name))
    return rows


def _kkt(M, J) -> np.ndarray:
    """The constrained system's matrix [[M, −Jᵀ], [J, 0]]."""
    n = len(J)
    kkt = np.zeros((4 + n, 4 + n))
    kkt[:4, :4], kkt[:4, 4:], kkt[4:, :4] = M, -J.T, J
    return kkt


@dataclass(frozen=True)
class ContactState:
    """The contact model evaluated at one state (SI; ``ContactChair.evaluate``)."""

    M: np.ndarray
    """Mass matrix (4×4)."""
    F: np.ndarray
    """Generalised forces and velocity terms (4)."""
    gaps: np.ndarray
    """g_k [m] in the chair's contacts' order."""
    J: np.ndarray
    """Normal rows, then the rolling rows ((contacts + rolling)×4)."""
    drift: np.ndarray
    """J̇·ż (one per row of J)."""
    energy: float
    """T + V [J]."""
    points: np.ndarray
    """Rear axle, upper body's centre of mass, caster axle [m] (3×2)."""


class ContactChair:
    """One chair on one terrain: ``terrain_model`` with its parameters bound, and the solves of the
    constrained dynamics and of plastic impacts for a set of active contacts.

    ``p``: the body's parameter vector (PARAM_NAMES); ``geometry``: GEOMETRY_ARGS (the block's), or with
    ``terrain`` (a Terrain) its first three, (φ0, L, r_c); ``baumgarte`` [1/s]: the rate at which a drift
    of an active gap is pulled back (J·z̈ + drift = −2β·ġ − β²·g; 0: none). ``contacts``: the terrain's
    names (CONTACTS for the block)."""

    def __init__(self, p, geometry, baumgarte: float = 20.0, terrain: Terrain | None = None):
        self.p, self.geometry = list(p), [float(v) for v in geometry]
        self.beta = float(baumgarte)
        self.terrain = terrain or block_terrain(self.geometry[3], self.geometry[4])
        self.contacts, self.rolling = self.terrain.names, self.terrain.rolling
        self.model = terrain_model(self.terrain.kinds)
        self._flat = _flat_model(self.terrain.kinds)
        self._values = self.terrain.values
        self._fixed = (ca.DM(self.p), ca.DM(self.geometry[:3]), ca.DM(self._values))
        self._last = (None, None)

    def evaluate(self, y, tau: float = 0.0) -> ContactState:
        """The model at the state ``y`` = (z, ż) (FREE_STATES) with the motor torque ``tau`` [N·m] (the last
        state's evaluation is kept: the simulator's events ask for it again)."""
        y = np.asarray(y, float)
        key = (y.tobytes(), float(tau))
        if self._last[0] == key:
            return self._last[1]
        out = self._flat(y[:4], y[4:], tau, *self._fixed).full().ravel()
        n, m = len(self.contacts), len(self.contacts) + len(self.rolling)
        a, b, c = 20 + n, 20 + n + 4 * m, 20 + n + 5 * m
        state = ContactState(out[:16].reshape(4, 4, order="F"), out[16:20], out[20:a], out[a:b].reshape(m, 4, order="F"),
                             out[b:c], float(out[c]), out[c + 1:c + 7].reshape(3, 2))
        self._last = (key, state)
        return state

    def rows(self, active) -> list[int]:
        """The rows of J of the contacts ``active``: each one's normal row, then its rolling row."""
        return _rows(active, self.contacts, self.rolling)

    def normal_indices(self, active) -> list[int]:
        """The positions of the normal forces in ``solve``/``impact``'s force vector for ``active``."""
        return normal_indices(active, self.rolling)

    def independent(self, active, state: ContactState) -> bool:
        """Whether the rows of ``active`` at ``state`` are independent (a wheel held without slip at two
        points at once is not: the set cannot be solved, it is over-constrained)."""
        rows = self.rows(active)
        return not rows or np.linalg.matrix_rank(state.J[rows], tol=1e-9) == len(rows)

    def solve(self, y, active, tau: float = 0.0, state: ContactState | None = None):
        """(z̈, λ): the accelerations [m/s², rad/s²] and the active rows' forces [N] (normal forces, and
        the rear wheels' traction along their surface after their normal force) with the contacts
        ``active`` (names of ``contacts``) held, at the state ``y`` under ``tau`` [N·m]."""
        s = state or self.evaluate(y, tau)
        rows = self.rows(active)
        if not rows:
            return np.linalg.solve(s.M, s.F), np.zeros(0)
        J = s.J[rows]
        zd = np.asarray(y, float)[4:]
        rate = J @ zd
        target = -s.drift[rows] - 2.0 * self.beta * rate
        normal = [i for i, r in enumerate(rows) if r < len(self.contacts)]
        target[normal] -= self.beta ** 2 * s.gaps[[rows[i] for i in normal]]
        sol = np.linalg.solve(_kkt(s.M, J), np.concatenate([s.F, target]))
        return sol[:4], sol[4:]

    def impact(self, y, active, state: ContactState | None = None):
        """(ż⁺, P): a plastic impact at the state ``y`` that stops the contacts ``active`` (their normal and
        rolling rows): M·(ż⁺ − ż⁻) = J_Sᵀ·P, J_S·ż⁺ = 0; P [N·s] the rows' impulses (normal ≥ 0 for a
        consistent impact)."""
        s = state or self.evaluate(y)
        rows = self.rows(active)
        zd = np.asarray(y, float)[4:]
        if not rows:
            return zd.copy(), np.zeros(0)
        J = s.J[rows]
        n = len(rows)
        sol = np.linalg.solve(_kkt(s.M, J), np.concatenate([s.M @ zd, np.zeros(n)]))
        return sol[:4], sol[4:]


def normal_indices(active, rolling=ROLLING) -> list[int]:
    """The positions, in the force vector of ``ContactChair.solve``/``impact`` for ``active``, of the normal
    forces (the rolling rows left out), in the order of ``active``; ``rolling``: the contacts that roll
    (the block's ROLLING by default)."""
    out, k = [], 0
    for name in active:
        out.append(k)
        k += 2 if name in rolling else 1
    return out


def four_wheels_state(body, x_r: float, speed: float) -> np.ndarray:
    """(z, ż) of the chair ``body`` (a WheelieBody) on four wheels, rolling at ``speed`` [m/s] with its rear
    axle at ``x_r`` [m] along the ground: y_r = R, φ = φ0, θ = x_r/R, ẋ_r = speed, θ̇ = speed/R (the casters
    on the ground by the frame's geometry)."""
    R = body.R
    return np.array([x_r, R, body.phi0, x_r / R, speed, 0.0, 0.0, speed / R], float)
