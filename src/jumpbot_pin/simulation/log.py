"""The growing log of a run (rows and events) and the quantities derived from it at the end.

Rows are (t, phase, q (6,), v (6,), τ (3,)) in air coordinates; τ is the torque applied from that instant
on. At the end every row gets, from the model alone (no integration state):

    ground  q̈ = ABA₄(q, q̇, τ) padded to the air model; centroidal momentum h = (p, L) and ḣ at (q, q̇, q̈);
            GRF F = ṗ − M g_vec (Newton), i.e. (ṗx, ṗz + M g);
            ZMP x = x_COG − (z_COG ṗx / M − L̇ / M) / (ṗz / M + g),   L̇ counter-clockwise (about −y)
    air     GRF = 0, ZMP = NaN
    both    COG (x, z) and its velocity p / M; energy = ½ q̇ᵀ H q̇ + M g z_COG (H with the rotors' armature)
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..dynamics.jumpbot import Jumpbot, Phase
from .actuation import Actuation
from .events import Event, EventDetails, EventKind
from .result import SimulationResult

__all__ = ["CHECK_EVERY_ROWS", "Log", "derived_quantities"]

#: rows of derived quantities between two calls of ``check`` (a wall-clock limit)
CHECK_EVERY_ROWS = 1024


class Log:
    """Rows and events in the order they happen, each row with the torque applied at its state.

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
        self.events: list[Event] = []

    def row(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> None:
        """Add a row; q, v (6,) are kept as given (pass arrays nobody changes later)."""
        self.t.append(t)
        self.phase.append(phase)
        self.q.append(q)
        self.v.append(v)
        actuation = self.actuation
        self.tau.append(
            np.array(actuation.applied(v[3:].tolist())) if actuation.speed_dependent else actuation.tau
        )

    def event(self, t: float, kind: EventKind, details: EventDetails) -> None:
        """Add an event."""
        self.events.append(Event(float(t), kind, details))

    def has_row(self, t: float, phase: Phase) -> bool:
        """Whether the last row is at time t in ``phase``."""
        return bool(self.t) and self.t[-1] == t and self.phase[-1] == phase

    def result(
        self, robot: Jumpbot, settings: dict, check: Callable[[], object] | None = None
    ) -> SimulationResult:
        """The :class:`SimulationResult` of the rows and events, with the derived quantities.

        ``check`` (optional) is called every :data:`CHECK_EVERY_ROWS` rows of the derived quantities (the
        wall-clock limit raises from it).
        """
        n = len(self.t)
        q = np.array(self.q).reshape(n, 6)
        v = np.array(self.v).reshape(n, 6)
        tau = np.array(self.tau).reshape(n, 3)
        phase = np.array(self.phase, dtype="U6")
        return SimulationResult(
            t=np.array(self.t),
            phase=phase,
            q=q,
            v=v,
            tau=tau,
            events=self.events,
            torque_clips=self.actuation.clips.copy(),
            settings=settings,
            **derived_quantities(robot, phase, q, v, tau, check),
        )


def derived_quantities(
    robot: Jumpbot,
    phase: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    check: Callable[[], object] | None = None,
) -> dict[str, np.ndarray]:
    """GRF (N, 2), COG (N, 2), its velocity (N, 2), ZMP x (N,) and energy (N,) of logged rows.

    Args:
        robot: the robot (a data of its own is created for each model).
        phase: (N,) "ground" or "air".
        q: (N, 6) air coordinates.
        v: (N, 6) their rates.
        tau: (N, 3) torques, N m.
        check: called every :data:`CHECK_EVERY_ROWS` rows when given (it may raise to stop the work).
    """
    n = len(phase)
    grf = np.zeros((n, 2))
    com = np.empty((n, 2))
    com_velocity = np.empty((n, 2))
    zmp = np.full(n, np.nan)
    energy = np.empty(n)
    ma, mg = robot.air.model, robot.ground.model
    da, dg = ma.createData(), mg.createData()
    mass, g0 = robot.mass, robot.gravity
    armature = np.asarray(ma.armature)
    tau_ground = np.zeros(4)
    a6 = np.zeros(6)
    for i in range(n):
        if check is not None and i % CHECK_EVERY_ROWS == 0:
            check()
        qi, vi = q[i], v[i]
        if phase[i] == "ground":
            tau_ground[1:] = tau[i]
            a6[2:] = pin.aba(mg, dg, qi[2:], vi[2:], tau_ground)
            pin.computeCentroidalMomentumTimeVariation(ma, da, qi, vi, a6)
            c = da.com[0]
            p = da.hg.linear
            dp = da.dhg.linear
            grf[i, 0] = dp[0]
            grf[i, 1] = dp[2] + mass * g0
            ldot = -float(da.dhg.angular[1])  # counter-clockwise seen from the right side (about −y)
            zmp[i] = c[0] - (c[2] * dp[0] / mass - ldot / mass) / (dp[2] / mass + g0)
        else:
            pin.computeCentroidalMomentum(ma, da, qi, vi)
            c = da.com[0]
            p = da.hg.linear
        com[i, 0], com[i, 1] = c[0], c[2]
        com_velocity[i, 0], com_velocity[i, 1] = p[0] / mass, p[2] / mass
        rotors = 0.5 * float(armature @ (vi * vi))  # the rotors through their gears (model.armature)
        energy[i] = pin.computeKineticEnergy(ma, da, qi, vi) + rotors + mass * g0 * com[i, 1]
    return {"grf": grf, "com": com, "com_velocity": com_velocity, "zmp": zmp, "energy": energy}
