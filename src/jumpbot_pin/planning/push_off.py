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
:class:`~jumpbot_pin.dynamics.task_space.GroundTaskSolver` (COG Jacobian, passive row, trunk row) with RK4
from the crouch at rest (:func:`desired_push_off`); the inverse dynamics of that motion through Eq. (8) gives
the motor torques it needs, which :mod:`~jumpbot_pin.planning.feasibility` checks against the motor limit
before any simulation.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..dynamics.jumpbot import GRAVITY, Jumpbot
from ..dynamics.task_space import GroundTaskSolver
from ..errors import JumpPlanningError
from ..numerics import rk4_second_order_step
from .crouch import crouch_pose
from .polynomials import HermiteTable, Quintic
from .target import JumpTarget

__all__ = ["PushOffPlan", "desired_push_off"]

#: Gains (1/s², 1/s) that hold the integrated motion on its COG and trunk profiles (x, z, trunk).
_PROFILE_GAINS = ((400.0, 40.0), (400.0, 40.0), (400.0, 40.0))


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


def desired_push_off(robot: Jumpbot, target: JumpTarget) -> PushOffPlan:
    """Integrate the desired push-off of ``target`` from its crouch and tabulate what it needs.

    Checks the COG profile, the joint limits and speeds and the heel (not the torque: see
    :func:`~jumpbot_pin.planning.feasibility.plan_push_off`).

    Raises:
        JumpPlanningError: the motion breaks a constraint other than torque.
    """
    T = target.duration
    v_to = target.takeoff_velocity
    z0 = target.crouch_height
    height = Quintic.fit(T, (z0, 0.0, 0.0), (z0 + target.rise, v_to, -GRAVITY))
    trunk = Quintic.fit(T, (target.crouch_trunk_angle, 0.0, 0.0), (target.takeoff_trunk_angle, 0.0, 0.0))
    _check_profile(height, target)
    solver = GroundTaskSolver(robot.ground.model)
    acceleration = _task_acceleration(solver, height, trunk)
    ts, qs, vs = _integrate(acceleration, crouch_pose(robot, target), T, target.step)
    tables = _tabulate(robot, solver, acceleration, ts, qs, vs)
    _check_limits(robot, ts, qs, vs)
    return PushOffPlan(target=target, t=ts, q=qs, v=vs, gravity=GRAVITY, **tables)


def _check_profile(height: Quintic, target: JumpTarget) -> None:
    """The vertical reaction M (z̈ + g) must stay positive before T and the COG must keep rising."""
    T = height.duration
    for s in np.linspace(0.0, 1.0, 201)[:-1]:
        _, dz, ddz = height(s * T)
        if ddz + GRAVITY <= 0.0 or (s > 0 and dz <= 0.0):
            raise JumpPlanningError(
                "profile",
                f"with rise {target.rise:.3f} m over {T:.3f} s the COG profile for "
                f"v_to = {target.takeoff_velocity:.2f} m/s "
                "would unload the foot or move down before lift-off; change rise or push_off_duration",
                s * T,
            )


def _task_acceleration(
    solver: GroundTaskSolver, height: Quintic, trunk: Quintic
) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    """q̈(t, q, q̇) (4,) tracking x_c = 0, z_c = height(t), θ_trunk = trunk(t) under τ1 = 0."""
    (kp_x, kd_x), (kp_z, kd_z), (kp_t, kd_t) = _PROFILE_GAINS

    def acceleration(t, q, v):
        st = solver.state(q, v)
        zd, dzd, ddzd = height(t)
        th, dth, ddth = trunk(t)
        ax = -kp_x * st.com[0] - kd_x * st.com_velocity[0]
        az = ddzd + kp_z * (zd - st.com[1]) + kd_z * (dzd - st.com_velocity[1])
        at = ddth + kp_t * (th - st.trunk_angle) + kd_t * (dth - st.trunk_rate)
        return solver.accelerations(q, v, np.array([ax, az]), at)

    return acceleration


def _integrate(acceleration, q: np.ndarray, duration: float, step: float):
    """RK4 from (q, 0) over ``duration`` in steps of about ``step``: (t (N,), q (N, 4), q̇ (N, 4))."""
    n = int(round(duration / step))
    h = duration / n
    ts = np.linspace(0.0, duration, n + 1)
    qs = np.empty((n + 1, 4))
    vs = np.empty((n + 1, 4))
    v = np.zeros(4)
    for k in range(n + 1):
        qs[k], vs[k] = q, v
        if k == n:
            break
        q, v = rk4_second_order_step(acceleration, ts[k], q, v, h)
        if not np.all(np.isfinite(q)):
            raise JumpPlanningError("profile", "the desired motion diverged", ts[k])
    return ts, qs, vs


def _tabulate(robot: Jumpbot, solver: GroundTaskSolver, acceleration, ts, qs, vs) -> dict[str, np.ndarray]:
    """q̈, motor and hinge torques (Eq. 8 by RNEA), ground reaction, COG and momentum at every row."""
    ground_model = robot.ground.model
    ground_data = ground_model.createData()
    contact = robot.contact()
    n = len(ts)
    out = {
        "a": np.empty((n, 4)),
        "tau": np.empty((n, 3)),
        "passive_torque": np.empty(n),
        "grf": np.empty((n, 2)),
        "com": np.empty((n, 2)),
        "com_velocity": np.empty((n, 2)),
        "angular_momentum": np.empty(n),
    }
    for k in range(n):
        a = out["a"][k] = acceleration(ts[k], qs[k], vs[k])
        forces = pin.rnea(ground_model, ground_data, qs[k], vs[k], a)
        out["passive_torque"][k], out["tau"][k] = forces[0], forces[1:]
        out["grf"][k] = contact.reaction(qs[k], vs[k], a)
        st = solver.state(qs[k], vs[k])
        out["com"][k], out["com_velocity"][k], out["angular_momentum"][k] = (
            st.com,
            st.com_velocity,
            st.angular_momentum,
        )
    return out


def _check_limits(robot: Jumpbot, ts, qs, vs) -> None:
    """Joint angle and speed limits and the heel above the floor along the desired motion."""
    ground = robot.ground
    lower, upper = ground.limits.lower, ground.limits.upper
    bad = np.argwhere((qs < lower - 1e-9) | (qs > upper + 1e-9))
    if bad.size:
        k, j = bad[0]
        raise JumpPlanningError(
            "joint_limit",
            f"the desired motion takes joint '{ground.joint_names[j]}' to {qs[k, j]:.3f} rad, outside "
            f"[{lower[j]:.2f}, {upper[j]:.2f}]",
            float(ts[k]),
        )
    fast = np.argwhere(np.abs(vs) > ground.limits.velocity)
    if fast.size:
        k, j = fast[0]
        raise JumpPlanningError(
            "speed", f"joint '{ground.joint_names[j]}' would need {vs[k, j]:.1f} rad/s", float(ts[k])
        )
    data = ground.model.createData()
    heel = ground.frame_id("heel")
    for k in range(len(ts)):
        pin.framesForwardKinematics(ground.model, data, qs[k])
        if data.oMf[heel].translation[2] <= 0.0:
            raise JumpPlanningError("heel", "the desired motion puts the heel on the floor", float(ts[k]))
