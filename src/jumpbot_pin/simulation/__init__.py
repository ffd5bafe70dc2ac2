"""Hybrid ground/air simulation of the jumping robot (paper, Section 3.1.2): the simulator, its log, events.

result = simulate(robot, controller, q0, v0, t_final)
result.t, result.q, result.grf, result.zmp, result.events

The simulator is built from named pieces (see :mod:`~jumpbot_pin.simulation.simulator`): settings,
actuation, phases with their guard families, reset maps, event location, the log. The typed details of
each event kind are in :mod:`~jumpbot_pin.simulation.events`.
"""

from ..control.protocol import Controller
from ..numerics import DormandPrince
from .events import EVENT_KINDS, Event, EventDetails, EventKind
from .result import SimulationResult
from .settings import SimulationSettings
from .simulator import simulate

__all__ = [
    "EVENT_KINDS",
    "Controller",
    "DormandPrince",
    "Event",
    "EventDetails",
    "EventKind",
    "SimulationResult",
    "SimulationSettings",
    "simulate",
]
