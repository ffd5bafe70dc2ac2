"""An output folder that is written whole or not at all, by one run at a time.

A run's files are written into a fresh staging folder beside the target (``.NAME.staging-*``); only when
every file is there does :meth:`OutputFolder.commit` swap it into place: one atomic exchange of the two
folders (Linux ``renameat2(RENAME_EXCHANGE)``), after which the previous set, now in the staging path, is
removed. Where the exchange is not available the previous set is renamed aside and put back if the second
rename fails. A run that fails or is interrupted leaves the previous set as it was.

A second run on the same folder is kept off by an exclusive ``flock`` on a lock file beside the target
(``.NAME.lock``, holding the owner's process id for the message); the kernel releases it when its process
ends, however it ends. Every run has a ``run_id`` that all its files carry.

A file outside the folder (``--html elsewhere.html``) is staged beside its target and moved into place by
the same commit.

Nothing that is not ours is destroyed. Every committed folder holds a marker, ``.jumpbot-run`` (JSON: the
program, the command and the run id); an existing target is replaced only when it is empty or one of our
outputs: it carries that marker, or (folders of release 0.3, written before the marker) it holds nothing but
regular files with the names the command writes, ``summary.json`` with a ``run_id`` among them. Anything else
— a folder of the user's, a study folder, a symbolic link, a device — is refused before the run starts, and
checked again at the swap: a folder that changed meanwhile is swapped back and refused. An extra file
(``--html``) is replaced only when it is a regular file that is empty or a page this program wrote (its
``<title>`` begins with ``jumpbot``); inside the output folder it must be an ``.html`` file whose name is none
of the run's own files. The only things ever deleted are our staging folders and, after a swap, the previous
set that the checks recognised as ours.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import datetime
import fcntl
import json
import os
import re
import shutil
import stat
import tempfile
import uuid
from pathlib import Path

from ..errors import JumpbotError
from ..interrupt import raise_if_interrupted, sigint_ignored

__all__ = ["MARKER", "OutputFolder", "OutputFolderError", "is_our_output", "new_run_id"]

#: The marker file in every output folder a run commits (JSON: program, command, run_id).
MARKER = ".jumpbot-run"

#: The files a 0.3 run of ``jump`` or ``optimize`` wrote (before the marker): such a folder is ours too.
LEGACY_OUTPUT_NAMES = frozenset(
    {
        "summary.json",
        "trajectory.npz",
        "trajectory.csv",
        "plan.npz",
        "plan.csv",
        "configurations.png",
        "com.png",
        "signals.png",
        "motors.png",
        "comparison.png",
        "jump.html",
    }
)

#: Largest marker or ``summary.json`` read to recognise a folder, bytes (ours are a few hundred bytes / kB).
_MAX_PROBE_BYTES = 1 << 20

#: What a lock file of ours holds: the owner's process id and its run id (or another text of a dead run's).
_LOCK_TEXT = re.compile(rb"\d+ \S+\n?")

#: How much of an existing HTML file is read to recognise one of our pages, bytes.
_HTML_PROBE_BYTES = 1 << 16


class OutputFolderError(JumpbotError):
    """The output folder cannot be used: not writable, or another run holds it.

    Attributes:
        path: the folder or file concerned. problem: what is wrong.
    """

    def __init__(self, path: Path, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"{problem}: {path}")


def _read_small_json(path: Path) -> object | None:
    """The JSON value of a small regular file (not followed through a link), or None."""
    try:
        if not path.is_file() or path.is_symlink() or path.stat().st_size > _MAX_PROBE_BYTES:
            return None
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None


def is_our_output(folder: Path) -> bool:
    """Whether ``folder`` is a folder this program may replace: empty, marked, or a 0.3 output.

    Marked: it holds :data:`MARKER`, a JSON object with ``"program": "jumpbot"`` and the list of ``"files"``
    the run wrote, and nothing else — every entry a regular file named in that list (a file the user added
    to one of our folders makes it the user's). A 0.3 output: only regular files, every name in
    :data:`LEGACY_OUTPUT_NAMES`, and a ``summary.json`` object carrying a ``run_id``. A symbolic link is never
    ours (replacing it would replace the link, not what it points at).
    """
    folder = Path(folder)
    if folder.is_symlink() or not folder.is_dir():
        return False
    try:
        entries = list(folder.iterdir())
    except OSError:
        return False
    if not entries:
        return True
    if any(p.is_symlink() or not p.is_file() for p in entries):
        return False
    names = {p.name for p in entries}
    marker = _read_small_json(folder / MARKER)
    if isinstance(marker, dict) and marker.get("program") == "jumpbot":
        files = marker.get("files")
        return isinstance(files, list) and names <= {MARKER, *(f for f in files if isinstance(f, str))}
    if not names <= LEGACY_OUTPUT_NAMES or "summary.json" not in names:
        return False
    summary = _read_small_json(folder / "summary.json")
    return isinstance(summary, dict) and isinstance(summary.get("run_id"), str)


def _is_our_page(path: Path) -> bool:
    """Whether an existing file may be replaced by an HTML page: an empty regular file or one of ours."""
    try:
        if path.stat().st_size == 0:
            return True
        with open(path, "rb") as handle:
            head = handle.read(_HTML_PROBE_BYTES)
    except OSError:
        return False
    return b"<title>jumpbot " in head


def new_run_id() -> str:
    """A run id: UTC time and 8 random hex digits, e.g. ``20261216T151200Z-3f9c2a1b``."""
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%SZ")
    return f"{stamp}-{uuid.uuid4().hex[:8]}"


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2); False where the system cannot."""
    libc_name = ctypes.util.find_library("c")
    renameat2 = getattr(ctypes.CDLL(libc_name, use_errno=True), "renameat2", None) if libc_name else None
    if renameat2 is None:
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    errno = ctypes.get_errno()
    if errno in (38, 22, 95):  # ENOSYS, EINVAL, EOPNOTSUPP: not on this kernel or file system
        return False
    raise OSError(errno, os.strerror(errno), str(b))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class OutputFolder:
    """Staging, locking and the final swap of one run's output folder (a context manager).

    Args:
        target: the output folder the files end up in.
        extra: further files the run writes (an HTML animation), outside ``target`` or inside it.
        command: the command writing the folder, recorded in its marker (``"jump"``, ``"optimize"``).
        reserved: names of the files the run writes into ``target`` (an ``extra`` file inside it may not
            take one of them).

    Use::

        with OutputFolder(out, extra=[html]) as folder:   # checks, locks, stages; nothing moved yet
            write(folder.path / "summary.json")             # every file into the staging folder
            write(folder.staged(html))                       # where an extra file is written
            folder.commit()                                  # all at once; without it nothing changes
    """

    def __init__(
        self,
        target: Path,
        extra: tuple[Path, ...] | list[Path] = (),
        command: str = "jump",
        reserved: frozenset[str] | set[str] | tuple[str, ...] = LEGACY_OUTPUT_NAMES - {"jump.html"},
    ) -> None:
        self.target = Path(target)
        self.extra = [Path(p) for p in extra]
        self.command = command
        self.reserved = frozenset(reserved) | {MARKER}
        self.run_id = new_run_id()
        self.lock = self.target.parent / f".{self.target.name}.lock"
        self.path: Path | None = None
        self._staged_extra: dict[Path, Path] = {}
        self._lock_fd: int | None = None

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
        except BaseException:  # Ctrl-C in the set-up: no staging folder or lock left behind
            self._cleanup()
            raise
        return self

    def _check_target(self) -> None:
        target = self.target.resolve()
        parent = self.target.parent
        if self.target.is_symlink():
            raise OutputFolderError(
                self.target, "the output folder is a symbolic link (give the folder itself)"
            )
        if self.target.exists() and not self.target.is_dir():
            kind = "a file" if self.target.is_file() else "not a folder (a device, pipe or socket)"
            raise OutputFolderError(self.target, f"the output folder is {kind}")
        if self.target.is_dir() and not is_our_output(self.target):
            raise OutputFolderError(
                self.target,
                "the output folder exists and is not a jumpbot output (it holds files no jumpbot run "
                f"wrote, or no {MARKER}); nothing was changed: give a new or empty folder",
            )
        if target == Path(target.anchor) or Path.cwd().resolve().is_relative_to(target):
            raise OutputFolderError(
                self.target, "the output folder may not be the working folder, one above it or the root"
            )
        for path in self.extra:
            if path.resolve() == target or path.resolve() in target.parents:
                raise OutputFolderError(path, "an output file would replace the output folder")
            self._check_extra(path, target)
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputFolderError(parent, f"cannot create the output folder ({exc.strerror})") from None
        for path in [self.target] + self.extra:
            if path is not self.target and self._inside(path):
                continue  # written into the staging folder (checked above)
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

    def _check_extra(self, path: Path, target: Path) -> None:
        """Refuse an extra file that would clash with the run's own files or replace what is not ours."""
        if path.resolve().is_relative_to(target):
            inside = path.resolve().relative_to(target)
            if len(inside.parts) != 1:  # (a subfolder would be made before the run, and is not staged)
                raise OutputFolderError(path, "an output file inside the output folder must be right in it")
            if inside.name in self.reserved or path.suffix.lower() not in (".html", ".htm"):
                raise OutputFolderError(
                    path,
                    "an output file inside the output folder must be a new .html file, not one of the run's",
                )
            return  # inside the folder: whatever was there is part of our previous set
        if path.is_symlink():
            raise OutputFolderError(path, "the output file is a symbolic link (give the file itself)")
        if not path.exists():
            return
        mode = path.stat().st_mode
        if stat.S_ISDIR(mode):
            raise OutputFolderError(path, "an output file is a folder")
        if not stat.S_ISREG(mode):
            raise OutputFolderError(
                path, "the output file exists and is not a regular file (a device, pipe or socket)"
            )
        if not _is_our_page(path):
            raise OutputFolderError(
                path, "the output file exists and is not a page jumpbot wrote; nothing was changed"
            )

    def _acquire(self) -> None:
        """Take the exclusive lock on ``.NAME.lock`` (refuse when another live run holds it)."""
        while True:
            try:
                # never through a link: a link at the lock's path would make us write into its target
                fd = os.open(self.lock, os.O_CREAT | os.O_RDWR | os.O_NOFOLLOW, 0o644)
            except OSError as exc:
                raise OutputFolderError(
                    self.lock.parent, f"cannot lock the output folder ({exc.strerror})"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = os.read(fd, 100).decode("utf-8", "replace").split()[:1]
                os.close(fd)
                who = f"process {owner[0]}" if owner else "another process"
                raise OutputFolderError(
                    self.target, f"another jumpbot run ({who}) is writing this output folder"
                ) from None
            try:  # the lock file we hold must still be the one at the path (not unlinked by its last owner)
                same = os.fstat(fd).st_ino == os.stat(self.lock).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        try:
            info = os.fstat(fd)
            held = os.read(fd, 200)
            if not stat.S_ISREG(info.st_mode) or (held and not _LOCK_TEXT.fullmatch(held)):
                raise OutputFolderError(
                    self.lock, "a file that is not jumpbot's lock is in the way; nothing was changed"
                )
            os.ftruncate(fd, 0)
            os.lseek(fd, 0, os.SEEK_SET)
            os.write(fd, f"{os.getpid()} {self.run_id}\n".encode())
        except BaseException as exc:
            os.close(fd)  # (the file stays: it was there before us, or is empty and harmless)
            if isinstance(exc, OSError):
                problem = f"cannot lock the output folder ({exc.strerror})"
                raise OutputFolderError(self.lock, problem) from None
            raise
        self._lock_fd = fd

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
        """Move the staged set into place: the target folder (one exchange), then the extra files.

        Raises KeyboardInterrupt, changing nothing, when Ctrl-C arrived during the run (see
        :mod:`jumpbot_pin.interrupt`: a library may have swallowed the first one).
        """
        raise_if_interrupted()
        mask = _umask()
        files = sorted(p.name for p in self.path.iterdir() if p.name != MARKER)
        marker = {"program": "jumpbot", "command": self.command, "run_id": self.run_id, "files": files}
        (self.path / MARKER).write_text(json.dumps(marker) + "\n", encoding="utf-8")
        os.chmod(self.path, 0o777 & ~mask)  # mkdtemp made it 0700
        staging = self.path
        for path in self.extra:  # checked again: a file may have appeared since the start
            if not self._inside(path):
                self._check_extra(path, self.target.resolve())
        if not self.target.exists() and not self.target.is_symlink():
            os.rename(staging, self.target)
            self.path = None
        elif not is_our_output(self.target):  # it changed during the run: leave it as it is
            raise OutputFolderError(
                self.target,
                "the output folder changed during the run and is no jumpbot output; nothing was changed",
            )
        elif _exchange(staging, self.target):
            if not is_our_output(staging):  # what we swapped out changed after the check: put it back
                try:
                    _exchange(staging, self.target)
                except BaseException:
                    self.path = None  # the staging path holds the user's folder now: never remove it
                    raise OutputFolderError(
                        self.target, f"the output folder changed during the run; it is now at {staging}"
                    ) from None
                raise OutputFolderError(
                    self.target, "the output folder changed during the run; nothing was changed"
                )
            # the previous set (ours) is now at the staging path, removed by the tear-down
        else:
            aside = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.old-", dir=self.target.parent))
            os.rename(self.target, aside / "set")
            if not is_our_output(aside / "set"):  # it changed after the check: put it back, untouched
                os.rename(aside / "set", self.target)
                os.rmdir(aside)
                raise OutputFolderError(
                    self.target, "the output folder changed during the run; nothing was changed"
                )
            try:
                os.rename(staging, self.target)
            except BaseException:
                os.rename(aside / "set", self.target)  # put the previous set back
                os.rmdir(aside)
                raise
            shutil.rmtree(aside, ignore_errors=True)  # the new set is in place: the previous (ours) can go
            self.path = None
        for path, staged in self._staged_extra.items():
            os.chmod(staged, 0o666 & ~mask)
            os.replace(staged, path)
        self._staged_extra.clear()

    # -- tear-down ------------------------------------------------------------------------------------
    def _cleanup(self) -> None:
        with sigint_ignored():
            self._remove_ours()

    def _remove_ours(self) -> None:
        if self.path is not None:
            shutil.rmtree(self.path, ignore_errors=True)
            self.path = None
        for staged in self._staged_extra.values():
            with contextlib.suppress(FileNotFoundError):
                staged.unlink()
        self._staged_extra.clear()
        if self._lock_fd is not None:
            with contextlib.suppress(FileNotFoundError):
                self.lock.unlink()  # while still held: a run waiting on the old file sees it is gone
            os.close(self._lock_fd)
            self._lock_fd = None

    def __exit__(self, *exc) -> None:
        self._cleanup()
