"""Optimal jumps: the robot's dynamics as CasADi expressions, a multi-phase NLP, IPOPT, the plan.

Needs the optional dependency CasADi, pinned (``pip install 'jumpbot-pin[optimize]'``); importing
:mod:`jumpbot_pin.optimization` without it raises :class:`~jumpbot_pin.errors.OptimizerUnavailableError`.
"""

from .optimizer import optimize_jump
from .plan import PHASES, OptimalPlan, SolveReport
from .problem import OBJECTIVES, JumpProblem

__all__ = ["OBJECTIVES", "PHASES", "JumpProblem", "OptimalPlan", "SolveReport", "optimize_jump"]
