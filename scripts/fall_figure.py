#!/usr/bin/env python3
"""Draw docs/images/fall.png: a limp fall that the run does not stop on (``stop_on=()``), in the style of the
paper's Fig. 9 (output/plots.py): stick figures through the fall, side by side, each with its time and the
named points that touch the floor (green). The robot stands on its flat foot with zero torque, tips backwards
on to its heel, the hip and the trunk top reach the floor (the time steps take over at the first), and it
comes to rest lying on the heel, hip and trunk top.

python scripts/fall_figure.py [output.png]
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import jumpbot_pin
from jumpbot_pin.dynamics.foot_contact import FloorContacts
from jumpbot_pin.output.plots import draw_robot

TIMES = (0.0, 0.1, 0.19, 0.265, 0.4, 1.0)  # s
SPACING = 1.05  # m between the figures' foot tips


def main(out: Path) -> None:
    robot = jumpbot_pin.load(actuators="ideal")
    flat = FloorContacts(robot.air.model, 0.8).flat_angle
    q0 = np.array([0.0, 0.0, flat, 0.1, 0.6, -0.4])
    result = jumpbot_pin.simulate(
        robot, lambda t, phase, q, v: np.zeros(3), q0, np.zeros(6), TIMES[-1], "ground", stop_on=()
    )
    fall = result.events_of("fall")[0].time
    fig, ax = plt.subplots(figsize=(13.0, 3.4))
    ax.axhline(0.0, color="0.4", lw=1.5)
    for i, tk in enumerate(TIMES):
        k = result.at(tk)
        q = result.q[k]
        offset = i * SPACING - q[0]
        draw_robot(ax, robot, q, offset=offset)
        for point in robot.air.contact_points(q).values():
            if point[1] < 1e-6:
                ax.plot(point[0] + offset, point[1], "D", color="tab:green", ms=5, zorder=5)
        stage = "time steps" if result.t[k] >= fall else "events"
        ax.text(i * SPACING, -0.05, f"{result.t[k]:.3f} s\n{stage}", ha="center", va="top", fontsize=7)
    ax.set_aspect("equal")
    ax.set_ylim(-0.15, 1.0)
    ax.set_xticks([])
    ax.set_ylabel("z / m")
    ax.set_xlabel("configurations, spaced for clarity (tip x removed); green: named points on the floor")
    ax.set_title(
        f"A limp fall with stop_on=(): the hip reaches the floor at {fall:.3f} s, the run goes on by "
        "Moreau–Jean time steps and the robot comes to rest"
    )
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    print(out)


if __name__ == "__main__":
    default = Path(__file__).resolve().parents[1] / "docs/images/fall.png"
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else default)
