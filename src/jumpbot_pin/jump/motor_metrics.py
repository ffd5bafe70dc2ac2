"""The motors' side of a simulated jump: current, heat, how close to the envelope, the supply's power.

From the log's joint torques τ and speeds ω (held from each row to the next, as the controller holds them)
through :meth:`~jumpbot_pin.motors.GearedMotors.signals`; the winding temperature by the two-node
:class:`~jumpbot_pin.motors.ThermalModel` from the ambient temperature at t = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics.jumpbot import ACTUATED_JOINTS, Jumpbot
from ..motors import ThermalModel
from ..simulation.result import SimulationResult

__all__ = ["MotorMetrics", "held_mean", "motor_metrics"]


@dataclass(frozen=True)
class MotorMetrics:
    """Per joint ({"ankle", "knee", "hip"} → value) and supply figures of a run with geared motors.

    Attributes:
        peak_current_A: largest |i|. push_off_i2t_A2s: ∫ i² dt from the start to lift-off (the whole run
            when there is none). peak_winding_temperature_C: from the ambient temperature at the start.
        peak_utilisation: largest |τ| as a fraction of the envelope at the speed of the moment (1: on it).
        supply_peak_power_W: largest Σ_j U_t i (the three motors together). supply_energy_J: ∫ Σ_j U_t i dt
            (net: braking feeds energy back).
        final_current_A: |i| at the end of the run (the current the final stance takes to hold).
        hold_time_s: how long that stance can still be held, from the run's end, before the first winding
            reaches its maximum temperature (inf: for ever).
        hold_current_A: mean |i| over the run's final window (``hold_window``, the window in which
            :func:`~jumpbot_pin.jump.metrics.summarize` judges the final stance; time average, held values).
    """

    peak_current_A: dict[str, float]
    push_off_i2t_A2s: dict[str, float]
    peak_winding_temperature_C: dict[str, float]
    peak_utilisation: dict[str, float]
    supply_peak_power_W: float
    supply_energy_J: float
    final_current_A: dict[str, float]
    hold_time_s: float
    hold_current_A: dict[str, float]


def _per_joint(values) -> dict[str, float]:
    return dict(zip(ACTUATED_JOINTS, map(float, values), strict=True))


def held_mean(t, values, start: float) -> np.ndarray:
    """Time average over [start, t[-1]] of ``values`` (N, m) held from each row to the next; (m,).

    Row k counts for the part of [t_k, t_k+1] after ``start`` (s); a run shorter than the window counts
    whole. When that span has no length (one row, or ``start`` at the end) it is the last row's values.
    """
    t = np.asarray(t, dtype=float)
    values = np.asarray(values, dtype=float)
    begin = np.maximum(t, start)
    end = np.maximum(np.append(t[1:], t[-1]), start)
    weight = end - begin
    total = float(np.sum(weight))
    if total <= 0.0:
        return values[-1].copy()
    return np.sum(weight[:, None] * values, axis=0) / total


def motor_metrics(
    robot: Jumpbot, result: SimulationResult, liftoff_time: float | None, *, hold_window: float
) -> MotorMetrics | None:
    """The :class:`MotorMetrics` of a run, or None for ideal actuators (no electrical model).

    ``hold_window`` (s): the final span over which ``hold_current_A`` is averaged.
    """
    signals = robot.actuators.signals(result.tau, result.v[:, 3:])
    if signals is None:
        return None
    t = result.t
    dt = np.diff(t, append=t[-1])  # each row's values held until the next row
    push = t < (liftoff_time if liftoff_time is not None else np.inf)
    temperatures, hold = [], np.inf
    for j, parameters in enumerate(robot.actuators.parameters):
        thermal = ThermalModel(parameters.motor)
        rise = thermal.rise(t, signals.copper_loss[:, j])
        temperatures.append(parameters.ambient_temperature + float(np.max(rise[:, 0])))
        headroom = parameters.motor.max_winding_temperature - parameters.ambient_temperature
        hold = min(hold, thermal.time_to_reach(headroom, float(signals.copper_loss[-1, j]), rise[-1]))
    supply = np.sum(signals.power, axis=1)
    return MotorMetrics(
        peak_current_A=_per_joint(np.max(np.abs(signals.current), axis=0)),
        push_off_i2t_A2s=_per_joint(np.sum(signals.current[push] ** 2 * dt[push, None], axis=0)),
        peak_winding_temperature_C=_per_joint(temperatures),
        peak_utilisation=_per_joint(np.max(np.abs(signals.utilisation), axis=0)),
        supply_peak_power_W=float(np.max(supply)),
        supply_energy_J=float(np.sum(supply * dt)),
        final_current_A=_per_joint(np.abs(signals.current[-1])),
        hold_time_s=float(hold),
        hold_current_A=_per_joint(held_mean(t, np.abs(signals.current), float(t[-1]) - hold_window)),
    )
