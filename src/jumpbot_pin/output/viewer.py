"""Show the jumping robot in MeshCat: live viewer, recorded HTML animation, headless screenshots.

Built on :class:`pinocchio.visualize.MeshcatVisualizer` (for the robot's URDF visuals) and meshcat 0.3.2.
Besides the robot the scene holds

- the floor: a thin grey box whose top face is the plane z = 0;
- the COG: a sphere, green while the foot is on the ground and magenta in the air (the phase), and the
  whole COG path of a result as a dark line;
- the ground reaction force: an arrow (shaft and cone) from the foot tip, ``force_scale`` metres per
  newton (default 1 N → 5 mm), hidden in the air;
- a side camera looking at the x–z plane from the robot's right side (from −y towards +y): x to the
  right, z up.

Three ways to use it:

- :class:`JumpViewer` starts its own MeshCat server (or connects to a running one) and draws live:
  :meth:`JumpViewer.show` one configuration, :meth:`JumpViewer.play` a whole result at (scaled) real time.
- :func:`record_html` writes a result as a self-contained HTML page with a MeshCat animation (JavaScript
  embedded, works offline, needs no server and starts no process).
- :func:`screenshot_html` renders such a page, paused at a chosen animation time, to a PNG with headless
  Chromium.

A result is any object with the fields of a simulation result: ``t`` (N,) s, ``phase`` (N,) strings
"ground"/"air", ``q`` (N, 6) air coordinates, ``com`` (N, 2) world (x, z) m, ``grf`` (N, 2) (Fx, Fz) N.

meshcat's ``captureImage`` waits forever when no browser is connected; nothing here calls it. Every
exchange with a server has a timeout (:class:`ViewerError` when it expires).
"""

from __future__ import annotations

import base64
import contextlib
import io
import math
import os
import shutil
import signal
import subprocess
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import umsgpack
import zmq

with warnings.catch_warnings():
    # meshcat 0.3.2 imports zmq.eventloop.ioloop, deprecated since pyzmq 17; nothing here uses it.
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation, AnimationFrameVisualizer
    from pinocchio.visualize import MeshcatVisualizer

from ..checks import as_positive, as_vector
from ..description import DEFAULT_URDF
from ..errors import InvalidArgumentError, ViewerError

__all__ = [
    "AIR_COLOUR",
    "GROUND_COLOUR",
    "JumpViewer",
    "ViewerError",
    "find_chromium",
    "record_html",
    "screenshot_html",
]

#: COG marker colour (rgb, 0..1) while the foot tip is on the ground.
GROUND_COLOUR = (0.10, 0.70, 0.20)
#: COG marker colour (rgb, 0..1) in the air.
AIR_COLOUR = (0.85, 0.10, 0.75)
_FORCE_COLOUR = (0.05, 0.55, 0.60)
_FLOOR_COLOUR = (0.62, 0.62, 0.62)
_TRACE_COLOUR = (0.15, 0.15, 0.15)
_BACKGROUND = ((1.0, 1.0, 1.0), (0.86, 0.88, 0.90))  # top, bottom

_ROOT = "jumpbot"
_COG_RADIUS = 0.022
_SHAFT_RADIUS = 0.008
_HEAD_RADIUS = 0.018
_HEAD_LENGTH = 0.045
_FIELD_OF_VIEW = 30.0  # vertical, degrees
_FRONT = -0.05  # y of the markers, in front of the robot's links (as seen by the side camera), m
_ASPECT = 16.0 / 9.0  # assumed page aspect when framing the camera


# -- results ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Track:
    """The fields of a result the viewer needs, checked and copied."""

    t: np.ndarray  # (N,)
    q: np.ndarray  # (N, 6)
    com: np.ndarray  # (N, 2)
    grf: np.ndarray  # (N, 2)
    air: np.ndarray  # (N,) bool

    @classmethod
    def of(cls, result: Any) -> _Track:
        fields = {}
        for name in ("t", "phase", "q", "com", "grf"):
            if not hasattr(result, name):
                raise InvalidArgumentError("result", f"has no field '{name}'", type(result).__name__)
            fields[name] = getattr(result, name)
        t = _finite(fields["t"], "result.t", ndim=1)
        n = t.shape[0]
        if n == 0:
            raise InvalidArgumentError("result.t", "is empty", t)
        if np.any(np.diff(t) < 0.0):
            raise InvalidArgumentError("result.t", "is not non-decreasing", t)
        q = _finite(fields["q"], "result.q", shape=(n, 6))
        com = _finite(fields["com"], "result.com", shape=(n, 2))
        grf = _finite(fields["grf"], "result.grf", shape=(n, 2))
        phase = np.asarray(fields["phase"]).astype(str)
        if phase.shape != (n,):
            raise InvalidArgumentError("result.phase", f"expected shape ({n},), got {phase.shape}", phase)
        unknown = sorted(set(phase.tolist()) - {"ground", "air"})
        if unknown:
            raise InvalidArgumentError(
                "result.phase", f"unknown phases {unknown} (expected ground/air)", phase
            )
        return cls(t=t, q=q, com=com, grf=grf, air=phase == "air")

    def frames(self, fps: float, speed: float) -> np.ndarray:
        """Sample indices shown at ``fps`` frames per second of wall time, sim time running ``speed`` × wall.

        Frame k shows the last sample at or before t0 + k·speed/fps; the last sample is always shown.
        """
        t0, t1 = float(self.t[0]), float(self.t[-1])
        count = int(math.floor((t1 - t0) * fps / speed + 1e-9)) + 1
        times = t0 + np.arange(count) * (speed / fps)
        index = np.searchsorted(self.t, times + 1e-12, side="right") - 1
        index = np.clip(index, 0, len(self.t) - 1)
        if index[-1] != len(self.t) - 1:
            index = np.append(index, len(self.t) - 1)
        return index


def _finite(value, name: str, *, ndim: int | None = None, shape: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, f"expected numbers ({exc})", value) from None
    if ndim is not None and array.ndim != ndim:
        raise InvalidArgumentError(name, f"expected a {ndim}-d array, got shape {array.shape}", value)
    if shape is not None and array.shape != shape:
        raise InvalidArgumentError(name, f"expected shape {shape}, got {array.shape}", value)
    if not np.all(np.isfinite(array)):
        raise InvalidArgumentError(name, "has non-finite entries", value)
    return array


# -- windows: where the drawing commands go ---------------------------------------------------------------


class _Node:
    __slots__ = ("children", "object", "properties", "transform", "animation")

    def __init__(self) -> None:
        self.children: dict[str, _Node] = {}
        self.object: bytes | None = None
        self.properties: list[bytes] = []
        self.transform: bytes | None = None
        self.animation: bytes | None = None

    def find(self, path: list[str]) -> _Node:
        node = self
        for name in path:
            node = node.children.setdefault(name, _Node())
        return node

    def walk(self):
        yield self
        for child in self.children.values():
            yield from child.walk()


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
function jumpbotCommand(b64) {{
  var s = atob(b64), a = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(a);
}}
{commands}
</script>
</body>
</html>
"""


class _SceneMirror:
    """A copy of the scene held in this process, as the MeshCat server keeps it, that renders to one page.

    The page applies its commands synchronously in a fixed order (objects, properties and transforms
    from the root down, the animation last), so it needs no server and its state right after loading
    is known — which a screenshot relies on.
    """

    def __init__(self) -> None:
        self.tree = _Node()

    def record(self, kind: str, path: str, packed: bytes) -> None:
        names = [name for name in path.split("/") if name]
        if kind == "delete":
            if not names:
                self.tree = _Node()
                return
            parent = self.tree.find(names[:-1])
            parent.children.pop(names[-1], None)
            return
        node = self.tree.find(names)
        if kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def html(self, title: str = "jumpbot") -> str:
        lines, animations = [], []
        for node in self.tree.walk():
            blobs = [node.object, *node.properties, node.transform]
            lines.extend(_command_line(blob) for blob in blobs if blob is not None)
            if node.animation is not None:
                animations.append(_command_line(node.animation))
        return _PAGE.format(title=title, viewer_js=_viewer_js(), commands="\n".join(lines + animations))


def _command_line(packed: bytes) -> str:
    return f'jumpbotCommand("{base64.b64encode(packed).decode("ascii")}");'


def _viewer_js() -> str:
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ViewerError(f"cannot read MeshCat's viewer script {path} ({exc})") from exc


class _Window:
    """meshcat's window interface (``send``, ``get_scene``, ...) over an optional server plus a mirror."""

    def __init__(self, socket: zmq.Socket | None, web_url: str | None, zmq_url: str | None, server_proc=None):
        self.zmq_socket = socket
        self.web_url = web_url
        self.zmq_url = zmq_url
        self.server_proc = server_proc
        self.mirror = _SceneMirror()

    def send(self, command) -> None:
        data = command.lower()
        packed = umsgpack.packb(data)
        if self.zmq_socket is not None:
            frames = [data["type"].encode("utf-8"), data["path"].encode("utf-8"), packed]
            _exchange(self.zmq_socket, frames, self.zmq_url)
        self.mirror.record(data["type"], data["path"], packed)

    def get_scene(self) -> str:
        return self.mirror.html()

    def get_image(self):
        raise ViewerError(
            "capturing an image from a live viewer is not supported (it blocks without a browser)"
        )

    def open(self):
        if self.web_url is None:
            raise ViewerError("this viewer has no server (offline); there is no page to open")
        import webbrowser

        webbrowser.open(self.web_url, new=2)
        return self

    def close(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
            self.zmq_socket = None
        if self.server_proc is not None:
            _stop(self.server_proc)
            self.server_proc = None


def _exchange(socket: zmq.Socket, frames: list[bytes], url: str | None) -> bytes:
    try:
        socket.send_multipart(frames)
        return socket.recv()
    except zmq.Again:
        raise ViewerError(f"the MeshCat server at {url} did not answer in time") from None
    except zmq.ZMQError as exc:
        raise ViewerError(f"talking to the MeshCat server at {url} failed ({exc})") from None


def _open_socket(zmq_url: str, timeout: float) -> zmq.Socket:
    socket = zmq.Context.instance().socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    socket.setsockopt(zmq.SNDTIMEO, int(timeout * 1000))
    socket.connect(zmq_url)
    return socket


def _start_server(timeout: float) -> tuple[subprocess.Popen, str, str]:
    """Start ``meshcat.servers.zmqserver`` in its own session; return (process, zmq URL, web URL)."""
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    import selectors

    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        buffer = b""
        while "web_url" not in urls:
            left = deadline - time.monotonic()
            if left <= 0 or proc.poll() is not None:
                _stop(proc)
                why = "timed out" if left <= 0 else f"exited with code {proc.returncode}"
                raise ViewerError(f"the MeshCat server did not start ({why})")
            if not selector.select(timeout=min(left, 0.2)):
                continue
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                continue
            buffer += chunk
            *done, buffer = buffer.split(b"\n")
            for line in done:
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    urls[key] = value
    # Nobody reads the server's output from here on; send it nowhere so a full pipe cannot stall it.
    proc.stdout.close()
    return proc, urls["zmq_url"], urls["web_url"]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=5)
    for stream in (proc.stdout, proc.stderr, proc.stdin):
        if stream is not None:
            stream.close()


# -- drawing helpers ----------------------------------------------------------------------------------------


def _hex(rgb) -> int:
    return int(round(rgb[0] * 255)) << 16 | int(round(rgb[1] * 255)) << 8 | int(round(rgb[2] * 255))


def _translation(x: float, y: float, z: float) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = (x, y, z)
    return matrix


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


# -- the viewer -------------------------------------------------------------------------------------------


class JumpViewer:
    """The robot, the floor, its COG and the ground reaction force in MeshCat.

    Args:
        robot: a :class:`~jumpbot_pin.robot.Jumpbot` (``jumpbot_pin.load()``).
        zmq_url: a running MeshCat server's ZeroMQ URL (e.g. "tcp://127.0.0.1:6000"); None starts a
            server of its own, which :meth:`close` stops.
        open: open the viewer page in the system's web browser.
        offline: no server at all: commands only build the scene kept in this process, which
            :meth:`static_html` turns into a page (what :func:`record_html` uses).
        force_scale: arrow length per newton of ground reaction, m/N.
        urdf: the URDF with the visual geometry (default: the shipped one).
        timeout: longest wait for the server to start or to answer one command, s.

    Use it as a context manager, or call :meth:`close`::

        with JumpViewer(robot) as viewer:
            print(viewer.url)
            viewer.play(result, speed=0.25)
    """

    def __init__(
        self,
        robot,
        zmq_url: str | None = None,
        open: bool = False,  # noqa: A002  (meshcat's name for it)
        *,
        offline: bool = False,
        force_scale: float = 0.005,
        urdf: str | Path | None = None,
        timeout: float = 10.0,
    ) -> None:
        self.robot = robot
        self.force_scale = as_positive(force_scale, "force_scale")
        timeout = as_positive(timeout, "timeout")
        if offline and (zmq_url is not None or open):
            raise InvalidArgumentError(
                "offline", "an offline viewer takes no zmq_url and cannot open a page", offline
            )
        model = robot.air.model
        urdf = str(DEFAULT_URDF if urdf is None else urdf)
        try:
            visual_model = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.VISUAL)
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError
            raise ViewerError(f"cannot read the visual geometry of {urdf} ({exc})") from exc
        self._window = self._connect(zmq_url, offline, timeout)
        try:
            self.meshcat = meshcat.Visualizer(window=self._window)
            self.visualizer = MeshcatVisualizer(model, None, visual_model)
            with contextlib.redirect_stdout(io.StringIO()):
                self.visualizer.initViewer(viewer=self.meshcat)
                self.visualizer.loadViewerModel(rootNodeName=f"{_ROOT}/robot")
            self._model = model
            self._data = model.createData()
            self._visual_model = visual_model
            self._visual_data = pin.GeometryData(visual_model)
            self._names = [
                self.visualizer.getViewerNodeName(obj, pin.GeometryType.VISUAL)
                for obj in visual_model.geometryObjects
            ]
            self._draw_scene()
            self.show(pin.neutral(model))
            if open:
                self._window.open()
        except BaseException:
            self._window.close()
            raise

    @staticmethod
    def _connect(zmq_url: str | None, offline: bool, timeout: float) -> _Window:
        if offline:
            return _Window(None, None, None)
        proc = None
        if zmq_url is None:
            proc, zmq_url, web_url = _start_server(timeout)
        socket = _open_socket(zmq_url, timeout)
        try:
            web_url = _exchange(socket, [b"url"], zmq_url).decode("utf-8")
        except ViewerError:
            socket.close(linger=0)
            if proc is not None:
                _stop(proc)
            raise ViewerError(f"no MeshCat server answered at {zmq_url} within {timeout:g} s") from None
        return _Window(socket, web_url, zmq_url, proc)

    # -- properties ---------------------------------------------------------------------------------------
    @property
    def url(self) -> str | None:
        """Web address of the viewer page (None for an offline viewer)."""
        return self._window.web_url

    @property
    def zmq_url(self) -> str | None:
        """ZeroMQ address of the server (None for an offline viewer)."""
        return self._window.zmq_url

    @property
    def server_proc(self) -> subprocess.Popen | None:
        """The MeshCat server process this viewer started (None if it connected to one, or is offline)."""
        return self._window.server_proc

    # -- scene --------------------------------------------------------------------------------------------
    def _draw_scene(self) -> None:
        vis = self.meshcat
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        vis["/Background"].set_property("top_color", list(_BACKGROUND[0]))
        vis["/Background"].set_property("bottom_color", list(_BACKGROUND[1]))
        root = vis[_ROOT]
        root["floor"].set_object(mg.Box([1.0, 0.2, 0.01]), mg.MeshLambertMaterial(color=_hex(_FLOOR_COLOUR)))
        for name, colour in (("ground", GROUND_COLOUR), ("air", AIR_COLOUR)):
            root[f"cog/{name}"].set_object(mg.Sphere(_COG_RADIUS), mg.MeshLambertMaterial(color=_hex(colour)))
        material = mg.MeshLambertMaterial(color=_hex(_FORCE_COLOUR))
        root["grf/shaft"].set_object(mg.Cylinder(1.0, _SHAFT_RADIUS), material)
        root["grf/head"].set_object(
            mg.Cylinder(_HEAD_LENGTH, radiusTop=0.0, radiusBottom=_HEAD_RADIUS), material
        )
        self._set_floor(-0.5, 0.5)
        self.set_side_camera((0.0, 0.5), height=1.3)

    def _set_floor(self, x_min: float, x_max: float) -> None:
        width = x_max - x_min
        matrix = _translation(0.5 * (x_min + x_max), 0.0, -0.005)
        _Target(self.meshcat[_ROOT]["floor"]).place(matrix, (width, 1.0, 1.0))

    def set_side_camera(self, target=(0.0, 0.5), height: float = 1.3) -> None:
        """Look at the x–z plane from the robot's right side (from −y), x to the right, z up.

        MeshCat's orbit controls always look at the viewer's origin, so the scene (everything under
        ``/meshcat/jumpbot``) is shifted to put ``target`` there, and the camera sits on the −y axis.

        Args:
            target: (2,) world (x, z) at the centre of the view, m.
            height: height of the plane y = 0 seen in the view, m (the camera's distance follows from it
                and a 30° vertical field of view).
        """
        target = as_vector(target, 2, "target")
        height = as_positive(height, "height")
        distance = 0.5 * height / math.tan(math.radians(0.5 * _FIELD_OF_VIEW))
        self.meshcat[_ROOT].set_transform(_translation(-target[0], 0.0, -target[1]))
        cameras = self.meshcat["/Cameras/default"]
        cameras.set_transform(np.eye(4))
        camera = cameras["rotated/<object>"]
        # The camera node's frame is the world turned +90° about x: its (0, 0, d) is the world (0, −d, 0).
        camera.set_property("position", [0.0, 0.0, float(distance)])
        camera.set_property("fov", _FIELD_OF_VIEW)
        camera.set_property("near", 0.01)
        camera.set_property("far", 100.0)

    def frame_result(self, result) -> None:
        """Point the side camera at the whole of a result and size the floor under it."""
        track = _Track.of(result)
        self._frame(track)

    def _frame(self, track: _Track) -> None:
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
        self.meshcat[_ROOT]["trace"].set_object(
            mg.Line(mg.PointsGeometry(points), mg.LineBasicMaterial(color=_hex(_TRACE_COLOUR)))
        )

    def _draw(self, target: _Target, q: np.ndarray, com: np.ndarray, grf: np.ndarray, air: bool) -> None:
        pin.forwardKinematics(self._model, self._data, q)
        pin.updateGeometryPlacements(self._model, self._data, self._visual_model, self._visual_data)
        for gid, name in enumerate(self._names):
            target[name].place(self._visual_data.oMg[gid].homogeneous)
        root = target[_ROOT]
        cog = _translation(com[0], _FRONT, com[1])
        for name, on in (("ground", not air), ("air", air)):
            root[f"cog/{name}"].visible(on)
            root[f"cog/{name}"].place(cog)
        magnitude = float(np.hypot(grf[0], grf[1]))
        length = magnitude * self.force_scale
        shown = length > 1e-4
        root["grf"].visible(shown)
        if not shown:
            return
        angle = math.atan2(grf[0], grf[1])
        rotation = _y_to_direction(angle)
        direction = np.array([math.sin(angle), 0.0, math.cos(angle)])
        tip = np.array([q[0], _FRONT, q[1]])
        shaft = np.eye(4)
        shaft[:3, :3] = rotation
        shaft[:3, 3] = tip + 0.5 * length * direction
        root["grf/shaft"].place(shaft, (1.0, length, 1.0))
        head = np.eye(4)
        head[:3, :3] = rotation
        head[:3, 3] = tip + (length + 0.5 * _HEAD_LENGTH) * direction
        root["grf/head"].place(head)

    def show(self, q, *, grf=(0.0, 0.0), phase: str = "ground") -> None:
        """Show the robot at an air configuration q (6,), with its COG and a ground reaction (2,) N."""
        q = as_vector(q, 6, "q")
        grf = as_vector(grf, 2, "grf")
        if phase not in ("ground", "air"):
            raise InvalidArgumentError("phase", "expected 'ground' or 'air'", phase)
        self._draw(_Target(self.meshcat), q, self.robot.air.com(q), grf, phase == "air")

    def _prepare(self, result, speed, fps) -> tuple[_Track, float, float]:
        """Checked (track, speed, fps) of a result; frames the camera on it and draws its COG path."""
        speed = as_positive(speed, "speed")
        fps = as_positive(fps, "fps")
        track = _Track.of(result)
        self._frame(track)
        if len(track.t) > 1:
            self.draw_trace(track.com)
        return track, speed, fps

    def play(self, result, speed: float = 1.0, fps: float = 30.0) -> None:
        """Play a result at ``speed`` × real time (0.25: four times slower), ``fps`` frames per second.

        Draws the COG path first and frames the camera on the motion. Sleeps between frames, at most
        1/fps each; the call lasts about (t_end − t_0) / speed seconds.
        """
        track, speed, fps = self._prepare(result, speed, fps)
        target = _Target(self.meshcat)
        start = time.monotonic()
        for k, i in enumerate(track.frames(fps, speed)):
            self._draw(target, track.q[i], track.com[i], track.grf[i], bool(track.air[i]))
            wait = start + (k + 1) / fps - time.monotonic()
            if wait > 0:
                time.sleep(min(wait, 1.0 / fps))

    def record(self, result, fps: float = 30.0, speed: float = 1.0, loop: bool = True) -> Animation:
        """Record a result as a MeshCat animation and load it into the viewer; returns it.

        Frame k (at k / fps s of animation time) shows the result at t_0 + k · speed / fps. The static
        scene shows the first sample. ``loop``: the page repeats the animation (else plays it once).
        """
        track, speed, fps = self._prepare(result, speed, fps)
        self._draw(_Target(self.meshcat), track.q[0], track.com[0], track.grf[0], bool(track.air[0]))
        anim = Animation(default_framerate=fps)
        for k, i in enumerate(track.frames(fps, speed)):
            with anim.at_frame(self.meshcat, k) as frame:
                self._draw(_Target(frame), track.q[i], track.com[i], track.grf[i], bool(track.air[i]))
        self.meshcat.set_animation(anim, play=True, repetitions=1_000_000 if loop else 1)
        return anim

    def static_html(self) -> str:
        """The scene (and its animation, if recorded) as one self-contained HTML page."""
        return self.meshcat.static_html()

    def jupyter_cell(self, height: int = 400):
        """An IPython HTML object showing the live viewer in a notebook (an iframe to :attr:`url`)."""
        if self.url is None:
            raise ViewerError("an offline viewer has no live page; use render_static()")
        return self.meshcat.jupyter_cell(height=height)

    def render_static(self, height: int = 400):
        """An IPython HTML object with a snapshot of the scene (works offline, no server needed)."""
        from IPython.display import HTML

        escaped = self.static_html().replace("&", "&amp;").replace('"', "&quot;")
        return HTML(
            f'<div style="height: {int(height)}px; width: 100%; overflow: hidden; resize: both">'
            f'<iframe srcdoc="{escaped}" style="width: 100%; height: 100%; border: none"></iframe></div>'
        )

    def close(self) -> None:
        """Stop the server this viewer started (if any) and drop the connection. Safe to call twice."""
        self._window.close()

    def __enter__(self) -> JumpViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        where = "offline" if self.url is None else self.url
        return f"JumpViewer({where})"


# -- recorded pages --------------------------------------------------------------------------------------


def record_html(
    robot,
    result,
    path: str | Path,
    *,
    fps: float = 30.0,
    speed: float = 1.0,
    loop: bool = True,
    force_scale: float = 0.005,
) -> Path:
    """Write a result as a self-contained HTML page with a MeshCat animation; returns the path.

    The page embeds MeshCat's JavaScript and the whole scene (no external script, works offline, about
    1 MB plus ~1 kB per frame) and plays the animation when opened. No server or browser is involved.

    Args:
        robot: :class:`~jumpbot_pin.robot.Jumpbot`.
        result: a simulation result (see the module doc).
        path: the .html file to write (its folder is created).
        fps: animation frames per second of animation time.
        speed: result time per animation time (0.25: four times slower than real time).
        loop: repeat the animation (else play it once).
        force_scale: ground-reaction arrow length per newton, m/N.
    """
    path = Path(path)
    with JumpViewer(robot, offline=True, force_scale=force_scale) as viewer:
        viewer.record(result, fps=fps, speed=speed, loop=loop)
        page = viewer.static_html()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return path


# -- screenshots -----------------------------------------------------------------------------------------

_CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

_SEEK_SCRIPT = """<script>
(function () {{
  document.querySelectorAll(".dg").forEach(function (e) {{ e.style.display = "none"; }});
  var a = viewer.animator;
  a.pause();
  if (a.actions.length > 0) {{ a.seek({time}); }}
  viewer.set_dirty();
}})();
</script>
"""


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable on PATH, or None."""
    for name in _CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot_html(
    html_path: str | Path,
    png_path: str | Path,
    *,
    time: float = 0.0,  # noqa: A002 - animation time, s
    width: int = 1280,
    height: int = 720,
    timeout: float = 90.0,
    chromium: str | None = None,
) -> Path:
    """Render a page written by :func:`record_html`, paused at animation time ``time`` (s), to a PNG.

    Uses headless Chromium (software WebGL through SwiftShader) on a temporary copy of the page with a
    small script appended that pauses the animation at ``time`` and hides MeshCat's control panel.
    The browser runs in its own process group, killed whole if it takes longer than ``timeout`` s.

    Raises:
        ViewerError: no Chromium found, the browser failed or timed out, or it wrote no image.
    """
    html_path = Path(html_path)
    png_path = Path(png_path)
    time_s = as_positive(time, "time", allow_zero=True)
    timeout = as_positive(timeout, "timeout")
    if int(width) <= 0 or int(height) <= 0:
        raise InvalidArgumentError("width/height", "expected positive pixel sizes", (width, height))
    browser = chromium or find_chromium()
    if browser is None:
        raise ViewerError("no Chromium found on PATH (Debian: apt-get install -y chromium)")
    try:
        page = html_path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ViewerError(f"cannot read {html_path} ({exc})") from exc
    if "</body>" not in page or "MeshCat.Viewer" not in page:
        raise ViewerError(f"{html_path} is not a MeshCat page")
    page = page.replace("</body>", _SEEK_SCRIPT.format(time=repr(float(time_s))) + "</body>", 1)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="jumpbot-shot-") as tmp:
        tmp = Path(tmp)
        page_copy = tmp / "page.html"
        page_copy.write_text(page, encoding="utf-8")
        shot = tmp / "shot.png"
        args = [
            browser,
            "--headless",
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-gpu",
            "--no-first-run",
            "--no-default-browser-check",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-extensions",
            "--disable-crash-reporter",
            "--disable-breakpad",
            "--hide-scrollbars",
            f"--user-data-dir={tmp / 'profile'}",
            f"--window-size={int(width)},{int(height)}",
            "--virtual-time-budget=3000",
            f"--screenshot={shot}",
            page_copy.as_uri(),
        ]
        _run_browser(args, timeout)
        if not shot.is_file() or shot.stat().st_size == 0:
            raise ViewerError(f"Chromium wrote no screenshot of {html_path}")
        shutil.copyfile(shot, png_path)
    return png_path


def _run_browser(args: list[str], timeout: float) -> None:
    try:
        proc = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
    except OSError as exc:
        raise ViewerError(f"cannot start the browser {args[0]} ({exc})") from exc
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        raise ViewerError(f"Chromium did not finish within {timeout:g} s") from None
    finally:
        _kill_group(proc)
    if proc.returncode != 0:
        tail = err.decode("utf-8", "replace").strip().splitlines()[-3:]
        raise ViewerError(f"Chromium exited with code {proc.returncode}: {' | '.join(tail)}")


def _kill_group(proc: subprocess.Popen) -> None:
    """Kill the process group the browser was started in (its helpers too), then reap it."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=5)
    if proc.stderr is not None:
        proc.stderr.close()
