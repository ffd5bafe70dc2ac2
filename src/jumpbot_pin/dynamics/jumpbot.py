"""The jumping robot: one URDF, two dynamic models (air, 6 DOF; ground, 4 DOF), ground contact and impact.

Coordinates (paper, Fig. 1 and Tab. 2), SI units, angles in rad, positive counter-clockwise when the robot
is seen from its right side (x forward to the right, z up):

    q1  foot-tip x (m)            air model only
    q2  foot-tip height z (m)     air model only
    q3  foot angle: the foot's tip-to-ankle line from the vertical   (unactuated hinge at the tip)
    q4  ankle: shank relative to foot
    q5  knee:  thigh relative to shank   (flexion > 0)
    q6  hip:   trunk relative to thigh   (flexion < 0)

At q3 = … = q6 = 0 every link points straight up from the foot tip. The absolute angle of a link from the
vertical is the sum of q3 and the joint angles below it. The ground model's q is (q3, q4, q5, q6) with the
foot tip pinned at ``pivot`` on the floor; its H, C and g equal the lower-right block of the air model's.

Ground reaction: the force of the floor on the foot tip, (Fx, Fz) in N, world axes. Fz > 0 pushes the robot
up; the robot leaves the ground when Fz stops being positive.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..checks import as_coordinates, as_vector, finite_result
from ..description import JUMPBOT_LINKS, RobotDescription, build_model, load_description
from ..description.urdf import check_path_argument, links_fixed_to_root, world_axes
from ..errors import DescriptionError, InvalidArgumentError
from ..motors import GearedMotors, IdealActuators, make_actuators
from .contact import TipContact, pad_ground_state
from .phase import Phase
from .planar_model import PlanarModel

__all__ = [
    "ACTUATED_JOINTS",
    "AIR_JOINTS",
    "GRAVITY",
    "Phase",
    "CONTACT_POINTS",
    "AirModel",
    "GroundModel",
    "Jumpbot",
    "LinkPose",
    "load",
    "load_planar",
]

#: Magnitude of gravity, m/s²: Pinocchio's standard gravity, that of every model built from a URDF here.
GRAVITY = float(np.linalg.norm(pin.Model().gravity.linear))


#: Coordinates of the air model, q1..q6.
AIR_JOINTS = ("tip_x", "tip_z", "toe", "ankle", "knee", "hip")
#: The motor-driven joints, in the order of the torque vector τ = (τ_ankle, τ_knee, τ_hip).
ACTUATED_JOINTS = ("ankle", "knee", "hip")
#: The robot's chain: joint → (type, its parent link, its child link, its axis in the world at the zero pose).
#: None: any name (the virtual links between the world and the foot). Every rotation is about −y, so that
#: angles are counter-clockwise seen from the robot's right side (robot/jumpbot.urdf's conventions).
_CHAIN = {
    "tip_x": ("prismatic", None, None, (1.0, 0.0, 0.0)),
    "tip_z": ("prismatic", None, None, (0.0, 0.0, 1.0)),
    "toe": ("revolute", None, "foot", (0.0, -1.0, 0.0)),
    "ankle": ("revolute", "foot", "shank", (0.0, -1.0, 0.0)),
    "knee": ("revolute", "shank", "thigh", (0.0, -1.0, 0.0)),
    "hip": ("revolute", "thigh", "trunk", (0.0, -1.0, 0.0)),
}
_CHAIN_TEXT = "world -tip_x-> -tip_z-> -toe-> foot -ankle-> shank -knee-> thigh -hip-> trunk"

#: Named points that can touch the floor, from the foot upwards.
CONTACT_POINTS = ("foot_tip", "heel", "ankle_point", "knee_point", "hip_point", "trunk_top")


@dataclass(frozen=True)
class LinkPose:
    """Where one link is, in the x-z plane.

    Attributes:
        joint: (2,) world (x, z) of the link's proximal joint (for the foot: its tip), m.
        cog: (2,) world (x, z) of the link's centre of gravity, m.
        angle: absolute angle of the link's axis from the vertical, counter-clockwise, rad.
        distal: (2,) world (x, z) of the link's far end (the next joint; for the trunk: its top), m.
    """

    joint: np.ndarray
    cog: np.ndarray
    angle: float
    distal: np.ndarray


def check_structure(description: RobotDescription) -> None:
    """Refuse a description that is not the jumping robot's chain (see ``_CHAIN``), naming the joint or link.

    Checked: each joint of the chain exists with its type, parent and child links and world axis (tip_x
    along +x, tip_z along +z, the four hinges about −y); tip_x hangs from the root link, which (with any link
    fixed to it) has no ``<inertial>``: it is the world (its mass would count in the robot's and never move);
    each of the four bodies (foot, shank, thigh, trunk) has an ``<inertial>``: URDF allows massless links,
    but a robot without its thigh's 1.033 kg would load as a lighter robot, silently.

    Raises:
        DescriptionError: naming the joint or link at fault.
    """
    joints = description.joints
    axes = world_axes(description)
    children = {joint.child for joint in joints.values()}
    for name, (kind, parent, child, axis) in _CHAIN.items():
        joint = joints.get(name)
        if joint is None:
            raise DescriptionError(name, f"the robot's joint is missing (its chain: {_CHAIN_TEXT})")
        if joint.type != kind:
            raise DescriptionError(name, f"must be a {kind} joint, not {joint.type}")
        for role, wanted, found in (("parent", parent, joint.parent), ("child", child, joint.child)):
            if wanted is not None and found != wanted:
                raise DescriptionError(
                    name, f"its {role} link is '{found}', the robot's chain needs '{wanted}' ({_CHAIN_TEXT})"
                )
        if float(axes[name] @ np.array(axis)) < 1.0 - 1e-9:
            raise DescriptionError(
                name,
                f"its axis is {np.round(axes[name], 6).tolist()} in the world at the zero pose; the robot's "
                f"needs {list(axis)} (angles counter-clockwise seen from the right side)",
            )
    for name, wanted in (("tip_z", joints["tip_x"].child), ("toe", joints["tip_z"].child)):
        found = joints[name].parent
        if found != wanted:
            raise DescriptionError(
                name, f"its parent link is '{found}', the robot's chain needs '{wanted}' ({_CHAIN_TEXT})"
            )
    if joints["tip_x"].parent in children:
        raise DescriptionError("tip_x", "its parent link must be the root link (the world)")
    root = joints["tip_x"].parent
    for link in links_fixed_to_root(description):
        if link in description.inertials:
            where = "the root link" if link == root else f"fixed to the root link '{root}'"
            raise DescriptionError(
                link,
                f"{where}: it is the world, which has no mass; remove its <inertial> "
                f"({description.inertials[link].mass:g} kg would count in the robot's mass and never move)",
            )
    for link in JUMPBOT_LINKS:
        if link not in description.inertials:
            raise DescriptionError(
                link, "one of the robot's four bodies has no <inertial>: give its mass, COG and inertia"
            )


class _JumpbotModel(PlanarModel):
    """Shared part of the air and ground models: link poses and the foot tip."""

    _offset = np.zeros(2)

    def _setup_links(self, lengths: dict[str, float]) -> None:
        self._link_frames = {link: self.frame_id(link) for link in JUMPBOT_LINKS}
        self._link_joints = {
            link: self.model.frames[fid].parentJoint for link, fid in self._link_frames.items()
        }
        self._lengths = dict(lengths)
        self._tip_frame = self.frame_id("foot_tip")

    def link_poses(self, q) -> dict[str, LinkPose]:
        """Pose of every link: {"foot", "shank", "thigh", "trunk"} → :class:`LinkPose` (world, m, rad)."""
        q = as_coordinates(q, self.nq, "q")
        pin.framesForwardKinematics(self.model, self.data, q)
        poses = {}
        for link, fid in self._link_frames.items():
            placement = self.data.oMf[fid]
            axis = placement.rotation[:, 0]
            origin = placement.translation
            jid = self._link_joints[link]
            cog = self.data.oMi[jid].act(self.model.inertias[jid].lever)
            length = self._lengths[link]
            poses[link] = LinkPose(
                joint=origin[[0, 2]] + self._offset,
                cog=cog[[0, 2]] + self._offset,
                angle=float(np.arctan2(-axis[0], axis[2])),
                distal=(origin + length * axis)[[0, 2]] + self._offset,
            )
        return poses

    def contact_points(self, q) -> dict[str, np.ndarray]:
        """World (x, z) of every named point that may touch the floor (see CONTACT_POINTS), m."""
        q = as_coordinates(q, self.nq, "q")
        pin.framesForwardKinematics(self.model, self.data, q)
        return {
            name: self.data.oMf[self.model.getFrameId(name)].translation[[0, 2]] + self._offset
            for name in CONTACT_POINTS
        }


class AirModel(_JumpbotModel):
    """The model in flight: 6 DOF, q = (q1 … q6), the foot tip free (paper, Tab. 2, right column)."""

    def foot_tip(self, q) -> np.ndarray:
        """World (x, z) of the foot tip, (2,), m; equals (q1, q2)."""
        return self.frame_position("foot_tip", q)


class GroundModel(_JumpbotModel):
    """The model in stance: 4 DOF, q = (q3 … q6), the foot tip pinned at ``pivot`` (paper, Tab. 2).

    H, C and g do not depend on the pivot; positions (COG, frames, link poses) are offset by it.
    """

    def __init__(self, model, actuated, pivot=(0.0, 0.0), name="ground"):
        super().__init__(model, actuated, plane=(0, 2), name=name)
        self.pivot = as_coordinates(pivot, 2, "pivot").copy()
        self.pivot.setflags(write=False)
        self._offset = self.pivot

    def com(self, q) -> np.ndarray:
        """COG position (x, z), (2,), m, world frame."""
        return super().com(q) + self.pivot

    def frame_position(self, frame: str, q) -> np.ndarray:
        """World (x, z) of a named frame's origin, (2,), m."""
        return super().frame_position(frame, q) + self.pivot

    def potential_energy(self, q) -> float:
        """M g z_COG with the pivot height included, J."""
        return (
            super().potential_energy(q)
            + self.total_mass * float(-self.model.gravity.linear[2]) * self.pivot[1]
        )

    def foot_tip(self, q) -> np.ndarray:
        """World (x, z) of the foot tip: the pivot, (2,), m (checked against q for shape only)."""
        as_coordinates(q, self.nq, "q")
        return self.pivot.copy()


class Jumpbot:
    """The jumping robot: its description, its air and ground models, contact and impact.

    Attributes:
        description: the checked :class:`~jumpbot_pin.description.RobotDescription`.
        air: :class:`AirModel` (nq = 6).
        ground: :class:`GroundModel` (nq = 4) pinned at the origin; :meth:`ground_at` for another pivot.
        actuators: the joint motors (:mod:`jumpbot_pin.motors`): ``GearedMotors`` or ``IdealActuators``.
        torque_limit: (3,) the most torque each motor gives at rest (ankle, knee, hip), N m: the URDF effort
            limit for ideal actuators, τ_max(0) of the envelope for geared motors.
        link_lengths: {"foot", "shank", "thigh", "trunk"} → m, joint to joint (foot: tip to ankle).
        mass: total mass, kg.
    """

    def __init__(
        self, description: RobotDescription, actuators: GearedMotors | IdealActuators | None = None
    ) -> None:
        self.description = description
        check_structure(description)
        air_pin = build_model(description)
        names = tuple(air_pin.names[i] for i in range(1, air_pin.njoints))
        if names != AIR_JOINTS:
            raise DescriptionError(
                description.source, f"expected the joint chain {AIR_JOINTS}, found {names}"
            )
        for point in CONTACT_POINTS:
            if not air_pin.existFrame(point):
                raise DescriptionError(point, "required frame (a link fixed to the robot) is missing")
        self.link_lengths = self._read_lengths(description)
        top = air_pin.frames[air_pin.getFrameId("trunk_top")]
        if air_pin.frames[air_pin.getFrameId("trunk")].parentJoint != top.parentJoint:
            raise DescriptionError("trunk_top", "the trunk_top frame must be fixed to the trunk link")
        self.link_lengths["trunk"] = float(np.linalg.norm(top.placement.translation))
        effort = np.array([description.joints[j].effort for j in ACTUATED_JOINTS])
        self.actuators = IdealActuators(effort) if actuators is None else actuators
        # rotor inertia through the gear, N² J_rotor, on the driven joints of both models (CRBA, ABA use it)
        armature = np.zeros(air_pin.nv)
        armature[[air_pin.idx_vs[air_pin.getJointId(j)] for j in ACTUATED_JOINTS]] = self.actuators.armature
        air_pin.armature = armature
        self.air = AirModel(air_pin, ACTUATED_JOINTS, plane=(0, 2), name="air")
        locked = [air_pin.getJointId("tip_x"), air_pin.getJointId("tip_z")]
        self._ground_pin = pin.buildReducedModel(air_pin, locked, pin.neutral(air_pin))
        self._ground_pin.armature = armature[2:]
        self.ground = self.ground_at((0.0, 0.0))
        self.air._setup_links(self.link_lengths)
        #: (3,) largest torque each motor can give (at rest), N m: the effort limit for ideal actuators
        self.torque_limit = self.actuators.torque_limits(np.zeros(len(ACTUATED_JOINTS)))[1]
        self.mass = self.air.total_mass
        #: magnitude of the models' gravity (along −z), m/s²
        self.gravity = float(-air_pin.gravity.linear[2])
        self._contact = self.contact()

    @staticmethod
    def _read_lengths(description: RobotDescription) -> dict[str, float]:
        chain = {"foot": "ankle", "shank": "knee", "thigh": "hip"}
        lengths = {}
        for link, joint in chain.items():
            lengths[link] = float(np.linalg.norm(description.joints[joint].origin[:3, 3]))
        return lengths

    def ground_at(self, pivot) -> GroundModel:
        """A ground model with the foot tip pinned at ``pivot`` = (x, z), m."""
        model = GroundModel(self._ground_pin, ACTUATED_JOINTS, pivot=pivot, name="ground")
        model._setup_links(self.link_lengths)
        return model

    # -- coordinates ---------------------------------------------------------------------------------
    @staticmethod
    def air_state(q_ground, v_ground, pivot=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """Air-model state (q (6,), v (6,)) of a ground-model state with the tip at ``pivot`` (at rest)."""
        q_ground = as_coordinates(q_ground, 4, "q_ground")
        v_ground = as_vector(v_ground, 4, "v_ground")
        pivot = as_coordinates(pivot, 2, "pivot")
        return pad_ground_state(q_ground, v_ground, pivot)

    # -- contact (see dynamics/contact.py) -----------------------------------------------------------
    def ground_reaction(self, q, v, tau, pivot=(0.0, 0.0)) -> np.ndarray:
        """Force of the floor on the foot tip, (Fx, Fz) in N, for a ground-model state.

        Solved by Pinocchio's constrained forward dynamics on the air model with the foot tip held by a
        rigid two-row contact (x and z of the tip), ``pin.forwardDynamics(…, J, γ)``: the multiplier λ is
        the contact force. Fz > 0: the floor pushes the robot up; Fz ≤ 0: it would lift off.

        Args:
            q: (4,) ground coordinates (q3 … q6).
            v: (4,) their rates.
            tau: (3,) motor torques, N m.
            pivot: (2,) where the tip is pinned (does not change the force).
        """
        q = as_coordinates(q, 4, "q")
        v = as_vector(v, 4, "v")
        tau = as_vector(tau, 3, "tau")
        q_air, v_air = self.air_state(q, v, pivot)
        force = self._contact.constrained_dynamics(q_air, v_air, tau)[1]
        return finite_result(force, "the ground reaction", q=q, v=v, tau=tau)

    def impact(self, q_air, v_air) -> np.ndarray:
        """Velocity after a plastic foot-tip impact, Eq. (2) with S of Eq. (3); (6,).

            Δq̇ = H⁻¹ Sᵀ (S H⁻¹ Sᵀ)⁻¹ Δv,   Δv = −S q̇⁻   (the tip stops: S q̇⁺ = 0)

        Args:
            q_air: (6,) air coordinates at the impact.
            v_air: (6,) velocities just before it.
        """
        q_air = as_coordinates(q_air, 6, "q_air")
        v_air = as_vector(v_air, 6, "v_air")
        return finite_result(v_air + self._contact.impact(q_air, v_air)[0], "q̇ after the impact", v_air=v_air)

    def impact_velocity_change(self, q_air, v_air) -> np.ndarray:
        """Δq̇ of Eq. (2), (6,)."""
        q_air = as_coordinates(q_air, 6, "q_air")
        v_air = as_vector(v_air, 6, "v_air")
        return finite_result(self._contact.impact(q_air, v_air)[0], "Δq̇", v_air=v_air)

    def impact_impulse(self, q_air, v_air) -> np.ndarray:
        """Impulse of the floor on the foot tip during a plastic impact, (Px, Pz) in N s.

        From Eq. (2): P = (S H⁻¹ Sᵀ)⁻¹ Δv, so that H Δq̇ = Sᵀ P.
        """
        q_air = as_coordinates(q_air, 6, "q_air")
        v_air = as_vector(v_air, 6, "v_air")
        return finite_result(self._contact.impact(q_air, v_air)[1], "the impulse", v_air=v_air)

    def contact(self) -> TipContact:
        """A new :class:`~jumpbot_pin.dynamics.contact.TipContact` with its own data (for loops)."""
        return TipContact(self.air.model, self.air.actuated_indices)

    def __repr__(self) -> str:
        return (
            f"Jumpbot(mass={self.mass:.3f} kg, actuators={self.actuators.kind!r}, "
            f"source={self.description.source!r})"
        )


def load(
    path: str | Path | None = None,
    *,
    actuators: str = "re40",
    motor_file: str | Path | None = None,
    supply_voltage: float | None = None,
    current_limit: float | None = None,
    gear_efficiency: float | None = None,
) -> Jumpbot:
    """Load the jumping robot: the shipped ``robot/jumpbot.urdf``, or another file of the same structure.

    Args:
        path: the URDF (default: the shipped one).
        actuators: ``"re40"`` (the RE 40 motors through their gears: torque–speed envelope, current limit,
            rotor inertia; :mod:`jumpbot_pin.motors`) or ``"ideal"`` (± the URDF effort limit, 20 N m, at any
            speed, no rotor inertia: the paper's idealisation).
        motor_file: a TOML file of motor figures like ``motors/re40.toml`` (default: that file).
        supply_voltage: V, overriding the file's figure (re40).
        current_limit: the amplifier's peak current, A, overriding the file's figure (re40).
        gear_efficiency: η in (0, 1], overriding the file's figure (re40).

    Raises:
        DescriptionError: the file is not a valid description of this robot (see :func:`check_structure`:
            the chain tip_x, tip_z, toe, ankle, knee, hip about −y, the four bodies with mass, none on the
            world), or is not a regular UTF-8 file of at most ``MAX_URDF_BYTES``.
        InvalidArgumentError: ``path`` is not a str or path, an unknown actuator kind, or a motor figure of
            the wrong type or out of range.
    """
    check_path_argument(path, "path")
    description = load_description(path, required_links=JUMPBOT_LINKS)
    motors = make_actuators(
        description,
        ACTUATED_JOINTS,
        actuators,
        path=motor_file,
        supply_voltage=supply_voltage,
        current_limit=current_limit,
        gear_efficiency=gear_efficiency,
    )
    return Jumpbot(description, motors)


def load_planar(
    path: str | Path,
    *,
    plane: tuple[int, int] = (0, 2),
    actuated: tuple[str, ...] | None = None,
) -> PlanarModel:
    """Load any planar URDF robot (fixed base) as a :class:`PlanarModel`, after the description checks.

    Args:
        path: URDF file.
        plane: world axes spanning the plane of motion; (0, 2) x-z, (1, 2) y-z, (0, 1) x-y.
        actuated: driven joints; default all moving joints.
    """
    if (
        not isinstance(plane, tuple)
        or len(plane) != 2
        or not all(isinstance(i, int) and not isinstance(i, bool) and 0 <= i <= 2 for i in plane)
        or plane[0] == plane[1]
    ):
        raise InvalidArgumentError(
            "plane", "expected a pair of two different world axis indices out of 0, 1, 2", plane
        )
    check_path_argument(path, "path")
    normal = np.cross(np.eye(3)[plane[0]], np.eye(3)[plane[1]])
    description = load_description(path, plane_normal=normal)
    model = build_model(description)
    if actuated is None:
        actuated = tuple(model.names[i] for i in range(1, model.njoints))
    return PlanarModel(model, actuated, plane=plane, name=Path(str(path)).stem)
