"""The vertical jump's controller: the paper's merged ground/air controller (Fig. 8) and a landing.

:class:`JumpController` runs through the modes of :class:`JumpMode`:
- push-off (ground, before the first lift-off): Eqs. 9-10 on the ground model (q3 passive) tracking the
  desired motion of :func:`~jumpbot_pin.planning.plan_push_off`;
- stop on ground (the push-off is over but the foot is still loaded): the joints are brought to rest;
- flight (air): Eqs. 9-10 on the air model (q1, q2, q3 passive), the joints brought to rest and back to the
  joint angles they had at lift-off — a path out and back along one line in joint space, so the body's net
  rotation over the flight is zero (angular momentum about the COG is conserved and ≈ 0) and the foot tip
  comes down under the COG;
- landing and standing (ground, after touchdown; beyond the paper): Eq. 9 with q̈2c from the COG/trunk task
  solver (:mod:`~jumpbot_pin.dynamics.task_space`): the COG is braked along a quintic to a rest height, kept
  above the tip by the centroidal balance law, and the trunk angle is held — q3 is controlled only
  indirectly, through Eq. (6).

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

from ..checks import is_real
from ..dynamics.jumpbot import Jumpbot, Phase
from ..dynamics.task_space import GroundTaskSolver, characteristic_polynomial, gains_from_polynomial
from ..errors import InvalidArgumentError
from ..planning.polynomials import Quintic
from ..planning.push_off import PushOffPlan
from .computed_torque import PartitionedComputedTorque, TrackingGains

__all__ = ["JumpMode", "LandingSettings", "JumpController"]


class JumpMode(StrEnum):
    """The regime of the :class:`JumpController` (a ``str``: the values are the names used in logs)."""

    PUSH_OFF = "push_off"
    STOP_ON_GROUND = "stop_on_ground"
    FLIGHT = "flight"
    LANDING = "landing"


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
        flight_start_from_plan: start the flight's stopping profile from the push-off's final joint
            accelerations (True) rather than from zero acceleration (a step in the commanded torque).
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

    def __post_init__(self) -> None:
        for name in (
            "depth",
            "min_duration",
            "kp_height",
            "kd_height",
            "kp_trunk",
            "kd_trunk",
            "flight_stop_time",
        ):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value <= 0:
                raise InvalidArgumentError(name, "expected a finite positive number", value)
        poles = self.balance_poles
        if len(poles) != 3 or not all(is_real(p) and math.isfinite(p) and p < 0 for p in poles):
            raise InvalidArgumentError("balance_poles", "expected three finite negative numbers (1/s)", poles)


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
            return self._landing(t, q, v)
        if t <= self.plan.duration:
            ep.mode = JumpMode.PUSH_OFF
            d = self._push_off(t)
            return self.ground_law.tracking_torque(q[2:], v[2:], d[0:3], d[3:6], d[6:9], self.gains)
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
        return self.ground_law.tracking_torque(q[2:], v[2:], qd, vd, ad, self.gains)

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
            a0 = self.plan.a[-1, 1:] if self.landing.flight_start_from_plan else np.zeros(3)
            ep.stop = Quintic.fit(duration, (q[3:], v[3:], a0), (q[3:], np.zeros(3), np.zeros(3)))
        gains = self.gains
        feedforward = ep.stop.feedforward(t - ep.stop_start, gains.kp, gains.kd)
        return self.air_law.torque(q, v, feedforward - gains.kp * q[3:] - gains.kd * v[3:])

    def _landing(self, t, q, v):
        ep = self._episode
        qg, vg = q[2:], v[2:]
        x, z, vx, vz, momentum, trunk, trunk_rate = self.task.state_values(qg, vg)
        settings = self.landing
        if ep.mode is not JumpMode.LANDING:
            ep.mode = JumpMode.LANDING
            ep.touchdown_time = t
            dz = min(vz, 0.0)
            duration = max(settings.min_duration, 2.2 * settings.depth / max(-dz, 1e-6))
            ep.rest_height = z - settings.depth
            ep.landing_height = Quintic.fit(duration, (z, dz, 0.0), (ep.rest_height, 0.0, 0.0))
            ep.trunk_hold = trunk
        elapsed = t - ep.touchdown_time
        if elapsed < ep.landing_height.duration:
            zd, dzd, ddzd = ep.landing_height.scalar(elapsed)
        else:
            zd, dzd, ddzd = ep.rest_height, 0.0, 0.0
        az = ddzd + settings.kp_height * (zd - z) + settings.kd_height * (dzd - vz)
        height = max(z, 0.05)
        k1, k2, k3 = gains_from_polynomial(self._balance_polynomial, max((self.gravity + az) / height, 1.0))
        ax = -k1 * x - k2 * vx - k3 * momentum / (self.task.mass * height)
        at = settings.kp_trunk * (ep.trunk_hold - trunk) - settings.kd_trunk * trunk_rate
        return self.task.solve(qg, vg, (ax, az), at)[1][1:]
