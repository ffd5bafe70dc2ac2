"""Studies on Dask: the same table serially, on a LocalCluster, on a real scheduler, and after a kill."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from jumpbot_pin.errors import InvalidArgumentError
from jumpbot_pin.robustness import TrialSpec, run_trial
from jumpbot_pin.robustness.engine import DASK_VERSION, PYARROW_VERSION, run_study
from jumpbot_pin.robustness.table import done_ids, read_rows, table_digest, write_part

pytestmark = pytest.mark.slow
SAMPLES = 20
T_FINAL = 0.5  # push-off and most of the flight: the engine's tests need rows, not landings
SPEC = TrialSpec(controller="robust", t_final=T_FINAL).to_dict()


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The reference: the 20-trial study in this process (no Dask)."""
    run = run_study(run_trial, SPEC, range(SAMPLES), tmp_path_factory.mktemp("serial"), workers=0)
    assert run.ran == SAMPLES and run.workers == 0
    return run.rows


def test_the_pinned_versions_are_installed():
    import dask
    import distributed
    import pyarrow

    # a scheduler and its workers must run the same Dask; the tables are written by this pyarrow
    assert dask.__version__ == DASK_VERSION
    assert distributed.__version__ == DASK_VERSION
    assert pyarrow.__version__ == PYARROW_VERSION


def test_the_serial_table_is_complete_and_repeatable(serial):
    assert [r["sample_id"] for r in serial] == list(range(SAMPLES))
    assert len({r["seed"] for r in serial}) == SAMPLES
    again = run_trial(SPEC, 3)
    assert table_digest([again]) == table_digest([serial[3]])
    assert all(r["error"] == "" and r["jump_height_m"] > 0.05 for r in serial)


def test_a_local_cluster_gives_the_same_table(serial, tmp_path):
    run = run_study(run_trial, SPEC, range(SAMPLES), tmp_path, workers=2)
    assert run.workers == 2 and run.ran == SAMPLES
    assert table_digest(run.rows) == table_digest(serial)
    assert len(list(tmp_path.glob("part-*.parquet"))) >= 2  # streamed in parts as the trials finished


def _start(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "dask", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(15)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(5)


def test_a_real_scheduler_and_two_workers_give_the_same_table(serial, tmp_path):
    scheduler = _start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"])
    workers = []
    try:
        address, deadline = None, time.monotonic() + 60
        while address is None and time.monotonic() < deadline:
            line = scheduler.stdout.readline()
            match = re.search(r"Scheduler at:\s+(tcp://\S+)", line)
            address = match.group(1) if match else None
        assert address, "the scheduler did not report its address"
        for _ in range(2):
            workers.append(
                _start(["worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard"])
            )
        import distributed

        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        run = run_study(run_trial, SPEC, range(SAMPLES), tmp_path, scheduler=address)
        assert run.workers == 2
        assert table_digest(run.rows) == table_digest(serial)
    finally:
        for process in [*workers, scheduler]:
            _stop(process)


def test_a_killed_study_resumes_to_the_same_table(serial, tmp_path):
    out = tmp_path / "study"
    command = [
        sys.executable, "-m", "jumpbot_pin", "robustness", "--samples", str(SAMPLES), "--controller",
        "robust", "--workers", "2", "--t-final", str(T_FINAL), "--out", str(out), "--quiet", "--no-plots",
    ]  # fmt: skip
    driver = subprocess.Popen(
        command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    folder = out / "robust"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not folder.exists() or len(done_ids(folder)) < 4):
        assert driver.poll() is None, "the study ended before it could be killed"
        time.sleep(0.2)
    os.killpg(driver.pid, signal.SIGKILL)  # the driver, its cluster and its workers, mid-study
    driver.wait(10)
    first = done_ids(folder)
    assert 4 <= len(first) < SAMPLES, "the study was not interrupted part-way"
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    rows = read_rows(folder)
    assert table_digest(rows) == table_digest(serial)


def test_parts_round_trip_exactly(tmp_path):
    rows = [
        {"sample_id": 1, "seed": 2**62 + 1, "x": 0.1 + 0.2, "nan": math.nan, "ok": True, "why": ""},
        {"sample_id": 0, "seed": 5, "x": -1e-300, "nan": 1.0, "ok": False, "why": "fell"},
    ]
    write_part(tmp_path, rows, "a-study")
    write_part(tmp_path, rows[:1], "a-study")  # a row written twice (a resumed trial) is read once
    back = read_rows(tmp_path, "a-study")
    assert [r["sample_id"] for r in back] == [0, 1]
    assert table_digest(back) == table_digest(rows)
    assert back[1]["x"] == 0.1 + 0.2 and math.isnan(back[1]["nan"])


def test_a_folder_with_rows_needs_resume_and_the_same_study(tmp_path):
    run_study(run_trial, SPEC, [0], tmp_path, workers=0)
    with pytest.raises(InvalidArgumentError, match="resume"):
        run_study(run_trial, SPEC, [0, 1], tmp_path, workers=0)
    other = TrialSpec(controller="paper", t_final=T_FINAL).to_dict()
    with pytest.raises(InvalidArgumentError, match="another study"):
        run_study(run_trial, other, [0, 1], tmp_path, workers=0, resume=True)
    run = run_study(run_trial, SPEC, [0, 1], tmp_path, workers=0, resume=True)
    assert run.ran == 1 and [r["sample_id"] for r in run.rows] == [0, 1]


def test_bad_engine_options_are_refused(tmp_path):
    with pytest.raises(InvalidArgumentError):
        run_study(run_trial, SPEC, [], tmp_path, workers=0)
    with pytest.raises(InvalidArgumentError):
        run_study(run_trial, SPEC, [0], tmp_path, workers=-1)
    with pytest.raises(InvalidArgumentError):
        run_study(lambda spec, i: {}, SPEC, [0], tmp_path / "lambda", workers=0)
    assert not (tmp_path / "lambda").exists()  # refused before any folder is made


def failing_task(spec: dict, i: int) -> dict:
    if i == 2:
        raise ValueError("boom")
    return {"sample_id": i, "x": float(i)}


def test_a_trial_that_raises_stops_the_study_with_the_rows_kept(tmp_path):
    from jumpbot_pin.robustness.engine import StudyError

    with pytest.raises(StudyError, match="ValueError: boom") as info:
        run_study(failing_task, {}, range(5), tmp_path, workers=0)
    assert info.value.done == 2
    assert [r["sample_id"] for r in read_rows(tmp_path)] == [0, 1]
