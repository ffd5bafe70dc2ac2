"""The log of a hybrid simulation: samples, the ground reaction, COG, ZMP, and the event list.

:class:`SimulationResult` is a frozen dataclass of plain arrays (one row per logged instant) plus a list of
:class:`Event`; it saves to and loads from one ``.npz`` file without loss.

The file is a zip archive of ``.npy`` members, one per array, and ``_meta``: a JSON string with "format",
"events" ([time, kind, details] each), "settings" and, when given, "run_id". :meth:`SimulationResult.load`
trusts none of it. Checked, in order: a plain zip of exactly these ``.npy`` members (stored or deflated),
their sizes as the zip directory declares them against :data:`MAX_RESULT_BYTES`, :data:`MAX_META_BYTES`
and :data:`MAX_COMPRESSION_RATIO` (before anything is inflated); each ``.npy`` header's dtype (floats
float64, ``phase`` unicode, ``torque_clips`` integer; no objects) and shape ((N,), (N, 6), (N, 3), (N, 2),
N = len(t); ``torque_clips`` (3,)); t finite and non-decreasing, known phases; the metadata's format, its
events (in time order, finite times, known kinds, details of the right fields and types), settings (an
object), run_id (a string), nested at most :data:`MAX_JSON_DEPTH` deep. Any failure is a
:class:`~jumpbot_pin.errors.ResultFileError` naming the member.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import stat
import struct
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import is_real
from ..dynamics.jumpbot import Phase
from ..errors import InvalidArgumentError, ResultFileError
from .events import EVENT_KINDS, Event, EventKind, details_from_json

__all__ = ["EVENT_KINDS", "Event", "SimulationResult"]
__all__ += ["MAX_COMPRESSION_RATIO", "MAX_JSON_DEPTH", "MAX_META_BYTES", "MAX_RESULT_BYTES"]

_FORMAT = "jumpbot-simulation-1"

#: Largest total size of a result file's members once inflated, bytes, as declared by the zip directory
#: (checked before anything is read; a run of ``MAX_LOG_ROWS`` rows saves to about 410 MiB).
MAX_RESULT_BYTES = 512 * 2**20
#: Largest size of the ``_meta`` member (JSON text, 4 bytes a character), bytes: about 100 000 events.
MAX_META_BYTES = 64 * 2**20
#: Largest ratio of a member's inflated to compressed size. Deflate cannot exceed about 1032:1, so a
#: directory that declares more does not describe its data (the bound on the total is the bomb's limit).
MAX_COMPRESSION_RATIO = 1100
#: Deepest nesting of JSON arrays and objects in ``_meta``.
MAX_JSON_DEPTH = 32

#: the members of a file in reading order, with their shapes after the row count N = len(t), or whole
_MEMBERS = {"t": None, "phase": (), "q": (6,), "v": (6,), "tau": (3,), "grf": (2,), "com": (2,)}
_MEMBERS |= {"com_velocity": (2,), "zmp": (), "energy": (), "torque_clips": (3,), "_meta": ()}
_WHOLE = ("t", "torque_clips", "_meta")  # t: any (N,)
_KINDS = {"phase": "U", "torque_clips": "iu", "_meta": "U"}  # the dtype kinds; the others: float64
_META_KEYS = frozenset({"format", "events", "settings", "run_id"})
_MAX_ENTRIES, _MAX_DIRECTORY_BYTES = 64, 2**20  # read from the end record before the directory is
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, struct.error)
_PHASES = [phase.value for phase in Phase]
_END_REASONS = {"t_final"} | (EVENT_KINDS - {EventKind.END.value})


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
        phase: (N,) "ground" or "air".
        q: (N, 6) air coordinates (q1 tip x, q2 tip z, m; q3 … q6, rad); on the ground q1, q2: the tip.
        v: (N, 6) their rates (m/s, rad/s); v1 = v2 = 0 on the ground.
        tau: (N, 3) motor torques applied from that instant on (after clipping), N m.
        grf: (N, 2) force of the floor on the foot tip (Fx, Fz), N; zeros in the air.
        com: (N, 2) COG (x, z), m.
        com_velocity: (N, 2) COG velocity, m/s.
        zmp: (N,) x of the zero moment point on the floor, m,
            x_zmp = x_COG − (z_COG ẍ_COG − L̇_COG / M) / (z̈_COG + g)   (L_COG counter-clockwise);
            NaN in the air.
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

    _ARRAYS = ("t", "phase", "q", "v", "tau", "grf", "com", "com_velocity", "zmp", "energy", "torque_clips")

    def __post_init__(self) -> None:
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
            "format": _FORMAT,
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
        arrays = _read_members(Path(path))
        meta = _read_meta(path, arrays.pop("_meta"))
        return cls(**_checked_arrays(path, arrays), **meta)

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        kinds = [e.kind for e in self.events]
        span = f"t = {self.t[0]:.3f} … {self.t[-1]:.3f} s" if len(self.t) else "no rows"
        return f"SimulationResult({len(self.t)} rows, {span}, events={kinds})"


# -- reading files --------------------------------------------------------------------------------------
def _short(value: Any, limit: int = 60) -> str:
    text = value if isinstance(value, BaseException) else repr(value)
    return str(text) if len(str(text)) <= limit else str(text)[: limit - 3] + "..."


def _read_members(path: Path) -> dict[str, np.ndarray]:
    """The arrays of the file at ``path``, each checked against its directory entry and .npy header."""
    member = None
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            raise ResultFileError(path, None, "not a regular file")
        with open(path, "rb") as file:
            _check_end_record(path, file)
            with zipfile.ZipFile(file) as archive:
                infos = _check_directory(path, archive)
                arrays: dict[str, np.ndarray] = {}
                for member in _MEMBERS:  # t first: its length N gives the others' shapes
                    shape = _MEMBERS[member] if member in _WHOLE else (len(arrays["t"]), *_MEMBERS[member])
                    arrays[member] = _read_member(path, archive.open(infos[member]), infos[member], shape)
    except ResultFileError:
        raise
    except (OSError, EOFError, ValueError, NotImplementedError, RecursionError, *_READ_ERRORS) as exc:
        problem = "not a zip archive" if isinstance(exc, zipfile.BadZipFile) and not member else "unreadable"
        raise ResultFileError(path, member, f"{problem} ({type(exc).__name__}: {_short(exc, 200)})") from None
    return arrays


def _check_end_record(path: Path, file) -> None:
    """Refuse archives whose end record announces more members or directory than a result can have."""
    size = file.seek(0, os.SEEK_END)
    file.seek(max(0, size - 22 - 0xFFFF))
    tail = file.read()
    at = len(tail) - 22 if tail[-22:-18] == b"PK\x05\x06" else tail.rfind(b"PK\x05\x06")
    if at < 0 or len(tail) - at < 22:
        raise ResultFileError(path, None, "not a zip archive (no end-of-directory record)")
    entries, directory = struct.unpack_from("<HI", tail, at + 10)
    if entries > _MAX_ENTRIES or directory > _MAX_DIRECTORY_BYTES:
        raise ResultFileError(path, None, f"its zip directory lists {entries} members in {directory} bytes")


def _check_directory(path: Path, archive: zipfile.ZipFile) -> dict[str, zipfile.ZipInfo]:
    """The directory entry of each member, its sizes (as declared) checked before anything is inflated."""
    infos: dict[str, zipfile.ZipInfo] = {}
    for info in archive.infolist():
        name, size, packed = info.filename.removesuffix(".npy"), info.file_size, info.compress_size
        if name not in _MEMBERS or not info.filename.endswith(".npy"):
            raise ResultFileError(path, info.filename, f"unknown member; expected {list(_MEMBERS)} (.npy)")
        problem = "appears twice" if name in infos else None
        if info.flag_bits & 0x61 or info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            problem = "encrypted, or compressed by other means than deflate"
        elif size > MAX_COMPRESSION_RATIO * max(packed, 1) or (info.compress_type == 0 and size != packed):
            problem = f"declares {size} bytes from {packed} compressed: not its data (a zip bomb?)"
        elif size > (cap := MAX_META_BYTES if name == "_meta" else MAX_RESULT_BYTES):
            problem = f"declares {size} bytes once inflated, above the cap of {cap}"
        if problem:
            raise ResultFileError(path, name, problem)
        infos[name] = info
    for name in (name for name in _MEMBERS if name not in infos):
        raise ResultFileError(path, name, "missing")
    if (total := sum(info.file_size for info in infos.values())) > MAX_RESULT_BYTES:
        problem = f"its members take {total} bytes once inflated, above MAX_RESULT_BYTES = {MAX_RESULT_BYTES}"
        raise ResultFileError(path, None, problem)
    return infos


def _read_member(path: Path, fp, info: zipfile.ZipInfo, shape: tuple | None) -> np.ndarray:
    """One member's array; its header's dtype and shape (``None``: any 1-d) checked before its data."""
    name, kinds = info.filename[:-4], _KINDS.get(info.filename[:-4], "f")
    with fp:
        version = np.lib.format.read_magic(fp)
        if version not in ((1, 0), (2, 0)):
            raise ResultFileError(path, name, f".npy format version {version} is not read")
        read_header = getattr(np.lib.format, f"read_array_header_{version[0]}_0")
        try:  # (numpy's parser of the header's Python literal raises many kinds of error)
            found, fortran, dtype = read_header(fp, max_header_size=10000)
        except (OSError, *_READ_ERRORS):
            raise
        except Exception as exc:
            raise ResultFileError(path, name, f"malformed .npy header ({_short(exc, 200)})") from None
        odd = dtype.hasobject or dtype.kind not in kinds or dtype.fields or dtype.subdtype
        if odd or (kinds == "f" and dtype.itemsize != 8):
            want = {"f": "float64", "U": "unicode", "iu": "integer"}[kinds]
            raise ResultFileError(path, name, f"dtype {dtype}, not {want} (no objects, pickles, records)")
        want = "(N,)" if shape is None else shape
        if found != shape and not (shape is None and len(found) == 1 and found[0] >= 0):
            raise ResultFileError(path, name, f"shape {found}; expected {want} (N = len(t))")
        size = math.prod(found) * dtype.itemsize
        if fp.tell() + size != info.file_size:
            raise ResultFileError(path, name, f"holds {info.file_size - fp.tell()} bytes of data, not {size}")
        data = fp.read(size)
    if dtype.kind == "U" and (np.frombuffer(data, f"{dtype.byteorder}u4") > 0x10FFFF).any():
        raise ResultFileError(path, name, "holds invalid unicode characters")
    array = np.ndarray(found, dtype, buffer=data, order="F" if fortran else "C")
    return array.astype(dtype.newbyteorder("="), copy=False)


def _checked_arrays(path: Path, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The arrays (their headers already checked) once their values are: t, phase, torque_clips."""
    t, phase, clips = arrays["t"], arrays["phase"], arrays["torque_clips"]
    if (bad := np.flatnonzero(~np.isfinite(t))).size:
        raise ResultFileError(path, "t", f"non-finite times at rows {bad[:5].tolist()}")
    if (back := np.flatnonzero(np.diff(t) < 0.0)).size:
        i = int(back[0]) + 1
        raise ResultFileError(path, "t", f"decreases at row {i} ({t[i - 1]!r} → {t[i]!r} s)")
    if (unknown := np.flatnonzero(~np.isin(phase, _PHASES))).size:
        i = int(unknown[0])
        raise ResultFileError(path, "phase", f"unknown phase {_short(str(phase[i]))} at row {i}")
    if (clips < 0).any() or (clips > np.iinfo(np.int64).max).any():
        raise ResultFileError(path, "torque_clips", f"counts {clips.tolist()} are not non-negative int64")
    arrays["torque_clips"] = clips.astype(np.int64)
    return arrays


def _too_deep(value: Any, depth: int = 0) -> bool:
    children = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
    return depth > MAX_JSON_DEPTH or any(_too_deep(child, depth + 1) for child in children)


def _read_meta(path: Path, meta: np.ndarray) -> dict[str, Any]:
    """``events``, ``settings`` and ``run_id`` from the ``_meta`` member, checked."""

    def fail(problem: str) -> ResultFileError:
        return ResultFileError(path, "_meta", problem)

    try:
        meta = json.loads(str(meta[()]))
    except (ValueError, RecursionError) as exc:
        raise fail(f"not JSON ({type(exc).__name__}: {_short(exc, 200)})") from None
    if not isinstance(meta, dict) or _too_deep(meta):
        raise fail(f"expected a JSON object nested at most {MAX_JSON_DEPTH} deep")
    if meta.get("format") != _FORMAT:
        raise fail(f"unknown result format {_short(meta.get('format'))}; expected {_FORMAT!r}")
    for key in sorted(meta.keys() - _META_KEYS):
        raise fail(f"unknown key {_short(key)}; expected {sorted(_META_KEYS)}")
    events, settings, run_id = meta.get("events"), meta.get("settings"), meta.get("run_id")
    if not isinstance(events, list) or not isinstance(settings, dict):
        raise fail("expected 'events' a list and 'settings' an object")
    if run_id is not None and not isinstance(run_id, str):
        raise fail(f"'run_id' {_short(run_id)} is not a string")
    typed = [_event(fail, i, e, events[i - 1][0] if i else -math.inf) for i, e in enumerate(events)]
    return {"events": typed, "settings": settings, "run_id": run_id}


def _event(fail, i: int, entry: Any, previous: float) -> Event:
    """Event i of the metadata's list, checked; ``previous``: the time of the one before (checked)."""
    if not isinstance(entry, list) or len(entry) != 3:
        raise fail(f"events[{i}]: expected [time, kind, details], got {_short(entry)}")
    time, kind, details = entry
    try:
        finite = is_real(time) and math.isfinite(time)
    except OverflowError:  # an int beyond float's range
        finite = False
    if not finite:
        raise fail(f"events[{i}]: time {_short(time)} is not a finite number")
    if time < previous:
        raise fail(f"events[{i}]: at t = {time!r} s, before the event before it (events are in time order)")
    if not isinstance(kind, str) or kind not in EVENT_KINDS:
        raise fail(f"events[{i}]: unknown event kind {_short(kind)}; expected one of {sorted(EVENT_KINDS)}")
    try:
        if not isinstance(details, dict):
            raise TypeError("not a JSON object")
        typed = details_from_json(kind, details)
        for f in dataclasses.fields(typed):
            if not _FIELD_TYPES.get(f.type, lambda v: False)(value := getattr(typed, f.name)):
                raise TypeError(f"{f.name} = {_short(value)} is not a {f.type}")
        if kind == EventKind.END and typed.reason not in _END_REASONS:
            raise ValueError(f"reason {_short(typed.reason)} is not 't_final' or a stopping event kind")
    except (TypeError, ValueError) as exc:
        raise fail(f"events[{i}] ({kind} at t = {time!r} s): bad details ({_short(exc, 200)})") from None
    return Event(float(time), EventKind(kind), typed)


#: a check of each annotation of the details' fields (the loader refuses fields of other types)
_FIELD_TYPES = {
    "float": is_real,
    "str": lambda v: isinstance(v, str),
    "bool": lambda v: isinstance(v, bool),
    "Phase": lambda v: isinstance(v, Phase),
    "tuple[float, float]": lambda v: isinstance(v, tuple) and len(v) == 2 and all(map(is_real, v)),
}
