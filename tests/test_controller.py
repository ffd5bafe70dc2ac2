"""The computed-torque law of Eqs. 9-10 on the partitioned model, against an independent transcription."""

from __future__ import annotations

import numpy as np
import pytest
from support.oracles import computed_torque

from jumpbot_pin import InvalidArgumentError, partition
from jumpbot_pin.control import PartitionedComputedTorque, TrackingGains


def _eq9_by_hand(H, C, g, p, q2, v2, q2d, v2d, a2d, kp, kd):
    H11, H12, H21, H22 = H[:p, :p], H[:p, p:], H[p:, :p], H[p:, p:]
    inv = np.linalg.inv(H11)
    H_new = H22 - H21 @ inv @ H12
    C_new = C[p:] - H21 @ inv @ C[:p]
    g_new = g[p:] - H21 @ inv @ g[:p]
    a2c = a2d + kp * (q2d - q2) + kd * (v2d - v2)
    return H_new @ a2c + C_new + g_new, a2c


@pytest.mark.parametrize("which, passive", [("ground", 1), ("air", 3)])
def test_eq9_10_fast_path_matches_a_transcription_and_realises_the_control_acceleration(
    robot, rng, which, passive
):
    model = getattr(robot, which)
    law = PartitionedComputedTorque(model.model, passive)
    gains = TrackingGains(kp=900.0, kd=60.0)
    for _ in range(10):
        q = np.zeros(model.nq)
        q[-4:] = np.array([0.4, -1.2, 2.0, -1.6]) + 0.2 * rng.standard_normal(4)
        v = rng.standard_normal(model.nv)
        q2d, v2d, a2d = q[-3:] + 0.05 * rng.standard_normal(3), rng.standard_normal(3), rng.standard_normal(3)
        H, C, g = model.mass_matrix(q), model.coriolis(q, v), model.gravity(q)
        expected, a2c = _eq9_by_hand(H, C, g, passive, q[-3:], v[-3:], q2d, v2d, a2d, gains.kp, gains.kd)
        tau = law.tracking_torque(q, v, q2d, v2d, a2d, gains)
        np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(
            computed_torque(H, C, g, passive, q[-3:], v[-3:], q2d, v2d, a2d, gains.kp, gains.kd),
            expected,
            atol=1e-10,
        )
        # Applying the torque, the actuated joints accelerate exactly as commanded (Eq. 9 inverts Eq. 8).
        acc = model.forward_dynamics(q, v, tau)
        np.testing.assert_allclose(acc[passive:], a2c, rtol=1e-8, atol=1e-8)
        H_new, C_new, g_new = partition(H, C, g, passive)
        np.testing.assert_allclose(H_new @ acc[passive:] + C_new + g_new, tau, atol=1e-9)


@pytest.mark.parametrize(
    "settings",
    [
        {"depth": -0.1},
        {"min_duration": 0.0},
        {"balance_poles": (-1.0, 2.0, -3.0)},
        {"kp_height": float("nan")},
        {"balance_poles": (-1.0, -2.0)},
        {"finish": "knees"},
        {"landing_pose": (0.9,)},
        {"landing_pose": (0.9, float("inf"))},
        {"flat_margin": 0.0},
        {"zmp_margin": -0.1},
    ],
)
def test_bad_landing_settings_are_refused(settings):
    from jumpbot_pin import InvalidArgumentError
    from jumpbot_pin.control import LandingSettings

    with pytest.raises(InvalidArgumentError):
        LandingSettings(**settings)


def test_bad_gains_are_refused():
    from jumpbot_pin import InvalidArgumentError
    from jumpbot_pin.control import JointPD

    with pytest.raises(InvalidArgumentError):
        TrackingGains(kp=-1.0)
    with pytest.raises(InvalidArgumentError):
        JointPD(lambda t: (np.zeros(3), np.zeros(3)), kp=float("inf"))
    with pytest.raises(InvalidArgumentError):
        JointPD("not callable")


def test_reset_starts_each_episode_in_the_phase_it_is_given(robot):
    from jumpbot_pin import JumpMode, Phase
    from jumpbot_pin.control import JumpController
    from jumpbot_pin.planning import JumpTarget, plan_push_off

    controller = JumpController(robot, plan_push_off(robot, JumpTarget(height=0.05)))
    q, v = controller.initial_state
    controller.reset(0.0, Phase.GROUND, q, v)
    tau_push = controller(0.0, Phase.GROUND, q, v)
    assert controller.mode is JumpMode.PUSH_OFF
    controller(0.01, Phase.AIR, q, v)
    assert controller.mode is JumpMode.FLIGHT
    controller.reset(0.0, Phase.GROUND, q, v)  # a new run: push-off again, the same torque
    np.testing.assert_array_equal(controller(0.0, Phase.GROUND, q, v), tau_push)
    assert controller.mode is JumpMode.PUSH_OFF
    controller.reset(0.0, Phase.AIR, q, v)  # a run that starts in the air is a drop: ground means landing
    controller(0.0, Phase.GROUND, q, v)
    assert controller.mode is JumpMode.LANDING and controller.mode == "landing"


def test_the_simulator_resets_the_controller_at_the_start_of_each_run(robot):
    from jumpbot_pin import simulate

    calls = []

    class Recorder:
        def reset(self, t0, phase, q0, v0):
            calls.append(("reset", t0, str(phase), q0.tolist()))

        def __call__(self, t, phase, q, v):
            calls.append(("call", t))
            return np.zeros(3)

    q0 = [0.0, 0.3, 0.2, 0.0, 0.0, 0.0]
    simulate(robot, Recorder(), q0, np.zeros(6), 0.003, phase="air", stop_on=())
    assert calls[0] == ("reset", 0.0, "air", q0)
    assert [c[0] for c in calls[1:]] == ["call"] * (len(calls) - 1) and len(calls) > 2
    simulate(robot, lambda t, phase, q, v: np.zeros(3), q0, np.zeros(6), 0.002, phase="air")  # no reset: fine


def test_flight_reference_is_the_stopping_profile(robot):
    from jumpbot_pin import Phase
    from jumpbot_pin.control import JumpController
    from jumpbot_pin.planning import JumpTarget, plan_push_off

    controller = JumpController(robot, plan_push_off(robot, JumpTarget(height=0.05)))
    q, v = controller.initial_state
    with pytest.raises(InvalidArgumentError):
        controller.flight_reference(0.0)
    controller(0.2, Phase.AIR, q, v)
    qd, vd, ad = controller.flight_reference(0.2)
    np.testing.assert_allclose(qd, q[3:])  # the profile starts where the joints are, at rest at its end
    np.testing.assert_allclose(controller.flight_reference(10.0)[1], 0.0, atol=1e-12)
