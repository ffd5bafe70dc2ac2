"""Output folders written whole or not at all, by one run at a time, every file carrying the run's id."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from jumpbot_pin.cli import main
from jumpbot_pin.output import files
from jumpbot_pin.output.run_folder import OutputFolder, OutputFolderError

QUICK = ["jump", "--height", "0.05", "--t-final", "0.4", "--no-plots", "--progress", "off", "--quiet"]


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _leftovers(parent):
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


@pytest.fixture()
def done(tmp_path):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    return out


def test_a_run_writes_one_consistent_set(done, tmp_path):
    summary = json.loads((done / "summary.json").read_text())
    run_id = summary["run_id"]
    assert (done / "trajectory.csv").read_text().startswith(f"# run_id: {run_id}\n")
    assert sorted(p.name for p in done.iterdir()) == [
        ".jumpbot-run", "summary.json", "trajectory.csv", "trajectory.npz"
    ]
    assert json.loads((done / ".jumpbot-run").read_text())["run_id"] == run_id
    assert _leftovers(tmp_path) == []  # no staging folder, no lock


def test_a_failing_run_leaves_the_previous_set_untouched(done, tmp_path, monkeypatch, capsys):
    before = _snapshot(done)

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device", "trajectory.csv")

    monkeypatch.setattr(files, "write_csv", broken)
    assert main(QUICK + ["--out", str(done)]) == 1
    assert "No space left" in capsys.readouterr().err
    assert _snapshot(done) == before
    assert _leftovers(tmp_path) == []


def test_ctrl_c_ends_with_one_line_exit_130_and_no_partial_set(done, tmp_path, monkeypatch, capsys):
    before = _snapshot(done)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("jumpbot_pin.jump.run.simulate", interrupted)
    assert main(QUICK + ["--out", str(done)]) == 130
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "interrupted" in err
    assert _snapshot(done) == before and _leftovers(tmp_path) == []


def test_a_second_run_on_a_held_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    with OutputFolder(out):
        assert main(QUICK + ["--out", str(out)]) == 1
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "another jumpbot run" in err and str(os.getpid()) in err
    assert not out.exists() and _leftovers(tmp_path) == []  # the holder never committed


def test_a_lock_left_by_a_dead_process_is_taken_over(tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    (tmp_path / ".out.lock").write_text(f"{int(dead.stdout)} old-run\n")
    assert main(QUICK + ["--out", str(tmp_path / "out")]) == 0
    assert _leftovers(tmp_path) == []


def test_an_unwritable_html_target_is_refused_before_simulating(tmp_path, monkeypatch, capsys):
    (tmp_path / "blocker").write_text("a file, not a folder")

    def must_not_run(*args, **kwargs):
        raise AssertionError("simulated although an output cannot be written")

    monkeypatch.setattr("jumpbot_pin.jump.run.simulate", must_not_run)
    code = main(QUICK + ["--out", str(tmp_path / "out"), "--html", str(tmp_path / "blocker" / "jump.html")])
    assert code == 1
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_an_html_file_outside_the_folder_carries_the_run_id(tmp_path):
    out, html = tmp_path / "out", tmp_path / "pages" / "jump.html"
    assert main(QUICK + ["--out", str(out), "--html", str(html)]) == 0
    run_id = json.loads((out / "summary.json").read_text())["run_id"]
    assert f"<title>jumpbot jump {run_id}</title>" in html.read_text(encoding="utf-8")
    assert _leftovers(html.parent) == [] and _leftovers(tmp_path) == []


def test_commit_replaces_the_whole_previous_set(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / ".jumpbot-run").write_text(
        '{"program": "jumpbot", "command": "jump", "run_id": "old", "files": ["stale.png"]}'
    )
    (out / "stale.png").write_text("from an older run")
    with OutputFolder(out) as folder:
        (folder.path / "summary.json").write_text("{}")
        assert (out / "stale.png").exists()  # nothing moves before the commit
        folder.commit()
    assert sorted(p.name for p in out.iterdir()) == [".jumpbot-run", "summary.json"]


def test_an_output_folder_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "out").write_text("x")
    with pytest.raises(OutputFolderError) as info:
        OutputFolder(tmp_path / "out").__enter__()
    assert "is a file" in str(info.value)


def test_the_npz_carries_the_same_run_id(done):
    from jumpbot_pin.simulation import SimulationResult

    summary = json.loads((done / "summary.json").read_text())
    assert SimulationResult.load(done / "trajectory.npz").run_id == summary["run_id"]


def test_work_is_bounded_on_the_command_line(tmp_path, capsys):
    assert main(QUICK + ["--out", str(tmp_path / "a"), "--t-final", "1e9"]) == 2
    assert "--t-final" in capsys.readouterr().err
    assert main(QUICK + ["--out", str(tmp_path / "b"), "--t-final", "5", "--max-wall-time", "0.05"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "max_wall_time" in err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists() and _leftovers(tmp_path) == []


def test_a_holder_that_has_not_written_its_pid_yet_still_holds_the_lock(tmp_path, capsys):
    import fcntl

    out = tmp_path / "out"
    fd = os.open(tmp_path / ".out.lock", os.O_CREAT | os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX)  # held, file still empty
    try:
        assert main(QUICK + ["--out", str(out)]) == 1
        assert "another jumpbot run" in capsys.readouterr().err
    finally:
        os.close(fd)
    assert main(QUICK + ["--out", str(out)]) == 0  # released: the next run goes ahead


def test_a_failing_swap_puts_the_previous_set_back(done, monkeypatch):
    from jumpbot_pin.output import run_folder

    before = _snapshot(done)
    monkeypatch.setattr(run_folder, "_exchange", lambda a, b: False)  # the two-rename fallback
    real_rename, calls = os.rename, []

    def rename(src, dst):
        calls.append(dst)
        if len(calls) == 2:  # the staged set into place: fails (as a Ctrl-C there would)
            raise KeyboardInterrupt
        real_rename(src, dst)

    monkeypatch.setattr(run_folder.os, "rename", rename)
    with pytest.raises(KeyboardInterrupt):
        with OutputFolder(done) as folder:
            (folder.path / "summary.json").write_text("{}")
            folder.commit()
    monkeypatch.setattr(run_folder.os, "rename", real_rename)
    assert _snapshot(done) == before and _leftovers(done.parent) == []


def test_the_swap_is_one_exchange_and_the_folder_keeps_the_usual_permissions(done, monkeypatch):
    from jumpbot_pin.output import run_folder

    exchanges, real_exchange = [], run_folder._exchange
    monkeypatch.setattr(run_folder, "_exchange", lambda a, b: exchanges.append((a, b)) or real_exchange(a, b))
    monkeypatch.setattr(run_folder.os, "rename", lambda *a: pytest.fail("renamed instead of exchanged"))
    old_inode = done.stat().st_ino
    with OutputFolder(done) as folder:
        (folder.path / "summary.json").write_text("{}")
        folder.commit()
    assert len(exchanges) == 1 and exchanges[0][1] == done
    assert done.stat().st_ino != old_inode and (done.stat().st_mode & 0o777) == 0o777 & ~_umask()
    assert sorted(p.name for p in done.iterdir()) == [".jumpbot-run", "summary.json"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("html", ["same", "above"])
def test_paths_that_cannot_work_are_refused_before_simulating(tmp_path, monkeypatch, capsys, html):
    monkeypatch.chdir(tmp_path)
    assert main(QUICK + ["--out", "."]) == 1
    assert "working folder" in capsys.readouterr().err
    target = tmp_path / "o" / "run"
    page = target if html == "same" else target.parent
    assert main(QUICK + ["--out", str(target), "--html", str(page)]) == 1
    assert "replace the output folder" in capsys.readouterr().err
    assert _leftovers(tmp_path) == []
