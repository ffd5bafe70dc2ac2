"""The log of a hybrid simulation: samples, the ground reaction, COG, ZMP, and the event list.

:class:`SimulationResult` is a frozen dataclass of plain arrays (one row per logged instant) plus a list of
:class:`Event`; it saves to and loads from one ``.npz`` file without loss.

The file is a zip archive of ``.npy`` members, one per array, and ``_meta``: a JSON string with "format",
"events" ([time, kind, details] each), "settings" and, when given, "run_id". :meth:`SimulationResult.load`
trusts none of it: :mod:`~jumpbot_pin.simulation.result_file` checks sizes from the zip directory before
inflating anything, then every member and the metadata; any failure is a
:class:`~jumpbot_pin.errors.ResultFileError` naming the member.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidArgumentError
from .events import EVENT_KINDS, Event
from .result_file import FORMAT, read_result_file

__all__ = ["EVENT_KINDS", "Event", "SimulationResult"]


def to_json_compatible(value: Any) -> Any:
    """``value`` with mappings (event details too), numpy scalars and arrays as plain JSON values."""
    if isinstance(value, Mapping):
        return {str(k): to_json_compatible(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json_compatible(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Log of one run of :func:`~jumpbot_pin.simulation.simulate`.

    Rows: one per control sample (or log time when the controller runs continuously), one at every event
    that leaves the state unchanged, and two (just before and just after, same time stamp) at every event
    that changes the phase or the velocities (lift-off, touchdown), so an impact's jump reads off the log.

    Attributes:
        t: (N,) time, s, non-decreasing.
        phase: (N,) a :class:`~jumpbot_pin.dynamics.phase.Phase` value ("ground", "air", "flat", "heel", …).
        q: (N, 6) air coordinates (q1 tip x, q2 tip z, m; q3 … q6, rad); on the ground q1, q2: the tip.
        v: (N, 6) their rates (m/s, rad/s); v1 = v2 = 0 on the ground.
        tau: (N, 3) motor torques applied from that instant on (after clipping), N m.
        grf: (N, 2) total force of the floor on the foot (tip and heel) (Fx, Fz), N; zeros in the air.
        heel_force: (N, 2) the part of it on the heel, N (the tip's: grf − heel_force); with the foot flat
            the split of Fx is in proportion to the normal forces (only the sum is determined).
        com: (N, 2) COG (x, z), m.
        com_velocity: (N, 2) COG velocity, m/s.
        zmp: (N,) x of the zero moment point on the floor, m: the centre of the normal forces,
            (x_tip Fz_tip + x_heel Fz_heel) / (Fz_tip + Fz_heel); NaN in the air (or with no load).
        energy: (N,) kinetic + potential energy, J.
        events: list of :class:`Event`, in time order, ending with an "end" event.
        torque_clips: (3,) how many times each motor's command was clipped to ± ``torque_limit``
            (per control sample; per accepted step when the controller runs continuously).
        settings: the run's settings (control rate, tolerances, friction coefficient, …), plain values.
        run_id: the identifier given to :meth:`save` (kept in the file), or None.
    """

    t: np.ndarray
    phase: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    grf: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    zmp: np.ndarray
    energy: np.ndarray
    events: list[Event] = field(default_factory=list)
    torque_clips: np.ndarray = field(default_factory=lambda: np.zeros(3, dtype=np.int64))
    settings: dict = field(default_factory=dict)
    run_id: str | None = None
    heel_force: np.ndarray | None = None

    _ARRAYS = (
        "t",
        "phase",
        "q",
        "v",
        "tau",
        "grf",
        "com",
        "com_velocity",
        "zmp",
        "energy",
        "torque_clips",
        "heel_force",
    )

    def __post_init__(self) -> None:
        if self.heel_force is None:
            object.__setattr__(self, "heel_force", np.zeros_like(np.asarray(self.grf, dtype=float)))
        for name in self._ARRAYS:
            array = np.array(getattr(self, name))  # a private copy: the caller's arrays stay writable
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        if self.run_id is not None and not isinstance(self.run_id, str):
            raise InvalidArgumentError("run_id", "expected a string or None", self.run_id)

    # -- events -----------------------------------------------------------------------------------
    def events_of(self, kind: str) -> list[Event]:
        """All events of one kind, in time order."""
        if kind not in EVENT_KINDS:
            raise InvalidArgumentError(
                "kind", f"unknown event kind; expected one of {sorted(EVENT_KINDS)}", kind
            )
        return [event for event in self.events if event.kind == kind]

    def first_event(self, kind: str) -> Event | None:
        """The first event of one kind, or None."""
        found = self.events_of(kind)
        return found[0] if found else None

    def events_json(self) -> list[dict]:
        """The events as JSON values: ``[{"time_s": t, "kind": kind, "details": {...}}, ...]``."""
        return [
            {"time_s": float(e.time), "kind": str(e.kind), "details": to_json_compatible(e.details)}
            for e in self.events
        ]

    @property
    def end_reason(self) -> str:
        """Why the run ended: "t_final" or the kind of the event that stopped it."""
        return self.events[-1].details["reason"]

    # -- phases -----------------------------------------------------------------------------------
    def phase_intervals(self) -> list[tuple[str, float, float]]:
        """The phases in order, as (phase, t_start, t_end), s. Zero-length phases are left out."""
        intervals: list[tuple[str, float, float]] = []
        if len(self.t) == 0:
            return intervals
        start = 0
        for i in range(1, len(self.t) + 1):
            if i == len(self.t) or self.phase[i] != self.phase[start]:
                t0, t1 = float(self.t[start]), float(self.t[i - 1])
                if i < len(self.t):
                    t1 = float(self.t[i])
                if t1 > t0:
                    intervals.append((str(self.phase[start]), t0, t1))
                start = i
        return intervals

    def time_in_air(self) -> float:
        """Total time spent in the air, summed over every flight phase, s."""
        return sum(t1 - t0 for phase, t0, t1 in self.phase_intervals() if phase == "air")

    def at(self, time: float) -> int:
        """Index of the last row logged at or before ``time`` (s)."""
        return int(np.searchsorted(self.t, time, side="right") - 1)

    # -- files ------------------------------------------------------------------------------------
    def save(self, path: str | Path, *, run_id: str | None = None) -> Path:
        """Write the result to an ``.npz`` file (arrays as they are; events and settings as JSON); lossless.

        ``run_id`` (default: this result's ``run_id``) is kept in the file's metadata when not None.
        Returns the path written (numpy appends ``.npz`` if it is missing).
        """
        run_id = self.run_id if run_id is None else run_id
        if run_id is not None and not isinstance(run_id, str):
            raise InvalidArgumentError("run_id", "expected a string or None", run_id)
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        arrays = {name: np.asarray(getattr(self, name)) for name in self._ARRAYS}
        meta = {
            "format": FORMAT,
            # repr of floats round-trips exactly through JSON's number syntax
            "events": [[float(e.time), str(e.kind), to_json_compatible(e.details)] for e in self.events],
            "settings": to_json_compatible(self.settings),
        }
        if run_id is not None:
            meta["run_id"] = run_id
        np.savez(path, _meta=np.array(json.dumps(meta)), **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read a result written by :meth:`save` (or the previous release), checked as the module says.

        Raises :class:`~jumpbot_pin.errors.ResultFileError` (an InvalidArgumentError of "path") naming the
        member at fault; nothing is inflated before the zip directory's sizes are checked.
        """
        arrays, meta = read_result_file(Path(path))
        return cls(**arrays, **meta)

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        kinds = [e.kind for e in self.events]
        span = f"t = {self.t[0]:.3f} … {self.t[-1]:.3f} s" if len(self.t) else "no rows"
        return f"SimulationResult({len(self.t)} rows, {span}, events={kinds})"
