"""Cost per call of the public API next to the bare Pinocchio calls that produce the same arrays.

For one state of each model (air, 6 DOF; ground, 4 DOF) every API function is timed against the bare
Pinocchio call(s) giving the same numbers; each pair is checked to agree before it is timed. Timings are
medians over interleaved repeats (wrapper, bare, wrapper, bare, …) so drifts in machine speed hit both.
The last row of each table times the set H, C, g, COG, COG Jacobian called one by one; the target is that
set within 1.5x of bare Pinocchio.

Run: ``.venv/bin/python -m benchmarks.api_calls`` (``--quick`` for a short run).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import jumpbot_pin

TARGET = 1.5


def _per_call(fun: Callable[[], object], number: int) -> float:
    start = time.perf_counter()
    for _ in range(number):
        fun()
    return (time.perf_counter() - start) / number


def compare(wrapper: Callable[[], object], bare: Callable[[], object], repeats: int, number: int):
    """Median cost per call (s) of ``wrapper`` and ``bare``, timed in interleaved repeats."""
    wrapper(), bare()  # warm up
    w, b = [], []
    for _ in range(repeats):
        w.append(_per_call(wrapper, number))
        b.append(_per_call(bare, number))
    return statistics.median(w), statistics.median(b)


def _cases(robot: jumpbot_pin.Jumpbot, name: str):
    """[(label, wrapper, bare)] for one model at a fixed state."""
    m = robot.air if name == "air" else robot.ground
    model = m.model
    bare_data = model.createData()
    model0 = model.copy()
    model0.gravity = pin.Motion.Zero()
    data0 = model0.createData()
    rng = np.random.default_rng(1)
    q = rng.uniform(-0.8, 0.8, m.nq)
    v = rng.normal(size=m.nv)
    tau = rng.uniform(-10, 10, 3)
    tau_full = m.selection @ tau
    tip = model.getFrameId("foot_tip")
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def bare_set():
        pin.crba(model, bare_data, q)
        pin.nonLinearEffects(model, bare_data, q, v) - pin.computeGeneralizedGravity(model, bare_data, q)
        pin.computeGeneralizedGravity(model, bare_data, q)
        pin.centerOfMass(model, bare_data, q, False)[[0, 2]]
        pin.jacobianCenterOfMass(model, bare_data, q, False)[[0, 2]]

    def api_set():
        m.mass_matrix(q)
        m.coriolis(q, v)
        m.gravity(q)
        m.com(q)
        m.com_jacobian(q)

    cases = [
        ("mass_matrix", lambda: m.mass_matrix(q), lambda: pin.crba(model, bare_data, q)),
        (
            "coriolis",
            lambda: m.coriolis(q, v),
            lambda: (
                pin.nonLinearEffects(model, bare_data, q, v)
                - pin.computeGeneralizedGravity(model, bare_data, q)
            ),
        ),
        (
            "coriolis (bare: nle, g = 0)",
            lambda: m.coriolis(q, v),
            lambda: pin.nonLinearEffects(model0, data0, q, v),
        ),
        ("gravity", lambda: m.gravity(q), lambda: pin.computeGeneralizedGravity(model, bare_data, q)),
        ("com", lambda: m.com(q), lambda: pin.centerOfMass(model, bare_data, q, False)[[0, 2]]),
        (
            "com_jacobian",
            lambda: m.com_jacobian(q),
            lambda: pin.jacobianCenterOfMass(model, bare_data, q, False)[[0, 2]],
        ),
        (
            "forward_dynamics",
            lambda: m.forward_dynamics(q, v, tau),
            lambda: pin.aba(model, bare_data, q, v, tau_full),
        ),
    ]
    if name == "air":

        def bare_tip():
            pin.forwardKinematics(model, bare_data, q)
            return pin.updateFramePlacement(model, bare_data, tip).translation[[0, 2]]

        def bare_impact():
            jac = pin.computeFrameJacobian(model, bare_data, q, tip, lwa)[[0, 2]]
            return pin.impulseDynamics(model, bare_data, q, v, jac, 0.0, 0.0)

        cases += [
            ("foot_tip", lambda: m.foot_tip(q), bare_tip),
            ("impact", lambda: robot.impact(q, v), bare_impact),
        ]
    else:
        q_air = np.r_[0.0, 0.0, q]
        v_air = np.r_[0.0, 0.0, v]
        air_model = robot.air.model
        air_data = air_model.createData()
        air_tip = air_model.getFrameId("foot_tip")
        tau_air = robot.air.selection @ tau

        def bare_reaction():
            jac = pin.computeFrameJacobian(air_model, air_data, q_air, air_tip, lwa)[[0, 2]]
            pin.forwardDynamics(air_model, air_data, q_air, v_air, tau_air, jac, np.zeros(2), 0.0)
            return np.array(air_data.lambda_c)

        cases += [
            ("foot_tip", lambda: m.foot_tip(q), lambda: np.array(m.pivot)),
            ("ground_reaction", lambda: robot.ground_reaction(q, v, tau), bare_reaction),
        ]

    def bare_set_one_nle():
        pin.crba(model, bare_data, q)
        pin.nonLinearEffects(model0, data0, q, v)
        pin.computeGeneralizedGravity(model, bare_data, q)
        pin.centerOfMass(model, bare_data, q, False)[[0, 2]]
        pin.jacobianCenterOfMass(model, bare_data, q, False)[[0, 2]]

    cases.append(("set H, C, g, COG, J_COG", api_set, bare_set))
    cases.append(("same set (bare C: one nle)", api_set, bare_set_one_nle))
    return cases


def _agree(label: str, a, b) -> None:
    if a is None or b is None:
        return
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or not np.allclose(a, b, rtol=1e-9, atol=1e-10):
        raise RuntimeError(f"{label}: wrapper and bare Pinocchio disagree:\n{a}\n{b}")


def run(quick: bool = False) -> dict[str, dict[str, tuple[float, float]]]:
    """Time every case; returns {model: {label: (wrapper s, bare s)}}."""
    robot = jumpbot_pin.load(actuators="ideal")  # the paper's robot, comparable with earlier figures
    repeats, number = (5, 200) if quick else (15, 2000)
    results: dict[str, dict[str, tuple[float, float]]] = {}
    for name in ("air", "ground"):
        cases = _cases(robot, name)
        results[name] = {}
        for label, wrapper, bare in cases:
            _agree(f"{name}.{label}", wrapper(), bare())
            results[name][label] = compare(wrapper, bare, repeats, number)
    return results


def main(quick: bool = False) -> None:
    """Print the per-call cost table of each model and whether the set of five stays within 1.5x."""
    results = run(quick)
    for name, rows in results.items():
        print(f"\n{name} model ({'quick, ' if quick else ''}median per call, interleaved repeats)")
        print(f"  {'function':<26}{'API':>10}{'bare pin':>11}{'ratio':>8}")
        for label, (w, b) in rows.items():
            print(f"  {label:<26}{w * 1e6:>8.2f} µs{b * 1e6:>8.2f} µs{w / b:>8.2f}")
        w, b = rows["set H, C, g, COG, J_COG"]
        verdict = "met" if w / b <= TARGET else "MISSED"
        print(f"  target: set within {TARGET}x of bare -> {w / b:.2f}x, {verdict}")
        w1, b1 = rows["same set (bare C: one nle)"]
        print(f"  (against a bare C of one nonLinearEffects on a zero-gravity copy: {w1 / b1:.2f}x)")


def _parse(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer, shorter repeats")
    return parser.parse_args(argv)


if __name__ == "__main__":
    main(quick=_parse().quick)
