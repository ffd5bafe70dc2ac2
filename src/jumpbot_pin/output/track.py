"""The animation track of a result: the fields the viewer draws, checked, and the samples shown per frame.

A result is any object with the fields of a simulation result: ``t`` (N,) s, ``phase`` (N,) strings (the
values of :class:`~jumpbot_pin.dynamics.phase.Phase`: "ground", "air", "flat", "heel", "tip_slide",
"heel_slide", "flat_slide"), ``q`` (N, 6) air coordinates, ``com`` (N, 2) world (x, z) m, ``grf`` (N, 2)
(Fx, Fz) N (the total on the foot) and, optionally, ``heel_force`` (N, 2) N (the part on the heel; zeros when
the result has none or it is None).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..dynamics.phase import Phase
from ..errors import InvalidArgumentError

__all__ = ["PHASES", "Track"]

#: The phase values a track accepts.
PHASES = tuple(p.value for p in Phase)


@dataclass(frozen=True)
class Track:
    """The fields of a result the viewer needs, checked and copied."""

    t: np.ndarray  # (N,) s
    q: np.ndarray  # (N, 6) m, rad
    com: np.ndarray  # (N, 2) m
    grf: np.ndarray  # (N, 2) N, total on the foot
    air: np.ndarray  # (N,) bool
    phase: np.ndarray  # (N,) str, Phase values
    heel_force: np.ndarray  # (N, 2) N, the part of grf on the heel

    @classmethod
    def of(cls, result: Any) -> Track:
        """The track of ``result``; :class:`~jumpbot_pin.errors.InvalidArgumentError` if a field is bad."""
        fields = {}
        for name in ("t", "phase", "q", "com", "grf"):
            if not hasattr(result, name):
                raise InvalidArgumentError("result", f"has no field '{name}'", type(result).__name__)
            fields[name] = getattr(result, name)
        t = _finite(fields["t"], "result.t", ndim=1)
        n = t.shape[0]
        if n == 0:
            raise InvalidArgumentError("result.t", "is empty", t)
        if np.any(np.diff(t) < 0.0):
            raise InvalidArgumentError("result.t", "is not non-decreasing", t)
        q = _finite(fields["q"], "result.q", shape=(n, 6))
        com = _finite(fields["com"], "result.com", shape=(n, 2))
        grf = _finite(fields["grf"], "result.grf", shape=(n, 2))
        phase = np.asarray(fields["phase"]).astype(str)
        if phase.shape != (n,):
            raise InvalidArgumentError("result.phase", f"expected shape ({n},), got {phase.shape}", phase)
        unknown = sorted(set(phase.tolist()) - set(PHASES))
        if unknown:
            raise InvalidArgumentError(
                "result.phase", f"unknown phases {unknown} (expected one of {'/'.join(PHASES)})", phase
            )
        heel = getattr(result, "heel_force", None)
        heel = np.zeros((n, 2)) if heel is None else _finite(heel, "result.heel_force", shape=(n, 2))
        return cls(t=t, q=q, com=com, grf=grf, air=phase == "air", phase=phase, heel_force=heel)

    def frames(self, fps: float, speed: float) -> np.ndarray:
        """Sample indices shown at ``fps`` frames per second of wall time, sim time running ``speed`` × wall.

        Frame k shows the last sample at or before t0 + k·speed/fps; the last sample is always shown.
        """
        t0, t1 = float(self.t[0]), float(self.t[-1])
        count = int(math.floor((t1 - t0) * fps / speed + 1e-9)) + 1
        times = t0 + np.arange(count) * (speed / fps)
        index = np.searchsorted(self.t, times + 1e-12, side="right") - 1
        index = np.clip(index, 0, len(self.t) - 1)
        if index[-1] != len(self.t) - 1:
            index = np.append(index, len(self.t) - 1)
        return index


def _finite(value, name: str, *, ndim: int | None = None, shape: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, f"expected numbers ({exc})", value) from None
    if ndim is not None and array.ndim != ndim:
        raise InvalidArgumentError(name, f"expected a {ndim}-d array, got shape {array.shape}", value)
    if shape is not None and array.shape != shape:
        raise InvalidArgumentError(name, f"expected shape {shape}, got {array.shape}", value)
    if not np.all(np.isfinite(array)):
        raise InvalidArgumentError(name, "has non-finite entries", value)
    return array
