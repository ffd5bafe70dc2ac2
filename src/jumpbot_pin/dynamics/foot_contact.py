"""The floor's two contact points (foot tip, heel) and the joints' hard stops: modes, forces and impacts.

Everything is written in the air model's coordinates q = (q1 … q6). The foot's pose in the plane is
(q1, q2, q3): the tip at (q1, q2), the foot turned by q3. The heel is fixed to the foot:

    p_heel = (q1, q2) + r(q3),   r(q3) = R(q3) r0,   R(θ) = [[cos θ, −sin θ], [sin θ, cos θ]]  (x, z)

with r0 the heel seen from the tip at q3 = 0 (from the URDF). Its velocity rows and drift, exactly:

    J_heel = [[1, 0, −r_z, 0, 0, 0], [0, 1, r_x, 0, 0, 0]],   γ_heel = J̇ q̇ = −r q̇3²
    J_tip  = [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]],         γ_tip = 0
    a stop on coordinate k:  e_k,  γ = 0

**Contact modes.** Each point is ``off``, ``stick`` (both rows held), or sliding (``slide_forward``: slipping
towards +x; ``slide_back``): its normal row is held and its tangential force is on the friction cone's edge,
F_x = −μ s F_z (s = ±1 the slip direction). A mode also lists the engaged joint stops. With both points down
the foot lies flat (r_z = 0): the heel's x row equals the tip's, so "both stick" holds the three independent
rows tip x, tip z, heel z — the split of F_x between the points is not determined, and is reported in
proportion to their normal forces (the cone is checked on the sum). A flat foot slides as one body.

**One solve for forces and impulses.** With M⁻¹ = H⁻¹ (``pin.computeMinverse``), the held rows J (m, 6) and
their force directions W (m, 6) (W = J for held rows; W = J_z − μ s J_x for a sliding point's normal row),

    λ = −(J M⁻¹ Wᵀ)⁻¹ (J b + c),   result = b + M⁻¹ Wᵀ λ

gives accelerations and forces (b = ABA(q, q̇, τ), the free acceleration; c = γ), or velocities after a
plastic impact and impulses (b = q̇⁻; c = 0): Eq. (2) with the stacked rows of the mode.

**Signorini and Coulomb.** A mode is *consistent* when: every held normal force (impulse) is ≥ 0; a sticking
point's |F_x| ≤ μ F_z; a sliding point's tangential acceleration (velocity after an impact) does not oppose
its slip direction; a point on the floor that is ``off`` does not accelerate (move) into it; an engaged stop
pushes the joint inwards only; a stop that is free does not let the joint move (accelerate) out of its range.
(A point already slipping slides the way it moves, whatever its deceleration.)
:meth:`FloorContacts.select` tries the modes allowed by the state in a fixed order and returns the first
consistent one, or, when none is, the least violating (reported with its violation). The order: fewest
constraints released first (every touching point and every stop at its limit held), then stick before
slide before off; so a constraint is let go only when every mode holding it (and all the others the state
allows) breaks a condition — in a frictionless problem exactly when its held force has the wrong sign.

**The active set and the Zeno cut-off.** Every constraint that touches geometrically (a point within
``GAP_TOLERANCE`` of the floor, a joint within it of its stop) is in the set of a switch, whatever its
velocity. :meth:`FloorContacts.persist` projects the velocity, with the mass metric, onto the rows of that
set that separate (or approach) slower than ``ZENO_VELOCITY``: those contacts are made persistent instead of
being let go with a speed too small to leave the gap tolerance (which would start an accumulation of ever
smaller impacts, each one releasing the constraint the previous one had held).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin

from ..checks import as_coordinates, as_vector, is_real
from ..errors import InvalidArgumentError, SimulationError
from .contact import metric_projection
from .contact_mode import (
    FORCE_TOLERANCE,
    GAP_TOLERANCE,
    POINTS,
    VELOCITY_TOLERANCE,
    ZENO_VELOCITY,
    ContactMode,
    ContactSolution,
    PointContact,
    Stop,
)
from .phase import Phase

__all__ = [
    "FORCE_TOLERANCE",
    "GAP_TOLERANCE",
    "VELOCITY_TOLERANCE",
    "ZENO_VELOCITY",
    "ContactMode",
    "ContactSolution",
    "PAINLEVE_TOLERANCE",
    "FloorContacts",
    "PointContact",
    "Stop",
    "painleve_measure",
]

#: relative: a principal minor of the sliding rows' Schur complement S of size k at or below
#: PAINLEVE_TOLERANCE × scale^k (scale: the rows' largest normal compliance, 1/kg) counts as ≤ 0. S comes
#: from a Schur complement, whose cancellation leaves round-off ~1e-15 × scale; a compliance under 1e-9 of
#: the rows' own is a normal force of > 1e9 N per m/s² of free acceleration, Painlevé's in all but name.
PAINLEVE_TOLERANCE = 1e-9


def painleve_measure(S: np.ndarray, scale: float) -> float:
    """How far the sliding rows' normal compliance S (k × k, k ≤ 3) is from a P-matrix (0: it is one).

    A P-matrix has every principal minor > 0 (not only the leading ones: with two points sliding,
    S = [[1, 2], [−2, −1]] has leading minors 1 and 3 yet S[1, 1] = −1, and the heel's slide alone is then
    Painlevé's). Every subset of the rows is tested (at most 7 here); a minor of size k at or below
    PAINLEVE_TOLERANCE × scale^k counts as ≤ 0, so an exactly singular S is Painlevé's too.

    Returned: 0 for a P-matrix; else −(the least principal minor), in S's units to the minor's size as
    before, but at least 2 × FORCE_TOLERANCE, so that the mode's violation breaks the consistency tolerance.
    ``scale``: S's scale (the largest |entry| of the rows' block before the other rows are eliminated);
    ≤ 0 or not finite: the largest |entry| of S, or 1.
    """
    S = np.asarray(S, dtype=float)
    n = S.shape[0]
    if n == 0:
        return 0.0
    if not (math.isfinite(scale) and scale > 0.0):
        scale = float(np.max(np.abs(S))) if np.all(np.isfinite(S)) else 0.0
        scale = scale if scale > 0.0 else 1.0
    least, breached = math.inf, False
    for size in range(1, n + 1):
        for subset in itertools.combinations(range(n), size):
            minor = float(np.linalg.det(S[np.ix_(subset, subset)]))
            if not math.isfinite(minor):
                minor = -math.inf  # (a compliance that overflows or is NaN is not trusted to hold)
            least = min(least, minor)
            breached = breached or minor <= PAINLEVE_TOLERANCE * scale**size
    if not breached:
        return 0.0
    return max(-least, 2.0 * FORCE_TOLERANCE)


class FloorContacts:
    """The tip and heel contacts and the joint stops of the robot's air model (data of its own).

    Args:
        air_model: the 6-DOF ``pin.Model`` (tip at (q1, q2), foot angle q3).
        friction_coefficient: μ ≥ 0 of the floor.
        stop_coordinates: indices of q with hard stops at their URDF limits (default ankle, knee, hip).
    """

    def __init__(self, air_model: pin.Model, friction_coefficient: float, stop_coordinates=(3, 4, 5)) -> None:
        if not is_real(friction_coefficient) or not 0.0 <= friction_coefficient < math.inf:
            raise InvalidArgumentError(
                "friction_coefficient", "expected a finite number ≥ 0", friction_coefficient
            )
        self.model = air_model
        self.data = air_model.createData()
        self.mu = float(friction_coefficient)
        self.stop_coordinates = tuple(int(k) for k in stop_coordinates)
        self.lower = np.array(air_model.lowerPositionLimit)
        self.upper = np.array(air_model.upperPositionLimit)
        heel = air_model.frames[air_model.getFrameId("heel")]
        tip = air_model.frames[air_model.getFrameId("foot_tip")]
        q = pin.neutral(air_model)
        pin.framesForwardKinematics(air_model, self.data, q)
        offset = (
            self.data.oMf[air_model.getFrameId("heel")].translation
            - self.data.oMf[air_model.getFrameId("foot_tip")].translation
        )
        if heel.parentJoint != tip.parentJoint:
            raise SimulationError("the heel and the foot tip must both be fixed to the foot", 0.0)
        #: (2,) the heel from the tip at q3 = 0, (x, z), m
        self.r0 = np.array([offset[0], offset[2]])
        #: the foot angle at which the heel is level with the tip (the foot flat), rad
        self.flat_angle = math.atan2(-self.r0[1], self.r0[0]) + math.pi
        if self.flat_angle > math.pi:
            self.flat_angle -= 2.0 * math.pi

    # -- geometry ---------------------------------------------------------------------------------
    def heel_offset(self, q3: float) -> np.ndarray:
        """r(q3) (2,): the heel from the tip, m."""
        c, s = math.cos(q3), math.sin(q3)
        x0, z0 = self.r0
        return np.array([c * x0 - s * z0, s * x0 + c * z0])

    def flat_angle_near(self, q3: float) -> float:
        """The foot angle nearest q3 at which the foot lies flat: ``flat_angle`` + kπ (k odd: upside down)."""
        return self.flat_angle + math.pi * round((q3 - self.flat_angle) / math.pi)

    def heel(self, q: np.ndarray) -> np.ndarray:
        """World (x, z) of the heel, (2,), m."""
        return q[:2] + self.heel_offset(q[2])

    def heel_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """World (ẋ, ż) of the heel, (2,), m/s."""
        rx, rz = self.heel_offset(q[2])
        return np.array([v[0] - rz * v[2], v[1] + rx * v[2]])

    def point_state(self, name: str, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(position (2,), velocity (2,)) of point ``name``."""
        if name == "tip":
            return q[:2].copy(), v[:2].copy()
        return self.heel(q), self.heel_velocity(q, v)

    def rows(self, name: str, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(J (2, 6), γ (2,)): the point's x and z velocity rows and their drift J̇ q̇."""
        jac = np.zeros((2, 6))
        jac[0, 0] = jac[1, 1] = 1.0
        if name == "tip":
            return jac, np.zeros(2)
        rx, rz = self.heel_offset(q[2])
        jac[0, 2], jac[1, 2] = -rz, rx
        return jac, np.array([-rx, -rz]) * v[2] ** 2

    # -- one mode ---------------------------------------------------------------------------------
    def _system(self, mode: ContactMode, q, v, impact: bool):
        """Held rows J, force directions W, drifts c and how λ maps to forces."""
        J, W, c, layout = [], [], [], []
        mu = self.mu
        both = mode.tip.down and mode.heel.down
        for name in POINTS:
            state = mode.point(name)
            if not state.down:
                continue
            jac, drift = self.rows(name, q, v)
            if impact:
                drift = np.zeros(2)
            if state is PointContact.STICK:
                if not (both and name == "heel"):  # flat: the heel's x row is the tip's
                    J.append(jac[0]), W.append(jac[0]), c.append(drift[0]), layout.append((name, "x"))
                J.append(jac[1]), W.append(jac[1]), c.append(drift[1]), layout.append((name, "z"))
            else:
                s = state.slip_direction
                J.append(jac[1]), W.append(jac[1] - mu * s * jac[0]), c.append(drift[1])
                layout.append((name, "z"))
        for stop in mode.stops:
            row = np.zeros(6)
            row[stop.coordinate] = 1.0
            J.append(row), W.append(row), c.append(0.0), layout.append(("stop", stop))
        return np.array(J).reshape(-1, 6), np.array(W).reshape(-1, 6), np.array(c), layout

    def forces(self, mode: ContactMode, q, v, base, minv, *, impact: bool) -> tuple[np.ndarray, ...]:
        """(result (6,), tip (2,), heel (2,), stop forces (k,)) of ``mode`` (no consistency check).

        q, v (6,): the state; minv (6, 6): M⁻¹ at q.

        ``impact=False``: accelerations and forces, base = ABA(q, q̇, τ); ``impact=True``: velocities after a
        plastic impact and impulses, base = q̇⁻.

        Raises:
            SimulationError: the mode's rows are dependent (a singular J M⁻¹ Wᵀ).
        """
        J, W, c, layout = self._system(mode, q, v, impact)
        tip, heel = np.zeros(2), np.zeros(2)
        stop_forces = np.zeros(len(mode.stops))
        if not layout:
            return base.copy(), tip, heel, stop_forces
        minv_wt = minv @ W.T
        try:
            lam = np.linalg.solve(J @ minv_wt, -(J @ base + c))
        except np.linalg.LinAlgError:
            raise SimulationError(
                f"the constraint rows of the contact mode ({mode}) are dependent", 0.0
            ) from None
        result = base + minv_wt @ lam
        k = 0
        points = {"tip": tip, "heel": heel}
        for (owner, what), value in zip(layout, lam.tolist(), strict=True):
            if owner == "stop":
                stop_forces[k] = value
                k += 1
            elif what == "x":
                points[owner][0] = value
            else:
                points[owner][1] = value
                s = mode.point(owner).slip_direction
                if s:
                    points[owner][0] = -self.mu * s * value
        if mode.tip is PointContact.STICK and mode.heel is PointContact.STICK:
            total_x, total_z = tip[0], tip[1] + heel[1]
            share = tip[1] / total_z if total_z > 0.0 else 1.0
            tip[0], heel[0] = total_x * share, total_x * (1.0 - share)
        return result, tip, heel, stop_forces

    def solve(self, mode: ContactMode, q, v, base, minv, *, impact: bool) -> ContactSolution:
        """:meth:`forces` of ``mode`` with its violation of the complementarity conditions."""
        try:
            result, tip, heel, stops = self.forces(mode, q, v, base, minv, impact=impact)
        except SimulationError:
            zero = np.zeros(2)
            return ContactSolution(mode, base.copy(), zero, zero.copy(), np.zeros(len(mode.stops)), math.inf)
        solution = ContactSolution(mode, result, tip, heel, stops)
        violation = self._violation(solution, q, v, impact)
        if not impact:
            violation = max(violation, self.painleve(mode, q, v, minv))
        return ContactSolution(mode, result, tip, heel, stops, violation)

    def slide_is_painleve(self, mode: ContactMode, q: np.ndarray, v: np.ndarray, fx: float) -> bool:
        """Whether the slide that a friction F_x = ``fx`` (N, on the foot) calls for is Painlevé's.

        That slide: ``mode``'s points that are down sliding the way F_x opposes (see :meth:`painleve`).
        """
        slide = PointContact.SLIDE_BACK if fx > 0.0 else PointContact.SLIDE_FORWARD
        states = {name: slide if mode.point(name).down else PointContact.OFF for name in POINTS}
        if not any(state.down for state in states.values()):
            return False
        sliding = ContactMode(states["tip"], states["heel"], mode.stops)
        minv = pin.computeMinverse(self.model, self.data, q)
        return self.painleve(sliding, q, v, minv, from_rest=True) > 0.0

    def painleve(self, mode: ContactMode, q, v, minv, *, from_rest: bool = False) -> float:
        """How far ``mode``'s slide is inside Painlevé's region (0: it is not, or nothing slides; > 0: it is).

        For the normal rows of its sliding points, the Schur complement S of their block in J M⁻¹ Wᵀ (the
        mode's other held rows eliminated): the slide's normal compliance, friction included
        (m kg⁻¹ or 1/(kg m²)). When S is not a P-matrix (one row: S ≤ 0) the slide's normal force,
        λ = −S⁻¹ b, is positive only when the point's free acceleration b leaves the floor: the slide and
        the lift-off are then both solutions (else neither is, and the slip must be stopped by an impulse).
        The slide's solution is the unstable one — a force ~ 1/|S| (7.9 kN in issue 23's campaign) that
        stops the slip within nanoseconds and then reverses it, or a slide from rest accelerating against
        the friction that drives it — and the run lifted off from it a moment later, under its kilonewtons.
        Returned: :func:`painleve_measure` of S (every principal minor tested, relative to the scale of the
        rows' block before the elimination), which the mode's violation includes, so the lift-off (or,
        when there is none, the impact without collision) is taken instead.

        Only points already slipping (faster than ``VELOCITY_TOLERANCE``, the slip an impact left) count:
        a slide from rest has its own check (its tangential acceleration's sign), under which the slides
        of the contact tests (ideal seed 104: a slide that reverses at once and then sticks) are kept.
        ``from_rest``: count every sliding point (the lift-off's ``painleve`` flag).
        """
        sliding = [
            name
            for name in POINTS
            if mode.point(name).slip_direction
            and (from_rest or abs(self.point_state(name, q, v)[1][0]) > VELOCITY_TOLERANCE)
        ]
        if not sliding:
            return 0.0
        J, W, _, layout = self._system(mode, q, v, False)
        rows = [k for k, (owner, what) in enumerate(layout) if owner in sliding and what == "z"]
        rest = [k for k in range(len(layout)) if k not in rows]
        K = J @ minv @ W.T
        S = K[np.ix_(rows, rows)]
        if rest:
            try:
                S = S - K[np.ix_(rows, rest)] @ np.linalg.solve(K[np.ix_(rest, rest)], K[np.ix_(rest, rows)])
            except np.linalg.LinAlgError:
                return 0.0  # (dependent rows: the solve itself reports them)
        scale = float(np.max(np.abs(K[np.ix_(rows, rows)])))
        return painleve_measure(S, scale)

    def _violation(self, sol: ContactSolution, q, v, impact: bool) -> float:
        """max(0, every complementarity condition's breach) for the solution of a mode."""
        mode, mu = sol.mode, self.mu
        worst = 0.0
        both_stick = mode.tip is PointContact.STICK and mode.heel is PointContact.STICK
        for name, force in (("tip", sol.tip_force), ("heel", sol.heel_force)):
            state = mode.point(name)
            if not state.down:
                continue
            worst = max(worst, -force[1])
            if state is PointContact.STICK and not both_stick:
                worst = max(worst, abs(force[0]) - mu * force[1])
            elif state.slip_direction and (
                impact or abs(self.point_state(name, q, v)[1][0]) <= VELOCITY_TOLERANCE
            ):
                # starting to slide (or through an impact): the slip must go the way the friction opposes
                tangential = self._point_rate(name, q, v, sol.result, impact)[0]
                worst = max(worst, -state.slip_direction * tangential)
        if both_stick:
            worst = max(
                worst, abs(sol.tip_force[0] + sol.heel_force[0]) - mu * (sol.tip_force[1] + sol.heel_force[1])
            )
        for name in POINTS:
            if mode.point(name).down or not self.touching(name, q, v, impact):
                continue
            worst = max(worst, -self._point_rate(name, q, v, sol.result, impact)[1])
        for stop, force in zip(mode.stops, sol.stop_forces, strict=True):
            worst = max(worst, stop.bound * force)  # a lower stop pushes up (λ ≥ 0), an upper one down
        engaged = {s.coordinate for s in mode.stops}
        for k in self.stop_coordinates:
            if k in engaged:
                continue
            for bound in self.stops_at(k, q, v, impact):
                worst = max(worst, bound * sol.result[k])
        return worst

    def _point_rate(self, name, q, v, result, impact: bool) -> np.ndarray:
        """The point's (x, z) velocity after an impact, or its acceleration J q̈ + γ."""
        jac, drift = self.rows(name, q, v)
        return jac @ result if impact else jac @ result + drift

    # -- which modes the state allows ---------------------------------------------------------------
    def touching(self, name: str, q: np.ndarray, v: np.ndarray, impact: bool = False) -> bool:
        """The point is on the floor (and, outside an impact, not moving off or into it)."""
        position, velocity = self.point_state(name, q, v)
        if position[1] > GAP_TOLERANCE:
            return False
        return impact or abs(velocity[1]) <= VELOCITY_TOLERANCE

    def stops_at(self, k: int, q: np.ndarray, v: np.ndarray, impact: bool = False) -> list[int]:
        """The bounds (−1, +1) of coordinate k that q sits on or beyond (and, outside an impact, rests at)."""
        out = []
        for bound, limit in ((-1, self.lower[k]), (1, self.upper[k])):
            if bound * (q[k] - limit) >= -GAP_TOLERANCE and (impact or abs(v[k]) <= VELOCITY_TOLERANCE):
                out.append(bound)
        return out

    def candidates(self, q: np.ndarray, v: np.ndarray, impact: bool) -> list[ContactMode]:
        """The modes the state allows, in the order of preference (see the module)."""
        options = {}
        for name in POINTS:
            if not self.touching(name, q, v, impact):
                options[name] = [PointContact.OFF]
                continue
            slip = self.point_state(name, q, v)[1][0]
            if impact or abs(slip) <= VELOCITY_TOLERANCE:
                options[name] = [
                    PointContact.STICK,
                    PointContact.SLIDE_FORWARD,
                    PointContact.SLIDE_BACK,
                    PointContact.OFF,
                ]
            else:
                slide = PointContact.SLIDE_FORWARD if slip > 0.0 else PointContact.SLIDE_BACK
                options[name] = [slide, PointContact.OFF]
        stop_options = []
        for k in self.stop_coordinates:
            for bound in self.stops_at(k, q, v, impact):
                stop_options.append([Stop(k, bound), None])
        modes = []
        for tip, heel in itertools.product(options["tip"], options["heel"]):
            if tip.down and heel.down and tip is not heel:
                continue  # a rigid flat foot sticks or slides as one body
            for stops in itertools.product(*stop_options):
                modes.append(ContactMode(tip, heel, tuple(sorted(s for s in stops if s is not None))))
        touching = {name for name in POINTS if options[name][0] is not PointContact.OFF}

        def released(mode: ContactMode) -> int:
            off = sum(1 for name in touching if not mode.point(name).down)
            return off + len(stop_options) - len(mode.stops)

        modes.sort(key=released)  # (stable: stick before slide before off among as many released)
        return modes

    def persistent_rows(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The rows (m, 6) of the constraints touching at q whose speed |J q̇| is at most ``ZENO_VELOCITY``.

        The normal (z) row of each point within ``GAP_TOLERANCE`` of the floor, e_k for each joint within it
        of a stop (see the module).
        """
        rows = []
        for name in POINTS:
            position, velocity = self.point_state(name, q, v)
            if position[1] <= GAP_TOLERANCE and abs(velocity[1]) <= ZENO_VELOCITY:
                rows.append(self.rows(name, q, v)[0][1])
        for k in self.stop_coordinates:
            for _ in self.stops_at(k, q, v, impact=True):
                if abs(v[k]) <= ZENO_VELOCITY:
                    row = np.zeros(6)
                    row[k] = 1.0
                    rows.append(row)
        return np.array(rows).reshape(-1, 6)

    def persist(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """q̇ (6,) with the slow rows of the active set made persistent (the Zeno cut-off, see the module).

        v projected with the mass metric onto J v = 0 for :meth:`persistent_rows`: an impulse at most the
        rows' effective mass × ``ZENO_VELOCITY``, which never raises the kinetic energy. v itself (a copy)
        when those rows are already at rest.
        """
        rows = self.persistent_rows(q, v)
        if len(rows) == 0 or not np.any(rows @ v):
            return v.copy()
        return metric_projection(pin.computeMinverse(self.model, self.data, q), rows, v)[0]

    def held_rows(self, mode: ContactMode, q: np.ndarray) -> np.ndarray:
        """The independent velocity rows (m, 6) ``mode`` holds at q (a flat foot: tip x, tip z, heel z)."""
        return self._system(mode, q, np.zeros(6), True)[0]

    def select(
        self,
        q: np.ndarray,
        v: np.ndarray,
        free_acceleration: np.ndarray,
        *,
        exclude: ContactMode | None = None,
        phase: Phase | None = None,
        lift: str | None = None,
    ) -> ContactSolution:
        """The consistent mode of the state (q, q̇) whose free acceleration is ABA(q, q̇, τ), and its solve.

        ``exclude``: a mode whose constraint has just been found violated (it is taken again only if no other
        mode is consistent); ``phase``: only the modes of that phase; ``lift``: a point whose normal force has
        just reached zero: the modes where it leaves the floor are tried first (where friction admits both
        a slide and a lift, it lifts). Returns the least violating mode when none is consistent.
        """
        q, v = as_coordinates(q, 6, "q"), as_vector(v, 6, "v")
        free_acceleration = as_vector(free_acceleration, 6, "free_acceleration")
        minv = pin.computeMinverse(self.model, self.data, q)
        modes = self.candidates(q, v, impact=False)
        if lift is not None:
            modes.sort(key=lambda mode: mode.point(lift).down)
        if phase is not None:
            modes = [mode for mode in modes if mode.phase == phase] or modes  # (none of it: every mode)
        return self._first(modes, q, v, free_acceleration, minv, False, exclude)

    def impact(self, q: np.ndarray, v_before: np.ndarray) -> ContactSolution:
        """The plastic impact of the points and stops on which q sits: velocities after it and impulses.

        Modes are tried as in :meth:`select` at the velocity level; a mode whose impact would raise the
        kinetic energy is not consistent.
        """
        q, v_before = as_coordinates(q, 6, "q"), as_vector(v_before, 6, "v_before")
        minv = pin.computeMinverse(self.model, self.data, q)
        return self._first(self.candidates(q, v_before, impact=True), q, v_before, v_before, minv, True, None)

    def _first(self, modes, q, v, base, minv, impact, exclude) -> ContactSolution:
        best = None
        kept = None
        hmat = None
        for mode in modes:
            sol = self.solve(mode, q, v, base, minv, impact=impact)
            if impact and sol.consistent:
                if hmat is None:
                    hmat = np.linalg.inv(minv)
                if sol.result @ hmat @ sol.result > base @ hmat @ base * (1.0 + 1e-12) + 1e-12:
                    sol = ContactSolution(
                        mode, sol.result, sol.tip_force, sol.heel_force, sol.stop_forces, math.inf
                    )
            if sol.consistent:
                if exclude is not None and mode == exclude:
                    kept = sol
                    continue
                return sol
            if best is None or sol.violation < best.violation:
                best = sol
        return kept if kept is not None else best
