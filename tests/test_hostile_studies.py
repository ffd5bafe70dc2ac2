"""Hostile input to ``jumpbot robustness`` / ``jumpbot sweep`` and the study engine (issue 30).

Each test reproduces a defect of the old code and checks the refusal precisely: huge counts are bounded
before anything is allocated or started, unreadable or foreign study files are named in one line, Ctrl-C
on a Dask study is one line and exit 130, and ``--out`` never writes into (or deletes) a folder that is not
this command's study. Everything destructive happens inside ``tmp_path``; the tests that would start a
study on the old code are built so that the old code fails fast (a parse-only check, a cluster factory
that refuses, an address-space limit) instead of loading the shared machine.
"""

from __future__ import annotations

import json
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from jumpbot_pin.cli import get_argument_parser, main
from jumpbot_pin.errors import InvalidArgumentError, JumpbotError

#: a study's trials as short as a row needs (the first 50 ms of the push-off)
TINY = ["--controller", "robust", "--t-final", "0.05", "--workers", "0", "--no-plots", "--quiet"]


def tiny_task(spec: dict, i: int) -> dict:
    """A study task with no simulation (the engine's tests need rows, not jumps)."""
    return {"sample_id": i, "x": float(i) * spec["scale"]}


def _files(root: Path) -> dict[str, bytes | str]:
    """Every path under ``root`` with its bytes (a link: where it points), to prove nothing changed."""
    out: dict[str, bytes | str] = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        if path.is_symlink():
            out[key] = "-> " + os.readlink(path)
        elif path.is_file():
            out[key] = path.read_bytes()
        else:
            out[key] = "dir"
    return out


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


# -- 6, 24: every count and seed bounded when the options are parsed ----------------------------------------


TRIALS_CAP = "a number of trials <= 1,000,000, got"


def _cap(argv: list[str], capsys) -> str:
    """``argv`` refused by the parser itself (exit 2, one line): nothing runs on the old code either."""
    with pytest.raises(SystemExit) as info:
        get_argument_parser().parse_args(argv)
    assert info.value.code == 2
    return _one_line(capsys)


def _max_workers() -> int:
    return 4 * ((getattr(os, "process_cpu_count", os.cpu_count)()) or 1)


@pytest.mark.parametrize(
    "argv, option, needle",
    [
        (["robustness", "--samples", "9" * 20, "--workers", "0"], "--samples", TRIALS_CAP),
        (["robustness", "--samples", "1000001"], "--samples", TRIALS_CAP),
        (["sweep", "gear_ratio=8", "--samples", "9" * 20], "--samples", TRIALS_CAP),
        (["robustness", "--seed", str(2**64)], "--seed", "<= 2**64 - 1"),
        (["sweep", "gear_ratio=8", "--seed", str(2**64)], "--seed", "<= 2**64 - 1"),
        (["jump", "--replay", str(2**64)], "--replay", "<= 2**64 - 1"),
        (["jump", "--replay", str(10**40)], "--replay", "<= 2**64 - 1"),
    ],
)
def test_huge_counts_and_seeds_are_refused_by_the_parser_with_the_bound(argv, option, needle, capsys):
    err = _cap(argv, capsys)
    assert f"argument {option}: " in err and needle in err


@pytest.mark.parametrize("command", [["robustness"], ["sweep", "gear_ratio=8"]])
def test_more_workers_than_the_machine_takes_are_refused_with_the_cap(command, capsys):
    cap = _max_workers()
    err = _cap([*command, "--workers", "1000"], capsys)
    assert f"at most {cap} worker processes on this machine (4 per CPU core), got 1000" in err
    assert "argument --workers" in err
    args = get_argument_parser().parse_args([*command, "--workers", str(cap)])  # the cap itself is allowed
    assert args.workers == cap


def test_the_bounds_themselves_are_accepted():
    parser = get_argument_parser()
    assert parser.parse_args(["robustness", "--samples", "1000000"]).samples == 1_000_000
    assert parser.parse_args(["robustness", "--seed", str(2**64 - 1)]).seed == 2**64 - 1
    assert parser.parse_args(["jump", "--replay", str(2**64 - 1)]).replay == 2**64 - 1


def test_the_cli_bounds_are_the_library_ones():
    from jumpbot_pin import cli_robustness
    from jumpbot_pin.robustness import engine, perturbation

    assert cli_robustness.MAX_SAMPLES == engine.MAX_TRIALS == 1_000_000
    assert cli_robustness.MAX_WORKERS_PER_CPU == engine.MAX_WORKERS_PER_CPU == 4
    assert cli_robustness.MAX_SEED == perturbation.SEED_LIMIT - 1 == 2**64 - 1
    assert cli_robustness.max_workers() == engine.max_workers() == _max_workers()


def test_the_api_refuses_seeds_of_2_to_the_64():
    from jumpbot_pin.robustness import Perturbation, TrialSpec, sample_seed

    with pytest.raises(InvalidArgumentError, match="below 2\\*\\*64") as info:
        Perturbation.realistic().draw(2**64)
    assert info.value.argument == "seed"
    with pytest.raises(InvalidArgumentError, match="below 2\\*\\*64") as info:
        sample_seed(2**64, 0)
    assert info.value.argument == "root_seed"
    with pytest.raises(InvalidArgumentError) as info:
        TrialSpec(root_seed=2**70)
    assert info.value.argument == "root_seed"
    assert Perturbation.realistic().draw(2**64 - 1).seed == 2**64 - 1


def test_a_huge_sweep_grid_is_refused_before_its_cells_are_listed():
    from jumpbot_pin.robustness.sweep import SweepSpec, parse_axis

    axes = tuple(parse_axis(f"{n}=1:2:1000") for n in ("gear_ratio", "trunk_mass", "shank_length"))
    huge = "at most 100,000 cells in a sweep, got 1,000,000,000"
    with pytest.raises(InvalidArgumentError, match=huge) as info:
        SweepSpec(axes=axes)
    assert info.value.argument == "axes"
    with pytest.raises(InvalidArgumentError, match="at most 1000 values") as info:
        parse_axis("gear_ratio=" + ",".join(["8"] * 1001))
    assert info.value.argument == "gear_ratio"
    one = (parse_axis("gear_ratio=1:2:1000"),)
    with pytest.raises(InvalidArgumentError, match="at most 1,000,000 perturbed trials") as info:
        SweepSpec(axes=one, samples=1001)
    assert info.value.argument == "samples"
    assert SweepSpec(axes=one, samples=1000).cells == 1000


def _limited_memory() -> None:  # preexec_fn: the old code's huge lists die of MemoryError, not the machine
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))


@pytest.mark.slow
def test_a_huge_sweep_on_the_command_line_is_one_line_and_exit_2(tmp_path):
    out = tmp_path / "sweep"
    axes = [f"{n}=1:2:1000" for n in ("gear_ratio", "trunk_mass", "shank_length")]
    done = subprocess.run(
        [sys.executable, "-m", "jumpbot_pin", "sweep", *axes, "--workers", "0", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_limited_memory,
    )
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr[-2000:]
    assert len(lines) == 1 and "--axes: at most 100,000 cells in a sweep" in lines[0]
    assert not out.exists()


class _NoCluster:
    def __init__(self, *args, **kwargs):
        raise AssertionError("a LocalCluster was started for an option that should have been refused")


def test_the_engine_caps_workers_and_ids_before_it_starts_anything(tmp_path, monkeypatch):
    import distributed

    from jumpbot_pin.robustness.engine import run_study

    monkeypatch.setattr(distributed, "LocalCluster", _NoCluster)
    with pytest.raises(InvalidArgumentError, match=f"at most {_max_workers()} worker processes") as info:
        run_study(tiny_task, {"scale": 1.0}, [0], tmp_path / "a", workers=1000)
    assert info.value.argument == "workers"

    def ids():  # the old code listed every id first: it stops here instead of filling the memory
        yield from range(2_000_000)
        raise AssertionError("every id was listed")

    with pytest.raises(InvalidArgumentError, match="at most 1,000,000 trials") as info:
        run_study(tiny_task, {"scale": 1.0}, ids(), tmp_path / "b", workers=0)
    assert info.value.argument == "sample_ids"
    with pytest.raises(InvalidArgumentError, match="2\\*\\*63"):
        run_study(tiny_task, {"scale": 1.0}, [2**63], tmp_path / "c", workers=0)
    assert not any((tmp_path / name).exists() for name in "abc")


# -- 11, 20: unreadable or foreign study files are refused by name -----------------------------------------


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """Two one-trial robustness studies (seeds 1 and 2) to copy and spoil."""
    root = tmp_path_factory.mktemp("studies")
    for seed in (1, 2):
        argv = ["robustness", "--samples", "1", "--seed", str(seed), *TINY, "--out", str(root / f"s{seed}")]
        assert main(argv) == 0
    return root


def _resume(out: Path, seed: int = 1) -> list[str]:
    return ["robustness", "--samples", "2", "--seed", str(seed), *TINY, "--out", str(out), "--resume"]


def _copy(studies: Path, tmp_path: Path, seed: int = 1) -> tuple[Path, Path]:
    out = tmp_path / "study"
    shutil.copytree(studies / f"s{seed}", out)
    (part,) = (out / "robust").glob("part-*.parquet")
    return out, part


@pytest.mark.parametrize(
    "spoil, problem",
    [
        (lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]), "unreadable Parquet"),
        (lambda p: p.write_bytes(b"garbage, not a Parquet file at all\n" * 10), "unreadable Parquet"),
        (lambda p: p.write_bytes(b""), "unreadable Parquet"),
    ],
    ids=["truncated", "garbage", "empty"],
)
def test_resume_on_a_spoiled_part_names_the_file(studies, tmp_path, capsys, spoil, problem):
    out, part = _copy(studies, tmp_path)
    spoil(part)
    before = _files(out)
    assert main(_resume(out)) == 2
    err = _one_line(capsys)
    assert err.startswith("jumpbot: error: --out: ") and str(part) in err and problem in err
    assert _files(out) == before  # nothing deleted, nothing added


def test_resume_on_a_truncated_study_json_names_the_file(studies, tmp_path, capsys):
    out, _ = _copy(studies, tmp_path)
    study = out / "robust" / "study.json"
    study.write_text(study.read_text()[:40])
    before = _files(out)
    assert main(_resume(out)) == 2
    err = _one_line(capsys)
    assert str(study) in err and "JSONDecodeError" in err
    assert _files(out) == before


def test_a_spoiled_part_is_a_study_file_error_of_the_api(tmp_path):
    from jumpbot_pin.robustness.engine import run_study
    from jumpbot_pin.robustness.table import StudyFileError, read_rows

    run_study(tiny_task, {"scale": 1.0}, [0, 1], tmp_path, workers=0)
    (part,) = tmp_path.glob("part-*.parquet")
    part.write_bytes(part.read_bytes()[:30])
    with pytest.raises(StudyFileError) as info:
        read_rows(tmp_path)
    assert isinstance(info.value, JumpbotError) and info.value.path == str(part)
    assert info.value.argument == "out" and str(part) in str(info.value.problem)
    with pytest.raises(StudyFileError, match=re.escape(str(part))):
        run_study(tiny_task, {"scale": 1.0}, [0, 1, 2], tmp_path, workers=0, resume=True)


@pytest.mark.parametrize("where", ["beside", "replacing"])
def test_resume_refuses_a_part_of_another_seed(studies, tmp_path, capsys, where):
    out, own = _copy(studies, tmp_path)
    (foreign,) = (studies / "s2" / "robust").glob("part-*.parquet")
    if where == "replacing":
        own.unlink()
    copied = out / "robust" / foreign.name
    shutil.copy(foreign, copied)
    before = _files(out)
    assert main(_resume(out)) == 2
    err = _one_line(capsys)
    assert str(copied) in err and "another study" in err
    assert _files(out) == before


def test_the_engine_refuses_parts_of_another_study_or_without_identity(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from jumpbot_pin.robustness.engine import run_study
    from jumpbot_pin.robustness.table import StudyFileError, read_rows

    a, b = tmp_path / "a", tmp_path / "b"
    run_study(tiny_task, {"scale": 1.0}, [0, 1], a, workers=0)
    run_study(tiny_task, {"scale": 2.0}, [0, 1, 2], b, workers=0)
    (foreign,) = b.glob("part-*.parquet")
    shutil.copy(foreign, a / foreign.name)
    with pytest.raises(StudyFileError, match="another study") as info:
        run_study(tiny_task, {"scale": 1.0}, [0, 1, 2], a, workers=0, resume=True)
    assert info.value.path == str(a / foreign.name)
    (a / foreign.name).unlink()
    bare = a / "part-bare.parquet"  # a part as the old code wrote it: no identity in its schema
    pq.write_table(pa.Table.from_pylist([{"sample_id": 2, "x": 9.0}]), bare)
    with pytest.raises(StudyFileError, match="no study identity") as info:
        read_rows(a)
    assert info.value.path == str(bare)
    bare.unlink()
    run = run_study(tiny_task, {"scale": 1.0}, [0, 1, 2], a, workers=0, resume=True)
    assert [r["x"] for r in run.rows] == [0.0, 1.0, 2.0] and run.ran == 1


# -- the output folder is this command's study or nothing --------------------------------------------------


def _run(command: str, out: Path, *extra: str) -> list[str]:
    if command == "robustness":
        return ["robustness", "--samples", "1", *TINY, "--out", str(out), *extra]
    return ["sweep", "gear_ratio=8", "--workers", "0", "--no-plots", "--quiet", "--out", str(out), *extra]


@pytest.mark.parametrize("command", ["robustness", "sweep"])
@pytest.mark.parametrize("resume", [[], ["--resume"]], ids=["new", "resume"])
@pytest.mark.parametrize("kind", ["file", "link-to-folder", "link-to-file", "dangling-link"])
def test_out_that_is_a_file_or_a_link_is_refused(tmp_path, capsys, command, resume, kind):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "notes.txt").write_text("keep me\n")
    out = tmp_path / "out"
    if kind == "file":
        out.write_text("a file\n")
    elif kind == "link-to-folder":
        out.symlink_to(elsewhere / "empty", target_is_directory=True)
        (elsewhere / "empty").mkdir()
    elif kind == "link-to-file":
        out.symlink_to(elsewhere / "notes.txt")
    else:
        out.symlink_to(tmp_path / "nowhere")
    before = _files(tmp_path)
    assert main(_run(command, out, *resume)) == 2
    err = _one_line(capsys)
    assert err.startswith("jumpbot: error: --out: ") and str(out) in err
    assert ("symbolic link" if kind != "file" else "is a file") in err
    assert _files(tmp_path) == before


@pytest.mark.parametrize("command", ["robustness", "sweep"])
def test_resume_in_a_folder_without_a_study_is_refused(tmp_path, capsys, command):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("\\documentclass{article}\n")
    (out / "robust").mkdir()  # even a sub-folder of the right name: it holds no study.json
    before = _files(tmp_path)
    assert main(_run(command, out, "--resume")) == 2
    assert _one_line(capsys) == f"jumpbot: error: --resume: {out} holds no jumpbot study"
    assert main(_run(command, out)) == 2
    assert "holds no jumpbot study" in _one_line(capsys)
    assert _files(tmp_path) == before


def _fake_study(out: Path, folder: str, task: str) -> None:
    (out / folder).mkdir(parents=True)
    (out / folder / "study.json").write_text(json.dumps({"task": task, "spec": {}}))


@pytest.mark.parametrize(
    "command, folder, task, other",
    [
        ("robustness", "cells", "jumpbot_pin.robustness.sweep:run_cell", "sweep"),
        ("sweep", "robust", "jumpbot_pin.robustness.trial:run_trial", "robustness"),
    ],
)
def test_resume_refuses_the_other_commands_folder(tmp_path, capsys, command, folder, task, other):
    out = tmp_path / "study"
    _fake_study(out, folder, task)
    before = _files(tmp_path)
    assert main(_run(command, out, "--resume")) == 2
    err = _one_line(capsys)
    assert (
        err == f"jumpbot: error: --resume: {out} holds a jumpbot {other} study, not a {command} one: "
        "use another folder"
    )
    assert _files(tmp_path) == before


def test_a_study_sub_folder_that_is_a_link_is_refused(studies, tmp_path, capsys):
    out, _ = _copy(studies, tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (out / "paper").symlink_to(elsewhere, target_is_directory=True)  # --controller both would write there
    before = _files(tmp_path)
    argv = [a for a in _resume(out) if a not in ("--controller", "robust")]
    assert main(argv) == 2
    err = _one_line(capsys)
    assert str(out / "paper") in err and "symbolic link" in err
    assert _files(tmp_path) == before


def test_the_engine_will_not_write_into_someone_elses_folder(tmp_path):
    from jumpbot_pin.robustness.engine import run_study

    (tmp_path / "photo.jpg").write_bytes(b"\xff\xd8")
    before = _files(tmp_path)
    for resume in (False, True):
        with pytest.raises(InvalidArgumentError, match="holds no study") as info:
            run_study(tiny_task, {"scale": 1.0}, [0], tmp_path, workers=0, resume=resume)
        assert info.value.argument == "out"
    assert _files(tmp_path) == before


# -- 14: Ctrl-C on a Dask study --------------------------------------------------------------------------


def _gone(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return True
    return False


@pytest.mark.slow
@pytest.mark.parametrize("to", ["group", "driver"])
def test_ctrl_c_on_a_dask_study_is_one_line_and_exit_130(tmp_path, to):
    from jumpbot_pin.robustness.table import done_ids

    out = tmp_path / "study"
    command = [
        sys.executable, "-m", "jumpbot_pin", "robustness", "--samples", "40", "--controller", "robust",
        "--workers", "2", "--t-final", "0.3", "--out", str(out), "--quiet", "--no-plots",
    ]  # fmt: skip
    driver = subprocess.Popen(
        command, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        folder, deadline = out / "robust", time.monotonic() + 120
        while time.monotonic() < deadline and (not folder.exists() or not done_ids(folder)):
            assert driver.poll() is None, "the study ended before it could be interrupted"
            time.sleep(0.2)
        assert done_ids(folder), "no trial finished within 120 s"
        if to == "group":  # what a terminal's Ctrl-C does: every process of the foreground group
            os.killpg(driver.pid, signal.SIGINT)
        else:
            os.kill(driver.pid, signal.SIGINT)
        _, stderr = driver.communicate(timeout=90)
    finally:
        if driver.poll() is None:
            os.killpg(driver.pid, signal.SIGKILL)
            driver.wait(10)
    lines = stderr.strip().splitlines()
    assert driver.returncode == 130, stderr[-3000:]
    assert len(lines) == 1, stderr[-3000:]
    match = re.fullmatch(r"jumpbot: interrupted; (\d+) trials kept; --resume to finish", lines[0])
    assert match, lines[0]
    kept = done_ids(folder)
    assert int(match.group(1)) == len(kept) and 1 <= len(kept) < 40
    deadline = time.monotonic() + 30  # the cluster was closed: its worker processes are gone too
    while time.monotonic() < deadline and not _gone(driver.pid):
        time.sleep(0.2)
    assert _gone(driver.pid), "worker processes outlived the interrupted study"
