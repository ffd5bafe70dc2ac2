"""The three phases of a jump as CasADi functions of the air model's inverse dynamics.

Every phase is the air model with some coordinates held by the floor (the held ones' equations give the
floor's force, the others' the motion):

- push-off on the tip hinge: q1 = q2 = 0 held; state x = (q3..q6, q̇3..q̇6) (8,);
  q̈ = H₂₂⁻¹(S u − b)₂ (the ground model, τ1 = 0), floor force (Fx, Fz) = τ(q, q̇, q̈)[0:2];
- flight: nothing held; x = (q, q̇) (12,), q̈ = H⁻¹(S u − b);
- landing on the flat foot: q1, q2, q3 held (the foot on the floor, ``foot`` = (x_tip, 0, flat angle));
  x = (q4..q6, q̇4..q̇6) (6,), q̈ = H₃₃⁻¹(u − b₃); the generalized forces on the held coordinates,
  τ[0:3] = (Fx, Fz_tip + Fz_heel, Fz_heel ∂z_heel/∂q3), give the tip's and heel's normal forces;
- the flat touchdown (tip and heel together, plastic, Eq. 2 with three rows): the foot stops and the joints
  keep their momentum, H₃₃ q̇⁺ = (H q̇⁻)₃; the impulse is (H (q̇⁺ − q̇⁻))[0:3], split as the forces.

Here H, b = C + g are the air model's (armature included) and S selects the driven joints.
"""

from __future__ import annotations

from .casadi_import import ca
from .symbolic import SymbolicRobot

__all__ = ["PhaseDynamics", "rk4_step", "spd_solve"]


def spd_solve(A, b):
    """A⁻¹ b for a symmetric positive definite A (a mass matrix): Cholesky A = Rᵀ R, two triangular solves.

    Two digits more accurate than ``ca.solve`` on SX (LU) at the mass matrix's condition (~1e4), and a
    smaller expression.
    """
    R = ca.chol(A)
    return ca.solve(R, ca.solve(R.T, b))


def rk4_step(rhs, x, u, h):
    """One classical Runge–Kutta step of ẋ = rhs(x, u) with u held: x(t + h)."""
    k1 = rhs(x, u)
    k2 = rhs(x + 0.5 * h * k1, u)
    k3 = rhs(x + 0.5 * h * k2, u)
    k4 = rhs(x + h * k3, u)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


class PhaseDynamics:
    """CasADi functions of each phase (see the module): right-hand sides, one RK4 step, floor forces.

    Attributes:
        ground_rhs, air_rhs, flat_rhs: (x, u) → ẋ (flat: (x, u, foot) → ẋ); :meth:`step` for RK4 steps.
        ground_force: (x, u) → (Fx, Fz) on the tip, N.
        flat_force: (x, u, foot) → (Fx, Fz_tip, Fz_heel), N.
        flat_impact: (q (6,), v⁻ (6,)) → (q̇⁺ of the joints (3,), impulse (Px, Pz_tip, Pz_heel) N s).
        ground_to_air: x (8,) → air state (12,) with the tip at rest at the origin.
        heel_velocity: (q, v) (6,), (6,) → the heel's (ẋ, ż) (2,), m/s.
    """

    def __init__(self, robot: SymbolicRobot) -> None:
        self.robot = robot
        n = robot.nv
        q, v, u = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("u", len(robot.actuated))
        H, b = robot.mass_matrix(q), robot.bias(q, v)
        drive = ca.SX.zeros(n)
        for j, k in enumerate(robot.actuated):
            drive[k] = u[j]
        # flight
        x_air = ca.vertcat(q, v)
        self.air_rhs = ca.Function("air_rhs", [x_air, u], [ca.vertcat(v, spd_solve(H, drive - b))])
        # push-off on the tip hinge (q1 = q2 = 0, at rest)
        zero2 = ca.SX.zeros(2)
        qg, vg = ca.SX.sym("qg", n - 2), ca.SX.sym("vg", n - 2)
        qa, va = ca.vertcat(zero2, qg), ca.vertcat(zero2, vg)
        Ha, ba = robot.mass_matrix(qa), robot.bias(qa, va)
        ag = spd_solve(Ha[2:, 2:], ca.substitute(drive, q, qa)[2:] - ba[2:])
        xg = ca.vertcat(qg, vg)
        self.ground_rhs = ca.Function("ground_rhs", [xg, u], [ca.vertcat(vg, ag)])
        tip_force = robot.rnea(qa, va, ca.vertcat(zero2, ag))[0:2]
        self.ground_force = ca.Function("ground_force", [xg, u], [tip_force])
        self.ground_to_air = ca.Function("ground_to_air", [xg], [ca.vertcat(qa, va)])
        # landing on the flat foot (q1, q2, q3 held at ``foot``, at rest)
        foot = ca.SX.sym("foot", 3)
        qj, vj = ca.SX.sym("qj", n - 3), ca.SX.sym("vj", n - 3)
        qf, vf = ca.vertcat(foot, qj), ca.vertcat(ca.SX.zeros(3), vj)
        Hf, bf = robot.mass_matrix(qf), robot.bias(qf, vf)
        af = spd_solve(Hf[3:, 3:], u - bf[3:])
        xf = ca.vertcat(qj, vj)
        self.flat_rhs = ca.Function("flat_rhs", [xf, u, foot], [ca.vertcat(vj, af)])
        heel_lever = ca.jacobian(robot.heel(qf)[1], qf)[2]  # ∂z_heel/∂q3 (the foot fixed)
        held = robot.rnea(qf, vf, ca.vertcat(ca.SX.zeros(3), af))[0:3]
        self.flat_force = ca.Function("flat_force", [xf, u, foot], [self._split(held, heel_lever)])
        # the flat touchdown
        Hq = robot.mass_matrix(q)
        after = spd_solve(Hq[3:, 3:], (Hq @ v)[3:])
        impulse = (Hq @ (ca.vertcat(ca.SX.zeros(3), after) - v))[0:3]
        lever = ca.jacobian(robot.heel(q)[1], q)[2]
        self.flat_impact = ca.Function("flat_impact", [q, v], [after, self._split(impulse, lever)])
        self.heel_velocity = ca.Function("heel_velocity", [q, v], [ca.jtimes(robot.heel(q), q, v)])
        self._steps = {}

    def step(self, phase: str, substeps: int = 1):
        """(x, u, h) → x after ``substeps`` RK4 steps of h / substeps (flat: (x, u, h, foot)); cached."""
        key = (phase, int(substeps))
        if key not in self._steps:
            n, nu = self.robot.nv, len(self.robot.actuated)
            size = {"push_off": 2 * (n - 2), "flight": 2 * n, "landing": 2 * (n - 3)}[phase]
            x, u, h = ca.SX.sym("x", size), ca.SX.sym("u", nu), ca.SX.sym("h")
            foot = ca.SX.sym("foot", 3)
            if phase == "push_off":
                rhs, args = self.ground_rhs, [x, u, h]
            elif phase == "flight":
                rhs, args = self.air_rhs, [x, u, h]
            else:
                rhs, args = (lambda y, w: self.flat_rhs(y, w, foot)), [x, u, h, foot]
            y = x
            for _ in range(int(substeps)):
                y = rk4_step(rhs, y, u, h / substeps)
            self._steps[key] = ca.Function(f"{phase}_step_{substeps}", args, [y])
        return self._steps[key]

    @staticmethod
    def _split(generalized, heel_lever):
        """(Fx, Fz_tip, Fz_heel) from the generalized forces on (q1, q2, q3) of the flat foot."""
        heel = generalized[2] / heel_lever
        return ca.vertcat(generalized[0], generalized[1] - heel, heel)
