"""The RE 40 actuators: the envelope against the datasheet line by hand, armature, current, power, heat."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import jumpbot_pin
from jumpbot_pin import DescriptionError, InfeasibleJumpError, InvalidArgumentError, simulate
from jumpbot_pin.control import JumpController, LandingSettings
from jumpbot_pin.jump import run_jump
from jumpbot_pin.motors import RE40_FILE, ThermalModel, load_actuator_parameters
from jumpbot_pin.planning import JumpTarget, plan_push_off

# RE 40, 48 V winding, datasheet figures (shared/reference/maxon-re40.md), typed in here
KT, R, U, N, ETA, I_MAX = 0.0603, 1.16, 48.0, 8.0, 0.85, 40.0


@pytest.fixture(scope="module")
def motors():
    return jumpbot_pin.load(actuators="re40").actuators


def test_the_shipped_file_holds_the_datasheet_figures():
    p = load_actuator_parameters(8.0)
    assert p.motor.torque_constant == KT and p.motor.resistance == R and p.supply_voltage == U
    assert p.motor.no_load_speed == pytest.approx(7590 * 2 * math.pi / 60)
    assert p.motor.rotor_inertia == pytest.approx(137e-7) and p.gear_efficiency == ETA
    assert p.motor.stall_torque == pytest.approx(2.495, abs=1e-3)  # the paper's 2.5 N m


def test_gear_ratios_come_from_the_urdf_transmissions(robot):
    assert robot.description.gear_ratios == {"ankle": 8.0, "knee": 8.0, "hip": 8.0}


@pytest.mark.parametrize("omega", [0.0, 30.0, -6.2])
def test_envelope_is_the_datasheet_line_at_three_speeds(motors, omega):
    """τ_max: motoring for ω ≥ 0 (current limit or voltage line); τ_min at ω < 0: motoring the other way."""
    lo, hi = motors.torque_limits(np.full(3, omega))
    e = KT * N * omega
    i_hi, i_lo = min(I_MAX, (U - e) / R), max(-I_MAX, (-U - e) / R)
    eff_hi = ETA if i_hi * omega >= 0 else 1 / ETA
    eff_lo = ETA if i_lo * omega >= 0 else 1 / ETA
    np.testing.assert_allclose(hi, N * KT * i_hi * eff_hi, rtol=1e-12)
    np.testing.assert_allclose(lo, N * KT * i_lo * eff_lo, rtol=1e-12)
    if omega == 30.0:  # on the voltage line, motoring: N η k_t (U − k_t N ω) / R
        assert hi[0] == pytest.approx(N * ETA * KT * (U - KT * N * 30.0) / R, rel=1e-12)
        assert lo[0] == pytest.approx(-N * KT * I_MAX / ETA, rel=1e-12)  # braking: the current limit
    if omega == -6.2:  # the knee of the 0.157 m jump: -19 N m asked, ≈ 15.9 N m available
        assert lo[1] == pytest.approx(-15.91, abs=0.01)


def test_no_load_speed_and_stall(motors):
    np.testing.assert_allclose(motors.no_load_speed, U / (KT * N))
    assert motors.torque_limits(motors.no_load_speed)[1] == pytest.approx(np.zeros(3), abs=1e-12)
    np.testing.assert_allclose(motors.stall_torque, N * ETA * KT * I_MAX)


def test_clip_keeps_torques_inside_the_envelope(motors, rng):
    for _ in range(400):
        w = rng.uniform(-120, 120, 3).tolist()
        tau = rng.uniform(-40, 40, 3).tolist()
        out, bound = motors.clip(tau, w)
        lo, hi = motors.torque_limits(np.array(w))
        assert np.all(np.array(out) >= lo - 1e-12) and np.all(np.array(out) <= hi + 1e-12)
        assert bound == (not np.allclose(out, tau))
        np.testing.assert_array_equal(out, np.clip(tau, lo, hi))  # the fast path against the exact ends


def test_armature_is_the_reflected_rotor_inertia_in_both_models():
    re40, ideal = jumpbot_pin.load(actuators="re40"), jumpbot_pin.load(actuators="ideal")
    armature = N**2 * 137e-7
    np.testing.assert_allclose(re40.air.model.armature, [0, 0, 0] + [armature] * 3)
    np.testing.assert_allclose(re40.ground.model.armature, [0] + [armature] * 3)
    q, v, tau = np.array([0.0, 0.1, 0.45, -1.2, 2.3, -1.9]), np.linspace(-1, 1, 6), np.array([1.0, -2.0, 3.0])
    H = ideal.air.mass_matrix(q)
    H = np.triu(H) + np.triu(H, 1).T + np.diag(re40.air.model.armature)
    expected = np.linalg.solve(
        H, ideal.air.full_torque(tau) - ideal.air.coriolis(q, v) - ideal.air.gravity(q)
    )
    np.testing.assert_allclose(re40.air.forward_dynamics(q, v, tau), expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(
        np.diag(re40.air.mass_matrix(q)) - np.diag(ideal.air.mass_matrix(q)),
        re40.air.model.armature,
        atol=1e-15,
    )


def test_current_voltage_power_and_loss_by_hand(motors):
    tau = np.array([[10.0, -12.0, 5.0]])
    omega = np.array([[20.0, 15.0, 0.0]])  # driving, braking (load drives the motor), at rest
    s = motors.signals(tau, omega)
    current = np.array([10.0 / (N * ETA * KT), -12.0 * ETA / (N * KT), 5.0 / (N * ETA * KT)])
    np.testing.assert_allclose(s.current[0], current)
    voltage = R * current + KT * N * omega[0]
    np.testing.assert_allclose(s.voltage[0], voltage)
    np.testing.assert_allclose(s.power[0], voltage * current)
    np.testing.assert_allclose(s.copper_loss[0], R * current**2)
    lo, hi = motors.torque_limits(omega[0])
    np.testing.assert_allclose(s.utilisation[0], [10 / hi[0], -12 / lo[1], 5 / hi[2]])
    # energy balance of a braking motor: electrical power in = mechanical power in (1/η through the gear)...
    mech = tau[0, 1] * omega[0, 1]  # negative: the load drives the joint backwards through the gear
    assert s.power[0, 1] == pytest.approx(mech * ETA + R * current[1] ** 2, rel=1e-12)


def test_thermal_step_has_the_datasheet_time_constant_and_steady_state():
    motor = load_actuator_parameters(8.0).motor
    model = ThermalModel(motor)
    loss = 10.0
    t = np.linspace(0.0, 41.5, 416)
    rise = model.rise(t, np.full(len(t), loss))
    # the housing barely warms in 41.5 s (τ_m = 809 s): the winding follows P R_wh (1 − e^{−t/τ_w})
    first_order = loss * motor.thermal_resistance_winding_housing * (1 - math.exp(-1))
    assert rise[-1, 0] == pytest.approx(first_order, rel=0.03)
    assert rise[-1, 1] < 0.1 * rise[-1, 0]
    # one algorithm against another: exact steps against an adaptive ODE solver of the same two nodes
    ode = solve_ivp(lambda _, x: model.A @ x + model.b * loss, (0, 41.5), [0.0, 0.0], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(rise[-1], ode.y[:, -1], rtol=1e-7)
    long = model.rise(np.linspace(0, 2e4, 201), np.full(201, loss))
    assert long[-1, 0] == pytest.approx(model.steady_rise(loss), rel=1e-6)
    assert model.steady_rise(loss) == pytest.approx(loss * (1.93 + 4.65))


def test_bad_figures_and_files_are_refused(tmp_path, robot):
    with pytest.raises(InvalidArgumentError):
        jumpbot_pin.load(actuators="re40", gear_efficiency=1.5)
    with pytest.raises(InvalidArgumentError):
        jumpbot_pin.load(actuators="re40", supply_voltage=-1)
    with pytest.raises(InvalidArgumentError):
        jumpbot_pin.load(actuators="hydraulic")
    broken = tmp_path / "motor.toml"
    broken.write_text(RE40_FILE.read_text().replace("torque_constant_Nm_per_A", "kt"))
    with pytest.raises(InvalidArgumentError) as info:
        jumpbot_pin.load(actuators="re40", motor_file=broken)
    assert "torque_constant_Nm_per_A" in str(info.value)
    no_gear = robot.description.xml.split("<!-- Gears")[0] + "</robot>\n"
    with pytest.raises(DescriptionError) as info:
        jumpbot_pin.load(no_gear, actuators="re40")
    assert info.value.element == "ankle"
    assert jumpbot_pin.load(no_gear, actuators="ideal").torque_limit.tolist() == [20.0] * 3


# -- the plant, the planner and the jump with the motors ----------------------------------------------------
REFERENCE = json.loads((Path(__file__).parent / "support" / "ideal_default_jump.json").read_text())


def _close(a, b, path=""):
    if isinstance(b, dict):
        for key in b:
            _close(a[key], b[key], f"{path}/{key}")
    elif isinstance(b, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(b, float):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12), path
    else:
        assert a == b, path


#: the figures of the push-off and the ballistic flight; from the lift-off on, the controller is now told of
#: each contact change at once (it used to learn of the lift-off at the next sample), and the landing ends
#: flat-footed, so the touchdown and what follows differ by design
PUSH_OFF_FIGURES = (
    "target_height_m",
    "push_off_duration_s",
    "planned_takeoff_velocity_mps",
    "jump_height_m",
    "apex_com_height_m",
    "liftoff_com_height_m",
    "liftoff_time_s",
    "takeoff_velocity_mps",
    "torque_limit_hits",
)


def test_ideal_actuators_reproduce_the_paper_idealised_jump(robot):
    summary = run_jump(robot, JumpTarget(height=0.10)).summary
    _close(summary, {k: REFERENCE[k] for k in PUSH_OFF_FIGURES})
    first = summary["events"][0]
    assert first["kind"] == "liftoff" and first["time_s"] == pytest.approx(
        REFERENCE["liftoff_time_s"], abs=1e-12
    )
    assert summary["actuators"] == "ideal" and summary["motors"] is None


def _inside_envelope(robot, result) -> float:
    """Largest excursion of the logged torques beyond the envelope at the logged speeds, N m (≤ 0: inside)."""
    worst = -math.inf
    for tau, omega in zip(result.tau, result.v[:, 3:], strict=True):
        lo, hi = robot.actuators.torque_limits(omega)
        worst = max(worst, float(np.max(tau - hi)), float(np.max(lo - tau)))
    return worst


def test_the_default_jump_lands_inside_the_envelope(re40_robot):
    outcome = run_jump(re40_robot, JumpTarget(height=0.10))
    s = outcome.summary
    assert s["landed"] and not s["fell"] and s["torque_limit_hits"] == 0
    assert abs(s["jump_height_m"] - 0.10) < 0.002
    assert _inside_envelope(re40_robot, outcome.result) <= 1e-9
    motors = s["motors"]
    assert 30 < motors["peak_current_A"]["knee"] < 40  # about 11 times the continuous 3.17 A
    assert 0.8 < motors["peak_utilisation"]["knee"] < 1.0


def test_the_largest_feasible_height_under_the_envelope_runs_and_lands(re40_robot):
    with pytest.raises(InfeasibleJumpError) as info:
        plan_push_off(re40_robot, JumpTarget(height=0.157))  # feasible at ± 20 N m, not for the RE 40
    best = info.value.largest_feasible
    assert 0.09 < best < 0.12 and "knee" in str(info.value)
    assert f"{best:.3f} m" in str(info.value) and best == round(best, 3)  # the height named is the one run
    outcome = run_jump(re40_robot, JumpTarget(height=best), t_final=1.5)
    assert outcome.summary["landed"] and _inside_envelope(re40_robot, outcome.result) <= 1e-9


def test_the_plant_limits_the_torque_at_every_stage_like_an_ode_solver(re40_robot):
    """A drop with a constant command beyond the envelope: the simulator against solve_ivp of the same law."""
    robot = re40_robot
    command = np.array([15.0, -30.0, 10.0])
    q0 = np.array([0.0, 1.0, 0.4, -0.6, 1.0, -0.8])
    result = simulate(robot, lambda t, phase, q, v: command, q0, np.zeros(6), 0.04, phase="air", stop_on=())
    model, data = robot.air.model, robot.air.model.createData()

    def rhs(_, y):
        applied, _ = robot.actuators.clip(command.tolist(), y[9:].tolist())
        return np.concatenate((y[6:], pin.aba(model, data, y[:6], y[6:], np.r_[0.0, 0.0, 0.0, applied])))

    # up to the first joint stop (a plastic impact the ODE does not have)
    stop = result.first_event("joint_stop")
    t_end = 0.04 if stop is None else stop.time
    i = int(np.flatnonzero(result.t <= t_end)[-1] if stop is None else np.flatnonzero(result.t < t_end)[-1])
    ode = solve_ivp(rhs, (0.0, result.t[i]), np.r_[q0, np.zeros(6)], rtol=1e-11, atol=1e-12, method="DOP853")
    np.testing.assert_allclose(np.r_[result.q[i], result.v[i]], ode.y[:, -1], rtol=1e-6, atol=1e-7)
    lo, hi = robot.actuators.torque_limits(result.v[i, 3:])
    assert result.tau[i, 1] == pytest.approx(lo[1], rel=1e-12)  # the knee rides the envelope
    assert result.first_event("torque_limit").details["joint"] in ("knee", "ankle")
    assert abs(result.v[i, 4]) > 10.0  # fast enough for the voltage line, not only the current limit


def test_time_to_reach_a_temperature_agrees_with_the_stepped_model():
    model = ThermalModel(load_actuator_parameters(8.0).motor)
    loss = 1.16 * 11.85**2  # the knee's hold current in the tip-toe stance
    t = model.time_to_reach(130.0, loss, start=(10.0, 2.0))
    stepped = model.rise(np.array([0.0, t]), np.array([loss, loss]), start=(10.0, 2.0))
    assert stepped[-1, 0] == pytest.approx(130.0, rel=1e-9)
    assert 10.0 < t < 40.0
    assert model.time_to_reach(130.0, 1.0) == math.inf  # 1 W never gets there: 6.6 K at steady state
    assert model.time_to_reach(5.0, loss, start=(6.0, 0.0)) == 0.0


def test_the_default_jump_reports_hold_current_and_time(re40_robot):
    flat = run_jump(re40_robot, JumpTarget(height=0.10), t_final=1.5).summary
    tiptoe = run_jump(
        re40_robot, JumpTarget(height=0.10), t_final=1.2, landing=LandingSettings(finish="tiptoe")
    )
    assert flat["finish"] == "flat" and tiptoe.summary["finish"] == "tiptoe"
    motors, toe = flat["motors"], tiptoe.summary["motors"]
    continuous = load_actuator_parameters(8.0).motor.max_continuous_current
    assert max(motors["hold_current_A"].values()) < continuous  # the flat stance can be held for ever
    assert motors["hold_time_s"] == math.inf
    assert 10.0 < toe["final_current_A"]["knee"] < 13.0  # the tip-toe stance is expensive
    assert 10.0 < toe["hold_time_s"] < 40.0
    assert motors["hold_current_A"]["knee"] < 0.2 * toe["hold_current_A"]["knee"]
    assert toe["peak_winding_temperature_C"]["knee"] > toe["peak_winding_temperature_C"]["hip"] > 25.0


def test_free_flight_with_rotors_conserves_the_energy_that_counts_them(re40_robot):
    q0 = np.array([0.0, 1.0, 0.3, -0.4, 0.6, -0.3])
    v0 = np.array([0.3, 1.0, 2.0, -1.0, 1.5, 0.5])
    result = simulate(re40_robot, lambda t, p, q, v: np.zeros(3), q0, v0, 0.3, phase="air", stop_on=())
    drift = np.max(np.abs(result.energy - result.energy[0])) / abs(result.energy[0])
    assert drift < 1e-9
    links_only = result.energy - 0.5 * np.sum(re40_robot.air.model.armature * result.v**2, axis=1)
    changed = np.max(np.abs(links_only - links_only[0]))
    assert changed > 1e3 * drift * abs(result.energy[0])  # the rotor term matters


def test_every_logged_torque_is_inside_the_envelope_even_at_events_between_samples(re40_robot):
    plan = plan_push_off(re40_robot, JumpTarget(height=0.157), check_torque=False)  # rides the envelope
    controller = JumpController(re40_robot, plan)
    q0, v0 = controller.initial_state
    result = simulate(re40_robot, controller, q0, v0, 0.7, control_rate=200.0)
    assert result.torque_clips.sum() > 0 and len(result.events) > 3
    assert _inside_envelope(re40_robot, result) <= 1e-12


def test_motor_figures_given_for_ideal_actuators_are_refused():
    with pytest.raises(InvalidArgumentError) as info:
        jumpbot_pin.load(actuators="ideal", supply_voltage=24.0)
    assert info.value.argument == "supply_voltage"
