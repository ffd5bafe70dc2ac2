"""Viewer: scene content, recorded animation decoded from the page, server lifecycle, argument checks.

No browser is involved here (see test_browser.py); pages are checked by decoding the drawing commands
they embed.
"""

from __future__ import annotations

import base64
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from support.browser import find_chromium, screenshot_html

import jumpbot_pin
from jumpbot_pin.errors import InvalidArgumentError, JumpbotError
from jumpbot_pin.output.track import Track
from jumpbot_pin.output.viewer import JumpViewer, ViewerError, record_html


@dataclass
class StandIn:
    """A result-like record: the robot crouches on the ground, then flies (not physics, just poses)."""

    t: np.ndarray
    phase: np.ndarray
    q: np.ndarray
    com: np.ndarray
    grf: np.ndarray
    events: list = field(default_factory=list)


def make_result(robot, n=41, duration=1.0, jump=0.25) -> StandIn:
    t = np.linspace(0.0, duration, n)
    s = t / duration
    bend = np.sin(np.pi * np.clip(s / 0.5, 0.0, 1.0))
    q = np.zeros((n, 6))
    q[:, 2] = 0.1 + 0.35 * bend
    q[:, 3] = -0.1 - 0.7 * bend
    q[:, 4] = 0.1 + 1.2 * bend
    q[:, 5] = -0.1 - 0.8 * bend
    air = s > 0.5
    q[:, 1] = np.where(air, jump * np.sin(np.pi * (s - 0.5) / 0.5), 0.0)
    q[:, 0] = np.where(air, 0.2 * (s - 0.5), 0.0)
    com = np.array([robot.air.com(qi) for qi in q])
    grf = np.where(air[:, None], 0.0, np.array([8.0, robot.mass * 9.81]) * (1.0 + bend[:, None]))
    return StandIn(t, np.where(air, "air", "ground"), q, com, grf)


@pytest.fixture(scope="module")
def result(robot):
    return make_result(robot)


def commands_of(page: str) -> list[dict]:
    """The MeshCat commands a page written by the viewer applies, in order."""
    blobs = re.findall(r'jumpbotCommand\("([A-Za-z0-9+/=]+)"\)', page)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def child_pids() -> set[int]:
    """Live (not zombie) children of this process, from /proc."""
    pids = set()
    for task in Path(f"/proc/{os.getpid()}/task").iterdir():
        text = (task / "children").read_text().split()
        pids.update(int(p) for p in text)
    live = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            live.add(pid)
    return live


def tracks_by_path(commands: list[dict]) -> dict[str, dict[str, list]]:
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    out = {}
    for entry in anim["animations"]:
        out[entry["path"]] = {
            track["name"]: [key["value"] for key in track["keys"]] for track in entry["clip"]["tracks"]
        }
    return out


# -- the recorded page ---------------------------------------------------------------------------------------


def test_page_is_self_contained_and_animated(robot, result, tmp_path):
    before = child_pids()
    path = record_html(robot, result, tmp_path / "out" / "jump.html", fps=20)
    assert child_pids() <= before, "recording must not leave processes behind"
    page = path.read_text(encoding="utf-8")
    assert page.lstrip().startswith("<!DOCTYPE html>")
    assert "MeshCat.Viewer" in page
    assert re.search(r"<script[^>]*\bsrc\s*=", page, re.I) is None, "no external scripts"
    assert re.search(r"<link[^>]*\bhref\s*=\s*[\"']https?:", page, re.I) is None
    assert path.stat().st_size > 200_000  # MeshCat's script is embedded (~1 MB)
    commands = commands_of(page)
    kinds = [c["type"] for c in commands]
    assert kinds.count("set_animation") == 1 and kinds[-1] == "set_animation", "animation applied last"
    # nine robot visuals; floor, 2 COG markers, shaft, head, trace, 2 heel markers, support polygon
    assert kinds.count("set_object") >= 9 + 9


def test_animation_frames_follow_the_result(robot, result, tmp_path):
    fps, speed = 20.0, 0.5
    page = record_html(robot, result, tmp_path / "jump.html", fps=fps, speed=speed).read_text()
    tracks = tracks_by_path(commands_of(page))
    duration = result.t[-1] - result.t[0]
    expected_frames = int(np.floor(duration * fps / speed + 1e-9)) + 1
    shank = tracks["/meshcat/jumpbot/robot/visuals/shank_0"]
    assert len(shank[".position"]) == expected_frames == 41

    # Frame k shows the sample at t0 + k * speed / fps: compare the shank box placement with Pinocchio.
    model = robot.air.model
    data = model.createData()
    geom = pin.buildGeomFromUrdf(model, str(jumpbot_pin.DEFAULT_URDF), pin.GeometryType.VISUAL)
    gdata = pin.GeometryData(geom)
    gid = geom.getGeometryId("shank_0")
    for k in (0, 13, 40):
        i = np.searchsorted(result.t, result.t[0] + k * speed / fps + 1e-12, side="right") - 1
        pin.forwardKinematics(model, data, result.q[i])
        pin.updateGeometryPlacements(model, data, geom, gdata)
        np.testing.assert_allclose(shank[".position"][k], gdata.oMg[gid].translation, atol=1e-12)

    # The phase: the ground marker is visible exactly on ground samples, the air marker in the air.
    ground = np.array(tracks["/meshcat/jumpbot/cog/ground"][".visible"])
    air = np.array(tracks["/meshcat/jumpbot/cog/air"][".visible"])
    index = Track.of(result).frames(fps, speed)
    is_air = result.phase[index] == "air"
    np.testing.assert_array_equal(air, is_air)
    np.testing.assert_array_equal(ground, ~is_air)
    assert is_air.any() and (~is_air).any()
    # The COG marker follows result.com in the x-z plane.
    cog = np.array(tracks["/meshcat/jumpbot/cog/air"][".position"])
    np.testing.assert_allclose(cog[:, [0, 2]], result.com[index], atol=1e-12)
    # The force arrow is hidden in the air and its shaft is |F| * force_scale long on the ground.
    shown = np.array(tracks["/meshcat/jumpbot/grf"][".visible"])
    np.testing.assert_array_equal(shown, ~is_air)
    scale = np.array(tracks["/meshcat/jumpbot/grf/shaft"][".scale"])  # keyed on ground frames only
    lengths = np.hypot(result.grf[index, 0], result.grf[index, 1]) * 0.005
    np.testing.assert_allclose(scale[:, 1], lengths[~is_air], rtol=1e-12)


def test_frames_at_fps_and_speed(result):
    track = Track.of(result)
    np.testing.assert_array_equal(track.frames(40.0, 1.0), np.arange(41))
    slow = track.frames(40.0, 0.25)
    assert len(slow) == 161 and slow[0] == 0 and slow[-1] == 40
    assert np.all(np.diff(slow) >= 0)
    fast = track.frames(10.0, 1.0)
    np.testing.assert_array_equal(fast, np.arange(0, 41, 4))


def test_arrow_points_along_the_force(robot):
    with JumpViewer(robot, offline=True, force_scale=0.01) as viewer:
        q = [0.1, 0.0, 0.2, -0.3, 0.5, -0.3]
        viewer.show(q, grf=(30.0, 40.0))
        tree = viewer._window.mirror.tree
        node = tree.find(["meshcat", "jumpbot", "grf", "shaft"])
        matrix = np.array(umsgpack.unpackb(node.transform)["matrix"]).reshape(4, 4).T
        # three.js cylinders run along their local y axis: that column is the arrow, 50 N * 0.01 m/N long.
        np.testing.assert_allclose(matrix[:3, 1], [0.3, 0.0, 0.4], atol=1e-12)
        np.testing.assert_allclose(matrix[[0, 2], 3], [0.1 + 0.15, 0.0 + 0.2], atol=1e-12)


def test_side_camera_looks_from_minus_y(robot):
    with JumpViewer(robot, offline=True) as viewer:
        viewer.set_side_camera((0.4, 0.6), height=2.0)
        tree = viewer._window.mirror.tree
        camera = tree.find(["Cameras", "default", "rotated", "<object>"])
        props = {p["property"]: p["value"] for p in map(umsgpack.unpackb, camera.properties)}
        distance = 1.0 / np.tan(np.radians(15.0))
        np.testing.assert_allclose(props["position"], [0.0, 0.0, distance])
        # The orbit centre is the origin, so the scene is shifted to put the target there.
        root = np.array(umsgpack.unpackb(tree.find(["meshcat", "jumpbot"]).transform)["matrix"])
        np.testing.assert_allclose(root.reshape(4, 4).T[:3, 3], [-0.4, 0.0, -0.6])


def test_offline_viewer_has_no_live_page(robot):
    with JumpViewer(robot, offline=True) as viewer:
        assert viewer.url is None and viewer.server_proc is None
        with pytest.raises(ViewerError, match="offline"):
            viewer.jupyter_cell()
        html = viewer.render_static()
        assert "srcdoc=" in html.data and "MeshCat.Viewer" in html.data


# -- argument checks -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda r: r.__dict__.pop("grf"), "no field 'grf'"),
        (lambda r: setattr(r, "q", r.q[:, :4]), r"result.q.*shape"),
        (lambda r: r.com.__setitem__((3, 0), np.nan), "non-finite"),
        (lambda r: setattr(r, "phase", np.array(["ground"] * 40 + ["flying"])), "unknown phases"),
        (lambda r: setattr(r, "t", r.t[::-1].copy()), "non-decreasing"),
    ],
)
def test_bad_results_are_refused(robot, change, message, tmp_path):
    bad = make_result(robot)
    change(bad)
    with pytest.raises(InvalidArgumentError, match=message):
        record_html(robot, bad, tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()


def test_bad_arguments_are_refused(robot, result, tmp_path):
    with JumpViewer(robot, offline=True) as viewer:
        with pytest.raises(InvalidArgumentError, match="'q'"):
            viewer.show([0.0] * 5)
        with pytest.raises(InvalidArgumentError, match="'phase'"):
            viewer.show([0.0] * 6, phase="flying")
        with pytest.raises(InvalidArgumentError, match="'speed'"):
            viewer.play(result, speed=0.0)
        with pytest.raises(InvalidArgumentError, match="'speed'"):
            viewer.play(result, speed=float("nan"))
    with pytest.raises(InvalidArgumentError, match="force_scale"):
        JumpViewer(robot, offline=True, force_scale=-1.0)
    with pytest.raises(InvalidArgumentError, match="offline"):
        JumpViewer(robot, offline=True, zmq_url="tcp://127.0.0.1:6000")


def test_screenshot_without_a_browser_says_so(robot, result, tmp_path, monkeypatch):
    page = record_html(robot, result, tmp_path / "jump.html")
    monkeypatch.setenv("PATH", str(tmp_path))
    assert find_chromium() is None
    with pytest.raises(ViewerError, match="no Chromium"):
        screenshot_html(page, tmp_path / "shot.png")
    with pytest.raises(ViewerError, match="cannot start"):
        screenshot_html(page, tmp_path / "shot.png", chromium=str(tmp_path / "missing-browser"))
    (tmp_path / "plain.html").write_text("<html><body>hello</body></html>")
    with pytest.raises(ViewerError, match="not a MeshCat page"):
        screenshot_html(tmp_path / "plain.html", tmp_path / "shot.png", chromium="/bin/true")
    assert issubclass(ViewerError, JumpbotError)


# -- a live server -------------------------------------------------------------------------------------------


def test_server_starts_plays_and_stops(robot, result):
    before = child_pids()
    with JumpViewer(robot, timeout=20.0) as viewer:
        proc = viewer.server_proc
        assert proc is not None and proc.poll() is None
        assert proc.pid in child_pids()
        assert viewer.url.startswith("http://127.0.0.1:") and viewer.url.endswith("/static/")
        assert viewer.zmq_url.startswith("tcp://127.0.0.1:")
        viewer.show([0.0, 0.0, 0.2, -0.3, 0.5, -0.3], grf=(0.0, 40.0))
        start = time.monotonic()
        viewer.play(result, speed=2.0)  # 1 s of result at twice real time
        elapsed = time.monotonic() - start
        assert 0.4 <= elapsed <= 3.0, elapsed
        # A second client on the same server; it does not own (or stop) the server.
        with JumpViewer(robot, zmq_url=viewer.zmq_url, timeout=5.0) as other:
            assert other.server_proc is None and other.url == viewer.url
            other.show([0.0] * 6)
        assert proc.poll() is None
        assert "MeshCat.Viewer" in viewer.static_html()
    assert proc.poll() is not None, "close() must stop the server it started"
    viewer.close()  # twice is fine
    assert child_pids() <= before


def test_slow_motion_takes_longer(robot, result):
    short = make_result(robot, n=11, duration=0.2)
    with JumpViewer(robot, offline=True) as viewer:
        start = time.monotonic()
        viewer.play(short, speed=0.25)
        elapsed = time.monotonic() - start
    assert 0.7 <= elapsed <= 2.5, elapsed  # 0.2 s at quarter speed: 0.8 s


def test_unreachable_server_times_out(robot):
    start = time.monotonic()
    with pytest.raises(ViewerError, match="no MeshCat server answered"):
        JumpViewer(robot, zmq_url="tcp://127.0.0.1:9", timeout=0.5)
    assert time.monotonic() - start < 5.0
