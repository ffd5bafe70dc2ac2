"""Never destroy what is not ours: output folders, output files, Ctrl-C (issue 30, items 1-3, 14-16).

Every destructive case runs inside pytest's temporary folder: the "device" is a FIFO made there, the
"home folder" a folder of files made there.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from jumpbot_pin.cli import main
from jumpbot_pin.output.run_folder import MARKER, OutputFolder, OutputFolderError, is_our_output

QUICK = ["jump", "--height", "0.05", "--t-final", "0.4", "--no-plots", "--progress", "off", "--quiet"]


def _tree(folder):
    """Every file under ``folder`` with its bytes (symbolic links as their target text)."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in files + [d for d in dirs if os.path.islink(os.path.join(root, d))]:
            path = os.path.join(root, name)
            rel = os.path.relpath(path, folder)
            out[rel] = os.readlink(path) if os.path.islink(path) else open(path, "rb").read()
    return out


def _hidden(parent):
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


@pytest.fixture()
def users_folder(tmp_path):
    """A folder of the user's: files, a subfolder, a virtual environment's marker."""
    home = tmp_path / "home"
    (home / ".venv" / "bin").mkdir(parents=True)
    (home / ".venv" / "pyvenv.cfg").write_text("home = /usr/bin\n")
    (home / "thesis.tex").write_text("\\documentclass{article}\n")
    (home / "keep").write_text("")
    return home


# -- item 1: --out on a folder that is not ours -----------------------------------------------------
@pytest.mark.parametrize("command", ["jump", "optimize"])
def test_an_existing_folder_that_is_not_ours_is_refused_and_kept(users_folder, capsys, command, monkeypatch):
    before = _tree(users_folder)

    def must_not_run(*args, **kwargs):
        raise AssertionError("ran although the output folder is refused")

    monkeypatch.setattr("jumpbot_pin.jump.run.simulate", must_not_run)
    monkeypatch.setattr("jumpbot_pin.jump.optimal.run_optimal_jump", must_not_run, raising=False)
    argv = (
        QUICK + ["--out", str(users_folder)]
        if command == "jump"
        else ["optimize", "--nodes", "4", "4", "4", "--no-plots", "--quiet", "--out", str(users_folder)]
    )
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not a jumpbot output" in err and str(users_folder) in err
    assert _tree(users_folder) == before
    assert _hidden(users_folder.parent) == []  # no staging folder, no lock left


def test_the_reproducer_keeps_its_file(tmp_path):
    x = tmp_path / "x"
    x.mkdir()
    (x / "keep").touch()
    assert main(QUICK + ["--out", str(x)]) == 1
    assert sorted(p.name for p in x.iterdir()) == ["keep"]


def test_our_previous_output_is_replaced_and_carries_the_marker(tmp_path):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    first = json.loads((out / MARKER).read_text())
    assert first["program"] == "jumpbot" and first["command"] == "jump"
    assert first["run_id"] == json.loads((out / "summary.json").read_text())["run_id"]
    assert main(QUICK + ["--out", str(out)]) == 0  # ours: replaced
    second = json.loads((out / MARKER).read_text())
    assert second["run_id"] != first["run_id"]


def test_an_empty_folder_is_used(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert main(QUICK + ["--out", str(out)]) == 0
    assert (out / "summary.json").exists()


def test_a_folder_written_by_release_0_3_is_ours_but_one_with_a_user_file_is_not(tmp_path):
    legacy = tmp_path / "legacy"
    legacy.mkdir()
    (legacy / "summary.json").write_text(json.dumps({"run_id": "20261201T000000Z-00000000"}))
    (legacy / "trajectory.npz").write_bytes(b"PK")
    assert is_our_output(legacy)
    (legacy / "notes.txt").write_text("mine")
    assert not is_our_output(legacy)
    (legacy / "notes.txt").unlink()
    (legacy / "summary.json").write_text("{}")  # no run id: not ours
    assert not is_our_output(legacy)


def test_a_symbolic_link_as_the_output_folder_is_refused(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    with pytest.raises(OutputFolderError, match="symbolic link"):
        OutputFolder(link).__enter__()
    assert link.is_symlink() and list(real.iterdir()) == []


def test_a_device_as_the_output_folder_is_refused(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(OutputFolderError, match="not a folder"):
        OutputFolder(fifo).__enter__()
    assert fifo.exists() and not fifo.is_file()


def test_a_folder_that_changes_during_the_run_is_left_as_it_is(tmp_path):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    with OutputFolder(out) as folder:
        (folder.path / "summary.json").write_text("{}")
        (out / MARKER).unlink()  # between the check and the swap the folder stops being ours
        (out / "new-user-file").write_text("mine")
        with pytest.raises(OutputFolderError, match="changed during the run"):
            folder.commit()
    assert (out / "new-user-file").read_text() == "mine"
    assert _hidden(tmp_path) == []


# -- item 2: --html onto something that is not a regular file of ours ---------------------------------
def test_html_onto_a_device_is_refused_and_the_device_kept(tmp_path, capsys):
    fifo = tmp_path / "null"
    os.mkfifo(fifo)  # stands in for /dev/null: a path that is not a regular file
    assert main(QUICK + ["--out", str(tmp_path / "out"), "--html", str(fifo)]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not a regular file" in err
    assert not fifo.is_file() and fifo.exists()
    assert not (tmp_path / "out").exists()


def test_html_onto_a_file_of_the_users_is_refused(tmp_path, capsys):
    page = tmp_path / "thesis.html"
    page.write_text("<html><title>my thesis</title></html>")
    assert main(QUICK + ["--out", str(tmp_path / "out"), "--html", str(page)]) == 1
    assert "not a page jumpbot wrote" in capsys.readouterr().err
    assert page.read_text() == "<html><title>my thesis</title></html>"


def test_html_replaces_a_page_of_ours(tmp_path):
    page = tmp_path / "jump.html"
    assert main(QUICK + ["--out", str(tmp_path / "a"), "--html", str(page)]) == 0
    first = page.read_text()
    assert main(QUICK + ["--out", str(tmp_path / "b"), "--html", str(page)]) == 0
    assert page.read_text() != first and "<title>jumpbot jump" in page.read_text()


def test_html_through_a_symbolic_link_is_refused(tmp_path):
    target = tmp_path / "elsewhere.html"
    target.write_text("")
    link = tmp_path / "link.html"
    link.symlink_to(target)
    assert main(QUICK + ["--out", str(tmp_path / "out"), "--html", str(link)]) == 1
    assert link.is_symlink()


# -- item 3: --html naming one of the run's own files --------------------------------------------------
@pytest.mark.parametrize("name", ["trajectory.npz", "summary.json", "trajectory.csv", MARKER, "page.txt"])
def test_html_clashing_with_the_runs_own_files_is_refused(tmp_path, capsys, name):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out), "--html", str(out / name)]) == 1
    assert "inside the output folder" in capsys.readouterr().err
    assert not out.exists()


def test_html_inside_the_folder_as_an_html_file_is_written(tmp_path):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out), "--html", str(out / "jump.html")]) == 0
    assert "<title>jumpbot jump" in (out / "jump.html").read_text()
    assert json.loads((out / MARKER).read_text())["program"] == "jumpbot"


# -- items 14-16: Ctrl-C ---------------------------------------------------------------------------------
def _swallowing(*args, **kwargs):
    """A library call that catches Ctrl-C and carries on (as a C extension or IPOPT's callback may)."""
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt:
        pass
    raise _Carried()


class _Carried(Exception):
    pass


def test_a_swallowed_ctrl_c_still_ends_the_jump_with_130_and_the_folder_kept(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    before = _tree(out)
    from jumpbot_pin.jump import run

    real = run.simulate

    def swallow_then_run(*args, **kwargs):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass
        return real(*args, **kwargs)  # the run goes on to the end, as if nothing happened

    monkeypatch.setattr(run, "simulate", swallow_then_run)
    assert main(QUICK + ["--out", str(out)]) == 130
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "interrupted" in err
    assert _tree(out) == before and _hidden(tmp_path) == []


def test_a_swallowed_ctrl_c_that_fails_later_is_still_the_interrupt(tmp_path, monkeypatch, capsys):
    from jumpbot_pin.jump import run

    def swallow_then_fail(*args, **kwargs):  # as trimesh's imports do: catch it, fail later on a placeholder
        try:
            signal.raise_signal(signal.SIGINT)
        except BaseException:  # noqa: BLE001
            pass
        raise TypeError("unsupported operand type(s) for |: 'ExceptionWrapper' and 'NoneType'")

    monkeypatch.setattr(run, "simulate", swallow_then_fail)
    assert main(QUICK + ["--out", str(tmp_path / "out")]) == 130
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "interrupted" in err and not (tmp_path / "out").exists()


def test_ctrl_c_during_a_solve_is_an_interrupt_not_an_infeasible_jump(tmp_path, monkeypatch, capsys):
    from jumpbot_pin.errors import OptimizationError
    from jumpbot_pin.jump import optimal

    def stopped(*args, **kwargs):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass
        raise OptimizationError("no height jump meets the constraints", "User_Requested_Stop", 3, 1.0)

    monkeypatch.setattr(optimal, "run_optimal_jump", stopped)
    out = tmp_path / "opt"
    assert main(["optimize", "--nodes", "4", "4", "4", "--quiet", "--out", str(out)]) == 130
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "interrupted" in err and not out.exists()


def test_the_guard_is_removed_after_main(tmp_path):
    handler = signal.getsignal(signal.SIGINT)
    main(QUICK + ["--out", str(tmp_path / "out")])
    assert signal.getsignal(signal.SIGINT) is handler


def _interrupted_runs(tmp_path, command: list[str], delays) -> None:
    """Run ``jumpbot COMMAND --out tmp/out`` over a previous output and send SIGINT ``delay`` s after it
    takes its folder (its lock file appears), for each delay: exit 130, one line, the folder unchanged."""
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    before = _tree(out)
    argv = [sys.executable, "-m", "jumpbot_pin", *command, "--out", str(out)]
    for delay in delays:
        process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while not (tmp_path / ".out.lock").exists() and process.poll() is None:
            assert time.monotonic() < deadline, "the command never took its folder"
            time.sleep(0.005)
        time.sleep(delay)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=120)
        assert process.returncode == 130, (delay, err)
        assert err.strip().splitlines() == ["jumpbot: interrupted; the output folder is as it was"], err
        assert _tree(out) == before, delay
    assert _hidden(tmp_path) == []


@pytest.mark.slow
def test_ctrl_c_at_any_moment_of_a_jump_is_one_line_and_exit_130(tmp_path):
    """SIGINT from the moment the command holds its folder to well into the run (Pinocchio's import)."""
    command = ["jump", "--engine", "python", "--t-final", "30", "--no-plots", "--progress", "off", "--quiet"]
    _interrupted_runs(tmp_path, command, (0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.2, 2.0))


@pytest.mark.slow
def test_ctrl_c_during_a_real_solve_is_one_line_exit_130_and_the_folder_kept(tmp_path):
    """SIGINT 1 s and 3 s into ``jumpbot optimize`` (IPOPT catches it): 130, one line, nothing changed."""
    pytest.importorskip("casadi")
    command = ["optimize", "--actuator", "ideal", "--nodes", "8", "6", "6", "--no-plots", "--no-compare"]
    _interrupted_runs(tmp_path, command + ["--quiet"], (1.0, 3.0))


# -- found by review: a marked folder the user added to, the lock path, subfolders, damaged swaps --------
def test_a_marked_folder_the_user_added_files_to_is_theirs(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    (out / "thesis_notes.txt").write_text("mine")
    (out / "mydata").mkdir()
    (out / "mydata" / "x.csv").write_text("1,2\n")
    before = _tree(out)
    assert main(QUICK + ["--out", str(out)]) == 1  # was: replaced whole, the notes and data gone
    assert "not a jumpbot output" in capsys.readouterr().err
    assert _tree(out) == before


def test_the_marker_lists_the_files_of_its_run(tmp_path):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    marker = json.loads((out / MARKER).read_text())
    assert sorted(marker["files"]) == sorted(p.name for p in out.iterdir() if p.name != MARKER)


@pytest.mark.parametrize("what", ["link", "user file"])
def test_a_lock_path_that_is_not_ours_is_never_written(tmp_path, capsys, what):
    precious = tmp_path / "precious.txt"
    precious.write_text("my words\n")
    lock = tmp_path / ".out.lock"
    if what == "link":
        lock.symlink_to(precious)
    else:
        lock.write_text("my own notes, not a lock\n")
    assert main(QUICK + ["--out", str(tmp_path / "out")]) == 1  # was: the pid written into precious.txt
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert precious.read_text() == "my words\n"
    assert lock.is_symlink() if what == "link" else lock.read_text() == "my own notes, not a lock\n"
    assert not (tmp_path / "out").exists()


def test_html_in_a_subfolder_of_the_output_is_refused_before_anything_is_made(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out), "--html", str(out / "sub" / "a.html")]) == 1
    assert "right in it" in capsys.readouterr().err
    assert not out.exists() and _hidden(tmp_path) == []  # was: out/sub made, the run failing after it


def test_a_failed_swap_back_never_removes_the_users_folder(tmp_path, monkeypatch):
    from jumpbot_pin.output import run_folder

    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    calls = []
    real = run_folder._exchange

    def exchange(a, b):
        calls.append((a, b))
        if len(calls) == 1:
            real(a, b)
            (a / "added-by-user").write_text("mine")  # the folder we swapped out changes right then
            return True
        raise OSError(2, "No such file or directory", str(b))  # and the swap back fails

    monkeypatch.setattr(run_folder, "_exchange", exchange)
    with OutputFolder(out) as folder:
        (folder.path / "summary.json").write_text("{}")
        with pytest.raises(OutputFolderError, match="it is now at"):
            folder.commit()
        moved = calls[0][0]
    assert (moved / "added-by-user").read_text() == "mine"  # kept where it is, named in the message


def test_the_two_rename_fallback_checks_the_folder_again(tmp_path, monkeypatch):
    from jumpbot_pin.output import run_folder

    out = tmp_path / "out"
    assert main(QUICK + ["--out", str(out)]) == 0
    monkeypatch.setattr(run_folder, "_exchange", lambda a, b: False)
    real_rename = os.rename

    def rename(src, dst):
        real_rename(src, dst)
        if str(dst).endswith("/set"):
            (dst / "added-by-user").write_text("mine")  # it changes between the check and the move

    monkeypatch.setattr(run_folder.os, "rename", rename)
    with OutputFolder(out) as folder:
        (folder.path / "summary.json").write_text("{}")
        with pytest.raises(OutputFolderError, match="changed during the run"):
            folder.commit()
    monkeypatch.setattr(run_folder.os, "rename", real_rename)
    assert (out / "added-by-user").read_text() == "mine" and (out / "summary.json").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".out.old")] == []


def test_a_swallowed_ctrl_c_in_a_command_without_a_folder_is_exit_130(monkeypatch, capsys):
    from jumpbot_pin.output import model_summary

    real = model_summary.model_summary

    def swallow_then_answer(robot):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass
        return real(robot)

    monkeypatch.setattr(model_summary, "model_summary", swallow_then_answer)
    assert main(["model"]) == 130  # was 0
    assert "interrupted" in capsys.readouterr().err


def test_a_process_started_with_ctrl_c_ignored_keeps_ignoring_it():
    from jumpbot_pin.interrupt import InterruptGuard

    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with InterruptGuard() as guard:
            assert not guard.installed and signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
