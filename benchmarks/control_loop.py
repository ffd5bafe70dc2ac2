"""The robot's own loops: a controller step beside the bare Pinocchio calls it needs; the simulator's speed.

    .venv/bin/python -m benchmarks.control_loop [--quick]

Three measurements, all side by side with a bare reference timed in the same run:

1. Latency of one :class:`~jumpbot_pin.control.JumpController` step, state → torque, in each regime:
   push-off (Eqs. 9-10 on the ground model, desired joints from the push-off table), flight (Eqs. 9-10 on
   the air model, desired joints from the stop quintic) and landing (COG/trunk task solver, then Eq. 9).
   The states are the rows of a default jump simulated once; the controller is brought to each regime by
   replaying the log up to it. Each controller call is timed alone (``perf_counter_ns``, the timer's own
   cost subtracted), interleaved call by call with the bare Pinocchio calls the step needs on the same
   state: ``pin.crba`` + ``pin.rnea`` of the ground / air model, and for landing also the task solver's
   ``centerOfMass`` (with v), ``computeCentroidalMomentum``, ``crba``, ``nonLinearEffects``,
   ``jacobianCenterOfMass`` and ``centerOfMass`` (with v, a = 0). Before timing, every step's torque is
   checked against Eq. 9 written out with H_new, C_new + g_new from the partitioned H (Eq. 8).
   Targets: median ≤ 10 µs and ≤ 2x the bare calls.
2. Real-time factor (simulated s per wall s) of ``run_jump`` with the default target and t_final = 2 s,
   beside a bare loop of ``pin.aba`` + classical RK4 at a fixed 1 ms step over the same simulated time
   (the ground model for the jump's ground time, the air model for its air time; zero torque, no events,
   no log). Target: ≥ 50x real time.
3. Growth of the wall time with the simulated time: jumps of t_final = 1, 2, 4 s (jump, then standing),
   with the fitted line wall = a + b T and the log-log exponent.

Medians over interleaved repeats; the load average is printed with the results (the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

import jumpbot_pin
from jumpbot_pin.control import JumpController, LandingSettings
from jumpbot_pin.jump import run_jump

from . import environment_line

#: latency targets of one controller step: median in s, and ratio to the bare Pinocchio calls
TARGET_MEDIAN = 10e-6
TARGET_RATIO = 2.0
#: real-time factor target of the default jump
TARGET_RTF = 50.0
#: simulated times of the growth runs, s
GROWTH_TIMES = (1.0, 2.0, 4.0)
#: largest accepted |τ − τ_Eq.9| relative to max(1, |τ|)
EQ9_TOL = 1e-9

MODES = ("push_off", "flight", "landing")
#: the regimes timed are the paper's: its flight (joints out and back) and the landing on the toe tip
TIPTOE = LandingSettings(finish="tiptoe")


@dataclass(frozen=True)
class Latency:
    """Per-call latency of one controller regime and of its bare Pinocchio calls, s."""

    mode: str
    samples: int
    median: float
    p99: float
    bare_median: float
    bare_p99: float
    eq9_error: float

    @property
    def ratio(self) -> float:
        return self.median / self.bare_median


# -- states and controllers in each regime ------------------------------------------------------------------
def jump_log(robot: jumpbot_pin.Jumpbot, t_final: float = 2.0):
    """A default jump, and the log row indices of each regime: {mode: indices}."""
    outcome = run_jump(robot, t_final=t_final, landing=TIPTOE)
    result, plan = outcome.result, outcome.plan
    t, phase = result.t, result.phase
    liftoff = result.first_event("liftoff").time
    touchdowns = [e.time for e in result.events_of("touchdown")]
    ground = phase == "ground"
    rows = {
        "push_off": np.flatnonzero(ground & (t <= plan.duration) & (t < liftoff)),
        "flight": np.flatnonzero((phase == "air") & (t > liftoff) & (t < touchdowns[0])),
        "landing": np.flatnonzero(ground & (t > touchdowns[-1])),
    }
    return outcome, rows


def controller_in(robot, outcome, rows: dict, mode: str) -> tuple[JumpController, np.ndarray]:
    """A fresh JumpController brought to ``mode`` by replaying the log; and the rows to time it on.

    The first row of the regime is replayed (it initialises the flight's stop quintic or the landing's
    braking profile); the remaining rows of the regime do not change the controller's episode.
    """
    result = outcome.result
    controller = JumpController(robot, outcome.plan, landing=TIPTOE)
    first = int(rows[mode][0])
    for i in range(first + 1):
        controller(float(result.t[i]), str(result.phase[i]), result.q[i], result.v[i])
    if controller.mode != mode:
        raise RuntimeError(
            f"replaying the log did not bring the controller to {mode!r} (got {controller.mode!r})"
        )
    return controller, rows[mode][1:]


def _partitioned(H: np.ndarray, b: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (8): H_new = H22 − H21 H11⁻¹ H12 and (C + g)_new = b2 − H21 H11⁻¹ b1, b = C + g."""
    X = np.linalg.solve(H[:p, :p], np.column_stack((H[:p, p:], b[:p])))
    return H[p:, p:] - H[p:, :p] @ X[:, :-1], b[p:] - H[p:, :p] @ X[:, -1]


def eq9_torque(model: pin.Model, p: int, q: np.ndarray, v: np.ndarray, a2c: np.ndarray) -> np.ndarray:
    """τ2c = H_new q̈2c + C_new + g_new (Eq. 9) from H (CRBA) and C + g (nonLinearEffects); (m,)."""
    data = model.createData()
    H = pin.crba(model, data, q)
    H = np.triu(H) + np.triu(H, 1).T
    H_new, b_new = _partitioned(H, pin.nonLinearEffects(model, data, q, v), p)
    return H_new @ a2c + b_new


def eq9_error(controller: JumpController, mode: str, t: float, q: np.ndarray, v: np.ndarray) -> float:
    """Relative gap between the controller's torque and Eq. 9 with the control acceleration of its regime.

    q̈2c is Eq. (10) for push-off (desired joints from ``plan.sample``) and flight (from the episode's stop
    quintic), and the actuated part of the task solver's accelerations for landing.
    """
    gains = controller.gains
    if mode == "landing":
        task = controller.task
        recorded = []
        solve = task.solve

        def spy(*args):
            recorded.append(solve(*args))
            return recorded[-1]

        task.solve = spy
        try:
            tau = controller(t, "ground", q, v)
        finally:
            del task.solve
        reference = eq9_torque(controller.robot.ground.model, 1, q[2:], v[2:], recorded[0][0][1:])
    elif mode == "push_off":
        tau = controller(t, "ground", q, v)
        qd, vd, ad = controller.plan.sample(t)
        a2c = ad[1:] + gains.kp * (qd[1:] - q[3:]) + gains.kd * (vd[1:] - v[3:])
        reference = eq9_torque(controller.robot.ground.model, 1, q[2:], v[2:], a2c)
    else:
        tau = controller(t, "air", q, v)
        qd, vd, ad = controller.flight_reference(t)
        a2c = ad + gains.kp * (qd - q[3:]) + gains.kd * (vd - v[3:])
        reference = eq9_torque(controller.robot.air.model, 3, q, v, a2c)
    tau = np.asarray(tau)
    return float(np.max(np.abs(tau - reference)) / max(1.0, float(np.max(np.abs(reference)))))


def bare_calls(robot: jumpbot_pin.Jumpbot, mode: str):
    """The bare Pinocchio calls one controller step of ``mode`` needs, as f(q6, v6) on pre-sliced arrays."""
    mg, ma = robot.ground.model, robot.air.model
    dg, da, dt = mg.createData(), ma.createData(), mg.createData()
    acc_g, acc_a, zeros = np.zeros(4), np.zeros(6), np.zeros(4)
    crba, rnea = pin.crba, pin.rnea

    if mode == "push_off":

        def bare(q, v):
            crba(mg, dg, q)
            rnea(mg, dg, q, v, acc_g)

    elif mode == "flight":

        def bare(q, v):
            crba(ma, da, q)
            rnea(ma, da, q, v, acc_a)

    else:
        com, centroidal = pin.centerOfMass, pin.computeCentroidalMomentum
        nle, jcom = pin.nonLinearEffects, pin.jacobianCenterOfMass

        def bare(q, v):
            com(mg, dt, q, v, False)
            centroidal(mg, dt, q, v)
            crba(mg, dt, q)
            nle(mg, dt, q, v)
            jcom(mg, dt, q, False)
            com(mg, dt, q, v, zeros, False)

    return bare


def _timer_cost(n: int = 20000) -> float:
    """Median of two back-to-back ``perf_counter_ns`` calls, ns."""
    clock = time.perf_counter_ns
    cost = []
    for _ in range(n):
        a = clock()
        cost.append(clock() - a)
    return float(statistics.median(cost))


def measure_latency(robot, outcome, rows, mode: str, repeats: int, max_states: int) -> Latency:
    """Per-call latency of the controller in ``mode`` and of its bare calls, interleaved call by call."""
    controller, timed = controller_in(robot, outcome, rows, mode)
    result = outcome.result
    picks = timed[np.linspace(0, len(timed) - 1, min(max_states, len(timed))).round().astype(int)]
    states = []
    for i in picks:
        q, v = result.q[i].copy(), result.v[i].copy()
        q.flags.writeable = v.flags.writeable = False  # as the simulator hands them over
        states.append((float(result.t[i]), str(result.phase[i]), q, v))
    error = max(eq9_error(controller, mode, t, q, v) for t, _, q, v in states)
    if error > EQ9_TOL:
        raise RuntimeError(f"{mode}: the controller's torque is not Eq. 9 (relative error {error:.3g})")
    bare = bare_calls(robot, mode)
    # the bare calls get the model's own coordinates, sliced beforehand
    bare_states = [(q[2:].copy(), v[2:].copy()) if phase == "ground" else (q, v) for _, phase, q, v in states]
    clock = time.perf_counter_ns
    overhead = _timer_cost()
    wrapped, reference = [], []
    for t, phase, q, v in states[:10]:  # warm up
        controller(t, phase, q, v)
    for _ in range(repeats):
        for (t, phase, q, v), (qb, vb) in zip(states, bare_states, strict=True):
            a = clock()
            controller(t, phase, q, v)
            b = clock()
            bare(qb, vb)
            c = clock()
            wrapped.append(b - a - overhead)
            reference.append(c - b - overhead)
    w, r = np.array(wrapped) * 1e-9, np.array(reference) * 1e-9
    return Latency(
        mode=mode,
        samples=len(w),
        median=float(np.median(w)),
        p99=float(np.percentile(w, 99)),
        bare_median=float(np.median(r)),
        bare_p99=float(np.percentile(r, 99)),
        eq9_error=error,
    )


# -- simulator speed --------------------------------------------------------------------------------
def bare_loop(model: pin.Model, y0: np.ndarray, t_final: float, h: float = 1e-3) -> np.ndarray:
    """Classical RK4 with pin.aba at a fixed step h, zero torque: the floor of any simulator of this model."""
    data = model.createData()
    nq = model.nq
    tau = np.zeros(model.nv)
    aba = pin.aba

    def f(y):
        return np.concatenate((y[nq:], aba(model, data, y[:nq], y[nq:], tau)))

    y = y0.copy()
    for _ in range(round(t_final / h)):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


def bare_jump(robot, outcome) -> float:
    """Wall time (s) of the bare loop over the jump's ground time (ground model) and air time (air model)."""
    result = outcome.result
    air_time = sum(b - a for p, a, b in result.phase_intervals() if p == "air")
    ground_time = float(result.t[-1]) - air_time
    q0, v0 = result.q[0], result.v[0]
    start = time.perf_counter()
    bare_loop(robot.ground.model, np.r_[q0[2:], v0[2:]], ground_time)
    bare_loop(robot.air.model, np.r_[q0, v0], air_time)
    return time.perf_counter() - start


def timed_jump(robot, t_final: float):
    """(whole run_jump wall s, simulate-only wall s, outcome)."""
    start = time.perf_counter()
    outcome = run_jump(robot, t_final=t_final)
    return time.perf_counter() - start, float(outcome.summary["wall_time_s"]), outcome


def measure_speed(robot, repeats: int) -> dict:
    """Real-time factors of the default 2 s jump and of the bare loop, interleaved repeats."""
    whole, sim, bare = [], [], []
    outcome = None
    for _ in range(repeats):
        w, s, outcome = timed_jump(robot, 2.0)
        whole.append(w)
        sim.append(s)
        bare.append(bare_jump(robot, outcome))
    t_sim = float(outcome.result.t[-1])
    w, s, b = statistics.median(whole), statistics.median(sim), statistics.median(bare)
    return {
        "simulated_s": t_sim,
        "run_jump_wall_s": w,
        "simulate_wall_s": s,
        "bare_wall_s": b,
        "rtf_run_jump": t_sim / w,
        "rtf_simulate": t_sim / s,
        "rtf_bare": t_sim / b,
        "rows": len(outcome.result.t),
    }


def fit_line(x, y) -> tuple[float, float]:
    """Least-squares (intercept a, slope b) of y = a + b x."""
    b, a = np.polyfit(np.asarray(x, float), np.asarray(y, float), 1)
    return float(a), float(b)


def measure_growth(robot, repeats: int) -> dict:
    """Median wall times of jumps of GROWTH_TIMES, the order rotated between repeats."""
    whole = {T: [] for T in GROWTH_TIMES}
    sim = {T: [] for T in GROWTH_TIMES}
    for r in range(repeats):
        order = GROWTH_TIMES[r % len(GROWTH_TIMES) :] + GROWTH_TIMES[: r % len(GROWTH_TIMES)]
        for T in order:
            w, s, _ = timed_jump(robot, T)
            whole[T].append(w)
            sim[T].append(s)
    w = [statistics.median(whole[T]) for T in GROWTH_TIMES]
    s = [statistics.median(sim[T]) for T in GROWTH_TIMES]
    a, b = fit_line(GROWTH_TIMES, w)
    sa, sb = fit_line(GROWTH_TIMES, s)
    exponent = float(np.polyfit(np.log(GROWTH_TIMES), np.log(w), 1)[0])
    return {
        "t_final_s": list(GROWTH_TIMES),
        "run_jump_wall_s": w,
        "simulate_wall_s": s,
        "run_jump_fit": {"intercept_s": a, "slope_s_per_s": b},
        "simulate_fit": {"intercept_s": sa, "slope_s_per_s": sb},
        "loglog_exponent": exponent,
    }


# -- report --------------------------------------------------------------------------------
def _verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"


def main(quick: bool = False, out_dir: Path | None = None) -> None:
    """Print the controller-step, real-time-factor and growth tables; write JSON to ``out_dir`` if given."""
    robot = jumpbot_pin.load(actuators="ideal")  # the paper's robot, comparable with earlier figures
    repeats, states, speed_repeats, growth_repeats = (3, 40, 1, 1) if quick else (40, 150, 5, 3)
    print(environment_line())
    print(f"load average at start: {_load()}{' (quick run)' if quick else ''}")
    outcome, rows = jump_log(robot)
    latencies = [measure_latency(robot, outcome, rows, mode, repeats, states) for mode in MODES]

    print("\ncontroller step, state -> torque (per call, timer cost subtracted; bare: the Pinocchio calls)")
    header = (
        f"  {'step':<10}{'calls':>7}{'median':>10}{'p99':>10}{'bare med':>10}{'bare p99':>10}"
        f"{'ratio':>7}{'Eq.9 err':>10}  {'<=10 us':<8}{'<=2x bare':<9}"
    )
    print(header)
    for lat in latencies:
        print(
            f"  {lat.mode:<10}{lat.samples:>7}{lat.median * 1e6:>7.2f} us{lat.p99 * 1e6:>7.2f} us"
            f"{lat.bare_median * 1e6:>7.2f} us{lat.bare_p99 * 1e6:>7.2f} us{lat.ratio:>7.2f}"
            f"{lat.eq9_error:>10.1e}  {_verdict(lat.median <= TARGET_MEDIAN):<8}"
            f"{_verdict(lat.ratio <= TARGET_RATIO):<9}"
        )
    print("  bare: push_off crba + rnea (ground, 4 DOF); flight crba + rnea (air, 6 DOF);")
    print("        landing (the task solver's calls): centerOfMass x2, computeCentroidalMomentum, crba,")
    print("        nonLinearEffects, jacobianCenterOfMass (ground)")

    speed = measure_speed(robot, speed_repeats)
    print(
        f"\nreal-time factor, default jump, {speed['simulated_s']:.1f} s simulated ({speed['rows']} rows), "
        f"median of {speed_repeats}"
    )
    print(f"  {'loop':<40}{'wall':>10}{'real-time x':>13}{'vs bare':>9}")
    for label, key, rtf in (
        ("run_jump (plan + simulate + summary)", "run_jump_wall_s", "rtf_run_jump"),
        ("simulate only", "simulate_wall_s", "rtf_simulate"),
        ("bare aba + RK4, 1 ms, same phase times", "bare_wall_s", "rtf_bare"),
    ):
        print(
            f"  {label:<40}{speed[key] * 1e3:>7.1f} ms{speed[rtf]:>13.1f}"
            f"{speed[key] / speed['bare_wall_s']:>8.2f}x"
        )
    print(
        f"  target: run_jump >= {TARGET_RTF:.0f}x real time -> {speed['rtf_run_jump']:.1f}x, "
        f"{_verdict(speed['rtf_run_jump'] >= TARGET_RTF)} "
        f"(simulate only: {speed['rtf_simulate']:.1f}x, {_verdict(speed['rtf_simulate'] >= TARGET_RTF)})"
    )

    growth = measure_growth(robot, growth_repeats)
    print(f"\ngrowth with simulated time (jump, then standing), median of {growth_repeats}")
    print(f"  {'t_final':>8}{'run_jump':>12}{'simulate':>12}{'wall/sim s':>12}")
    for T, w, s in zip(
        growth["t_final_s"], growth["run_jump_wall_s"], growth["simulate_wall_s"], strict=True
    ):
        print(f"  {T:>6.1f} s{w * 1e3:>9.1f} ms{s * 1e3:>9.1f} ms{w / T * 1e3:>9.1f} ms")
    fit, sfit = growth["run_jump_fit"], growth["simulate_fit"]
    print(
        f"  run_jump: wall = {fit['intercept_s'] * 1e3:.1f} ms + {fit['slope_s_per_s'] * 1e3:.1f} ms"
        f" per simulated s (marginal {1 / fit['slope_s_per_s']:.1f}x real time);"
        f" log-log exp. {growth['loglog_exponent']:.2f}"
    )
    print(
        f"  simulate: wall = {sfit['intercept_s'] * 1e3:.1f} ms + {sfit['slope_s_per_s'] * 1e3:.1f} ms per "
        f"simulated s"
    )
    print(f"load average at end: {_load()}")

    if out_dir is not None:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        payload = {
            "environment": environment_line(),
            "quick": quick,
            "latency": [dict(vars(lat), ratio=lat.ratio) for lat in latencies],
            "speed": speed,
            "growth": growth,
        }
        (out_dir / "control_loop.json").write_text(json.dumps(payload, indent=2), encoding="utf-8")


def _parse(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few-second run: fewer states and repeats")
    return parser.parse_args(argv)


if __name__ == "__main__":
    main(quick=_parse().quick)
