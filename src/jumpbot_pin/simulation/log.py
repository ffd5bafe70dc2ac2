"""The growing log of a run (rows and events) and the quantities derived from it at the end.

Rows are (t, phase, q (6,), v (6,), τ (3,), contact forces (4,)) in air coordinates; τ is the torque
applied from that instant on. At the end every row gets, from the model alone (no integration state):

    contact the floor's forces on the tip and the heel, logged with each row by its phase (the ground phase:
            RNEA; the other contact phases: the mode's constraint forces); GRF = their sum;
            ZMP x = (x_tip Fz_tip + x_heel Fz_heel) / (Fz_tip + Fz_heel) (NaN in the air or unloaded)
    every   COG (x, z) and its velocity p / M; energy = ½ q̇ᵀ H q̇ + M g z_COG (H with the rotors' armature)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..dynamics.foot_contact import FloorContacts
from ..dynamics.jumpbot import Jumpbot, Phase
from .actuation import Actuation
from .events import Event, EventDetails, EventKind
from .result import SimulationResult

__all__ = ["CHECK_EVERY_ROWS", "Log", "derived_quantities"]

#: rows of derived quantities between two calls of ``check`` (a wall-clock limit)
CHECK_EVERY_ROWS = 1024


def _stack(items: list[np.ndarray], width: int) -> np.ndarray:
    """(N, width) from rows (width,) and blocks (k, width), in order."""
    if all(a.ndim == 1 for a in items):
        return np.array(items).reshape(len(items), width)
    return np.concatenate([a.reshape(-1, width) for a in items]) if items else np.empty((0, width))


class Log:
    """Rows and events in the order they happen, each row with the torque applied at its state.

    ``q``, ``v``, ``tau``, ``contact`` hold rows (6,), (6,), (3,), (4,) or blocks of k rows ((k, 6), …) as
    they came (:meth:`row`, :meth:`rows`); ``t`` and ``phase`` one entry per row.

    Ideal actuators: the torque held when the row is added. Geared motors: the held command limited to the
    envelope at the row's joint speeds, as the plant applies it there (at a sample row that is the sample's
    own torque; at an event or reset row between samples it can be lower).
    """

    def __init__(self, actuation: Actuation) -> None:
        self.actuation = actuation
        self.t: list[float] = []
        self.phase: list[Phase] = []
        self.q: list[np.ndarray] = []
        self.v: list[np.ndarray] = []
        self.tau: list[np.ndarray] = []
        self.contact: list[np.ndarray] = []
        self.events: list[Event] = []

    def row(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray, forces=None) -> None:
        """Add a row; q, v (6,) are kept as given (pass arrays nobody changes later).

        ``forces``: (tip (2,), heel (2,), …) the floor's forces on the tip and the heel there, N (None: 0).
        """
        self.t.append(t)
        self.contact.append(np.zeros(4) if forces is None else np.concatenate((forces[0], forces[1])))
        self.phase.append(phase)
        self.q.append(q)
        self.v.append(v)
        actuation = self.actuation
        self.tau.append(
            np.array(actuation.applied(v[3:].tolist())) if actuation.speed_dependent else actuation.tau
        )

    def rows(
        self, t: np.ndarray, phase: Phase, q: np.ndarray, v: np.ndarray, tau: np.ndarray, contact: np.ndarray
    ) -> None:
        """Add k rows of one phase at once: t (k,), q, v (k, 6), τ (k, 3), contact (k, 4) (kept as given)."""
        self.t.extend(t.tolist())
        self.phase.extend([phase] * len(t))
        self.q.append(q)
        self.v.append(v)
        self.tau.append(tau)
        self.contact.append(contact)

    def last_contact(self) -> np.ndarray:
        """The floor's forces (4,) of the last row (zeros before the first)."""
        if not self.contact:
            return np.zeros(4)
        last = self.contact[-1]
        return last if last.ndim == 1 else last[-1]

    def event(self, t: float, kind: EventKind, details: EventDetails) -> None:
        """Add an event."""
        self.events.append(Event(float(t), kind, details))

    def report_gain(self, gain: float) -> None:
        """Put ``gain`` (J > 0), energy a contact switch added and could not give back, on the last event."""
        t, kind, details = self.events[-1]
        if "energy_gain" in {f.name for f in dataclasses.fields(details)}:
            gained = details.energy_gain + float(gain)
            self.events[-1] = Event(t, kind, dataclasses.replace(details, energy_gain=gained))

    def has_row(self, t: float, phase: Phase) -> bool:
        """Whether the last row is at time t in ``phase``."""
        return bool(self.t) and self.t[-1] == t and self.phase[-1] == phase

    def result(
        self,
        robot: Jumpbot,
        settings: dict,
        check: Callable[[], object] | None = None,
        derive: Callable[..., dict[str, np.ndarray]] | None = None,
    ) -> SimulationResult:
        """The :class:`SimulationResult` of the rows and events, with the derived quantities.

        ``check`` (optional) is called every :data:`CHECK_EVERY_ROWS` rows of the derived quantities (the
        wall-clock limit raises from it). ``derive``: another implementation of :func:`derived_quantities`
        (the compiled one), same arguments and result.
        """
        q, v = _stack(self.q, 6), _stack(self.v, 6)
        tau, contact = _stack(self.tau, 3), _stack(self.contact, 4)
        phase = np.array(self.phase, dtype="U10")
        return SimulationResult(
            t=np.array(self.t),
            phase=phase,
            q=q,
            v=v,
            tau=tau,
            events=self.events,
            torque_clips=self.actuation.clips.copy(),
            settings=settings,
            heel_force=contact[:, 2:],
            **(derive or derived_quantities)(robot, phase, q, v, contact, check),
        )


def derived_quantities(
    robot: Jumpbot,
    phase: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    contact: np.ndarray,
    check: Callable[[], object] | None = None,
) -> dict[str, np.ndarray]:
    """GRF (N, 2), COG (N, 2), its velocity (N, 2), ZMP x (N,) and energy (N,) of logged rows.

    Args:
        robot: the robot (a data of its own is created).
        phase: (N,) the rows' phases.
        q: (N, 6) air coordinates.
        v: (N, 6) their rates.
        contact: (N, 4) the floor's forces (Fx, Fz) on the tip, then on the heel, N.
        check: called every :data:`CHECK_EVERY_ROWS` rows when given (it may raise to stop the work).
    """
    n = len(phase)
    grf = contact[:, :2] + contact[:, 2:]
    com = np.empty((n, 2))
    com_velocity = np.empty((n, 2))
    zmp = np.full(n, np.nan)
    energy = np.empty(n)
    ma = robot.air.model
    da = ma.createData()
    mass, g0 = robot.mass, robot.gravity
    armature = np.asarray(ma.armature)
    floor = FloorContacts(ma, 0.0)
    for i in range(n):
        if check is not None and i % CHECK_EVERY_ROWS == 0:
            check()
        qi, vi = q[i], v[i]
        pin.computeCentroidalMomentum(ma, da, qi, vi)
        c = da.com[0]
        p = da.hg.linear
        load = grf[i, 1]
        if phase[i] != "air" and load > 0.0:
            x_heel = qi[0] + floor.heel_offset(qi[2])[0]
            zmp[i] = (qi[0] * contact[i, 1] + x_heel * contact[i, 3]) / load
        com[i, 0], com[i, 1] = c[0], c[2]
        com_velocity[i, 0], com_velocity[i, 1] = p[0] / mass, p[2] / mass
        rotors = 0.5 * float(armature @ (vi * vi))  # the rotors through their gears (model.armature)
        energy[i] = pin.computeKineticEnergy(ma, da, qi, vi) + rotors + mass * g0 * com[i, 1]
    return {"grf": grf, "com": com, "com_velocity": com_velocity, "zmp": zmp, "energy": energy}
