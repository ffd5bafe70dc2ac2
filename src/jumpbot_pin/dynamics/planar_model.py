"""A planar rigid-body model in its own generalized coordinates, with Pinocchio computing every quantity.

:class:`PlanarModel` owns one ``pin.Model`` and its ``pin.Data`` and gives the terms of Eq. (1),

    H(q) q̈ + C(q, q̇) + g(q) = τ,

plus the COG, its Jacobian, frame positions and Jacobians, momentum and energy, all in the plane of motion.
Every method takes plain arrays (q: (nq,), v = q̇: (nv,); every |q_i| ≤ ``checks.MAX_COORDINATE`` = 1e4 m or
rad, where the answers keep 12 significant digits) and returns fresh arrays that never share memory
with Pinocchio's buffers; nothing is cached, so nothing is ever stale.

Plane coordinates: a model moves in the plane spanned by two world axes (``plane=(0, 2)``, the x-z plane,
by default). Points are returned as (2,) arrays in those axes, Jacobians as (2, nv). Angular quantities are
scalars about the plane normal n = e_a × e_b (for x-z: n = −y), positive counter-clockwise when the plane is
drawn with its first axis to the right and its second axis up.

Which Pinocchio call gives what:
    H      ``crba``                       (composite rigid body algorithm)
    C      ``nonLinearEffects`` on a copy of the model with zero gravity (RNEA with q̈ = 0, g = 0)
    g      ``computeGeneralizedGravity``
    COG    ``centerOfMass`` / ``jacobianCenterOfMass``
    q̈      ``aba``                        (articulated body algorithm)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..checks import MAX_COORDINATE, as_coordinates, as_vector, overflow_error
from ..errors import InvalidArgumentError
from .joints import JointLimits, prismatic_below_revolute

__all__ = ["PlanarModel", "JointLimits"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _plain(a, b, c, shape: tuple[int]) -> bool:
    """True when a, b and c are native float64 ndarrays of the given vector shape (no conversion needed)."""
    return (
        type(a) is np.ndarray
        and type(b) is np.ndarray
        and type(c) is np.ndarray
        and a.dtype is _FLOAT64
        and b.dtype is _FLOAT64
        and c.dtype is _FLOAT64
        and a.shape == shape
        and b.shape == shape
        and c.shape == shape
    )


_FLOAT64 = np.dtype(np.float64)


class PlanarModel:
    """A planar rigid-body model: Pinocchio model + data, seen in the plane of motion.

    Args:
        model: a Pinocchio model whose joints are all one-coordinate joints (revolute, prismatic).
        actuated: names of the joints driven by motors, in the order of the torque vector ``tau``.
        plane: indices of the two world axes spanning the plane of motion; default (0, 2), x-z.
        name: a label for messages.

    Attributes:
        nq, nv: number of coordinates and velocities (equal: one-coordinate joints only).
        joint_names: names of the coordinates, in order.
        actuated_joint_names: names of the actuated coordinates, in the order of ``tau``.
        actuated_indices: (n_act,) indices of the actuated coordinates in v.
        selection: (nv, n_act) matrix B mapping motor torques to generalized forces, τ_full = B τ.
        limits: :class:`JointLimits` read from the description.
        total_mass: kg.
    """

    def __init__(
        self,
        model: pin.Model,
        actuated: Sequence[str],
        plane: tuple[int, int] = (0, 2),
        name: str = "model",
    ) -> None:
        if model.nq != model.nv:
            raise InvalidArgumentError(
                "model", f"every joint must have one coordinate (nq = {model.nq}, nv = {model.nv})", model
            )
        try:
            a, b = (int(i) for i in plane)
        except (TypeError, ValueError):
            raise InvalidArgumentError(
                "plane", "expected a pair of world axis indices out of 0, 1, 2", plane
            ) from None
        if {a, b} - {0, 1, 2} or a == b:
            raise InvalidArgumentError(
                "plane", "expected two different world axis indices out of 0, 1, 2", plane
            )
        self.name = name
        self.model = model
        self.data = model.createData()
        self._model_no_gravity = model.copy()
        self._model_no_gravity.gravity = pin.Motion.Zero()
        self._data_no_gravity = self._model_no_gravity.createData()
        self.nq = model.nq
        self.nv = model.nv
        self.joint_names = tuple(model.names[i] for i in range(1, model.njoints))
        missing = [j for j in actuated if j not in self.joint_names]
        if missing:
            raise InvalidArgumentError("actuated", f"no joint named {missing} in {self.name}", actuated)
        self.actuated_joint_names = tuple(actuated)
        self.actuated_indices = np.array(
            [model.joints[model.getJointId(j)].idx_v for j in actuated], dtype=np.intp
        )
        self.passive_indices = np.array(
            [i for i in range(self.nv) if i not in set(self.actuated_indices.tolist())], dtype=np.intp
        )
        lo = int(self.actuated_indices.min()) if len(actuated) else 0
        contiguous = np.array_equal(self.actuated_indices, np.arange(lo, lo + len(actuated)))
        #: where B τ writes τ: a slice when the actuated coordinates are contiguous (cheaper), else indices
        self._act_index = slice(lo, lo + len(actuated)) if contiguous else self.actuated_indices
        self._n_act = len(actuated)
        self._all_actuated = self._n_act == self.nv and contiguous and lo == 0
        self._vector_shape = (self.nv,)
        # H(q) and g(q) depend on the coordinates only through the joint angles (bounded sines and cosines)
        # unless a prismatic joint moves below a revolute one: then a huge q can overflow them.
        self._bounded_terms = not prismatic_below_revolute(model)
        self._frame_ids: dict[str, int] = {}
        for index, frame in enumerate(model.frames):
            self._frame_ids.setdefault(frame.name, index)
        self.selection = np.zeros((self.nv, len(actuated)))
        self.selection[self.actuated_indices, np.arange(len(actuated))] = 1.0
        self.plane = (a, b)
        self._rows = [a, b]
        self._rows_slice = slice(a, b + 1, b - a) if a < b else None
        axis_a, axis_b = np.eye(3)[a], np.eye(3)[b]
        #: (3,) unit normal of the plane; angular quantities are positive counter-clockwise about it.
        self.normal = np.cross(axis_a, axis_b)
        self.limits = JointLimits(
            lower=np.array(model.lowerPositionLimit),
            upper=np.array(model.upperPositionLimit),
            velocity=np.array(model.velocityLimit),
            effort=np.array(model.effortLimit),
        )
        self.total_mass = float(sum(inertia.mass for inertia in model.inertias))

    # -- helpers -------------------------------------------------------------------------------------------
    def _plane(self, array: np.ndarray) -> np.ndarray:
        """Rows of a 3-vector or 3 x n array in the plane axes (a fresh array, or a view of a fresh one)."""
        if self._rows_slice is not None:
            return array[self._rows_slice]
        return array[self._rows]

    def frame_id(self, frame: str) -> int:
        """Pinocchio index of a named frame; InvalidArgumentError if there is none."""
        try:
            return self._frame_ids[frame]
        except (KeyError, TypeError):
            raise InvalidArgumentError("frame", f"{self.name} has no frame named '{frame}'", frame) from None

    def check_q(self, q) -> np.ndarray:
        """``q`` as a float64 (nq,) array; InvalidArgumentError on wrong shape or non-finite entries."""
        return as_coordinates(q, self.nq, "q")

    def check_v(self, v) -> np.ndarray:
        """``v`` as a float64 (nv,) array; InvalidArgumentError on wrong shape or non-finite entries."""
        return as_vector(v, self.nv, "v")

    def full_torque(self, tau) -> np.ndarray:
        """(nv,) generalized force B τ for the (n_act,) motor torques ``tau`` (N m)."""
        tau = as_vector(tau, self._n_act, "tau")
        full = np.zeros(self.nv)
        full[self._act_index] = tau
        return full

    # -- Eq. (1) ------------------------------------------------------------------------------------------
    def mass_matrix(self, q) -> np.ndarray:
        """H(q) of Eq. (1): (nv, nv) symmetric positive definite inertia matrix, kg m² / kg m / kg."""
        if not (
            type(q) is np.ndarray
            and q.dtype is _FLOAT64
            and q.shape == self._vector_shape
            and math.hypot(*q.tolist()) <= MAX_COORDINATE  # finite and within the bound (see checks.py)
        ):
            q = as_coordinates(q, self.nq, "q")
        out = pin.crba(self.model, self.data, q)
        # H is positive semi-definite, |H_ij| <= sqrt(H_ii H_jj): an overflow shows on the diagonal
        if self._bounded_terms or math.isfinite(sum(out.diagonal().tolist())):
            return out
        raise overflow_error("H", q=q)

    def coriolis(self, q, v) -> np.ndarray:
        """C(q, q̇) of Eq. (1): (nv,) Coriolis and centrifugal generalized forces, N m or N."""
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        out = pin.nonLinearEffects(self._model_no_gravity, self._data_no_gravity, q, v)
        if math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("C", q=q, v=v)

    def gravity(self, q) -> np.ndarray:
        """g(q) of Eq. (1): (nv,) generalized gravity forces, N m or N (= ∂V/∂q)."""
        q = as_coordinates(q, self.nq, "q")
        out = pin.computeGeneralizedGravity(self.model, self.data, q)
        if self._bounded_terms or math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("g", q=q)

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """q̈ = H⁻¹(B τ − C − g) of Eq. (1), by the articulated body algorithm; (nv,).

        Args:
            q: (nq,) coordinates.
            v: (nv,) velocities.
            tau: (n_act,) motor torques in the order of ``actuated_joint_names``, N m.
        """
        if (
            self._all_actuated
            and _plain(q, v, tau, self._vector_shape)
            and math.hypot(*q.tolist()) <= MAX_COORDINATE
        ):
            # Fast path: native float64 vectors of the right shape, q within its bound; finiteness of v and
            # tau is checked on the result (NaN and inf propagate through ABA), and the full checks run only
            # when it is not finite.
            out = pin.aba(self.model, self.data, q, v, tau)
            if math.isfinite(sum(out.tolist())):
                return out
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        tau = as_vector(tau, self._n_act, "tau")
        full = np.zeros(self.nv)
        full[self._act_index] = tau
        out = pin.aba(self.model, self.data, q, v, full)
        if math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("q̈", q=q, v=v, tau=tau)

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """Generalized forces H q̈ + C + g needed for the acceleration ``a``, by RNEA; (nv,)."""
        if _plain(q, v, a, self._vector_shape) and math.hypot(*q.tolist()) <= MAX_COORDINATE:
            out = pin.rnea(self.model, self.data, q, v, a)  # fast path, as in forward_dynamics
            if math.isfinite(sum(out.tolist())):
                return out
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        a = as_vector(a, self.nv, "a")
        out = pin.rnea(self.model, self.data, q, v, a)
        if math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("H q̈ + C + g", q=q, v=v, a=a)

    # -- centre of gravity -------------------------------------------------------------------------------
    def com(self, q) -> np.ndarray:
        """COG position in the plane, (2,), m."""
        q = as_coordinates(q, self.nq, "q")
        out = self._plane(pin.centerOfMass(self.model, self.data, q, False))
        if math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("the COG", q=q)

    def com_jacobian(self, q) -> np.ndarray:
        """Jacobian of the COG position in the plane, (2, nv): ṗ_COG = J_COG q̇."""
        q = as_coordinates(q, self.nq, "q")
        return self._plane(pin.jacobianCenterOfMass(self.model, self.data, q, False))

    def com_velocity(self, q, v) -> np.ndarray:
        """COG velocity in the plane, (2,), m/s."""
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        pin.centerOfMass(self.model, self.data, q, v, False)
        out = self._plane(np.array(self.data.vcom[0]))
        if math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("the COG velocity", q=q, v=v)

    def com_acceleration(self, q, v, a) -> np.ndarray:
        """COG acceleration in the plane for the coordinate acceleration ``a``, (2,), m/s²."""
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        a = as_vector(a, self.nv, "a")
        pin.centerOfMass(self.model, self.data, q, v, a, False)
        out = self._plane(np.array(self.data.acom[0]))
        if math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("the COG acceleration", q=q, v=v, a=a)

    # -- frames -------------------------------------------------------------------------------------------
    def frame_position(self, frame: str, q) -> np.ndarray:
        """Position of a named frame's origin in the plane, (2,), m."""
        fid = self.frame_id(frame)
        q = as_coordinates(q, self.nq, "q")
        pin.forwardKinematics(self.model, self.data, q)
        return self._plane(pin.updateFramePlacement(self.model, self.data, fid).translation)

    def frame_jacobian(self, frame: str, q) -> np.ndarray:
        """Jacobian of a frame origin's position in the plane, (2, nv) (world-aligned axes)."""
        fid = self.frame_id(frame)
        q = as_coordinates(q, self.nq, "q")
        jac = pin.computeFrameJacobian(self.model, self.data, q, fid, _LWA)
        return self._plane(jac[:3])

    def frame_velocity(self, frame: str, q, v) -> np.ndarray:
        """Velocity of a frame origin in the plane, (2,), m/s."""
        fid = self.frame_id(frame)
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        pin.forwardKinematics(self.model, self.data, q, v)
        out = self._plane(pin.getFrameVelocity(self.model, self.data, fid, _LWA).linear)
        if math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("the frame velocity", q=q, v=v)

    def frame_drift(self, frame: str, q, v) -> np.ndarray:
        """J̇ q̇ of a frame origin in the plane, (2,), m/s² (its acceleration when q̈ = 0)."""
        fid = self.frame_id(frame)
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        pin.forwardKinematics(self.model, self.data, q, v, np.zeros(self.nv))
        out = self._plane(pin.getFrameClassicalAcceleration(self.model, self.data, fid, _LWA).linear)
        if math.isfinite(sum(out.tolist())):
            return out
        raise overflow_error("the frame drift", q=q, v=v)

    def frame_angle(self, frame: str, q) -> float:
        """Angle of a frame in the plane, rad, counter-clockwise about the plane normal.

        Measured from the frame's zero-pose orientation: the angle of the rotation R(q) R(0)ᵀ.
        """
        fid = self.frame_id(frame)
        q = as_coordinates(q, self.nq, "q")
        return self._rotation_angle(fid, q)

    def _rotation_angle(self, fid: int, q: np.ndarray) -> float:
        pin.framesForwardKinematics(self.model, self.data, q)
        rot = self.data.oMf[fid].rotation.copy()
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        rot0 = self.data.oMf[fid].rotation.copy()
        delta = pin.log3(rot @ rot0.T)
        return float(delta @ self.normal)

    # -- momentum and energy -----------------------------------------------------------------------------
    def centroidal_angular_momentum(self, q, v) -> float:
        """Angular momentum about the COG, scalar about the plane normal (counter-clockwise), kg m²/s."""
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        h = pin.computeCentroidalMomentum(self.model, self.data, q, v)
        out = float(np.asarray(h.angular) @ self.normal)
        if math.isfinite(out):
            return out
        raise overflow_error("the angular momentum", q=q, v=v)

    def centroidal_map(self, q) -> np.ndarray:
        """(3, nv) centroidal momentum map in the plane: rows (p_a, p_b, L_COG) = A(q) q̇.

        p: linear momentum (kg m/s) along the two plane axes; L_COG: angular momentum about the COG
        (counter-clockwise about the plane normal, kg m²/s).
        """
        q = as_coordinates(q, self.nq, "q")
        ag = pin.computeCentroidalMap(self.model, self.data, q)
        out = np.empty((3, self.nv))
        out[0] = ag[self.plane[0]]
        out[1] = ag[self.plane[1]]
        out[2] = self.normal @ ag[3:6]
        return out

    def kinetic_energy(self, q, v) -> float:
        """½ q̇ᵀ H q̇, J, H with the armature (the rotors' energy ½ Σ armature_i q̇_i² included).

        (``pin.computeKineticEnergy`` gives the links' energy only; the rotor term is added here.)
        """
        q = as_coordinates(q, self.nq, "q")
        v = as_vector(v, self.nv, "v")
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below
            rotors = 0.5 * float(self.model.armature @ (v * v))
        out = float(pin.computeKineticEnergy(self.model, self.data, q, v)) + rotors
        if math.isfinite(out):
            return out
        raise overflow_error("the energy", q=q, v=v)

    def potential_energy(self, q) -> float:
        """Gravitational potential energy M g z_COG (zero at z = 0 for gravity along −z), J."""
        q = as_coordinates(q, self.nq, "q")
        out = float(pin.computePotentialEnergy(self.model, self.data, q))
        if math.isfinite(out):
            return out
        raise overflow_error("the energy", q=q)

    def energy(self, q, v) -> float:
        """Kinetic plus potential energy, J."""
        out = self.kinetic_energy(q, v) + self.potential_energy(q)
        if math.isfinite(out):
            return out
        raise overflow_error("the energy", q=q, v=v)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, nq={self.nq}, joints={self.joint_names})"
