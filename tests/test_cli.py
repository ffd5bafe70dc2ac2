"""The command line, run in-process through ``main(argv)``."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from jumpbot_pin.cli import main
from jumpbot_pin.simulation import SimulationResult

SUMMARY_KEYS = {
    "jump_height_m",
    "target_height_m",
    "liftoff_time_s",
    "touchdown_time_s",
    "flight_time_s",
    "takeoff_velocity_mps",
    "peak_torque_Nm",
    "torque_limit_hits",
    "max_grf_N",
    "max_friction_ratio",
    "com_drift_x_m",
    "landed",
    "fell",
    "events",
    "wall_time_s",
}


@pytest.fixture(scope="module")
def jump_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("jump")
    code = main(["jump", "--height", "0.08", "--t-final", "1.5", "--out", str(out), "--progress", "off"])
    assert code == 0
    return out


def test_jump_writes_every_output(jump_dir):
    for name in (
        "summary.json",
        "trajectory.npz",
        "trajectory.csv",
        "configurations.png",
        "com.png",
        "signals.png",
    ):
        path = jump_dir / name
        assert path.is_file() and path.stat().st_size > 0, name
    summary = json.loads((jump_dir / "summary.json").read_text())
    assert SUMMARY_KEYS <= summary.keys()
    assert summary["target_height_m"] == 0.08
    assert abs(summary["jump_height_m"] - 0.08) < 0.005
    assert summary["landed"] is True


def test_csv_and_npz_hold_the_same_log(jump_dir):
    result = SimulationResult.load(jump_dir / "trajectory.npz")
    csv_path = jump_dir / "trajectory.csv"
    rows = np.genfromtxt(csv_path, delimiter=",", names=True, dtype=None, encoding="utf-8", skip_header=1)
    assert len(rows) == len(result.t)
    np.testing.assert_array_equal(rows["t_s"], result.t)
    np.testing.assert_array_equal(rows["q5"], result.q[:, 4])
    np.testing.assert_array_equal(rows["grf_z_N"], result.grf[:, 1])
    summary = json.loads((jump_dir / "summary.json").read_text())
    assert summary["liftoff_time_s"] == result.first_event("liftoff").time
    first_line = csv_path.read_text(encoding="utf-8").splitlines()[0]
    assert first_line == f"# run_id: {summary['run_id']}" and len(summary["run_id"]) > 16


def test_human_summary_on_stdout(tmp_path, capsys):
    assert main(["jump", "--height", "0.05", "--t-final", "0.6", "--out", str(tmp_path), "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "jump height" in out and str(tmp_path) in out


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["jump", "--height", "-0.1"], "positive"),
        (["jump", "--height", "abc"], "number"),
        (["jump", "--frobnicate"], "unrecognized"),
        (["jump", "--t-final", "0"], "positive"),
        (["teleport"], "invalid choice"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert fragment in err[-1]


def test_infeasible_jump_says_why(tmp_path, capsys):
    assert main(["jump", "--height", "0.5", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "largest feasible" in err and "N m" in err
    assert not (tmp_path / "summary.json").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_folder_is_refused(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    assert main(["jump", "--out", str(locked / "x")]) == 1
    assert "cannot create" in capsys.readouterr().err


def test_output_path_that_is_a_file_is_refused(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["jump", "--out", str(blocker / "sub")]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "output folder" in err


def test_model_and_plan_commands(capsys):
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    for number in ("0.399", "0.963", "1.033", "2.031", "93.5", "20366"):
        assert number in out
    assert main(["plan", "--height", "0.1"]) == 0
    assert "feasible" in capsys.readouterr().out


def test_module_and_script_entry_points_run(tmp_path):
    for cmd in (
        [sys.executable, "-m", "jumpbot_pin", "plan", "--height", "0.05"],
        [sys.executable, "scripts/jump.py", "--height", "-1"],
    ):
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=120, cwd=os.path.dirname(os.path.dirname(__file__))
        )
        if "--height" in cmd and "-1" in cmd:
            assert proc.returncode == 2 and proc.stderr.strip()
        else:
            assert proc.returncode == 0, proc.stderr


def test_jump_writes_a_self_contained_html_animation(tmp_path):
    html = tmp_path / "anim" / "jump.html"
    code = main(
        [
            "jump",
            "--height",
            "0.05",
            "--t-final",
            "0.6",
            "--out",
            str(tmp_path / "out"),
            "--no-plots",
            "--html",
            str(html),
            "--progress",
            "off",
        ]
    )
    assert code == 0
    text = html.read_text(encoding="utf-8")
    assert "<html" in text.lower() and len(text) > 100_000
    assert not re.search(r"<script[^>]*\ssrc=", text, flags=re.I), "the page loads an external script"


def test_takeoff_velocity_chooses_the_same_jump_as_its_height(capsys):
    assert main(["plan", "--takeoff-velocity", "1.4"]) == 0
    by_velocity = capsys.readouterr().out
    assert main(["plan", "--height", str(1.4**2 / (2 * 9.81))]) == 0
    assert capsys.readouterr().out == by_velocity
    assert main(["plan", "--takeoff-velocity", "1.4", "--height", "0.1"]) == 2


def test_finish_tiptoe_keeps_the_toe_stance(tmp_path):
    from jumpbot_pin.cli import FINISH_CHOICES
    from jumpbot_pin.control.jump_controller import FINISHES

    assert FINISH_CHOICES == FINISHES
    out = tmp_path / "tiptoe"
    code = main(["jump", "--finish", "tiptoe", "--actuator", "ideal", "--t-final", "1.0", "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["finish"] == "tiptoe" and summary["final_phase"] == "ground"
    assert [e["kind"] for e in summary["events"]][:2] == ["liftoff", "touchdown"]
    assert not [e for e in summary["events"] if e["kind"] == "heel_strike"]
