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

Bounds, checked before anything runs: at most :data:`MAX_TRIALS` ids (each below 2**63, Parquet's int64),
at most :func:`max_workers` LocalCluster processes (:data:`MAX_WORKERS_PER_CPU` per core: the trials are
CPU-bound, more processes only cost memory and start-up). ``out`` must be a real folder (not a symbolic
link, not a file) that is empty or holds a study (``study.json``): a study never mixes its parts into a
folder that is not its own, and never deletes anything.

Ctrl-C (SIGINT) stops a study cleanly: the LocalCluster's processes are started with SIGINT ignored (a
terminal sends it to the whole process group; the driver alone decides), the rows so far are written, the
cluster is closed with Dask's loggers silenced, and :class:`StudyInterrupted` (a KeyboardInterrupt) says how
many rows are on disk.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import operator
import os
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from ..errors import InvalidArgumentError, JumpbotError
from ..interrupt import sigint_ignored
from .table import (
    STUDY_FILE,
    done_ids,
    read_rows,
    read_study_file,
    study_digest,
    write_part,
    write_study_file,
)

__all__ = [
    "DASK_VERSION",
    "MAX_TRIALS",
    "MAX_WORKERS_PER_CPU",
    "PYARROW_VERSION",
    "EngineUnavailableError",
    "StudyError",
    "StudyInterrupted",
    "StudyRun",
    "check_study_folder",
    "max_workers",
    "run_study",
]

#: the versions the project pins (a scheduler and its workers must run the same Dask)
DASK_VERSION = "2026.8.0"
PYARROW_VERSION = "25.0.1"

#: the most trials one study runs (1,000,000: a 0.1 % resolution on a success rate; at ~80 trials/min on two
#: cores that is already 8 days — a bigger study is a typo, and its id list alone would fill the memory)
MAX_TRIALS = 1_000_000
#: the LocalCluster's process cap per CPU core (CPU-bound trials: more processes than cores gain nothing)
MAX_WORKERS_PER_CPU = 4
#: sample ids are Parquet int64s
_MAX_ID = 2**63 - 1
#: the loggers of Dask's shutdown chatter (closed comms, lost workers) silenced while a study stops
_DASK_LOGGERS = ("distributed", "dask", "tornado", "asyncio")


def max_workers() -> int:
    """The most LocalCluster worker processes on this machine: :data:`MAX_WORKERS_PER_CPU` per core."""
    count = getattr(os, "process_cpu_count", os.cpu_count)() or 1
    return MAX_WORKERS_PER_CPU * count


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


class StudyInterrupted(KeyboardInterrupt):
    """The study was interrupted (Ctrl-C); the rows so far are on disk and ``resume=True`` finishes it.

    A :class:`KeyboardInterrupt`, so code that stops on Ctrl-C still does.

    Attributes:
        done: rows of the study on disk. folder: the study's folder.
    """

    def __init__(self, done: int, folder: str) -> None:
        self.done, self.folder = done, folder
        super().__init__(f"interrupted; {done} trials kept in {folder}; --resume to finish")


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
        InvalidArgumentError: bad options (more than :data:`MAX_TRIALS` ids, more than :func:`max_workers`),
            ``out`` is not a study folder (:func:`check_study_folder`), holds another study, or rows without
            ``resume``.
        StudyFileError: a file of ``out`` is unreadable or a part of another study (named).
        EngineUnavailableError: Dask or pyarrow is missing.
        StudyError: the cluster failed (the rows so far stay on disk).
        StudyInterrupted: Ctrl-C (the rows so far stay on disk).
    """
    ids = _sample_ids(sample_ids)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise InvalidArgumentError("workers", "expected a whole number ≥ 0", workers)
    if workers is not None and workers > max_workers():
        raise InvalidArgumentError(
            "workers",
            f"at most {max_workers()} worker processes on this machine ({MAX_WORKERS_PER_CPU} per CPU core), "
            f"got {workers}",
            workers,
        )
    if scheduler is not None and workers is not None:
        raise InvalidArgumentError(
            "workers", "give either a scheduler address or a number of workers", workers
        )
    description = {"task": _task_name(task), "spec": spec}
    identity = study_digest(description)
    out = Path(out)
    check_study_folder(out)
    out.mkdir(parents=True, exist_ok=True)
    if read_study_file(out) is not None:
        write_study_file(out, description)  # checks it is this study before its parts are read
    done = done_ids(out, identity)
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
            write_part(out, buffer, identity)
            buffer.clear()
            last_flush = time.monotonic()

    used = 0
    try:
        if todo and workers == 0 and scheduler is None:
            open_bar()
            for i in todo:
                take(task(spec, i))
        elif todo:
            used = _run_on_dask(task, spec, todo, take, workers, scheduler, open_bar, identity)
    except KeyboardInterrupt:
        write_part(out, buffer, identity)
        buffer.clear()
        raise StudyInterrupted(len(done_ids(out, identity)), str(out)) from None
    except StudyError:
        raise
    except Exception as exc:  # a trial raised (a bug, not a failed jump): the rows so far stay on disk
        write_part(out, buffer, identity)
        buffer.clear()
        raise StudyError(f"a trial raised {type(exc).__name__}: {exc}", len(done_ids(out, identity))) from exc
    finally:
        write_part(out, buffer, identity)
        if bar is not None:
            bar.close()
    wanted = set(ids)
    rows = [r for r in read_rows(out, identity) if r["sample_id"] in wanted]
    return StudyRun(rows=rows, ran=len(todo), wall_time=time.perf_counter() - start, workers=used)


def _sample_ids(sample_ids: Iterable[int]) -> list[int]:
    """The ids, sorted and distinct, checked without ever holding more than :data:`MAX_TRIALS` + 1."""
    ids: set[int] = set()
    for i in sample_ids:
        try:
            number = None if isinstance(i, bool) else operator.index(i)  # int, numpy integers
        except TypeError:
            number = None
        if number is None or not 0 <= number <= _MAX_ID:
            raise InvalidArgumentError("sample_ids", f"expected whole numbers 0 … 2**63 − 1, got {i!r}", i)
        ids.add(number)
        if len(ids) > MAX_TRIALS:
            raise InvalidArgumentError(
                "sample_ids", f"a study runs at most {MAX_TRIALS:,} trials", MAX_TRIALS
            )
    if not ids:
        raise InvalidArgumentError("sample_ids", "expected at least one non-negative id", [])
    return sorted(ids)


def _our_temporary(name: str) -> bool:
    """A file a killed study may leave (written under a temporary name, never renamed): not someone else's."""
    return name == ".study.json.tmp" or (name.startswith(".part-") and name.endswith(".parquet.tmp"))


def check_study_folder(out: Path) -> None:
    """Refuse an ``out`` a study must not write into (nothing is created or deleted).

    That is: a symbolic link (to anywhere), a file, or a non-empty folder without a ``study.json``
    (someone else's folder; our own temporaries of a killed run do not count).

    Raises:
        InvalidArgumentError: of the argument "out", naming the path.
    """
    if out.is_symlink():
        raise InvalidArgumentError("out", f"{out} is a symbolic link: give the folder itself", str(out))
    if out.exists() and not out.is_dir():
        raise InvalidArgumentError("out", f"{out} is a file, not a folder", str(out))
    if out.is_dir() and not (out / STUDY_FILE).exists():
        if any(not _our_temporary(p.name) for p in out.iterdir()):
            raise InvalidArgumentError(
                "out", f"{out} is not empty and holds no study (no study.json): use a new folder", str(out)
            )


@contextlib.contextmanager
def _dask_quiet():
    """Dask's loggers above CRITICAL inside: a stopping cluster logs closed comms and lost workers."""
    loggers = [logging.getLogger(name) for name in _DASK_LOGGERS]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def _run_on_dask(task, spec, todo, take, workers, scheduler, started, identity) -> int:
    distributed = _distributed()
    cluster = None
    try:
        if scheduler is None:
            n = workers or os.cpu_count() or 1
            with sigint_ignored():  # the worker processes inherit SIG_IGN: Ctrl-C is the driver's alone
                # no dashboard, and the scheduler's own HTTP routes on a free port: its default, 8787, is
                # warned about on stderr when another process holds it
                cluster = distributed.LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                    silence_logs=40,
                )
            client = distributed.Client(cluster)
        else:
            client = distributed.Client(scheduler, timeout="10s")
    except OSError as exc:
        if cluster is not None:
            _close(cluster)
        raise StudyError(f"no Dask cluster at {scheduler or 'a LocalCluster'} ({exc})", 0) from None
    except KeyboardInterrupt:
        if cluster is not None:
            _close(cluster)
        raise
    interrupted = False
    try:
        used = len(client.scheduler_info(n_workers=-1)["workers"])
        started()
        keys = [f"trial-{identity[:12]}-{i}" for i in todo]  # unique to this study: a cluster never mixes two
        futures = client.map(task, [spec] * len(todo), todo, key=keys, pure=False)
        for future in distributed.as_completed(futures):
            take(future.result())
            future.release()
        return used
    except KeyboardInterrupt:
        interrupted = True
        raise
    except distributed.client.FutureCancelledError as exc:  # pragma: no cover - cluster died
        raise StudyError(str(exc), 0) from None
    finally:
        _close(client, quiet=interrupted)
        if cluster is not None:
            _close(cluster, quiet=interrupted)


def _close(thing, quiet: bool = True) -> None:
    """Close a Dask client or cluster.

    ``quiet`` (a study stopping): without its log chatter, and without a second Ctrl-C cutting it short.
    """
    if not quiet:
        thing.close()
        return
    with sigint_ignored(), _dask_quiet(), contextlib.suppress(Exception):
        thing.close()
