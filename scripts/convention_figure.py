#!/usr/bin/env python3
"""Draw docs/images/conventions.png: the zero pose and a crouch, with every coordinate's positive direction.

python scripts/convention_figure.py [output.png]
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Arc, FancyArrowPatch

import jumpbot_pin
from jumpbot_pin.output.plots import draw_robot


def angle_arc(ax, centre, start_deg, sweep_deg, radius, label, colour="k"):
    """Counter-clockwise arc from the direction start_deg (measured from +x) sweeping sweep_deg."""
    lo, hi = sorted((start_deg, start_deg + sweep_deg))
    ax.add_patch(Arc(centre, 2 * radius, 2 * radius, theta1=lo, theta2=hi, color=colour, lw=1.2))
    end = np.radians(start_deg + sweep_deg)
    tip = (centre[0] + radius * np.cos(end), centre[1] + radius * np.sin(end))
    direction = np.sign(sweep_deg) * np.array([-np.sin(end), np.cos(end)])
    ax.add_patch(
        FancyArrowPatch(
            np.array(tip) - 0.004 * direction, tip, arrowstyle="-|>", mutation_scale=9, color=colour
        )
    )
    mid = np.radians(start_deg + sweep_deg / 2)
    ax.text(
        centre[0] + 1.35 * radius * np.cos(mid),
        centre[1] + 1.35 * radius * np.sin(mid),
        label,
        ha="center",
        va="center",
        fontsize=9,
        color=colour,
    )


def main(out: Path) -> None:
    robot = jumpbot_pin.load()
    crouch = np.array([0.0, 0.0, 0.45, -1.2, 2.3, -1.9])
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(9, 5.2))
    for ax in (ax0, ax1):
        ax.axhline(0, color="0.4", lw=1.5)
        ax.set_aspect("equal")
        ax.set_xlim(-0.45, 0.35)
        ax.set_ylim(-0.08, 1.02)
        ax.set_xlabel("x / m (forward)")
    ax0.set_ylabel("z / m (up)")
    draw_robot(ax0, robot, np.zeros(6))
    ax0.set_title("zero pose: all q = 0, every link straight up")
    for name, z in (
        ("foot tip (q1, q2)", 0.0),
        ("ankle", 0.0935),
        ("knee", 0.3485),
        ("hip", 0.6025),
        ("trunk top", 0.9725),
    ):
        ax0.annotate(name, (0.0, z), (0.08, z + 0.01), fontsize=8, arrowprops={"arrowstyle": "-", "lw": 0.5})
    angle_arc(ax0, (-0.3, 0.82), 0, 90, 0.06, "+", "tab:green")
    ax0.text(
        -0.3, 0.7, "positive angles:\ncounter-clockwise", ha="center", va="top", fontsize=8, color="tab:green"
    )

    draw_robot(ax1, robot, crouch)
    poses = robot.air.link_poses(crouch)
    vertical = 90.0
    base = 0.0
    for link, q_label, radius in (
        ("foot", "q3", 0.05),
        ("shank", "q4", 0.05),
        ("thigh", "q5", 0.05),
        ("trunk", "q6", 0.06),
    ):
        pose = poses[link]
        absolute = np.degrees(pose.angle)
        start = vertical + base
        angle_arc(ax1, pose.joint, start, absolute - base, radius, q_label, "tab:blue")
        ax1.plot(
            [pose.joint[0], pose.joint[0] - 1.6 * radius * np.sin(np.radians(base))],
            [pose.joint[1], pose.joint[1] + 1.6 * radius * np.cos(np.radians(base))],
            ":",
            color="0.5",
            lw=0.8,
        )
        base = absolute
    ax1.set_title(
        "crouch q3..q6 = (0.45, −1.2, 2.3, −1.9) rad\neach angle from the link below (q3: from vertical)"
    )
    fig.suptitle(
        "Coordinates of the jumping robot: seen from its right side, angles counter-clockwise positive",
        fontsize=10,
    )
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(
        Path(sys.argv[1])
        if len(sys.argv) > 1
        else Path(__file__).resolve().parents[1] / "docs/images/conventions.png"
    )
