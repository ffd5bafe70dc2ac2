"""The settings of one simulation run, checked once (:class:`SimulationSettings`), its start state and budget.

:func:`~jumpbot_pin.simulation.simulate` builds them from its keyword arguments; the loop reads nothing
else. ``to_json(q0, v0)`` is the plain dict kept as ``SimulationResult.settings`` (and saved with it).
:func:`check_start` refuses initial states the hybrid model cannot start from. :class:`WorkBudget` stops a
run that takes more integration steps or more wall-clock time than it may, or whose steps stop advancing
simulated time (:mod:`.progress`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..checks import as_positive
from ..dynamics.jumpbot import AIR_JOINTS, Jumpbot, Phase
from ..errors import InvalidArgumentError, SimulationError
from .events import EVENT_KINDS, EventKind
from .progress import StallWatch

__all__ = [
    "MAX_LOG_ROWS",
    "MAX_RATE",
    "SLIP_MIN_LOAD_FRACTION",
    "STOPPABLE",
    "WALL_CHECK_STEPS",
    "SimulationSettings",
    "WorkBudget",
    "check_start",
]

#: Event kinds a run may stop on (every kind but "end").
STOPPABLE = EVENT_KINDS - {EventKind.END.value}

#: Default slip threshold as a fraction of the robot's weight.
SLIP_MIN_LOAD_FRACTION = 0.02

#: Largest control rate and log rate, Hz (a 10 µs sample period).
MAX_RATE = 100_000.0
#: Largest number of log rows a run may plan for, t_final × (control or log) rate. A row costs about 216 bytes
#: in the result (and in its file), so a run at the cap saves to about 410 MiB, within the loader's
#: ``MAX_RESULT_BYTES``.
MAX_LOG_ROWS = 2_000_000
#: With ``max_wall_time``, the wall clock is read every this many accepted steps (and log rows at the end).
WALL_CHECK_STEPS = 8


#: Largest Coulomb friction coefficient μ of the floor (rubber on concrete is about 1; tests and studies use
#: μ up to 50 as a floor that never lets the foot slip; at 1e308 μ Fz overflowed in the contact guards).
MAX_FRICTION_COEFFICIENT = 1000.0


def _number(value, name: str, *, allow_zero: bool = False) -> float:
    """``value`` as a finite positive float (:func:`as_positive`); a bool or a string is not a number.

    (``float(True)`` is 1.0 and ``float("1")`` is 1.0: a flag or a text field passed by mistake would run.)
    """
    if isinstance(value, (bool, np.bool_)):
        raise InvalidArgumentError(name, f"expected a number, got a bool ({type(value).__name__})", value)
    if isinstance(value, (str, bytes)):
        raise InvalidArgumentError(name, f"expected a number, got a string ({type(value).__name__})", value)
    return as_positive(value, name, allow_zero=allow_zero)


def _event_kinds(stop_on: Iterable[str]) -> frozenset[EventKind]:
    if isinstance(stop_on, str):
        raise InvalidArgumentError("stop_on", "expected a collection of event kinds, not one string", stop_on)
    try:
        kinds = frozenset(stop_on)
    except TypeError:
        raise InvalidArgumentError("stop_on", "expected a collection of event kinds", stop_on) from None
    unknown = kinds - STOPPABLE
    if unknown:
        raise InvalidArgumentError(
            "stop_on", f"unknown event kinds {sorted(unknown)}; use {sorted(STOPPABLE)}", stop_on
        )
    return frozenset(EventKind(kind) for kind in kinds)


@dataclass(frozen=True)
class SimulationSettings:
    """How one run is integrated and what ends it; validated and normalised when built.

    Attributes:
        t_final: end time, s (> 0).
        phase: the phase the run starts in, :class:`~jumpbot_pin.dynamics.Phase` ("ground" or "air").
        control_rate: controller sampling rate, Hz (zero-order hold), or None: the controller is evaluated
            at every integrator stage.
        log_rate: rows per second when ``control_rate`` is None, Hz. Both rates are at most
            :data:`MAX_RATE`, and t_final × the rate in use at most :data:`MAX_LOG_ROWS`.
        friction_coefficient: μ ≥ 0 of the floor: Coulomb friction at the tip and the heel.
        slip_min_load: no longer used (0.3: the contacts obey Coulomb's law at every load; before, a slip
            was only logged while Fz ≥ this load); kept so that older settings load. None: 2 % of the
            robot's weight, filled in by :meth:`for_robot`.
        stop_on: event kinds that end the run once logged (a frozenset of :class:`EventKind`).
        rtol, atol: error tolerances of the integrator (relative; absolute on m, rad, m/s, rad/s).
        max_wall_time: the longest the run may take, s of wall-clock time (> 0), or None: no limit.

    Raises:
        InvalidArgumentError: a value out of range or of the wrong type (named, with the value).
    """

    t_final: float
    phase: Phase = Phase.GROUND
    control_rate: float | None = 1000.0
    log_rate: float = 1000.0
    friction_coefficient: float = 0.8
    slip_min_load: float | None = None
    stop_on: frozenset[EventKind] = frozenset({EventKind.FALL})
    rtol: float = 1e-9
    atol: float = 1e-11
    max_wall_time: float | None = None

    def __post_init__(self) -> None:
        def put(name, value):
            object.__setattr__(self, name, value)

        put("t_final", _number(self.t_final, "t_final"))
        if self.phase not in ("ground", "air"):
            raise InvalidArgumentError("phase", "expected 'ground' or 'air'", self.phase)
        put("phase", Phase(self.phase))
        if self.control_rate is not None:
            put("control_rate", _number(self.control_rate, "control_rate"))
        put("log_rate", _number(self.log_rate, "log_rate"))
        mu = _number(self.friction_coefficient, "friction_coefficient", allow_zero=True)
        if mu > MAX_FRICTION_COEFFICIENT:  # (μ Fz would overflow before any floor is that rough)
            raise InvalidArgumentError(
                "friction_coefficient", f"expected at most {MAX_FRICTION_COEFFICIENT:g}, got {mu:g}", mu
            )
        put("friction_coefficient", mu)
        if self.slip_min_load is not None:
            put("slip_min_load", _number(self.slip_min_load, "slip_min_load", allow_zero=True))
        put("rtol", _number(self.rtol, "rtol"))
        put("atol", _number(self.atol, "atol"))
        put("stop_on", _event_kinds(self.stop_on))
        if self.max_wall_time is not None:
            put("max_wall_time", _number(self.max_wall_time, "max_wall_time"))
        self._check_work()

    def _check_work(self) -> None:
        """Refuse rates above MAX_RATE and runs planning more than MAX_LOG_ROWS rows, before any work."""
        for name in ("control_rate", "log_rate"):
            rate = getattr(self, name)
            if rate is not None and rate > MAX_RATE:
                raise InvalidArgumentError(name, f"{rate:g} Hz is above the cap of {MAX_RATE:g} Hz", rate)
        rows = self.t_final * self.row_rate
        if rows > MAX_LOG_ROWS:
            rate_name = "control_rate" if self.sampled else "log_rate"
            raise InvalidArgumentError(
                "t_final",
                f"t_final × {rate_name} = {self.t_final:g} s × {self.row_rate:g} Hz = {rows:.3g} log rows, "
                f"above the cap of {MAX_LOG_ROWS:.3g} (MAX_LOG_ROWS); shorten the run or lower the rate",
                self.t_final,
            )

    @property
    def sampled(self) -> bool:
        """True when the controller is sampled (zero-order hold), False when it runs continuously."""
        return self.control_rate is not None

    @property
    def row_rate(self) -> float:
        """Rows per second of the log: the control rate when sampled, else the log rate, Hz."""
        return self.control_rate if self.control_rate is not None else self.log_rate

    def for_robot(self, robot: Jumpbot) -> SimulationSettings:
        """These settings with ``slip_min_load`` filled in for ``robot`` when it is None (0.02 M g)."""
        if self.slip_min_load is not None:
            return self
        return dataclasses.replace(self, slip_min_load=SLIP_MIN_LOAD_FRACTION * robot.mass * robot.gravity)

    def to_json(self, q0: np.ndarray, v0: np.ndarray) -> dict:
        """The plain dict kept as ``SimulationResult.settings``, with the initial state q0, v0 (6,).

        ``max_wall_time`` is left out: a run that ends gives the same result whatever the limit was.
        """
        return {
            "t_final": self.t_final,
            "phase": self.phase.value,
            "control_rate": self.control_rate,
            "log_rate": self.row_rate,
            "friction_coefficient": self.friction_coefficient,
            "slip_min_load": self.slip_min_load,
            "stop_on": sorted(kind.value for kind in self.stop_on),
            "rtol": self.rtol,
            "atol": self.atol,
            "q0": q0.tolist(),
            "v0": v0.tolist(),
        }


class WorkBudget:
    """The work one run may do: ``max_steps`` accepted steps and, with ``max_wall_time``, that much time.

    The loop counts its steps and calls :meth:`check` once the count passes :attr:`checkpoint`, so a run
    without a wall-clock limit pays one integer comparison per step, as for the step budget alone; with a
    limit the clock is read every :data:`WALL_CHECK_STEPS` steps. Every ``STALL_STEPS`` steps the check
    also asks whether they advanced simulated time at all (:class:`~.progress.StallWatch`), whatever
    t_final and the budget.
    """

    def __init__(self, settings: SimulationSettings, max_steps: int) -> None:
        self.max_steps = max_steps
        self.limit, self.t_final = settings.max_wall_time, settings.t_final
        self.stall = StallWatch()
        self.checkpoint = min(max_steps if self.limit is None else 0, self.stall.mark - 1)
        self.started = 0.0

    def start(self) -> None:
        """Start the wall clock (at the start of the loop)."""
        self.started = time.perf_counter()

    def check(self, steps: int, t: float, hs: float) -> int:
        """Raise SimulationError (at time t, step hs) if the budget is used up; else the next checkpoint."""
        if steps > self.max_steps:
            raise SimulationError(
                f"more than {self.max_steps} integration steps; the run makes no progress (step {hs:.2e} s)",
                t,
            )
        self.stall.check(steps, t, hs)
        self.check_wall_time(t)
        budget = self.max_steps if self.limit is None else min(self.max_steps, steps + WALL_CHECK_STEPS)
        return min(budget, self.stall.mark - 1)

    def check_wall_time(self, t: float) -> None:
        """Raise SimulationError (at the simulated time t) if the run has taken longer than allowed."""
        elapsed = time.perf_counter() - self.started
        if self.limit is not None and elapsed > self.limit:
            raise SimulationError(
                f"stopped after {elapsed:.3f} s of wall-clock time, above max_wall_time = {self.limit:g} s "
                f"(simulated {t:.6g} s of t_final = {self.t_final:g} s)",
                t,
            )


def check_start(robot: Jumpbot, phase: str, q0: np.ndarray, v0: np.ndarray) -> None:
    """Raise SimulationError if the initial state is not one the hybrid model can start from."""
    if q0[1] < 0.0:
        raise SimulationError(f"the foot tip starts below the floor (q2 = {q0[1]:.6g} m)")
    if phase == Phase.GROUND:
        if q0[1] != 0.0:
            raise SimulationError(
                f"a ground start needs the foot tip on the floor, q2 = 0 (got {q0[1]:.6g} m)"
            )
        if v0[0] != 0.0 or v0[1] != 0.0:
            raise SimulationError(
                f"a ground start needs the foot tip at rest, v1 = v2 = 0 (got {v0[:2].tolist()})"
            )
    points = robot.air.contact_points(q0)
    below = {name: float(p[1]) for name, p in points.items() if name != "foot_tip" and p[1] < 0.0}
    if below:
        raise SimulationError(f"contact points start below the floor (z, m): {below}")
    lower, upper = robot.air.limits.lower, robot.air.limits.upper
    outside = [AIR_JOINTS[j] for j in range(6) if not lower[j] <= q0[j] <= upper[j]]
    if outside:
        raise SimulationError(f"joints start outside their limits: {outside} (q0 = {q0.tolist()})")
