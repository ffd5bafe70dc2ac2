"""What the viewer draws and where: robot links, floor, COG marker and path, force arrow, side camera.

Besides the robot (its URDF visuals, through :class:`pinocchio.visualize.MeshcatVisualizer`) the scene holds

- the floor: a thin grey box whose top face is the plane z = 0;
- the COG: a sphere, green while the foot is on the ground and magenta in the air (the phase), and the
  whole COG path of a result as a dark line;
- the ground reaction force: an arrow (shaft and cone), the total force of the floor on the foot, drawn
  from the centre of pressure on the floor (the ZMP: the foot tip when the heel carries none, the heel when
  it carries all), ``force_scale`` metres per newton (default 1 N → 5 mm), hidden in the air;
- the heel contact: a sphere at the heel, yellow (``HEEL_LOADED_COLOUR``) while the heel carries load (its
  normal force above ``HEEL_LOAD``), grey otherwise (``heel/loaded``, ``heel/free``);
- the support polygon: a yellow strip over the floor's front edge from the heel to the tip
  (``support``), shown while the foot lies flat ("flat", "flat_slide");
- a side camera looking at the x–z plane from the robot's right side (from −y towards +y): x to the
  right, z up.

Everything is drawn under ``/meshcat/jumpbot``, either into the live scene or into one frame of a
MeshCat animation.
"""

from __future__ import annotations

import contextlib
import io
import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..checks import as_positive, as_vector
from ..description import DEFAULT_URDF
from ..dynamics.phase import Phase
from ..errors import InvalidArgumentError, ViewerError
from .meshcat_lib import AnimationFrameVisualizer, MeshcatVisualizer, mg
from .track import Track

__all__ = [
    "AIR_COLOUR",
    "GROUND_COLOUR",
    "HEEL_FREE_COLOUR",
    "HEEL_LOAD",
    "HEEL_LOADED_COLOUR",
    "ROOT",
    "SUPPORT_COLOUR",
    "Scene",
    "load_visual_model",
]

#: COG marker colour (rgb, 0..1) while the foot is on the floor (every phase but "air").
GROUND_COLOUR = (0.10, 0.70, 0.20)
#: COG marker colour (rgb, 0..1) in the air.
AIR_COLOUR = (0.85, 0.10, 0.75)
#: Heel marker colour (rgb, 0..1) while the heel carries load, and the support polygon's.
HEEL_LOADED_COLOUR = (0.95, 0.85, 0.15)
SUPPORT_COLOUR = HEEL_LOADED_COLOUR
#: Heel marker colour (rgb, 0..1) while it carries none.
HEEL_FREE_COLOUR = (0.45, 0.45, 0.47)
#: N: the heel carries load when the floor's normal force on it is above this.
HEEL_LOAD = 1e-6
#: The node under ``/meshcat`` that holds the whole scene (the robot is at ``ROOT/robot``).
ROOT = "jumpbot"

_FORCE_COLOUR = (0.05, 0.55, 0.60)
_FLOOR_COLOUR = (0.62, 0.62, 0.62)
_TRACE_COLOUR = (0.15, 0.15, 0.15)
_BACKGROUND = ((1.0, 1.0, 1.0), (0.86, 0.88, 0.90))  # top, bottom

_COG_RADIUS = 0.022
_HEEL_RADIUS = 0.013
_FLOOR_DEPTH, _FLOOR_THICKNESS = 0.2, 0.01  # y and z size of the floor box, m
_SUPPORT_DEPTH, _SUPPORT_THICKNESS = 0.212, 0.014  # a little larger: it shows over the floor's edge, m
_SHAFT_RADIUS = 0.008
_HEAD_RADIUS = 0.018
_HEAD_LENGTH = 0.045
_FIELD_OF_VIEW = 30.0  # vertical, degrees
_FRONT = -0.05  # y of the markers, in front of the robot's links (as seen by the side camera), m
_HEEL_FRONT = -0.12  # y of the heel markers, in front of the support strip too, m
_ASPECT = 16.0 / 9.0  # assumed page aspect when framing the camera


def load_visual_model(model: pin.Model, urdf: str | Path | None = None) -> pin.GeometryModel:
    """The visual geometry of ``urdf`` (default: the shipped one) for ``model``.

    Raises:
        ViewerError: Pinocchio cannot read it.
    """
    urdf = str(DEFAULT_URDF if urdf is None else urdf)
    try:
        return pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.VISUAL)
    except Exception as exc:  # Pinocchio raises ValueError / RuntimeError
        raise ViewerError(f"cannot read the visual geometry of {urdf} ({exc})") from exc


def _hex(rgb) -> int:
    return int(round(rgb[0] * 255)) << 16 | int(round(rgb[1] * 255)) << 8 | int(round(rgb[2] * 255))


def _translation(x: float, y: float, z: float) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = (x, y, z)
    return matrix


def _centre_of_pressure(tip, heel, grf, heel_force) -> np.ndarray:
    """World (x, z) on the floor where the total force acts: the normal forces' centre (the ZMP), m.

    The tip when the heel carries no load (or when the total carries none), the heel when it carries all.
    """
    total = float(grf[1])
    on_heel = float(heel_force[1])
    if on_heel <= HEEL_LOAD or total <= HEEL_LOAD:
        return np.array([tip[0], tip[1]], dtype=float)
    share = min(on_heel / total, 1.0)
    return (1.0 - share) * np.asarray(tip, dtype=float) + share * np.asarray(heel, dtype=float)


def _y_to_direction(angle: float) -> np.ndarray:
    """Rotation taking the local y axis (three.js cylinders) to (sin a, 0, cos a) in the x–z plane."""
    rot_x = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # y → z
    c, s = math.cos(angle), math.sin(angle)
    rot_y = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # z → (sin a, 0, cos a)
    return rot_y @ rot_x


class _Target:
    """One place drawing goes: the live scene, or one frame of an animation.

    An animation frame keeps no scale in its transforms and has a three-argument ``set_property``.
    """

    def __init__(self, node) -> None:
        self.node = node
        self.animated = isinstance(node, AnimationFrameVisualizer)

    def __getitem__(self, path: str) -> _Target:
        return _Target(self.node[path])

    def place(self, matrix: np.ndarray, scale=(1.0, 1.0, 1.0)) -> None:
        if self.animated:
            self.node.set_transform(matrix)
            self.node.set_property("scale", "vector3", [float(s) for s in scale])
        else:
            scaled = matrix.copy()
            scaled[:3, :3] = scaled[:3, :3] * np.asarray(scale, dtype=float)
            self.node.set_transform(scaled)

    def visible(self, on: bool) -> None:
        if self.animated:
            self.node.set_property("visible", "boolean", bool(on))
        else:
            self.node.set_property("visible", bool(on))


class Scene:
    """The robot and its markers in one ``meshcat.Visualizer``; drawn once here, then posed.

    Args:
        vis: the ``meshcat.Visualizer`` to draw into.
        robot: a :class:`~jumpbot_pin.robot.Jumpbot`.
        visual_model: the robot's visual geometry (:func:`load_visual_model`).
        force_scale: arrow length per newton of ground reaction, m/N (may be changed later).
    """

    def __init__(self, vis, robot, visual_model: pin.GeometryModel, force_scale: float) -> None:
        self.vis = vis
        self.robot = robot
        self.force_scale = force_scale
        self._model = robot.air.model
        self._data = self._model.createData()
        self._visual_model = visual_model
        self._visual_data = pin.GeometryData(visual_model)
        #: Pinocchio's MeshCat visualizer of the robot's links.
        self.visualizer = MeshcatVisualizer(self._model, None, visual_model)
        with contextlib.redirect_stdout(io.StringIO()):
            self.visualizer.initViewer(viewer=vis)
            self.visualizer.loadViewerModel(rootNodeName=f"{ROOT}/robot")
        self._names = [
            self.visualizer.getViewerNodeName(obj, pin.GeometryType.VISUAL)
            for obj in visual_model.geometryObjects
        ]
        self._heel_frame = self._model.getFrameId("heel")
        self._draw_static()

    def _draw_static(self) -> None:
        vis = self.vis
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        vis["/Background"].set_property("top_color", list(_BACKGROUND[0]))
        vis["/Background"].set_property("bottom_color", list(_BACKGROUND[1]))
        root = vis[ROOT]
        root["floor"].set_object(
            mg.Box([1.0, _FLOOR_DEPTH, _FLOOR_THICKNESS]), mg.MeshLambertMaterial(color=_hex(_FLOOR_COLOUR))
        )
        for name, colour in (("ground", GROUND_COLOUR), ("air", AIR_COLOUR)):
            root[f"cog/{name}"].set_object(mg.Sphere(_COG_RADIUS), mg.MeshLambertMaterial(color=_hex(colour)))
        for name, colour in (("loaded", HEEL_LOADED_COLOUR), ("free", HEEL_FREE_COLOUR)):
            root[f"heel/{name}"].set_object(
                mg.Sphere(_HEEL_RADIUS), mg.MeshLambertMaterial(color=_hex(colour))
            )
        root["support"].set_object(
            mg.Box([1.0, _SUPPORT_DEPTH, _SUPPORT_THICKNESS]),
            mg.MeshLambertMaterial(color=_hex(SUPPORT_COLOUR)),
        )
        _Target(root["support"]).visible(False)
        material = mg.MeshLambertMaterial(color=_hex(_FORCE_COLOUR))
        root["grf/shaft"].set_object(mg.Cylinder(1.0, _SHAFT_RADIUS), material)
        root["grf/head"].set_object(
            mg.Cylinder(_HEAD_LENGTH, radiusTop=0.0, radiusBottom=_HEAD_RADIUS), material
        )
        self._set_floor(-0.5, 0.5)
        self.set_side_camera((0.0, 0.5), height=1.3)

    def _set_floor(self, x_min: float, x_max: float) -> None:
        width = x_max - x_min
        matrix = _translation(0.5 * (x_min + x_max), 0.0, -0.5 * _FLOOR_THICKNESS)
        _Target(self.vis[ROOT]["floor"]).place(matrix, (width, 1.0, 1.0))

    def set_side_camera(self, target=(0.0, 0.5), height: float = 1.3) -> None:
        """Look at ``target`` (world x, z) from −y, the plane y = 0 ``height`` m high in the view.

        MeshCat's orbit controls always look at the viewer's origin, so the scene (everything under
        ``/meshcat/jumpbot``) is shifted to put ``target`` there, and the camera sits on the −y axis at
        the distance that shows ``height`` with a 30° vertical field of view.
        """
        target = as_vector(target, 2, "target")
        height = as_positive(height, "height")
        distance = 0.5 * height / math.tan(math.radians(0.5 * _FIELD_OF_VIEW))
        self.vis[ROOT].set_transform(_translation(-target[0], 0.0, -target[1]))
        cameras = self.vis["/Cameras/default"]
        cameras.set_transform(np.eye(4))
        camera = cameras["rotated/<object>"]
        # The camera node's frame is the world turned +90° about x: its (0, 0, d) is the world (0, −d, 0).
        camera.set_property("position", [0.0, 0.0, float(distance)])
        camera.set_property("fov", _FIELD_OF_VIEW)
        camera.set_property("near", 0.01)
        camera.set_property("far", 100.0)

    def frame(self, track: Track) -> None:
        """Point the side camera at the whole of a track and size the floor under it."""
        points = []
        step = max(1, len(track.t) // 200)
        for q in track.q[::step]:
            points.extend(self.robot.air.contact_points(q).values())
        points.extend(self.robot.air.contact_points(track.q[-1]).values())
        points = np.array(points)
        x_min, z_min = points.min(axis=0)
        x_max, z_max = points.max(axis=0)
        z_min = min(z_min, 0.0)
        margin = 0.15
        width = (x_max - x_min) + 2 * margin
        height = max((z_max - z_min) + 2 * margin, width / _ASPECT)
        self._set_floor(x_min - 1.0, x_max + 1.0)
        self.set_side_camera((0.5 * (x_min + x_max), 0.5 * (z_min + z_max)), height=height)

    def draw_trace(self, com) -> None:
        """Draw a COG path, (N, 2) world (x, z) in m, as a line in the plane y = 0."""
        com = np.asarray(com, dtype=float)
        if com.ndim != 2 or com.shape[1] != 2 or len(com) < 2:
            raise InvalidArgumentError("com", f"expected shape (N >= 2, 2), got {com.shape}", com)
        points = np.zeros((3, len(com)), dtype=np.float32)
        points[0], points[1], points[2] = com[:, 0], _FRONT, com[:, 1]
        self.vis[ROOT]["trace"].set_object(
            mg.Line(mg.PointsGeometry(points), mg.LineBasicMaterial(color=_hex(_TRACE_COLOUR)))
        )

    def draw(
        self, node, q: np.ndarray, com: np.ndarray, grf: np.ndarray, phase: str, heel_force=(0.0, 0.0)
    ) -> None:
        """Pose the robot at air configuration ``q`` with its COG ``com`` and the floor's forces.

        Draws into ``node``: the visualizer, or a frame of an animation of it. ``grf`` (2,) N is the total
        force on the foot, ``heel_force`` (2,) N its part on the heel; ``phase`` a Phase value. The COG marker
        takes the colour of the air or of the floor, the force arrow starts at the centre of pressure and is
        hidden when the force is (near) zero, the heel marker lights while the heel carries load, and the
        support polygon shows while the foot is flat.
        """
        target = _Target(node)
        pin.forwardKinematics(self._model, self._data, q)
        pin.updateGeometryPlacements(self._model, self._data, self._visual_model, self._visual_data)
        for gid, name in enumerate(self._names):
            target[name].place(self._visual_data.oMg[gid].homogeneous)
        root = target[ROOT]
        air = phase == Phase.AIR
        cog = _translation(com[0], _FRONT, com[1])
        for name, on in (("ground", not air), ("air", air)):
            root[f"cog/{name}"].visible(on)
            root[f"cog/{name}"].place(cog)
        heel = pin.updateFramePlacement(self._model, self._data, self._heel_frame).translation
        tip = np.array([q[0], q[1]])
        heel_force = np.asarray(heel_force, dtype=float)
        loaded = bool(heel_force[1] > HEEL_LOAD)
        for name, on in (("loaded", loaded), ("free", not loaded)):
            root[f"heel/{name}"].visible(on)
            root[f"heel/{name}"].place(_translation(heel[0], _HEEL_FRONT, heel[2]))
        self._draw_support(root, Phase(phase).foot_flat, tip[0], float(heel[0]))
        origin = _centre_of_pressure(tip, np.array([heel[0], heel[2]]), np.asarray(grf, float), heel_force)
        self._draw_force(root, np.array([origin[0], _FRONT, origin[1]]), grf)

    def draw_sample(self, node, track: Track, i: int) -> None:
        """:meth:`draw` sample ``i`` of ``track``."""
        self.draw(node, track.q[i], track.com[i], track.grf[i], str(track.phase[i]), track.heel_force[i])

    @staticmethod
    def _draw_support(root: _Target, flat: bool, tip_x: float, heel_x: float) -> None:
        """The support polygon [heel, tip] as a strip over the floor's edge, shown while the foot is flat."""
        length = abs(tip_x - heel_x)
        shown = flat and length > 1e-6
        root["support"].visible(shown)
        if shown:
            matrix = _translation(0.5 * (tip_x + heel_x), 0.0, -0.5 * _FLOOR_THICKNESS)
            root["support"].place(matrix, (length, 1.0, 1.0))

    def _draw_force(self, root: _Target, tip: np.ndarray, grf: np.ndarray) -> None:
        magnitude = float(np.hypot(grf[0], grf[1]))
        length = magnitude * self.force_scale
        shown = length > 1e-4
        root["grf"].visible(shown)
        if not shown:
            return
        angle = math.atan2(grf[0], grf[1])
        rotation = _y_to_direction(angle)
        direction = np.array([math.sin(angle), 0.0, math.cos(angle)])
        shaft = np.eye(4)
        shaft[:3, :3] = rotation
        shaft[:3, 3] = tip + 0.5 * length * direction
        root["grf/shaft"].place(shaft, (1.0, length, 1.0))
        head = np.eye(4)
        head[:3, :3] = rotation
        head[:3, 3] = tip + (length + 0.5 * _HEAD_LENGTH) * direction
        root["grf/head"].place(head)
