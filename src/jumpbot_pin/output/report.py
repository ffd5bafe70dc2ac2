"""The summary ``jumpbot jump`` prints: the jump's figures (and its motors'), one line each."""

from __future__ import annotations

import math
from pathlib import Path

from ..jump.metrics import JumpMetrics
from ..jump.motor_metrics import MotorMetrics

__all__ = ["human_summary"]


def _fmt(value, unit: str, digits: int = 3) -> str:
    return "—" if value is None else f"{value:.{digits}f} {unit}"


def _torque_line(m: JumpMetrics, peak: str) -> str:
    if m.actuators == "ideal":
        limit = f"limit {m.torque_limit_Nm:.0f}"
    else:
        limit = f"RE 40 envelope, {m.torque_limit_Nm:.1f} at rest"
    return f"  peak torque      {peak} N m ({limit}; limited samples {m.torque_limit_hits})"


def _motor_lines(motors: MotorMetrics) -> list[str]:
    def joints(values: dict, fmt: str) -> str:
        return ", ".join(f"{k} {v:{fmt}}" for k, v in values.items())

    hold = "for ever" if motors.hold_time_s == math.inf else f"{motors.hold_time_s:.1f} s more"
    return [
        f"  motor current    peak {joints(motors.peak_current_A, '.1f')} A; envelope used "
        f"{joints(motors.peak_utilisation, '.0%')}",
        f"  windings         peak {joints(motors.peak_winding_temperature_C, '.0f')} °C; the final stance "
        f"takes {joints(motors.final_current_A, '.1f')} A and can be held {hold}",
        f"  supply           peak {motors.supply_peak_power_W:.0f} W, "
        f"{motors.supply_energy_J:.0f} J over the run",
    ]


def human_summary(m: JumpMetrics, out: Path, written: list[str], html: Path | None, run_id: str) -> str:
    """The printed summary of a jump's :class:`~jumpbot_pin.jump.JumpMetrics`."""
    peak = ", ".join(f"{k} {v:.1f}" for k, v in m.peak_torque_Nm.items())
    error = m.push_off_tracking_error_rad
    lines = [
        f"vertical jump, target {m.target_height_m:.3f} m, push-off {m.push_off_duration_s:.3f} s",
        f"  jump height      {_fmt(m.jump_height_m, 'm', 4)}  (apex COG − lift-off COG)",
        f"  lift-off         {_fmt(m.liftoff_time_s, 's')}   take-off velocity "
        f"{_fmt(m.takeoff_velocity_mps, 'm/s')}",
        f"  touchdown        {_fmt(m.touchdown_time_s, 's')}   flight time {_fmt(m.flight_time_s, 's')}",
        _torque_line(m, peak),
        f"  push-off error   rms {_fmt(error.rms, 'rad', 5)}, max {_fmt(error.max, 'rad', 5)}",
        f"  ground reaction  max {m.max_grf_N:.1f} N, friction ratio max {m.max_friction_ratio:.3f} "
        f"(mu {m.friction_coefficient})",
        f"  COG drift in x   {1000 * m.com_drift_x_m:.1f} mm",
        f"  landed {'yes' if m.landed else 'no'}, fell {'yes' if m.fell else 'no'}; "
        f"simulated {m.end_time_s:.2f} s in {m.wall_time_s:.2f} s wall",
        f"outputs in {out}/ (run {run_id}): " + ", ".join(written),
    ]
    if m.motors is not None:
        lines[-1:-1] = _motor_lines(m.motors)
    if html is not None:
        lines.append(f"3D animation: {html} (open it in a browser)")
    return "\n".join(lines)
