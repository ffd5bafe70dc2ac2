"""The robot's air model as CasADi expressions, its parameters read from the Pinocchio model.

A spatial recursive Newton–Euler pass (Pinocchio's conventions: body frames, motion = (v, ω), force =
(f, n)) over the joints of the 6-DOF ``pin.Model`` gives the inverse dynamics

    τ(q, q̇, q̈) = H(q) q̈ + C(q, q̇) + g(q)   (with the rotor armature N² J on the driven joints),

and everything else follows from it by symbolic differentiation: H = ∂τ/∂q̈, the forward dynamics of each
phase (a sub-block of H; the floor holds the other coordinates), the floor's force as the generalized force
on the held coordinates, the COG, the centroidal angular momentum and the heights of the named points.
Nothing is transcribed from Tab. 1: joint placements, axes, inertias, armature, gravity and frames come
from the model the simulator uses, so the URDF stays the one source (tests hold it to ``pin.rnea``/``aba``).

Coordinates are the air model's (q1 tip x, q2 tip z, q3 foot angle, q4..q6 joints), SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import DescriptionError
from .casadi_import import ca

__all__ = ["SymbolicRobot", "symbolic_robot"]

#: The points whose height the optimiser keeps ≥ 0 (with the tip itself, q2).
CLEARANCE_POINTS = ("heel", "ankle_point", "knee_point", "hip_point", "trunk_top")

_REVOLUTE = {"JointModelRX": (1, 0, 0), "JointModelRY": (0, 1, 0), "JointModelRZ": (0, 0, 1)}
_PRISMATIC = {"JointModelPX": (1, 0, 0), "JointModelPY": (0, 1, 0), "JointModelPZ": (0, 0, 1)}


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _joint_kind(joint) -> tuple[str, np.ndarray]:
    """("revolute" | "prismatic", unit axis (3,)) of a Pinocchio joint model, or DescriptionError."""
    name = joint.shortname()
    if name in _REVOLUTE:
        return "revolute", np.array(_REVOLUTE[name], float)
    if name in _PRISMATIC:
        return "prismatic", np.array(_PRISMATIC[name], float)
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        kind = "revolute" if "Revolute" in name else "prismatic"
        return kind, np.array(joint.extract().axis, float)
    raise DescriptionError(name, "the optimiser's model handles 1-DOF revolute and prismatic joints only")


@dataclass(frozen=True)
class SymbolicRobot:
    """CasADi functions of the air model (6 DOF); every argument and result is a column (DM or SX/MX).

    Attributes:
        nv: number of coordinates (6). actuated: indices of the driven coordinates (3, 4, 5).
        mass: total mass, kg. gravity: magnitude of gravity (along −z), m/s².
        rnea: (q, v, a) → τ (6,): inverse dynamics, N or N m (the floor's force on held coordinates).
        mass_matrix: q → H (6, 6). bias: (q, v) → C + g (6,).
        com: q → (x, z) of the COG (2,), m. com_velocity: (q, v) → (2,), m/s.
        momentum: (q, v) → centroidal angular momentum about the plane normal, kg m²/s.
        points: q → (z of each of ``CLEARANCE_POINTS``) (5,), m. heel: q → heel (x, z) (2,), m.
    """

    nv: int
    actuated: tuple[int, ...]
    mass: float
    gravity: float
    rnea: object
    mass_matrix: object
    bias: object
    com: object
    com_velocity: object
    momentum: object
    points: object
    heel: object


def symbolic_robot(model: pin.Model, actuated=(3, 4, 5), normal=(0.0, -1.0, 0.0)) -> SymbolicRobot:
    """Build the :class:`SymbolicRobot` of a Pinocchio model (the jumpbot's air model).

    Args:
        model: the ``pin.Model`` (joints: revolute or prismatic, one DOF each, in a chain or tree).
        actuated: indices of the motor-driven coordinates.
        normal: the plane's normal, the axis of the angular momentum (the joints' axis, −y).
    """
    n = model.nv
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    gravity = np.array(model.gravity.linear, float)
    rot_w, pos_w, twist, accel, wrench, joints = [], [], [], [], [], []
    for i in range(1, model.njoints):
        kind, axis = _joint_kind(model.joints[i])
        k = model.idx_vs[i]
        placement = model.jointPlacements[i]
        r_p, p_p = np.array(placement.rotation), np.array(placement.translation)
        if kind == "revolute":
            K = _skew(axis)
            rot = ca.SX(r_p) @ (ca.SX.eye(3) + ca.sin(q[k]) * K + (1 - ca.cos(q[k])) * (K @ K))
            pos = ca.SX(p_p)
        else:
            rot = ca.SX(r_p)
            pos = ca.SX(p_p) + ca.SX(r_p @ axis) * q[k]
        parent = model.parents[i] - 1
        if parent < 0:
            rp, pp = ca.SX.eye(3), ca.SX.zeros(3)
            vl, vw, al, aw = ca.SX.zeros(3), ca.SX.zeros(3), ca.SX(-gravity), ca.SX.zeros(3)
        else:
            rp, pp = rot_w[parent], pos_w[parent]
            (vl, vw), (al, aw) = twist[parent], accel[parent]
        rot_w.append(rp @ rot)
        pos_w.append(pp + rp @ pos)
        ax = ca.SX(axis)
        rt = rot.T
        w_i = rt @ vw
        l_i = rt @ (vl - ca.cross(pos, vw))
        aw_i = rt @ aw
        al_i = rt @ (al - ca.cross(pos, aw))
        if kind == "revolute":  # S = (0, axis); a += S q̈ + v × S q̇
            w_i = w_i + ax * v[k]
            aw_i = aw_i + ax * a[k] + ca.cross(w_i, ax * v[k])
            al_i = al_i + ca.cross(l_i, ax * v[k])
        else:  # S = (axis, 0)
            l_i = l_i + ax * v[k]
            al_i = al_i + ax * a[k] + ca.cross(w_i, ax * v[k])
        twist.append((l_i, w_i))
        accel.append((al_i, aw_i))
        inertia = model.inertias[i]
        m, c, ic = inertia.mass, ca.SX(np.array(inertia.lever)), ca.SX(np.array(inertia.inertia))

        def momentum(lin, ang, m=m, c=c, ic=ic):
            f = m * (lin - ca.cross(c, ang))
            return f, ic @ ang + ca.cross(c, f)

        fa, na = momentum(al_i, aw_i)
        fv, nv_ = momentum(l_i, w_i)
        wrench.append([fa + ca.cross(w_i, fv), na + ca.cross(w_i, nv_) + ca.cross(l_i, fv)])
        joints.append((kind, ax, k, parent, rot, pos, m, c, ic))
    tau = [None] * n
    for idx in reversed(range(len(joints))):
        kind, ax, k, parent, rot, pos, *_ = joints[idx]
        f, nn = wrench[idx]
        tau[k] = ca.dot(ax, nn if kind == "revolute" else f)
        if parent >= 0:
            fp = rot @ f
            wrench[parent][0] = wrench[parent][0] + fp
            wrench[parent][1] = wrench[parent][1] + rot @ nn + ca.cross(pos, fp)
    tau = ca.vertcat(*tau) + ca.SX(np.array(model.armature, float)) * a
    zeros = ca.SX.zeros(n)
    H = ca.substitute(ca.jacobian(tau, a), a, zeros)
    bias = ca.substitute(tau, a, zeros)
    mass = float(sum(j[6] for j in joints))
    centres = [pos_w[i] + rot_w[i] @ joints[i][7] for i in range(len(joints))]
    com = sum(joints[i][6] * centres[i] for i in range(len(joints))) / mass
    axis = ca.SX(np.array(normal, float))
    L = 0
    for i, (_, _, _, _, _, _, m, _, ic) in enumerate(joints):
        velocity = ca.jtimes(centres[i], q, v)
        spin = rot_w[i] @ (ic @ twist[i][1])
        L += ca.dot(axis, m * ca.cross(centres[i] - com, velocity) + spin)
    heights = []
    heel = None
    for name in CLEARANCE_POINTS:
        frame = model.frames[model.getFrameId(name)]
        j = frame.parentJoint - 1
        point = pos_w[j] + rot_w[j] @ ca.SX(np.array(frame.placement.translation))
        heights.append(point[2])
        if name == "heel":
            heel = ca.vertcat(point[0], point[2])
    plane = ca.vertcat(com[0], com[2])
    return SymbolicRobot(
        nv=n,
        actuated=tuple(int(i) for i in actuated),
        mass=mass,
        gravity=float(-gravity[2]),
        rnea=ca.Function("rnea", [q, v, a], [tau]),
        mass_matrix=ca.Function("mass_matrix", [q], [H]),
        bias=ca.Function("bias", [q, v], [bias]),
        com=ca.Function("com", [q], [plane]),
        com_velocity=ca.Function("com_velocity", [q, v], [ca.jtimes(plane, q, v)]),
        momentum=ca.Function("momentum", [q, v], [L]),
        points=ca.Function("points", [q], [ca.vertcat(*heights)]),
        heel=ca.Function("heel", [q], [heel]),
    )
