"""Speed of the hybrid simulator, as real-time factors measured side by side with a bare ABA + RK4 loop.

    .venv/bin/python -m benchmarks.simulation_speed [--quick]

Rows: (a) a passive flight, (b) a 1.5 s ground run under a joint PD controller at 1 kHz that ends in a
push-off
and a flight, (c) the same with the RE 40 envelope, (d) 1.5 s standing flat-footed (tip and heel held: a
contact phase, the KKT system with M⁻¹ at every right-hand side) under a joint PD with gravity compensation
at 1 kHz, and the bare loop (pin.aba on the 4-DOF ground model + classical RK4, 1 ms step, zero torque,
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
from jumpbot_pin.dynamics.foot_contact import FloorContacts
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


def flat_stance_pose(robot, knee: float = 0.35, hip: float = -0.2, friction_coefficient: float = 0.8):
    """Air coordinates standing flat-footed: the tip at the origin, the foot at its flat angle, knee and hip
    given and the ankle chosen so that the COG is above the middle of the foot (between tip and heel)."""
    floor = FloorContacts(robot.air.model, friction_coefficient)
    flat = floor.flat_angle

    def offset(ankle: float) -> float:
        q = np.r_[0.0, 0.0, flat, ankle, knee, hip]
        return robot.air.com(q)[0] - 0.5 * floor.heel(q)[0]

    ankle = brentq(offset, -1.6, -0.3, xtol=1e-14)
    return np.r_[0.0, 0.0, flat, ankle, knee, hip]


def stance_controller(robot, target, kp: float = 60.0, kd: float = 1.5):
    """Joint PD towards ``target`` with gravity compensation on the floor (the foot held: g of the joints)."""
    target = np.asarray(target, dtype=float)
    model = robot.air.model
    data = model.createData()

    def controller(t, phase, q, v):
        gravity = pin.computeGeneralizedGravity(model, data, q)[3:] if phase != "air" else 0.0
        return kp * (target - q[3:]) - kd * v[3:] + gravity

    return controller


def flat_stance_run(robot, t_final: float = 1.5):
    """A zero-argument callable: ``simulate`` standing flat-footed at :func:`flat_stance_pose` for t_final s
    under :func:`stance_controller` at 1 kHz (phase "ground" at the start; the heel is on the floor, so the
    simulator puts the foot flat at t = 0)."""
    q0 = flat_stance_pose(robot)
    controller = stance_controller(robot, q0[3:])
    return lambda: simulate(robot, controller, q0, np.zeros(6), t_final, "ground", stop_on=())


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
    flat_stance = flat_stance_run(robot, t_run)
    results["flat stance"] = flat_stance()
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
        "(d) flat stance, PD, 1 kHz": (t_run, _best_time(flat_stance, repeats)),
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
    stance = results["flat stance"]
    drift = float(np.max(np.abs(stance.q - stance.q[0])))
    print(
        f"flat stance: phases {dict(Counter(stance.phase.tolist()))}, "
        f"events {dict(Counter(e.kind for e in stance.events))}, largest |q - q0| {drift:.1e}"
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
