"""Tests of the hybrid simulator against physics: parabolas, conservation, Eq. 2, event times, the GRF."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import jumpbot_pin
from jumpbot_pin.errors import InvalidArgumentError, JumpbotError, SimulationError
from jumpbot_pin.simulation import Event, SimulationResult, simulate

G = 9.81


def zero(t, phase, q, v):
    return np.zeros(3)


def joint_pd(robot, q_ref, kp=60.0, kd=1.5, gravity=True):
    """τ = Kp (q_ref − q) − Kd q̇ on q4..q6, plus the joints' gravity torques if asked."""
    q_ref = np.asarray(q_ref, dtype=float)
    model = robot.air.model
    data = model.createData()

    def controller(t, phase, q, v):
        tau = kp * (q_ref - q[3:]) - kd * v[3:]
        if gravity and phase == "ground":
            tau = tau + pin.computeGeneralizedGravity(model, data, q)[3:]
        return tau

    return controller


def balanced(robot, joints):
    joints = np.asarray(joints, dtype=float)
    q3 = brentq(lambda a: robot.air.com(np.r_[0.0, 0.0, a, joints])[0], -1.2, 1.2, xtol=1e-15)
    return np.r_[0.0, 0.0, q3, joints]


@pytest.fixture(scope="module")
def flight(robot):
    q0 = np.array([0.1, 3.0, 0.3, -0.4, 0.6, -0.3])
    v0 = np.array([0.3, 2.0, 1.0, -0.3, 0.5, 0.3])
    return simulate(robot, zero, q0, v0, 1.0, "air", stop_on=(), control_rate=None, log_rate=200.0)


# -- passive flight ------------------------------------------------------------------------------
def test_flight_cog_follows_the_parabola_of_its_take_off_state(flight):
    assert set(flight.phase) == {"air"}
    assert not flight.events_of("touchdown") and flight.end_reason == "t_final"
    t = flight.t
    c0, w0 = flight.com[0], flight.com_velocity[0]
    expected_x = c0[0] + w0[0] * t
    expected_z = c0[1] + w0[1] * t - 0.5 * G * t**2
    np.testing.assert_allclose(flight.com[:, 0], expected_x, atol=1e-9)
    np.testing.assert_allclose(flight.com[:, 1], expected_z, atol=1e-9)
    np.testing.assert_allclose(flight.com_velocity[:, 1], w0[1] - G * t, atol=1e-9)


def test_flight_conserves_energy_and_angular_momentum(robot, flight):
    # the limp joints strike their stops: plastic impacts, each losing what its event says, nothing else
    stops = flight.events_of("joint_stop")
    assert stops and all(e.details["energy_loss"] >= 0.0 for e in stops)
    times = [0.0] + sorted({e.time for e in stops}) + [np.inf]
    for start, end in zip(times[:-1], times[1:], strict=True):  # between impacts: conserved
        inside = np.flatnonzero((flight.t > start) & (flight.t < end))
        segment = flight.energy[inside]
        drift = np.abs(segment - segment[0]).max() / abs(flight.energy[0])
        assert drift < 1e-8, (start, drift)
    for t in sorted({e.time for e in stops}):  # across one: the loss its events report
        rows = np.flatnonzero(flight.t == t)
        loss = flight.energy[rows[0]] - flight.energy[rows[-1]]
        reported = max(e.details["energy_loss"] for e in stops if e.time == t)
        assert loss == pytest.approx(reported, rel=1e-6, abs=1e-9)
    momentum = np.array(
        [robot.air.centroidal_angular_momentum(q, v) for q, v in zip(flight.q, flight.v, strict=True)]
    )
    assert np.abs(momentum - momentum[0]).max() < 1e-9 * max(1.0, abs(momentum[0]))
    # the joints did move: the test is not about a frozen robot
    assert np.ptp(flight.q[:, 4]) > 0.1


def test_flight_energy_is_the_models_energy(robot, flight):
    expected = [robot.air.energy(q, v) for q, v in zip(flight.q[::20], flight.v[::20], strict=True)]
    np.testing.assert_allclose(flight.energy[::20], expected, rtol=1e-12)
    coms = np.array([robot.air.com(q) for q in flight.q[::20]])
    np.testing.assert_allclose(flight.com[::20], coms, atol=1e-14)


# -- rigid drop and impact -----------------------------------------------------------------------
def stiff_drop(robot, height, joints=(-0.5, 0.9, -0.4), **kwargs):
    q_pose = balanced(robot, joints)
    q0 = q_pose + np.array([0.0, height, 0.0, 0.0, 0.0, 0.0])
    # a stiff PD: with no initial motion the joints stay put and nothing rotates in free fall
    controller = joint_pd(robot, q_pose[3:], kp=50.0, kd=1.0, gravity=False)
    return q0, simulate(
        robot,
        controller,
        q0,
        np.zeros(6),
        2 * math.sqrt(2 * height / G) + 0.01,
        "air",
        stop_on=frozenset({"touchdown"}),
        **kwargs,
    )


def test_rigid_drop_touches_down_at_the_free_fall_time(robot):
    height = 0.05
    q0, result = stiff_drop(robot, height)
    touchdown = result.first_event("touchdown")
    assert touchdown is not None
    assert abs(touchdown.time - math.sqrt(2 * height / G)) < 1e-9
    assert result.end_reason == "touchdown"


def test_impact_velocity_jump_is_eq2(robot):
    q0, result = stiff_drop(robot, 0.05)
    t_td = result.first_event("touchdown").time
    rows = np.flatnonzero(result.t == t_td)
    assert len(rows) == 2
    before, after = rows
    assert result.phase[before] == "air" and result.phase[after] == "ground"
    q = result.q[before]
    v_minus = result.v[before]
    # Eq. 2 by hand: Δq̇ = H⁻¹Sᵀ(SH⁻¹Sᵀ)⁻¹Δv, S = [I 0], Δv = −S q̇⁻
    H = robot.air.mass_matrix(q)
    S = np.zeros((2, 6))
    S[0, 0] = S[1, 1] = 1.0
    Hinv_St = np.linalg.solve(H, S.T)
    dq = Hinv_St @ np.linalg.solve(S @ Hinv_St, -S @ v_minus)
    np.testing.assert_allclose(result.v[after], v_minus + dq, atol=1e-12)
    assert np.all(result.v[after][:2] == 0.0)
    assert v_minus[1] < -0.9  # it was falling
    ke = [robot.air.kinetic_energy(q, v) for v in (v_minus, result.v[after])]
    assert ke[1] < ke[0]


def test_touchdown_then_ground_phase_keeps_the_tip_and_loses_energy(robot):
    q_pose = balanced(robot, (-0.5, 0.9, -0.4))
    q0 = q_pose + np.array([0.0, 0.03, 0.0, 0.0, 0.0, 0.0])
    controller = joint_pd(robot, q_pose[3:], kp=50.0, kd=1.0)
    result = simulate(robot, controller, q0, np.zeros(6), 0.2, "air", stop_on=())
    touchdown = result.first_event("touchdown")
    assert touchdown is not None
    later = result.t > touchdown.time
    ground = later & (result.phase == "ground")
    assert ground.any()
    np.testing.assert_array_equal(result.q[ground, :2], np.tile(result.q[ground][0, :2], (ground.sum(), 1)))
    assert np.all(result.v[ground, :2] == 0.0)


# -- ground reaction and ZMP ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def stance(robot):
    q0 = balanced(robot, (-0.7, 1.2, -0.6))
    controller = joint_pd(robot, q0[3:] + np.array([0.1, -0.2, 0.15]), kp=40.0, kd=1.0)
    return simulate(robot, controller, q0, np.zeros(6), 0.15, stop_on=())


def test_logged_grf_equals_constrained_dynamics_multiplier(robot, stance):
    rows = np.flatnonzero(stance.phase == "ground")[::10]
    assert len(rows) > 5
    for i in rows:
        expected = robot.ground_reaction(stance.q[i, 2:], stance.v[i, 2:], stance.tau[i])
        np.testing.assert_allclose(stance.grf[i], expected, rtol=1e-9, atol=1e-9)
    assert np.ptp(stance.grf[rows, 1]) > 1.0  # the force does change


def test_zmp_on_the_ground_is_the_tip(stance):
    ground = stance.phase == "ground"
    np.testing.assert_allclose(stance.zmp[ground], stance.q[ground, 0], atol=1e-9)
    assert np.all(np.isnan(stance.zmp[stance.phase == "air"]))


def test_ground_rows_satisfy_newton_with_the_grf(robot, stance):
    # d/dt (M ċ) = F + M g: finite differences of the logged COG velocity against the logged force
    ground = np.flatnonzero(stance.phase == "ground")
    i = ground[len(ground) // 2]
    dt = stance.t[i + 1] - stance.t[i - 1]
    acc = (stance.com_velocity[i + 1] - stance.com_velocity[i - 1]) / dt
    expected = stance.grf[i] / robot.mass + np.array([0.0, -G])
    # ZOH torque changes at samples make the COG acceleration piecewise smooth: O(dt) agreement
    np.testing.assert_allclose(acc, expected, atol=0.05 * np.abs(expected).max())


# -- lift-off ------------------------------------------------------------------------------------
def test_liftoff_is_where_fz_crosses_zero(robot):
    q0 = balanced(robot, (-0.9, 1.6, -0.9))
    crouch = q0[3:]
    stretch = np.array([0.1, 0.1, -0.1])
    model = robot.air.model
    data = model.createData()

    def push(t, phase, q, v):  # smooth in time: the torque ramps towards the stretched pose
        s = min(1.0, 10.0 * t) if phase == "ground" else 0.0
        target = (1 - s) * crouch + s * stretch
        gravity = pin.computeGeneralizedGravity(model, data, q)[3:] if phase == "ground" else 0.0
        return 30.0 * (target - q[3:]) - 1.0 * v[3:] + gravity

    # (a floor that does not let the foot slip: with μ = 0.8 this push slips first, then the tip lifts)
    result = simulate(
        robot, push, q0, np.zeros(6), 0.6, control_rate=None, friction_coefficient=5.0, stop_on={"liftoff"}
    )
    liftoff = result.first_event("liftoff")
    assert liftoff is not None, result.events
    assert not liftoff.details.get("at_sample")
    assert abs(liftoff.details["Fz"]) < 1e-6
    rows = np.flatnonzero(result.t == liftoff.time)
    before = rows[0]
    assert result.phase[before] in ("ground", "tip_slide")  # (near Fz = 0 any Fx exceeds μ Fz: it slips)
    assert abs(result.grf[before, 1]) < 1e-6
    # Fz was positive before, all through the stance
    earlier = np.flatnonzero((result.t < liftoff.time - 0.005) & (result.phase == "ground"))
    assert np.all(result.grf[earlier, 1] > 0.0)
    assert result.grf[earlier[-1], 1] > 0.0


# -- falls, heel, slip, limits, torque clips -----------------------------------------------------
def test_pushed_robot_falls_and_names_the_point(robot):
    q0 = balanced(robot, (-0.3, 0.5, -0.2))
    v0 = np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0])  # a shove backwards about the tip
    result = simulate(robot, joint_pd(robot, q0[3:]), q0, v0, 2.0)
    fall = result.first_event("fall")
    assert fall is not None, result.events
    assert fall.details["point"] in ("ankle_point", "knee_point", "hip_point", "trunk_top")
    assert result.end_reason == "fall"
    point = robot.air.contact_points(result.q[-1])[fall.details["point"]]
    assert abs(point[1]) < 1e-9


def test_heel_touching_down_is_a_heel_strike_not_a_fall(robot):
    q0 = balanced(robot, (-0.7, 1.2, -0.6))
    v0 = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    result = simulate(
        robot,
        joint_pd(robot, q0[3:], kp=100.0, kd=2.0),
        q0,
        v0,
        1.0,
        stop_on=frozenset({"heel_strike", "fall"}),
    )
    heel = result.first_event("heel_strike")
    assert heel is not None, result.events
    assert result.end_reason == "heel_strike"
    assert abs(robot.air.contact_points(result.q[-1])["heel"][1]) < 1e-9
    assert result.first_event("fall") is None
    assert heel.details["energy_loss"] > 0.0 and heel.details["impulse"][1] > 0.0
    assert heel.details["velocity"][1] < 0.0  # it came down onto the floor
    assert result.phase[-1] in ("flat", "heel")


def test_slip_is_reported_when_friction_is_exceeded(robot):
    q0 = balanced(robot, (-0.7, 1.2, -0.6))
    controller = joint_pd(robot, q0[3:] + np.array([0.1, -0.1, 0.1]), kp=20.0, kd=1.0)
    low = simulate(robot, controller, q0, np.zeros(6), 0.1, friction_coefficient=0.02, stop_on=())
    slip = low.first_event("slip")
    assert slip is not None
    i = low.at(slip.time)
    fx, fz = low.grf[i]
    assert abs(fx) >= 0.02 * fz - 1e-9
    high = simulate(robot, controller, q0, np.zeros(6), 0.1, friction_coefficient=50.0, stop_on=())
    assert np.all(high.grf[:, 1] > 0.0)  # stays on the ground
    assert np.all(np.abs(high.grf[:, 0]) < 50.0 * high.grf[:, 1])
    assert high.first_event("slip") is None


def test_torque_clips_are_counted_and_logged_once_per_onset(robot):
    q0 = balanced(robot, (-0.7, 1.2, -0.6))

    def greedy(t, phase, q, v):
        return np.array([0.0, 50.0 if t < 0.01 else 0.0, 0.0])

    result = simulate(robot, greedy, q0, np.zeros(6), 0.02, stop_on=())
    assert result.torque_clips.tolist() == [0, 10, 0]
    events = result.events_of("torque_limit")
    assert len(events) == 1 and events[0].details["joint"] == "knee"
    assert np.all(np.abs(result.tau) <= robot.torque_limit + 1e-12)


def test_joint_stop_event_names_the_joint_and_holds_it_in_range(robot):
    q0 = balanced(robot, (-0.7, 1.2, -0.6))

    def bend_knee(t, phase, q, v):
        return np.array([0.0, 20.0, -5.0])

    result = simulate(robot, bend_knee, q0, np.zeros(6), 0.5, stop_on=frozenset({"fall"}))
    event = result.first_event("joint_stop")
    assert event is not None, result.events
    j = jumpbot_pin.AIR_JOINTS.index(event.details["joint"])
    bound = robot.air.limits.lower[j] if event.details["bound"] == "lower" else robot.air.limits.upper[j]
    assert event.details["limit"] == bound and event.details["energy_loss"] >= 0.0
    at = result.at(event.time)
    assert abs(result.q[at, j] - bound) < 1e-9
    lower, upper = robot.air.limits.lower[3:], robot.air.limits.upper[3:]
    assert np.all(result.q[:, 3:] >= lower - 1e-9) and np.all(result.q[:, 3:] <= upper + 1e-9)


# -- determinism, files --------------------------------------------------------------------------
def test_same_inputs_give_identical_results(robot):
    q0 = balanced(robot, (-0.7, 1.2, -0.6))
    controller = joint_pd(robot, q0[3:] + 0.2, kp=40.0, kd=1.0)
    a = simulate(robot, controller, q0, np.zeros(6), 0.1, stop_on=())
    b = simulate(robot, controller, q0, np.zeros(6), 0.1, stop_on=())
    for name in ("t", "q", "v", "tau", "grf", "com", "zmp", "energy"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.events == b.events


def test_save_load_round_trip_is_exact(robot, tmp_path, flight):
    q0, result = stiff_drop(robot, 0.02)
    for original in (result, flight):
        path = original.save(tmp_path / "run")
        loaded = SimulationResult.load(path)
        assert "heel_force" in SimulationResult._ARRAYS
        for name in SimulationResult._ARRAYS:  # every array a result holds
            np.testing.assert_array_equal(getattr(loaded, name), getattr(original, name))
        assert loaded.events == original.events
        assert loaded.settings == original.settings
        t, kind, details = loaded.events[0]
        assert isinstance(loaded.events[0], Event)


def test_result_arrays_are_read_only(flight):
    with pytest.raises(ValueError):
        flight.q[0, 0] = 1.0


def test_progress_is_called_up_to_the_end(robot):
    calls = []
    simulate(robot, zero, [0, 1, 0, 0, 0, 0], np.zeros(6), 0.1, "air", progress=lambda t, T: calls.append(t))
    assert len(calls) > 5 and calls[-1] == pytest.approx(0.1)


# -- bad starts ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("q0", "v0", "phase", "message"),
    [
        ([0, -0.01, 0, 0, 0, 0], np.zeros(6), "air", "below the floor"),
        ([0, 0.01, 0, 0, 0, 0], np.zeros(6), "ground", "q2 = 0"),
        ([0, 0, 0, 0, 0, 0], [0, 0.1, 0, 0, 0, 0], "ground", "at rest"),
        ([0, 0.05, 1.6, 0, 0, 0], np.zeros(6), "air", "contact points"),
        ([0, 1.0, 0, 0, 2.9, 0], np.zeros(6), "air", "limits"),
    ],
)
def test_impossible_starts_raise_simulation_error(robot, q0, v0, phase, message):
    with pytest.raises(SimulationError, match=message):
        simulate(robot, zero, q0, v0, 0.1, phase)


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"q0": np.zeros(5)}, "q0"),
        ({"v0": [0, 0, 0, np.nan, 0, 0]}, "v0"),
        ({"t_final": 0.0}, "t_final"),
        ({"t_final": -1.0}, "t_final"),
        ({"phase": "water"}, "phase"),
        ({"control_rate": 0.0}, "control_rate"),
        ({"control_rate": "fast"}, "control_rate"),
        ({"stop_on": {"explosion"}}, "stop_on"),
        ({"friction_coefficient": -0.1}, "friction_coefficient"),
        ({"control_rate": 1e12}, "control_rate"),
        ({"control_rate": 1e5 * 1.0001}, "control_rate"),
        ({"t_final": 1e9}, "t_final"),
        ({"control_rate": None, "log_rate": 1e6}, "log_rate"),
        ({"control_rate": None, "t_final": 100.0, "log_rate": 1e5}, "t_final"),
        ({"max_wall_time": 0.0}, "max_wall_time"),
        ({"max_wall_time": -1.0}, "max_wall_time"),
        ({"max_wall_time": float("nan")}, "max_wall_time"),
        ({"max_wall_time": float("inf")}, "max_wall_time"),
        ({"max_wall_time": "soon"}, "max_wall_time"),
    ],
)
def test_bad_arguments_raise_invalid_argument(robot, kwargs, argument):
    args = {"q0": [0, 0.5, 0, 0, 0, 0], "v0": np.zeros(6), "t_final": 0.1, "phase": "air"}
    args.update(kwargs)
    with pytest.raises(InvalidArgumentError) as info:
        simulate(robot, zero, **args)
    assert info.value.argument == argument
    assert isinstance(info.value, JumpbotError)


@pytest.mark.parametrize("output", [np.zeros(2), [0.0, np.inf, 0.0], "abc", None])
def test_bad_controller_output_names_the_time(robot, output):
    def bad(t, phase, q, v):
        return output if t > 0.0015 else np.zeros(3)

    with pytest.raises(SimulationError) as info:
        simulate(robot, bad, [0, 0.5, 0, 0, 0, 0], np.zeros(6), 0.1, "air")
    assert info.value.time == pytest.approx(0.002)
    assert "controller" in str(info.value)


def test_a_run_that_makes_no_progress_is_stopped_with_an_error(robot, monkeypatch):
    """The step budget is a real guard: shrunk to nothing, an ordinary run must end in SimulationError."""
    from jumpbot_pin.simulation import simulator as hybrid

    monkeypatch.setattr(hybrid, "MAX_STEPS_PER_SAMPLE", 1e-4)
    q0 = np.array([0.0, 0.3, 0.3, -0.3, 0.2, -0.2])
    with pytest.raises(SimulationError, match="no progress"):
        simulate(robot, lambda t, phase, q, v: np.zeros(3), q0, np.zeros(6), 1.0, phase="air")


def test_result_leaves_the_callers_arrays_writable(robot):
    q0 = np.array([0.0, 0.3, 0.3, -0.3, 0.2, -0.2])
    result = simulate(robot, lambda t, phase, q, v: np.zeros(3), q0, np.zeros(6), 0.01, phase="air")
    t = np.array(result.t)
    again = SimulationResult(**{**{f: getattr(result, f) for f in result.__dataclass_fields__}, "t": t})
    assert t.flags.writeable and not again.t.flags.writeable


@pytest.mark.parametrize("output", [["1", "2", "3"], [True, False, True], [1.0, 2.0]])
def test_controller_output_must_be_three_real_numbers(robot, output):
    q0 = np.array([0.0, 0.3, 0.3, -0.3, 0.2, -0.2])
    with pytest.raises(SimulationError):
        simulate(robot, lambda t, phase, q, v: output, q0, np.zeros(6), 0.01, phase="air")


def test_random_drops_and_pushes_end_with_a_result_or_a_clear_error(robot):
    """Robustness: messy contacts (slips, bounces, falls) never hang or return non-finite numbers."""
    from jumpbot_pin.control import JumpController
    from jumpbot_pin.planning import JumpTarget, plan_push_off

    plan = plan_push_off(robot, JumpTarget(height=0.05))
    rng = np.random.default_rng(7)
    for _ in range(6):
        controller = JumpController(robot, plan)
        controller.start_in_flight()  # hold the joints, then land
        q0 = np.r_[0.0, rng.uniform(0.0, 0.08), plan.q[-1] + rng.normal(0.0, 0.05, 4)]
        v0 = np.r_[rng.normal(0.0, 0.3, 2), rng.normal(0.0, 1.0, 4)]
        try:
            result = simulate(robot, controller, q0, v0, 0.4, phase="air")
        except JumpbotError:
            continue
        assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.v))
        assert result.events[-1].kind == "end"


# -- the pieces: event kinds, typed details, settings, phases and guards ------------------------
def test_event_kinds_are_a_string_enum_with_the_logged_values():
    from jumpbot_pin.simulation import EVENT_KINDS, EventKind

    assert EVENT_KINDS == frozenset(kind.value for kind in EventKind)
    assert EVENT_KINDS == {
        "liftoff",
        "touchdown",
        "slip",
        "stick",
        "heel_strike",
        "tip_lift",
        "heel_lift",
        "joint_stop",
        "stop_release",
        "heel_contact",
        "fall",
        "joint_limit",
        "torque_limit",
        "end",
    }
    assert all(type(kind) is str for kind in EVENT_KINDS)
    assert EventKind.LIFTOFF == "liftoff" and EventKind("heel_contact") is EventKind.HEEL_CONTACT


def test_controller_is_called_with_phase_members(robot):
    from jumpbot_pin.dynamics import Phase

    seen = set()
    q_pose = balanced(robot, (-0.5, 0.9, -0.4))
    pd = joint_pd(robot, q_pose[3:], kp=50.0, kd=1.0)

    def controller(t, phase, q, v):
        seen.add((type(phase), str(phase)))
        return pd(t, phase, q, v)

    q0 = q_pose + np.array([0.0, 0.02, 0.0, 0.0, 0.0, 0.0])
    simulate(robot, controller, q0, np.zeros(6), 0.1, "air", stop_on=())
    assert seen == {(Phase, "air"), (Phase, "ground")}


def test_event_details_are_typed_and_read_like_the_saved_dicts(robot):
    from jumpbot_pin.simulation.events import EndDetails, EventDetails, TouchdownDetails

    q0, result = stiff_drop(robot, 0.05)
    touchdown = result.first_event("touchdown")
    assert isinstance(touchdown.details, TouchdownDetails) and isinstance(touchdown.details, EventDetails)
    assert list(touchdown.details) == ["x", "tip_velocity", "impulse", "energy_loss"]  # no "forced"
    assert touchdown.details["tip_velocity"] == list(touchdown.details.tip_velocity)
    assert touchdown.details.get("forced") is None and "forced" not in touchdown.details
    assert dict(touchdown.details) == touchdown.details.to_json() == touchdown.details
    assert isinstance(result.events[-1].details, EndDetails) and result.end_reason == "touchdown"
    for event, plain in zip(result.events, result.events_json(), strict=True):
        assert plain == {"time_s": event.time, "kind": str(event.kind), "details": event.details.to_json()}
        assert type(plain["kind"]) is str


def test_saved_events_are_plain_json_and_load_typed(robot, tmp_path):
    import json

    from jumpbot_pin.simulation.events import LiftoffDetails, details_from_json

    q0 = balanced(robot, (-0.7, 1.2, -0.6))
    result = simulate(robot, joint_pd(robot, q0[3:] + 0.2, kp=40.0, kd=1.0), q0, np.zeros(6), 0.3, stop_on=())
    path = result.save(tmp_path / "run")
    meta = json.loads(str(np.load(path)["_meta"]))
    assert [kind for _, kind, _ in meta["events"]] == [str(e.kind) for e in result.events]
    for (_, kind, details), event in zip(meta["events"], result.events, strict=True):
        assert details == event.details.to_json()
        assert details_from_json(kind, details) == event.details
    # a file whose events were written as plain dicts (as before the details were typed) loads typed too
    old_style = SimulationResult(
        **{f: getattr(result, f) for f in result.__dataclass_fields__ if f != "events"},
        events=[Event(e.time, str(e.kind), dict(e.details)) for e in result.events],
    )
    loaded = SimulationResult.load(old_style.save(tmp_path / "old"))
    assert loaded.events == result.events
    liftoffs = loaded.events_of("liftoff")
    assert liftoffs and all(isinstance(e.details, LiftoffDetails) for e in liftoffs)


def test_settings_are_one_checked_dataclass_and_a_plain_dict_in_the_result(robot):
    import dataclasses

    from jumpbot_pin.dynamics import Phase
    from jumpbot_pin.simulation import EventKind, SimulationSettings

    settings = SimulationSettings(0.5, "air", control_rate=None, stop_on=["touchdown"])
    assert settings.phase is Phase.AIR and settings.stop_on == frozenset({EventKind.TOUCHDOWN})
    assert not settings.sampled and settings.row_rate == settings.log_rate == 1000.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.rtol = 1.0
    for bad, argument in [
        ({"t_final": 0.0}, "t_final"),
        ({"phase": "water"}, "phase"),
        ({"slip_min_load": -1.0}, "slip_min_load"),
        ({"stop_on": "fall"}, "stop_on"),
        ({"stop_on": {"end"}}, "stop_on"),
        ({"atol": float("nan")}, "atol"),
    ]:
        with pytest.raises(InvalidArgumentError) as info:
            SimulationSettings(**{"t_final": 1.0, **bad})
        assert info.value.argument == argument
    assert settings.for_robot(robot).slip_min_load == pytest.approx(0.02 * robot.mass * G, rel=1e-3)
    q0, result = stiff_drop(robot, 0.02)
    assert list(result.settings) == [
        "t_final",
        "phase",
        "control_rate",
        "log_rate",
        "friction_coefficient",
        "slip_min_load",
        "stop_on",
        "rtol",
        "atol",
        "q0",
        "v0",
    ]
    assert type(result.settings["phase"]) is str and result.settings["stop_on"] == ["touchdown"]
    assert all(type(kind) is str for kind in result.settings["stop_on"])
    assert result.settings["q0"] == q0.tolist()


def test_a_guard_added_to_a_phase_is_located_without_changing_the_loop(robot):
    """Extensibility: one more guard family (an upward crossing of the knee angle) in both phases."""
    from jumpbot_pin.simulation.events import EventKind, JointLimitDetails
    from jumpbot_pin.simulation.guards import Crossing, Guard, GuardFamily
    from jumpbot_pin.simulation.settings import SimulationSettings
    from jumpbot_pin.simulation.simulator import HybridSimulator

    knee_mark = 1.3

    class KneeMark(GuardFamily):
        guards = (Guard("knee.mark", EventKind.JOINT_LIMIT, direction=Crossing.UP),)

        def evaluate(self, q, y, dy, out, offset):
            out[offset] = q[4] - knee_mark  # rises through 0: stored negated by the phase

        def details(self, j, phase, q, y, dy, at_sample):
            return JointLimitDetails("knee", "upper", knee_mark, float(q[4]), at_sample=at_sample)

    q0 = balanced(robot, (-0.7, 1.2, -0.6))
    settings = SimulationSettings(0.3, stop_on=frozenset({"joint_limit"})).for_robot(robot)
    sim = HybridSimulator(robot, joint_pd(robot, [-0.7, 1.5, -0.6], kp=40.0, kd=1.0), settings)
    mark = KneeMark()
    for phase in sim.phases.all():  # (this push lifts the foot at once: the knee passes in the air)
        phase.watch((*phase.families, mark))
    result = sim.run(q0, np.zeros(6))
    event = result.first_event("joint_limit")
    assert event is not None and event.details["joint"] == "knee" and result.end_reason == "joint_limit"
    assert abs(result.q[-1, 4] - knee_mark) < 1e-9 and result.t[-1] == event.time
    earlier = result.t < event.time
    assert np.all(result.q[earlier, 4] < knee_mark)
    assert result.phase[-1] == "air" and result.first_event("liftoff").time < event.time


# -- bounded work: caps on the log, the rates and the wall-clock time ---------------------------
def test_runs_above_the_caps_are_refused_up_front_with_the_estimate(robot):
    import time

    from jumpbot_pin.simulation.settings import MAX_LOG_ROWS, MAX_RATE

    assert (MAX_LOG_ROWS, MAX_RATE) == (2_000_000, 100_000.0)
    args = ([0, 0.5, 0, 0, 0, 0], np.zeros(6))
    start = time.perf_counter()
    for kwargs, argument, words in [
        ({"t_final": 1e9}, "t_final", ("t_final × control_rate", "1e+12 log rows", "cap of 2e+06")),
        ({"t_final": 1e9, "control_rate": None}, "t_final", ("t_final × log_rate", "1e+12 log rows")),
        ({"t_final": 1.0, "control_rate": 1e12}, "control_rate", ("1e+12 Hz", "cap of 100000 Hz")),
        ({"t_final": 1.0, "control_rate": None, "log_rate": 1e12}, "log_rate", ("1e+12 Hz",)),
    ]:
        with pytest.raises(InvalidArgumentError) as info:
            simulate(robot, zero, *args, phase="air", **kwargs)
        assert info.value.argument == argument
        for word in words:
            assert word in str(info.value), str(info.value)
    assert time.perf_counter() - start < 0.5  # refused before any work


def test_the_caps_hold_at_their_bounds_and_are_read_when_the_settings_are_built(robot, monkeypatch):
    from jumpbot_pin.simulation import SimulationSettings
    from jumpbot_pin.simulation import settings as settings_module

    assert SimulationSettings(2000.0).row_rate * 2000.0 == settings_module.MAX_LOG_ROWS  # at the cap: fine
    SimulationSettings(1.0, control_rate=settings_module.MAX_RATE)
    SimulationSettings(1.0, control_rate=None, log_rate=settings_module.MAX_RATE)
    with pytest.raises(InvalidArgumentError, match="above the cap") as info:
        SimulationSettings(2000.001)
    assert info.value.argument == "t_final"
    monkeypatch.setattr(settings_module, "MAX_LOG_ROWS", 50)
    with pytest.raises(InvalidArgumentError) as info:
        simulate(robot, zero, [0, 0.5, 0, 0, 0, 0], np.zeros(6), 0.1, "air")  # 100 rows planned
    assert info.value.argument == "t_final" and "cap of 50" in str(info.value)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    t_final=st.floats(1e-3, 1e10),
    control_rate=st.none() | st.floats(1e-2, 1e13),
    log_rate=st.floats(1e-2, 1e13),
)
def test_settings_are_built_exactly_when_the_work_is_within_the_caps(t_final, control_rate, log_rate):
    from jumpbot_pin.simulation import SimulationSettings
    from jumpbot_pin.simulation.settings import MAX_LOG_ROWS, MAX_RATE

    row_rate = log_rate if control_rate is None else control_rate
    rates_ok = log_rate <= MAX_RATE and (control_rate is None or control_rate <= MAX_RATE)
    try:
        built = SimulationSettings(t_final, control_rate=control_rate, log_rate=log_rate)
    except InvalidArgumentError as error:
        assert not rates_ok or t_final * row_rate > MAX_LOG_ROWS
        if rates_ok:
            assert error.argument == "t_final" and f"{t_final * row_rate:.3g}" in str(error)
        else:
            assert error.argument in ("control_rate", "log_rate") and error.value > MAX_RATE
    else:
        assert rates_ok and built.t_final * built.row_rate <= MAX_LOG_ROWS


def test_max_wall_time_stops_a_long_run_soon_with_the_simulated_time(robot):
    import time

    q0 = np.array([0.0, 0.3, 0.3, -0.3, 0.2, -0.2])
    start = time.perf_counter()
    with pytest.raises(SimulationError) as info:  # 1000 s of simulated time: minutes without the limit
        simulate(robot, zero, q0, np.zeros(6), 1000.0, "air", stop_on=(), max_wall_time=0.05)
    elapsed = time.perf_counter() - start
    assert elapsed < 1.0, elapsed
    assert "max_wall_time = 0.05 s" in str(info.value)
    assert 0.0 < info.value.time < 1000.0 and f"t = {info.value.time:.6f} s" in str(info.value)


def test_max_wall_time_is_checked_often_even_when_each_step_is_slow(robot):
    import time

    def slow(t, phase, q, v):
        time.sleep(0.002)
        return np.zeros(3)

    start = time.perf_counter()
    with pytest.raises(SimulationError, match="max_wall_time"):
        simulate(robot, slow, [0, 0.5, 0, 0, 0, 0], np.zeros(6), 10.0, "air", max_wall_time=0.05)
    assert time.perf_counter() - start < 0.3


class FakeClock:
    """A perf_counter that moves only when told (or by ``tick`` at every reading)."""

    def __init__(self, tick=0.0):
        self.now, self.tick, self.reads = 0.0, tick, 0

    def perf_counter(self):
        self.reads += 1
        self.now += self.tick
        return self.now


def test_the_wall_clock_is_read_in_the_loop_every_few_steps(robot, monkeypatch):
    from jumpbot_pin.simulation import settings as settings_module

    clock = FakeClock(tick=1.0)  # one "second" per reading
    monkeypatch.setattr(settings_module, "time", clock)
    with pytest.raises(SimulationError) as info:
        simulate(robot, zero, [0, 0.5, 0, 0, 0, 0], np.zeros(6), 1.0, "air", max_wall_time=5.5)
    # the start and 6 checks, WALL_CHECK_STEPS steps apart (about one step per 1 ms sample here)
    assert clock.reads == 7
    assert info.value.time < 10 * settings_module.WALL_CHECK_STEPS * 1e-3
    clock = FakeClock(tick=1.0)
    monkeypatch.setattr(settings_module, "time", clock)
    simulate(robot, zero, [0, 0.5, 0, 0, 0, 0], np.zeros(6), 0.2, "air")  # no limit: no reading in the loop
    assert clock.reads <= 1


def test_max_wall_time_covers_the_derived_quantities_at_the_end(robot, monkeypatch):
    from jumpbot_pin.simulation import settings as settings_module

    clock = FakeClock()
    monkeypatch.setattr(settings_module, "time", clock)

    def progress(t, t_final):  # the loop is over when it is called with t_final: time then jumps
        if t >= t_final:
            clock.now = 100.0

    with pytest.raises(SimulationError, match="max_wall_time") as info:
        simulate(
            robot, zero, [0, 0.5, 0, 0, 0, 0], np.zeros(6), 0.05, "air", progress=progress, max_wall_time=10
        )
    assert info.value.time == pytest.approx(0.05)


def test_derived_quantities_call_the_check_every_chunk_of_rows(robot, flight):
    from jumpbot_pin.simulation.log import CHECK_EVERY_ROWS, derived_quantities

    calls = []
    rows = [flight.phase, flight.q, flight.v, flight.tau]
    n = 2 * CHECK_EVERY_ROWS + 5
    rows = [np.resize(a, (n, *a.shape[1:])) for a in rows]
    derived_quantities(robot, *rows, check=lambda: calls.append(1))
    assert len(calls) == 3

    def stop():
        raise SimulationError("stop")

    with pytest.raises(SimulationError, match="stop"):
        derived_quantities(robot, *rows, check=stop)


def test_a_generous_max_wall_time_changes_nothing_in_the_result(robot):
    q0 = balanced(robot, (-0.7, 1.2, -0.6))
    controller = joint_pd(robot, q0[3:] + 0.2, kp=40.0, kd=1.0)
    a = simulate(robot, controller, q0, np.zeros(6), 0.1, stop_on=())
    b = simulate(robot, controller, q0, np.zeros(6), 0.1, stop_on=(), max_wall_time=600.0)
    for name in SimulationResult._ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.events == b.events and a.settings == b.settings and "max_wall_time" not in b.settings
