"""``jumpbot robustness``, ``jumpbot sweep`` and ``jumpbot jump --replay`` from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from jumpbot_pin.cli import main
from jumpbot_pin.planning import JumpTarget
from jumpbot_pin.planning.feasibility import largest_feasible_height
from jumpbot_pin.robustness.design import Design, design_robot

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "robustness"
    code = main(["robustness", "--samples", "3", "--workers", "0", "--out", str(out), "--quiet"])
    assert code == 0
    return out, json.loads((out / "summary.json").read_text())


def test_a_study_compares_both_controllers_on_the_same_robots(study):
    out, summary = study
    for name in ("paper", "robust"):
        s = summary[name]["summary"]
        assert s["trials"] == 3 and 0 <= s["successes"] <= 3
        assert s["success_rate_95"][0] <= s["success_rate"] <= s["success_rate_95"][1]
        assert len(list((out / name).glob("part-*.parquet"))) >= 1
    seeds = [sorted(c["seed"] for c in summary[n]["worst_cases"]) for n in ("paper", "robust")]
    assert seeds[0] == seeds[1]  # the same perturbed robots for both
    assert (out / "histograms.png").stat().st_size > 10_000
    assert (out / "success_vs_parameter.png").stat().st_size > 10_000


def test_a_worst_case_replays_to_the_same_jump(study, tmp_path):
    _, summary = study
    case = summary["robust"]["worst_cases"][0]
    args = case["replay"].split()[1:]
    assert args[:3] == ["jump", "--replay", str(case["seed"])]
    assert main([*args, "--out", str(tmp_path / "replay"), "--no-plots", "--quiet"]) == 0
    replayed = json.loads((tmp_path / "replay" / "summary.json").read_text())
    assert replayed["jump_height_m"] == case["jump_height_m"]
    assert replayed["landed"] == case["success"]


def test_a_two_axis_sweep_writes_its_heat_maps(tmp_path):
    out = tmp_path / "sweep"
    code = main(["sweep", "gear_ratio=8:10:2", "trunk_mass=1.8:2.031:2", "--workers", "0", "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    cells = {(c["gear_ratio"], c["trunk_mass"]): c for c in summary["cells"]}
    assert len(cells) == 4
    # the shipped design's cell is the shipped robot's largest feasible jump
    shipped = largest_feasible_height(design_robot(Design()), JumpTarget(height=0.40))
    assert cells[(8.0, 2.031)]["largest_height_m"] == pytest.approx(shipped, abs=1e-12)
    assert cells[(8.0, 2.031)]["nominal_success"] is True
    # more gear torque lifts more: a higher ratio jumps higher here (the speed is not yet the limit)
    assert cells[(10.0, 2.031)]["largest_height_m"] > cells[(8.0, 2.031)]["largest_height_m"]
    assert np.isfinite([c["largest_height_m"] for c in cells.values()]).all()
    assert (out / "sweep.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["sweep", "foo=1:2:3"], "unknown design parameter"),
        (["sweep", "gear_ratio=1:2"], "LOW:HIGH:N"),
        (["robustness", "--samples", "0"], "at least 1"),
        (["robustness", "--perturbation", "missing.toml"], "cannot read"),
        (["jump", "--perturbation", "p.toml"], "--replay"),
        (["jump", "--replay", "5", "--finish", "tiptoe"], "flat"),
        (["jump", "--replay", "-5"], "seed >= 0"),
        (["robustness", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "not allowed with"),
    ],
)
def test_bad_options_give_one_line_and_exit_2(argv, needle, tmp_path, capsys):
    code = main([*argv, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and needle in err
    assert not (tmp_path / "out").exists()


def test_a_folder_with_a_study_needs_resume(study, capsys):
    out, _ = study
    assert main(["robustness", "--samples", "3", "--workers", "0", "--out", str(out)]) == 2
    assert "--resume" in capsys.readouterr().err


def test_no_scheduler_there_is_one_line_and_exit_1(tmp_path, capsys):
    code = main(
        ["robustness", "--samples", "1", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "o")]
    )
    err = capsys.readouterr().err.strip()
    assert code == 1 and len(err.splitlines()) == 1 and "no Dask cluster" in err


def test_the_help_names_the_commands(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "robustness" in text and "sweep" in text


def test_a_sweep_cell_success_rate_is_its_trials_on_common_seeds():
    from dataclasses import replace

    from jumpbot_pin.robustness import TrialSpec, run_trial
    from jumpbot_pin.robustness.sweep import SweepSpec, parse_axis, run_cell

    trial = TrialSpec(controller="paper")
    sweep = SweepSpec(axes=(parse_axis("gear_ratio=9"),), samples=2, trial=trial)
    row = run_cell(sweep.to_dict(), 0)
    design = Design(gear_ratio=9.0)
    trials = [run_trial(replace(trial, design=design).to_dict(), k) for k in range(2)]
    assert row["success_rate"] == np.mean([t["success"] for t in trials])
    assert row["mean_height_m"] == pytest.approx(np.mean([t["jump_height_m"] for t in trials]), abs=1e-15)
    assert row["largest_height_m"] == largest_feasible_height(design_robot(design), JumpTarget(height=0.40))


def test_the_cli_controller_choices_are_the_library_ones():
    from jumpbot_pin import cli, cli_robustness
    from jumpbot_pin.robustness.trial import CONTROLLERS

    assert cli.CONTROLLER_CHOICES == CONTROLLERS == cli_robustness.CONTROLLER_CHOICES
