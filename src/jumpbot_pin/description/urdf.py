"""The robot description: read a URDF, check it, and hand its text to Pinocchio.

The URDF is parsed with yourdfpy and checked here, because Pinocchio (and yourdfpy's own ``validate``)
accept descriptions that cannot be simulated: a negative mass, an inertia tensor that is not positive
definite or breaks the triangle inequality, a joint whose parent link does not exist. Every problem raises
:class:`~jumpbot_pin.errors.DescriptionError` naming the link or joint.

Bounded input: a file must be a regular file of at most :data:`MAX_URDF_BYTES` of UTF-8 text (a FIFO or a
device is refused before anything is read from it); every length is at most :data:`MAX_LENGTH`, every mass
at most :data:`MAX_LINK_MASS`, every inertia entry at most :data:`MAX_LINK_INERTIA` and every gear
reduction within [1 / :data:`MAX_GEAR_RATIO`, :data:`MAX_GEAR_RATIO`], so that the checks below and
Pinocchio's sums stay far from overflow (a 1e300 kg link or a 1e308 inertia entry would make them inf or
NaN, and an overflowed check passes).

Planar robots: a robot moving in a plane with unit normal ``n`` must have every revolute joint axis along
``±n`` and every prismatic axis normal to ``n`` (axes are compared in the world frame at the zero pose).
"""

from __future__ import annotations

import io
import logging
import math
import os
import stat
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

import numpy as np

from ..errors import DescriptionError, InvalidArgumentError

__all__ = [
    "DEFAULT_URDF",
    "JUMPBOT_LINKS",
    "MAX_GEAR_RATIO",
    "MAX_LENGTH",
    "MAX_LINK_INERTIA",
    "MAX_LINK_MASS",
    "MAX_URDF_BYTES",
    "Inertial",
    "JointInfo",
    "RobotDescription",
    "links_fixed_to_root",
    "load_description",
    "world_axes",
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

#: Largest URDF accepted, bytes (4 MiB; the shipped one has 9 kB): read whole, parsed three times.
MAX_URDF_BYTES = 4 * 2**20
#: Largest |coordinate| of a joint or inertial origin, m: a robot of a kilometre is a typo.
MAX_LENGTH = 1e3
#: Largest link mass, kg.
MAX_LINK_MASS = 1e6
#: Largest |entry| of a link's inertia tensor, kg m² (a 1e6 kg link of 1 m radius has 1e6 kg m²).
MAX_LINK_INERTIA = 1e6
#: Largest gear reduction N of a ``<transmission>``, and 1 / MAX_GEAR_RATIO the smallest (a speed-up gear).
MAX_GEAR_RATIO = 1e4
#: Largest joint effort limit, N m or N (the robot's joints give 20 N m; 1e300 would be a torque of no motor).
MAX_EFFORT = 1e4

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
        DescriptionError: the file is missing, not a regular file, larger than MAX_URDF_BYTES, not UTF-8 or
            not a URDF, or a link or joint is invalid.
        InvalidArgumentError: ``source`` is neither None, a string nor a path.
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
        if not 1.0 / MAX_GEAR_RATIO <= reduction <= MAX_GEAR_RATIO:
            raise DescriptionError(
                name,
                f"mechanicalReduction {reductions[0].text.strip()} is outside [{1.0 / MAX_GEAR_RATIO:g}, "
                f"{MAX_GEAR_RATIO:g}] (MAX_GEAR_RATIO)",
            )
        if joint in ratios:
            raise DescriptionError(joint, "the joint has two transmissions")
        ratios[joint] = reduction
    return ratios


def _read_text(source: str | Path) -> tuple[str, str]:
    """(URDF text, name for messages) of a path or of URDF text itself.

    A file is stat'ed before it is opened: only a regular file of at most MAX_URDF_BYTES is read. It is
    opened with O_NONBLOCK (a FIFO put in its place after the stat opens at once, and the fstat of the
    opened file refuses it) and read to at most MAX_URDF_BYTES + 1 bytes (a file growing meanwhile).
    """
    if isinstance(source, str) and source.lstrip().lstrip("\ufeff").lstrip().startswith("<"):  # BOM too
        if len(source) > MAX_URDF_BYTES:
            raise DescriptionError(
                "<string>",
                f"the URDF text has {len(source)} characters, more than MAX_URDF_BYTES = {MAX_URDF_BYTES}",
            )
        return source, "<string>"
    check_path_argument(source, "source")
    path = Path(source)
    name = str(path)
    try:
        _check_regular(name, os.stat(path))
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as file:
            _check_regular(name, os.fstat(file.fileno()))
            data = file.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise DescriptionError(name, f"cannot read the file ({exc.strerror or exc})") from exc
    except ValueError as exc:  # a NUL character in the path
        raise DescriptionError(name, f"cannot read the file ({exc})") from None
    if len(data) > MAX_URDF_BYTES:
        raise DescriptionError(name, f"the file grew past MAX_URDF_BYTES = {MAX_URDF_BYTES} bytes")
    try:
        return data.decode("utf-8"), name
    except UnicodeDecodeError as exc:
        raise DescriptionError(
            name,
            f"the file is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "save the URDF as UTF-8",
        ) from None


def check_path_argument(value, argument: str) -> None:
    """Refuse, naming ``argument``, a path that is neither None, a str nor an os.PathLike giving a str."""
    if value is None or isinstance(value, str):
        return
    if not isinstance(value, os.PathLike) or not isinstance(os.fspath(value), str):
        raise InvalidArgumentError(
            argument, f"expected a file path (str or pathlib.Path), got {type(value).__name__}", value
        )


def _check_regular(name: str, status: os.stat_result) -> None:
    """Refuse anything but a regular file of at most MAX_URDF_BYTES (a FIFO, a device, a directory)."""
    if not stat.S_ISREG(status.st_mode):
        raise DescriptionError(name, "not a regular file (a FIFO, a device or a folder is not read)")
    if status.st_size > MAX_URDF_BYTES:
        raise DescriptionError(
            name, f"the file has {status.st_size} bytes, more than MAX_URDF_BYTES = {MAX_URDF_BYTES} (4 MiB)"
        )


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

    logger = logging.getLogger("yourdfpy.urdf")  # the module's logger (a filter on "yourdfpy" misses it)
    records: list[logging.LogRecord] = []

    def keep(record: logging.LogRecord) -> bool:  # held, not printed
        records.append(record)
        return False

    logger.addFilter(keep)
    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(xml.encode("utf-8")),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises a variety of types on malformed elements
        raise DescriptionError(name, f"not a valid URDF ({exc})") from exc
    finally:
        logger.removeFilter(keep)
    errors = [r.getMessage() for r in records if r.levelno >= logging.ERROR]
    if errors:
        # lxml refused the text (e.g. elements nested deeper than 256) and yourdfpy read it again in
        # "recover" mode: what it recovered need not be what Pinocchio reads
        raise DescriptionError(name, f"the XML parser refused it ({errors[0]})")
    return urdf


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
        if float(np.max(np.abs(info.origin[:3, 3]))) > MAX_LENGTH:
            raise DescriptionError(
                info.name,
                f"joint origin {info.origin[:3, 3].tolist()} m is farther than MAX_LENGTH = {MAX_LENGTH:g} m",
            )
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
        if not 0 <= info.effort <= MAX_EFFORT:  # (NaN fails too)
            raise DescriptionError(
                info.name, f"effort limit {info.effort:.6g} is not in [0, MAX_EFFORT = {MAX_EFFORT:g}]"
            )
        joints[info.name] = info
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        raise DescriptionError(
            roots[-1],
            f"link is not connected to the tree: {len(roots)} root links {roots} (a joint is missing)",
        )
    return joints


def _check_inertial(link: str, inertial) -> Inertial:
    """The link's mass properties: mass in (0, MAX_LINK_MASS], COG within MAX_LENGTH, a rigid body's inertia.

    Positive definiteness is decided on the tensor divided by its largest entry (bounded by
    MAX_LINK_INERTIA before), so no product in the check can overflow or underflow.
    """
    mass = float(inertial.mass) if inertial.mass is not None else float("nan")
    if not math.isfinite(mass) or mass <= 0.0:
        raise DescriptionError(link, f"mass must be positive and finite, got {mass}")
    if mass > MAX_LINK_MASS:
        raise DescriptionError(link, f"mass {mass:g} kg is above MAX_LINK_MASS = {MAX_LINK_MASS:g} kg")
    origin = (
        np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=float)
    )  # URDF default
    inertia_local = np.asarray(inertial.inertia, dtype=float)
    if not np.all(np.isfinite(inertia_local)) or not np.all(np.isfinite(origin)):
        raise DescriptionError(link, "inertia or inertial origin is not finite")
    if float(np.max(np.abs(origin[:3, 3]))) > MAX_LENGTH:
        raise DescriptionError(
            link, f"inertial origin {origin[:3, 3].tolist()} m is farther than MAX_LENGTH = {MAX_LENGTH:g} m"
        )
    largest = float(np.max(np.abs(inertia_local)))
    if largest > MAX_LINK_INERTIA:
        raise DescriptionError(
            link,
            f"an inertia entry of {largest:g} kg m^2 is above MAX_LINK_INERTIA = {MAX_LINK_INERTIA:g} kg m^2",
        )
    if largest == 0.0:
        raise DescriptionError(link, "inertia tensor is not positive definite (all entries are zero)")
    rotation = origin[:3, :3]
    inertia = rotation @ inertia_local @ rotation.T
    principal = np.linalg.eigvalsh(0.5 * (inertia + inertia.T) / largest) * largest
    scale = max(float(np.max(np.abs(principal))), 1e-300)
    if not np.all(np.isfinite(principal)) or principal[0] <= 1e-12 * scale or principal[0] <= 0.0:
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
    if axis.shape != (3,):
        raise DescriptionError(joint.name, f"joint axis must have 3 numbers, got {np.ravel(axis).tolist()}")
    origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
    limit = joint.limit
    lower = -math.inf if limit is None or limit.lower is None else float(limit.lower)
    upper = math.inf if limit is None or limit.upper is None else float(limit.upper)
    effort = 0.0 if limit is None or limit.effort is None else float(limit.effort)
    return JointInfo(joint.name, joint.type, joint.parent, joint.child, axis, origin, lower, upper, effort)


def links_fixed_to_root(description: RobotDescription) -> tuple[str, ...]:
    """The root link and every link joined to it by fixed joints only (Pinocchio's "universe" body).

    Their ``<inertial>`` mass is held by the universe: it never moves. (A fixed-base URDF often gives its
    base link one; the jumping robot's root is the world and must have none.)
    """
    by_child = {j.child: j for j in description.joints.values()}
    out = []
    for link in description.links:
        current, steps = link, 0
        while current in by_child and by_child[current].type == "fixed" and steps <= len(description.links):
            current, steps = by_child[current].parent, steps + 1
        if current not in by_child:
            out.append(link)
    return tuple(out)


def world_axes(description: RobotDescription) -> dict[str, np.ndarray]:
    """Moving joint → its unit axis in the world frame at the zero pose, (3,)."""
    rotation = _world_rotations(description.joints, description.links)
    out = {}
    for joint in description.joints.values():
        if joint.type != "fixed":
            axis = rotation(joint.parent) @ joint.origin[:3, :3] @ joint.axis
            out[joint.name] = axis / np.linalg.norm(axis)
    return out


def _world_rotations(joints: dict[str, JointInfo], links: tuple[str, ...]):
    """A function link → (3, 3) rotation of the link frame in the world at the zero pose (memoised)."""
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

    return world_rotation


def _check_axes(joints: dict[str, JointInfo], links: tuple[str, ...], normal: np.ndarray) -> None:
    """Check every moving joint's axis against the plane normal, in the world frame at the zero pose."""
    world_rotation = _world_rotations(joints, links)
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
