"""Reading a saved simulation result strictly: sizes from the zip directory first, then every member.

A result file is a zip of ``.npy`` members (the log's arrays) and ``_meta`` (JSON: format, events, settings,
run id). :func:`read_result_file` checks, in this order and before inflating anything it has not checked:
the end record and the directory (known member names, stored or deflated, not encrypted, sizes within
:data:`MAX_RESULT_BYTES` in all and per member, compression ratio within :data:`MAX_COMPRESSION_RATIO`,
``_meta`` within :data:`MAX_META_BYTES`); each member's ``.npy`` header (dtype, shape against N = len(t),
no objects or pickles); then the values (t finite and non-decreasing, known phases) and the metadata (JSON
nested at most :data:`MAX_JSON_DEPTH` deep, events in time order with typed details). Every failure is a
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
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import is_real
from ..dynamics.jumpbot import Phase
from ..errors import ResultFileError
from .events import EVENT_KINDS, Event, EventKind, details_from_json

__all__ = [
    "FORMAT",
    "FIELD_TYPES",
    "MAX_COMPRESSION_RATIO",
    "MAX_JSON_DEPTH",
    "MAX_META_BYTES",
    "MAX_RESULT_BYTES",
    "read_result_file",
]

#: The format tag of the files written by ``SimulationResult.save``.
FORMAT = "jumpbot-simulation-1"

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
_MEMBERS |= {"com_velocity": (2,), "zmp": (), "energy": (), "torque_clips": (3,), "heel_force": (2,)}
_MEMBERS |= {"_meta": ()}
_OPTIONAL = frozenset({"heel_force"})  # files before 0.3 have none (the heel never carried load)
_WHOLE = ("t", "torque_clips", "_meta")  # t: any (N,)
_KINDS = {"phase": "U", "torque_clips": "iu", "_meta": "U"}  # the dtype kinds; the others: float64
_META_KEYS = frozenset({"format", "events", "settings", "run_id"})
_MAX_ENTRIES, _MAX_DIRECTORY_BYTES = 64, 2**20  # read from the end record before the directory is
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, struct.error)
_PHASES = [phase.value for phase in Phase]
_END_REASONS = {"t_final"} | (EVENT_KINDS - {EventKind.END.value})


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
                    if member in _OPTIONAL and member not in infos:
                        continue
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
    for name in (name for name in _MEMBERS if name not in infos and name not in _OPTIONAL):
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
    if meta.get("format") != FORMAT:
        raise fail(f"unknown result format {_short(meta.get('format'))}; expected {FORMAT!r}")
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
            if not FIELD_TYPES.get(f.type, lambda v: False)(value := getattr(typed, f.name)):
                raise TypeError(f"{f.name} = {_short(value)} is not a {f.type}")
        if kind == EventKind.END and typed.reason not in _END_REASONS:
            raise ValueError(f"reason {_short(typed.reason)} is not 't_final' or a stopping event kind")
    except (TypeError, ValueError) as exc:
        raise fail(f"events[{i}] ({kind} at t = {time!r} s): bad details ({_short(exc, 200)})") from None
    return Event(float(time), EventKind(kind), typed)


#: a check of each annotation of the details' fields (the loader refuses fields of other types)
FIELD_TYPES = {
    "float": is_real,
    "str": lambda v: isinstance(v, str),
    "bool": lambda v: isinstance(v, bool),
    "Phase": lambda v: isinstance(v, Phase),
    "tuple[float, float]": lambda v: isinstance(v, tuple) and len(v) == 2 and all(map(is_real, v)),
}


def read_result_file(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(the log's arrays, {"events", "settings", "run_id"}) of a saved result, checked (see the module).

    Raises:
        ResultFileError: naming the member at fault.
    """
    arrays = _read_members(path)
    meta = _read_meta(path, arrays.pop("_meta"))
    return _checked_arrays(path, arrays), meta
