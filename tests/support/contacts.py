"""Independent references for tests/test_contacts.py: Pinocchio's own rows, impulses, KKT and ADMM solves.

Nothing here calls :mod:`jumpbot_pin.dynamics.foot_contact`: the floor's rows are the LOCAL_WORLD_ALIGNED
frame Jacobians of "foot_tip" and "heel" (x = row 0, z = row 2), their drifts Pinocchio's classical
accelerations, the constrained solves plain NumPy KKT systems, and the oracle of the mode choice Pinocchio
4.1's ADMM constraint solver (see docs/contact-solvers.md). Plus the random starts of the drop campaign and
small readers of a SimulationResult (normal forces, heel height, slip speeds, duplicated events).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

POINT_FRAMES = {"tip": "foot_tip", "heel": "heel"}
LWA = pin.LOCAL_WORLD_ALIGNED
X, Z = 0, 2


def symmetric(upper: np.ndarray) -> np.ndarray:
    """The full matrix of a Pinocchio result that fills only the upper triangle (crba, computeMinverse)."""
    return np.triu(upper) + np.triu(upper, 1).T


def mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """H(q) (6, 6), armature included (CRBA)."""
    return symmetric(pin.crba(model, data, q))


def kinetic_energy(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray) -> float:
    """½ q̇ᵀ H q̇, J."""
    return 0.5 * float(v @ mass_matrix(model, data, q) @ v)


def point_rows(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray | None = None) -> dict:
    """{"tip", "heel"} → (J (2, 6) world x and z rows, γ (2,) their drift J̇ q̇) from Pinocchio's frames."""
    v = np.zeros(model.nv) if v is None else v
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    out = {}
    for name, frame in POINT_FRAMES.items():
        fid = model.getFrameId(frame)
        jac = pin.getFrameJacobian(model, data, fid, LWA)[[X, Z]]
        drift = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear[[X, Z]]
        out[name] = (jac.copy(), drift.copy())
    return out


def flat_block_rows(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """The three independent rows of a flat foot held on the floor (3, 6): tip x, tip z, heel z."""
    rows = point_rows(model, data, q)
    return np.vstack((rows["tip"][0][0], rows["tip"][0][1], rows["heel"][0][1]))


def impulse_dynamics(model: pin.Model, data: pin.Data, q, v_before, rows: np.ndarray):
    """(q̇ after (nv,), impulses (m,)) of a plastic impact on ``rows`` by ``pin.impulseDynamics``."""
    v_after = np.array(pin.impulseDynamics(model, data, q, v_before, rows, 0.0, 0.0))
    return v_after, np.array(data.impulse_c).copy()


def flat_slide_kkt(model: pin.Model, data: pin.Data, q, v, tau3, mu: float, slip: int):
    """A flat foot sliding the way ``slip`` (±1): (q̈ (6,), Fz tip, Fz heel), a KKT solve of its own.

    H q̈ − J_z,tipᵀ λ_t − J_z,heelᵀ λ_h + μ s J_xᵀ (λ_t + λ_h) = τ − C − g,   J_z q̈ + γ_z = 0 (both points)
    """
    rows = point_rows(model, data, q, v)
    (jt, gt), (jh, gh) = rows["tip"], rows["heel"]
    H = mass_matrix(model, data, q)
    tau = np.zeros(6)
    tau[3:] = tau3
    bias = pin.nonLinearEffects(model, data, q, v)
    W = np.vstack((jt[1] - mu * slip * jt[0], jh[1] - mu * slip * jh[0]))
    J = np.vstack((jt[1], jh[1]))
    kkt = np.block([[H, -W.T], [J, np.zeros((2, 2))]])
    sol = np.linalg.solve(kkt, np.concatenate((tau - bias, -np.array([gt[1], gh[1]]))))
    return sol[:6], sol[6], sol[7]


def com_acceleration(model: pin.Model, data: pin.Data, q, v, a) -> np.ndarray:
    """COG acceleration (x, z) by Pinocchio, m/s²."""
    pin.centerOfMass(model, data, q, v, a)
    return np.array(data.acom[0])[[X, Z]]


@dataclass(frozen=True)
class AdmmForces:
    """The ADMM oracle's answer: per point its (Fx, Fz) and its acceleration (ẍ, z̈) under them (zeros if not
    given as touching), the stop torques (generalized, signed as forces on the joint: an upper stop's is ≤ 0),
    whether it converged, in how many iterations."""

    tip: np.ndarray
    heel: np.ndarray
    stops: np.ndarray
    converged: bool
    iterations: int
    tip_acceleration: np.ndarray
    heel_acceleration: np.ndarray

    def point(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(force (2,), acceleration (2,)) of point ``name``."""
        if name == "tip":
            return self.tip, self.tip_acceleration
        return self.heel, self.heel_acceleration


def admm_forces(model: pin.Model, q, v, tau3, points, mu: float, upper_stops=(), tol: float = 1e-12):
    """Contact forces of the points (names in POINT_FRAMES) touching the floor and of joints at their upper
    stop (joint names), by Pinocchio 4.1's ADMM on the acceleration-level cone complementarity problem.

    The calls are those of docs/contact-solvers.md: a PointContactConstraintModel per point with the world as
    joint 1 (placement: the point's world position, identity rotation, so the rows are world x, y, z with the
    normal along z) and the foot as joint 2; setFriction(μ); cm.calc after forwardKinematics and
    computeJointJacobians; the Delassus operator from ConstraintCholeskyDecomposition; g = J ABA(q, q̇, τ) + γ.
    """
    data = model.createData()
    tau = np.zeros(model.nv)
    tau[3:] = tau3
    v = np.asarray(v, dtype=float)
    pin.framesForwardKinematics(model, data, q)
    cms = pin.StdVec_ConstraintModel()
    for name in points:
        fid = model.getFrameId(POINT_FRAMES[name])
        frame = model.frames[fid]
        anchor = pin.SE3(np.eye(3), data.oMf[fid].translation.copy())
        pc = pin.PointContactConstraintModel(model, 0, anchor, frame.parentJoint, frame.placement)
        pc.setFriction(mu)
        cms.append(pin.ConstraintModel(pc))
    for joint in upper_stops:
        jl = pin.JointLimitConstraintModel(model, pin.StdVec_Index([model.getJointId(joint)]))
        jl.makeSelectionFilteredByLimitProximity(q)
        cms.append(pin.ConstraintModel(jl))
    cds = pin.StdVec_ConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    pin.crba(model, data, q)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for cm, cd in zip(cms, cds, strict=True):
        cm.calc(model, data, cd)
    J = pin.getConstraintsJacobian(model, data, cms, cds)
    drift = []
    for name in points:
        fid = model.getFrameId(POINT_FRAMES[name])
        drift.extend(pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear)
    drift.extend([0.0] * len(upper_stops))  # a joint row's drift is 0
    chol = pin.ConstraintCholeskyDecomposition(model, data, cms, cds)
    chol.compute(model, data, cms, cds, 1e-12)
    delassus = chol.getDelassusOperatorCholeskyExpression()
    free = pin.aba(model, model.createData(), q, v, tau)
    g = J @ free + np.array(drift)
    settings = pin.ADMMSolverSettings()
    for attr in (
        "absolute_feasibility_tol",
        "relative_feasibility_tol",
        "absolute_complementarity_tol",
        "relative_complementarity_tol",
    ):
        setattr(settings, attr, tol)
    settings.max_iterations = 20000
    result = pin.ADMMSolverResult()
    converged = pin.ADMMConstraintSolver(J.shape[0]).solve(delassus, g, cms, cds, settings, result)
    lam = np.array(result.retrieveConstraintImpulses())
    rates = g + J @ symmetric(pin.computeMinverse(model, data, q)) @ J.T @ lam  # J q̈ + γ under the forces
    forces = {"tip": np.zeros(2), "heel": np.zeros(2)}
    accelerations = {"tip": np.zeros(2), "heel": np.zeros(2)}
    for k, name in enumerate(points):
        forces[name] = lam[3 * k + np.array([X, Z])]
        accelerations[name] = rates[3 * k + np.array([X, Z])]
    # an upper joint-limit row is −e_k with λ ≥ 0: the generalized force on the joint is −λ
    stops = -lam[3 * len(points) :]
    return AdmmForces(
        forces["tip"],
        forces["heel"],
        stops,
        bool(converged),
        int(result.iterations),
        accelerations["tip"],
        accelerations["heel"],
    )


# -- the random drop campaign ---------------------------------------------------------------------
@dataclass(frozen=True)
class RandomStart:
    """A seeded random air start: q0, v0, the controller (zero torque or a joint PD) and its description."""

    seed: int
    q0: np.ndarray
    v0: np.ndarray
    kp: float
    kd: float
    reference: np.ndarray

    def controller(self, t, phase, q, v):
        return self.kp * (self.reference - q[3:]) - self.kd * v[3:]

    @property
    def zero_torque(self) -> bool:
        return self.kp == 0.0 and self.kd == 0.0

    def __str__(self) -> str:
        law = (
            "zero torque"
            if self.zero_torque
            else f"PD kp={self.kp!r} kd={self.kd!r} ref={self.reference.tolist()}"
        )
        return f"seed {self.seed}: q0={self.q0.tolist()} v0={self.v0.tolist()} {law}"


def random_start(robot, flat_angle: float, seed: int) -> RandomStart:
    """Joints uniform within 80 % of their URDF ranges, the foot within (−0.8, +0.5) rad of flat, the lowest
    named point 0–0.15 m above the floor, velocities ~N(0, 0.5); zero torque or a joint PD (half each).

    The PD's damping stays below the 1 kHz sampling's stability bound for the light foot (JointPD's note).
    """
    rng = np.random.default_rng(seed)
    lower, upper = robot.air.limits.lower[3:], robot.air.limits.upper[3:]
    middle, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    joints = middle + 0.8 * half * rng.uniform(-1.0, 1.0, 3)
    q0 = np.r_[0.0, 0.0, flat_angle + rng.uniform(-0.8, 0.5), joints]
    lowest = min(float(p[1]) for p in robot.air.contact_points(q0).values())
    q0[1] = -lowest + rng.uniform(0.0, 0.15)
    v0 = rng.normal(0.0, 0.5, 6)
    if rng.uniform() < 0.5:
        return RandomStart(seed, q0, v0, 0.0, 0.0, joints)
    return RandomStart(seed, q0, v0, float(rng.uniform(10.0, 60.0)), float(rng.uniform(0.3, 1.5)), joints)


# -- readers of a result --------------------------------------------------------------------------
def normal_forces(result) -> tuple[np.ndarray, np.ndarray]:
    """(tip Fz (N,), heel Fz (N,)) of a SimulationResult, N."""
    return result.grf[:, 1] - result.heel_force[:, 1], result.heel_force[:, 1].copy()


def heel_heights(floor, result) -> np.ndarray:
    """z of the heel on every row, m."""
    return np.array([floor.heel(q)[1] for q in result.q])


def slip_speeds(floor, result) -> dict:
    """{"tip", "heel"} → (N,) horizontal velocity of the point on every row, m/s."""
    heel = np.array([floor.heel_velocity(q, v)[0] for q, v in zip(result.q, result.v, strict=True)])
    return {"tip": result.v[:, 0].copy(), "heel": heel}


#: phase → the point whose horizontal force and slip a sliding phase's friction law concerns ("foot": sums)
SLIDING = {"tip_slide": "tip", "heel_slide": "heel", "flat_slide": "foot"}
STICKING = {"ground": "tip", "heel": "heel", "flat": "foot"}


def point_force(result, who: str) -> np.ndarray:
    """(N, 2) force of the floor on the tip, the heel or the whole foot ("foot"), N."""
    if who == "tip":
        return result.grf - result.heel_force
    if who == "heel":
        return result.heel_force.copy()
    return result.grf.copy()


def duplicated_events(result) -> list:
    """Events logged twice in a row: same time, kind and details."""
    events = result.events
    return [
        (a.time, str(a.kind))
        for a, b in zip(events, events[1:], strict=False)
        if a.time == b.time and a.kind == b.kind and dict(a.details) == dict(b.details)
    ]
