"""Figures of an optimal jump: the plan against its simulated run and against the hand-planned jump."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..dynamics.jumpbot import ACTUATED_JOINTS

__all__ = ["comparison_figure", "save_comparison"]


def comparison_figure(robot, plan, result, hand=None):
    """COG height and torques over time: the optimal plan, its simulated run, the hand-planned jump.

    ``hand``: a simulation result of the hand-planned quintic jump, or None. Returns the figure.
    """
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    planned_com = np.array([robot.air.com(q) for q in plan.q])
    top.plot(result.t, result.com[:, 1], color="C0", label=f"optimal, simulated ({plan.actuators})")
    top.plot(plan.t, planned_com[:, 1], "o", ms=2.5, color="C1", label="optimal plan (nodes)")
    if hand is not None:
        top.plot(hand.t, hand.com[:, 1], color="C2", label="hand-planned quintic push-off, simulated")
    for name, time in (("lift-off", plan.liftoff_time), ("touchdown", plan.touchdown_time)):
        top.axvline(time, color="0.6", lw=0.8, ls="--")
        top.text(time, top.get_ylim()[1], f" {name} (plan)", va="top", fontsize=8, color="0.4")
    top.set_ylabel("COG height, m")
    top.set_title(f"optimal {plan.objective} jump: apex {plan.apex:.3f} m above lift-off (plan)")
    top.legend(loc="upper right", fontsize=8)
    top.grid(alpha=0.3)
    for j, name in enumerate(ACTUATED_JOINTS):
        bottom.plot(result.t, result.tau[:, j], color=f"C{j}", label=f"{name} (simulated)")
        bottom.step(
            plan.t, plan.tau[:, j], where="post", color=f"C{j}", lw=0.8, ls=":", label=f"{name} (plan)"
        )
    bottom.set_xlabel("t, s")
    bottom.set_ylabel("motor torque, N m")
    bottom.legend(loc="lower right", fontsize=7, ncol=2)
    bottom.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def save_comparison(robot, plan, result, path: str | Path, hand=None) -> Path:
    """Write :func:`comparison_figure` to ``path`` (PNG); returns the path."""
    import matplotlib.pyplot as plt

    fig = comparison_figure(robot, plan, result, hand)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
