"""An output folder that is written whole or not at all, by one run at a time.

A run's files are written into a fresh staging folder beside the target (``.NAME.staging-*``); only when
every file is there does :meth:`OutputFolder.commit` swap it into place (the previous set is moved aside and
removed). A run that fails or is interrupted leaves the previous set as it was. A lock file beside the
target (``.NAME.lock``, holding the owner's process id) keeps a second run off the same folder; a lock whose
process has died is taken over. Every run has a ``run_id`` that all its files carry.

A file outside the folder (``--html elsewhere.html``) is staged beside its target and moved into place by
the same commit.
"""

from __future__ import annotations

import contextlib
import datetime
import os
import shutil
import tempfile
import uuid
from pathlib import Path

from ..errors import JumpbotError

__all__ = ["OutputFolder", "OutputFolderError", "new_run_id"]


class OutputFolderError(JumpbotError):
    """The output folder cannot be used: not writable, or another run holds it.

    Attributes:
        path: the folder or file concerned. problem: what is wrong.
    """

    def __init__(self, path: Path, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"{problem}: {path}")


def new_run_id() -> str:
    """A run id: UTC time and 8 random hex digits, e.g. ``20261216T151200Z-3f9c2a1b``."""
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%SZ")
    return f"{stamp}-{uuid.uuid4().hex[:8]}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class OutputFolder:
    """Staging, locking and the final swap of one run's output folder (a context manager).

    Args:
        target: the output folder the files end up in.
        extra: files outside ``target`` the run also writes (e.g. an HTML animation elsewhere).

    Use::

        with OutputFolder(out, extra=[html]) as folder:   # checks, locks, stages; nothing moved yet
            write(folder.path / "summary.json")             # every file into the staging folder
            write(folder.staged(html))                       # where an extra file is written
            folder.commit()                                  # all at once; without it nothing changes
    """

    def __init__(self, target: Path, extra: tuple[Path, ...] | list[Path] = ()) -> None:
        self.target = Path(target)
        self.extra = [Path(p) for p in extra]
        self.run_id = new_run_id()
        self.lock = self.target.parent / f".{self.target.name}.lock"
        self.path: Path | None = None
        self._staged_extra: dict[Path, Path] = {}
        self._locked = False

    # -- set-up ---------------------------------------------------------------------------------------
    def __enter__(self) -> OutputFolder:
        self._check_target()
        self._acquire()
        try:
            self.path = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.staging-", dir=self.target.parent))
            for path in self.extra:
                if self._inside(path):
                    continue
                fd, name = tempfile.mkstemp(prefix=f".{path.name}.staging-", dir=path.parent)
                os.close(fd)
                self._staged_extra[path] = Path(name)
        except OSError as exc:
            self._cleanup()
            raise OutputFolderError(Path(exc.filename or self.target), "cannot write there") from None
        return self

    def _check_target(self) -> None:
        parent = self.target.parent
        if self.target.exists() and not self.target.is_dir():
            raise OutputFolderError(self.target, "the output folder is a file")
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputFolderError(parent, f"cannot create the output folder ({exc.strerror})") from None
        for path in [self.target] + self.extra:
            where = path.parent
            if not where.is_dir():
                try:
                    where.mkdir(parents=True, exist_ok=True)
                except OSError as exc:
                    raise OutputFolderError(where, f"cannot create the folder ({exc.strerror})") from None
            if not os.access(where, os.W_OK):
                raise OutputFolderError(where, "the output folder is not writable")
            if path is not self.target and path.is_dir():
                raise OutputFolderError(path, "an output file is a folder")

    def _acquire(self) -> None:
        for _ in range(2):
            try:
                fd = os.open(self.lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    owner = int(self.lock.read_text().split()[0])
                except (OSError, ValueError, IndexError):
                    owner = -1
                if owner > 0 and _pid_alive(owner):
                    raise OutputFolderError(
                        self.target, f"another jumpbot run (process {owner}) is writing this output folder"
                    ) from None
                with contextlib.suppress(FileNotFoundError):
                    self.lock.unlink()  # its owner has died: take the lock over
                continue
            except OSError as exc:
                raise OutputFolderError(
                    self.lock.parent, f"cannot lock the output folder ({exc.strerror})"
                ) from None
            with os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()} {self.run_id}\n")
            self._locked = True
            return
        raise OutputFolderError(self.target, "cannot lock the output folder")

    # -- use ------------------------------------------------------------------------------------------
    def _inside(self, path: Path) -> bool:
        return path.resolve().is_relative_to(self.target.resolve())

    def staged(self, path: Path) -> Path:
        """Where to write ``path`` (a file in the target folder or one of ``extra``) until the commit."""
        path = Path(path)
        if self._inside(path):
            return self.path / path.resolve().relative_to(self.target.resolve())
        return self._staged_extra[path]

    def commit(self) -> None:
        """Move the staged set into place: the target folder, then the extra files."""
        old = None
        if self.target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.old-", dir=self.target.parent))
            os.rename(self.target, old / "set")
        os.rename(self.path, self.target)
        self.path = None
        for path, staged in self._staged_extra.items():
            os.chmod(staged, 0o644)
            os.replace(staged, path)
        self._staged_extra.clear()
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    # -- tear-down ------------------------------------------------------------------------------------
    def _cleanup(self) -> None:
        if self.path is not None:
            shutil.rmtree(self.path, ignore_errors=True)
            self.path = None
        for staged in self._staged_extra.values():
            with contextlib.suppress(FileNotFoundError):
                staged.unlink()
        self._staged_extra.clear()
        if self._locked:
            with contextlib.suppress(FileNotFoundError):
                self.lock.unlink()
            self._locked = False

    def __exit__(self, *exc) -> None:
        self._cleanup()
