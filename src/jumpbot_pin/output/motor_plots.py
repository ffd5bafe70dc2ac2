"""``motors.png``: each joint's operating points on the torque–speed plane over its motor's envelope."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..dynamics.jumpbot import ACTUATED_JOINTS, Jumpbot, Phase

__all__ = ["motor_figure"]


def motor_figure(robot: Jumpbot, result):
    """Torque against speed per joint: the log's points (push-off, flight, landing) over the envelope.

    The envelope τ_min(ω) … τ_max(ω) is shaded; the band of the motor's maximum continuous current (the
    torque it can give for ever without overheating, at the joint) is the darker strip around τ = 0.
    Returns None for ideal actuators (no speed dependence to show).
    """
    actuators = robot.actuators
    if actuators.kind == "ideal":
        return None
    omega = result.v[:, 3:]
    tau = result.tau
    air = result.phase == Phase.AIR
    liftoff = np.flatnonzero(air)
    first_air = int(liftoff[0]) if liftoff.size else len(result.t)
    stage = np.where(np.arange(len(result.t)) < first_air, 0, np.where(air, 1, 2))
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
        for k, (label, colour) in enumerate(
            (("push-off", "#c0392b"), ("flight", "#7f8c8d"), ("landing", "#27ae60"))
        ):
            rows = stage == k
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
