"""Running many independent trials on Dask: a LocalCluster by default, an existing scheduler on request.

:func:`run_study` sends ``task(spec, sample_id)`` for every missing id to Dask workers (one thread each:
the simulation holds the GIL), streams the rows to Parquet parts as they finish (every ``flush_rows`` rows
or ``flush_seconds``), and returns the whole table. The task is a module-level function of plain data, so
the rows do not depend on which worker ran which id, nor on how many there were: the same spec gives a
bit-identical table (:func:`~jumpbot_pin.robustness.table.table_digest`) serially, on a LocalCluster or on a
remote cluster. ``resume=True`` runs only the ids whose rows are not on disk yet.

    workers = 0          in this process, no Dask (the reference; tests, replays)
    workers = n          a LocalCluster of n worker processes on this machine (default: the CPU count)
    scheduler = address  an existing cluster (``tcp://HOST:PORT``); its workers need this package installed
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from ..errors import InvalidArgumentError, JumpbotError
from .table import done_ids, read_rows, write_part, write_study_file

__all__ = ["EngineUnavailableError", "StudyError", "StudyRun", "run_study", "DASK_VERSION", "PYARROW_VERSION"]

#: the versions the project pins (a scheduler and its workers must run the same Dask)
DASK_VERSION = "2026.8.0"
PYARROW_VERSION = "25.0.1"


class EngineUnavailableError(JumpbotError):
    """Dask or pyarrow is not installed: ``pip install 'jumpbot-pin[robustness]'``.

    Attributes:
        package: the missing package.
    """

    def __init__(self, package: str) -> None:
        self.package = package
        super().__init__(
            f"{package} is not installed: install the extra (pip install 'jumpbot-pin[robustness]')"
        )


class StudyError(JumpbotError):
    """A study could not run (the cluster, not a trial: a failed trial is a row).

    Attributes:
        reason: what went wrong. done: rows on disk when it stopped.
    """

    def __init__(self, reason: str, done: int) -> None:
        self.reason, self.done = reason, done
        super().__init__(f"the study stopped: {reason} ({done} rows are on disk; --resume finishes it)")


@dataclass(frozen=True)
class StudyRun:
    """A finished study.

    Attributes:
        rows: every row, sorted by sample_id. ran: how many trials this call ran (the rest were on disk).
        wall_time: s of this call. workers: how many workers ran it (0: in this process).
    """

    rows: list[dict]
    ran: int
    wall_time: float
    workers: int

    @property
    def rate(self) -> float:
        """Trials per minute of this call."""
        return 60.0 * self.ran / self.wall_time if self.wall_time > 0 else float("nan")


def _task_name(task: Callable) -> str:
    name = f"{task.__module__}:{task.__qualname__}"
    module = importlib.import_module(task.__module__)
    if getattr(module, task.__qualname__, None) is not task:
        raise InvalidArgumentError("task", "a study's task must be a module-level function", name)
    return name


def _distributed():
    try:
        import distributed
    except ImportError:
        raise EngineUnavailableError("dask.distributed") from None
    return distributed


def run_study(
    task: Callable[[dict, int], dict],
    spec: dict,
    sample_ids: Iterable[int],
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = False,
    flush_rows: int = 10,
    flush_seconds: float = 5.0,
) -> StudyRun:
    """Run ``task(spec, i)`` for every id into the study folder ``out`` (see the module docstring).

    Raises:
        InvalidArgumentError: bad options, or ``out`` holds rows of another study / rows without ``resume``.
        EngineUnavailableError: Dask or pyarrow is missing.
        StudyError: the cluster failed (the rows so far stay on disk).
    """
    ids = sorted({int(i) for i in sample_ids})
    if not ids or ids[0] < 0:
        raise InvalidArgumentError("sample_ids", "expected at least one non-negative id", ids[:3])
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise InvalidArgumentError("workers", "expected a whole number ≥ 0", workers)
    if scheduler is not None and workers is not None:
        raise InvalidArgumentError(
            "workers", "give either a scheduler address or a number of workers", workers
        )
    description = {"task": _task_name(task), "spec": spec}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done = done_ids(out)
    if done and not resume:
        raise InvalidArgumentError(
            "out", f"{out} already holds {len(done)} rows: --resume, or a new folder", str(out)
        )
    write_study_file(out, description)
    todo = [i for i in ids if i not in done]
    start = time.perf_counter()
    buffer: list[dict] = []
    last_flush = time.monotonic()
    bar = None

    def open_bar() -> None:  # once the trials can run (not before a cluster has answered)
        nonlocal bar
        if progress:
            from tqdm import tqdm

            done = len(ids) - len(todo)
            bar = tqdm(total=len(ids), initial=done, unit="trial", file=sys.stderr, leave=False)

    def take(row: dict) -> None:
        nonlocal last_flush
        buffer.append(row)
        if bar is not None:
            bar.update(1)
        if len(buffer) >= flush_rows or time.monotonic() - last_flush >= flush_seconds:
            write_part(out, buffer)
            buffer.clear()
            last_flush = time.monotonic()

    used = 0
    try:
        if todo and workers == 0 and scheduler is None:
            open_bar()
            for i in todo:
                take(task(spec, i))
        elif todo:
            used = _run_on_dask(task, spec, todo, take, workers, scheduler, open_bar)
    except (StudyError, KeyboardInterrupt):
        raise
    except Exception as exc:  # a trial raised (a bug, not a failed jump): the rows so far stay on disk
        write_part(out, buffer)
        buffer.clear()
        raise StudyError(f"a trial raised {type(exc).__name__}: {exc}", len(done_ids(out))) from exc
    finally:
        write_part(out, buffer)
        if bar is not None:
            bar.close()
    wanted = set(ids)
    rows = [r for r in read_rows(out) if r["sample_id"] in wanted]
    return StudyRun(rows=rows, ran=len(todo), wall_time=time.perf_counter() - start, workers=used)


def _run_on_dask(task, spec, todo, take, workers, scheduler, started) -> int:
    distributed = _distributed()
    cluster = None
    try:
        if scheduler is None:
            n = workers or os.cpu_count() or 1
            cluster = distributed.LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
            )
            client = distributed.Client(cluster)
        else:
            client = distributed.Client(scheduler, timeout="10s")
    except OSError as exc:
        if cluster is not None:
            cluster.close()
        raise StudyError(f"no Dask cluster at {scheduler or 'a LocalCluster'} ({exc})", 0) from None
    try:
        used = len(client.scheduler_info(n_workers=-1)["workers"])
        started()
        tag = hashlib.sha256(json.dumps([_task_name(task), spec], sort_keys=True).encode()).hexdigest()[:12]
        keys = [f"trial-{tag}-{i}" for i in todo]  # unique to this study: a cluster never mixes two studies
        futures = client.map(task, [spec] * len(todo), todo, key=keys, pure=False)
        for future in distributed.as_completed(futures):
            take(future.result())
            future.release()
        return used
    except distributed.client.FutureCancelledError as exc:  # pragma: no cover - cluster died
        raise StudyError(str(exc), 0) from None
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
