"""A study's table on disk: Parquet part files written as rows arrive, read back as one table.

A study folder holds ``study.json`` (what was run: the task and its spec) and ``part-*.parquet`` files. A
part is written under a temporary name and renamed into place (``os.replace``), so a killed run never
leaves half a file; reading de-duplicates by ``sample_id`` (a sample re-run after an interruption gives the
same row) and sorts by it. Columns whose name ends in ``wall_time_s`` are timings, not results, and are left
out of :func:`table_digest`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import uuid
from pathlib import Path

from ..errors import InvalidArgumentError

__all__ = ["read_rows", "table_digest", "write_part", "done_ids", "STUDY_FILE"]

#: the study's description inside its folder
STUDY_FILE = "study.json"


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


def write_part(folder: str | Path, rows: list[dict]) -> Path | None:
    """Write ``rows`` (dicts with the same keys) as a new part file in ``folder``; its path (None: none)."""
    if not rows:
        return None
    pa, pq = _pyarrow()
    folder = Path(folder)
    schema = _schema(rows[0])
    table = pa.Table.from_pylist(rows, schema=schema)
    name = f"part-{uuid.uuid4().hex}.parquet"
    temporary = folder / f".{name}.tmp"
    pq.write_table(table, temporary)
    final = folder / name
    os.replace(temporary, final)
    return final


def read_rows(folder: str | Path) -> list[dict]:
    """Every row of the study in ``folder``, one per ``sample_id``, sorted by it (an empty list: none yet)."""
    _, pq = _pyarrow()
    folder = Path(folder)
    rows: dict[int, dict] = {}
    for part in sorted(folder.glob("part-*.parquet")):
        for row in pq.read_table(part).to_pylist():
            rows.setdefault(int(row["sample_id"]), row)
    return [rows[k] for k in sorted(rows)]


def done_ids(folder: str | Path) -> set[int]:
    """The sample ids already in the folder's parts."""
    _, pq = _pyarrow()
    out: set[int] = set()
    for part in Path(folder).glob("part-*.parquet"):
        out.update(int(i) for i in pq.read_table(part, columns=["sample_id"]).column(0).to_pylist())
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
    if path.exists():
        old = json.loads(path.read_text())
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
