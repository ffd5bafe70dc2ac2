"""The jump optimiser: its symbolic model against Pinocchio per call; whole solves and their tracked runs.

1. Per call from Python, at one state: the CasADi flight dynamics (one call, and mapped over 1000 states)
   against ``pin.aba``; its Jacobian against ``pin.computeABADerivatives`` (agreement checked first).
2. Whole solves (``optimize_jump``, IPOPT + MUMPS, exact Hessian), each followed by the tracked simulation:
   a small problem (the test suite's size) and, without ``--quick``, the default highest vertical jump with
   ideal and RE 40 actuators, the RE 40's longest jump and its long jump of 0.35 m — status, iterations,
   solve time, the plan's and the simulated run's height or distance, landed.

Run: ``.venv/bin/python -m benchmarks.optimizer`` (``--quick``: the small problem only).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

import jumpbot_pin
from benchmarks import environment_line


def _per_call(fun, number: int) -> float:
    start = time.perf_counter()
    for _ in range(number):
        fun()
    return (time.perf_counter() - start) / number


def model_calls(repeats: int) -> None:
    from jumpbot_pin.optimization.casadi_import import ca
    from jumpbot_pin.optimization.phase_dynamics import PhaseDynamics
    from jumpbot_pin.optimization.symbolic import symbolic_robot

    robot = jumpbot_pin.load(actuators="re40")
    model, data = robot.air.model, robot.air.model.createData()
    dyn = PhaseDynamics(symbolic_robot(model))
    rng = np.random.default_rng(0)
    q, v, u = rng.uniform(-0.5, 0.5, 6), rng.uniform(-3, 3, 6), rng.uniform(-10, 10, 3)
    tau = np.r_[0, 0, 0, u]
    x = np.r_[q, v]
    a_sym = np.ravel(dyn.air_rhs(x, u))[6:]
    a_pin = pin.aba(model, data, q, v, tau)
    assert np.max(np.abs(a_sym - a_pin)) <= 1e-9 * np.max(np.abs(a_pin))
    xs, us = ca.SX.sym("x", 12), ca.SX.sym("u", 3)
    jac = ca.Function("flight_jacobian", [xs, us], [ca.jacobian(dyn.air_rhs(xs, us)[6:], ca.vertcat(xs, us))])
    J = np.array(jac(x, u))
    pin.computeABADerivatives(model, data, q, v, tau)
    assert np.allclose(J[:, :6], data.ddq_dq, rtol=1e-7, atol=1e-7 * np.abs(data.ddq_dq).max())
    mapped = dyn.air_rhs.map(1000)
    X, U = np.tile(x[:, None], 1000), np.tile(u[:, None], 1000)
    rows = [
        ("flight dynamics, one call", lambda: dyn.air_rhs(x, u), lambda: pin.aba(model, data, q, v, tau), 1),
        (
            "flight dynamics, mapped over 1000",
            lambda: mapped(X, U),
            lambda: pin.aba(model, data, q, v, tau),
            1000,
        ),
        (
            "Jacobian of q̈ (q, q̇, u)",
            lambda: jac(x, u),
            lambda: pin.computeABADerivatives(model, data, q, v, tau),
            1,
        ),
    ]
    print("\nsymbolic model per evaluation, µs (median of interleaved repeats), RE 40 air model")
    print("| call | CasADi | Pinocchio | ratio |\n|---|---:|---:|---:|")
    for label, sym, bare, per in rows:
        s, b = [], []
        for _ in range(repeats):
            s.append(_per_call(sym, 20 if per > 1 else 2000) / per)
            b.append(_per_call(bare, 2000))
        s_med, b_med = statistics.median(s), statistics.median(b)
        print(f"| {label} | {1e6 * s_med:.2f} | {1e6 * b_med:.2f} | {s_med / b_med:.1f} |")


def solves(quick: bool) -> None:
    from jumpbot_pin.jump.optimal import run_optimal_jump
    from jumpbot_pin.optimization import JumpProblem

    cases = [
        (
            "ideal",
            "small: height 0.2 m, nodes 20 16 12",
            JumpProblem(nodes=(20, 16, 12), substeps=(3, 3, 3), height=0.2),
        )
    ]
    if not quick:
        cases += [
            ("ideal", "highest vertical jump", JumpProblem()),
            ("re40", "highest vertical jump", JumpProblem()),
            ("re40", "longest jump", JumpProblem(objective="distance")),
            ("re40", "long jump 0.35 m", JumpProblem(objective="distance", distance=0.35)),
        ]
    print("\nwhole solves and their tracked runs (IPOPT 3.14.19, MUMPS, exact Hessian)")
    print(
        "| actuators | problem | status | iterations | solve s | plan: apex / distance m | simulated "
        "| landed |"
    )
    print("|---|---|---|---:|---:|---:|---:|:---:|")
    for actuators, label, problem in cases:
        robot = jumpbot_pin.load(actuators=actuators)
        out = run_optimal_jump(robot, problem)
        s, plan = out.metrics.simulated, out.plan
        figure = "distance_m" if problem.objective == "distance" else "jump_height_m"
        planned = plan.distance if problem.objective == "distance" else plan.apex
        print(
            f"| {actuators} | {label} | {plan.report.status} | {plan.report.iterations} | "
            f"{plan.report.solve_time:.1f} | {planned:.3f} | {s[figure]:.3f} | "
            f"{'yes' if out.metrics.landed else 'no'} |"
        )


def main(quick: bool = False) -> None:
    print(environment_line())
    model_calls(3 if quick else 7)
    solves(quick)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    main(parser.parse_args().quick)
