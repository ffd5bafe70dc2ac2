"""The robust jump controller: the paper's jump on the nominal robot, and each of its additions checked."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from jumpbot_pin.control.jump_controller import JumpController
from jumpbot_pin.control.robust_jump import (
    ROBUST_LANDING,
    RobustJumpController,
    RobustSettings,
    contact_consistent,
)
from jumpbot_pin.dynamics.jumpbot import Phase
from jumpbot_pin.errors import InvalidArgumentError
from jumpbot_pin.jump.run import run_jump
from jumpbot_pin.planning import JumpTarget
from jumpbot_pin.planning.feasibility import plan_push_off


@pytest.fixture(scope="module")
def nominal_runs(re40_robot):
    return run_jump(re40_robot), run_jump(re40_robot, controller_type=RobustJumpController)


def test_on_the_nominal_robot_it_makes_the_paper_jump(nominal_runs):
    paper, robust = nominal_runs
    assert robust.metrics.landed and robust.metrics.final_phase == "flat"
    assert robust.metrics.jump_height_m == pytest.approx(paper.metrics.jump_height_m, abs=1e-3)
    assert robust.metrics.liftoff_time_s == pytest.approx(paper.metrics.liftoff_time_s, abs=2e-3)
    assert robust.metrics.torque_limit_hits == 0


def test_the_push_off_correction_moves_only_the_horizontal_cog(re40_robot):
    plan = plan_push_off(re40_robot, JumpTarget())
    paper = JumpController(re40_robot, plan)
    robust = RobustJumpController(re40_robot, plan, robust=RobustSettings(kp_com=50.0, kd_com=10.0))
    q0, v0 = paper.initial_state
    k = len(plan.t) // 2
    q, v = robust.robot.air_state(plan.q[k], plan.v[k] + np.array([0.0, 0.05, -0.05, 0.02]))
    t = float(plan.t[k])
    for c in (paper, robust):
        c.reset(0.0, Phase.GROUND, q0, v0)
    tau_paper, tau_robust = paper(t, Phase.GROUND, q, v), robust(t, Phase.GROUND, q, v)
    model = re40_robot.ground.model
    data = model.createData()

    def com_acc(tau):  # the COG acceleration these torques give on the tip hinge (forward dynamics)
        a = pin.aba(model, data, q[2:], v[2:], np.r_[0.0, tau])
        pin.centerOfMass(model, data, q[2:], v[2:], a)
        return data.acom[0][[0, 2]].copy(), data

    acc_paper, _ = com_acc(tau_paper)
    acc_robust, data = com_acc(tau_robust)
    pin.centerOfMass(model, data, q[2:], v[2:])
    x, vx = data.com[0][0], data.vcom[0][0]
    xd = np.interp(t, plan.t, plan.com[:, 0])
    vxd = np.interp(t, plan.t, plan.com_velocity[:, 0])
    # ẍ_c gets exactly the correction; z̈_c only what the least change couples into it
    assert acc_robust[0] - acc_paper[0] == pytest.approx(50.0 * (xd - x) + 10.0 * (vxd - vx), abs=1e-9)
    assert abs(acc_robust[0] - acc_paper[0]) > 0.05


def test_the_envelope_cut_keeps_the_torques_inside(re40_robot):
    plan = plan_push_off(re40_robot, JumpTarget(height=0.104))  # the largest: at the envelope's edge
    robust = RobustJumpController(re40_robot, plan, robust=RobustSettings(torque_margin=3.0))
    robust.reset()
    inside = 0
    for k in range(0, len(plan.t), 5):
        q, v = re40_robot.air_state(plan.q[k], plan.v[k])
        tau = robust(float(plan.t[k]), Phase.GROUND, q, v)
        lo, hi = re40_robot.actuators.torque_limits(v[3:])
        inside += bool(np.all(tau <= hi - 3.0 + 1e-9) and np.all(tau >= lo + 3.0 - 1e-9))
    assert robust.envelope_cuts > 0  # the 3 N m margin cut the push somewhere…
    assert inside == len(range(0, len(plan.t), 5))  # …and every command fits it


def test_contact_consistent_velocities():
    v = np.arange(1.0, 7.0)
    np.testing.assert_array_equal(contact_consistent(Phase.GROUND, v), [0, 0, 3, 4, 5, 6])
    np.testing.assert_array_equal(contact_consistent(Phase.FLAT, v), [0, 0, 0, 4, 5, 6])
    np.testing.assert_array_equal(contact_consistent(Phase.FLAT_SLIDE, v), [1, 0, 0, 4, 5, 6])
    assert contact_consistent(Phase.AIR, v) is v
    np.testing.assert_array_equal(v, np.arange(1.0, 7.0))  # the caller's array is not changed


def test_the_landing_defaults_and_bad_settings():
    assert ROBUST_LANDING.finish == "flat" and ROBUST_LANDING.friction_share == 0.4
    with pytest.raises(InvalidArgumentError):
        RobustSettings(kp_com=-1.0)
    with pytest.raises(InvalidArgumentError):
        RobustSettings(roll_window=float("nan"))
