"""The paper's computed-torque controller following an optimal jump: :class:`PlanTracker`.

The plan's joint motion (q4..q6, with q̇ and q̈ of its dense reference) is the desired motion of Eqs. 9-10:

    q̈2c = q̈2d + kp (q2d − q2) + kd (q̇2d − q̇2),   τ = Eq. 9 of the phase's model,

with the passive coordinates handled by Eq. 6: q3 on the tip hinge during the push-off; in the air q1..q3,
the foot's angle q3 steered indirectly, through Eq. 6, by the ankle (to ``touchdown_tilt`` short of flat:
the tip lands first); on the tip after the touchdown the foot rolled gently onto its heel the same way; on
the flat foot (no passive coordinate) τ = H₃₃ q̈2c + b₃ of the air model with the foot held
(q̇1..3 = q̈1..3 = 0), q̈2c changed by the least amount that keeps the tip and the heel loaded (the ZMP
inside the foot). Every phase follows the plan's clock: the reference is continuous at the planned
lift-off whenever the simulated one happens, and the landing's braking starts when the plan's does, as the
fall goes on as planned whether the foot lands a little early or late. After the plan's end the final pose
is held.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..checks import is_real
from ..dynamics.foot_contact import FloorContacts
from ..dynamics.jumpbot import Jumpbot, Phase
from ..errors import InvalidArgumentError
from ..optimization.plan import OptimalPlan
from ..planning.polynomials import Quintic
from .computed_torque import PartitionedComputedTorque, TrackingGains

__all__ = ["BLEND_TIME", "PlanTracker", "ROLL_RATE", "STEER_TIME"]

#: rad/s: on the tip after a touchdown the foot rolls onto its heel at this rate
ROLL_RATE = 2.0
#: on the flat foot the tip and the heel each carry at least this share of the normal force
FOOT_SHARE = 0.05
#: phases in which only the tip touches the floor (held or sliding)
TIP_PHASES = (Phase.GROUND, Phase.TIP_SLIDE)
#: s: over the planned flight's last STEER_TIME the ankle steers the foot's angle (over BLEND_TIME)
STEER_TIME = 0.15
BLEND_TIME = 0.05


class PlanTracker:
    """Eqs. 9-10 following an :class:`~jumpbot_pin.optimization.plan.OptimalPlan` (see the module).

    Args:
        robot: the :class:`~jumpbot_pin.dynamics.Jumpbot` (its models carry the armature).
        plan: the optimal jump. gains: Eq. (10)'s gains.
        touchdown_tilt: in flight the foot is turned this much short of the plan's (flat) angle, rad,
            reached smoothly over the flight: the tip touches down first and the foot rolls onto its heel
            milliseconds later (a flat touchdown is not robust: whichever point is a millimetre lower hits
            first, and a heel first throws the foot round).

    Attributes:
        mode: "push_off", "flight", "landing" or "hold" — what the last call did.
    """

    def __init__(
        self,
        robot: Jumpbot,
        plan: OptimalPlan,
        gains: TrackingGains | None = None,
        touchdown_tilt: float = 0.03,
    ) -> None:
        if not (is_real(touchdown_tilt) and 0.0 <= touchdown_tilt < 0.5):
            raise InvalidArgumentError("touchdown_tilt", "expected an angle in [0, 0.5) rad", touchdown_tilt)
        self.robot, self.plan = robot, plan
        self.gains = gains or TrackingGains()
        self.touchdown_tilt = float(touchdown_tilt)
        self.ground_law = PartitionedComputedTorque(robot.ground.model, 1)
        self._model = robot.air.model
        self.foot = FloorContacts(robot.air.model, 0.0)
        self._data = self._model.createData()
        self._airborne = plan.airborne_reference()
        self._landing = plan.sampler("landing")
        self._tilt = Quintic.fit(float(plan.durations[1]), (0.0, 0.0, 0.0), (-self.touchdown_tilt, 0.0, 0.0))
        self.reset()

    def reset(self, t0: float = 0.0, phase: Phase = Phase.GROUND, q0=None, v0=None) -> None:
        """Start a new run at ``t0`` (the plan starts on the ground at its crouch)."""
        self._flown = Phase(phase) == Phase.AIR
        self._touchdown: float | None = None
        self.mode = "push_off"

    @property
    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The air-coordinate state (q (6,), v (6,)) the plan starts from."""
        return self.plan.start

    def desired(self, t: float, landed_at: float | None = None) -> np.ndarray:
        """Desired (q, q̇, q̈) of q3..q6 stacked (12,) at time t (s).

        After a touchdown at ``landed_at`` the landing's; in flight with the touchdown tilt.
        """
        if (
            landed_at is not None
        ):  # (on the plan's clock: the fall goes on as planned whenever the foot lands)
            return self._landing(max(t - self.plan.touchdown_time, 0.0))
        d = self._airborne(t)
        if t > self.plan.liftoff_time:
            d[[0, 4, 8]] += self._tilt.scalar(t - self.plan.liftoff_time)
        return d

    def __call__(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m for time t, the phase and the air-coordinate state (q, v) (6,), (6,)."""
        if phase == Phase.AIR:
            self._flown = True
            self.mode = "flight"
            return self._flight_torque(t, q, v, self.desired(t))
        if self._flown and self._touchdown is None:
            self._touchdown = t
        d = self.desired(t, self._touchdown)
        if self._touchdown is None:
            self.mode = "push_off"
        else:
            self.mode = "landing" if t < self._touchdown + self.plan.durations[2] else "hold"
        gains = self.gains
        a2c = d[9:12] + gains.kp * (d[1:4] - q[3:]) + gains.kd * (d[5:8] - v[3:])
        if self._touchdown is None:  # the push-off (on the tip, or sliding on it before it leaves)
            return self.ground_law.torque(q[2:], v[2:], a2c)
        if phase in TIP_PHASES:
            return self._roll_torque(q, v, d)
        return self._held_foot_torque(q, v, a2c)

    def _flight_torque(self, t, q, v, d) -> np.ndarray:
        """Eq. 9 in the air: the joints on Eq. 10; before the touchdown the foot's angle instead of the ankle.

        Over the last ``STEER_TIME`` of the planned flight the ankle's acceleration changes over (linearly, in
        ``BLEND_TIME``) from its own Eq. 10 value to the one that gives q3 its Eq. 10 value (Eq. 6).
        """
        gains = self.gains
        ac = d[8:12] + gains.kp * (d[0:4] - q[2:]) + gains.kd * (d[4:8] - v[2:])
        remaining = self.plan.touchdown_time - t
        weight = min(max((STEER_TIME - remaining) / BLEND_TIME, 0.0), 1.0)
        return _steer_foot(self._model, self._data, q, v, 3, ac[0], ac[1:], weight)

    def _roll_torque(self, q, v, d) -> np.ndarray:
        """On the tip after a touchdown: the foot rolled onto its heel, the knee and hip on Eq. 10.

        The foot turns at ``ROLL_RATE`` (q̈3 = kd (ROLL_RATE − q̇3)), so the heel meets the floor gently.
        """
        gains = self.gains
        ac = d[9:12] + gains.kp * (d[1:4] - q[3:]) + gains.kd * (d[5:8] - v[3:])
        direction = 1.0 if self.plan.q[-1, 2] >= q[2] else -1.0
        a3 = gains.kd * (direction * ROLL_RATE - v[2])
        return _steer_foot(self.ground_law.model, self.ground_law.data, q[2:], v[2:], 1, a3, ac)

    def _held_foot_torque(self, q, v, a2c) -> np.ndarray:
        """Eq. 9 with the foot held, its tip and heel kept loaded.

        τ = (H q̈ + b)[3:] at q̇_foot = q̈_foot = 0 (RNEA of the air model). The floor's generalized forces on
        the foot, Q = Q0 + H[0:3, 3:] q̈2c, give the tip's and the heel's normal forces (affine in q̈2c); when
        one would carry less than ``FOOT_SHARE`` of the total, q̈2c is changed by the least amount that
        restores it (the ZMP kept inside the foot). With the tip or the heel off the floor the same law
        turns the foot back flat.
        """
        model, data = self._model, self._data
        vf = np.r_[0.0, 0.0, 0.0, v[3:]]
        H = pin.crba(model, data, q)
        base = np.array(pin.rnea(model, data, q, vf, np.zeros(6)))
        lever = float(self.foot.heel_offset(q[2])[0])  # ∂z_heel/∂q3
        if abs(lever) > 1e-9:
            # rows: heel − s N ≥ 0 and tip − s N ≥ 0, with N = Q1, heel = Q2 / lever, tip = N − heel
            s = FOOT_SHARE
            Q1, Q2 = (H[1, 3:], base[1]), (H[2, 3:], base[2])
            heel = (Q2[0] / lever, Q2[1] / lever)
            rows = [
                (heel[0] - s * Q1[0], heel[1] - s * Q1[1]),
                ((1 - s) * Q1[0] - heel[0], (1 - s) * Q1[1] - heel[1]),
            ]
            a2c = _least_change(np.array(a2c, dtype=float), rows)
        return np.array(H[3:, 3:] @ a2c + base[3:])


def _steer_foot(model, data, q, v, n_passive: int, a_foot: float, a_joints, weight=1.0) -> np.ndarray:
    """τ (3,) of Eq. 9 for the joint accelerations ``a_joints`` (3,), the ankle's steering the foot.

    The foot's angle is the last passive coordinate; Eq. 6 makes q̈_foot = c0 + c · q̈a affine in the
    actuated accelerations: the ankle's acceleration (the coordinate right after the passive ones) that
    gives q̈_foot = ``a_foot`` is blended with its own in ``a_joints`` by ``weight`` (1: steer the foot).
    """
    p = n_passive
    H = pin.crba(model, data, q)
    b = pin.rnea(model, data, q, v, np.zeros(model.nv))
    hpp = H[:p, :p]
    row = np.linalg.solve(hpp, np.eye(p)[p - 1])  # e_footᵀ H11⁻¹ (H11 symmetric)
    c = -H[:p, p:].T @ row
    c0 = -row @ b[:p]
    aa = np.array(a_joints, dtype=float)
    if weight > 0.0 and abs(c[0]) > 1e-12:
        steer = (a_foot - c0 - c[1:] @ aa[1:]) / c[0]
        aa[0] += weight * (steer - aa[0])
    ap = -np.linalg.solve(hpp, b[:p] + H[:p, p:] @ aa)
    return np.array(H[p:, :p] @ ap + H[p:, p:] @ aa + b[p:])


def _least_change(a: np.ndarray, rows) -> np.ndarray:
    """The nearest point to ``a`` with g · a + h ≥ 0 for the (g, h) of ``rows`` (at most two rows)."""
    violated = [(g, h) for g, h in rows if g @ a + h < 0.0]
    if not violated:
        return a
    for g, h in violated:  # one row active
        trial = a - (g @ a + h) / (g @ g) * g
        if all(gg @ trial + hh >= -1e-9 for gg, hh in rows):
            return trial
    G = np.array([g for g, _ in rows])  # both active: the least change onto their intersection
    r = np.array([g @ a + h for g, h in rows])
    return a - G.T @ np.linalg.lstsq(G @ G.T, r, rcond=None)[0]
