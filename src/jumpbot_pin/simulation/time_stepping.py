"""Time stepping after a fall: Moreau–Jean steps with every named point a unilateral Coulomb contact.

The event-driven loop (:mod:`.simulator`) enumerates the contact modes of the foot's two points and the joint
stops. Once another named point (ankle, knee, hip, trunk top) reaches the floor and the run is not stopped on
"fall", the robot may lie on any of six points at once; enumerating their modes is not the way. The run
continues here on a velocity-level Moreau–Jean scheme (Jean and Moreau 1987; Acary and Brogliato 2008, the
scheme of Siconos) on the 6-DOF air model, with steps of h ≤ :data:`TIME_STEP`:

    M(q_k) (v_{k+1} − v_k) = h (τ_k − C(q_k, v_k) − g(q_k)) + Jᵀ P,     q_{k+1} = q_k + h v_{k+1}

with rows J of every named point (foot_tip, heel, ankle_point, knee_point, hip_point, trunk_top: world x, y,
z, the y row empty on this planar robot) and of every joint stop (ankle, knee, hip at their URDF limits). The
impulses P obey, at the velocity level and all together (one cone complementarity problem per step):

- **Signorini, plastic**: 0 ≤ u_n + max(z_k, 0)/h ⊥ P_n ≥ 0: a point that reaches the floor within the step
  stops there with zero normal velocity (restitution 0), a resting point does not sink;
- **Coulomb** (μ = the run's ``friction_coefficient``): |P_x| ≤ μ P_n, sticking (u_x = 0) inside the cone,
  sliding against u_x on its edge (De Saxcé's bipotential form, so a sliding point keeps u_n = 0);
- **stops**: 0 ≤ u_s + margin_k/h ⊥ P_s ≥ 0 on each side of each joint.

The problem is solved by Pinocchio 4.1's ``ADMMConstraintSolver`` (``PointContactConstraintModel`` per point
with the world as its first joint, so the rows are world-aligned with the normal along z, plus one
``JointLimitConstraintModel`` with every stop row; the Delassus matrix J M⁻¹ Jᵀ dense, the right-hand side
our own, as docs/contact-solvers.md records) at tolerance :data:`SOLVER_TOLERANCE`.

Two corrections keep the invariants the simulator promises, both of which the scheme only meets to O(h²):

- **no point under the floor**: q_{k+1} = q_k + h v_{k+1} is linear, the points' heights are not; a point (or
  a joint) that ends the step beyond its bound by more than :data:`POSITION_SLACK` is put back on it by the
  smallest correction in the metric of M (Gauss–Newton on the violated rows, velocities unchanged);
- **energy never rises beyond the torque's work**: E = ½ vᵀ M v + m g z_COG (the rotors' armature in M) may
  not exceed E_k + τ_k · (q_{k+1} − q_k); a step whose energy would (the explicit forces, the correction
  above) has its velocities scaled down until it does not. With zero torque E never rises, to round-off.

The step is the control (or log) period divided into equal steps no longer than :data:`TIME_STEP`; the torque
is held over a period (the controller asked at its samples), or, for a continuous controller, asked at every
step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..dynamics.jumpbot import AIR_JOINTS, CONTACT_POINTS, Jumpbot, Phase
from .events import (
    ContactDetails,
    EventKind,
    ImpactDetails,
    JointLimitDetails,
    StopDetails,
    TouchdownDetails,
)

__all__ = [
    "MAX_SOLVER_ITERATIONS",
    "POSITION_SLACK",
    "SOLVER_TOLERANCE",
    "TIME_STEP",
    "MoreauJean",
    "Step",
    "Tumble",
]

#: s; the longest Moreau–Jean step (a control period is divided into equal steps no longer than this).
TIME_STEP = 5e-4
#: the ADMM solver's absolute and relative feasibility and complementarity tolerances (N s, m/s).
SOLVER_TOLERANCE = 1e-11
#: iterations of one ADMM solve before its answer is taken as it is (it is then checked, see ``Step``).
MAX_SOLVER_ITERATIONS = 2000
#: m (rad): how far beyond the floor (a stop) a point (a joint) may end a step before it is put back.
POSITION_SLACK = 1e-10
#: Gauss–Newton rounds of the position correction
PROJECTION_ROUNDS = 8
#: the relative tolerance (of the largest impulse) of an exact (polished) answer's conditions
POLISH_TOLERANCE = 1e-9
#: corrections of the polished contact state before ADMM's own answer is taken
POLISH_ROUNDS = 12
#: m; a point (a joint, rad) takes part in a step's problem when its gap, less twice its approach in the
#: step, is within this.
CANDIDATE_GAP = 1e-4
#: the rows a point contact contributes (world x, y, z) and the normal's index among them
POINT_ROWS, NORMAL, TANGENT = 3, 2, 0
LWA = pin.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Step:
    """The outcome of one Moreau–Jean step.

    Attributes:
        q, v: the state after the step (6,), m, rad, m/s, rad/s.
        impulses: (6, 2) the floor's impulse (Px, Pz) on each named point over the step, N s (CONTACT_POINTS
            order).
        stop_impulses: (3,) the stops' generalized impulses on the ankle, knee, hip, N m s (lower stop > 0,
            upper < 0).
        energy_removed: J taken out by the energy bound (0 when the step did not exceed it).
        iterations: ADMM iterations; converged: whether ADMM met its tolerance.
    """

    q: np.ndarray
    v: np.ndarray
    impulses: np.ndarray
    stop_impulses: np.ndarray
    energy_removed: float
    iterations: int
    converged: bool


class MoreauJean:
    """Moreau–Jean steps of the robot's air model with every named point and joint stop (see the module).

    Args:
        robot: the robot.
        friction_coefficient: μ ≥ 0 of the floor.
        stop_coordinates: indices of q with hard stops at their URDF limits (ankle, knee, hip).
    """

    def __init__(self, robot: Jumpbot, friction_coefficient: float, stop_coordinates=(3, 4, 5)) -> None:
        model = robot.air.model
        self.model, self.data = model, model.createData()
        self.mass, self.gravity = robot.mass, robot.gravity
        self.mu = float(friction_coefficient)
        self.stops = np.array(stop_coordinates, dtype=int)
        self.lower = np.array(model.lowerPositionLimit)[self.stops]
        self.upper = np.array(model.upperPositionLimit)[self.stops]
        self.frames = [model.getFrameId(name) for name in CONTACT_POINTS]
        self.n_points = len(self.frames)
        self.point_models = []
        for fid in self.frames:
            frame = model.frames[fid]
            world = pin.SE3.Identity()  # (the world as joint 1: rows world-aligned, the normal along z)
            pc = pin.PointContactConstraintModel(model, 0, world, frame.parentJoint, frame.placement)
            pc.setFriction(self.mu)
            cm = pin.ConstraintModel(pc)
            self.point_models.append((cm, cm.createData()))
        self.stop_models = []
        for k in self.stops:  # per joint: rows +e_k (its lower stop), −e_k (its upper stop)
            limits = pin.JointLimitConstraintModel(model, pin.StdVec_Index([int(k) + 1]))  # q_k: joint k + 1
            limits.makeSelectionMaximal()
            cm = pin.ConstraintModel(limits)
            self.stop_models.append((cm, cm.createData()))
        settings = pin.ADMMSolverSettings()
        for attr in (
            "absolute_feasibility_tol",
            "relative_feasibility_tol",
            "absolute_complementarity_tol",
            "relative_complementarity_tol",
        ):
            setattr(settings, attr, SOLVER_TOLERANCE)
        settings.max_iterations = MAX_SOLVER_ITERATIONS
        self.settings = settings
        self.result = pin.ADMMSolverResult()

    # -- quantities -------------------------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) (6, 6) with the rotors' armature (CRBA, symmetrized)."""
        upper = pin.crba(self.model, self.data, q)
        return np.triu(upper) + np.triu(upper, 1).T

    def potential(self, q: np.ndarray) -> float:
        """M g z_COG, J."""
        return float(self.mass * self.gravity * pin.centerOfMass(self.model, self.data, q)[2])

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """½ vᵀ M v + m g z_COG, J (the log's energy)."""
        return 0.5 * float(v @ self.mass_matrix(q) @ v) + self.potential(q)

    def heights(self, q: np.ndarray) -> np.ndarray:
        """Z of the named points (6,), m."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([self.data.oMf[fid].translation[2] for fid in self.frames])

    def margins(self, q: np.ndarray) -> np.ndarray:
        """(q_k − lower, upper − q_k) of the stopped joints (6,), rad: the stop rows' gaps."""
        qs = q[self.stops]
        return np.concatenate((qs - self.lower, self.upper - qs))

    def _point_rows(self, q: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """(world-aligned rows x, y, z (3, 6) of each named point, their heights (6,)) at q."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows = [pin.getFrameJacobian(model, data, fid, LWA)[:3] for fid in self.frames]
        heights = np.array([data.oMf[fid].translation[2] for fid in self.frames])
        return rows, heights

    # -- the step ---------------------------------------------------------------------------------
    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float) -> Step:
        """One step of h s from (q, v) (6,) under the generalized force ``tau`` (6,) held over it.

        Only the constraints that may act within the step take part (a point whose height, less twice the
        step's approach at its free velocity, is within :data:`CANDIDATE_GAP`; a joint as near one of its
        stops): the others' impulses are 0 and their gaps cannot close in the step.
        """
        model, data = self.model, self.data
        e0 = self.energy(q, v)
        M = self.mass_matrix(q)
        minv = np.linalg.inv(M)
        minv = 0.5 * (minv + minv.T)
        v_free = v + h * pin.aba(model, data, q, v, tau)
        point_rows, heights = self._point_rows(q)
        margins = self.margins(q)
        n = len(self.stops)
        blocks, gaps, cms, cds, which = [], [], pin.StdVec_ConstraintModel(), pin.StdVec_ConstraintData(), []
        for i, rows in enumerate(point_rows):
            approach = max(-float(rows[NORMAL] @ v_free), 0.0)
            if heights[i] - 2.0 * h * approach <= CANDIDATE_GAP:
                blocks.append(rows)
                gaps.extend((0.0, 0.0, heights[i]))
                cm, cd = self.point_models[i]
                cms.append(cm), cds.append(cd), which.append(("point", i))
        for j, k in enumerate(self.stops):
            pair = np.zeros((2, 6))
            pair[0, k], pair[1, k] = 1.0, -1.0
            gap_pair = (margins[j], margins[n + j])
            approach = abs(float(v_free[k]))
            if min(gap_pair) - 2.0 * h * approach <= CANDIDATE_GAP:
                blocks.append(pair)
                gaps.extend(gap_pair)
                cm, cd = self.stop_models[j]
                cms.append(cm), cds.append(cd), which.append(("stop", j))
        impulses = np.zeros((self.n_points, 2))
        stop_impulses = np.zeros(n)
        v1 = v_free.copy()
        iterations, converged = 0, True
        if blocks:
            jac = np.vstack(blocks)
            gaps = np.array(gaps)
            normal = np.zeros(len(gaps), dtype=bool)
            offset = 0
            for kind, _ in which:
                if kind == "point":
                    normal[offset + NORMAL] = True
                    offset += POINT_ROWS
                else:
                    normal[offset : offset + 2] = True
                    offset += 2
            # u = G P + g, the rows' velocities after the step; a gap still open may close within it
            g = jac @ v_free + np.where(normal, np.maximum(gaps, 0.0), 0.0) / h
            delassus = jac @ minv @ jac.T
            P, iterations, converged = self._solve(delassus, g, cms, cds)
            polished = self._polish(P, delassus, g, which)
            if polished is not None:
                P = polished
            v1 += minv @ (jac.T @ P)
            offset = 0
            for kind, i in which:
                if kind == "point":
                    impulses[i] = P[offset + TANGENT], P[offset + NORMAL]
                    offset += POINT_ROWS
                else:
                    stop_impulses[i] = P[offset] - P[offset + 1]
                    offset += 2
        q1 = pin.integrate(model, q, h * v1)
        self._project(q1)
        removed = self._bound_energy(q, q1, v1, tau, e0)
        return Step(q1, v1, impulses, stop_impulses, removed, iterations, converged)

    def _solve(self, delassus: np.ndarray, g: np.ndarray, cms, cds) -> tuple[np.ndarray, int, bool]:
        """(impulses P, iterations, converged) of the cone complementarity problem (G, g) by ADMM."""
        model, data = self.model, self.data
        for cm, cd in zip(cms, cds, strict=True):
            cm.calc(model, data, cd)
        result = pin.ADMMSolverResult()
        solver = pin.ADMMConstraintSolver(len(g))
        converged = solver.solve(pin.DelassusOperatorDense(delassus), g, cms, cds, self.settings, result)
        return np.array(result.retrieveConstraintImpulses()), int(result.iterations), bool(converged)

    def _polish(self, P: np.ndarray, delassus: np.ndarray, g: np.ndarray, which) -> np.ndarray | None:
        """The exact impulses of the contact state ADMM's answer P shows, or None if none is found.

        From P a state: a point with P_n > tol is held (sticking inside the cone, sliding on its edge with the
        sign of P_t), a stop row with P > tol is held. The held rows' velocities are set to 0 exactly and
        solved for their impulses by least squares (the minimum-norm split where the contacts are redundant:
        a foot or a body lying flat). If the answer breaks Signorini, Coulomb or a stop (to
        :data:`POLISH_TOLERANCE`), the state is corrected (a pulling row let go, a sinking row held, a stick
        beyond its cone made a slide, a slide driven by its friction made a stick) and solved again, at most
        :data:`POLISH_ROUNDS` times. A resting point then stays exactly at rest (ADMM's ~1e-11 m/s error
        would creep it into the floor step after step, and ADMM may stop short on these redundant rows).
        """
        tol = POLISH_TOLERANCE * max(1.0, float(np.abs(P).max()))
        mu = self.mu
        n = len(g)
        # the state: per point None (off), 0 (stick) or ±1 (slide, P_t's sign); per stop row True (held)
        offsets, state = [], []
        offset = 0
        for kind, _ in which:
            offsets.append((kind, offset))
            if kind == "point":
                pn, pt = P[offset + NORMAL], P[offset + TANGENT]
                if pn <= tol:
                    state.append(None)
                elif abs(pt) < mu * pn - tol:
                    state.append(0)
                else:
                    state.append(1.0 if pt > 0.0 else -1.0)
                offset += POINT_ROWS
            else:
                state.append([bool(P[offset] > tol), bool(P[offset + 1] > tol)])
                offset += 2
        for _ in range(POLISH_ROUNDS):
            held_rows, force_dirs = [], []
            for (kind, off), st in zip(offsets, state, strict=True):
                if kind == "point":
                    if st is None:
                        continue
                    normal_row = np.zeros(n)
                    normal_row[off + NORMAL] = 1.0
                    if st == 0:
                        tangent_row = np.zeros(n)
                        tangent_row[off + TANGENT] = 1.0
                        held_rows += [normal_row, tangent_row]
                        force_dirs += [normal_row, tangent_row]
                    else:
                        direction = normal_row.copy()
                        direction[off + TANGENT] = st * mu
                        held_rows.append(normal_row)
                        force_dirs.append(direction)
                else:
                    for side in range(2):
                        if st[side]:
                            row = np.zeros(n)
                            row[off + side] = 1.0
                            held_rows.append(row)
                            force_dirs.append(row)
            if held_rows:
                a, w = np.array(held_rows), np.array(force_dirs)
                lam = np.linalg.lstsq(a @ delassus @ w.T, -(a @ g), rcond=None)[0]
                exact = w.T @ lam
            else:
                a, exact = np.zeros((0, n)), np.zeros(n)
            u = delassus @ exact + g
            if np.abs(a @ u).max(initial=0.0) > tol:
                return None  # the held rows cannot all be kept at rest: no state of this kind
            changed = False
            for i, ((kind, off), st) in enumerate(zip(offsets, state, strict=True)):
                if kind == "point":
                    pn, pt = exact[off + NORMAL], exact[off + TANGENT]
                    un, ut = u[off + NORMAL], u[off + TANGENT]
                    if st is None:
                        if un < -tol:
                            state[i], changed = 0, True
                    elif pn < -tol:
                        state[i], changed = None, True
                    elif st == 0 and abs(pt) > mu * pn + tol:
                        state[i], changed = (1.0 if pt > 0.0 else -1.0), True
                    elif st != 0 and st * ut > tol:  # the friction drives the slip: it sticks
                        state[i], changed = 0, True
                else:
                    for side in range(2):
                        if st[side] and exact[off + side] < -tol:
                            st[side], changed = False, True
                        elif not st[side] and u[off + side] < -tol:
                            st[side], changed = True, True
            if not changed:
                return exact
        return None

    def _project(self, q: np.ndarray) -> None:
        """Put the points under the floor (joints beyond a stop) back on it, the least move in M's metric.

        Gauss–Newton on the violated rows, each row once violated kept on its bound (so lifting one end of a
        body lying on two points does not push the other under), at most :data:`PROJECTION_ROUNDS` times.
        """
        n = len(self.stops)
        points: set[int] = set()
        stops: set[int] = set()
        for _ in range(PROJECTION_ROUNDS):
            point_rows, heights = self._point_rows(q)
            margins = self.margins(q)
            new_points = set(np.flatnonzero(heights < -POSITION_SLACK).tolist()) - points
            new_stops = set(np.flatnonzero(margins < -POSITION_SLACK).tolist()) - stops
            if not new_points and not new_stops and all(
                abs(heights[i]) <= POSITION_SLACK for i in points
            ) and all(abs(margins[j]) <= POSITION_SLACK for j in stops):
                return
            points |= new_points
            stops |= new_stops
            rows, values = [], []
            for i in sorted(points):
                rows.append(point_rows[i][NORMAL]), values.append(heights[i])
            for j in sorted(stops):
                row = np.zeros(6)
                row[self.stops[j % n]] = 1.0 if j < n else -1.0
                rows.append(row), values.append(margins[j])
            a = np.array(rows)
            minv = np.linalg.inv(self.mass_matrix(q))
            lam = np.linalg.lstsq(a @ minv @ a.T, -np.array(values), rcond=None)[0]
            q += minv @ a.T @ lam

    def _bound_energy(self, q0, q1, v1, tau, e0) -> float:
        """Scale v1 (in place) so that E(q1, v1) ≤ E(q0, v0) + τ · (q1 − q0); the energy taken out, J."""
        allowed = e0 + float(tau @ (q1 - q0))
        kinetic = 0.5 * float(v1 @ self.mass_matrix(q1) @ v1)
        potential = self.potential(q1)
        excess = kinetic + potential - allowed
        if excess <= 0.0 or kinetic <= 0.0:
            return 0.0
        scale = math.sqrt(max(allowed - potential, 0.0) / kinetic)
        v1 *= scale
        return float(kinetic * (1.0 - scale * scale))


#: m (rad): a point (a joint) within this of the floor (its stop), or pushed by it, touches it.
TOUCH_GAP = 1e-9
#: m (rad): a point (a joint) that touched has left once it is this far from the floor (its stop); the
#: hysteresis keeps a body rocking on the floor from logging a contact at every step.
LEAVE_GAP = 1e-3
#: a run on time steps reads the wall clock every this many steps (``max_wall_time``)
WALL_CHECK_EVERY = 64


class Tumble:
    """The time-stepping part of a run after a fall: steps, contact events, the rows' phase and forces.

    Args:
        robot: the robot. friction_coefficient: μ of the floor. stop_coordinates: the stopped joints.
        q, v: the state the fall begins at (6,) (the points touching then count as touching, no event).

    The events of new contacts (at the end of the step that makes them, with that step's impulse):
    the foot tip "touchdown" (:class:`~.events.TouchdownDetails`), the heel "heel_strike"
    (:class:`~.events.ImpactDetails`), another named point "fall" (:class:`~.events.ContactDetails`), a
    joint on a stop "joint_stop" (:class:`~.events.StopDetails`); the foot's points leaving "tip_lift" /
    "heel_lift", a joint leaving its stop "stop_release". ``energy_loss`` is the step's loss of kinetic +
    potential energy, J. A body point leaving the floor logs nothing (no kind for it).
    """

    def __init__(self, robot: Jumpbot, friction_coefficient: float, stop_coordinates, q, v) -> None:
        self.scheme = MoreauJean(robot, friction_coefficient, stop_coordinates)
        self.names = tuple(CONTACT_POINTS)
        self.joints = tuple(AIR_JOINTS[k] for k in self.scheme.stops)
        self.touching = self.scheme.heights(q) <= TOUCH_GAP
        margins = self.scheme.margins(q)
        n = len(self.scheme.stops)
        self.at_stop = np.minimum(margins[:n], margins[n:]) <= TOUCH_GAP
        self.force = np.zeros((len(self.names), 2))  # the last step's mean floor forces, N
        self.stop_torque = np.zeros(n)
        self.steps = 0
        self.energy_removed = 0.0

    def phase(self) -> Phase:
        """The rows' phase: what the foot's two points do (air when neither touches; see the module)."""
        tip, heel = bool(self.touching[0]), bool(self.touching[1])
        if tip and heel:
            return Phase.FLAT
        if tip:
            return Phase.GROUND
        if heel:
            return Phase.HEEL
        return Phase.AIR

    def forces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(tip (Fx, Fz), heel and every other named point summed (Fx, Fz), stop torques) of the last step, N.

        The log keeps two force columns: the tip's, and the rest of the floor's force (the heel's alone
        unless the body lies on the floor), so GRF is the whole floor's force.
        """
        return self.force[0].copy(), self.force[1:].sum(axis=0), self.stop_torque.copy()

    def advance(self, t: float, q, v, tau: np.ndarray, t_stop: float, log) -> tuple[float, np.ndarray, ...]:
        """Steps from (t, q, v) to t_stop under the generalized force ``tau`` (6,); events into ``log``.

        Returns (t_stop, q, v). Equal steps, as many as needed to keep each ≤ :data:`TIME_STEP`.
        """
        span = t_stop - t
        n = max(1, math.ceil(span / TIME_STEP * (1.0 - 1e-12)))
        h = span / n
        for i in range(n):
            t1 = t_stop if i == n - 1 else t + (i + 1) * h
            q, v = self.step(t1, q, v, tau, h, log)
        return t_stop, q, v

    def step(self, t1: float, q, v, tau: np.ndarray, h: float, log) -> tuple[np.ndarray, np.ndarray]:
        """One step to t1, its events logged; (q, v) after it."""
        scheme = self.scheme
        e0 = scheme.energy(q, v)
        out = scheme.step(q, v, tau, h)
        self.steps += 1
        self.energy_removed += out.energy_removed
        self.force = out.impulses / h
        self.stop_torque = out.stop_impulses / h
        loss = float(e0 - scheme.energy(out.q, out.v))
        heights = scheme.heights(out.q)
        pin.forwardKinematics(scheme.model, scheme.data, q, v)
        pin.updateFramePlacements(scheme.model, scheme.data)
        phase = None
        for i, name in enumerate(self.names):
            pushed = out.impulses[i, 1] > 0.0
            if not self.touching[i] and (heights[i] <= TOUCH_GAP or pushed):
                self.touching[i] = True
                phase = phase or self.phase()
                fid = scheme.frames[i]
                x = float(scheme.data.oMf[fid].translation[0])
                velocity = pin.getFrameVelocity(scheme.model, scheme.data, fid, LWA).linear[[0, 2]]
                impulse = (float(out.impulses[i, 0]), float(out.impulses[i, 1]))
                vel = (float(velocity[0]), float(velocity[1]))
                if name == "foot_tip":
                    log.event(t1, EventKind.TOUCHDOWN, TouchdownDetails(x, vel, impulse, loss))
                elif name == "heel":
                    log.event(t1, EventKind.HEEL_STRIKE, ImpactDetails("heel", x, vel, impulse, loss))
                else:
                    log.event(t1, EventKind.FALL, ContactDetails(name, x, phase))
            elif self.touching[i] and heights[i] > LEAVE_GAP:
                self.touching[i] = False
                if i < 2:
                    phase = self.phase()
                    kind = EventKind.TIP_LIFT if i == 0 else EventKind.HEEL_LIFT
                    x = float(scheme.data.oMf[scheme.frames[i]].translation[0])
                    log.event(t1, kind, ContactDetails("tip" if i == 0 else "heel", x, phase))
        margins = scheme.margins(out.q)
        n = len(scheme.stops)
        for j, joint in enumerate(self.joints):
            k = int(scheme.stops[j])
            side = "lower" if margins[j] <= margins[n + j] else "upper"
            limit = float(scheme.lower[j] if side == "lower" else scheme.upper[j])
            gap = min(margins[j], margins[n + j])
            if not self.at_stop[j] and (gap <= TOUCH_GAP or out.stop_impulses[j] != 0.0):
                self.at_stop[j] = True
                impulse = float(out.stop_impulses[j])
                details = StopDetails(joint, side, limit, float(v[k]), impulse, loss)
                log.event(t1, EventKind.JOINT_STOP, details)
            elif self.at_stop[j] and gap > LEAVE_GAP:
                self.at_stop[j] = False
                log.event(t1, EventKind.STOP_RELEASE, JointLimitDetails(joint, side, limit, float(out.q[k])))
        return out.q, out.v
