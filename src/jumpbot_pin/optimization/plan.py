"""The optimiser's result: :class:`OptimalPlan` — the jump's nodes as a log, the dense reference, the solve.

Rows are the shooting nodes in air coordinates (q, q̇ (6,), τ (3,) held from the row to the next), with the
floor's forces at each; at lift-off and touchdown the row before and the row after share the time (left and
right limits: the touchdown's rows differ by the plastic impact), as in a simulation log. The dense reference
re-integrates every interval from its node (RK4 sub-steps of the plan's own dynamics): (q, q̇, q̈) of q3..q6
per phase at equal steps, what :class:`~jumpbot_pin.control.plan_tracking.PlanTracker` follows.
"""

from __future__ import annotations

import json
import math
import os
import stat
import struct
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InvalidArgumentError
from ..planning.polynomials import HermiteTable

__all__ = ["MAX_PLAN_BYTES", "PHASES", "OptimalPlan", "SolveReport"]

#: The plan's phases, in order.
PHASES = ("push_off", "flight", "landing")

#: Largest plan file read, bytes (on disk, and its members once inflated); a plan of the finest grid the
#: optimiser accepts is well under 1 MiB.
MAX_PLAN_BYTES = 64 * 2**20

_ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, struct.error)
_NODE_SHAPES = {"t": (), "q": (6,), "v": (6,), "tau": (3,), "tip_force": (2,), "heel_force": ()}
_MEMBERS = {*_NODE_SHAPES, "durations", "phase", "_meta"} | {f"reference_{name}" for name in PHASES}
_REPORT_TYPES = {
    "status": str,
    "success": bool,
    "iterations": int,
    "solve_time": float,
    "build_time": float,
    "violation": float,
    "objective": float,
    "variables": int,
    "constraints": int,
}


class _PlanFileError(Exception):
    """What is wrong with a plan file (turned into an InvalidArgumentError by OptimalPlan.load)."""


def _read_plan_file(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    """The arrays and the JSON header of a plan file, its size and directory checked first."""
    info = os.stat(path)
    if not stat.S_ISREG(info.st_mode):
        raise _PlanFileError("not a regular file")
    if info.st_size > MAX_PLAN_BYTES:
        raise _PlanFileError(f"{info.st_size} bytes, more than the {MAX_PLAN_BYTES} a plan can have")
    with zipfile.ZipFile(path) as archive:
        entries = archive.infolist()
        names = [entry.filename.removesuffix(".npy") for entry in entries]
        if set(names) != _MEMBERS or len(names) != len(_MEMBERS):
            missing, unknown = sorted(_MEMBERS - set(names)), sorted(set(names) - _MEMBERS)
            raise _PlanFileError(f"its members are not a plan's (missing {missing}, unknown {unknown})")
        if sum(entry.file_size for entry in entries) > MAX_PLAN_BYTES:
            raise _PlanFileError(f"its members declare more than {MAX_PLAN_BYTES} bytes")
        for entry in entries:  # each .npy header's shape against the member's size, before anything is read
            with archive.open(entry) as member:
                version = np.lib.format.read_magic(member)
                read_header = (
                    np.lib.format.read_array_header_1_0
                    if version == (1, 0)
                    else np.lib.format.read_array_header_2_0
                )
                shape, _, dtype = read_header(member)
                if dtype.hasobject or math.prod(shape) * dtype.itemsize > entry.file_size:
                    raise _PlanFileError(
                        f"member {entry.filename!r} declares {shape} {dtype}: more than it holds"
                    )
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: np.array(data[name]) for name in data.files}
    raw = arrays.pop("_meta")
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise _PlanFileError("its header is not JSON bytes")
    meta = json.loads(raw.tobytes().decode("utf-8"))
    if not isinstance(meta, dict):
        raise _PlanFileError("its header is not a JSON object")
    return arrays, meta


def _finite_float(meta: dict, key: str) -> float:
    value = meta.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise _PlanFileError(f"header field {key!r} is not a finite number: {str(value)[:40]}")
    return float(value)


def _plan_from_arrays(cls, arrays: dict[str, np.ndarray], meta: dict):
    """Check every array and header field of a plan file; the OptimalPlan they describe."""
    for name, array in arrays.items():
        if array.dtype.kind not in ("f", "i", "u"):
            raise _PlanFileError(f"member {name!r} holds {array.dtype}, not numbers")
    t = arrays["t"]
    if t.ndim != 1 or t.size < 2:
        raise _PlanFileError(f"member 't' has shape {t.shape}, not (N,) with N >= 2")
    n = t.size
    for name, tail in _NODE_SHAPES.items():
        if arrays[name].shape != (n, *tail):
            raise _PlanFileError(f"member {name!r} has shape {arrays[name].shape}, not {(n, *tail)}")
    if arrays["phase"].shape != (n,) or arrays["phase"].dtype.kind not in ("i", "u"):
        raise _PlanFileError(f"member 'phase' has shape {arrays['phase'].shape}, not ({n},) integers")
    if arrays["phase"].min() < 0 or arrays["phase"].max() >= len(PHASES):
        raise _PlanFileError(f"member 'phase' holds values outside 0..{len(PHASES) - 1}")
    if arrays["durations"].shape != (3,):
        raise _PlanFileError(f"member 'durations' has shape {arrays['durations'].shape}, not (3,)")
    for name, array in arrays.items():
        if not np.isfinite(array).all():
            raise _PlanFileError(f"member {name!r} holds non-finite values")
    if np.any(np.diff(t) < 0):
        raise _PlanFileError("its node times decrease")
    if np.any(arrays["durations"] <= 0):
        raise _PlanFileError("a phase duration is not positive")
    reference = {}
    for name in PHASES:
        table = arrays.pop(f"reference_{name}").astype(float)
        if table.ndim != 2 or table.shape[1] != 13 or table.shape[0] < 2:
            raise _PlanFileError(f"member 'reference_{name}' has shape {table.shape}, not (M, 13), M >= 2")
        if np.any(np.diff(table[:, 0]) <= 0):
            raise _PlanFileError(f"member 'reference_{name}' has times that do not increase")
        reference[name] = (table[:, 0], table[:, 1:5], table[:, 5:9], table[:, 9:13])
    phase = np.array([PHASES[int(k)] for k in arrays.pop("phase")])
    objective, actuators = meta.get("objective"), meta.get("actuators")
    if objective not in ("height", "distance"):
        raise _PlanFileError(f"header field 'objective' is {str(objective)[:40]!r}, not height or distance")
    if actuators not in ("ideal", "re40"):
        raise _PlanFileError(f"header field 'actuators' is {str(actuators)[:40]!r}, not ideal or re40")
    report = meta.get("report")
    if not isinstance(report, dict) or set(report) != set(_REPORT_TYPES):
        raise _PlanFileError("header field 'report' is not a solve report")
    for key, kind in _REPORT_TYPES.items():
        value = report[key]
        ok = isinstance(value, kind) and not (kind is not bool and isinstance(value, bool))
        if kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)  # (NaN: no solution figure)
        if not ok:
            raise _PlanFileError(f"report field {key!r} is not {kind.__name__}: {str(value)[:40]}")
    settings = meta.get("settings", {})
    if not isinstance(settings, dict):
        raise _PlanFileError("header field 'settings' is not an object")
    floats = {k: arrays[k].astype(float) for k in arrays}
    return cls(
        objective=objective,
        actuators=actuators,
        phase=phase,
        apex=_finite_float(meta, "apex"),
        distance=_finite_float(meta, "distance"),
        report=SolveReport(**report),
        reference=reference,
        settings=settings,
        **floats,
    )


@dataclass(frozen=True)
class SolveReport:
    """How the solve went.

    Attributes:
        status: IPOPT's return status. success: whether IPOPT converged. iterations: IPOPT iterations.
        solve_time: wall-clock time of the solve, s. build_time: of building the NLP, s.
        violation: largest constraint violation of the solution (equalities and inequalities).
        objective: the objective's value. variables, constraints: the NLP's size.
    """

    status: str
    success: bool
    iterations: int
    solve_time: float
    build_time: float
    violation: float
    objective: float
    variables: int
    constraints: int

    def to_json(self) -> dict:
        """Plain JSON-ready dict."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class OptimalPlan:
    """An optimal jump (see the module). SI units; q, v are air coordinates.

    Attributes:
        objective: "height" or "distance". actuators: "ideal" or "re40".
        t: (N,) node times, s. phase: (N,) one of ``PHASES`` per row.
        q, v: (N, 6). tau: (N, 3) motor torques, N m. tip_force: (N, 2) floor on the tip (Fx, Fz), N.
        heel_force: (N,) floor on the heel (Fz), N. durations: (3,) push-off, flight, landing, s.
        apex: COG apex above its lift-off height, m. distance: tip displacement at touchdown, m.
        report: the :class:`SolveReport`.
        reference: {phase: (t, q, v, a)} dense motion of q3..q6, (M,) and each (M, 4).
        settings: the problem's settings (JSON-ready).
    """

    objective: str
    actuators: str
    t: np.ndarray
    phase: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    tip_force: np.ndarray
    heel_force: np.ndarray
    durations: np.ndarray
    apex: float
    distance: float
    report: SolveReport
    reference: dict = field(repr=False)
    settings: dict = field(default_factory=dict, repr=False)

    @property
    def liftoff_time(self) -> float:
        """Lift-off time of the plan, s."""
        return float(self.durations[0])

    @property
    def touchdown_time(self) -> float:
        """Touchdown time of the plan, s."""
        return float(self.durations[0] + self.durations[1])

    @property
    def duration(self) -> float:
        """End of the landing, s."""
        return float(np.sum(self.durations))

    @property
    def start(self) -> tuple[np.ndarray, np.ndarray]:
        """The air-coordinate state (q (6,), v (6,)) the jump starts from."""
        return self.q[0].copy(), self.v[0].copy()

    def sampler(self, phase: str) -> HermiteTable:
        """The reference of ``phase`` as a table.

        Call it with the time since the phase began → (q, q̇, q̈) of q3..q6 stacked, (12,).
        """
        if phase not in PHASES:
            raise InvalidArgumentError("phase", f"expected one of {PHASES}", phase)
        t, q, v, a = self.reference[phase]
        return HermiteTable(t - t[0], q, v, a)

    def airborne_reference(self):
        """The push-off's and the flight's reference on the plan's clock, as one function of t (s).

        t → stacked (q, q̇, q̈) of q3..q6 (12,): the push-off's until the planned lift-off, then the
        flight's (continuous there: the flight starts from the push-off's last state).
        """
        push, flight, liftoff = self.sampler("push_off"), self.sampler("flight"), self.liftoff_time

        def reference(t: float) -> np.ndarray:
            return push(t) if t <= liftoff else flight(t - liftoff)

        return reference

    def peak_torque(self) -> np.ndarray:
        """(3,) largest |τ| of each motor over the plan, N m."""
        return np.max(np.abs(self.tau), axis=0)

    # -- files ------------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the plan to ``path`` (.npz: arrays, the reference, and a JSON header); returns the path."""
        path = Path(path)
        arrays = {k: getattr(self, k) for k in ("t", "q", "v", "tau", "tip_force", "heel_force", "durations")}
        arrays["phase"] = np.array([PHASES.index(p) for p in self.phase], dtype=np.int8)
        for name, (t, q, v, a) in self.reference.items():
            arrays[f"reference_{name}"] = np.column_stack([t, q, v, a])
        meta = {
            "objective": self.objective,
            "actuators": self.actuators,
            "apex": self.apex,
            "distance": self.distance,
            "report": self.report.to_json(),
            "settings": self.settings,
        }
        arrays["_meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        with open(path, "wb") as stream:
            np.savez(stream, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> OptimalPlan:
        """Read a plan written by :meth:`save`, strictly (InvalidArgumentError naming the problem otherwise).

        The file must be a regular file of at most :data:`MAX_PLAN_BYTES`; its zip directory is checked
        (known members, declared sizes) before anything is inflated; a damaged archive (a truncated file, a
        flipped bit: the members' CRC) is refused; then every array is checked — shapes against the node
        count, finite values, node times non-decreasing, known phases, references on increasing times —
        and the header's fields and types.
        """
        path = Path(path)
        try:
            arrays, meta = _read_plan_file(path)
            return _plan_from_arrays(cls, arrays, meta)
        except _PlanFileError as exc:
            raise InvalidArgumentError("path", f"not a saved plan: {exc}", str(path)) from None
        except RecursionError:
            raise InvalidArgumentError(
                "path", "not a saved plan: its header nests too deep", str(path)
            ) from None
        except (
            OSError,
            EOFError,
            ValueError,
            KeyError,
            TypeError,
            IndexError,
            MemoryError,
            *_ZIP_ERRORS,
        ) as exc:
            problem = f"{type(exc).__name__}: {str(exc)[:160]}"
            raise InvalidArgumentError("path", f"not a saved plan ({problem})", str(path)) from None

    def to_csv(self, path: str | Path) -> Path:
        """The node rows as CSV: t, phase, q1..q6, v1..v6, tau1..3, Fx, Fz, Fz_heel."""
        path = Path(path)
        head = ["t", "phase"] + [f"q{i}" for i in range(1, 7)] + [f"v{i}" for i in range(1, 7)]
        head += ["tau_ankle", "tau_knee", "tau_hip", "Fx_tip", "Fz_tip", "Fz_heel"]
        lines = [",".join(head)]
        for k in range(len(self.t)):
            values = np.r_[self.q[k], self.v[k], self.tau[k], self.tip_force[k], self.heel_force[k]]
            lines.append(f"{self.t[k]:.9g},{self.phase[k]}," + ",".join(f"{x:.9g}" for x in values))
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        return path
