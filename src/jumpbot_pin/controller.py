"""Controllers of the jumping robot: the partitioned computed-torque law (Eqs. 9-10) and the jump controller.

Computed torque on the partitioned model (Eq. 8, first ``n_passive`` coordinates unactuated):

    τ2c = H_new q̈2c + C_new + g_new,                 (9)
    q̈2c = q̈2d + Kp e + Kd ė,   e = q2d − q2,         (10)

so that the actuated joints follow q̈2 = q̈2c exactly (for an exact model), and the passive coordinates follow
through Eq. (6). Kp in 1/s², Kd in 1/s (they act on accelerations, not torques).

:class:`JumpController` merges a ground and an air controller (the paper's Fig. 8) and adds a landing:
- push-off (ground, before the first lift-off): Eqs. 9-10 on the ground model (q3 passive) tracking the
  desired motion of :func:`~jumpbot_pin.trajectory.plan_push_off`;
- flight (air): Eqs. 9-10 on the air model (q1, q2, q3 passive), the joints brought to rest and back to the
  joint angles they had at lift-off — a path out and back along one line in joint space, so the body's net
  rotation over the flight is zero (angular momentum about the COG is conserved and ≈ 0) and the foot tip
  comes down under the COG;
- landing and standing (ground, after touchdown; beyond the paper): Eq. 9 with q̈2c from the COG/trunk task
  solver (:mod:`~jumpbot_pin.task_space`): the COG is braked along a quintic to a rest height, kept above the
  tip by the centroidal balance law, and the trunk angle is held — q3 is controlled only indirectly, through
  Eq. (6).

Controllers take and return plain arrays: ``controller(t, phase, q, v) -> tau`` with q, v the (6,) air
coordinates (on the ground q1, q2 = the pinned tip, v1 = v2 = 0) and tau the (3,) motor torques in N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .errors import InvalidArgumentError
from .robot import Jumpbot
from .task_space import GroundTaskSolver, characteristic_polynomial, gains_from_polynomial
from .trajectory import GRAVITY, PushOffPlan, Quintic, _is_real

__all__ = [
    "TrackingGains",
    "LandingSettings",
    "computed_torque",
    "PartitionedComputedTorque",
    "JointPD",
    "JumpController",
]


@dataclass(frozen=True)
class TrackingGains:
    """Gains of Eq. (10): q̈2c = q̈2d + kp e + kd ė, kp in 1/s², kd in 1/s (defaults: ω = 30 rad/s, ζ = 1)."""

    kp: float = 900.0
    kd: float = 60.0

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value) or value < 0:
                raise InvalidArgumentError(name, "expected a finite non-negative gain", value)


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
            if not _is_real(value) or not math.isfinite(value) or value <= 0:
                raise InvalidArgumentError(name, "expected a finite positive number", value)
        poles = self.balance_poles
        if len(poles) != 3 or not all(_is_real(p) and math.isfinite(p) and p < 0 for p in poles):
            raise InvalidArgumentError("balance_poles", "expected three finite negative numbers (1/s)", poles)


def computed_torque(H, C, g, n_passive: int, q2, v2, q2d, v2d, a2d, kp: float, kd: float) -> np.ndarray:
    """Eqs. (9)-(10): τ2c = H_new (q̈2d + kp (q2d − q2) + kd (q̇2d − q̇2)) + C_new + g_new; (m,).

    A direct transcription for reference and tests; :class:`PartitionedComputedTorque` is the fast path.
    """
    from .partition import partition

    H_new, C_new, g_new = partition(H, C, g, n_passive)
    a2c = np.asarray(a2d) + kp * (np.asarray(q2d) - q2) + kd * (np.asarray(v2d) - v2)
    return H_new @ a2c + C_new + g_new


class PartitionedComputedTorque:
    """Eqs. (8)-(10) on one Pinocchio model, fast: one CRBA and one RNEA call per step.

    Instead of forming H_new, C_new and g_new, the same torque is obtained from RNEA: with
    r = RNEA(q, q̇, (0, q̈2c)) = H[:, 2] q̈2c + C + g, Eq. (6) gives q̈1 = −H11⁻¹ r1 and

        τ2c = r2 + H21 q̈1 = (H22 − H21 H11⁻¹ H12) q̈2c + (C2 + g2) − H21 H11⁻¹ (C1 + g1),

    which is Eq. (9) term by term (tested against a direct transcription).

    Args:
        model: the Pinocchio model (ground: 4 DOF; air: 6 DOF).
        n_passive: number of leading unactuated coordinates (ground 1, air 3).
    """

    def __init__(self, model: pin.Model, n_passive: int) -> None:
        self.model = model
        self.data = model.createData()
        self.n_passive = int(n_passive)
        self._acc = np.zeros(model.nv)

    def torque(self, q: np.ndarray, v: np.ndarray, a2c: np.ndarray) -> np.ndarray:
        """τ2c of Eq. (9) for the control acceleration ``a2c`` of the actuated coordinates; (m,)."""
        p = self.n_passive
        acc = self._acc
        acc[p:] = a2c
        H = pin.crba(self.model, self.data, q)
        r = pin.rnea(self.model, self.data, q, v, acc)
        if p == 1:
            return r[1:] - H[1:, 0] * (r[0] / H[0, 0])
        if p == 3 and H[0, 1] == 0.0 and H[0, 0] == H[1, 1]:
            # Planar floating base (x, z, θ): H11 = [[M, 0, a], [0, M, b], [a, b, I]], solved in closed form.
            m, a, b, inertia = H[0, 0], H[0, 2], H[1, 2], H[2, 2]
            r1, r2, r3 = r[0], r[1], r[2]
            x3 = (r3 - (a * r1 + b * r2) / m) / (inertia - (a * a + b * b) / m)
            x = np.array([(r1 - a * x3) / m, (r2 - b * x3) / m, x3])
            return r[3:] - H[3:, :3] @ x
        return r[p:] - H[p:, :p] @ np.linalg.solve(H[:p, :p], r[:p])

    def tracking_torque(self, q, v, q2d, v2d, a2d, gains: TrackingGains) -> np.ndarray:
        """τ2c of Eqs. (9)-(10) tracking (q2d, q̇2d, q̈2d) of the actuated coordinates."""
        p = self.n_passive
        return self.torque(q, v, a2d + gains.kp * (q2d - q[p:]) + gains.kd * (v2d - v[p:]))


class JointPD:
    """Plain joint PD on the actuated joints, τ = Kp (q2d − q2) + Kd (q̇2d − q̇2): the baseline of Eq. (10).

    Sampled at rate 1/Δt, the damping of a joint whose effective inertia is I stays stable only while
    Kd Δt / I < 2; in the air the ankle drives only the light foot (I ≈ 1.2e-3 kg m²), so at 1 kHz keep
    Kd below about 2.4 N m s/rad there (the default is 1.5); on the ground larger gains are fine.

    Args:
        reference: callable t → (q2d (3,), q̇2d (3,)), rad, rad/s.
        kp: N m/rad. kd: N m s/rad.
    """

    def __init__(self, reference, kp: float = 60.0, kd: float = 1.5) -> None:
        if not callable(reference):
            raise InvalidArgumentError("reference", "expected a callable t -> (q2d, v2d)", reference)
        gains = TrackingGains(kp=kp, kd=kd)  # the same checks: finite, non-negative
        self.reference = reference
        self.kp = float(gains.kp)
        self.kd = float(gains.kd)

    def __call__(self, t: float, phase: str, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m at time t for the air-coordinate state (q, v) (the phase is ignored)."""
        q2d, v2d = self.reference(t)
        return self.kp * (q2d - q[3:]) + self.kd * (v2d - v[3:])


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
    mode: str = "push_off"
    last_time: float = -math.inf


class JumpController:
    """The merged ground/air controller of a vertical jump (paper, Fig. 8) with landing.

    Args:
        robot: the :class:`~jumpbot_pin.robot.Jumpbot`.
        plan: the desired push-off (:func:`~jumpbot_pin.trajectory.plan_push_off`).
        gains: Eq. (10) gains used on the ground and in the air.
        landing: :class:`LandingSettings`.

    Call it as ``controller(t, phase, q, v) -> tau``. Attribute ``mode`` tells the current regime:
    "push_off", "stop_on_ground" (push-off over but the foot still loaded), "flight", "landing".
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
        self.gravity = GRAVITY
        self.reset()

    def reset(self) -> None:
        """Forget the episode (call before reusing the controller for a new simulation)."""
        self._episode = _Episode()

    def start_in_flight(self) -> None:
        """Begin a new episode as if after a lift-off (a drop test).

        In the air the joints are brought to rest and held; the first ground call starts the landing.
        """
        self.reset()
        self._episode.flown = True

    @property
    def mode(self) -> str:
        """Current regime: "push_off", "stop_on_ground", "flight" or "landing"."""
        return self._episode.mode

    @property
    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Air-coordinate state (q (6,), v (6,)) of the crouch the plan starts from (tip at the origin)."""
        return self.robot.air_state(self.plan.q[0], self.plan.v[0])

    def desired_joints(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired (q2d, q̇2d) of the push-off at time t (joints q4 … q6), for plots and the PD baseline."""
        q, v, _ = self.plan.sample(t)
        return q[1:], v[1:]

    def __call__(self, t: float, phase: str, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m for time t (s), phase "ground"/"air" and the air-coordinate state (q, v).

        A call at t = 0 after calls at later times starts a new episode (as :meth:`reset`), so one
        controller can drive several simulations in turn. (Within a run the time may step back a little:
        a continuous controller is evaluated at the integrator's stage and event-search times.)
        """
        ep = self._episode
        if t <= 0.0 < ep.last_time:
            self.reset()
            ep = self._episode
        ep.last_time = max(ep.last_time, t)
        if phase == "air":
            return self._flight(t, q, v)
        if ep.flown:
            return self._landing(t, q, v)
        if t <= self.plan.duration:
            ep.mode = "push_off"
            d = self._push_off(t)
            return self.ground_law.tracking_torque(q[2:], v[2:], d[0:3], d[3:6], d[6:9], self.gains)
        # Push-off over, foot still loaded: bring the joints to rest; the foot unloads and the robot leaves.
        if ep.stop is None:
            ep.mode = "stop_on_ground"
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
        if not ep.flown or ep.mode != "flight":
            ep.flown = True
            ep.mode = "flight"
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
        if ep.mode != "landing":
            ep.mode = "landing"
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
