"""Figures of a jump: configurations (paper Fig. 9), COG (Fig. 10), signals (matplotlib, any backend).

Each function takes plain results and returns a ``matplotlib.figure.Figure``; :func:`save_jump_figures`
writes the PNG files the command line produces. Every phase of the log
(:class:`~jumpbot_pin.dynamics.phase.Phase`) is shaded in its colour (:data:`PHASE_COLOURS`) with a legend
of the phases present. Given the robot, the
figures draw the support polygon (the floor between heel and tip while the foot is flat, see
:func:`~jumpbot_pin.jump.metrics.support_polygons`) and mark the heel's contact.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..description import JUMPBOT_LINKS
from ..dynamics.foot_contact import FloorContacts
from ..dynamics.jumpbot import ACTUATED_JOINTS, Jumpbot
from ..dynamics.phase import Phase
from ..jump.metrics import support_polygons

__all__ = [
    "LINK_COLOURS",
    "PHASE_COLOURS",
    "PHASE_LABELS",
    "PHASE_LINE_COLOURS",
    "SUPPORT_COLOUR",
    "HEEL_COLOUR",
    "configuration_figure",
    "com_figure",
    "signals_figure",
    "save_jump_figures",
    "heel_positions",
]

#: Link colours, as in the URDF's visual materials.
LINK_COLOURS = {
    "foot": (0.25, 0.25, 0.28),
    "shank": (0.16, 0.42, 0.80),
    "thigh": (0.93, 0.55, 0.12),
    "trunk": (0.78, 0.16, 0.18),
}
#: Background shading of each phase (light), by phase value.
PHASE_COLOURS = {
    "ground": "#ececec",
    "air": "#dbe9f7",
    "flat": "#dcf0d8",
    "heel": "#fbe6c8",
    "tip_slide": "#f6d3d3",
    "heel_slide": "#ecd6ef",
    "flat_slide": "#fbf3b8",
}
#: Point colour of each phase (dark; no blue, the colour of the motor envelope), by phase value.
PHASE_LINE_COLOURS = {
    "ground": "#27ae60",
    "air": "#7f8c8d",
    "flat": "#8e44ad",
    "heel": "#d35400",
    "tip_slide": "#e84393",
    "heel_slide": "#b7950b",
    "flat_slide": "#16a085",
}
#: Legend text of each phase.
PHASE_LABELS = {
    "ground": "ground (tip)",
    "air": "air",
    "flat": "flat (tip + heel)",
    "heel": "heel",
    "tip_slide": "tip sliding",
    "heel_slide": "heel sliding",
    "flat_slide": "flat, sliding",
}
#: The support polygon on the floor, and the heel's contact marker.
SUPPORT_COLOUR = "#2e8b3a"
HEEL_COLOUR = "#c77b12"
#: N: the heel carries load above this normal force.
HEEL_LOAD = 1e-6


def heel_positions(robot: Jumpbot, q) -> np.ndarray:
    """World (x, z) of the heel at every row of air coordinates ``q`` (N, 6), (N, 2), m."""
    floor = FloorContacts(robot.air.model, 0.0)
    return np.array([floor.heel(qk) for qk in np.asarray(q, dtype=float)]).reshape(-1, 2)


def _phases_present(result) -> list[str]:
    present = set(np.asarray(result.phase).astype(str).tolist())
    return [p.value for p in Phase if p.value in present]


def _phase_handles(result) -> list[Patch]:
    return [
        Patch(facecolor=PHASE_COLOURS[p], edgecolor="0.55", lw=0.5, label=PHASE_LABELS[p])
        for p in _phases_present(result)
    ]


def _phase_legend(fig, result, *, height: float = 0.3) -> None:
    """Lay the figure out and put a legend of the phases present (shading colours) below the axes.

    ``height``: the strip kept for the legend at the bottom, inches.
    """
    handles = _phase_handles(result)
    fig.tight_layout(rect=(0.0, height / fig.get_figheight(), 1.0, 1.0))
    fig.legend(handles=handles, loc="lower center", ncol=max(len(handles), 1), fontsize=7, frameon=False)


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
    """Shade every phase interval of ``result`` in its colour (behind everything)."""
    for phase, t0, t1 in result.phase_intervals():
        ax.axvspan(t0, t1, color=PHASE_COLOURS.get(phase, "#ffffff"), lw=0, zorder=0)


def _heel_loaded(result) -> np.ndarray:
    """(N,) bool: the heel carries load (its normal force above HEEL_LOAD)."""
    return np.asarray(result.heel_force, dtype=float)[:, 1] > HEEL_LOAD


def _draw_contacts(ax, result, k: int, heel: np.ndarray, offset: float) -> set[str]:
    """The support polygon, the heel's contact and the ZMP of row ``k`` on the floor; the names drawn."""
    drawn = set()
    lo, hi = support_polygons(result.phase[k : k + 1], result.q[k : k + 1, 0], heel[k : k + 1, 0])[0]
    if np.isfinite(lo) and hi > lo:
        ax.plot([lo + offset, hi + offset], [0.0, 0.0], color=SUPPORT_COLOUR, lw=5, solid_capstyle="butt")
        drawn.add("support")
    if _heel_loaded(result)[k]:
        ax.plot(heel[k, 0] + offset, heel[k, 1], "^", color=HEEL_COLOUR, mec="k", mew=0.5, ms=7, zorder=5)
        drawn.add("heel")
    if np.isfinite(result.zmp[k]):
        ax.plot(result.zmp[k] + offset, 0.0, "x", color="k", ms=5, mew=1.2, zorder=6)
        drawn.add("zmp")
    return drawn


_CONTACT_LEGEND = {
    "support": Line2D([], [], color=SUPPORT_COLOUR, lw=5, label="support polygon (foot flat)"),
    "heel": Line2D([], [], ls="", marker="^", color=HEEL_COLOUR, mec="k", mew=0.5, label="heel carries load"),
    "zmp": Line2D([], [], ls="", marker="x", color="k", mew=1.2, label="ZMP"),
}


def _snapshot_times(result, count: int) -> list[float]:
    t = result.t
    times = list(np.linspace(t[0], t[-1] * 0.6 if t[-1] > 0.8 else t[-1], count))
    for kind in ("liftoff", "touchdown", "heel_strike"):
        event = result.first_event(kind)
        if event is not None:
            times.append(event.time)
    return sorted(set(round(x, 4) for x in times))


def configuration_figure(robot: Jumpbot, result, *, count: int = 12, spacing: float = 0.32):
    """Stick figures through the jump, side by side (cf. the paper's Fig. 9), each labelled with its phase.

    Times are chosen evenly up to the end of the landing, with lift-off, touchdown and the first heel strike
    included. Under each figure: the support polygon while the foot is flat (a bar on the floor from heel to
    tip), the heel marked while it carries load, and the ZMP.
    """
    times = _snapshot_times(result, count)
    heel = heel_positions(robot, result.q)
    fig, ax = plt.subplots(figsize=(max(8.0, 0.9 * len(times)), 3.9))
    ax.axhline(0.0, color="0.4", lw=1.5)
    drawn = set()
    for i, tk in enumerate(times):
        k = result.at(tk)
        offset = i * spacing - result.q[k, 0]
        phase = str(result.phase[k])
        ax.axvspan(
            i * spacing - 0.45 * spacing,
            i * spacing + 0.45 * spacing,
            ymax=0.12,
            color=PHASE_COLOURS.get(phase, "#ffffff"),
            lw=0,
            zorder=0,
        )
        draw_robot(ax, robot, result.q[k], offset=offset)
        drawn |= _draw_contacts(ax, result, k, heel, offset)
        ax.text(i * spacing, -0.06, f"{tk:.2f} s\n{phase}", ha="center", va="top", fontsize=7)
    ax.set_aspect("equal")
    ax.set_ylim(-0.14, None)
    ax.set_xlabel("configurations, spaced for clarity (tip x removed)")
    ax.set_ylabel("z / m")
    ax.set_xticks([])
    ax.set_title("Configurations of the robot during the vertical jump")
    handles = _phase_handles(result) + [h for name, h in _CONTACT_LEGEND.items() if name in drawn]
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=len(handles),
        fontsize=7,
        frameon=False,
    )
    fig.tight_layout()
    return fig


def _support_band(ax, result, heel: np.ndarray) -> bool:
    """Shade the support polygon relative to the tip, mm, over time; whether there was any (foot flat)."""
    polygons = support_polygons(result.phase, result.q[:, 0], heel[:, 0])
    relative = 1000 * (polygons - result.q[:, [0]])
    wide = np.isfinite(relative[:, 0]) & (polygons[:, 1] > polygons[:, 0])
    if not np.any(wide):
        return False
    lo, hi = np.where(wide, relative[:, 0], np.nan), np.where(wide, relative[:, 1], np.nan)
    ax.fill_between(result.t, lo, hi, color=SUPPORT_COLOUR, alpha=0.25, lw=0, label="support polygon − tip")
    return True


def _event_lines(axes, result) -> list[Line2D]:
    """Vertical lines at lift-offs, touchdowns and heel strikes; their legend handles (kinds present)."""
    handles = []
    for kind, colour in (("liftoff", "tab:green"), ("touchdown", "tab:purple"), ("heel_strike", HEEL_COLOUR)):
        events = result.events_of(kind)
        for event in events:
            for ax in axes:
                ax.axvline(event.time, color=colour, lw=0.8, ls=":")
        if events:
            handles.append(Line2D([], [], color=colour, lw=0.8, ls=":", label=kind.replace("_", " ")))
    return handles


def com_figure(result, plan=None, *, robot: Jumpbot | None = None):
    """COG position over time (cf. the paper's Fig. 10): height and forward position, every phase shaded.

    Lift-offs, touchdowns and heel strikes are marked; with ``robot`` the lower plot also shades the support
    polygon (relative to the tip, mm) while the foot is flat.
    """
    fig, (ax_z, ax_x) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.4))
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
    events = _event_lines((ax_z, ax_x), result)
    ax_z.set_ylabel("z_COG / m")
    handles, _ = ax_z.get_legend_handles_labels()
    ax_z.legend(handles=handles + events, loc="lower right", fontsize=8)
    if robot is not None:
        _support_band(ax_x, result, heel_positions(robot, result.q))
    ax_x.plot(result.t, 1000 * (result.com[:, 0] - result.q[:, 0]), color="tab:blue", label="x_COG − x_tip")
    ax_x.plot(result.t, 1000 * (result.com[:, 0] - result.com[0, 0]), color="tab:orange", label="x_COG drift")
    ax_x.set_ylabel("x / mm")
    ax_x.set_xlabel("t / s")
    ax_x.legend(loc="best", fontsize=8)
    ax_z.set_title("Position of the COG during the vertical jump (phases shaded)")
    _phase_legend(fig, result)
    return fig


def _force_axis(ax, result) -> None:
    """The floor's force on the tip (grf − heel_force) and on the heel, N."""
    heel = np.asarray(result.heel_force, dtype=float)
    tip = np.asarray(result.grf, dtype=float) - heel
    ax.plot(result.t, tip[:, 1], color="tab:blue", label="tip Fz")
    ax.plot(result.t, tip[:, 0], color="tab:blue", ls="--", lw=0.9, label="tip Fx")
    ax.plot(result.t, heel[:, 1], color=HEEL_COLOUR, label="heel Fz")
    ax.plot(result.t, heel[:, 0], color=HEEL_COLOUR, ls="--", lw=0.9, label="heel Fx")
    ax.set_ylabel("floor force / N")
    ax.legend(fontsize=7, ncol=4)


def _phase_axis(ax, result) -> None:
    """The phase over time as a step over the phases present (in :class:`Phase` order)."""
    present = _phases_present(result)
    level = {p: i for i, p in enumerate(present)}
    ax.step(result.t, [level[str(p)] for p in result.phase], where="post", color="k", lw=1)
    ax.set_yticks(range(len(present)), present, fontsize=7)
    ax.set_ylim(-0.5, len(present) - 0.5)
    ax.set_ylabel("phase")


def signals_figure(result, torque_limit: float | None = 20.0, *, robot: Jumpbot | None = None):
    """Joint angles, motor torques, the floor's force on the tip and on the heel, ZMP and phase over time.

    ``torque_limit`` (N m) draws ± a constant limit on the torques (ideal actuators); None draws none (geared
    motors, whose speed-dependent limit ``motors.png`` shows). With ``robot`` the ZMP plot shades the support
    polygon (relative to the tip) while the foot is flat.
    """
    fig, axes = plt.subplots(5, 1, sharex=True, figsize=(7.5, 10.0))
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
    _force_axis(axes[2], result)
    ax = axes[3]
    if robot is not None:
        _support_band(ax, result, heel_positions(robot, result.q))
    ax.plot(result.t, 1000 * (result.zmp - result.q[:, 0]), label="ZMP − tip")
    ax.plot(result.t, 1000 * (result.com[:, 0] - result.q[:, 0]), label="COG − tip", alpha=0.7)
    ax.set_ylabel("x / mm")
    ax.legend(fontsize=7)
    _phase_axis(axes[4], result)
    axes[4].set_xlabel("t / s")
    _phase_legend(fig, result)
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
        ("com", com_figure(result, plan, robot=robot)),
        (
            "signals",
            signals_figure(
                result,
                float(robot.torque_limit.max()) if robot.actuators.kind == "ideal" else None,
                robot=robot,
            ),
        ),
        ("motors", motor_figure(robot, result)),
    ]
    for name, fig in figures:
        if fig is None:
            continue
        path = out / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        paths[name] = path
    return paths
