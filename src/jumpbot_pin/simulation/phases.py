"""The two phases of the hybrid model: their continuous dynamics (Eq. 1), state maps and guard vectors.

    ground  y = (q3 … q6, q̇3 … q̇6) (8,), the foot tip pinned at ``pivot`` on the floor;
            ẏ = (q̇, ABA₄(q, q̇, τ_ground)) on the 4-DOF model.
    air     y = (q1 … q6, q̇1 … q̇6) (12,);  ẏ = (q̇, ABA₆(q, q̇, τ_air)) on the 6-DOF model.

Each phase owns a Dormand–Prince stepper over its right-hand side: with a sampled controller the torque is
the one held by :class:`~jumpbot_pin.simulation.actuation.Actuation`; run continuously the controller is
asked at every evaluation. ``air_state(y)`` gives fresh air coordinates (q (6,), v (6,)) of a phase state
(on the ground the tip at the pivot, at rest), the form the controller and the log see. On the ground,
``tip_lift(y)`` = (ABA₆(q_air, q̇_air, τ_air))[1] is the tip's vertical acceleration if it were released
(m/s²), which decides whether a foot with Fz ≤ 0 can leave the floor.

A phase watches guard families (:mod:`~jumpbot_pin.simulation.guards`) laid out one after the other in its
guard vector g (m,), and keeps their latches ``active`` (m,) bool. Families the previous phase watched too
keep their latches across the switch. For event location ``guard_value(i, t, y)`` evaluates only guard i's
family, and the right-hand side only when that family reads ẏ.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..dynamics.contact import metric_projection, pad_ground_state
from ..dynamics.jumpbot import Jumpbot, Phase
from ..numerics import DormandPrince
from .actuation import Actuation
from .guards import Entry, GuardFamily

__all__ = [
    "AirPhase",
    "FlatPhase",
    "GroundPhase",
    "HybridPhase",
    "flat_foot_model",
    "held_rhs",
    "enveloped_rhs",
]


def held_rhs(model: pin.Model, data: pin.Data, tau: np.ndarray):
    """ẏ = f(t, y) = (q̇, ABA(q, q̇, τ)) (2 nq,) of y = (q, q̇) under the torque held in ``tau`` (nq,)."""
    n = model.nq
    aba, concatenate = pin.aba, np.concatenate

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        return concatenate((y[n:], aba(model, data, y[:n], y[n:], tau)))

    return rhs


def enveloped_rhs(model: pin.Model, data: pin.Data, actuation: Actuation):
    """ẏ = (q̇, ABA(q, q̇, τ(q̇))) with the held command limited to the motors' envelope at these q̇.

    The motors drive the last three coordinates (ankle, knee, hip) of either model.
    """
    n = model.nq
    first = n - 3
    tau = np.zeros(n)
    aba, concatenate, applied = pin.aba, np.concatenate, actuation.applied

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        v = y[n:]
        tau[first:] = applied(v[first:].tolist())
        return concatenate((v, aba(model, data, y[:n], v, tau)))

    return rhs


class HybridPhase:
    """What every phase shares: the guard vector of their families, its latches, entry and location.

    ``mode`` is the phase's :class:`~jumpbot_pin.dynamics.foot_contact.ContactMode` (set by its phase set);
    ``projects``: :meth:`project` must be applied after each step.
    """

    phase: Phase
    mode = None
    projects = False

    def __init__(
        self, model: pin.Model, tau: np.ndarray, actuation: Actuation, sampled: bool, rtol: float, atol: float
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.tau = tau  # the held torque as this model's generalized force (updated in place)
        self.actuation = actuation
        self.sampled = sampled  # (False: the controller is asked at every evaluation, its law may jump)
        self.nq = model.nq
        if actuation.speed_dependent:
            self.rhs_held = enveloped_rhs(model, self.data, actuation)
        else:
            self.rhs_held = held_rhs(model, self.data, tau)
        self.stepper = DormandPrince(self.rhs_held if sampled else self.rhs_live, 2 * model.nq, rtol, atol)
        self.families: tuple[GuardFamily, ...] = ()
        self.active = np.zeros(0, dtype=bool)
        self.watchers: list = []
        self.sample_checks: list = []
        self._evaluators: list = []
        self._owner: list[tuple[GuardFamily, int]] = []
        self._signs = None
        self._carry: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def rhs_live(self, t: float, y: np.ndarray) -> np.ndarray:
        """ẏ with the controller asked at (t, y)."""
        self.actuation.update(t, self.phase, *self.air_state(y))
        return self.rhs_held(t, y)

    def air_q(self, y: np.ndarray) -> np.ndarray:
        """Air configuration (6,) of the phase state y: a view or a buffer, valid until the next call."""
        raise NotImplementedError

    def project(self, y: np.ndarray) -> None:
        """Put y back on the phase's constraints, in place (only when ``projects``)."""

    def contact_forces(self, t: float, y: np.ndarray, dy: np.ndarray | None = None):
        """(tip (2,), heel (2,), stop forces (k,)): the floor's forces on the points, the stops', N (N m)."""
        return np.zeros(2), np.zeros(2), np.zeros(0)

    def air_state(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fresh air coordinates (q (6,), v (6,)) of the phase state y."""
        raise NotImplementedError

    def state_of(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The phase state of air coordinates (q (6,), v (6,)) (a run's start)."""
        raise NotImplementedError

    def watch(self, families: Sequence[GuardFamily]) -> None:
        """Lay out the guard vector: ``families`` in this order, each at the offset of its first value."""
        self.families = tuple(families)
        offsets, size = [], 0
        for family in self.families:
            offsets.append(size)
            size += family.size
        self.size = size
        self.offsets = dict(zip(self.families, offsets, strict=True))
        self.guards = [guard for family in self.families for guard in family.guards]
        self._owner = [(f, o) for f, o in zip(self.families, offsets, strict=True) for _ in range(f.size)]
        self._evaluators = [(f.evaluate, o) for f, o in zip(self.families, offsets, strict=True)]
        self.watchers = [(f.watch, o) for f, o in zip(self.families, offsets, strict=True) if f.watches]
        self.sample_checks = [
            (f, o) for f, o in zip(self.families, offsets, strict=True) if f.torque_dependent
        ]
        signs = np.array([-float(guard.direction) for guard in self.guards])
        self._signs = None if np.all(signs == 1.0) else signs
        self.active = np.zeros(size, dtype=bool)
        self._scratch = np.empty(size)

    # -- guard values -----------------------------------------------------------------------------
    def guard_values(self, y: np.ndarray, dy: np.ndarray | None) -> np.ndarray:
        """The guard vector g (m,) at the phase state y with ẏ = dy (a fresh array)."""
        out = np.empty(self.size)
        q = self.air_q(y)
        for evaluate, offset in self._evaluators:
            evaluate(q, y, dy, out, offset)
        if self._signs is not None:
            out *= self._signs
        return out

    def guard_value(self, i: int, t: float, y: np.ndarray) -> float:
        """g_i at (t, y) for event location: only guard i's family, ẏ only if that family reads it."""
        family, offset = self._owner[i]
        dy = self.stepper.rhs(t, y) if family.needs_derivative else None
        family.evaluate(self.air_q(y), y, dy, self._scratch, offset)
        value = self._scratch[i]
        return float(value if self._signs is None else value * self._signs[i])

    def ends_step(self, i: int) -> bool:
        """Whether guard i's onset in this step is taken at the step end (see ``GuardFamily.ends_step``)."""
        family, offset = self._owner[i]
        return family.ends_step(i - offset)

    def family_of(self, i: int) -> tuple[GuardFamily, int]:
        """(family, index within it) of guard i."""
        family, offset = self._owner[i]
        return family, i - offset

    # -- latches ----------------------------------------------------------------------------------
    def begin(
        self,
        t: float,
        y: np.ndarray,
        dy: np.ndarray,
        previous: HybridPhase | None,
        forced: bool,
        released: bool,
    ) -> list[int]:
        """Start this phase at (t, y): new latches (carried from ``previous``), the families' entry rules.

        Returns the guards that fire at once (indices).
        """
        values = self.guard_values(y, dy)
        latch = np.zeros(self.size, dtype=bool)
        if previous is not None:
            dst, src = self._carried_from(previous)
            latch[dst] = previous.active[src]
        entry = Entry(t, y, dy, values, values <= 0.0, latch, self.active, forced, released)
        onsets: list[int] = []
        for family in self.families:
            onsets.extend(family.enter(entry, self.offsets[family]))
        self.active = latch
        return onsets

    def _carried_from(self, previous: HybridPhase) -> tuple[np.ndarray, np.ndarray]:
        key = id(previous)
        if key not in self._carry:
            dst, src = [], []
            for family in self.families:
                if family in previous.offsets:
                    here, there = self.offsets[family], previous.offsets[family]
                    dst.extend(range(here, here + family.size))
                    src.extend(range(there, there + family.size))
            self._carry[key] = (np.array(dst, dtype=int), np.array(src, dtype=int))
        return self._carry[key]

    def after_sample(self, y: np.ndarray, dy: np.ndarray) -> list[int]:
        """Onsets of the torque-dependent guards right after a new torque sample."""
        onsets: list[int] = []
        q = self.air_q(y)
        for family, offset in self.sample_checks:
            onsets.extend(family.after_sample(q, y, dy, self.active, offset))
        return onsets


class PinnedPhase(HybridPhase):
    """A phase with the foot tip pinned at ``pivot``: its state is the air coordinates from ``first`` on.

    The coordinates before ``first`` (and their rates) are those of the pinned foot, kept in a buffer.
    """

    first = 2

    def pin_at(self, pivot) -> None:
        """Pin the foot tip at ``pivot`` = (x, z), m."""
        self.pivot = np.array(pivot, dtype=float)
        self._q[:2] = self.pivot

    def pinned(self) -> tuple[float, float, float]:
        """(q1, q2, q3) of the pinned foot buffer: the pivot and (flat foot) its angle, m and rad."""
        return float(self._q[0]), float(self._q[1]), float(self._q[2])

    def state_of(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(q, q̇) from coordinate ``first`` on, the tip pinned at (q1, q2).

        q̇ is first projected onto the pinned rows (``pinned_rows``) with the mass metric of the air model,
        q̇ ← q̇ − M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹ J q̇ (the velocity nearest q̇ in kinetic energy that keeps the foot still;
        dropping the foot's rates instead can raise the kinetic energy).
        """
        self.pin_at(q[:2])
        rows = self.pinned_rows(q)
        if np.any(rows @ v):
            model, data = self.air_metric
            v = metric_projection(pin.computeMinverse(model, data, q), rows, v)[0]
        return np.concatenate((q[self.first :], v[self.first :]))

    def pinned_rows(self, q: np.ndarray) -> np.ndarray:
        """The air model's velocity rows (first, 6) this phase holds at q: the tip's x and z."""
        rows = np.zeros((2, 6))
        rows[0, 0] = rows[1, 1] = 1.0
        return rows

    def air_q(self, y: np.ndarray) -> np.ndarray:
        """Air configuration (6,) in a buffer of this phase."""
        q = self._q
        q[self.first :] = y[: 6 - self.first]
        return q


class GroundPhase(PinnedPhase):
    """Stance: the 4-DOF model with the foot tip pinned at ``pivot`` (2,) on the floor."""

    phase = Phase.GROUND

    def __init__(self, robot: Jumpbot, actuation: Actuation, sampled: bool, rtol: float, atol: float):
        super().__init__(robot.ground.model, actuation.ground_tau, actuation, sampled, rtol, atol)
        self.contact = robot.contact()
        self.air_metric = (robot.air.model, robot.air.model.createData())  # (model, data) of M⁻¹ on entry
        self.pivot = np.zeros(2)
        self._q = np.zeros(6)  # air configuration buffer, the pivot in [0:2]

    def air_state(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fresh (q (6,), v (6,)): the tip at the pivot, at rest."""
        return pad_ground_state(y[:4], y[4:], self.pivot)

    def contact_forces(self, t: float, y: np.ndarray, dy: np.ndarray | None = None):
        """(tip (Fx, Fz), heel (0, 0), no stop forces) at the ground state y moving with ẏ = dy, N."""
        if dy is None:
            dy = self.rhs_held(t, y)
        fx, fz = self.contact.reaction(y[:4], y[4:], dy[4:])
        return np.array([fx, fz]), np.zeros(2), np.zeros(0)


class AirPhase(HybridPhase):
    """Flight: the 6-DOF model."""

    phase = Phase.AIR

    def __init__(self, robot: Jumpbot, actuation: Actuation, sampled: bool, rtol: float, atol: float):
        super().__init__(robot.air.model, actuation.air_tau, actuation, sampled, rtol, atol)

    def state_of(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(q, q̇) (12,)."""
        return np.concatenate((q, v))

    def air_state(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fresh copies (q (6,), v (6,))."""
        return y[:6].copy(), y[6:].copy()

    def air_q(self, y: np.ndarray) -> np.ndarray:
        """The configuration q (6,), a view of y."""
        return y[:6]


def flat_foot_model(robot: Jumpbot, foot_angle: float) -> pin.Model:
    """The 3-DOF model of the joints with the foot fixed flat.

    The air model with q1, q2, q3 locked at (0, 0, ``foot_angle``), the rotors' armature kept: its H, C and g
    are the joints' block of the air model's.
    """
    air = robot.air.model
    locked = [air.getJointId(name) for name in ("tip_x", "tip_z", "toe")]
    reference = pin.neutral(air)
    reference[2] = foot_angle
    model = pin.buildReducedModel(air, locked, reference)
    model.armature = np.asarray(air.armature)[3:].copy()
    return model


class FlatPhase(PinnedPhase):
    """The foot flat on the floor, both points sticking: the 3-DOF model of the joints, the foot fixed.

    y = (q4, q5, q6, q̇4, q̇5, q̇6) (6,) on :func:`flat_foot_model`, the tip at ``pivot``, the foot at its flat
    angle.

    ẏ = (q̇, ABA₃(q, q̇, τ)) exactly (no constraint to keep: the foot is not a state). The floor's forces come
    from RNEA on the air model at the padded state: f = RNEA(q, q̇, (0, 0, 0, q̈))[0:3] = Jᵀ λ with the rows
    tip x (1, 0, 0), tip z (0, 1, 0), heel z (0, 1, r_x) (r: the heel from the tip), so λ_heel = f₃ / r_x,
    λ_tip,z = f₂ − λ_heel, F_x = f₁ (split between the points by their normal forces, as in
    :meth:`~jumpbot_pin.dynamics.foot_contact.FloorContacts.forces`).
    """

    phase = Phase.FLAT
    first = 3

    def __init__(
        self,
        robot: Jumpbot,
        actuation: Actuation,
        options: tuple[bool, float, float],
        foot_angle: float,
        heel_x: float,
    ):
        super().__init__(flat_foot_model(robot, foot_angle), actuation.flat_tau, actuation, *options)
        self.air_model = robot.air.model
        self.air_data = self.air_model.createData()
        self.heel_x = float(heel_x)  # r_x: the heel from the tip along x on the flat foot, m
        self.air_metric = (self.air_model, self.air_model.createData())  # (model, data) of M⁻¹ on entry
        self.pivot = np.zeros(2)
        self._q = np.zeros(6)
        self._q[2] = foot_angle
        self._v = np.zeros(6)
        self._a = np.zeros(6)

    def pinned_rows(self, q: np.ndarray) -> np.ndarray:
        """The rows the flat foot holds: tip x, tip z, heel z (0, 1, r_x) at the flat angle."""
        rows = np.zeros((3, 6))
        rows[0, 0] = rows[1, 1] = rows[2, 1] = 1.0
        rows[2, 2] = self.heel_x
        return rows

    def air_state(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fresh (q (6,), v (6,)): the foot fixed flat at the pivot."""
        q = self._q.copy()
        q[3:] = y[:3]
        v = np.zeros(6)
        v[3:] = y[3:]
        return q, v

    def contact_forces(self, t: float, y: np.ndarray, dy: np.ndarray | None = None):
        """(tip (2,), heel (2,), no stop forces) of the floor at y moving with ẏ = dy, N."""
        if dy is None:
            dy = self.rhs_held(t, y)
        v, a = self._v, self._a
        v[3:] = y[3:]
        a[3:] = dy[3:]
        fx, fz, moment = pin.rnea(self.air_model, self.air_data, self.air_q(y), v, a)[:3].tolist()
        heel_z = moment / self.heel_x
        tip_z = fz - heel_z
        load = tip_z + heel_z
        share = tip_z / load if load > 0.0 else 1.0
        return np.array([fx * share, tip_z]), np.array([fx * (1.0 - share), heel_z]), np.zeros(0)
