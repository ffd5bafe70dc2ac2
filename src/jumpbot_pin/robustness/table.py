"""A study's table on disk: Parquet part files written as rows arrive, read back as one table.

A study folder holds ``study.json`` (what was run: the task and its spec) and ``part-*.parquet`` files. A
part is written under a temporary name and renamed into place (``os.replace``), so a killed run never
leaves half a file; reading de-duplicates by ``sample_id`` (a sample re-run after an interruption gives the
same row) and sorts by it. Columns whose name ends in ``wall_time_s`` are timings, not results, and are left
out of :func:`table_digest`.

Every part carries its study's identity — :func:`study_digest` of the description in ``study.json`` (the
task and its whole spec, seed included) — in its Parquet schema metadata (key ``jumpbot.study``), and every
read checks it: a part copied in from another study (another seed, another controller), a part without the
key, or a file that is not Parquet at all is refused by name (:class:`StudyFileError`) instead of being
merged into the table. Nothing here deletes a file: the user decides what to do with a refused one.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import uuid
from pathlib import Path

from ..errors import InvalidArgumentError

__all__ = [
    "STUDY_FILE",
    "StudyFileError",
    "done_ids",
    "folder_study",
    "read_rows",
    "read_study_file",
    "study_digest",
    "table_digest",
    "write_part",
]

#: the study's description inside its folder
STUDY_FILE = "study.json"
#: the Parquet schema-metadata key of a part's study identity (:func:`study_digest`)
IDENTITY_KEY = b"jumpbot.study"
#: the largest ``study.json`` read, bytes (a description is a few kB; a bigger file is not ours)
MAX_STUDY_FILE_BYTES = 1_000_000


class StudyFileError(InvalidArgumentError):
    """A file of a study folder is unreadable or belongs to another study.

    An :class:`InvalidArgumentError` of the argument "out" (``value``: the file's path), so the command
    line says it in one line and exits 2.

    Attributes:
        path: the file, as a string. problem: what is wrong with it.
    """

    def __init__(self, path: str | Path, problem: str) -> None:
        super().__init__("out", f"{path}: {problem}", str(path))
        self.path = str(path)

    def __reduce__(self):
        return (type(self), (self.path, self.problem.removeprefix(f"{self.path}: ")))


def study_digest(description: dict) -> str:
    """The identity of a study: SHA-256 (hex) of its description as canonical JSON (sorted keys)."""
    return hashlib.sha256(json.dumps(description, sort_keys=True).encode()).hexdigest()


def read_study_file(folder: str | Path) -> dict | None:
    """The description in ``folder``'s ``study.json`` (None: there is none).

    Raises:
        StudyFileError: it is not a readable JSON object of at most :data:`MAX_STUDY_FILE_BYTES`.
    """
    path = Path(folder) / STUDY_FILE
    if not path.exists() and not path.is_symlink():
        return None
    try:
        if not path.is_file() or path.is_symlink():
            raise StudyFileError(path, "is not a regular file")
        if path.stat().st_size > MAX_STUDY_FILE_BYTES:
            raise StudyFileError(path, f"is larger than {MAX_STUDY_FILE_BYTES:,} bytes: not a jumpbot study")
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        if isinstance(exc, StudyFileError):
            raise
        raise StudyFileError(path, f"unreadable ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict) or not isinstance(data.get("task"), str) or "spec" not in data:
        raise StudyFileError(path, "is not a jumpbot study description (no task and spec)")
    return data


def folder_study(folder: str | Path) -> str:
    """The identity (:func:`study_digest`) of the study in ``folder``, from its ``study.json``.

    Raises:
        StudyFileError: the folder has no (readable) ``study.json``.
    """
    description = read_study_file(folder)
    if description is None:
        raise StudyFileError(Path(folder) / STUDY_FILE, "missing: the folder holds no study")
    return study_digest(description)


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - pyarrow is a dependency of the robustness extra
        from .engine import EngineUnavailableError

        raise EngineUnavailableError("pyarrow") from None
    return pa, pq


def _schema(row: dict):
    pa, _ = _pyarrow()
    types = []
    for name, value in row.items():
        if isinstance(value, bool):
            kind = pa.bool_()
        elif isinstance(value, int):
            kind = pa.int64()
        elif isinstance(value, float):
            kind = pa.float64()
        elif isinstance(value, str):
            kind = pa.string()
        else:
            raise InvalidArgumentError(name, "a study's column must be bool, int, float or str", value)
        types.append(pa.field(name, kind))
    return pa.schema(types)


def write_part(folder: str | Path, rows: list[dict], study: str | None = None) -> Path | None:
    """Write ``rows`` (dicts with the same keys) as a new part file in ``folder``; its path (None: none).

    ``study`` is the identity written into the part (default: the folder's, :func:`folder_study`).
    """
    if not rows:
        return None
    pa, pq = _pyarrow()
    folder = Path(folder)
    identity = folder_study(folder) if study is None else study
    schema = _schema(rows[0]).with_metadata({IDENTITY_KEY: identity.encode()})
    table = pa.Table.from_pylist(rows, schema=schema)
    name = f"part-{uuid.uuid4().hex}.parquet"
    temporary = folder / f".{name}.tmp"
    pq.write_table(table, temporary)
    final = folder / name
    os.replace(temporary, final)
    return final


def _read_part(part: Path, study: str, columns: list[str] | None = None):
    """The table of one part, after checking it is Parquet of the study ``study`` with a ``sample_id``."""
    pa, pq = _pyarrow()
    try:
        if part.is_symlink() or not part.is_file():
            raise StudyFileError(part, "is not a regular file")
        metadata = pq.read_schema(part).metadata or {}
        if IDENTITY_KEY not in metadata:
            raise StudyFileError(part, "carries no study identity: not a part of this study")
        if metadata[IDENTITY_KEY].decode(errors="replace") != study:
            raise StudyFileError(part, "is a part of another study (another seed or spec): not merged")
        table = pq.read_table(part, columns=columns)
        ids = table.schema.field("sample_id") if "sample_id" in table.column_names else None
        if ids is None or not pa.types.is_integer(ids.type):
            raise StudyFileError(part, "has no integer sample_id column")
        return table
    except (pa.ArrowException, OSError, ValueError) as exc:
        if isinstance(exc, StudyFileError):
            raise
        raise StudyFileError(part, f"unreadable Parquet ({type(exc).__name__}: {exc})") from None


def _parts(folder: Path) -> list[Path]:
    return sorted(folder.glob("part-*.parquet"))


def read_rows(folder: str | Path, study: str | None = None) -> list[dict]:
    """Every row of the study in ``folder``, one per ``sample_id``, sorted by it (an empty list: none yet).

    ``study``: the identity every part must carry (default: the folder's, :func:`folder_study`).

    Raises:
        StudyFileError: a part is unreadable, or of another study, or carries no identity.
    """
    folder = Path(folder)
    parts = _parts(folder)
    if not parts:
        return []
    identity = folder_study(folder) if study is None else study
    rows: dict[int, dict] = {}
    for part in parts:
        for row in _read_part(part, identity).to_pylist():
            rows.setdefault(int(row["sample_id"]), row)
    return [rows[k] for k in sorted(rows)]


def done_ids(folder: str | Path, study: str | None = None) -> set[int]:
    """The sample ids already in the folder's parts (checked as :func:`read_rows` does)."""
    folder = Path(folder)
    parts = _parts(folder)
    if not parts:
        return set()
    identity = folder_study(folder) if study is None else study
    out: set[int] = set()
    for part in parts:
        out.update(int(i) for i in _read_part(part, identity, ["sample_id"]).column(0).to_pylist())
    return out


def table_digest(rows: list[dict]) -> str:
    """SHA-256 of the rows' results (not the timings), floats by ``repr``: equal digests, same tables."""
    digest = hashlib.sha256()
    for row in sorted(rows, key=lambda r: r["sample_id"]):
        items = [(k, v) for k, v in row.items() if not k.endswith("wall_time_s")]
        text = ",".join(
            f"{k}={'nan' if isinstance(v, float) and math.isnan(v) else repr(v)}" for k, v in items
        )
        digest.update(text.encode() + b"\n")
    return digest.hexdigest()


def write_study_file(folder: Path, description: dict) -> None:
    """Write (or check, when resuming) the study's description; a different study in the folder is refused."""
    path = folder / STUDY_FILE
    text = json.dumps(description, indent=2, sort_keys=True)
    old = read_study_file(folder)
    if old is not None:
        if old != json.loads(text):
            raise InvalidArgumentError(
                "resume",
                f"{folder} holds another study (its {STUDY_FILE} differs); use a new --out",
                str(folder),
            )
        return
    temporary = folder / f".{STUDY_FILE}.tmp"
    temporary.write_text(text + "\n")
    os.replace(temporary, path)
