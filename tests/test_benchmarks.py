"""The benchmark package: every tool computes the same physics as Pinocchio, and the quick run works.

No timing is asserted anywhere: only agreement, shapes and the files written.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks import fig3, growth  # noqa: E402
from benchmarks.chains import ChainParameters, chain_model, chain_urdf, random_state  # noqa: E402
from benchmarks.symbolic import generated_chain, symbolic_chain  # noqa: E402
from benchmarks.textbook_rnea import TextbookChain  # noqa: E402

TOL = 1e-9


def assert_close(value, reference, label):
    value, reference = np.asarray(value), np.asarray(reference)
    scale = max(1.0, float(np.max(np.abs(reference))))
    error = float(np.max(np.abs(value - reference))) / scale
    assert error <= TOL, f"{label}: relative error {error:.3g}\nvalue:\n{value}\npinocchio:\n{reference}"


def implementations(n):
    return {
        "textbook": TextbookChain(n),
        "sympy": symbolic_chain(n),
        "sympy_codegen": generated_chain(n),
    }


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7])
def test_own_implementations_match_pinocchio(n, rng):
    model = chain_model(n)
    data = model.createData()
    impls = implementations(n)
    for _ in range(4):
        q, v, a = random_state(n, rng)
        tau = rng.uniform(-3.0, 3.0, n)
        mass = np.array(pin.crba(model, data, q))
        torque = np.array(pin.rnea(model, data, q, v, a))
        acc = np.array(pin.aba(model, data, q, v, tau))
        for name, impl in impls.items():
            assert_close(impl.mass_matrix(q), mass, f"{name} H, n={n}")
            assert_close(impl.inverse_dynamics(q, v, a), torque, f"{name} tau, n={n}")
            assert_close(impl.forward_dynamics(q, v, tau), acc, f"{name} qdd, n={n}")


def test_one_link_is_the_textbook_pendulum():
    """n = 1: H = m c² + I, τ = H q̈ + m g c cos q (the link points along +x at q = 0)."""
    p = ChainParameters()
    q, v, a = np.array([0.7]), np.array([2.0]), np.array([-1.5])
    inertia = p.mass * p.com**2 + p.inertia_planar
    expected = inertia * a + p.mass * p.gravity * p.com * np.cos(q)
    for name, impl in implementations(1).items():
        assert_close(impl.mass_matrix(q), [[inertia]], f"{name} H")
        assert_close(impl.inverse_dynamics(q, v, a), expected, f"{name} tau")


def test_two_link_coriolis_closed_form(rng):
    """n = 2, no gravity: C = m l c sin q2 (−(2 q̇1 q̇2 + q̇2²), q̇1²) for the textbook two-link arm."""
    p = ChainParameters(gravity=0.0)
    q, v, _ = random_state(2, rng)
    h = p.mass * p.length * p.com * np.sin(q[1])
    expected = np.array([-h * (2 * v[0] * v[1] + v[1] ** 2), h * v[0] ** 2])
    assert_close(TextbookChain(2, p).inverse_dynamics(q, v, np.zeros(2)), expected, "textbook C")
    assert_close(symbolic_chain(2, p).inverse_dynamics(q, v, np.zeros(2)), expected, "sympy C")
    assert_close(generated_chain(2, p).inverse_dynamics(q, v, np.zeros(2)), expected, "codegen C")


def test_agreement_check_catches_a_wrong_model(rng):
    """A textbook chain with its COG 1 cm off must be rejected by the check the benchmark runs first."""
    n = 3
    wrong = fig3.Tool(
        "wrong", *(getattr(TextbookChain(n, ChainParameters(com=0.16)), f) for f in fig3.FUNCTIONS)
    )
    with pytest.raises(fig3.AgreementError) as info:
        fig3.check_agreement([wrong], n, rng, states=1)
    assert info.value.tool == "wrong"
    assert info.value.value.shape == info.value.reference.shape


@pytest.mark.parametrize("n", [2, 4])
def test_every_tool_of_fig3_agrees(n, rng):
    tools = fig3.chain_tools(n)
    names = [t.name for t in tools]
    assert {"jumpbot_pin", "pinocchio", "textbook", "sympy", "sympy_codegen"} <= set(names)
    worst = fig3.check_agreement(tools, n, rng, states=3)
    assert max(worst.values()) <= TOL


def test_urdf_and_model_describe_the_same_chain():
    model = chain_model(4)
    assert model.nq == model.nv == 4
    assert np.allclose([i.mass for i in model.inertias[1:]], 1.0)
    assert "joint_4" in chain_urdf(4) and 'axis xyz="0 -1 0"' in chain_urdf(4)


def test_robot_consistency_check_and_slope(rng):
    model = growth.load_robot(growth.ROBOTS[0])  # bolt, floating base
    assert model.nv == model.nq - 1 == 12
    assert growth.check_robot(model, rng, "bolt") <= TOL
    assert growth.fit_slope([2, 4, 8], [3.0 * x**1.5 for x in (2, 4, 8)]) == pytest.approx(1.5)
    assert np.isnan(growth.fit_slope([3], [1.0]))


def test_quick_run_writes_plots_and_results(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--only", "fig3", "growth", "--out", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "pin 4." in result.stdout and "CPUs" in result.stdout
    for name in ("fig3.png", "fig3.json", "growth.png", "growth.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    payload = json.loads((tmp_path / "fig3.json").read_text())
    assert {r["n"] for r in payload["records"]} == {2, 3}
    assert {r["tool"] for r in payload["records"]} >= {"jumpbot_pin", "pinocchio", "textbook", "sympy"}
    assert max(payload["max_relative_error_vs_pinocchio"].values()) <= TOL
    assert (tmp_path / "fig3.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _eq9_by_hand(model, p, q, v, a2c):
    """Eq. 9 written out: (H22 − H21 H11⁻¹ H12) q̈2c + (C + g)2 − H21 H11⁻¹ (C + g)1, H11⁻¹ by inversion."""
    data = model.createData()
    H = np.array(pin.crba(model, data, q))
    H = np.triu(H) + np.triu(H, 1).T
    b = np.array(pin.nonLinearEffects(model, data, q, v))
    K = H[p:, :p] @ np.linalg.inv(H[:p, :p])
    return (H[p:, p:] - K @ H[:p, p:]) @ a2c + b[p:] - K @ b[:p]


def test_control_loop_quick_run_and_the_timed_step_is_eq9(robot, rng, capsys):
    from benchmarks import control_loop
    from jumpbot_pin.control import JumpController, LandingSettings
    from jumpbot_pin.planning import JumpTarget, plan_push_off

    # the step that is timed is Eqs. 9-10: push-off on the ground model (q3 passive) ...
    plan = plan_push_off(robot, JumpTarget())
    controller = JumpController(robot, plan, landing=LandingSettings(finish="tiptoe"))
    q0, v0 = controller.initial_state
    gains = controller.gains
    for t in (0.0, 0.3 * plan.duration, 0.8 * plan.duration):
        q = q0 + np.r_[0.0, 0.0, rng.normal(scale=0.02, size=4)]
        v = np.r_[0.0, 0.0, rng.normal(scale=0.3, size=4)]
        qd, vd, ad = plan.sample(t)
        a2c = ad[1:] + gains.kp * (qd[1:] - q[3:]) + gains.kd * (vd[1:] - v[3:])
        tau = controller(t, "ground", q, v)
        expected = _eq9_by_hand(robot.ground.model, 1, q[2:], v[2:], a2c)
        assert np.allclose(tau, expected, rtol=1e-10, atol=1e-10), f"push-off\n{tau}\n{expected}"
        # ... so the forward dynamics under that torque give the actuated accelerations q̈2 = q̈2c
        acc = pin.aba(robot.ground.model, robot.ground.model.createData(), q[2:], v[2:], np.r_[0.0, tau])
        assert np.allclose(acc[1:], a2c, rtol=1e-8, atol=1e-8), f"push-off q̈2\n{acc[1:]}\n{a2c}"
    # ... and flight on the air model (q1-q3 passive): at its first step the stop quintic starts at the
    # state itself with the last ground command's control acceleration, so q̈2c = that a2c
    q = np.r_[0.0, 0.05, q0[2:]]
    v = np.r_[0.1, 2.0, rng.normal(scale=0.5, size=4)]
    tau = controller(plan.duration + 0.01, "air", q, v)
    expected = _eq9_by_hand(robot.air.model, 3, q, v, a2c)
    assert np.allclose(tau, expected, rtol=1e-10, atol=1e-10), f"flight\n{tau}\n{expected}"

    # the benchmark's own check agrees on logged states of every regime, and its bare calls run
    outcome, rows = control_loop.jump_log(robot, t_final=1.0)
    for mode in control_loop.MODES:
        assert rows[mode].size > 2, mode
        replayed, timed = control_loop.controller_in(robot, outcome, rows, mode)
        i = int(timed[len(timed) // 2])
        q, v = outcome.result.q[i], outcome.result.v[i]
        error = control_loop.eq9_error(replayed, mode, float(outcome.result.t[i]), q, v)
        assert error <= control_loop.EQ9_TOL, (mode, error)
        bare = control_loop.bare_calls(robot, mode)
        bare(*((q[2:].copy(), v[2:].copy()) if mode != "flight" else (q, v)))

    # the quick run prints every row (no timing is asserted)
    control_loop.main(quick=True)
    out = capsys.readouterr().out
    assert "pin 4." in out and "load average" in out
    rows = ("push_off", "flight", "landing", "run_jump (plan + simulate", "simulate only", "bare aba + RK4")
    for row in rows + ("1.0 s", "2.0 s", "4.0 s", "per simulated s", "log-log exp."):
        assert row in out, row
    assert out.count("met") + out.count("MISSED") >= 7


def test_api_and_simulation_benchmarks_run_in_quick_mode(capsys):
    from benchmarks import api_calls, simulation_speed

    api_calls.main(quick=True)
    simulation_speed.main(quick=True)
    out = capsys.readouterr().out
    for row in ("mass_matrix", "set H, C, g, COG, J_COG", "passive flight", "flat stance", "bare aba + RK4"):
        assert row in out, row


def test_flat_stance_row_stands_flat_footed(robot):
    """The flat-stance row times what it says: the foot goes flat at t = 0 and stays so, the pose held."""
    from benchmarks import simulation_speed
    from jumpbot_pin.dynamics.foot_contact import FloorContacts

    q0 = simulation_speed.flat_stance_pose(robot)
    heel_x = FloorContacts(robot.air.model, 0.8).heel(q0)[0]
    assert robot.air.com(q0)[0] == pytest.approx(0.5 * heel_x, abs=1e-9)  # between the heel and the tip (0)
    result = simulation_speed.flat_stance_run(robot)()
    assert set(result.phase.tolist()) == {"flat"}
    assert [e.kind for e in result.events] == ["heel_strike", "end"]
    assert np.max(np.abs(result.q - q0)) < 1e-6
