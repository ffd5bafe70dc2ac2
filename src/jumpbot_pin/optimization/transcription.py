"""The jump as a nonlinear program: direct multiple shooting over three phases, RK4, IPOPT.

Decision variables: each phase's node states X (one column per node), torques U (held over an interval of
``substeps`` RK4 steps, T / N long), and its duration T. Constraints (all hard):

- push-off on the tip hinge from the crouch at rest: Fz ≥ 0 and |Fx| ≤ μ Fz at both ends of every
  interval, lift-off at its end (Fz(x_N, u_N−1) = 0), the COG's angular momentum 0 there (no spin);
- flight from the lift-off state (tip at rest), every point above the floor, touchdown with the foot flat
  (tip and heel on the floor together) at the take-off point (height) or further on (distance), the foot
  coming down at ≤ ``touchdown_speed`` and turning slowly over the last ``approach_nodes``;
- the flat touchdown: a plastic impact whose tip and heel impulses push, inside the cone;
- landing on the flat foot: tip and heel each carry ≥ ``zmp_margin`` of the normal force, the cone; at rest
  at the end, in static balance, the COG over the middle of the foot, high enough, the trunk upright;
- in every phase: joint angles inside the limits less a margin, joint speeds below ``speed_limit``, the
  torque inside the actuators' envelope less ``torque_margin`` at the speeds of both ends of each interval
  (the RE 40: the current cap and the supply's line, ``GearedMotors.linear_envelope``).
Objective: −apex (vz² / 2g at lift-off; a set height caps vz) or −distance (or, for a set distance, the
effort), plus small ∫|τ|² dt and Σ|Δτ|² terms.
"""

from __future__ import annotations

import numpy as np

from ..dynamics.foot_contact import FloorContacts
from ..dynamics.jumpbot import Jumpbot
from ..planning.crouch import crouch_pose
from .casadi_import import ca
from .phase_dynamics import PhaseDynamics
from .problem import JumpProblem
from .symbolic import symbolic_robot

__all__ = ["JumpTranscription"]


class JumpTranscription:
    """The NLP of a :class:`~jumpbot_pin.optimization.problem.JumpProblem` for a robot (see the module).

    Attributes:
        opti: the ``casadi.Opti`` problem. variables: {"X1", "U1", "T1", "X2", …} → its variables.
        start: the crouch (4,) the push-off starts from. flat_angle: the foot's flat angle q3, rad.
        heel_length: the heel's horizontal distance from the tip with the foot flat (signed), m.
    """

    def __init__(self, robot: Jumpbot, problem: JumpProblem) -> None:
        self.robot, self.problem = robot, problem
        self.symbolic = symbolic_robot(robot.air.model)
        self.dynamics = PhaseDynamics(self.symbolic)
        foot = FloorContacts(robot.air.model, 0.0)
        self.flat_angle = float(foot.flat_angle)
        self.heel_length = float(foot.heel_offset(self.flat_angle)[0])
        self.start = crouch_pose(robot, problem.crouch.for_robot(robot))
        self.opti = opti = ca.Opti()
        n1, n2, n3 = problem.nodes
        v = self.variables = {
            "X1": opti.variable(8, n1 + 1),
            "U1": opti.variable(3, n1),
            "T1": opti.variable(),
            "X2": opti.variable(12, n2 + 1),
            "U2": opti.variable(3, n2),
            "T2": opti.variable(),
            "X3": opti.variable(6, n3 + 1),
            "U3": opti.variable(3, n3),
            "T3": opti.variable(),
        }
        lims = robot.air.limits
        self._lower = lims.lower[3:] + problem.limit_margin
        self._upper = lims.upper[3:] - problem.limit_margin
        self._push_off(v["X1"], v["U1"], v["T1"])
        foot_state = self._flight(v["X1"], v["X2"], v["U2"], v["T2"])
        self._landing(v["X2"], v["X3"], v["U3"], v["T3"], foot_state)
        if problem.height is not None:
            # the highest jump capped at the height (as the lift-off speed vz ≤ √(2 g h)): it converges like
            # the highest jump, where an equality with the effort as the objective wanders for long
            X = v["X2"]
            vz = self.symbolic.com_velocity(X[:6, 0], X[6:, 0])[1]
            opti.subject_to(vz <= float(np.sqrt(2 * self.symbolic.gravity * problem.height)))
        opti.minimize(self._objective())
        self._initial_guess()

    # -- phases -----------------------------------------------------------------------------------
    def _push_off(self, X, U, T) -> None:
        opti, p, d = self.opti, self.problem, self.dynamics
        n = p.nodes[0]
        opti.subject_to(opti.bounded(p.push_off_time[0], T, p.push_off_time[1]))
        opti.subject_to(X[:, 0] == np.r_[self.start, np.zeros(4)])
        opti.subject_to(X[:, 1:] == d.step("push_off", p.substeps[0]).map(n)(X[:, :-1], U, T / n))
        for F in (d.ground_force.map(n)(X[:, :-1], U), d.ground_force.map(n)(X[:, 1:], U)):
            opti.subject_to(ca.vec(F[1, :]) >= 0)
            opti.subject_to(ca.vec(F[0, :] - p.friction * F[1, :]) <= 0)
            opti.subject_to(ca.vec(F[0, :] + p.friction * F[1, :]) >= 0)
        opti.subject_to(d.ground_force(X[:, -1], U[:, -1])[1] == 0)  # lift-off
        air = d.ground_to_air.map(n + 1)(X)
        heights = self.symbolic.points.map(n + 1)(air[:6, :])
        opti.subject_to(ca.vec(heights) >= p.clearance)
        self._joints(X[1:4, :], X[5:8, :], U)
        opti.subject_to(self.symbolic.momentum(air[:6, -1], air[6:, -1]) == 0)  # no spin in flight

    def _flight(self, X1, X, U, T):
        opti, p, d = self.opti, self.problem, self.dynamics
        n = p.nodes[1]
        opti.subject_to(opti.bounded(p.flight_time[0], T, p.flight_time[1]))
        opti.subject_to(X[:, 0] == d.ground_to_air(X1[:, -1]))
        opti.subject_to(X[:, 1:] == d.step("flight", p.substeps[1]).map(n)(X[:, :-1], U, T / n))
        opti.subject_to(ca.vec(X[1, 1:]) >= 0)  # the tip above the floor
        heights = self.symbolic.points.map(n - 1)(X[:6, 1:-1])
        opti.subject_to(ca.vec(heights) >= p.clearance)
        self._joints(X[3:6, :], X[9:12, :], U)
        # touchdown: the foot flat on the floor, coming down
        opti.subject_to(X[1, -1] == 0)
        opti.subject_to(X[2, -1] == self.flat_angle)
        opti.subject_to(X[7, -1] <= 0)
        # the approach: over its last nodes the foot comes down slowly, nearly flat, hardly turning, so that a
        # touchdown a little early or late in the simulator is as gentle as the planned one
        speed, k = p.touchdown_speed, p.approach_nodes + 1
        heel_velocity = self.dynamics.heel_velocity.map(k)(X[:6, -k:], X[6:, -k:])
        opti.subject_to(opti.bounded(-speed, ca.vec(ca.vertcat(X[6:8, -k:], heel_velocity)), speed))
        opti.subject_to(opti.bounded(-p.approach_foot_rate, ca.vec(X[8, -k:]), p.approach_foot_rate))
        if p.objective == "height":
            opti.subject_to(X[0, -1] == 0)  # lands where it took off
        elif p.distance is not None:
            opti.subject_to(X[0, -1] == p.distance)
        else:
            opti.subject_to(X[0, -1] >= 0)
        return ca.vertcat(X[0, -1], 0, self.flat_angle)

    def _landing(self, X2, X, U, T, foot) -> None:
        opti, p, d = self.opti, self.problem, self.dynamics
        n = p.nodes[2]
        opti.subject_to(opti.bounded(p.landing_time[0], T, p.landing_time[1]))
        after, impulse = d.flat_impact(X2[:6, -1], X2[6:, -1])
        opti.subject_to(impulse[1:] >= 0)
        opti.subject_to(impulse[0] - p.friction * (impulse[1] + impulse[2]) <= 0)
        opti.subject_to(impulse[0] + p.friction * (impulse[1] + impulse[2]) >= 0)
        opti.subject_to(X[:, 0] == ca.vertcat(X2[3:6, -1], after))
        opti.subject_to(X[:, 1:] == d.step("landing", p.substeps[2]).map(n)(X[:, :-1], U, T / n, foot))
        a = p.zmp_margin
        for F in (d.flat_force.map(n)(X[:, :-1], U, foot), d.flat_force.map(n)(X[:, 1:], U, foot)):
            normal = F[1, :] + F[2, :]
            opti.subject_to(ca.vec(F[1, :] - a * normal) >= 0)
            opti.subject_to(ca.vec(F[2, :] - a * normal) >= 0)
            opti.subject_to(ca.vec(F[0, :] - p.friction * normal) <= 0)
            opti.subject_to(ca.vec(F[0, :] + p.friction * normal) >= 0)
        q_air = ca.vertcat(ca.repmat(foot, 1, n + 1), X[:3, :])
        opti.subject_to(ca.vec(self.symbolic.points.map(n + 1)(q_air)[1:, :]) >= p.clearance)
        self._joints(X[:3, :], X[3:, :], U, p.landing_torque_margin)
        # at rest, in static balance, the COG over the middle of the foot
        opti.subject_to(X[3:, -1] == 0)
        opti.subject_to(d.flat_rhs(X[:, -1], U[:, -1], foot)[3:] == 0)
        com = self.symbolic.com(q_air[:, -1])
        opti.subject_to(com[0] == foot[0] + 0.5 * self.heel_length)
        opti.subject_to(com[1] >= p.stand_height)
        trunk = foot[2] + ca.sum1(X[:3, -1])
        opti.subject_to(opti.bounded(-p.stand_lean, trunk, p.stand_lean))

    def _joints(self, q, w, U, margin: float | None = None) -> None:
        """Joint angle, speed and torque constraints of a phase (q, w: (3, N+1) joints; U: (3, N)).

        The torque is kept ``margin`` (default: the problem's ``torque_margin``) inside the envelope.
        """
        opti, p = self.opti, self.problem
        columns = q.shape[1]
        opti.subject_to(
            opti.bounded(np.repeat(self._lower, columns), ca.vec(q.T), np.repeat(self._upper, columns))
        )
        opti.subject_to(opti.bounded(-p.speed_limit, ca.vec(w), p.speed_limit))
        cap, stall, slope = self.robot.actuators.linear_envelope()
        m, n = (p.torque_margin if margin is None else margin), U.shape[1]
        opti.subject_to(opti.bounded(-np.repeat(cap - m, n), ca.vec(U.T), np.repeat(cap - m, n)))
        if np.all(np.isfinite(stall)):
            line, gain = np.repeat(stall - m, n), np.repeat(slope, n)
            for speed in (w[:, :-1], w[:, 1:]):
                opti.subject_to(ca.vec(U.T) + gain * ca.vec(speed.T) <= line)
                opti.subject_to(ca.vec(U.T) + gain * ca.vec(speed.T) >= -line)

    # -- objective and guess ----------------------------------------------------------------------
    def _objective(self):
        p, v = self.problem, self.variables
        cost = 0
        for k in "123":
            U, T, n = v["U" + k], v["T" + k], p.nodes[int(k) - 1]
            cost += p.effort_weight * ca.sumsqr(U) * T / n
            cost += p.smoothness_weight * ca.sumsqr(U[:, 1:] - U[:, :-1])
        if p.objective == "height":
            cost -= self.apex()
        elif p.distance is None:
            cost -= v["X2"][0, -1]
        return cost

    def apex(self):
        """The apex of the COG above its lift-off height, vz² / 2g at lift-off (an expression), m."""
        X = self.variables["X2"]
        vz = self.symbolic.com_velocity(X[:6, 0], X[6:, 0])[1]
        return vz**2 / (2 * self.symbolic.gravity)

    def _initial_guess(self) -> None:
        """The crouch held on the tip, a low hop of the same pose, the foot put flat and held."""
        opti, p, v, sym = self.opti, self.problem, self.variables, self.symbolic
        n1, n2, n3 = p.nodes
        q0 = np.r_[0.0, 0.0, self.start]
        hold = np.array(sym.bias(q0, np.zeros(6))).ravel()[3:]
        opti.set_initial(v["X1"], np.tile(np.r_[self.start, np.zeros(4)][:, None], n1 + 1))
        opti.set_initial(v["U1"], np.tile(hold[:, None], n1))
        opti.set_initial(v["T1"], 0.3)
        t2, hop = 0.3, 0.1
        s = np.linspace(0.0, 1.0, n2 + 1)
        x_td = 0.0 if p.objective == "height" else (p.distance or 0.3)
        turn = self.flat_angle - self.start[0]
        joints = self.start[1:] - np.array([turn, 0.0, 0.0]) * s[:, None]
        q = np.column_stack([x_td * s, 4 * hop * s * (1 - s), self.start[0] + turn * s, joints])
        w = np.gradient(q, s * t2, axis=0)
        opti.set_initial(v["X2"], np.r_[q.T, w.T])
        opti.set_initial(v["U2"], np.zeros((3, n2)))
        opti.set_initial(v["T2"], t2)
        land = joints[-1]
        q_land = np.r_[x_td, 0.0, self.flat_angle, land]
        hold = np.array(sym.bias(q_land, np.zeros(6))).ravel()[3:]
        opti.set_initial(v["X3"], np.tile(np.r_[land, np.zeros(3)][:, None], n3 + 1))
        opti.set_initial(v["U3"], np.tile(hold[:, None], n3))
        opti.set_initial(v["T3"], 0.6)
