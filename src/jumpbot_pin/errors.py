"""Exceptions of jumpbot-pin: one root, :class:`JumpbotError`, and one subclass per kind of bad input.

Every exception says what was wrong in its message and carries the offending name and value as attributes,
so a caller can react to it without parsing text.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "JumpbotError",
    "DescriptionError",
    "InvalidArgumentError",
    "InfeasibleJumpError",
    "SimulationError",
    "JumpPlanningError",
    "ViewerError",
    "ResultFileError",
    "OptimizerUnavailableError",
    "CompiledCoreUnavailableError",
    "OptimizationError",
]


class JumpbotError(Exception):
    """Root of every error raised by jumpbot-pin."""


class DescriptionError(JumpbotError):
    """The robot description (URDF) is unusable.

    Attributes:
        element: name of the offending link or joint, or the file path when the file itself is bad.
        problem: short description of what is wrong.
    """

    def __init__(self, element: str, problem: str) -> None:
        self.element = element
        self.problem = problem
        super().__init__(f"{element}: {problem}")


class InvalidArgumentError(JumpbotError, ValueError):
    """An argument of a public function has the wrong shape, type or a non-finite / out-of-range value.

    Attributes:
        argument: name of the argument.
        value: the value received (arrays as given).
        problem: short description of what is wrong.
    """

    def __init__(self, argument: str, problem: str, value: Any = None) -> None:
        self.argument = argument
        self.value = value
        self.problem = problem
        super().__init__(f"argument '{argument}': {problem}")


class InfeasibleJumpError(JumpbotError):
    """A requested jump needs more than the motors can give.

    Attributes:
        requested: the requested jump height in m.
        largest_feasible: the largest jump height in m found feasible with the same settings (None if none).
        peak_torque: the peak motor torque in N m the request would need (NaN when another limit is hit).
        limit: the motor torque limit, N m. margin: torque kept free for feedback, N m.
        reason: what makes it infeasible when it is not the torque (a joint speed or angle limit).
    """

    def __init__(
        self,
        requested: float,
        largest_feasible: float | None,
        peak_torque: float,
        limit: float,
        margin: float = 0.0,
        reason: str | None = None,
    ):
        self.requested = requested
        self.largest_feasible = largest_feasible
        self.peak_torque = peak_torque
        self.limit = limit
        self.margin = margin
        self.reason = reason
        best = "none" if largest_feasible is None else f"{largest_feasible:.3f} m"
        if reason is None:
            allowed = f"the {limit:.1f} N m motor limit"
            if margin:
                allowed += f" less {margin:.1f} N m kept for feedback"
            reason = f"needs {peak_torque:.1f} N m, above {allowed}"
        super().__init__(
            f"a {requested:.3f} m jump {reason}; largest feasible height with these settings: {best}"
        )


class SimulationError(JumpbotError):
    """The hybrid simulation cannot start or continue (bad initial state, integrator failure).

    Attributes:
        time: simulation time in s at which the problem arose (None before the start).
        problem: short description.
    """

    def __init__(self, problem: str, time: float | None = None) -> None:
        self.time = time
        self.problem = problem
        where = "" if time is None else f" at t = {time:.6f} s"
        super().__init__(f"simulation{where}: {problem}")


class JumpPlanningError(JumpbotError):
    """The desired push-off motion breaks a constraint other than torque (joint limit, heel, profile).

    Attributes:
        constraint: which constraint ("joint_limit", "heel", "speed", "profile", "pose").
        problem: what is wrong. time: time along the push-off, s (None when not tied to a time).
    """

    def __init__(self, constraint: str, problem: str, time: float | None = None) -> None:
        self.constraint = constraint
        self.problem = problem
        self.time = time
        super().__init__(problem if time is None else f"{problem} (at t = {time:.3f} s of the push-off)")


class ViewerError(JumpbotError):
    """The viewer cannot do what was asked (no server answered, no browser, a render failed).

    Attributes:
        problem: short description of what went wrong.
    """

    def __init__(self, problem: str) -> None:
        self.problem = problem
        super().__init__(problem)


class ResultFileError(InvalidArgumentError):
    """A saved simulation result (``SimulationResult.load``) is unreadable, too large or breaks its format.

    An :class:`InvalidArgumentError` of the argument "path" (``value``: the path).

    Attributes:
        path: the file, as a string.
        member: the archive member at fault ("t", "q", "_meta", …, or the unknown member's name), or None
            when the file as a whole is (missing, not a zip archive, too large in total).
        problem: what is wrong.
    """

    def __init__(self, path: str, member: str | None, problem: str) -> None:
        super().__init__("path", problem, str(path))
        self.path = str(path)
        self.member = member
        where = "" if member is None else f", member '{member}'"
        self.args = (f"result file {self.path}{where}: {problem}",)

    def __reduce__(self):
        return (type(self), (self.path, self.member, self.problem))


class OptimizerUnavailableError(JumpbotError):
    """The jump optimiser cannot run: its optional dependency (CasADi, pinned) is missing or another version.

    Attributes:
        problem: what is missing and how to install it.
    """

    def __init__(self, problem: str) -> None:
        self.problem = problem
        super().__init__(problem)


class CompiledCoreUnavailableError(JumpbotError):
    """The compiled core was asked for (``engine="compiled"``) but is not built or does not match Pinocchio.

    Attributes:
        problem: why (no compiler at install time, another pin version than at build time, …).
    """

    def __init__(self, problem: str) -> None:
        self.problem = problem
        super().__init__(f"the compiled core is not available: {problem} (engine='python' runs without it)")


class OptimizationError(JumpbotError):
    """The jump optimiser found no plan that meets its constraints.

    Attributes:
        status: IPOPT's return status (e.g. "Infeasible_Problem_Detected", "Maximum_Iterations_Exceeded").
        iterations: IPOPT iterations done. violation: largest constraint violation of the last iterate.
        problem: short description.
    """

    def __init__(self, problem: str, status: str, iterations: int, violation: float) -> None:
        self.problem = problem
        self.status = status
        self.iterations = iterations
        self.violation = violation
        super().__init__(
            f"{problem} (IPOPT: {status} after {iterations} iterations, largest violation {violation:.2e})"
        )

    def __reduce__(self):
        return (type(self), (self.problem, self.status, self.iterations, self.violation))
