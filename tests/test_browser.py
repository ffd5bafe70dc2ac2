"""A real browser draws the recorded page: headless Chromium screenshots at two animation times.

Pixels of the links' URDF colours (shaded a little by MeshCat's lights) must be present, the phase
marker must have the phase's colour, and the robot must be higher in the air frame than at the start.
A page with the robot hidden is the negative control: the same detector finds no link there.
Skipped only when no Chromium is installed (Debian: ``apt-get install -y chromium``).
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from support.browser import find_chromium, screenshot_html
from test_viewer import make_result

from jumpbot_pin.output.viewer import AIR_COLOUR, GROUND_COLOUR, JumpViewer, record_html

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(
        find_chromium() is None, reason="Chromium is not installed (apt-get install -y chromium)"
    ),
]

LINKS = {
    "shank": (0.16, 0.42, 0.80),
    "thigh": (0.93, 0.55, 0.12),
    "trunk": (0.78, 0.16, 0.18),
}
WIDTH, HEIGHT = 960, 540


def mask_of(image: np.ndarray, rgb, tolerance=0.07) -> np.ndarray:
    """Pixels that are ``rgb`` lit by a factor 0.6 … 1.5 (the shading of a flat face), within tolerance."""
    ref = np.asarray(rgb, dtype=float)
    scale = image @ ref / (ref @ ref)
    error = np.abs(image - scale[..., None] * ref).max(axis=-1)
    return (error < tolerance) & (scale > 0.6) & (scale < 1.5)


def shoot(html, png, time) -> np.ndarray:
    screenshot_html(html, png, time=time, width=WIDTH, height=HEIGHT, timeout=90.0)
    image = np.asarray(Image.open(png).convert("RGB"), dtype=float) / 255.0
    assert image.shape == (HEIGHT, WIDTH, 3)
    return image


@pytest.fixture(scope="module")
def shots(robot, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("browser")
    result = make_result(robot)  # ground until t = 0.5 s, then a 0.25 m hop, highest at t = 0.75 s
    html = record_html(robot, result, tmp / "jump.html")
    return {"start": shoot(html, tmp / "start.png", 0.0), "air": shoot(html, tmp / "air.png", 0.75)}


@pytest.mark.parametrize("frame", ["start", "air"])
def test_every_link_is_drawn(shots, frame):
    image = shots[frame]
    assert image.std() > 0.02, "blank canvas"
    for link, rgb in LINKS.items():
        count = int(mask_of(image, rgb).sum())
        assert count > 150, f"{frame}: only {count} pixels of the {link} colour {rgb}"


def test_phase_marker_has_the_phase_colour(shots):
    green_start = int(mask_of(shots["start"], GROUND_COLOUR).sum())
    magenta_start = int(mask_of(shots["start"], AIR_COLOUR).sum())
    green_air = int(mask_of(shots["air"], GROUND_COLOUR).sum())
    magenta_air = int(mask_of(shots["air"], AIR_COLOUR).sum())
    assert green_start > 40 and magenta_start < 5, (green_start, magenta_start)
    assert magenta_air > 40 and green_air < 5, (green_air, magenta_air)


def test_robot_is_higher_in_the_air(shots):
    rows = {}
    for frame, image in shots.items():
        ys, _ = np.nonzero(mask_of(image, LINKS["shank"]))
        rows[frame] = ys.mean()
    # 0.25 m of hop; the view is at most ~2 m high over 540 px, so at least ~60 px.
    assert rows["start"] - rows["air"] > 40, rows


def test_detector_sees_no_robot_when_it_is_hidden(robot, tmp_path):
    with JumpViewer(robot, offline=True) as viewer:
        viewer.meshcat["jumpbot/robot"].set_property("visible", False)
        (tmp_path / "empty.html").write_text(viewer.static_html(), encoding="utf-8")
    image = shoot(tmp_path / "empty.html", tmp_path / "empty.png", 0.0)
    for link, rgb in LINKS.items():
        assert int(mask_of(image, rgb).sum()) < 5, link
    assert int(mask_of(image, GROUND_COLOUR).sum()) > 40, "the rest of the scene is still drawn"
