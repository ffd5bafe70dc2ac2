"""Contact phases on the air model, and the guards every phase watches for its contacts and stops.

:class:`ContactPhase` is any contact mode (:class:`~jumpbot_pin.dynamics.foot_contact.ContactMode`) other
than free flight and the plain tip hinge (which keep their own models, :mod:`.phases`): the heel hinge,
sliding, the flat foot, and any mode with an engaged joint stop. Its state is the air state
y = (q1 … q6, q̇1 … q̇6) (12,), and

    ẏ = (q̇, q̈),   q̈ = ABA(q, q̇, τ) + M⁻¹ Wᵀ λ,   λ = −(J M⁻¹ Wᵀ)⁻¹ (J ABA(q, q̇, τ) + γ)

with the mode's rows (see :mod:`~jumpbot_pin.dynamics.foot_contact`). After every accepted step the state is
put back on the mode's constraint manifold (``project``): in closed form for the positions (held points on the
floor (z = 0) and at their anchor (sticking), the flat foot at its angle, engaged joints at their stop), by
the mass-metric projection for the velocities, so the constraints do not drift and T never rises.

:class:`ContactGuards` is the one guard family of contacts and stops, laid out from a phase's mode; every
value is > 0 while nothing happens, and each guard's reset is the :class:`~.contact_switch.ContactSwitch`:

    a held point      normal force F_z + ε                             it leaves the floor
    a sticking point  μ F_z − |F_x| + ε (the flat foot: on the sums)   it starts to slide
    a sliding point   s · (its slip velocity)                          it stops sliding (sticks or reverses);
                                                                       latched at 0 when a slide starts
    a free point      its height z                                     it strikes the floor (an impact)
    an engaged stop   the stop's inward force + ε                      the joint leaves the stop
    a free stop       q_k − lower, upper − q_k                         the joint strikes its stop (an impact)

ε = 5 × FORCE_TOLERANCE = 5e-10 N (N m): a force event is located where its condition is broken by ε, so
the floor never pulls by more than that. Heights and stop margins have no offset: the switch puts a point
that touches exactly on the floor (and a joint on its stop), so a point that has just left starts at 0,
latched; if it goes below −ε while latched (it was released with no speed and sinks), it fires.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pinocchio as pin

from ..dynamics.contact import metric_projection
from ..dynamics.contact_mode import GUARD_OFFSET
from ..dynamics.foot_contact import POINTS, ContactMode, FloorContacts, PointContact
from ..dynamics.jumpbot import AIR_JOINTS, Jumpbot
from .actuation import Actuation
from .events import EventKind
from .guards import Guard, GuardFamily
from .phases import HybridPhase

__all__ = ["ContactGuards", "ContactPhase", "EPSILON", "free_acceleration"]

#: the offset of the contact guards (N, m, rad, m/s): ``GUARD_OFFSET``
EPSILON = GUARD_OFFSET


class ContactPhase(HybridPhase):
    """One contact mode on the air model (see the module).

    The anchors of its sticking points (and the flat foot's angle) are set by :meth:`anchor_at` on entry.
    """

    projects = True

    def __init__(
        self,
        robot: Jumpbot,
        actuation: Actuation,
        sampled: bool,
        rtol: float,
        atol: float,
        floor: FloorContacts,
        mode: ContactMode,
    ) -> None:
        super().__init__(robot.air.model, actuation.air_tau, actuation, sampled, rtol, atol)
        self.mode = mode
        self.phase = mode.phase
        self.floor = floor
        self.anchors = {"tip": np.zeros(2), "heel": np.zeros(2)}
        self.foot_angle = floor.flat_angle
        free = self.rhs_held
        model, data = self.model, self.data
        forces, compute_minverse = floor.forces, pin.computeMinverse

        def rhs(t: float, y: np.ndarray) -> np.ndarray:
            dy = free(t, y)
            q, v = y[:6], y[6:]
            dy[6:] = forces(mode, q, v, dy[6:], compute_minverse(model, data, q), impact=False)[0]
            return dy

        self.rhs_held = rhs
        self.stepper.rhs = rhs if sampled else self.rhs_live

    def anchor_at(self, q: np.ndarray) -> None:
        """Record where the sticking points are held (their positions at q)."""
        self.anchors = {"tip": q[:2].copy(), "heel": self.floor.heel(q)}
        self.foot_angle = self.floor.flat_angle_near(q[2])  # (the flat foot's angle, maybe upside down)

    def state_of(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(q, q̇) (12,) put on the mode's constraints (the anchors taken at q)."""
        self.anchor_at(q)
        y = np.concatenate((q, v))
        self.project(y)
        return y

    def air_state(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fresh copies (q (6,), v (6,))."""
        return y[:6].copy(), y[6:].copy()

    def air_q(self, y: np.ndarray) -> np.ndarray:
        """The configuration q (6,), a view of y."""
        return y[:6]

    def project(self, y: np.ndarray) -> None:
        """Put y (12,) on the mode's position and velocity constraints, in place (see the module).

        Positions in closed form; velocities by the mass-metric projection onto the held rows J,
        q̇ ← q̇ − M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹ J q̇, which never raises the kinetic energy (zeroing the held coordinates
        one at a time can raise it by ~1e-6 relative).
        """
        mode, floor = self.mode, self.floor
        q, v = y[:6], y[6:]
        tip, heel = mode.tip, mode.heel
        if tip.down and heel.down:
            q[1], q[2] = 0.0, self.foot_angle
            if tip is PointContact.STICK:
                q[0] = self.anchors["tip"][0]
        elif tip.down:
            q[1] = 0.0
            if tip is PointContact.STICK:
                q[0] = self.anchors["tip"][0]
        elif heel.down:
            rx, rz = floor.heel_offset(q[2])
            q[1] = -rz
            if heel is PointContact.STICK:
                q[0] = self.anchors["heel"][0] - rx
        for stop in mode.stops:
            k = stop.coordinate
            q[k] = floor.upper[k] if stop.bound > 0 else floor.lower[k]
        rows = floor.held_rows(mode, q)
        if len(rows) and np.any(rows @ v):
            minv = pin.computeMinverse(self.model, self.data, q)
            v[:] = metric_projection(minv, rows, v)[0]
        for stop in mode.stops:  # (exactly: the projection leaves them at round-off)
            v[stop.coordinate] = 0.0
        if tip.down:
            v[1] = 0.0
            if heel.down:
                v[2] = 0.0
            if tip is PointContact.STICK:
                v[0] = 0.0

    def contact_forces(self, t: float, y: np.ndarray, dy: np.ndarray | None = None):
        """(tip (2,), heel (2,), stop forces (k,)) of the floor and the stops at y, N (N m)."""
        q, v = y[:6], y[6:]
        minv = pin.computeMinverse(self.model, self.data, q)
        return self.floor.forces(self.mode, q, v, free_acceleration(self, y), minv, impact=False)[1:]


def free_acceleration(phase: HybridPhase, y: np.ndarray) -> np.ndarray:
    """ABA(q, q̇, τ) under the torque the plant applies at y (the held command, enveloped)."""
    n = phase.nq
    q, v = y[:n], y[n:]
    tau = np.zeros(n)
    actuation = phase.actuation
    if actuation.speed_dependent:
        tau[n - 3 :] = actuation.applied(v[n - 3 :].tolist())
    else:
        tau[n - 3 :] = actuation.tau
    return pin.aba(phase.model, phase.data, q, v, tau)


class ContactGuards(GuardFamily):
    """The contact and stop guards of one phase's mode (see the module); resets by ``switch``.

    Args:
        phase: the phase (``mode``, ``air_state``, ``contact_forces``).
        floor: the floor's contacts (geometry, μ, stops).
        switch: the contact switch; called as ``switch(phase, release, t, y, dy, log, …)`` with release False
            (an impact), True (a held contact's condition fails) or a point's name (its normal force).
    """

    needs_derivative = True
    torque_dependent = True
    watches = True

    def __init__(self, phase: HybridPhase, floor: FloorContacts, switch) -> None:
        mode: ContactMode = phase.mode
        self.phase = phase
        self.floor = floor
        self.mu = floor.mu
        release = partial(switch, phase, True)
        impact = partial(switch, phase, False)
        lift = {name: partial(switch, phase, name) for name in POINTS}
        guards, terms = [], []
        both_stick = mode.tip is PointContact.STICK and mode.heel is PointContact.STICK
        for name in POINTS:
            state = mode.point(name)
            if state.down:
                guards.append(Guard(f"{name}.normal", EventKind.LIFTOFF, reset=lift[name]))
                terms.append(("normal", name, 0))
                if state is PointContact.STICK and not both_stick:
                    guards.append(Guard(f"{name}.friction", EventKind.SLIP, reset=release))
                    terms.append(("friction", name, 0))
                elif state.slip_direction:
                    guards.append(Guard(f"{name}.slip", EventKind.STICK, reset=release))
                    terms.append(("slip", name, state.slip_direction))
            else:
                kind = EventKind.TOUCHDOWN if name == "tip" else EventKind.HEEL_STRIKE
                guards.append(Guard(f"{name}.height", kind, reset=impact))
                terms.append(("height", name, 0))
        if both_stick:
            guards.append(Guard("foot.friction", EventKind.SLIP, reset=release))
            terms.append(("friction", "foot", 0))
        engaged = {stop.coordinate: (i, stop.bound) for i, stop in enumerate(mode.stops)}
        for k in floor.stop_coordinates:
            if k in engaged:
                i, bound = engaged[k]
                guards.append(Guard(f"{AIR_JOINTS[k]}.stop", EventKind.STOP_RELEASE, reset=release))
                terms.append(("stop_force", i, bound))
            else:
                for bound, side in ((-1, "lower"), (1, "upper")):
                    guards.append(Guard(f"{AIR_JOINTS[k]}.{side}", EventKind.JOINT_STOP, reset=impact))
                    terms.append(("margin", k, bound))
        self.guards = tuple(guards)
        self.terms = tuple(terms)
        self.reads_forces = any(term[0] in ("normal", "friction", "stop_force") for term in terms)
        # (only force guards read ẏ and change with the torque: a flight's heights and margins do not)
        self.needs_derivative = self.torque_dependent = self.reads_forces
        self.geometric = [j for j, term in enumerate(terms) if term[0] in ("height", "margin", "slip")]

    def watch(self, y, values, bad, latch, offset, onsets):
        """A latched height, stop margin or slip velocity (it started at 0) that has gone below −ε fires.

        (A point let go that sinks; a slide that turns the other way at once.)
        """
        for j in self.geometric:
            i = offset + j
            if latch[i] and values[i] < -EPSILON:
                onsets.append(i)

    def evaluate(self, q, y, dy, out, offset):
        """The values of the module's table at the phase state y (air configuration q)."""
        phase, floor, mu, eps = self.phase, self.floor, self.mu, EPSILON
        if self.reads_forces:
            tip, heel, stops = phase.contact_forces(0.0, y, dy)
            force = {"tip": tip, "heel": heel}
        v = None
        for j, (what, who, sign) in enumerate(self.terms):
            if what == "normal":
                value = force[who][1] + eps
            elif what == "friction":
                if who == "foot":
                    fx, fz = tip[0] + heel[0], tip[1] + heel[1]
                else:
                    fx, fz = force[who]
                value = mu * fz - abs(fx) + eps
            elif what == "height":
                value = q[1] if who == "tip" else q[1] + floor.heel_offset(q[2])[1]
            elif what == "margin":
                value = q[who] - floor.lower[who] if sign < 0 else floor.upper[who] - q[who]
            elif what == "stop_force":
                value = -sign * stops[who] + eps
            else:  # slip
                if v is None:
                    v = phase.air_state(y)[1]
                value = sign * floor.point_state(who, q, v)[1][0]
            out[offset + j] = value

    def details(self, j, phase, q, y, dy, at_sample):
        """Not used: every guard of this family has a reset, which logs its own events."""
        raise NotImplementedError
