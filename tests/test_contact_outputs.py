"""Outputs of the contact phases on hand-built results (test_summary.build): CSV, figures, viewer and page."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
import umsgpack
from matplotlib.collections import PolyCollection
from support.browser import find_chromium
from test_summary import build, poses, x_heel
from test_viewer import StandIn, commands_of, make_result, tracks_by_path

from jumpbot_pin.errors import InvalidArgumentError
from jumpbot_pin.output.files import CSV_HEADER, MOTOR_COLUMNS, write_csv
from jumpbot_pin.output.motor_plots import motor_figure, operating_groups
from jumpbot_pin.output.plots import (
    PHASE_COLOURS,
    PHASE_LABELS,
    SUPPORT_COLOUR,
    com_figure,
    configuration_figure,
    save_jump_figures,
    signals_figure,
)
from jumpbot_pin.output.track import Track
from jumpbot_pin.output.viewer import JumpViewer, record_html

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def flat_result(robot):
    return build(robot)


# -- trajectory.csv ------------------------------------------------------------------------------------------


def test_csv_has_the_heel_force_columns(re40_robot, flat_result, tmp_path):
    path = tmp_path / "trajectory.csv"
    motors = re40_robot.actuators.signals(flat_result.tau, flat_result.v[:, 3:])
    write_csv(flat_result, path, run_id="abc", motors=motors)
    assert path.read_text(encoding="utf-8").splitlines()[0] == "# run_id: abc"
    rows = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8", skip_header=1)
    assert list(rows.dtype.names) == list(CSV_HEADER) + list(MOTOR_COLUMNS)
    np.testing.assert_array_equal(rows["heel_force_x_N"], flat_result.heel_force[:, 0])
    np.testing.assert_array_equal(rows["heel_force_z_N"], flat_result.heel_force[:, 1])
    np.testing.assert_array_equal(rows["grf_z_N"], flat_result.grf[:, 1])


# -- figures -------------------------------------------------------------------------------------------------


def legend_texts(legend) -> list[str]:
    return [text.get_text() for text in legend.get_texts()]


def test_configurations_draw_the_support_polygon_and_the_heel(robot, flat_result):
    fig = configuration_figure(robot, flat_result)
    (ax,) = fig.axes
    support = [line for line in ax.lines if line.get_color() == SUPPORT_COLOUR]
    assert support, "no support polygon drawn"
    for line in support:  # heel to tip, on the floor
        assert np.ptp(line.get_xdata()) == pytest.approx(abs(x_heel(robot)))
        np.testing.assert_array_equal(line.get_ydata(), [0.0, 0.0])
    assert any(line.get_marker() == "^" for line in ax.lines), "heel contact not marked"
    labels = legend_texts(ax.get_legend())
    assert labels[:3] == [PHASE_LABELS[p] for p in ("ground", "air", "flat")]
    assert "support polygon (foot flat)" in labels and "heel carries load" in labels
    tiptoe = configuration_figure(robot, build(robot, final="ground", heel_strike=False))
    assert not [line for line in tiptoe.axes[0].lines if line.get_color() == SUPPORT_COLOUR]
    assert not any(line.get_marker() == "^" for line in tiptoe.axes[0].lines)


def test_signals_show_tip_and_heel_forces_and_every_phase(flat_result):
    fig = signals_figure(flat_result, robot=None)
    lines = {line.get_label(): line for line in fig.axes[2].lines}
    np.testing.assert_array_equal(lines["heel Fz"].get_ydata(), flat_result.heel_force[:, 1])
    tip = flat_result.grf - flat_result.heel_force
    np.testing.assert_array_equal(lines["tip Fz"].get_ydata(), tip[:, 1])
    np.testing.assert_array_equal(lines["tip Fx"].get_ydata(), tip[:, 0])
    assert [t.get_text() for t in fig.axes[4].get_yticklabels()] == ["ground", "air", "flat"]
    assert legend_texts(fig.legends[0]) == [PHASE_LABELS[p] for p in ("ground", "air", "flat")]
    shades = {tuple(np.round(p.get_facecolor()[:3], 3)) for p in fig.axes[0].patches}
    assert tuple(np.round(matplotlib.colors.to_rgb(PHASE_COLOURS["flat"]), 3)) in shades


def test_com_figure_shades_the_support_polygon_and_marks_heel_strikes(robot, flat_result):
    fig = com_figure(flat_result, robot=robot)
    ax_z, ax_x = fig.axes
    bands = [c for c in ax_x.collections if isinstance(c, PolyCollection)]
    assert [c.get_label() for c in bands] == ["support polygon − tip"]
    lowest = min(path.vertices[:, 1].min() for path in bands[0].get_paths())
    assert lowest == pytest.approx(1000 * x_heel(robot))
    assert "heel strike" in legend_texts(ax_z.get_legend())
    assert legend_texts(fig.legends[0]) == [PHASE_LABELS[p] for p in ("ground", "air", "flat")]


def test_figures_are_written_and_motor_points_go_by_phase(re40_robot, flat_result, tmp_path):
    paths = save_jump_figures(re40_robot, flat_result, tmp_path)
    assert sorted(paths) == ["com", "configurations", "motors", "signals"]
    for path in paths.values():
        assert path.is_file() and path.stat().st_size > 10_000
    groups = operating_groups(flat_result)
    assert [g[0] for g in groups] == [
        "push-off",
        "after lift-off: ground (tip)",
        "flight (air)",
        "after lift-off: flat (tip + heel)",
    ]
    masks = np.array([g[2] for g in groups])
    np.testing.assert_array_equal(masks.sum(axis=0), 1)  # every row in exactly one group
    labels = legend_texts(motor_figure(re40_robot, flat_result).axes[0].get_legend())
    assert "after lift-off: flat (tip + heel)" in labels


# -- viewer --------------------------------------------------------------------------------------------------


def test_recorded_page_has_the_heel_marker_and_the_support_polygon(robot, flat_result, tmp_path):
    fps = 20.0
    commands = commands_of(record_html(robot, flat_result, tmp_path / "jump.html", fps=fps).read_text())
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    for name in ("heel/loaded", "heel/free", "support"):
        assert f"/meshcat/jumpbot/{name}" in objects, name
    tracks = tracks_by_path(commands)
    index = Track.of(flat_result).frames(fps, 1.0)
    flat = flat_result.phase[index] == "flat"
    loaded = flat_result.heel_force[index, 1] > 0.0
    assert flat.any() and (~flat).any() and np.array_equal(loaded, flat)
    support = tracks["/meshcat/jumpbot/support"]
    np.testing.assert_array_equal(support[".visible"], flat)
    xh = x_heel(robot)
    scale = np.array(support[".scale"])  # keyed on the frames that show it
    np.testing.assert_allclose(scale[:, 0], abs(xh), rtol=1e-12)
    np.testing.assert_allclose(np.array(support[".position"])[:, 0], 0.5 * xh, atol=1e-12)
    np.testing.assert_array_equal(tracks["/meshcat/jumpbot/heel/loaded"][".visible"], loaded)
    np.testing.assert_array_equal(tracks["/meshcat/jumpbot/heel/free"][".visible"], ~loaded)
    heel = np.array(tracks["/meshcat/jumpbot/heel/free"][".position"])
    expected = np.array([robot.air.contact_points(q)["heel"] for q in flat_result.q[index]])
    np.testing.assert_allclose(heel[:, [0, 2]], expected, atol=1e-12)


def test_the_force_arrow_starts_at_the_centre_of_pressure(robot):
    flat, _ = poses(robot)
    xh = x_heel(robot)
    with JumpViewer(robot, offline=True, force_scale=0.01) as viewer:
        viewer.show(flat, grf=(0.0, 40.0), heel_force=(0.0, 10.0), phase="flat")
        tree = viewer._window.mirror.tree
        node = tree.find(["meshcat", "jumpbot", "grf", "shaft"])
        matrix = np.array(umsgpack.unpackb(node.transform)["matrix"]).reshape(4, 4).T
        # a quarter of the load on the heel: the centre of pressure a quarter of the way to it; 0.4 m up
        np.testing.assert_allclose(matrix[[0, 2], 3], [0.25 * xh, 0.2], atol=1e-12)
        with pytest.raises(InvalidArgumentError, match="'phase'"):
            viewer.show(flat, phase="floating")


def test_tracks_take_every_phase_and_default_the_heel_force(robot):
    stand_in = make_result(robot)
    assert not hasattr(stand_in, "heel_force")
    track = Track.of(stand_in)
    np.testing.assert_array_equal(track.heel_force, np.zeros((len(stand_in.t), 2)))
    phases = np.array(["ground", "air", "flat", "heel", "tip_slide", "heel_slide", "flat_slide"] * 6)[:41]
    varied = StandIn(stand_in.t, phases, stand_in.q, stand_in.com, stand_in.grf)
    np.testing.assert_array_equal(Track.of(varied).phase, phases)
    varied.heel_force = np.zeros((41, 3))
    with pytest.raises(InvalidArgumentError, match="heel_force"):
        Track.of(varied)


@pytest.mark.browser
@pytest.mark.skipif(find_chromium() is None, reason="Chromium is not installed")
def test_browser_shows_the_support_strip_only_on_the_flat_foot(robot, flat_result, tmp_path):
    from test_browser import mask_of, shoot

    from jumpbot_pin.output.scene import SUPPORT_COLOUR as YELLOW

    def yellow_near_floor(png, time):
        image = shoot(page, tmp_path / png, time)
        low = image[int(0.7 * image.shape[0]) :]  # the floor is in the lowest part of the framed view
        return int(mask_of(low, YELLOW).sum())  # (higher up, orange-on-green edges blend to yellow)

    page = record_html(robot, flat_result, tmp_path / "jump.html")
    on_tip, on_flat = yellow_near_floor("tip.png", 0.45), yellow_near_floor("flat.png", 0.75)
    assert on_tip < 5 and on_flat > 100, (on_tip, on_flat)
