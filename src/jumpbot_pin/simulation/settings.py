"""The settings of one simulation run, checked once (:class:`SimulationSettings`), and its start state.

:func:`~jumpbot_pin.simulation.simulate` builds them from its keyword arguments; the loop reads nothing
else. ``to_json(q0, v0)`` is the plain dict kept as ``SimulationResult.settings`` (and saved with it).
:func:`check_start` refuses initial states the hybrid model cannot start from.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..checks import as_positive
from ..dynamics.jumpbot import AIR_JOINTS, Jumpbot, Phase
from ..errors import InvalidArgumentError, SimulationError
from .events import EVENT_KINDS, EventKind

__all__ = ["SLIP_MIN_LOAD_FRACTION", "STOPPABLE", "SimulationSettings", "check_start"]

#: Event kinds a run may stop on (every kind but "end").
STOPPABLE = EVENT_KINDS - {EventKind.END.value}

#: Default slip threshold as a fraction of the robot's weight.
SLIP_MIN_LOAD_FRACTION = 0.02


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
        log_rate: rows per second when ``control_rate`` is None, Hz.
        friction_coefficient: μ ≥ 0 of the slip check |Fx| > μ Fz.
        slip_min_load: the slip check applies while Fz ≥ this load, N; None: 2 % of the robot's weight,
            filled in by :meth:`for_robot`.
        stop_on: event kinds that end the run once logged (a frozenset of :class:`EventKind`).
        rtol, atol: error tolerances of the integrator (relative; absolute on m, rad, m/s, rad/s).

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

    def __post_init__(self) -> None:
        def put(name, value):
            object.__setattr__(self, name, value)

        put("t_final", as_positive(self.t_final, "t_final"))
        if self.phase not in ("ground", "air"):
            raise InvalidArgumentError("phase", "expected 'ground' or 'air'", self.phase)
        put("phase", Phase(self.phase))
        if self.control_rate is not None:
            put("control_rate", as_positive(self.control_rate, "control_rate"))
        put("log_rate", as_positive(self.log_rate, "log_rate"))
        put(
            "friction_coefficient",
            as_positive(self.friction_coefficient, "friction_coefficient", allow_zero=True),
        )
        if self.slip_min_load is not None:
            put("slip_min_load", as_positive(self.slip_min_load, "slip_min_load", allow_zero=True))
        put("rtol", as_positive(self.rtol, "rtol"))
        put("atol", as_positive(self.atol, "atol"))
        put("stop_on", _event_kinds(self.stop_on))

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
        """The plain dict kept as ``SimulationResult.settings``, with the initial state q0, v0 (6,)."""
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
