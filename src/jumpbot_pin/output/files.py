"""The files of a jump run: the simulation log as CSV, and ``summary.json``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ..dynamics.jumpbot import ACTUATED_JOINTS
from ..jump.metrics import JumpMetrics
from ..motors import MotorSignals
from ..simulation.result import SimulationResult

__all__ = ["CSV_HEADER", "MOTOR_COLUMNS", "write_csv", "write_summary"]

#: Columns of ``trajectory.csv``: time, phase, q1..q6, v1..v6, torques, the floor's total force on the foot,
#: COG, its velocity, ZMP, then the part of the floor's force on the heel (the tip's: grf − heel), N.
CSV_HEADER = (
    ["t_s", "phase"]
    + [f"q{i}" for i in range(1, 7)]
    + [f"v{i}" for i in range(1, 7)]
    + [
        "tau_ankle_Nm",
        "tau_knee_Nm",
        "tau_hip_Nm",
        "grf_x_N",
        "grf_z_N",
        "com_x_m",
        "com_z_m",
        "com_vx_mps",
        "com_vz_mps",
        "zmp_x_m",
        "heel_force_x_N",
        "heel_force_z_N",
    ]
)


#: Motor columns added for geared motors, per joint: current, terminal voltage, power, copper loss.
MOTOR_COLUMNS = tuple(
    f"{quantity}_{joint}_{unit}"
    for quantity, unit in (("current", "A"), ("voltage", "V"), ("power", "W"), ("copper_loss", "W"))
    for joint in ACTUATED_JOINTS
)


def write_csv(
    result: SimulationResult, path: Path, *, run_id: str | None = None, motors: MotorSignals | None = None
) -> None:
    """One row per log row, floats written with ``repr`` (exact round trip).

    With a ``run_id`` the file starts with one comment line ``# run_id: ...`` (read with ``comment="#"``
    or ``skip_header=1``); with ``motors`` (:class:`~jumpbot_pin.motors.MotorSignals` of the rows) the
    columns of :data:`MOTOR_COLUMNS` follow the others.
    """
    with open(path, "w", newline="", encoding="utf-8") as fh:
        if run_id is not None:
            fh.write(f"# run_id: {run_id}\n")
        writer = csv.writer(fh)
        columns = [
            result.q,
            result.v,
            result.tau,
            result.grf,
            result.com,
            result.com_velocity,
            result.zmp,
            result.heel_force,
        ]
        header = list(CSV_HEADER)
        if motors is not None:
            columns += [motors.current, motors.voltage, motors.power, motors.copper_loss]
            header += MOTOR_COLUMNS
        writer.writerow(header)
        numbers = np.column_stack(columns)
        for tk, phase, row in zip(result.t, result.phase, numbers, strict=True):
            writer.writerow([repr(float(tk)), str(phase)] + [repr(float(x)) for x in row])


def write_summary(metrics: JumpMetrics, path: Path, *, run_id: str | None, total_wall_time: float) -> None:
    """``summary.json``: :meth:`JumpMetrics.to_json` plus the run id and total wall time (s), indented."""
    summary = metrics.to_json()
    summary["total_wall_time_s"] = total_wall_time
    summary["run_id"] = run_id
    path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
