"""Each perturbation on its own, against a hand computation or the model it changes."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import jumpbot_pin
from jumpbot_pin.description import DescriptionChanges, load_description, vary_description
from jumpbot_pin.dynamics.jumpbot import Phase
from jumpbot_pin.errors import InvalidArgumentError
from jumpbot_pin.robustness import HardwareLoop, Perturbation, World, perturbed_robot, sample_seed
from jumpbot_pin.robustness.design import Design, design_robot
from jumpbot_pin.simulation import simulate

LINKS = ("foot", "shank", "thigh", "trunk")
STANDING = np.array([0.0, 0.0, 0.6, -0.5, 0.4, -0.3])


def _variant(**changes) -> jumpbot_pin.Jumpbot:
    return jumpbot_pin.load(vary_description(load_description(), DescriptionChanges(**changes)).xml)


# -- the description's variants ---------------------------------------------------------------------------
def test_trunk_mass_moves_the_cog_by_the_hand_computed_amount(re40_robot):
    heavier = _variant(mass_scale={"trunk": 1.1})
    poses = re40_robot.air.link_poses(STANDING)
    masses = {k: re40_robot.description.inertials[k].mass for k in LINKS}
    extra = 0.1 * masses["trunk"]
    expected = (re40_robot.air.com(STANDING) * re40_robot.mass + extra * poses["trunk"].cog) / (
        re40_robot.mass + extra
    )
    assert heavier.mass == pytest.approx(re40_robot.mass + extra, abs=1e-12)
    np.testing.assert_allclose(heavier.air.com(STANDING), expected, atol=1e-12)
    assert np.linalg.norm(heavier.air.com(STANDING) - re40_robot.air.com(STANDING)) > 1e-3


def test_a_cog_shift_moves_that_link_cog_along_its_axes(re40_robot):
    shifted = _variant(com_shift={"thigh": (0.004, -0.002)})
    before = re40_robot.air.link_poses(STANDING)["thigh"]
    after = shifted.air.link_poses(STANDING)["thigh"]
    a = (
        before.angle
    )  # the link's x axis is (−sin a, cos a) in (x, z); its z axis turned 90° counter-clockwise
    along, across = np.array([-np.sin(a), np.cos(a)]), np.array([-np.cos(a), -np.sin(a)])
    np.testing.assert_allclose(after.cog - before.cog, 0.004 * along - 0.002 * across, atol=1e-12)
    np.testing.assert_allclose(after.joint, before.joint, atol=1e-15)


def test_an_inertia_scale_changes_h_by_the_link_inertia(re40_robot):
    scaled = _variant(inertia_scale={"trunk": 1.2})
    iyy = re40_robot.description.inertials["trunk"].inertia[1, 1]
    H0 = pin.crba(re40_robot.air.model, re40_robot.air.model.createData(), STANDING)
    H1 = pin.crba(scaled.air.model, scaled.air.model.createData(), STANDING)
    # the trunk's rotation about the COG enters every angular coordinate (q3 … q6) with weight 1
    expected = np.zeros((6, 6))
    expected[2:, 2:] = 0.2 * iyy
    np.testing.assert_allclose(np.triu(H1 - H0), np.triu(expected), atol=1e-12)


def test_a_length_scale_moves_the_next_joint_and_keeps_the_mass(re40_robot):
    longer = _variant(length_scale={"shank": 1.1})
    assert longer.link_lengths["shank"] == pytest.approx(1.1 * re40_robot.link_lengths["shank"], abs=1e-15)
    assert longer.mass == pytest.approx(re40_robot.mass, abs=1e-12)
    q = np.zeros(6)  # all links upright: the knee at foot + shank height
    knee = longer.air.contact_points(q)["knee_point"]
    assert knee[1] == pytest.approx(
        re40_robot.air.contact_points(q)["knee_point"][1] + 0.1 * re40_robot.link_lengths["shank"], abs=1e-12
    )


def test_a_gear_ratio_scales_torque_speed_and_rotor_inertia(re40_robot):
    geared = design_robot(Design(gear_ratio=10.0))
    ratio = 10.0 / 8.0
    np.testing.assert_allclose(
        geared.actuators.armature, ratio**2 * re40_robot.actuators.armature, rtol=1e-12
    )
    # below the voltage line the torque at rest is N η k_t I_max: it scales with N
    np.testing.assert_allclose(geared.torque_limit, ratio * re40_robot.torque_limit, rtol=1e-12)
    free = [p.supply_voltage / (p.motor.torque_constant * p.gear_ratio) for p in geared.actuators.parameters]
    free0 = [
        p.supply_voltage / (p.motor.torque_constant * p.gear_ratio) for p in re40_robot.actuators.parameters
    ]
    np.testing.assert_allclose(free, np.array(free0) / ratio, rtol=1e-12)


def test_a_design_sets_the_trunk_mass_in_kilograms():
    robot = design_robot(Design(trunk_mass=2.5))
    assert robot.description.inertials["trunk"].mass == pytest.approx(2.5, abs=1e-12)


def test_no_change_is_the_same_description():
    description = load_description()
    assert vary_description(description, DescriptionChanges()) is description


@pytest.mark.parametrize(
    "changes",
    [
        {"mass_scale": {"arm": 1.1}},
        {"mass_scale": {"trunk": -1.0}},
        {"length_scale": {"trunk": float("nan")}},
        {"com_shift": {"foot": (0.1,)}},
        {"gear_ratio": 0.0},
    ],
)
def test_bad_description_changes_are_refused_by_name(changes):
    with pytest.raises(InvalidArgumentError):
        DescriptionChanges(**changes)


# -- the perturbation as data --------------------------------------------------------------------------------
def test_a_seed_names_a_world():
    p = Perturbation.realistic()
    assert p.draw(7) == p.draw(7)
    assert p.draw(7) != p.draw(8)


def test_the_draws_come_in_a_fixed_order():
    masses = Perturbation(mass_sigma=0.03).draw(11).changes.mass_scale
    both = Perturbation(mass_sigma=0.03, com_sigma=0.003, delay=(0, 2)).draw(11)
    assert both.changes.mass_scale == masses  # switching other figures on does not move these draws
    assert Perturbation().draw(11).changes.empty


def test_the_draws_stay_in_their_ranges():
    p = Perturbation.realistic()
    worlds = [p.draw(sample_seed(3, i)) for i in range(200)]
    assert all(0.80 <= w.gear_efficiency <= 0.90 for w in worlds)
    assert all(0.92 <= w.supply_fraction <= 1.0 for w in worlds)
    assert all(w.delay in (1, 2) for w in worlds) and {w.delay for w in worlds} == {1, 2}
    scales = np.array([w.changes.mass_scale["trunk"] for w in worlds])
    assert np.all(np.abs(scales - 1) <= 3 * 0.03 + 1e-12)
    assert 0.02 < np.std(scales) < 0.04


def test_sample_seeds_are_the_spawned_children_of_the_root():
    children = np.random.SeedSequence(2026).spawn(5)
    for i, child in enumerate(children):
        assert sample_seed(2026, i) == int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))
    with pytest.raises(InvalidArgumentError):
        sample_seed(-1, 0)


def test_a_perturbation_file_round_trips(tmp_path):
    p = Perturbation.realistic()
    path = tmp_path / "p.json"
    path.write_text(json.dumps(p.to_dict()))
    assert Perturbation.from_file(path) == p
    toml = tmp_path / "p.toml"
    toml.write_text("[perturbation]\nmass_sigma = 0.05\ndelay = [0, 3]\nencoder_counts = 4096\n")
    assert Perturbation.from_file(toml) == Perturbation(mass_sigma=0.05, delay=(0, 3), encoder_counts=4096)
    bad = tmp_path / "bad.toml"
    bad.write_text('mass_sigma = "lots"\n')
    with pytest.raises(InvalidArgumentError, match="bad.toml: mass_sigma") as info:
        Perturbation.from_file(bad)
    assert info.value.argument == "perturbation"
    with pytest.raises(InvalidArgumentError, match="seed"):
        Perturbation().draw(-1)


@pytest.mark.parametrize(
    "data",
    [
        {"mas_sigma": 0.1},
        {"gear_efficiency": [0.9, 0.8]},
        {"gear_efficiency": [0.8, 1.2]},
        {"encoder_counts": 2},
        {"velocity_cutoff": 600.0},
        {"delay": [2, 1]},
        {"mass_sigma": 0.5},
    ],
)
def test_bad_perturbations_are_refused_by_name(data):
    with pytest.raises(InvalidArgumentError):
        Perturbation.from_dict(data)


def test_the_plant_of_a_world(re40_robot):
    world = World(
        changes=DescriptionChanges(mass_scale={"trunk": 1.1}), gear_efficiency=0.8, supply_fraction=0.9
    )
    plant = perturbed_robot(world)
    assert plant.mass == pytest.approx(re40_robot.mass + 0.1 * 2.031, abs=1e-12)
    parameters = plant.actuators.parameters[0]
    assert parameters.gear_efficiency == 0.8
    assert parameters.supply_voltage == pytest.approx(0.9 * 48.0, abs=1e-12)
    assert perturbed_robot(World()) is perturbed_robot(World())  # the nominal robot itself


# -- the hardware loop ---------------------------------------------------------------------------------
class TimeTorque:
    """A controller whose torque is a function of time only (so a delay shows as a time shift)."""

    def reset(self, t0=0.0, phase=Phase.AIR, q0=None, v0=None):
        pass

    def __call__(self, t, phase, q, v):
        return np.array([np.sin(40 * t), 0.5 * np.cos(25 * t), t])


def _drop(robot, controller):
    q0 = np.array([0.0, 1.0, 0.6, -0.5, 0.4, -0.3])
    return simulate(robot, controller, q0, np.zeros(6), 0.2, phase=Phase.AIR, control_rate=1000.0)


def test_a_delay_of_two_samples_shifts_the_torque_log_by_2_ms(robot):
    plain = _drop(robot, TimeTorque())
    delayed = _drop(robot, HardwareLoop(TimeTorque(), World(delay=2)))
    on_sample = np.abs(delayed.t * 1000 - np.round(delayed.t * 1000)) < 1e-9  # (rows at events hold)
    last = np.r_[delayed.t[1:] != delayed.t[:-1], True]  # at a switch: the row after it
    late = (delayed.t >= 0.002 - 1e-12) & on_sample & last
    assert late.sum() > 150
    shifted = np.array([TimeTorque()(t - 0.002, None, None, None) for t in delayed.t[late]])
    np.testing.assert_allclose(delayed.tau[late], shifted, atol=1e-12)
    early = delayed.t < 0.002 - 1e-12  # the first command is held until the line fills
    np.testing.assert_allclose(delayed.tau[early], np.repeat(plain.tau[:1], early.sum(), axis=0), atol=1e-12)


def test_the_torque_error_and_the_friction(robot):
    world = World(gear_efficiency=0.8, coulomb_friction=(0.1, 0.2, 0.05), viscous_friction=(0.01, 0.0, 0.002))
    loop = HardwareLoop(TimeTorque(), world, nominal_efficiency=0.85)
    loop.reset(0.0, Phase.AIR, np.zeros(6), np.zeros(6))
    v = np.array([0.0, 0.0, 0.0, 2.0, -0.01, 0.0])
    out = loop(0.3, Phase.AIR, np.zeros(6), v)
    sat = np.clip(v[3:] / 0.05, -1, 1)
    expected = 0.8 / 0.85 * TimeTorque()(0.3, None, None, None) - np.array(world.viscous_friction) * v[3:]
    np.testing.assert_allclose(out, expected - np.array(world.coulomb_friction) * sat, atol=1e-15)


def test_the_encoders_quantize_and_the_velocity_filter_converges():
    world = World(encoder_counts=16000, velocity_cutoff=150.0)
    loop = HardwareLoop(TimeTorque(), world)
    quantum = 2 * np.pi / 16000
    rate = np.array([0.0, 0.0, 1.0, -2.0, 3.0, 0.5])
    q0 = np.array([0.0, 0.0, 0.3, -0.4, 0.5, -0.6])
    loop.reset(0.0, Phase.AIR, q0, np.zeros(6))
    alpha = 1 - np.exp(-2 * np.pi * 150.0 * 1e-3)
    for k in range(1, 40):
        t = 1e-3 * k
        q_hat, v_hat = loop.measure(t, q0 + rate * t, rate)
        np.testing.assert_allclose(q_hat[2:] / quantum, np.round(q_hat[2:] / quantum), atol=1e-9)
        assert np.all(np.abs(q_hat[2:] - (q0 + rate * t)[2:]) <= quantum / 2 + 1e-15)
    # a first-order filter of the differenced counts: the error is (1 − α)^k of the step, plus a count's noise
    assert np.all(np.abs(v_hat[2:] - rate[2:]) <= (1 - alpha) ** 39 * 3.0 + quantum / 1e-3)
    assert np.all(np.abs(v_hat[2:] - rate[2:]) < 0.5)


def test_an_exact_world_is_the_unwrapped_run(re40_robot):
    from jumpbot_pin.jump.run import run_jump

    plain = run_jump(re40_robot)
    wrapped = run_jump(re40_robot, interface=lambda c: HardwareLoop(c, World(), 0.85))
    np.testing.assert_array_equal(wrapped.result.tau, plain.result.tau)
    np.testing.assert_array_equal(wrapped.result.q, plain.result.q)
