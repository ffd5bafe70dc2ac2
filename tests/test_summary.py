"""The model summary: Tab. 1 read back, and the flat-foot standing pose."""

from __future__ import annotations

import numpy as np
import pytest

from jumpbot_pin.output.model_summary import flat_foot_angle, link_table, model_summary, standing_pose


def test_standing_pose_puts_the_heel_on_the_floor_and_the_shank_upright(robot):
    q = standing_pose(robot)
    points = robot.ground.contact_points(q)
    assert points["heel"][1] == pytest.approx(0.0, abs=1e-12)
    assert points["heel"][0] < 0.0  # the heel is behind the tip
    assert robot.ground.link_poses(q)["shank"].angle == pytest.approx(0.0, abs=1e-12)
    # Turning the foot a little further back lifts the tip's neighbour, the heel, below the floor.
    assert robot.ground.contact_points(q + np.array([0.01, -0.01, 0, 0]))["heel"][1] < 0.0
    assert 0.0 < flat_foot_angle(robot) < np.pi / 2


def test_link_table_and_summary_text_agree(robot):
    rows = {row["link"]: row for row in link_table(robot)}
    text = model_summary(robot)
    for link, row in rows.items():
        assert link in text and f"{row['mass_kg']:.3f}" in text
    assert f"{robot.mass:.3f} kg" in text
