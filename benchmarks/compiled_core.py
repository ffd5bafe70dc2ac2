"""The compiled core beside the Python path and the bare loops, measured side by side in one run.

    .venv/bin/python -m benchmarks.compiled_core [--quick] [--samples N]

1. The default jump's simulation (``simulate`` of the 0.10 m jump, RE 40, 2 s at 1 kHz, with its log and
   derived quantities): the Python engine; the compiled loop calling the Python jump controller back; the
   compiled loop with the compiled jump law; the same with ``pinocchio::aba`` in place of the generated ABA
   (``cpp/planar_aba.hpp``); beside the bare Python loop of ``pin.aba`` + classical RK4 at 1 ms over the
   same 2 s (the 6-DOF air model, zero torque, no events, no log) and the same bare loop in C++. Best of N,
   interleaved. Targets: compiled ≤ 0.5× the bare Python loop, ≥ 12× faster than Python. Then one
   right-hand side of each phase (its ABA and the envelope) in C++, generated ABA vs ``pinocchio::aba``.
2. A Monte Carlo batch: ``run_trial`` of N realistic perturbed robots (the robust controller behind the
   hardware loop, in process), Python engine vs compiled; the same rows to 1e-7.
3. The controller step: one compiled jump-law call in each mode (states of a default jump) beside the
   Pinocchio calls it makes, timed alone in C++ on the same models and data. Target: ≤ 1.5×.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import jumpbot_pin
from jumpbot_pin import compiled
from jumpbot_pin.compiled.jump_law import KIND, CompiledJumpController
from jumpbot_pin.control.jump_controller import JumpController
from jumpbot_pin.numerics.integrators import rk4_second_order_step
from jumpbot_pin.planning.feasibility import plan_push_off
from jumpbot_pin.planning.target import JumpTarget
from jumpbot_pin.simulation.simulator import HybridSimulator, SimulationSettings, simulate

from . import environment_line, write_result

TARGET_BARE_RATIO = 0.5
TARGET_SPEEDUP = 12.0
TARGET_STEP_RATIO = 1.5


def bare_python_loop(model, t_final: float = 2.0, h: float = 1e-3) -> float:
    """Wall time of the bare Python loop: pin.aba + classical RK4 at a fixed step over t_final, s."""
    data = model.createData()
    q, v, tau = pin.neutral(model), np.zeros(model.nv), np.zeros(model.nv)

    def acceleration(t, q, v):
        return pin.aba(model, data, q, v, tau)

    start = time.perf_counter()
    for i in range(round(t_final / h)):
        q, v = rk4_second_order_step(acceleration, i * h, q, v, h)
    return time.perf_counter() - start


def jump_runs(robot, plan):
    """The default jump's simulation on each path, as zero-argument callables returning the result."""

    def run(controller_class, engine):
        def go():
            controller = controller_class(robot, plan)
            q0, v0 = controller.initial_state
            return simulate(robot, controller, q0, v0, 2.0, phase="ground", engine=engine)

        return go

    def with_pinocchio_aba():
        controller = CompiledJumpController(robot, plan)
        q0, v0 = controller.initial_state
        settings = SimulationSettings(2.0, "ground").for_robot(robot)
        sim = HybridSimulator(robot, controller, settings, engine="compiled")
        sim.fast.plant.set_generated_aba(False)
        return sim.run(np.asarray(q0, dtype=float), np.asarray(v0, dtype=float))

    return {
        "python": run(JumpController, "python"),
        "compiled loop, Python controller": run(JumpController, "compiled"),
        "compiled loop and jump law": run(CompiledJumpController, "compiled"),
        "the same, pinocchio::aba": with_pinocchio_aba,
    }


def phase_rhs(calls: int) -> dict:
    """ns for one right-hand side of each phase in C++: the generated ABA against pinocchio::aba."""
    from jumpbot_pin.dynamics.foot_contact import FloorContacts
    from jumpbot_pin.simulation.phases import flat_foot_model

    robot = jumpbot_pin.load()
    flat = flat_foot_model(robot, FloorContacts(robot.air.model, 0.0).flat_angle)
    models = (robot.air.model, robot.ground.model, flat)
    plant = compiled.core().Plant(*(compiled.model_bytes(m) for m in models))
    rng = np.random.default_rng(1)
    out = {}
    print(f"  one right-hand side (ABA) in C++, ns, best of 5 x {calls}:")
    for kind, name in enumerate(("air (6 DOF)", "tip hinge (4)", "flat foot (3)")):
        n = (6, 4, 3)[kind]
        y, torque = rng.uniform(-1.0, 1.0, 2 * n), rng.uniform(-5.0, 5.0, 3)
        plant.set_generated_aba(True)
        generated = plant.time_rhs(kind, y, torque, torque, calls)
        plant.set_generated_aba(False)
        generic = plant.time_rhs(kind, y, torque, torque, calls)
        out[name] = {"generated_ns": generated, "pinocchio_ns": generic}
        print(f"    {name:14s} generated {generated:6.0f}   pinocchio::aba {generic:6.0f}   "
              f"{generic / generated:4.1f}x")
    return out


def default_jump(repeats: int) -> dict:
    robot = jumpbot_pin.load()
    plan = plan_push_off(robot, JumpTarget())
    runs = jump_runs(robot, plan)
    plant = compiled.core().Plant(
        *(compiled.model_bytes(m) for m in (robot.air.model, robot.ground.model, robot.ground.model))
    )
    q0, zero = pin.neutral(robot.air.model), np.zeros(6)
    best = {name: float("inf") for name in (*runs, "bare Python aba + RK4", "bare C++ aba + RK4")}
    results = {}
    for _ in range(repeats):  # interleaved
        for name, go in runs.items():
            start = time.perf_counter()
            results[name] = go()
            best[name] = min(best[name], time.perf_counter() - start)
        best["bare Python aba + RK4"] = min(best["bare Python aba + RK4"], bare_python_loop(robot.air.model))
        start = time.perf_counter()
        plant.aba_air_rk4_loop(q0, zero, zero, 1e-3, 2000)
        best["bare C++ aba + RK4"] = min(best["bare C++ aba + RK4"], time.perf_counter() - start)
    reference = results["python"]
    bare = best["bare Python aba + RK4"]
    print(f"  default jump, 2 s simulated, best of {repeats} (interleaved):")
    for name, wall in best.items():
        print(
            f"    {name:36s} {wall * 1e3:8.1f} ms   {wall / bare:5.2f}x bare Python   "
            f"{2.0 / wall:6.1f}x real time"
        )
    agreement = {}
    for name, result in results.items():
        dq, dv = np.abs(result.q - reference.q).max(), np.abs(result.v - reference.v).max()
        agreement[name] = float(max(dq, dv))
    fast = best["compiled loop and jump law"]
    print(f"    agreement with Python (max |Δq|, |Δv|): {agreement}")
    print(
        f"    compiled / bare Python = {fast / bare:.2f} (target ≤ {TARGET_BARE_RATIO}); "
        f"Python / compiled = {best['python'] / fast:.1f}x (target ≥ {TARGET_SPEEDUP})"
    )
    return {"wall_s": best, "agreement": agreement, "compiled_over_bare": fast / bare,
            "speedup": best["python"] / fast}


def monte_carlo(samples: int) -> dict:
    from jumpbot_pin.robustness.perturbation import Perturbation
    from jumpbot_pin.robustness.trial import TrialSpec, run_trial

    spec = TrialSpec(perturbation=Perturbation.realistic(), controller="robust")
    walls, rows = {}, {}
    for engine in ("python", "compiled"):
        os.environ["JUMPBOT_ENGINE"] = engine
        try:
            start = time.perf_counter()
            rows[engine] = [run_trial(spec.to_dict(), i) for i in range(samples)]
            walls[engine] = time.perf_counter() - start
        finally:
            del os.environ["JUMPBOT_ENGINE"]
    worst, worst_key = 0.0, None
    for a, b in zip(rows["python"], rows["compiled"], strict=True):
        for key, value in a.items():
            if isinstance(value, float) and np.isfinite(value) and key != "wall_time_s":
                gap = abs(value - b[key]) / (1 + abs(value))
                if gap > worst:
                    worst, worst_key = gap, key
    success = {engine: sum(bool(r["success"]) for r in rows[engine]) for engine in rows}
    bare = bare_python_loop(jumpbot_pin.load().air.model) * samples
    print(f"  Monte Carlo batch: {samples} realistic robots, robust controller, in process:")
    for engine, wall in walls.items():
        rate = samples / wall * 60
        print(f"    {engine:9s} {wall:7.1f} s  ({rate:5.1f} trials/min, {success[engine]} landed)")
    print(f"    bare Python aba + RK4 for the same simulated time: {bare:.1f} s")
    ratio = walls["python"] / walls["compiled"]
    print(f"    Python / compiled = {ratio:.2f}x; rows agree to {worst:.1e} (relative; worst: {worst_key})")
    return {"wall_s": walls, "success": success, "bare_python_s": bare, "row_agreement": worst,
            "row_agreement_worst_key": worst_key}


def controller_step(calls: int) -> dict:
    robot = jumpbot_pin.load()
    plan = plan_push_off(robot, JumpTarget())
    log = simulate(robot, JumpController(robot, plan), *JumpController(robot, plan).initial_state, 2.0,
                   engine="python")
    liftoff, touchdown, heel = (e.time for e in log.events[:3])
    picks = {"push_off": 0.5 * liftoff, "flight": 0.5 * (liftoff + touchdown),
             "landing": 0.5 * (touchdown + heel), "standing": 1.2}
    out = {}
    print(f"  controller step (compiled jump law) vs its Pinocchio calls in C++, ns, best of 5 x {calls}:")
    for mode, when in picks.items():
        controller = CompiledJumpController(robot, plan)
        stop = int(np.searchsorted(log.t, when))
        for i in range(stop + 1):  # replay the log up to the row: the law is in that mode
            controller(log.t[i], log.phase[i], log.q[i], log.v[i])
        assert controller.mode == mode, (controller.mode, mode)
        kind = KIND[log.phase[stop]]
        law = controller.compiled_law
        q, v = np.ascontiguousarray(log.q[stop]), np.ascontiguousarray(log.v[stop])
        step = law.time_torque(log.t[stop], kind, q, v, calls)[0]
        bare = law.time_pinocchio_calls(kind, q, v, calls)[0]
        out[mode] = {"step_ns": step, "pinocchio_ns": bare, "ratio": step / bare}
        print(f"    {mode:9s} step {step:7.0f}   Pinocchio calls {bare:7.0f}   ratio {step / bare:4.2f}")
    print(f"    target: ratio ≤ {TARGET_STEP_RATIO}")
    return out


def main(quick: bool = False, samples: int = 100, out_dir: Path | None = None) -> None:
    print(environment_line())
    if not compiled.available():
        print(f"  skipped: {compiled.unavailable_reason()}")
        return
    result = {
        "default_jump": default_jump(1 if quick else 5),
        "phase_rhs": phase_rhs(2000 if quick else 20000),
        "controller_step": controller_step(2000 if quick else 20000),
        "monte_carlo": monte_carlo(4 if quick else samples),
    }
    write_result(result, "compiled_core", quick, out_dir)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    main(args.quick, args.samples, args.out)
