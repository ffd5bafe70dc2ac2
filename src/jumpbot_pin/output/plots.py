"""Figures of a jump: configurations (paper Fig. 9), COG (Fig. 10), signals (matplotlib, any backend).

Each function takes plain results and returns a ``matplotlib.figure.Figure``; :func:`save_jump_figures`
writes the three PNG files the command line produces.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..description import JUMPBOT_LINKS
from ..dynamics.jumpbot import ACTUATED_JOINTS, Jumpbot

__all__ = ["LINK_COLOURS", "configuration_figure", "com_figure", "signals_figure", "save_jump_figures"]

#: Link colours, as in the URDF's visual materials.
LINK_COLOURS = {
    "foot": (0.25, 0.25, 0.28),
    "shank": (0.16, 0.42, 0.80),
    "thigh": (0.93, 0.55, 0.12),
    "trunk": (0.78, 0.16, 0.18),
}
_PHASE_COLOUR = {"air": "#dbe9f7"}


def draw_robot(
    ax, robot: Jumpbot, q_air, *, offset: float = 0.0, alpha: float = 1.0, com: bool = True
) -> None:
    """Draw the robot at air configuration ``q_air`` (6,) as a stick figure on ``ax``, x shifted by offset."""
    poses = robot.air.link_poses(q_air)
    points = robot.air.contact_points(q_air)
    heel, tip = points["heel"], points["foot_tip"]
    ankle = poses["shank"].joint
    ax.fill(
        [tip[0] + offset, heel[0] + offset, ankle[0] + offset],
        [tip[1], heel[1], ankle[1]],
        color=LINK_COLOURS["foot"],
        alpha=0.35 * alpha,
        lw=0,
    )
    for link in JUMPBOT_LINKS:
        pose = poses[link]
        ax.plot(
            [pose.joint[0] + offset, pose.distal[0] + offset],
            [pose.joint[1], pose.distal[1]],
            color=LINK_COLOURS[link],
            lw=4 if link == "trunk" else 3,
            alpha=alpha,
            solid_capstyle="round",
        )
        ax.plot(pose.joint[0] + offset, pose.joint[1], "o", color="k", ms=3, alpha=alpha)
    if com:
        c = robot.air.com(q_air)
        ax.plot(c[0] + offset, c[1], "o", mfc="w", mec="k", ms=6, alpha=alpha)


def _shade_phases(ax, result) -> None:
    for phase, t0, t1 in result.phase_intervals():
        if phase in _PHASE_COLOUR:
            ax.axvspan(t0, t1, color=_PHASE_COLOUR[phase], lw=0, zorder=0)


def configuration_figure(robot: Jumpbot, result, *, count: int = 12, spacing: float = 0.32):
    """Stick figures through the jump, side by side (cf. the paper's Fig. 9).

    Times are chosen evenly up to the end of the landing, with lift-off and touchdown included.
    """
    t = result.t
    times = list(np.linspace(t[0], t[-1] * 0.6 if t[-1] > 0.8 else t[-1], count))
    for kind in ("liftoff", "touchdown"):
        event = result.first_event(kind)
        if event is not None:
            times.append(event.time)
    times = sorted(set(round(x, 4) for x in times))
    fig, ax = plt.subplots(figsize=(max(8.0, 0.9 * len(times)), 3.6))
    ax.axhline(0.0, color="0.4", lw=1.5)
    for i, tk in enumerate(times):
        k = result.at(tk)
        x0 = result.q[k, 0]
        offset = i * spacing - x0
        draw_robot(ax, robot, result.q[k], offset=offset)
        ax.text(i * spacing, -0.06, f"{tk:.2f} s\n{result.phase[k]}", ha="center", va="top", fontsize=7)
    ax.set_aspect("equal")
    ax.set_ylim(-0.14, None)
    ax.set_xlabel("configurations, spaced for clarity (tip x removed)")
    ax.set_ylabel("z / m")
    ax.set_xticks([])
    ax.set_title("Configurations of the robot during the vertical jump")
    fig.tight_layout()
    return fig


def com_figure(result, plan=None):
    """COG position over time (cf. the paper's Fig. 10): height and forward position, phases shaded."""
    fig, (ax_z, ax_x) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.0))
    for ax in (ax_z, ax_x):
        _shade_phases(ax, result)
    ax_z.plot(result.t, result.com[:, 1], color="k", label="COG height (simulated)")
    if plan is not None:
        ax_z.plot(
            plan.t,
            plan.com[:, 1] + result.com[0, 1] - plan.com[0, 1],
            "--",
            color="tab:red",
            label="desired push-off",
        )
    for kind, style in (("liftoff", "tab:green"), ("touchdown", "tab:purple")):
        for event in result.events_of(kind):
            for ax in (ax_z, ax_x):
                ax.axvline(event.time, color=style, lw=0.8, ls=":")
    ax_z.set_ylabel("z_COG / m")
    ax_z.legend(loc="lower right", fontsize=8)
    ax_x.plot(result.t, 1000 * (result.com[:, 0] - result.q[:, 0]), color="tab:blue", label="x_COG − x_tip")
    ax_x.plot(result.t, 1000 * (result.com[:, 0] - result.com[0, 0]), color="tab:orange", label="x_COG drift")
    ax_x.set_ylabel("x / mm")
    ax_x.set_xlabel("t / s")
    ax_x.legend(loc="best", fontsize=8)
    ax_z.set_title("Position of the COG during the vertical jump (air phase shaded)")
    fig.tight_layout()
    return fig


def signals_figure(result, torque_limit: float | None = 20.0):
    """Joint angles, motor torques, ground reaction, ZMP and phase over time.

    ``torque_limit`` (N m) draws ± a constant limit on the torques (ideal actuators); None draws none (geared
    motors, whose speed-dependent limit ``motors.png`` shows).
    """
    fig, axes = plt.subplots(5, 1, sharex=True, figsize=(7.5, 9.5))
    for ax in axes:
        _shade_phases(ax, result)
    ax = axes[0]
    for j, name in enumerate(("q3 foot", "q4 ankle", "q5 knee", "q6 hip")):
        ax.plot(result.t, result.q[:, 2 + j], label=name)
    ax.set_ylabel("angle / rad")
    ax.legend(fontsize=7, ncol=4)
    ax = axes[1]
    for j, name in enumerate(ACTUATED_JOINTS):
        ax.plot(result.t, result.tau[:, j], label=name)
    for sign in (1, -1) if torque_limit is not None else ():
        ax.axhline(sign * torque_limit, color="k", lw=0.8, ls="--")
    ax.set_ylabel("torque / N m")
    ax.legend(fontsize=7, ncol=3)
    ax = axes[2]
    ax.plot(result.t, result.grf[:, 1], label="Fz")
    ax.plot(result.t, result.grf[:, 0], label="Fx")
    ax.set_ylabel("ground reaction / N")
    ax.legend(fontsize=7)
    ax = axes[3]
    ax.plot(result.t, 1000 * (result.zmp - result.q[:, 0]), label="ZMP − tip")
    ax.plot(result.t, 1000 * (result.com[:, 0] - result.q[:, 0]), label="COG − tip", alpha=0.7)
    ax.set_ylabel("x / mm")
    ax.legend(fontsize=7)
    ax = axes[4]
    ax.step(result.t, (result.phase == "air").astype(float), where="post", color="k")
    ax.set_yticks([0, 1], ["ground", "air"])
    ax.set_xlabel("t / s")
    fig.tight_layout()
    return fig


def save_jump_figures(robot: Jumpbot, result, out_dir: str | Path, plan=None) -> dict[str, Path]:
    """Write configurations.png, com.png, signals.png (and motors.png for geared motors) into ``out_dir``.

    Returns the paths written, by name.
    """
    from .motor_plots import motor_figure

    out = Path(out_dir)
    paths = {}
    figures = [
        ("configurations", configuration_figure(robot, result)),
        ("com", com_figure(result, plan)),
        (
            "signals",
            signals_figure(
                result, float(robot.torque_limit.max()) if robot.actuators.kind == "ideal" else None
            ),
        ),
        ("motors", motor_figure(robot, result)),
    ]
    for name, fig in figures:
        if fig is None:
            continue
        path = out / f"{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths[name] = path
    return paths
