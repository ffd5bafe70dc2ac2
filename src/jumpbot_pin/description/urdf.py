"""The robot description: read a URDF, check it, and hand its text to Pinocchio.

The URDF is parsed with yourdfpy and checked here, because Pinocchio (and yourdfpy's own ``validate``)
accept descriptions that cannot be simulated: a negative mass, an inertia tensor that is not positive
definite or breaks the triangle inequality, a joint whose parent link does not exist. Every problem raises
:class:`~jumpbot_pin.errors.DescriptionError` naming the link or joint.

Planar robots: a robot moving in a plane with unit normal ``n`` must have every revolute joint axis along
``±n`` and every prismatic axis normal to ``n`` (axes are compared in the world frame at the zero pose).
"""

from __future__ import annotations

import io
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

import numpy as np

from ..errors import DescriptionError

__all__ = [
    "DEFAULT_URDF",
    "JUMPBOT_LINKS",
    "Inertial",
    "JointInfo",
    "RobotDescription",
    "load_description",
]


def _find_default_urdf() -> Path:
    """The shipped ``robot/jumpbot.urdf``: beside the sources in a checkout, inside the package in a wheel."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "jumpbot.urdf", here.parents[2] / "robot" / "jumpbot.urdf"):
        if candidate.is_file():
            return candidate
    return here.parents[2] / "robot" / "jumpbot.urdf"


#: The shipped description of the jumping robot (``robot/jumpbot.urdf`` of the repository).
DEFAULT_URDF = _find_default_urdf()

#: The four rigid bodies of the paper, from the ground up.
JUMPBOT_LINKS = ("foot", "shank", "thigh", "trunk")

_AXIS_TOLERANCE = 1e-9
_SUPPORTED_JOINTS = ("revolute", "prismatic", "fixed")


@dataclass(frozen=True)
class Inertial:
    """Mass properties of one link, in the link frame.

    Attributes:
        mass: kg.
        com: (3,) centre of mass in the link frame, m.
        inertia: (3, 3) inertia tensor about the centre of mass, in the link frame's axes, kg m².
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class JointInfo:
    """One joint of the description.

    Attributes:
        name, type, parent, child: as in the URDF.
        axis: (3,) joint axis in the joint frame (zero for fixed joints).
        origin: (4, 4) homogeneous transform from the parent link frame to the joint frame.
        lower, upper: position limits (rad or m); ±inf when the URDF gives none.
        effort: torque or force limit (N m or N); 0 means unactuated.
    """

    name: str
    type: str
    parent: str
    child: str
    axis: np.ndarray
    origin: np.ndarray
    lower: float
    upper: float
    effort: float


@dataclass(frozen=True)
class RobotDescription:
    """A checked robot description.

    Attributes:
        source: where it came from (a path, or ``"<string>"``).
        xml: the URDF text, as given to Pinocchio.
        links: link names in file order.
        inertials: mass properties of every link that has an ``<inertial>`` element.
        joints: every joint, by name, in file order.
        plane_normal: (3,) unit normal of the plane of motion (world frame).
        gear_ratios: joint → mechanical reduction N of its ``<transmission>`` (joints without one: absent).
    """

    source: str
    xml: str
    links: tuple[str, ...]
    inertials: dict[str, Inertial]
    joints: dict[str, JointInfo] = field(default_factory=dict)
    plane_normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    gear_ratios: dict[str, float] = field(default_factory=dict)

    @property
    def total_mass(self) -> float:
        """Sum of all link masses, kg."""
        return float(sum(i.mass for i in self.inertials.values()))


def load_description(
    source: str | Path | None = None,
    *,
    plane_normal=(0.0, 1.0, 0.0),
    required_links: tuple[str, ...] | None = None,
) -> RobotDescription:
    """Read and check a URDF.

    Args:
        source: path of a URDF file; ``None`` for the shipped jumping robot. A string that starts with
            ``<`` is taken as the URDF text itself.
        plane_normal: (3,) normal of the plane the robot moves in (world frame); default y, the normal of
            the sagittal x-z plane.
        required_links: links that must exist; default: the four links of the jumping robot when
            ``source`` is None, none otherwise.

    Raises:
        DescriptionError: the file is missing or not a URDF, or a link or joint is invalid.
    """
    if source is None:
        source = DEFAULT_URDF
        if required_links is None:
            required_links = JUMPBOT_LINKS
    xml, name = _read_text(source)
    urdf = _parse(xml, name)
    normal = np.asarray(plane_normal, dtype=float)
    if normal.shape != (3,) or not np.all(np.isfinite(normal)) or np.linalg.norm(normal) == 0.0:
        raise DescriptionError(name, f"plane normal must be a non-zero 3-vector, got {plane_normal!r}")
    normal = normal / np.linalg.norm(normal)
    links = _check_links(urdf, required_links or ())
    inertials = {}
    for link in urdf.robot.links:
        if link.inertial is not None:
            inertials[link.name] = _check_inertial(link.name, link.inertial)
    joints = _check_joints(urdf, links)
    _check_axes(joints, links, normal)
    return RobotDescription(
        source=name,
        xml=xml,
        links=links,
        inertials=inertials,
        joints=joints,
        plane_normal=normal,
        gear_ratios=_gear_ratios(xml, joints),
    )


def _gear_ratios(xml: str, joints: dict[str, JointInfo]) -> dict[str, float]:
    """Joint → N of every ``<transmission>``: one ``<joint>`` and one actuator's ``<mechanicalReduction>``."""
    ratios = {}
    for transmission in ET.fromstring(xml).findall("transmission"):
        name = transmission.get("name", "transmission")
        named = transmission.findall("joint")
        reductions = transmission.findall("actuator/mechanicalReduction")
        if len(named) != 1 or len(reductions) != 1:
            raise DescriptionError(name, "a transmission must name one joint and one actuator's reduction")
        joint = named[0].get("name")
        if joint not in joints:
            raise DescriptionError(name, f"the transmission's joint '{joint}' is not defined")
        try:
            reduction = float(reductions[0].text)
        except (TypeError, ValueError):
            reduction = math.nan
        if not math.isfinite(reduction) or reduction <= 0.0:
            raise DescriptionError(
                name, f"mechanicalReduction must be a positive number, got {reductions[0].text}"
            )
        if joint in ratios:
            raise DescriptionError(joint, "the joint has two transmissions")
        ratios[joint] = reduction
    return ratios


def _read_text(source: str | Path) -> tuple[str, str]:
    """(URDF text, name for messages) of a path or of URDF text itself."""
    if isinstance(source, str) and source.lstrip().startswith("<"):
        return source, "<string>"
    path = Path(source)
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except OSError as exc:
        raise DescriptionError(str(path), f"cannot read the file ({exc.strerror or exc})") from exc


def _refuse_dtd(xml: str, name: str) -> None:
    """Refuse a document type declaration or entity: what is checked must be what Pinocchio reads.

    (Pinocchio's URDF parser does not expand entities: a value written as ``&m;`` would be checked here with
    its value and built there as 0.)
    """
    parser = expat.ParserCreate()

    def refuse(*_args):
        raise DescriptionError(
            name, "DTDs and XML entities are not supported in a URDF; write the values out"
        )

    parser.StartDoctypeDeclHandler = refuse
    parser.EntityDeclHandler = refuse
    parser.SkippedEntityHandler = refuse
    try:
        parser.Parse(xml.encode("utf-8"), True)
    except expat.ExpatError as exc:
        raise DescriptionError(name, f"not well-formed XML ({exc})") from exc


def _parse(xml: str, name: str):
    """The yourdfpy URDF of well-formed XML without a DTD whose root is <robot>."""
    _refuse_dtd(xml, name)
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise DescriptionError(name, f"not well-formed XML ({exc})") from exc
    if root.tag != "robot":
        raise DescriptionError(name, f"the root element is <{root.tag}>, not <robot>")
    import yourdfpy  # imported here: it pulls in trimesh and scipy.spatial (about 1 s)

    try:
        return yourdfpy.URDF.load(
            io.BytesIO(xml.encode("utf-8")),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises a variety of types on malformed elements
        raise DescriptionError(name, f"not a valid URDF ({exc})") from exc


def _check_links(urdf, required_links: tuple[str, ...]) -> tuple[str, ...]:
    """Link names in file order: no duplicates, every required link present."""
    links = tuple(link.name for link in urdf.robot.links)
    if len(set(links)) != len(links):
        dup = next(n for n in links if links.count(n) > 1)
        raise DescriptionError(dup, "link defined more than once")
    for required in required_links:
        if required not in links:
            raise DescriptionError(required, "required link is missing from the description")
    return links


def _check_joints(urdf, links: tuple[str, ...]) -> dict[str, JointInfo]:
    """Every joint as :class:`JointInfo`: known links, one parent per link, supported type, sane limits."""
    joints = {}
    children = set()
    for joint in urdf.robot.joints:
        info = _joint_info(joint)
        if info.name in joints:
            raise DescriptionError(info.name, "joint defined more than once")
        if not np.all(np.isfinite(info.origin)):
            raise DescriptionError(info.name, "joint origin is not finite")
        for role, link_name in (("parent", info.parent), ("child", info.child)):
            if link_name not in links:
                raise DescriptionError(info.name, f"{role} link '{link_name}' is not defined")
        if info.child in children:
            raise DescriptionError(info.name, f"link '{info.child}' has two parent joints")
        children.add(info.child)
        if info.type not in _SUPPORTED_JOINTS:
            hint = (
                " (Pinocchio turns it into a unit-circle joint with two coordinates;"
                " use revolute with limits)"
                if info.type == "continuous"
                else ""
            )
            raise DescriptionError(info.name, f"joint type '{info.type}' is not supported{hint}")
        if not info.lower <= info.upper:
            raise DescriptionError(info.name, f"lower limit {info.lower} is above upper limit {info.upper}")
        if info.effort < 0:
            raise DescriptionError(info.name, f"negative effort limit {info.effort}")
        joints[info.name] = info
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        raise DescriptionError(
            roots[-1],
            f"link is not connected to the tree: {len(roots)} root links {roots} (a joint is missing)",
        )
    return joints


def _check_inertial(link: str, inertial) -> Inertial:
    mass = float(inertial.mass) if inertial.mass is not None else float("nan")
    if not math.isfinite(mass) or mass <= 0.0:
        raise DescriptionError(link, f"mass must be positive and finite, got {mass}")
    origin = (
        np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=float)
    )  # URDF default
    inertia_local = np.asarray(inertial.inertia, dtype=float)
    if not np.all(np.isfinite(inertia_local)) or not np.all(np.isfinite(origin)):
        raise DescriptionError(link, "inertia or inertial origin is not finite")
    rotation = origin[:3, :3]
    inertia = rotation @ inertia_local @ rotation.T
    principal = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    scale = max(float(np.max(np.abs(principal))), 1e-300)
    if principal[0] <= 1e-12 * scale or principal[0] <= 0.0:
        raise DescriptionError(
            link, f"inertia tensor is not positive definite (principal moments {principal.tolist()} kg m^2)"
        )
    a, b, c = principal
    if c > a + b + 1e-9 * scale:
        raise DescriptionError(
            link,
            f"inertia breaks the triangle inequality: {c:.6g} > {a:.6g} + {b:.6g} kg m^2"
            " (no rigid body has it)",
        )
    return Inertial(mass=mass, com=origin[:3, 3].copy(), inertia=inertia)


def _joint_info(joint) -> JointInfo:
    axis = (
        np.zeros(3)
        if joint.type == "fixed"
        else np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    )
    origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
    limit = joint.limit
    lower = -math.inf if limit is None or limit.lower is None else float(limit.lower)
    upper = math.inf if limit is None or limit.upper is None else float(limit.upper)
    effort = 0.0 if limit is None or limit.effort is None else float(limit.effort)
    return JointInfo(joint.name, joint.type, joint.parent, joint.child, axis, origin, lower, upper, effort)


def _check_axes(joints: dict[str, JointInfo], links: tuple[str, ...], normal: np.ndarray) -> None:
    """Check every moving joint's axis against the plane normal, in the world frame at the zero pose."""
    by_child = {j.child: j for j in joints.values()}
    rotation_of: dict[str, np.ndarray] = {}

    def world_rotation(link: str, depth: int = 0) -> np.ndarray:
        if link in rotation_of:
            return rotation_of[link]
        if depth > len(links):
            raise DescriptionError(link, "the joints form a loop")
        joint = by_child.get(link)
        if joint is None:
            rot = np.eye(3)
        else:
            rot = world_rotation(joint.parent, depth + 1) @ joint.origin[:3, :3]
        rotation_of[link] = rot
        return rot

    for joint in joints.values():
        if joint.type == "fixed":
            continue
        norm = np.linalg.norm(joint.axis)
        if not math.isfinite(norm) or norm == 0.0:
            raise DescriptionError(joint.name, f"joint axis {joint.axis.tolist()} is zero or not finite")
        axis_world = world_rotation(joint.parent) @ joint.origin[:3, :3] @ (joint.axis / norm)
        along = abs(float(axis_world @ normal))
        if joint.type == "revolute" and abs(along - 1.0) > _AXIS_TOLERANCE:
            raise DescriptionError(
                joint.name,
                f"revolute axis {np.round(axis_world, 6).tolist()} (world) is not normal to the plane of "
                f"motion (normal {normal.tolist()})",
            )
        if joint.type == "prismatic" and along > _AXIS_TOLERANCE:
            raise DescriptionError(
                joint.name,
                f"prismatic axis {np.round(axis_world, 6).tolist()} (world) leaves the plane of motion "
                f"(normal {normal.tolist()})",
            )
