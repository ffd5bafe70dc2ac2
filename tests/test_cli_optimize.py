"""``jumpbot optimize``, run in-process through ``main(argv)``: its help, its argument checks, a saved plan
tracked (the plan solved once by tests/test_optimization.py's ``solved_plan``: no solve here of its own).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from jumpbot_pin.cli import main

pytest.importorskip("casadi")
from test_optimization import solved_plan  # noqa: E402

from jumpbot_pin.optimization import OptimalPlan  # noqa: E402
from jumpbot_pin.simulation import SimulationResult  # noqa: E402

OUTPUTS = ("summary.json", "plan.npz", "plan.csv", "trajectory.npz", "trajectory.csv", "comparison.png")


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    """The ideal robot's plan of tests/test_optimization.py, saved."""
    return solved_plan("ideal").save(tmp_path_factory.mktemp("plan") / "plan.npz")


@pytest.fixture(scope="module")
def tracked_dir(plan_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("optimize") / "run"
    argv = ["optimize", "--plan", str(plan_file), "--actuator", "ideal", "--out", str(out), "--no-compare"]
    return main(argv), out


def test_help_lists_the_jump_options(capsys):
    assert main(["optimize", "--help"]) == 0
    out = capsys.readouterr().out
    for option in ("--objective", "--height", "--distance", "--nodes", "--plan", "--out", "--no-compare"):
        assert option in out, option
    assert "height" in out and "distance" in out


@pytest.mark.parametrize(
    "argv, option",
    [
        (["--objective", "distance", "--height", "0.3"], "--height"),
        (["--objective", "height", "--distance", "0.3"], "--distance"),
        (["--height", "-0.3"], "--height"),
        (["--objective", "sideways"], "--objective"),
    ],
)
def test_bad_arguments_give_one_line_naming_the_option_and_exit_2(argv, option, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["optimize", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0], err
    assert not out.exists()


@pytest.mark.slow
def test_a_saved_plan_is_tracked_and_every_output_written(tracked_dir, plan_file):
    code, out = tracked_dir
    assert code == 0
    for name in OUTPUTS:
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["landed"] is True and summary["actuators"] == "ideal" and summary["objective"] == "height"
    plan = OptimalPlan.load(plan_file)
    assert summary["plan"]["apex_m"] == plan.apex
    assert summary["plan"]["solve"] == plan.report.to_json()
    # the written plan is the one given; the log's summary figures are the log's
    written = OptimalPlan.load(out / "plan.npz")
    np.testing.assert_array_equal(written.q, plan.q)
    np.testing.assert_array_equal(written.tau, plan.tau)
    result = SimulationResult.load(out / "trajectory.npz")
    assert summary["simulated"]["liftoff_time_s"] == result.first_event("liftoff").time
    assert abs(summary["gap"]["apex_m"]) <= 0.1 * plan.apex
    lines = (out / "plan.csv").read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("t,phase,") and len(lines) == 1 + len(plan.t)


@pytest.mark.slow
def test_a_plan_for_the_other_actuators_is_refused_in_one_line(plan_file, tmp_path, capsys):
    out = tmp_path / "out"
    for argv in (["--actuator", "re40"], []):  # (re40 is the command line's default)
        code = main(["optimize", "--plan", str(plan_file), *argv, "--out", str(out)])
        assert code != 0
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--plan" in err[0] and "ideal" in err[0], err
        assert not (out / "summary.json").exists()


def test_a_file_that_is_not_a_plan_is_refused_in_one_line(tmp_path, capsys):
    bogus = tmp_path / "plan.npz"
    bogus.write_text("not a plan", encoding="utf-8")
    out = tmp_path / "out"
    assert main(["optimize", "--plan", str(bogus), "--actuator", "ideal", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a saved plan" in err[0], err
    assert not (out / "summary.json").exists()
