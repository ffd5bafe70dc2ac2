"""Ctrl-C on the command line: remembered even where a library swallows it, checked before any commit.

Python turns SIGINT into ``KeyboardInterrupt`` where the interpreter next runs bytecode. Code that catches
it (IPOPT's callbacks in CasADi turn it into ``User_Requested_Stop``; a C++ extension may return normally)
would let a run go on to replace its output folder and exit 0. :class:`InterruptGuard` installs its own
handler for the duration of a command: the handler records the signal, then raises ``KeyboardInterrupt`` as
Python's does. :func:`raise_if_interrupted` — called right before an output folder is committed and by the
command line's error handlers — raises ``KeyboardInterrupt`` again when a signal was recorded, so the run ends
with exit 130 and the previous outputs as they were, however the first ``KeyboardInterrupt`` was handled. A
process that was started with SIGINT ignored keeps ignoring it.
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["InterruptGuard", "raise_if_interrupted", "sigint_ignored", "was_interrupted"]

_active: list[InterruptGuard] = []


class InterruptGuard:
    """Records SIGINT while active (a context manager); does nothing outside the main thread."""

    def __init__(self) -> None:
        self.interrupted = False
        self._previous = None
        self._installed = False

    @property
    def installed(self) -> bool:
        """Whether this guard's handler is the process's SIGINT handler now."""
        return self._installed

    def _handle(self, signum, frame) -> None:
        self.interrupted = True
        raise KeyboardInterrupt

    def __enter__(self) -> InterruptGuard:
        # (a process started with SIGINT ignored — nohup, a background job — stays so)
        if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) not in (
            signal.SIG_IGN,
            None,
        ):
            self._previous = signal.signal(signal.SIGINT, self._handle)
            self._installed = True
        _active.append(self)
        return self

    def __exit__(self, *exc) -> None:
        _active.remove(self)
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False


def was_interrupted() -> bool:
    """Whether SIGINT arrived while an :class:`InterruptGuard` was active."""
    return any(guard.interrupted for guard in _active)


def raise_if_interrupted() -> None:
    """Raise ``KeyboardInterrupt`` when SIGINT arrived during the active guard, whoever caught it first."""
    if was_interrupted():
        raise KeyboardInterrupt


@contextlib.contextmanager
def sigint_ignored():
    """SIGINT ignored inside (the main thread only: elsewhere signals can neither be set nor arrive).

    For work that must finish once begun: the tear-down of our own staging files, a cluster's start whose
    worker processes inherit the disposition.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        if previous is not None:  # (None: a handler installed from C, which Python cannot put back)
            signal.signal(signal.SIGINT, previous)
