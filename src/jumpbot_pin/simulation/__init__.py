"""Hybrid ground/air simulation of the jumping robot (paper, Section 3.1.2): the simulator, its log, events.

result = simulate(robot, controller, q0, v0, t_final)
result.t, result.q, result.grf, result.zmp, result.events
"""

from ..control.protocol import Controller
from ..numerics import DormandPrince
from .result import EVENT_KINDS, Event, SimulationResult
from .simulator import simulate

__all__ = ["EVENT_KINDS", "Controller", "DormandPrince", "Event", "SimulationResult", "simulate"]
