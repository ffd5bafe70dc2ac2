"""The optimiser's result: :class:`OptimalPlan` — the jump's nodes as a log, the dense reference, the solve.

Rows are the shooting nodes in air coordinates (q, q̇ (6,), τ (3,) held from the row to the next), with the
floor's forces at each; at lift-off and touchdown the row before and the row after share the time (left and
right limits: the touchdown's rows differ by the plastic impact), as in a simulation log. The dense reference
re-integrates every interval from its node (RK4 sub-steps of the plan's own dynamics): (q, q̇, q̈) of q3..q6
per phase at equal steps, what :class:`~jumpbot_pin.control.plan_tracking.PlanTracker` follows.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InvalidArgumentError
from ..planning.polynomials import HermiteTable

__all__ = ["PHASES", "OptimalPlan", "SolveReport"]

#: The plan's phases, in order.
PHASES = ("push_off", "flight", "landing")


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
        """Read a plan written by :meth:`save` (InvalidArgumentError for anything else)."""
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                meta = json.loads(bytes(data["_meta"]).decode())
                arrays = {k: np.array(data[k]) for k in data.files if k != "_meta"}
            reference = {}
            for name in PHASES:
                table = arrays.pop(f"reference_{name}")
                reference[name] = (table[:, 0], table[:, 1:5], table[:, 5:9], table[:, 9:13])
            phase = np.array([PHASES[int(k)] for k in arrays.pop("phase")])
            return cls(
                objective=meta["objective"],
                actuators=meta["actuators"],
                phase=phase,
                apex=float(meta["apex"]),
                distance=float(meta["distance"]),
                report=SolveReport(**meta["report"]),
                reference=reference,
                settings=meta["settings"],
                **arrays,
            )
        except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
            raise InvalidArgumentError("path", f"not a saved plan: {exc}", str(path)) from exc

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
