"""The summary ``jumpbot jump`` prints: the jump's figures (and its motors'), one line each."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

from ..jump.metrics import REST_WINDOW, JumpMetrics
from ..jump.motor_metrics import MotorMetrics

#: Phases listed in full up to this many; longer lists show their first and last few.
MAX_PHASES_SHOWN = 12
_INDENT = " " * 19

__all__ = ["human_summary"]


def _fmt(value, unit: str, digits: int = 3) -> str:
    return "—" if value is None else f"{value:.{digits}f} {unit}"


def _torque_line(m: JumpMetrics, peak: str) -> str:
    if m.actuators == "ideal":
        limit = f"limit {m.torque_limit_Nm:.0f}"
    else:
        limit = f"RE 40 envelope, {m.torque_limit_Nm:.1f} at rest"
    return f"  peak torque      {peak} N m ({limit}; limited samples {m.torque_limit_hits})"


def _joints(values: dict, fmt: str) -> str:
    return ", ".join(f"{k} {v:{fmt}}" for k, v in values.items())


def _phase_lines(m: JumpMetrics) -> list[str]:
    """The phases in order (wrapped), then the finish, the support and the heel."""
    entries = [f"{p['phase']} {p['start_s']:.3f}–{p['end_s']:.3f} s" for p in m.phases]
    if len(entries) > MAX_PHASES_SHOWN:
        head, tail = entries[: MAX_PHASES_SHOWN // 2], entries[-(MAX_PHASES_SHOWN // 2 - 1) :]
        entries = [*head, f"… {len(m.phases) - len(head) - len(tail)} more …", *tail]
    phases = textwrap.wrap(
        " → ".join(entries) or "—",
        width=110,
        initial_indent="  phases           ",
        subsequent_indent=_INDENT,
        break_on_hyphens=False,
    )
    polygon = m.support_polygon_m
    if polygon is None:
        support = "—"
    elif polygon[0] == polygon[1]:
        support = f"the point x {1000 * polygon[0]:.1f} mm"
    else:
        support = f"x {1000 * polygon[0]:.1f} … {1000 * polygon[1]:.1f} mm"
    margin = "—" if m.zmp_margin_m is None else f"{1000 * m.zmp_margin_m:.1f} mm"
    return [
        *phases,
        f"  finish           {m.finish} (final phase {m.final_phase}); support polygon {support}, "
        f"ZMP margin {margin}",
        f"  heel             strike {_fmt(m.heel_strike_time_s, 's')}, max force {m.max_heel_force_N:.1f} N",
        f"  hold torque      {_joints(m.hold_torque_Nm, '.2f')} N m (mean |τ| over the last "
        f"{REST_WINDOW:g} s)",
    ]


def _landed_line(m: JumpMetrics) -> str:
    failed = [name for name, ok in m.landing_checks.items() if not ok]
    landed = "yes" if m.landed else f"no ({', '.join(failed).replace('_', ' ')} failed)"
    return (
        f"  landed {landed}, fell {'yes' if m.fell else 'no'}; "
        f"simulated {m.end_time_s:.2f} s in {m.wall_time_s:.2f} s wall"
    )


def _motor_lines(motors: MotorMetrics) -> list[str]:
    joints = _joints
    hold = "for ever" if motors.hold_time_s == math.inf else f"{motors.hold_time_s:.1f} s more"
    return [
        f"  motor current    peak {joints(motors.peak_current_A, '.1f')} A; envelope used "
        f"{joints(motors.peak_utilisation, '.0%')}",
        f"  hold current     {joints(motors.hold_current_A, '.2f')} A (mean |i| over the last "
        f"{REST_WINDOW:g} s; at the end "
        + ", ".join(f"{v:.2f}" for v in motors.final_current_A.values())
        + ")",
        f"  windings         peak {joints(motors.peak_winding_temperature_C, '.0f')} °C; the final stance "
        f"can be held {hold}",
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
        *_phase_lines(m),
        _landed_line(m),
        f"outputs in {out}/ (run {run_id}): " + ", ".join(written),
    ]
    if m.motors is not None:
        lines[-1:-1] = _motor_lines(m.motors)
    if html is not None:
        lines.append(f"3D animation: {html} (open it in a browser)")
    return "\n".join(lines)
