"""Hostile jump targets and plan files: one line naming the option, or an InvalidArgumentError (issue 30).

Items 8 (a step that asks for a table of 1 TiB), 9 (overflowing velocities and durations), 10 (damaged plan
files), 13 (JumpTarget figures of any magnitude) and 23 (messages that named an option the user never gave).
"""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from jumpbot_pin.cli import main
from jumpbot_pin.errors import InvalidArgumentError
from jumpbot_pin.planning.target import MAX_PLAN_SAMPLES, TARGET_BOUNDS, JumpTarget


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"step": 1e-12}, "step"),
        ({"step": 1e-5, "push_off_duration": 9.0}, "step"),  # 900 000 samples
        ({"height": 10**400}, "height"),
        ({"height": 1e300}, "height"),
        ({"height": True}, "height"),
        ({"height": "0.1"}, "height"),
        ({"push_off_duration": 1e300}, "push_off_duration"),
        ({"rise": 1e300}, "rise"),
        ({"crouch_height": -1.0}, "crouch_height"),
        ({"crouch_foot_angle": 1e300}, "crouch_foot_angle"),
        ({"torque_limit": 10**400}, "torque_limit"),
        ({"torque_margin": float("nan")}, "torque_margin"),
    ],
)
def test_a_target_out_of_range_is_refused_naming_its_figure(kwargs, argument):
    with pytest.raises(InvalidArgumentError) as info:
        JumpTarget(**kwargs)
    assert info.value.argument == argument
    assert "expected" in info.value.problem or str(MAX_PLAN_SAMPLES) in info.value.problem


def test_every_figure_of_a_target_has_a_range_and_the_default_is_inside():
    fields = set(JumpTarget.__dataclass_fields__)
    assert fields == set(TARGET_BOUNDS)
    target = JumpTarget()
    for name, (low, high) in TARGET_BOUNDS.items():
        value = getattr(target, name)
        assert value is None or low <= value <= high, name


def test_a_target_stores_plain_floats():
    target = JumpTarget(height=np.float32(0.1), rise=np.int64(0) + 0.12)
    assert type(target.height) is float and type(target.rise) is float


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["--takeoff-velocity", "1e200"], "--takeoff-velocity"),
        (["--takeoff-velocity", "1e-300"], "--takeoff-velocity"),
        (["--height", "1e200"], "--height"),
        (["--height", "1e308"], "--height"),
        (["--duration", "1e300"], "--duration"),
        (["--rise", "1e300"], "--rise"),
        (["--height", "0.1", "--duration", "0.004"], "--duration"),
    ],
)
@pytest.mark.parametrize("command", ["jump", "plan"])
def test_the_cli_names_the_option_the_user_gave(tmp_path, capsys, argv, option, command):
    extra = ["--out", str(tmp_path / "out"), "--no-plots", "--quiet"] if command == "jump" else []
    assert main([command, *argv, *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"jumpbot: error: {option}:"), err
    assert "--step" not in err
    assert not (tmp_path / "out").exists()


# -- item 10: damaged plan files -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def saved_plan(tmp_path_factory):
    """A small valid plan file, built from arrays (no solve): the checks are the file's, not the solver's."""
    from jumpbot_pin.optimization.plan import OptimalPlan, SolveReport

    n, m = 6, 5
    t = np.linspace(0.0, 0.5, n)
    reference = {
        name: (np.linspace(0, 0.1, m), np.zeros((m, 4)), np.zeros((m, 4)), np.zeros((m, 4)))
        for name in ("push_off", "flight", "landing")
    }
    plan = OptimalPlan(
        objective="height",
        actuators="re40",
        t=t,
        phase=np.array(["push_off"] * 2 + ["flight"] * 2 + ["landing"] * 2),
        q=np.zeros((n, 6)),
        v=np.zeros((n, 6)),
        tau=np.zeros((n, 3)),
        tip_force=np.zeros((n, 2)),
        heel_force=np.zeros(n),
        durations=np.array([0.2, 0.2, 0.1]),
        apex=0.3,
        distance=0.0,
        report=SolveReport("Solve_Succeeded", True, 10, 1.0, 0.5, 1e-9, -0.3, 100, 80),
        reference=reference,
        settings={"nodes": [2, 2, 2]},
    )
    path = tmp_path_factory.mktemp("plan") / "plan.npz"
    plan.save(path)
    return path


def test_a_saved_plan_reads_back(saved_plan):
    from jumpbot_pin.optimization.plan import OptimalPlan

    plan = OptimalPlan.load(saved_plan)
    assert plan.apex == 0.3 and plan.phase[-1] == "landing" and plan.q.shape == (6, 6)


def _damaged(saved_plan, tmp_path, how):
    data = bytearray(saved_plan.read_bytes())
    path = tmp_path / f"{how}.npz"
    if how == "truncated":
        data = data[: len(data) // 2]
    elif how == "bit-flipped":
        data[len(data) // 3] ^= 0x10
    elif how == "empty":
        data = b""
    elif how == "not-zip":
        data = b"this is not a plan\n" * 10
    path.write_bytes(bytes(data))
    if how == "extra-member":
        path.write_bytes(saved_plan.read_bytes())
        with zipfile.ZipFile(path, "a") as archive:
            archive.writestr("evil.npy", b"x")
    if how == "nan":
        with np.load(saved_plan) as archive:
            arrays = {k: archive[k] for k in archive.files}
        arrays["q"] = arrays["q"].copy()
        arrays["q"][2, 3] = np.nan
        np.savez(path, **arrays)
    if how == "short-q":
        with np.load(saved_plan) as archive:
            arrays = {k: archive[k] for k in archive.files}
        arrays["q"] = arrays["q"][:3]
        np.savez(path, **arrays)
    if how == "fifo":
        path.unlink()
        import os

        os.mkfifo(path)
    return path


@pytest.mark.parametrize(
    "how", ["truncated", "bit-flipped", "empty", "not-zip", "extra-member", "nan", "short-q", "fifo"]
)
def test_a_damaged_plan_is_refused_naming_the_file(saved_plan, tmp_path, how):
    from jumpbot_pin.optimization.plan import OptimalPlan

    path = _damaged(saved_plan, tmp_path, how)
    with pytest.raises(InvalidArgumentError) as info:
        OptimalPlan.load(path)
    assert info.value.argument == "path" and "not a saved plan" in info.value.problem


@pytest.mark.parametrize("how", ["truncated", "bit-flipped"])
def test_optimize_with_a_damaged_plan_is_one_line(saved_plan, tmp_path, capsys, how):
    path = _damaged(saved_plan, tmp_path, how)
    out = tmp_path / "out"
    assert main(["optimize", "--plan", str(path), "--quiet", "--no-plots", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("jumpbot: error: --plan: not a saved plan"), err
    assert not out.exists()


# -- found by the new campaign (scripts/hostile_campaign.py) --------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["jump", "--takeoff-velocity=--"],
        ["plan", "--height=--"],
        ["robustness", "--samples=--"],
        ["jump", "--t-final=--"],
    ],
)
def test_an_option_given_the_end_of_options_marker_is_one_line(tmp_path, capsys, argv):
    assert main([*argv, "--out", str(tmp_path / "o")] if argv[0] != "plan" else argv) == 2  # was a TypeError
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "expected one value" in err


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["jump", "--friction", "1e308"], "--friction"),  # μ Fz overflowed in the contact guards
        (["jump", "--friction", "1001"], "--friction"),
        (["jump", "--gear-efficiency", "5e-324"], "--gear-efficiency"),  # the envelope divided by zero
        (["plan", "--gear-efficiency", "1e-300"], "--gear-efficiency"),
    ],
)
def test_figures_that_overflow_downstream_are_refused_naming_the_option(tmp_path, capsys, argv, option):
    extra = ["--out", str(tmp_path / "o"), "--no-plots"] if argv[0] == "jump" else []
    assert main([*argv, *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"jumpbot: error: {option}:"), err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("axis", ["gear_ratio=1e308:1e309:2", "gear_ratio=1,inf", "gear_ratio=nan:1:2"])
def test_a_sweep_axis_of_non_finite_numbers_is_refused_silently(axis, recwarn):
    from jumpbot_pin.robustness.sweep import parse_axis

    with pytest.raises(InvalidArgumentError, match="finite numbers"):
        parse_axis(axis)
    assert [str(w.message) for w in recwarn] == []  # numpy's linspace warned before


# -- found by review ------------------------------------------------------------------------------------
def test_a_plan_whose_npy_header_lies_about_its_shape_is_refused_without_allocating(saved_plan, tmp_path):
    import io

    from jumpbot_pin.optimization.plan import OptimalPlan

    with np.load(saved_plan) as archive:
        arrays = {k: archive[k] for k in archive.files}
    path = tmp_path / "huge.npz"
    np.savez(path, **arrays)
    with zipfile.ZipFile(path) as source:
        members = {info.filename: source.read(info) for info in source.infolist()}
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**11,)}
    )  # 745 GiB of t
    members["t.npy"] = header.getvalue() + members["t.npy"][len(header.getvalue()) :]
    with zipfile.ZipFile(path, "w") as target:
        for name, data in members.items():
            target.writestr(name, data)
    with pytest.raises(InvalidArgumentError, match="more than it holds"):  # was MemoryError: 745 GiB
        OptimalPlan.load(path)


def test_the_takeoff_velocity_bound_in_the_message_is_accepted(capsys):
    assert main(["plan", "--takeoff-velocity", "0.1"]) == 2
    err = capsys.readouterr().err
    low = float(err.split("[")[1].split(",")[0])
    assert main(["plan", "--takeoff-velocity", f"{low}"]) in (0, 1)  # was: "[0.14, …]" and 0.14 refused


def test_a_push_off_too_short_for_a_takeoff_velocity_names_it(capsys):
    assert main(["plan", "--takeoff-velocity", "14", "--rise", "0.0001"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("jumpbot: error: --takeoff-velocity:") and "--rise" in err, err
