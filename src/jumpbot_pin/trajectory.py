"""Desired push-off motion of a vertical jump, from COG and ZMP conditions (paper, Section 3.3).

Conditions during push-off (foot tip pinned, hinge passive):
- the COG rises straight up above the tip: x_c = x_tip, z_c = z_d(t);
- the ZMP stays at the tip (the only point the foot can carry load on): no moment about the tip beyond
  gravity's, i.e. the first row of Eq. (5) with τ1 = 0 holds along the motion. With x_c = x_tip and the COG
  moving vertically, this keeps the angular momentum about the COG at zero;
- the one remaining redundancy of the three joints (two COG coordinates for three joints, once q3 is fixed
  by the passive hinge) is resolved by a trunk-angle profile θ_trunk(t) = q3+q4+q5+q6, a quintic from the
  crouch lean to the take-off lean.

z_d(t) is the quintic with z(0) = z0, ż(0) = z̈(0) = 0 (start at rest) and z(T) = z0 + rise, ż(T) = v_to,
z̈(T) = −g, so the vertical ground reaction M (z̈ + g) falls to zero exactly at T: lift-off. The take-off
velocity sets the jump: apex height above the lift-off COG h = v_to² / (2 g).

The desired joint trajectory (q2d, q̇2d, q̈2d) is obtained by integrating the accelerations of
:class:`~jumpbot_pin.task_space.GroundTaskSolver` (COG Jacobian, passive row, trunk row) with RK4 from the
crouch at rest; the inverse dynamics of that motion through Eq. (8) gives the motor torques it needs, which
are checked against the 20 N m limit before any simulation.
"""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from .errors import InfeasibleJumpError, InvalidArgumentError, JumpbotError
from .robot import Jumpbot
from .task_space import GroundTaskSolver

__all__ = [
    "JumpTarget",
    "PushOffPlan",
    "JumpPlanningError",
    "GRAVITY",
    "Quintic",
    "HermiteTable",
    "crouch_pose",
    "plan_push_off",
    "largest_feasible_height",
]


class JumpPlanningError(JumpbotError):
    """The desired push-off motion breaks a constraint other than torque (joint limit, heel, profile).

    Attributes:
        constraint: which constraint ("joint_limit", "heel", "speed", "profile", "pose").
        problem: what is wrong. time: time along the push-off, s (None when not tied to a time).
    """

    def __init__(self, constraint: str, problem: str, time: float | None = None) -> None:
        self.constraint = constraint
        self.problem = problem
        self.time = time
        super().__init__(problem if time is None else f"{problem} (at t = {time:.3f} s of the push-off)")


#: Magnitude of gravity, m/s² (that of the Pinocchio models, whose gravity is −9.81 along z).
GRAVITY = 9.81


def _is_real(value) -> bool:
    """A real number (int, float, numpy scalar), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


@dataclass(frozen=True)
class Quintic:
    """Fifth-order polynomial p(t) on [0, T] matching position, velocity and acceleration at both ends."""

    duration: float
    coefficients: np.ndarray  # (6,) or (6, k), lowest order first, in normalised time s = t / T

    @classmethod
    def fit(cls, duration: float, start, end) -> Quintic:
        """Quintic from ``start`` = (p0, v0, a0) to ``end`` = (p1, v1, a1) (scalars or arrays) over T."""
        T = float(duration) if _is_real(duration) else math.nan
        if not (math.isfinite(T) and T > 0):
            raise InvalidArgumentError("duration", "expected a finite positive duration (s)", duration)
        p0, v0, a0 = (np.asarray(x, dtype=float) for x in start)
        p1, v1, a1 = (np.asarray(x, dtype=float) for x in end)
        v0s, a0s, v1s, a1s = v0 * T, a0 * T * T, v1 * T, a1 * T * T
        c0, c1, c2 = p0, v0s, 0.5 * a0s
        d = p1 - (c0 + c1 + c2)
        e = v1s - (c1 + 2 * c2)
        f = a1s - 2 * c2
        c3 = 10 * d - 4 * e + 0.5 * f
        c4 = -15 * d + 7 * e - f
        c5 = 6 * d - 3 * e + 0.5 * f
        return cls(T, np.array([c0, c1, c2, c3, c4, c5]))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, ṗ, p̈) at time t, with t clamped to [0, T]; one matrix product."""
        T = self.duration
        s = min(max(t / T, 0.0), 1.0)
        s2 = s * s
        s3 = s2 * s
        u, w = 1.0 / T, 1.0 / (T * T)
        basis = np.array(
            [
                [1.0, s, s2, s3, s2 * s2, s3 * s2],
                [0.0, u, 2 * s * u, 3 * s2 * u, 4 * s3 * u, 5 * s2 * s2 * u],
                [0.0, 0.0, 2 * w, 6 * s * w, 12 * s2 * w, 20 * s3 * w],
            ]
        )
        values = basis @ self.coefficients
        return values[0], values[1], values[2]

    def feedforward(self, t: float, kp: float, kd: float) -> np.ndarray:
        """p̈ + kp p + kd ṗ at time t (clamped to [0, T]): the part of Eq. (10) known in advance.

        With it, q̈2c = feedforward − kp q − kd q̇ (one matrix product instead of three).
        """
        T = self.duration
        s = min(max(t / T, 0.0), 1.0)
        s2 = s * s
        s3 = s2 * s
        u, w = kd / T, 1.0 / (T * T)
        weights = np.array(
            [
                kp,
                kp * s + u,
                kp * s2 + 2 * s * u + 2 * w,
                kp * s3 + 3 * s2 * u + 6 * s * w,
                kp * s2 * s2 + 4 * s3 * u + 12 * s2 * w,
                kp * s3 * s2 + 5 * s2 * s2 * u + 20 * s3 * w,
            ]
        )
        return weights @ self.coefficients

    def scalar(self, t: float) -> tuple[float, float, float]:
        """(p, ṗ, p̈) of a scalar quintic at time t (clamped to [0, T]), as Python floats."""
        T = self.duration
        s = min(max(t / T, 0.0), 1.0)
        c0, c1, c2, c3, c4, c5 = self.coefficients.tolist()
        p = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        dp = (c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))) / T
        ddp = (2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))) / (T * T)
        return p, dp, ddp


@dataclass(frozen=True)
class JumpTarget:
    """What jump to make and how (SI units).

    Attributes:
        height: apex COG height above the lift-off COG height, m (> 0).
        push_off_duration: T, from the crouch at rest to lift-off, s. None: the longest T whose COG
            profile starts upward with a margin, T solving 1.25 (0.4 v_to T + 0.05 g T²) = rise (the cubic
            coefficient of the quintic is then positive).
        crouch_height: COG height above the tip at the start, m.
        rise: COG rise during the push-off, m.
        crouch_foot_angle: q3 at the start, rad (foot raised on its tip: below 0.87 rad, the flat foot).
        crouch_trunk_angle, takeoff_trunk_angle: θ_trunk = q3+q4+q5+q6 at start and lift-off, rad.
        torque_limit: motor torque limit, N m; None: the robot's own (its URDF effort limits, 20 N m for
            the RE 40: 2.5 N m stall × gear 8).
        torque_margin: torque the desired push-off must leave free for the feedback of Eq. (10), N m; a
            push-off is feasible when its peak torque is at most torque_limit − torque_margin.
        step: integration step of the desired motion, s.
    """

    height: float = 0.10
    push_off_duration: float | None = None
    crouch_height: float = 0.32
    rise: float = 0.12
    crouch_foot_angle: float = 0.45
    crouch_trunk_angle: float = -0.45
    takeoff_trunk_angle: float = -0.15
    torque_limit: float | None = None
    torque_margin: float = 1.0
    step: float = 5e-4

    def __post_init__(self) -> None:
        for name in ("height", "push_off_duration", "crouch_height", "rise", "torque_limit", "step"):
            value = getattr(self, name)
            if value is None and name in ("push_off_duration", "torque_limit"):
                continue
            if not _is_real(value) or not math.isfinite(value) or value <= 0:
                raise InvalidArgumentError(name, "expected a finite positive number", value)
        for name in ("crouch_foot_angle", "crouch_trunk_angle", "takeoff_trunk_angle"):
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value):
                raise InvalidArgumentError(name, "expected a finite number (rad)", value)
        limit = math.inf if self.torque_limit is None else self.torque_limit
        if not (_is_real(self.torque_margin) and 0 <= self.torque_margin < limit):
            raise InvalidArgumentError(
                "torque_margin", "expected a number in [0, torque_limit) N m", self.torque_margin
            )
        if self.step > self.duration / 20:
            if self.push_off_duration is not None:
                raise InvalidArgumentError(
                    "push_off_duration",
                    f"a push-off of {self.duration:.4f} s is too short: at least {20 * self.step:.3f} s",
                    self.push_off_duration,
                )
            raise InvalidArgumentError("step", "must be at most 1/20 of the push-off duration", self.step)

    @staticmethod
    def default_duration(height: float, rise: float, margin: float = 1.25) -> float:
        """Push-off duration T (s) solving margin · (0.4 v_to T + 0.05 g T²) = rise, v_to = sqrt(2 g h)."""
        for name, value in (("height", height), ("rise", rise)):
            if not (_is_real(value) and math.isfinite(value) and value > 0):
                raise InvalidArgumentError(name, "expected a finite positive number", value)
        v = math.sqrt(2.0 * GRAVITY * height)
        a, b, c = 0.05 * GRAVITY, 0.4 * v, -rise / margin
        return (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)

    @property
    def usable_torque(self) -> float:
        """torque_limit − torque_margin, N m: the most the desired push-off may need (inf when unset)."""
        return math.inf if self.torque_limit is None else self.torque_limit - self.torque_margin

    def for_robot(self, robot: Jumpbot) -> JumpTarget:
        """The target with ``torque_limit`` set to the robot's smallest motor limit when it is None."""
        if self.torque_limit is not None:
            return self
        return replace(self, torque_limit=float(np.min(robot.torque_limit)))

    @property
    def duration(self) -> float:
        """The push-off duration used, s: ``push_off_duration`` or, when None, :meth:`default_duration`."""
        if self.push_off_duration is not None:
            return float(self.push_off_duration)
        return self.default_duration(self.height, self.rise)

    @property
    def takeoff_velocity(self) -> float:
        """v_to = sqrt(2 g h), m/s (g = GRAVITY = 9.81 m/s²)."""
        return math.sqrt(2.0 * GRAVITY * self.height)


@dataclass(frozen=True)
class PushOffPlan:
    """The desired push-off motion, tabulated at ``target.step``, and what it needs.

    Attributes:
        target: the :class:`JumpTarget`.
        t: (N,) s. q, v, a: (N, 4) ground coordinates (q3 … q6), rad, rad/s, rad/s².
        tau: (N, 3) motor torques by Eq. (8), N m. passive_torque: (N,) residual torque at the hinge, N m
            (zero for a motion consistent with the passive hinge).
        grf: (N, 2) ground reaction (Fx, Fz), N. com: (N, 2) m. com_velocity: (N, 2) m/s.
        angular_momentum: (N,) about the COG, kg m²/s.
    """

    target: JumpTarget
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    passive_torque: np.ndarray
    grf: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    angular_momentum: np.ndarray
    gravity: float = field(default=GRAVITY)

    @property
    def duration(self) -> float:
        """Push-off duration T, s."""
        return float(self.t[-1])

    @property
    def peak_torque(self) -> np.ndarray:
        """(3,) largest |τ| per joint along the push-off, N m."""
        return np.max(np.abs(self.tau), axis=0)

    @property
    def takeoff_velocity(self) -> float:
        """Planned vertical COG velocity at lift-off, m/s."""
        return float(self.com_velocity[-1, 1])

    @property
    def planned_height(self) -> float:
        """v_to² / (2 g), m."""
        return self.takeoff_velocity**2 / (2 * self.gravity)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (q, q̇, q̈) (each (4,)) at time t ∈ [0, T], by cubic Hermite interpolation of the table.

        q is interpolated from (q, q̇) at the table's ends of the interval, q̇ from (q̇, q̈), q̈ linearly.
        Outside [0, T] the end values are returned.
        """
        out = self._full_sampler(t)
        return out[0:4].copy(), out[4:8].copy(), out[8:12].copy()

    @functools.cached_property
    def _full_sampler(self) -> HermiteTable:
        return self.sampler()

    def sampler(self, columns=slice(None)) -> HermiteTable:
        """A fast evaluator t ↦ (q, q̇, q̈)[columns] stacked in one array (see :class:`HermiteTable`)."""
        return HermiteTable(self.t, self.q[:, columns], self.v[:, columns], self.a[:, columns])


class HermiteTable:
    """Piecewise-cubic evaluation of a tabulated motion, one small matrix product per call.

    For the interval [t_k, t_k+1] with s = (t − t_k)/h, the stacked output (q, q̇, q̈) (3 m values) is
    ``coefficients[k] @ (1, s, s², s³)``; q is the cubic Hermite interpolant of (q, q̇), q̇ that of
    (q̇, q̈), and q̈ the linear interpolant. Outside the table the end values are returned.

    Args:
        t: (N,) equally spaced times, s. q, v, a: (N, m) positions, rates and accelerations.
    """

    def __init__(self, t: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
        n = len(t) - 1
        h = (t[-1] - t[0]) / n
        self.start, self.step, self.intervals = float(t[0]), float(h), n
        m = q.shape[1]

        def cubic(p0, d0, p1, d1):
            # Hermite p(s) = p0 h00 + h d0 h10 + p1 h01 + h d1 h11 in monomials of s.
            return np.stack(
                [p0, h * d0, -3 * p0 - 2 * h * d0 + 3 * p1 - h * d1, 2 * p0 + h * d0 - 2 * p1 + h * d1],
                axis=-1,
            )

        coefficients = np.zeros((n, 3 * m, 4))
        coefficients[:, :m] = cubic(q[:-1], v[:-1], q[1:], v[1:])
        coefficients[:, m : 2 * m] = cubic(v[:-1], a[:-1], v[1:], a[1:])
        coefficients[:, 2 * m :, 0] = a[:-1]
        coefficients[:, 2 * m :, 1] = a[1:] - a[:-1]
        self.coefficients = coefficients
        self.first = np.concatenate([q[0], v[0], a[0]])
        self.last = np.concatenate([q[-1], v[-1], a[-1]])
        self._basis = np.ones(4)

    def __call__(self, t: float) -> np.ndarray:
        """Stacked (q, q̇, q̈) at time t, (3 m,); a fresh array."""
        s = (t - self.start) / self.step
        if s <= 0.0:
            return self.first.copy()
        k = int(s)
        if k >= self.intervals:
            return self.last.copy()
        s -= k
        basis = self._basis
        basis[1] = s
        basis[2] = s * s
        basis[3] = s * s * s
        return self.coefficients[k] @ basis


def crouch_pose(robot: Jumpbot, target: JumpTarget) -> np.ndarray:
    """Ground pose (4,) of the crouch: COG above the tip at ``crouch_height``, given foot and trunk angles.

    Raises:
        JumpPlanningError: no such pose within the joint limits.
    """
    ground = robot.ground
    q3, trunk = target.crouch_foot_angle, target.crouch_trunk_angle
    lower, upper = ground.limits.lower, ground.limits.upper

    def pose(x):
        return np.array([q3, x[0], x[1], trunk - q3 - x[0] - x[1]])

    def residual(x):
        com = ground.com(pose(x))
        return [com[0], com[1] - target.crouch_height]

    guess = np.clip([-1.0, 1.5], lower[1:3], upper[1:3])
    sol = least_squares(residual, guess, bounds=(lower[1:3], upper[1:3]), xtol=1e-14, ftol=1e-14)
    q = pose(sol.x)
    if np.max(np.abs(sol.fun)) > 1e-7:
        raise JumpPlanningError(
            "pose", f"no crouch with the COG {target.crouch_height:.3f} m above the tip for these angles"
        )
    if not (np.all(q >= lower) and np.all(q <= upper)):
        raise JumpPlanningError(
            "joint_limit", f"the crouch {np.round(q, 3).tolist()} leaves the joint limits"
        )
    return q


def plan_push_off(robot: Jumpbot, target: JumpTarget, *, check_torque: bool = True) -> PushOffPlan:
    """Integrate the desired push-off of ``target`` and check it (torque, joint limits and speeds, heel).

    Raises:
        InfeasibleJumpError: the motion needs more than ``target.torque_limit − torque_margin`` (the
            robot's motor limit when unset), or a joint speed or angle the robot does not have, with the
            largest feasible height found by bisection.
        JumpPlanningError: the motion breaks another constraint (the heel, the COG profile, the crouch).
    """
    target = target.for_robot(robot)
    try:
        plan = _integrate(robot, target)
    except JumpPlanningError as exc:
        if exc.constraint not in ("speed", "joint_limit") or not check_torque:
            raise
        best = largest_feasible_height(robot, target)
        if best is None or best >= target.height:
            raise
        raise InfeasibleJumpError(
            target.height,
            best,
            math.nan,
            target.torque_limit,
            target.torque_margin,
            reason=f"is out of reach: {exc}",
        ) from None
    if check_torque and np.max(plan.peak_torque) > target.usable_torque:
        best = largest_feasible_height(robot, target)
        raise InfeasibleJumpError(
            target.height, best, float(np.max(plan.peak_torque)), target.torque_limit, target.torque_margin
        )
    return plan


def largest_feasible_height(robot: Jumpbot, target: JumpTarget, *, tolerance: float = 1e-3) -> float | None:
    """Largest jump height (m) whose push-off stays within the torque and other limits, by bisection.

    Searched between 1 mm and ``target.height`` with the other settings of ``target``; None if even 1 mm
    is infeasible.
    """
    target = target.for_robot(robot)

    def feasible(height: float) -> bool:
        try:
            plan = _integrate(robot, replace(target, height=height))
        except JumpPlanningError:
            return False
        return bool(np.max(plan.peak_torque) <= target.usable_torque)

    low, high = 1e-3, float(target.height)
    if not feasible(low):
        return None
    if feasible(high):
        return high
    while high - low > tolerance:
        mid = 0.5 * (low + high)
        if feasible(mid):
            low = mid
        else:
            high = mid
    return low


def _integrate(robot: Jumpbot, target: JumpTarget) -> PushOffPlan:
    g = GRAVITY
    T = target.duration
    z0 = target.crouch_height
    v_to = target.takeoff_velocity
    height = Quintic.fit(T, (z0, 0.0, 0.0), (z0 + target.rise, v_to, -g))
    trunk = Quintic.fit(T, (target.crouch_trunk_angle, 0.0, 0.0), (target.takeoff_trunk_angle, 0.0, 0.0))
    # The vertical reaction M (z̈ + g) must stay positive before T and the COG must keep rising.
    for s in np.linspace(0.0, 1.0, 201)[:-1]:
        _, dz, ddz = height(s * T)
        if ddz + g <= 0.0 or (s > 0 and dz <= 0.0):
            raise JumpPlanningError(
                "profile",
                f"with rise {target.rise:.3f} m over {T:.3f} s the COG profile for v_to = {v_to:.2f} m/s "
                "would unload the foot or move down before lift-off; change rise or push_off_duration",
                s * T,
            )

    q = crouch_pose(robot, target)
    solver = GroundTaskSolver(robot.ground.model)
    h = target.step
    n = int(round(T / h))
    h = T / n
    kp_x, kd_x = 400.0, 40.0
    kp_z, kd_z = 400.0, 40.0
    kp_t, kd_t = 400.0, 40.0

    def acceleration(t, q, v):
        st = solver.state(q, v)
        zd, dzd, ddzd = height(t)
        th, dth, ddth = trunk(t)
        ax = -kp_x * st.com[0] - kd_x * st.com_velocity[0]
        az = ddzd + kp_z * (zd - st.com[1]) + kd_z * (dzd - st.com_velocity[1])
        at = ddth + kp_t * (th - st.trunk_angle) + kd_t * (dth - st.trunk_rate)
        return solver.accelerations(q, v, np.array([ax, az]), at)

    ts = np.linspace(0.0, T, n + 1)
    qs = np.empty((n + 1, 4))
    vs = np.empty((n + 1, 4))
    v = np.zeros(4)
    for k in range(n + 1):
        qs[k], vs[k] = q, v
        if k == n:
            break
        t = ts[k]
        k1q, k1v = v, acceleration(t, q, v)
        k2q, k2v = v + 0.5 * h * k1v, acceleration(t + 0.5 * h, q + 0.5 * h * k1q, v + 0.5 * h * k1v)
        k3q, k3v = v + 0.5 * h * k2v, acceleration(t + 0.5 * h, q + 0.5 * h * k2q, v + 0.5 * h * k2v)
        k4q, k4v = v + h * k3v, acceleration(t + h, q + h * k3q, v + h * k3v)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if not np.all(np.isfinite(q)):
            raise JumpPlanningError("profile", "the desired motion diverged", t)

    air = robot.air.model
    air_data = air.createData()
    ground_model = robot.ground.model
    ground_data = ground_model.createData()
    a_s = np.empty((n + 1, 4))
    taus = np.empty((n + 1, 3))
    passive = np.empty(n + 1)
    grf = np.empty((n + 1, 2))
    com = np.empty((n + 1, 2))
    vcom = np.empty((n + 1, 2))
    momentum = np.empty(n + 1)
    q_air = np.zeros(6)
    v_air = np.zeros(6)
    a_air = np.zeros(6)
    for k in range(n + 1):
        a_s[k] = acceleration(ts[k], qs[k], vs[k])
        forces = pin.rnea(ground_model, ground_data, qs[k], vs[k], a_s[k])
        passive[k], taus[k] = forces[0], forces[1:]
        q_air[2:], v_air[2:], a_air[2:] = qs[k], vs[k], a_s[k]
        grf[k] = pin.rnea(air, air_data, q_air, v_air, a_air)[:2]
        st = solver.state(qs[k], vs[k])
        com[k], vcom[k], momentum[k] = st.com, st.com_velocity, st.angular_momentum

    lower, upper = robot.ground.limits.lower, robot.ground.limits.upper
    bad = np.argwhere((qs < lower - 1e-9) | (qs > upper + 1e-9))
    if bad.size:
        k, j = bad[0]
        name = robot.ground.joint_names[j]
        raise JumpPlanningError(
            "joint_limit",
            f"the desired motion takes joint '{name}' to {qs[k, j]:.3f} rad, outside "
            f"[{lower[j]:.2f}, {upper[j]:.2f}]",
            float(ts[k]),
        )
    speed_limit = robot.ground.limits.velocity
    fast = np.argwhere(np.abs(vs) > speed_limit)
    if fast.size:
        k, j = fast[0]
        raise JumpPlanningError(
            "speed", f"joint '{robot.ground.joint_names[j]}' would need {vs[k, j]:.1f} rad/s", float(ts[k])
        )
    heel = robot.ground.frame_id("heel")
    for k in range(n + 1):
        pin.framesForwardKinematics(ground_model, ground_data, qs[k])
        if ground_data.oMf[heel].translation[2] <= 0.0:
            raise JumpPlanningError("heel", "the desired motion puts the heel on the floor", float(ts[k]))
    return PushOffPlan(
        target=target,
        t=ts,
        q=qs,
        v=vs,
        a=a_s,
        tau=taus,
        passive_torque=passive,
        grf=grf,
        com=com,
        com_velocity=vcom,
        angular_momentum=momentum,
        gravity=g,
    )
