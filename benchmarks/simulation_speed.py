"""Speed of the hybrid simulator, as real-time factors measured side by side with a bare ABA + RK4 loop.

    .venv/bin/python -m benchmarks.simulation_speed [--quick]

Rows: (a) a passive flight, (b) a 1.5 s ground run under a joint PD controller at 1 kHz that ends in a
push-off
and a flight, and the bare loop (pin.aba on the 4-DOF ground model + classical RK4, 1 ms step, zero torque,
no events, no log) over the same 1.5 s. The ratio bare / simulator is the simulator's overhead.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections import Counter

import numpy as np
import pinocchio as pin
from scipy.optimize import brentq

import jumpbot_pin
from jumpbot_pin.simulation import simulate

from .control_loop import bare_loop


def _best_time(run, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def balanced_pose(robot, joints) -> np.ndarray:
    """Air coordinates with the tip at the origin and q3 chosen so the COG is above the tip."""
    joints = np.asarray(joints, dtype=float)
    q3 = brentq(lambda a: robot.air.com(np.r_[0.0, 0.0, a, joints])[0], -1.2, 1.2, xtol=1e-14)
    return np.r_[0.0, 0.0, q3, joints]


def push_off_controller(robot, crouch, stretch, t_push: float, kp: float = 60.0, kd: float = 1.5):
    """Joint PD with gravity compensation towards ``crouch``, then towards ``stretch`` from ``t_push`` on."""
    crouch = np.asarray(crouch, dtype=float)
    stretch = np.asarray(stretch, dtype=float)
    model = robot.air.model
    data = model.createData()

    def controller(t, phase, q, v):
        target = crouch if t < t_push else stretch
        gravity = pin.computeGeneralizedGravity(model, data, q)[3:]
        return kp * (target - q[3:]) - kd * v[3:] + (gravity if phase == "ground" else 0.0)

    return controller


def main(quick: bool = False) -> None:
    robot = jumpbot_pin.load(actuators="ideal")  # the paper's robot, comparable with earlier figures
    re40 = jumpbot_pin.load(actuators="re40")  # motors limited to their torque-speed envelope at every stage
    repeats = 1 if quick else 3
    crouch = np.array([-0.9, 1.6, -0.9])
    stretch = np.array([0.2, 0.05, -0.1])
    q_stand = balanced_pose(robot, crouch)
    controller = push_off_controller(robot, crouch, stretch, t_push=0.3)
    t_run = 1.5

    q_fly = np.array([0.0, 1.0, 0.3, -0.4, 0.6, -0.3])
    v_fly = np.array([0.3, 1.0, 2.0, -1.0, 1.5, 0.5])
    t_fly = 0.4

    def zero(t, phase, q, v):
        return np.zeros(3)

    results = {}
    results["ground/air PD run"] = simulate(robot, controller, q_stand, np.zeros(6), t_run, stop_on=())
    timings = {
        "(a) passive flight": (
            t_fly,
            _best_time(lambda: simulate(robot, zero, q_fly, v_fly, t_fly, "air", stop_on=()), repeats),
        ),
        "(b) ground/air PD run, 1 kHz": (
            t_run,
            _best_time(lambda: simulate(robot, controller, q_stand, np.zeros(6), t_run, stop_on=()), repeats),
        ),
        "(c) the same with the RE 40 envelope": (
            t_run,
            _best_time(
                lambda: simulate(
                    re40,
                    push_off_controller(re40, crouch, stretch, t_push=0.3),
                    q_stand,
                    np.zeros(6),
                    t_run,
                    stop_on=(),
                ),
                repeats,
            ),
        ),
        "bare aba + RK4, 1 ms": (
            t_run,
            _best_time(
                lambda: bare_loop(robot.ground.model, np.r_[q_stand[2:], np.zeros(4)], t_run), repeats
            ),
        ),
    }
    print(
        f"jumpbot-pin {jumpbot_pin.__version__}, pinocchio {pin.__version__}, numpy {np.__version__}, "
        f"Python {platform.python_version()}"
    )
    run = results["ground/air PD run"]
    kinds = Counter(e.kind for e in run.events)
    print(
        f"PD run: {len(run.phase_intervals())} phases, "
        f"first lift-off at {run.first_event('liftoff').time:.4f} s, "
        f"{len(run.t)} rows, events {dict(kinds)}"
    )
    print(f"{'case':34s} {'sim time/s':>10s} {'wall/ms':>9s} {'real-time x':>12s}")
    for name, (sim_time, wall) in timings.items():
        print(f"{name:34s} {sim_time:10.2f} {wall * 1e3:9.1f} {sim_time / wall:12.1f}")
    ratio = timings["(b) ground/air PD run, 1 kHz"][1] / timings["bare aba + RK4, 1 ms"][1]
    print(f"simulator / bare loop wall-time ratio for the same 1.5 s: {ratio:.2f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one repetition instead of the best of three")
    main(parser.parse_args().quick)
