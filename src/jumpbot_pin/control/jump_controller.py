"""The vertical jump's controller: the paper's merged ground/air controller (Fig. 8) and a landing.

:class:`JumpController` runs through the modes of :class:`JumpMode`:
- push-off (ground, before the first lift-off): Eqs. 9-10 on the ground model (q3 passive) tracking the
  desired motion of :func:`~jumpbot_pin.planning.plan_push_off`;
- stop on ground (the push-off is over but the foot is still loaded): the joints are brought to rest;
- flight (air): Eqs. 9-10 on the air model (q1, q2, q3 passive), the joints brought to rest and back to the
  joint angles they had at lift-off — a path out and back along one line in joint space, so the body's net
  rotation over the flight is zero (angular momentum about the COG is conserved and ≈ 0) and the foot tip
  comes down under the COG. With ``finish="flat"`` (the default) the knee and hip go instead to
  ``landing_pose`` and the ankle turns the light foot (q̈3 ≈ −q̈4) to ``flat_margin`` short of flat, so the
  tip touches down first, the heel a few millimetres above the floor;
- landing on the tip (ground, after touchdown; beyond the paper): Eq. 9 with q̈2c from the COG/trunk task
  solver (:mod:`~jumpbot_pin.dynamics.task_space`): the COG is braked along a quintic, the trunk angle held,
  and the COG either kept above the tip by the centroidal balance law (``finish="tiptoe"``: the robot stands
  on its toe tip, the paper's point foot) or held above the middle of the foot (``finish="flat"``: the robot
  tips back onto its heel within milliseconds: the heel strike, a plastic impact with the stacked rows) —
  q3 is controlled only indirectly, through Eq. (6);
- standing (the foot flat): Eq. 9 with no passive DOF (:mod:`~jumpbot_pin.control.flat_stance`): what is
  left of the fall is braked over ``flat_depth``, then the COG moves along quintics to the middle of the foot
  and up to a stance with the knee bent ``stand_knee`` and the trunk upright; the ZMP is kept inside the
  foot, ``zmp_margin`` of its length from either end. Any other contact phase (heel only, sliding) also uses
  this law.

Lifecycle (:mod:`~jumpbot_pin.control.protocol`): the simulator calls ``reset(t0, phase, q0, v0)`` at the
start of every run (a run that starts in the air is a drop: the joints are held, then the robot lands), then
``controller(t, phase, q, v) -> tau`` at every sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import pinocchio as pin
from scipy.optimize import brentq

from ..checks import is_real
from ..dynamics.foot_contact import FloorContacts
from ..dynamics.jumpbot import Jumpbot, Phase
from ..dynamics.task_space import GroundTaskSolver, characteristic_polynomial, gains_from_polynomial
from ..errors import InvalidArgumentError
from ..planning.polynomials import Quintic
from ..planning.push_off import PushOffPlan
from .computed_torque import PartitionedComputedTorque, TrackingGains
from .flat_stance import FlatFootLaw

__all__ = ["FINISHES", "JumpMode", "LandingSettings", "JumpController"]

#: s: the longest a braking profile may last (a touchdown almost at rest would otherwise plan for ever)
MAX_BRAKE_TIME = 1.0

#: How a landing ends: on the whole foot, or on the toe tip (the paper's point foot).
FINISHES = ("flat", "tiptoe")


class JumpMode(StrEnum):
    """The regime of the :class:`JumpController` (a ``str``: the values are the names used in logs)."""

    PUSH_OFF = "push_off"
    STOP_ON_GROUND = "stop_on_ground"
    FLIGHT = "flight"
    LANDING = "landing"
    STANDING = "standing"


@dataclass(frozen=True)
class LandingSettings:
    """How the robot lands and stands (ground phase after touchdown).

    Attributes:
        depth: how far the COG sinks from touchdown to rest, m.
        min_duration: shortest braking time, s; the time used is max(min_duration, 2.2 depth / v_td) so
            the quintic braking profile does not overshoot.
        balance_poles: poles (1/s) of the centroidal balance law on (x, ẋ, ℓ).
        kp_height, kd_height: COG height tracking, 1/s², 1/s.
        kp_trunk, kd_trunk: trunk angle hold, 1/s², 1/s.
        flight_stop_time: time to bring the joints to rest after lift-off, s (capped to 40 % of the
            predicted flight time).
        flight_start_from_plan: start the flight's stopping profile from the joint accelerations of the last
            ground command (True; the push-off's final ones if there was none) rather than from zero
            acceleration (a step in the commanded torque).
        finish: "flat" (put the heel down and stand on the whole foot) or "tiptoe" (stay on the toe tip).
        flat_margin: in flight (``finish="flat"``) the foot is turned to this angle short of flat, rad:
            the tip touches down first, the heel a little above the floor.
        foot_turn_time: time to turn the foot in flight, s (capped to 60 % of the predicted flight time).
        landing_pose: (knee, hip) at touchdown with ``finish="flat"``, rad: a leg straight enough that the
            heel strike loads the tip too (a deeper crouch makes the foot rock onto its heel); in a flight
            shorter than ``short_flight`` (s) a knee bent more at lift-off keeps that bend, and the hip bends
            as much more.
        flat_depth: how far the COG sinks on the flat foot while the rest of the fall is braked, m.
        zmp_margin: on the flat foot the ZMP is kept this share of the foot's length inside its ends.
        stand_duration: time to move the COG from the heel strike to the standing pose, s.
        stand_knee: the knee angle of the standing pose, rad (straighter legs: less knee torque).
        kp_stand, kd_stand: COG and trunk tracking on the flat foot, 1/s², 1/s.
        friction_share: None (the paper's law: no limit), or μ_c: after touchdown the COG's horizontal
            acceleration is limited to |ẍ_c| ≤ μ_c (z̈_c + g), so the foot is not asked for more friction
            than a floor of μ ≥ μ_c gives.
    """

    depth: float = 0.10
    min_duration: float = 0.15
    balance_poles: tuple[float, float, float] = (-9.0, -10.0, -11.0)
    kp_height: float = 400.0
    kd_height: float = 40.0
    kp_trunk: float = 400.0
    kd_trunk: float = 40.0
    flight_stop_time: float = 0.12
    flight_start_from_plan: bool = True
    finish: str = "flat"
    flat_margin: float = 0.03
    landing_pose: tuple[float, float] = (0.9, -0.6)
    short_flight: float = 0.19
    flat_depth: float = 0.06
    zmp_margin: float = 0.2
    foot_turn_time: float = 0.15
    stand_duration: float = 0.6
    stand_knee: float = 0.35
    kp_stand: float = 100.0
    kd_stand: float = 20.0
    friction_share: float | None = None

    def __post_init__(self) -> None:
        for name in (
            "depth",
            "min_duration",
            "kp_height",
            "kd_height",
            "kp_trunk",
            "kd_trunk",
            "flight_stop_time",
            "flat_margin",
            "flat_depth",
            "short_flight",
            "zmp_margin",
            "foot_turn_time",
            "stand_duration",
            "stand_knee",
            "kp_stand",
            "kd_stand",
        ):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value <= 0:
                raise InvalidArgumentError(name, "expected a finite positive number", value)
        poles = self.balance_poles
        if len(poles) != 3 or not all(is_real(p) and math.isfinite(p) and p < 0 for p in poles):
            raise InvalidArgumentError("balance_poles", "expected three finite negative numbers (1/s)", poles)
        pose = self.landing_pose
        if len(pose) != 2 or not all(is_real(a) and math.isfinite(a) for a in pose):
            raise InvalidArgumentError("landing_pose", "expected two finite angles (knee, hip), rad", pose)
        share = self.friction_share
        if share is not None and (not is_real(share) or not math.isfinite(share) or share <= 0):
            raise InvalidArgumentError("friction_share", "expected None or a positive μ", share)
        if self.finish not in FINISHES:
            raise InvalidArgumentError("finish", f"expected one of {FINISHES}", self.finish)


@dataclass
class _Episode:
    """Mutable bookkeeping of the jump controller across phases (reset by ``reset()``)."""

    flown: bool = False
    liftoff_time: float | None = None
    touchdown_time: float | None = None
    stop: Quintic | None = None
    stop_start: float = 0.0
    landing_height: Quintic | None = None
    rest_height: float = 0.0
    trunk_hold: float = 0.0
    foot_turn: Quintic | None = None
    last_a2c: np.ndarray | None = None
    rise: Quintic | None = None
    stand: Quintic | None = None
    stand_start: float = 0.0
    mode: JumpMode = JumpMode.PUSH_OFF


class JumpController:
    """The merged ground/air controller of a vertical jump (paper, Fig. 8) with landing.

    Args:
        robot: the :class:`~jumpbot_pin.robot.Jumpbot`.
        plan: the desired push-off (:func:`~jumpbot_pin.trajectory.plan_push_off`).
        gains: Eq. (10) gains used on the ground and in the air.
        landing: :class:`LandingSettings`.

    Call it as ``controller(t, phase, q, v) -> tau`` after ``reset`` (the simulator calls it at the start of
    every run). Attribute ``mode`` tells the current regime, a :class:`JumpMode`.
    """

    def __init__(
        self,
        robot: Jumpbot,
        plan: PushOffPlan,
        gains: TrackingGains | None = None,
        landing: LandingSettings | None = None,
    ) -> None:
        self.robot = robot
        self.plan = plan
        self.gains = gains or TrackingGains()
        self.landing = landing or LandingSettings()
        self.ground_law = PartitionedComputedTorque(robot.ground.model, 1)
        self.air_law = PartitionedComputedTorque(robot.air.model, 3)
        self.task = GroundTaskSolver(robot.ground.model)
        self.flat_law = FlatFootLaw(robot.air.model)
        self.foot = FloorContacts(robot.air.model, 0.0)
        self._push_off = plan.sampler(slice(1, 4))
        self._balance_polynomial = characteristic_polynomial(self.landing.balance_poles)
        self.gravity = robot.gravity
        self.reset()

    def reset(self, t0: float = 0.0, phase: Phase = Phase.GROUND, q0=None, v0=None) -> None:
        """Start a new episode at time ``t0`` in ``phase`` (the simulator calls this at the start of a run).

        On the ground the episode starts with the push-off; in the air it starts as after a lift-off (a drop
        test: the joints are brought to rest and held, and the first ground call starts the landing).
        The state (q0, v0) is not needed: every profile starts from the state of its first call.
        """
        self._episode = _Episode(flown=Phase(phase) is Phase.AIR)

    def start_in_flight(self) -> None:
        """Begin a new episode as if after a lift-off (a drop test): ``reset(phase=Phase.AIR)``."""
        self.reset(0.0, Phase.AIR)

    @property
    def mode(self) -> JumpMode:
        """Current regime, a :class:`JumpMode`."""
        return self._episode.mode

    def flight_reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired joint (q, q̇, q̈) (each (3,)) of the current stopping profile at time t (flight, stop).

        Raises:
            InvalidArgumentError: no stopping profile has started in this episode.
        """
        ep = self._episode
        if ep.stop is None:
            raise InvalidArgumentError("t", "no stopping profile has started in this episode", t)
        return ep.stop(t - ep.stop_start)

    @property
    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Air-coordinate state (q (6,), v (6,)) of the crouch the plan starts from (tip at the origin)."""
        return self.robot.air_state(self.plan.q[0], self.plan.v[0])

    def desired_joints(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (q2d, q̇2d) of the push-off at time t (joints q4 … q6), for plots and the PD baseline."""
        q, v, _ = self.plan.sample(t)
        return q[1:], v[1:]

    def __call__(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m for time t (s), the phase and the air-coordinate state (q, v) (6,), (6,).

        (Within a run the time may step back a little: a continuous controller is evaluated at the
        integrator's stage and event-search times.)
        """
        ep = self._episode
        if phase == Phase.AIR:
            return self._flight(t, q, v)
        if ep.flown:
            if phase == Phase.GROUND:
                return self._landing(t, q, v)
            return self._standing(t, q, v)
        if t <= self.plan.duration:
            ep.mode = JumpMode.PUSH_OFF
            return self._push_off_command(t, q, v)
        # Push-off over, foot still loaded: bring the joints to rest; the foot unloads and the robot leaves.
        if ep.stop is None:
            ep.mode = JumpMode.STOP_ON_GROUND
            ep.stop_start = self.plan.duration
            ep.stop = Quintic.fit(
                self.landing.flight_stop_time,
                (self.plan.q[-1, 1:], self.plan.v[-1, 1:], np.zeros(3)),
                (self.plan.q[-1, 1:], np.zeros(3), np.zeros(3)),
            )
        qd, vd, ad = ep.stop(t - ep.stop_start)
        return self._ground_tracking(q, v, qd, vd, ad)

    def _push_off_command(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The push-off's torque (3,): Eqs. 9-10 tracking the planned joint motion (the paper's law)."""
        d = self._push_off(t)
        return self._ground_tracking(q, v, d[0:3], d[3:6], d[6:9])

    def _ground_tracking(self, q, v, qd, vd, ad) -> np.ndarray:
        """Eqs. 9-10 on the ground model; the control acceleration q̈2c is kept (the flight starts from it)."""
        gains = self.gains
        a2c = ad + gains.kp * (qd - q[3:]) + gains.kd * (vd - v[3:])
        self._episode.last_a2c = a2c
        return self.ground_law.torque(q[2:], v[2:], a2c)

    def _flight(self, t, q, v):
        ep = self._episode
        if not ep.flown or ep.mode is not JumpMode.FLIGHT:
            ep.flown = True
            ep.mode = JumpMode.FLIGHT
            ep.liftoff_time = t
            pin.centerOfMass(self.air_law.model, self.air_law.data, q, v, False)
            vz = float(self.air_law.data.vcom[0][2])
            flight_time = max(2.0 * vz / self.gravity, 0.05)
            duration = min(self.landing.flight_stop_time, 0.4 * flight_time)
            ep.stop_start = t
            a0 = np.zeros(3)
            if self.landing.flight_start_from_plan:  # the joints' accelerations of the last ground command
                a0 = self.plan.a[-1, 1:] if ep.last_a2c is None else ep.last_a2c
            ep.stop = Quintic.fit(duration, (q[3:], v[3:], a0), (q[3:], np.zeros(3), np.zeros(3)))
            if self.landing.finish == "flat":  # the knee and hip go to the landing pose, the foot turns flat
                turn = min(self.landing.foot_turn_time, 0.6 * flight_time)
                # (in a short flight, never straighter than at lift-off: the crouched leg would reach for the
                # floor; the hip bends as much more as the knee, which keeps the trunk about as it was)
                knee, hip = self.landing.landing_pose
                bend = max(q[4] - knee, 0.0) if flight_time < self.landing.short_flight else 0.0
                land = np.array([q[3], knee + bend, hip - bend])
                ep.stop = Quintic.fit(turn, (q[3:], v[3:], a0), (land, np.zeros(3), np.zeros(3)))
                target = self.foot.flat_angle - self.landing.flat_margin
                # (from the foot's acceleration under the last ground command, q̈3 ≈ −q̈4: no torque step)
                ep.foot_turn = Quintic.fit(turn, (q[2], v[2], -a0[0]), (target, 0.0, 0.0))
        gains = self.gains
        feedforward = ep.stop.feedforward(t - ep.stop_start, gains.kp, gains.kd)
        acc = feedforward - gains.kp * q[3:] - gains.kd * v[3:]
        if ep.foot_turn is not None:
            # the light foot turns against the body about the ankle (q̈3 ≈ −q̈4): the ankle drives the
            # foot's absolute angle q3 to its touchdown angle
            q3d, v3d, a3d = ep.foot_turn(t - ep.stop_start)
            acc[0] = -a3d + gains.kp * (q[2] - q3d) + gains.kd * (v[2] - v3d)
        return self.air_law.torque(q, v, acc)

    def _landing(self, t, q, v):
        ep = self._episode
        qg, vg = q[2:], v[2:]
        x, z, vx, vz, momentum, trunk, trunk_rate = self.task.state_values(qg, vg)
        settings = self.landing
        if ep.landing_height is None:  # the first touchdown
            ep.touchdown_time = t
            dz = min(vz, 0.0)
            duration = min(max(settings.min_duration, 2.2 * settings.depth / max(-dz, 1e-6)), MAX_BRAKE_TIME)
            ep.rest_height = z - settings.depth
            ep.landing_height = Quintic.fit(duration, (z, dz, 0.0), (ep.rest_height, 0.0, 0.0))
            ep.trunk_hold = trunk
        if ep.mode is not JumpMode.LANDING:
            ep.mode = JumpMode.LANDING
        elapsed = t - ep.touchdown_time
        if elapsed < ep.landing_height.duration:
            zd, dzd, ddzd = ep.landing_height.scalar(elapsed)
        else:
            zd, dzd, ddzd = ep.rest_height, 0.0, 0.0
        az = ddzd + settings.kp_height * (zd - z) + settings.kd_height * (dzd - vz)
        at = settings.kp_trunk * (ep.trunk_hold - trunk) - settings.kd_trunk * trunk_rate
        if settings.finish == "flat":  # the COG kept above the middle of the foot: it tips onto the heel
            middle = 0.5 * float(self.foot.heel_offset(self.foot.flat_angle)[0])
            ax = settings.kp_stand * (middle - x) - settings.kd_stand * vx
        else:
            height = max(z, 0.05)
            omega2 = max((self.gravity + az) / height, 1.0)
            k1, k2, k3 = gains_from_polynomial(self._balance_polynomial, omega2)
            ax = -k1 * x - k2 * vx - k3 * momentum / (self.task.mass * height)
        return self.task.solve(qg, vg, (self._within_friction(ax, az), az), at)[1][1:]

    def _within_friction(self, ax: float, az: float) -> float:
        """ẍ_c limited to ± μ_c (z̈_c + g) when ``landing.friction_share`` is set (else unchanged)."""
        share = self.landing.friction_share
        if share is None:
            return ax
        room = share * max(self.gravity + az, 0.0)
        return min(max(ax, -room), room)

    def _standing(self, t, q, v):
        ep = self._episode
        settings = self.landing
        law = self.flat_law
        x, z, vx, vz, trunk, trunk_rate = law.state_values(q, v)
        if ep.mode is not JumpMode.STANDING:
            ep.mode = JumpMode.STANDING
            ep.stand_start = t
            middle = q[0] + 0.5 * float(self.foot.heel_offset(q[2])[0])
            # brake what is left of the fall over ``flat_depth`` (at least min_duration), then rise
            fall = max(-vz, 0.0)
            falling = fall > 0.1  # (m/s) else: at rest already, nothing to brake
            brake = (
                max(settings.min_duration, 2.2 * settings.flat_depth / fall)
                if falling
                else settings.min_duration
            )
            brake = min(brake, MAX_BRAKE_TIME)
            low = z - (settings.flat_depth if falling else 0.0)
            start = (np.array([x, z, trunk]), np.array([vx, vz, trunk_rate]), np.zeros(3))
            held = np.array([x, low, trunk])
            ep.stand = Quintic.fit(brake, start, (held, np.zeros(3), np.zeros(3)))
            height = self.stand_height(q, middle, settings.stand_knee)
            ep.rise = Quintic.fit(
                settings.stand_duration,
                (held, np.zeros(3), np.zeros(3)),
                (np.array([middle, height, 0.0]), np.zeros(3), np.zeros(3)),
            )
        elapsed = t - ep.stand_start
        if elapsed <= ep.stand.duration:
            (xd, zd, td), (vxd, vzd, vtd), (axd, azd, atd) = ep.stand(elapsed)
        else:
            (xd, zd, td), (vxd, vzd, vtd), (axd, azd, atd) = ep.rise(elapsed - ep.stand.duration)
        kp, kd = settings.kp_stand, settings.kd_stand
        ax = axd + kp * (xd - x) + kd * (vxd - vx)
        az = azd + kp * (zd - z) + kd * (vzd - vz)
        at = atd + kp * (td - trunk) + kd * (vtd - trunk_rate)
        az = max(az, -0.5 * self.gravity)  # the floor must keep pushing
        ax = self._within_friction(ax, az)
        tip, heel = float(q[0]), float(q[0] + self.foot.heel_offset(q[2])[0])
        margin = settings.zmp_margin * abs(tip - heel)
        support = (min(tip, heel) + margin, max(tip, heel) - margin)
        return law.torque(q, v, (ax, az), at, support=support)

    def stand_height(self, q: np.ndarray, middle: float, knee: float) -> float:
        """COG height (m) of a pose on the foot at q (its q1, q2, q3), the knee at ``knee`` (rad).

        The trunk upright, the COG above ``middle`` (m); the COG height at q if no ankle angle puts it there.
        """
        air = self.robot.air
        lower, upper = air.limits.lower[3], air.limits.upper[3]

        def pose(ankle: float) -> np.ndarray:
            return np.array([q[0], q[1], q[2], ankle, knee, -(q[2] + ankle + knee)])

        def offset(ankle: float) -> float:
            return float(air.com(pose(ankle))[0]) - middle

        grid = np.linspace(lower, upper, 41)
        values = [offset(a) for a in grid]
        for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
            if fa * fb <= 0.0:
                return float(air.com(pose(brentq(offset, a, b, xtol=1e-12)))[1])
        return float(air.com(q)[1])
