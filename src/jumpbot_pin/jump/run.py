"""A whole vertical jump: plan the push-off, simulate push-off, flight and landing, and measure the result.

:func:`run_jump` is what ``jumpbot jump`` runs; :func:`~jumpbot_pin.jump.metrics.summarize` turns the log
into the figures of ``summary.json`` (all SI units).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ..compiled import resolve_engine
from ..compiled.jump_law import CompiledJumpController
from ..control.computed_torque import TrackingGains
from ..control.jump_controller import JumpController, LandingSettings
from ..dynamics.jumpbot import Jumpbot, Phase
from ..planning.feasibility import plan_push_off
from ..planning.push_off import PushOffPlan
from ..planning.target import JumpTarget
from ..simulation.result import SimulationResult
from ..simulation.simulator import simulate
from .metrics import JumpMetrics, summarize

__all__ = ["JumpOutcome", "run_jump"]


@dataclass(frozen=True)
class JumpOutcome:
    """A simulated jump.

    Attributes:
        plan: the desired push-off. result: the simulation log. metrics: its figures (:class:`JumpMetrics`).
    """

    plan: PushOffPlan
    result: SimulationResult
    metrics: JumpMetrics

    @property
    def summary(self) -> dict:
        """The figures as the plain dict of ``summary.json`` (a fresh copy of ``metrics.to_json()``)."""
        return self.metrics.to_json()


def run_jump(
    robot: Jumpbot,
    target: JumpTarget | None = None,
    *,
    t_final: float = 2.0,
    control_rate: float | None = 1000.0,
    gains: TrackingGains | None = None,
    landing: LandingSettings | None = None,
    friction_coefficient: float = 0.8,
    progress=None,
    max_wall_time: float | None = None,
    plant: Jumpbot | None = None,
    interface=None,
    controller_type=JumpController,
    plan: PushOffPlan | None = None,
    engine: str | None = None,
) -> JumpOutcome:
    """Plan and simulate a vertical jump from the crouch at rest, and summarise it.

    ``max_wall_time`` (s, or None) bounds the simulation's wall-clock time (see
    :func:`~jumpbot_pin.simulation.simulate`).

    A robot that is not its model: the plan and the controller use ``robot``, the simulation ``plant`` (a
    perturbed robot, default ``robot``); ``interface(controller) -> controller`` puts sensors, delay and
    torque errors between them (:class:`~jumpbot_pin.robustness.HardwareLoop`). ``controller_type`` is
    the jump controller's class (:class:`JumpController`, the paper's law, or a subclass with the same
    arguments). ``plan``: the push-off planned before for ``robot`` and ``target`` (not planned again).

    ``engine`` ("auto", "compiled", "python"; see :mod:`jumpbot_pin.compiled`): on the compiled engine the
    paper's :class:`JumpController` is its compiled twin
    (:class:`~jumpbot_pin.compiled.jump_law.CompiledJumpController`) and the simulator's loop runs in C++;
    other controllers (and ``interface``) are called back from it.

    Raises:
        InfeasibleJumpError: the push-off needs more torque than the motors give (checked before simulating).
        JumpPlanningError: the push-off breaks another constraint.
        SimulationError: the simulation failed or took longer than ``max_wall_time``.
        CompiledCoreUnavailableError: ``engine="compiled"`` without the compiled core.
    """
    target = target or JumpTarget()
    plan = plan_push_off(robot, target) if plan is None else plan
    plant = robot if plant is None else plant
    engine = resolve_engine(engine)
    if engine == "compiled" and controller_type is JumpController:
        controller_type = CompiledJumpController
    controller = controller_type(robot, plan, gains=gains, landing=landing)
    q0, v0 = controller.initial_state
    if interface is not None:
        controller = interface(controller)
    start = time.perf_counter()
    result = simulate(
        plant,
        controller,
        q0,
        v0,
        t_final,
        phase=Phase.GROUND,
        control_rate=control_rate,
        friction_coefficient=friction_coefficient,
        progress=progress,
        max_wall_time=max_wall_time,
        engine=engine,
    )
    wall = time.perf_counter() - start
    metrics = summarize(plant, plan, result, wall_time=wall, friction_coefficient=friction_coefficient)
    return JumpOutcome(plan=plan, result=result, metrics=metrics)
