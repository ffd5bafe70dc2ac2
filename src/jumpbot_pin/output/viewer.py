"""Show the jumping robot in MeshCat: the live :class:`JumpViewer` and recorded HTML animations.

Built on meshcat 0.3.2 and :class:`pinocchio.visualize.MeshcatVisualizer`. This module is the public face;
the work is done by

- :mod:`~jumpbot_pin.output.scene`: what is drawn and where (robot, floor, COG marker and path, ground
  reaction arrow, heel contact marker, support polygon, side camera);
- :mod:`~jumpbot_pin.output.track`: the checked fields of a result and the samples shown per frame;
- :mod:`~jumpbot_pin.output.meshcat_transport`: the MeshCat server process and the connection to it;
- :mod:`~jumpbot_pin.output.scene_mirror`: the scene kept in this process and the offline page.

Two ways to use it:

- :class:`JumpViewer` starts its own MeshCat server (or connects to a running one) and draws live:
  :meth:`JumpViewer.show` one configuration, :meth:`JumpViewer.play` a whole result at (scaled) real time.
- :func:`record_html` writes a result as a self-contained HTML page with a MeshCat animation (JavaScript
  embedded, works offline, needs no server and starts no process).

A result is any object with the fields of a simulation result: ``t`` (N,) s, ``phase`` (N,) strings
(Phase values: "ground", "air", "flat", "heel", …), ``q`` (N, 6) air coordinates, ``com`` (N, 2) world
(x, z) m, ``grf`` (N, 2) (Fx, Fz) N and optionally ``heel_force`` (N, 2) N (see
:mod:`~jumpbot_pin.output.track`).

Every exchange with a server has a timeout (:class:`~jumpbot_pin.errors.ViewerError` when it expires).
"""

from __future__ import annotations

import html
import subprocess
import time
from pathlib import Path

import pinocchio as pin

from ..checks import as_positive, as_vector
from ..errors import InvalidArgumentError, ViewerError
from .meshcat_lib import Animation, meshcat
from .meshcat_transport import open_window
from .scene import AIR_COLOUR, GROUND_COLOUR, Scene, load_visual_model
from .track import PHASES, Track

__all__ = ["AIR_COLOUR", "GROUND_COLOUR", "JumpViewer", "ViewerError", "record_html"]


class JumpViewer:
    """The robot, the floor, its COG, the ground reaction force, the heel contact and the support polygon.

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
        force_scale = as_positive(force_scale, "force_scale")
        timeout = as_positive(timeout, "timeout")
        if offline and (zmq_url is not None or open):
            raise InvalidArgumentError(
                "offline", "an offline viewer takes no zmq_url and cannot open a page", offline
            )
        visual_model = load_visual_model(robot.air.model, urdf)
        self._window = open_window(zmq_url, offline=offline, timeout=timeout)
        try:
            self.meshcat = meshcat.Visualizer(window=self._window)
            self._scene = Scene(self.meshcat, robot, visual_model, force_scale)
            self.visualizer = self._scene.visualizer
            self.show(pin.neutral(robot.air.model))
            if open:
                self._window.open()
        except BaseException:
            self._window.close()
            raise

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

    @property
    def force_scale(self) -> float:
        """Arrow length per newton of ground reaction, m/N (used from the next drawing on)."""
        return self._scene.force_scale

    @force_scale.setter
    def force_scale(self, value: float) -> None:
        self._scene.force_scale = value

    # -- scene --------------------------------------------------------------------------------------------
    def set_side_camera(self, target=(0.0, 0.5), height: float = 1.3) -> None:
        """Look at the x–z plane from the robot's right side (from −y), x to the right, z up.

        Args:
            target: (2,) world (x, z) at the centre of the view, m.
            height: height of the plane y = 0 seen in the view, m (the camera's distance follows from it
                and a 30° vertical field of view).
        """
        self._scene.set_side_camera(target, height)

    def frame_result(self, result) -> None:
        """Point the side camera at the whole of a result and size the floor under it."""
        self._scene.frame(Track.of(result))

    def draw_trace(self, com) -> None:
        """Draw a COG path, (N, 2) world (x, z) in m, as a line in the plane y = 0."""
        self._scene.draw_trace(com)

    def show(self, q, *, grf=(0.0, 0.0), phase: str = "ground", heel_force=(0.0, 0.0)) -> None:
        """Show the robot at an air configuration q (6,), with its COG and the floor's forces.

        Args:
            q: (6,) air coordinates (m, rad).
            grf: (2,) total force of the floor on the foot (Fx, Fz), N.
            phase: a :class:`~jumpbot_pin.dynamics.phase.Phase` value ("ground", "air", "flat", …).
            heel_force: (2,) the part of ``grf`` on the heel, N (the heel marker lights when Fz > 0).
        """
        q = as_vector(q, 6, "q")
        grf = as_vector(grf, 2, "grf")
        heel_force = as_vector(heel_force, 2, "heel_force")
        if phase not in PHASES:
            raise InvalidArgumentError("phase", f"expected one of {', '.join(PHASES)}", phase)
        self._scene.draw(self.meshcat, q, self.robot.air.com(q), grf, str(phase), heel_force)

    def _prepare(self, result, speed, fps) -> tuple[Track, float, float]:
        """Checked (track, speed, fps) of a result; frames the camera on it and draws its COG path."""
        speed = as_positive(speed, "speed")
        fps = as_positive(fps, "fps")
        track = Track.of(result)
        self._scene.frame(track)
        if len(track.t) > 1:
            self._scene.draw_trace(track.com)
        return track, speed, fps

    def play(self, result, speed: float = 1.0, fps: float = 30.0) -> None:
        """Play a result at ``speed`` × real time (0.25: four times slower), ``fps`` frames per second.

        Draws the COG path first and frames the camera on the motion. Sleeps between frames, at most
        1/fps each; the call lasts about (t_end − t_0) / speed seconds.
        """
        track, speed, fps = self._prepare(result, speed, fps)
        start = time.monotonic()
        for k, i in enumerate(track.frames(fps, speed)):
            self._scene.draw_sample(self.meshcat, track, i)
            wait = start + (k + 1) / fps - time.monotonic()
            if wait > 0:
                time.sleep(min(wait, 1.0 / fps))

    def record(self, result, fps: float = 30.0, speed: float = 1.0, loop: bool = True) -> Animation:
        """Record a result as a MeshCat animation and load it into the viewer; returns it.

        Frame k (at k / fps s of animation time) shows the result at t_0 + k · speed / fps. The static
        scene shows the first sample. ``loop``: the page repeats the animation (else plays it once).
        """
        track, speed, fps = self._prepare(result, speed, fps)
        self._scene.draw_sample(self.meshcat, track, 0)
        anim = Animation(default_framerate=fps)
        for k, i in enumerate(track.frames(fps, speed)):
            with anim.at_frame(self.meshcat, k) as frame:
                self._scene.draw_sample(frame, track, i)
        self.meshcat.set_animation(anim, play=True, repetitions=1_000_000 if loop else 1)
        return anim

    # -- pages --------------------------------------------------------------------------------------------
    def static_html(self, title: str = "jumpbot") -> str:
        """The scene (and its animation, if recorded) as one self-contained HTML page titled ``title``."""
        return self._window.mirror.html(title=html.escape(title))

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

    # -- lifetime -----------------------------------------------------------------------------------------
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


def record_html(
    robot,
    result,
    path: str | Path,
    *,
    fps: float = 30.0,
    speed: float = 1.0,
    loop: bool = True,
    force_scale: float = 0.005,
    title: str = "jumpbot",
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
        title: the page's title (``jumpbot jump`` puts its run id there).
    """
    path = Path(path)
    with JumpViewer(robot, offline=True, force_scale=force_scale) as viewer:
        viewer.record(result, fps=fps, speed=speed, loop=loop)
        page = viewer.static_html(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return path
