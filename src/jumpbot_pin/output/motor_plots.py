"""``motors.png``: each joint's operating points on the torque–speed plane over its motor's envelope."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..dynamics.jumpbot import ACTUATED_JOINTS, Jumpbot, Phase
from .plots import PHASE_LABELS, PHASE_LINE_COLOURS

__all__ = ["motor_figure", "operating_groups"]

_PUSH_OFF_COLOUR = "#c0392b"


def operating_groups(result) -> list[tuple[str, str, np.ndarray]]:
    """The log's rows in groups (label, colour, (N,) bool mask): the push-off, then each later phase.

    The push-off is every row before the first row in the air; the rows after it go by phase (in
    :class:`~jumpbot_pin.dynamics.phase.Phase` order), so the flight and each landing phase get their colour.
    Groups without rows are left out.
    """
    phase = np.asarray(result.phase).astype(str)
    air = np.flatnonzero(phase == Phase.AIR)
    first_air = int(air[0]) if air.size else len(phase)
    later = np.arange(len(phase)) >= first_air
    groups = [("push-off", _PUSH_OFF_COLOUR, ~later)]
    for p in Phase:
        label = "flight (air)" if p is Phase.AIR else f"after lift-off: {PHASE_LABELS[p.value]}"
        groups.append((label, PHASE_LINE_COLOURS[p.value], later & (phase == p.value)))
    return [group for group in groups if np.any(group[2])]


def motor_figure(robot: Jumpbot, result):
    """Torque against speed per joint: the log's points (push-off, then by phase) over the envelope.

    The envelope τ_min(ω) … τ_max(ω) is shaded; the band of the motor's maximum continuous current (the
    torque it can give for ever without overheating, at the joint) is the darker strip around τ = 0.
    Returns None for ideal actuators (no speed dependence to show).
    """
    actuators = robot.actuators
    if actuators.kind == "ideal":
        return None
    omega = result.v[:, 3:]
    tau = result.tau
    groups = operating_groups(result)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    for j, ax in enumerate(axes):
        p = actuators.parameters[j]
        w_max = 1.1 * float(actuators.no_load_speed[j])
        speeds = np.linspace(-w_max, w_max, 401)
        bounds = np.array(
            [np.array(actuators.torque_limits(np.full(3, w)))[:, j] for w in speeds]
        ).T  # (2, n)
        ax.fill_between(speeds, bounds[0], bounds[1], color="#e3ecf7", label="envelope")
        ax.plot(speeds, bounds[0], color="#4a78b5", lw=1)
        ax.plot(speeds, bounds[1], color="#4a78b5", lw=1)
        continuous = (
            p.gear_ratio * p.gear_efficiency * p.motor.torque_constant * p.motor.max_continuous_current
        )
        ax.fill_between(speeds, -continuous, continuous, color="#b8cbe6", label="continuous current")
        for label, colour, rows in groups:
            ax.plot(omega[rows, j], tau[rows, j], ".", ms=2.5, color=colour, label=label)
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_title(f"{ACTUATED_JOINTS[j]}: RE 40 through gear {p.gear_ratio:g}, η {p.gear_efficiency:g}")
        ax.set_xlabel("joint speed ω / (rad/s)")
        reach = max(float(np.max(np.abs(omega[:, j]))) * 1.6, 15.0)
        ax.set_xlim(-min(reach, w_max), min(reach, w_max))
    axes[0].set_ylabel("joint torque τ / N m")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig
