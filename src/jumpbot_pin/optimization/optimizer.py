"""Solve a :class:`~jumpbot_pin.optimization.problem.JumpProblem` by IPOPT (MUMPS, exact Hessian)."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable

import numpy as np

from ..dynamics.jumpbot import Jumpbot
from ..errors import OptimizationError
from .plan import OptimalPlan, SolveReport
from .problem import JumpProblem
from .transcription import JumpTranscription

__all__ = ["optimize_jump", "SUBSTEPS"]

#: RK4 sub-steps per shooting interval in the dense reference
SUBSTEPS = 10


def optimize_jump(
    robot: Jumpbot,
    problem: JumpProblem | None = None,
    progress: Callable[[int, float, float], None] | None = None,
) -> OptimalPlan:
    """The optimal jump of ``problem`` for ``robot`` (its actuators' envelope).

    Args:
        robot: the :class:`~jumpbot_pin.dynamics.Jumpbot` (ideal or RE 40 actuators).
        problem: what to optimise (default: the highest vertical jump).
        progress: called after every IPOPT iteration with (iteration, objective, primal infeasibility).

    Raises:
        OptimizationError: IPOPT did not converge to a point that meets the constraints (status, iterations
            and the largest violation attached).
    """
    problem = problem or JumpProblem()
    start = time.perf_counter()
    nlp = JumpTranscription(robot, problem)
    opti = nlp.opti
    build_time = time.perf_counter() - start
    options = {
        "max_iter": problem.max_iterations,
        "tol": problem.tolerance,
        "linear_solver": "mumps",
        "print_level": 0,
        "sb": "yes",
        "max_wall_time": problem.max_wall_time,
    }
    opti.solver("ipopt", {"print_time": False}, options)
    if progress is not None:

        def report(i):
            progress(int(i), float(opti.debug.value(opti.f)), _violation(opti, opti.debug))

        opti.callback(report)
    start = time.perf_counter()
    try:
        with _without_interrupt_warnings():
            solution = opti.solve()
    except RuntimeError:
        solution = opti.debug
    solve_time = time.perf_counter() - start
    stats = opti.stats()
    violation = _violation(opti, solution)
    status = str(stats.get("return_status", "unknown"))
    success = bool(stats.get("success", False))
    iterations = int(stats.get("iter_count", 0))
    if not success or violation > 1e-6:
        raise OptimizationError(
            f"no {problem.objective} jump meets the constraints", status, iterations, violation
        )
    report = SolveReport(
        status=status,
        success=success,
        iterations=iterations,
        solve_time=solve_time,
        build_time=build_time,
        violation=violation,
        objective=float(solution.value(opti.f)),
        variables=int(opti.nx),
        constraints=int(opti.ng),
    )
    values = {name: np.atleast_2d(solution.value(var)) for name, var in nlp.variables.items()}
    return _plan(nlp, values, report)


class _DropInterruptWarnings:
    """A stand-in for ``sys.stderr`` that drops CasADi's ``KeyboardInterruptException`` warning lines.

    CasADi reports a Ctrl-C caught inside an evaluation as a warning on stderr before IPOPT stops with
    ``User_Requested_Stop``; the command line reports the interrupt itself, in one line.
    """

    def __init__(self, stream) -> None:
        self.stream = stream
        self.pending = ""

    def write(self, text: str) -> int:
        self.pending += text
        *lines, self.pending = self.pending.split("\n")
        for line in lines:
            if "KeyboardInterruptException" not in line:
                self.stream.write(line + "\n")
        if self.pending and "\r" in self.pending:  # a progress line: show it now
            self.stream.write(self.pending)
            self.pending = ""
        return len(text)

    def flush(self) -> None:
        if self.pending and "KeyboardInterruptException" not in self.pending:
            self.stream.write(self.pending)
            self.pending = ""
        self.stream.flush()

    def __getattr__(self, name):
        return getattr(self.stream, name)


@contextlib.contextmanager
def _without_interrupt_warnings():
    """``sys.stderr`` without CasADi's interrupt warnings for the duration of a solve."""
    previous = sys.stderr
    sys.stderr = _DropInterruptWarnings(previous)
    try:
        yield
    finally:
        sys.stderr.flush()
        sys.stderr = previous


def _violation(opti, solution) -> float:
    g = np.ravel(solution.value(opti.g))
    lo, hi = np.ravel(solution.value(opti.lbg)), np.ravel(solution.value(opti.ubg))
    return float(max(np.max(lo - g, initial=0.0), np.max(g - hi, initial=0.0)))


def _plan(nlp: JumpTranscription, x: dict, report: SolveReport) -> OptimalPlan:
    """The :class:`OptimalPlan` of a solution's values (see plan.py for the rows)."""
    d, p = nlp.dynamics, nlp.problem
    n1, n2, n3 = p.nodes
    T = [float(x[f"T{k}"][0, 0]) for k in "123"]
    X1, U1, X2, U2, X3, U3 = (x[k] for k in ("X1", "U1", "X2", "U2", "X3", "U3"))
    x_td = float(X2[0, -1])
    foot = np.array([x_td, 0.0, nlp.flat_angle])
    air1 = np.array(d.ground_to_air.map(n1 + 1)(X1))
    air3 = np.vstack([np.tile(foot[:, None], n3 + 1), X3[:3], np.zeros((3, n3 + 1)), X3[3:]])
    held = [np.column_stack([U, U[:, -1]]) for U in (U1, U2, U3)]
    ground = np.array(d.ground_force.map(n1 + 1)(X1, held[0]))
    flat = np.array(d.flat_force.map(n3 + 1)(X3, held[2], foot))
    tip = np.hstack([ground, np.zeros((2, n2 + 1)), flat[:2]])
    heel = np.r_[np.zeros(n1 + 1 + n2 + 1), flat[2]]
    times = np.r_[
        np.linspace(0, T[0], n1 + 1),
        T[0] + np.linspace(0, T[1], n2 + 1),
        T[0] + T[1] + np.linspace(0, T[2], n3 + 1),
    ]
    states = np.hstack([air1, X2, air3])
    phases = np.array(["push_off"] * (n1 + 1) + ["flight"] * (n2 + 1) + ["landing"] * (n3 + 1))
    reference = {
        "push_off": _dense(d.step("push_off", 1), d.ground_rhs, X1, U1, T[0], slice(0, 4), ()),
        "flight": _dense(d.step("flight", 1), d.air_rhs, X2, U2, T[1], slice(2, 6), ()),
        "landing": _dense(d.step("landing", 1), d.flat_rhs, X3, U3, T[2], slice(0, 3), (foot,)),
    }
    t, q, v, a = reference["landing"]  # (the foot angle, held flat)
    zero = np.zeros((len(t), 1))
    reference["landing"] = (
        t,
        np.hstack([zero + nlp.flat_angle, q]),
        np.hstack([zero, v]),
        np.hstack([zero, a]),
    )
    for k, name in enumerate(("flight", "landing")):
        t, q, v, a = reference[name]
        reference[name] = (t + sum(T[: k + 1]), q, v, a)
    com_velocity = np.ravel(nlp.symbolic.com_velocity(X2[:6, 0], X2[6:, 0]))
    return OptimalPlan(
        objective=p.objective,
        actuators=nlp.robot.actuators.kind,
        t=times,
        phase=phases,
        q=states[:6].T.copy(),
        v=states[6:].T.copy(),
        tau=np.hstack(held).T.copy(),
        tip_force=tip.T.copy(),
        heel_force=heel,
        durations=np.array(T),
        apex=float(com_velocity[1] ** 2 / (2 * nlp.symbolic.gravity)),
        distance=x_td,
        report=report,
        reference=reference,
        settings=_settings(p),
    )


def _dense(step, rhs, X, U, T, joints: slice, extra: tuple):
    """(t, q, q̇, q̈) of the ``joints`` columns at SUBSTEPS points per interval, each from its own node."""
    n = U.shape[1]
    h = T / n / SUBSTEPS  # (finer than the plan's own steps: the reference is the torques' true motion)
    rows = [X[:, :-1]]
    state = X[:, :-1]
    for _ in range(SUBSTEPS - 1):
        state = np.array(step.map(n)(state, U, h, *extra))
        rows.append(state)
    stacked = np.stack(rows, axis=2).reshape(X.shape[0], n * SUBSTEPS)  # interval-major, sub-step minor
    stacked = np.column_stack([stacked, X[:, -1]])
    controls = np.column_stack([np.repeat(U, SUBSTEPS, axis=1), U[:, -1]])
    derivative = np.array(rhs.map(stacked.shape[1])(stacked, controls, *extra))
    half = X.shape[0] // 2
    t = np.linspace(0.0, T, n * SUBSTEPS + 1)
    q = stacked[:half][joints].T
    v = stacked[half:][joints].T
    a = derivative[half:][joints].T
    return t, q.copy(), v.copy(), a.copy()


def _settings(problem: JumpProblem) -> dict:
    out = {}
    for name in problem.__dataclass_fields__:
        value = getattr(problem, name)
        if name == "crouch":
            value = {k: getattr(value, k) for k in value.__dataclass_fields__}
        out[name] = list(value) if isinstance(value, tuple) else value
    return out
