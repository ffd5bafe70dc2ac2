"""Unilateral contacts at the tip and the heel, the flat foot, sliding and joint stops, against physics.

References that do not go through jumpbot_pin.dynamics.foot_contact: pin.impulseDynamics on the three
independent rows of a flat foot, Carnot's energy loss, Newton's law for the COG, Coulomb's deceleration μ g,
a KKT solve of the flat slide, Pinocchio 4.1's ADMM constraint solver, the URDF's limits and the floor.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from support.contacts import (
    SLIDING,
    STICKING,
    RandomStart,
    admm_forces,
    com_acceleration,
    duplicated_events,
    flat_block_rows,
    flat_slide_kkt,
    heel_heights,
    impulse_dynamics,
    kinetic_energy,
    mass_matrix,
    normal_forces,
    point_force,
    random_start,
    slip_speeds,
)

from jumpbot_pin.dynamics.foot_contact import ContactMode, FloorContacts, PointContact, Stop
from jumpbot_pin.errors import InvalidArgumentError, SimulationError
from jumpbot_pin.simulation import SimulationResult, simulate

MU = 0.8  # simulate's default friction coefficient
IMPACTS = ("touchdown", "heel_strike", "joint_stop")


def zero_torque(t, phase, q, v):
    return np.zeros(3)


def holding_pd(robot, reference, kp=80.0, kd=3.0, *, knee=None, gravity_in_air=False):
    """Joint PD to ``reference`` + the joints' gravity torques (on the floor, or always); ``knee``: a fixed
    knee torque instead."""
    model = robot.air.model
    data = model.createData()
    reference = np.asarray(reference, dtype=float)

    def controller(t, phase, q, v):
        tau = kp * (reference - q[3:]) - kd * v[3:]
        if gravity_in_air or phase != "air":
            tau = tau + pin.computeGeneralizedGravity(model, data, q)[3:]
        if knee is not None:
            tau[1] = knee
        return tau

    return controller


def rows_at(result: SimulationResult, time: float) -> np.ndarray:
    """Indices of the rows logged at exactly ``time`` (an event's left and right limits)."""
    return np.flatnonzero(result.t == time)


@pytest.fixture(scope="module")
def floor(robot) -> FloorContacts:
    return FloorContacts(robot.air.model, MU)


# -- 1. a block-like drop onto the flat foot ------------------------------------------------------
@pytest.mark.parametrize(
    "v_before",
    [
        [0.3, -1.0, 0.0, 0.2, 0.1, -0.1],
        [-0.2, -0.6, 0.0, 0.0, 0.0, 0.0],
        [0.1, -1.5, 0.4, -0.5, 0.8, 0.3],
    ],
    ids=["forward", "backward", "foot-turning"],
)
def test_flat_block_impact_is_impulse_dynamics_on_tip_x_tip_z_heel_z(robot, floor, v_before):
    model = robot.air.model
    data = model.createData()
    q = np.r_[0.0, 0.0, floor.flat_angle, -floor.flat_angle, 0.3, -0.3]
    v_before = np.array(v_before)
    points = robot.air.contact_points(q)
    assert abs(points["foot_tip"][1]) < 1e-12 and abs(points["heel"][1]) < 1e-12

    solution = floor.impact(q, v_before)

    assert solution.mode == ContactMode(PointContact.STICK, PointContact.STICK)
    assert solution.consistent
    rows = flat_block_rows(model, data, q)
    assert np.linalg.matrix_rank(rows) == 3
    v_after, impulses = impulse_dynamics(model, data, q, v_before, rows)
    np.testing.assert_allclose(solution.result, v_after, rtol=0, atol=1e-10)
    logged = np.array(
        [solution.tip_force[0] + solution.heel_force[0], solution.tip_force[1], solution.heel_force[1]]
    )
    np.testing.assert_allclose(logged, impulses, rtol=0, atol=1e-10)
    H = mass_matrix(model, data, q)
    np.testing.assert_allclose(H @ (solution.result - v_before), rows.T @ logged, rtol=0, atol=1e-10)
    # plastic: both points stop (the heel's x row too), the floor only pushes, inside the cone
    np.testing.assert_allclose(rows @ solution.result, 0.0, atol=1e-12)
    assert abs(floor.heel_velocity(q, solution.result)[0]) < 1e-12
    assert logged[1] > 0.0 and logged[2] > 0.0 and abs(logged[0]) <= MU * (logged[1] + logged[2])
    # Carnot: the kinetic energy falls by ½ Δq̇ᵀ H Δq̇
    before, after = kinetic_energy(model, data, q, v_before), kinetic_energy(model, data, q, solution.result)
    dv = solution.result - v_before
    assert after < before
    assert before - after == pytest.approx(0.5 * dv @ H @ dv, rel=1e-10)


def test_flat_drop_strikes_tip_and_heel_at_one_instant_and_stands_flat(robot, floor):
    model = robot.air.model
    data = model.createData()
    joints = np.array([-floor.flat_angle, 0.3, -0.3])
    height, vx, vz = 0.02, 0.1, -0.5
    q0 = np.r_[0.0, height, floor.flat_angle, joints]
    v0 = np.array([vx, vz, 0.0, 0.0, 0.0, 0.0])

    result = simulate(robot, holding_pd(robot, joints), q0, v0, 0.3, phase="air")

    (touchdown,) = result.events_of("touchdown")
    (heel_strike,) = result.events_of("heel_strike")
    assert touchdown.time == heel_strike.time
    g = robot.gravity
    expected = (vz + math.sqrt(vz**2 + 2.0 * g * height)) / g  # the rigid body falls freely (no torque)
    assert touchdown.time == pytest.approx(expected, abs=1e-9)
    before, after = rows_at(result, touchdown.time)[[0, -1]]
    assert result.phase[before] == "air" and result.phase[after] == "flat"
    q, v_before = result.q[before], result.v[before]
    v_after, impulses = impulse_dynamics(model, data, q, v_before, flat_block_rows(model, data, q))
    np.testing.assert_allclose(result.v[after], v_after, rtol=0, atol=1e-9)
    tip_impulse, heel_impulse = (
        np.array(touchdown.details["impulse"]),
        np.array(heel_strike.details["impulse"]),
    )
    np.testing.assert_allclose(
        [tip_impulse[0] + heel_impulse[0], tip_impulse[1], heel_impulse[1]], impulses, rtol=0, atol=1e-9
    )
    loss = kinetic_energy(model, data, q, v_before) - kinetic_energy(model, data, q, v_after)
    assert touchdown.details["energy_loss"] == pytest.approx(loss, rel=1e-9)
    assert result.energy[before] - result.energy[after] == pytest.approx(loss, rel=1e-9)
    # the robot then stands on its flat foot to the end
    assert set(result.phase[after:]) == {"flat"}
    assert np.abs(result.q[after:, 1]).max() < 1e-12 and np.abs(result.v[after:, :3]).max() < 1e-12


# -- 2. a rocking foot with no motor torque -------------------------------------------------------
ROCKING = {
    # (q3 − flat angle, q4, q5, q6), (q̇3 … q̇6): on the tip, the heel up; the foot falls back onto it
    "tip-flat-tip": ((-0.1, None, 0.0, 0.0), (2.0, 0.0, 0.0, 0.0)),  # q4 None: the shank upright
    "tip-flat-heel": ((-0.15, -1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)),
}


@pytest.fixture(scope="module")
def rocking_runs(robot, floor) -> dict[str, SimulationResult]:
    runs = {}
    for name, ((dq3, q4, q5, q6), rates) in ROCKING.items():
        q0 = np.r_[0.0, 0.0, floor.flat_angle + dq3, -floor.flat_angle if q4 is None else q4, q5, q6]
        runs[name] = simulate(robot, zero_torque, q0, np.r_[0.0, 0.0, rates], 1.0, phase="ground")
    return runs


@pytest.mark.parametrize("name", list(ROCKING))
def test_rocking_foot_with_zero_torque_never_gains_energy(rocking_runs, name):
    result = rocking_runs[name]
    kinds = Counter(str(e.kind) for e in result.events)
    assert kinds["heel_strike"] >= 1
    assert kinds["tip_lift"] + kinds["heel_lift"] >= 1
    assert {"ground", "flat"} <= set(result.phase)
    energy = result.energy
    rise = np.diff(energy) / np.abs(energy[:-1])
    assert rise.max() <= 1e-7, (rise.max(), result.t[1:][rise.argmax()])
    assert energy[-1] < energy[0]
    for event in result.events:
        if event.kind not in IMPACTS:
            continue
        assert event.details["energy_loss"] >= 0.0, event
        at = rows_at(result, event.time)
        losses = {
            e.details["energy_loss"] for e in result.events if e.time == event.time and e.kind in IMPACTS
        }
        if len(losses) == 1:  # one impact at that instant: the log's rows around it show its loss, to within
            # the put-on-the-constraints of the phase after (it zeroes normal speeds ≤ 1e-7 m/s: ~1e-7 J)
            drop = energy[at[0]] - energy[at[-1]]
            assert drop == pytest.approx(event.details["energy_loss"], abs=1e-7), event


# -- 3. a flat foot sliding on μ = 0.05 -----------------------------------------------------------
SLIDE_MU, SLIDE_V0 = 0.05, 0.2


@pytest.fixture(scope="module")
def flat_slide(robot):
    floor = FloorContacts(robot.air.model, SLIDE_MU)
    joints = np.array([-floor.flat_angle, 0.3, -0.3])
    q0 = np.r_[0.0, 0.0, floor.flat_angle, joints]
    v0 = np.array([SLIDE_V0, 0.0, 0.0, 0.0, 0.0, 0.0])  # the whole robot moving forward
    controller = holding_pd(robot, joints, kp=2000.0, kd=100.0)
    result = simulate(
        robot, controller, q0, v0, 0.5, phase="air", friction_coefficient=SLIDE_MU, control_rate=None
    )
    return floor, result


def test_flat_slide_decelerates_at_mu_g_and_sticks_at_v0_over_mu_g(robot, flat_slide):
    floor, result = flat_slide
    model = robot.air.model
    data = model.createData()
    M, g = robot.mass, robot.gravity
    stick = result.first_event("stick")
    assert stick is not None
    expected = SLIDE_V0 / (SLIDE_MU * g)
    assert stick.time == pytest.approx(expected, rel=1e-3)
    sliding = result.t < stick.time
    assert set(result.phase[sliding]) == {"flat_slide"}
    assert sliding.sum() > 300
    fx, fz = result.grf[:, 0], result.grf[:, 1]
    # Coulomb on the cone's edge, opposing the forward slip
    assert np.abs(fx[sliding] + SLIDE_MU * fz[sliding]).max() <= 1e-9
    assert result.v[sliding, 0].min() >= -1e-9 and fx[sliding].max() < 0.0
    # an own KKT solve of the flat slide gives the logged normal forces; Newton: M ẍ_G = F_x
    tip_fz, heel_fz = normal_forces(result)
    worst_force = worst_newton = worst_coulomb = 0.0
    for i in np.flatnonzero(sliding):
        q, v = result.q[i], result.v[i]
        a, fz_tip, fz_heel = flat_slide_kkt(model, data, q, v, result.tau[i], SLIDE_MU, +1)
        worst_force = max(worst_force, abs(fz_tip - tip_fz[i]), abs(fz_heel - heel_fz[i]))
        acc = com_acceleration(model, data, q, v, a)
        worst_newton = max(worst_newton, abs(M * acc[0] - fx[i]), abs(M * acc[1] - (fz[i] - M * g)))
        worst_coulomb = max(worst_coulomb, abs(acc[0] + SLIDE_MU * g))
    assert worst_force <= 1e-9 * M * g
    assert worst_newton <= 1e-9 * M * g
    assert worst_coulomb <= 0.02 * SLIDE_MU * g  # the joints are held nearly rigid: Fz ≈ M g
    # the COG's horizontal speed lost by the stick: the impulse of the logged friction (trapezoid, 1 kHz)
    idx = np.flatnonzero(sliding | (result.t == stick.time))
    t = result.t[idx]
    impulse = np.sum(0.5 * (fx[idx][1:] + fx[idx][:-1]) * np.diff(t))
    lost = result.com_velocity[idx[-1], 0] - result.com_velocity[0, 0]
    assert lost == pytest.approx(impulse / M, abs=2e-5)
    # after the stick: the flat foot at rest, inside the cone
    after = result.t > stick.time
    assert set(result.phase[after]) == {"flat"}
    assert np.abs(result.v[after, 0]).max() <= 1e-12
    assert (np.abs(fx[after]) - SLIDE_MU * fz[after]).max() <= 1e-9


# -- 4. the random drop campaign ------------------------------------------------------------------
CAMPAIGN = {"ideal": range(110), "re40": range(30)}
CAMPAIGN_T = 0.5


@dataclass
class Drop:
    robot: str
    start: RandomStart
    result: SimulationResult | None
    error: SimulationError | None

    def __str__(self) -> str:
        return f"{self.robot} {self.start}"


@pytest.fixture(scope="module")
def campaign(robot, re40_robot) -> list[Drop]:
    drops = []
    for kind, jumpbot in (("ideal", robot), ("re40", re40_robot)):
        flat = FloorContacts(jumpbot.air.model, MU).flat_angle
        for seed in CAMPAIGN[kind]:
            start = random_start(jumpbot, flat, seed)
            try:
                result = simulate(jumpbot, start.controller, start.q0, start.v0, CAMPAIGN_T, phase="air")
            except SimulationError as error:
                drops.append(Drop(kind, start, None, error))
                continue
            drops.append(Drop(kind, start, result, None))
    return drops


def finished(campaign) -> list[Drop]:
    return [drop for drop in campaign if drop.result is not None]


def test_random_drops_never_sink_into_the_floor_nor_pass_a_stop(robot, floor, campaign):
    lower, upper = robot.air.limits.lower, robot.air.limits.upper
    done = finished(campaign)
    assert len(done) >= 100
    kinds = Counter(str(e.kind) for drop in done for e in drop.result.events)
    for kind in ("touchdown", "heel_strike", "tip_lift", "heel_lift", "slip", "stick", "joint_stop"):
        assert kinds[kind] > 0, kinds  # the campaign reaches every contact change
    worst = Counter()
    for drop in done:
        result = drop.result
        depth = min(result.q[:, 1].min(), heel_heights(floor, result).min())
        outside = max((result.q[:, 3:] - upper[3:]).max(), (lower[3:] - result.q[:, 3:]).max())
        assert depth >= -1e-9, (depth, str(drop))
        assert outside <= 1e-9, (outside, str(drop))
        tip, heel = normal_forces(result)
        pull = -min(tip.min(), heel.min())
        if (drop.robot, drop.start.seed) not in NEAR_PAINLEVE:  # (its bound: the xfail test below)
            assert pull <= 1e-3, (pull, str(drop))  # coarse; the exact bound: the next tests
        if drop.start.zero_torque:  # no motor work: impacts and friction only take energy away
            rise = (np.diff(result.energy) / np.abs(result.energy[:-1])).max()
            assert rise <= 1e-7, (rise, str(drop))
            worst["rise"] = max(worst["rise"], rise)
        worst["depth"] = max(worst["depth"], -depth)
        worst["outside"] = max(worst["outside"], outside)
        worst["pull"] = max(worst["pull"], pull)
    print(f"\ncampaign: {len(done)} runs, worst {dict(worst)}, {dict(kinds)}")


def test_random_drops_finish_without_simulation_error(campaign):
    failed = [f"{drop}: {drop.error}" for drop in campaign if drop.error is not None]
    assert not failed, "\n".join(failed)


#: a start that passes a Painlevé-like state: the tip slides with J_z M⁻¹ W_zᵀ near 3e-6, so its normal force
#: is −(J_z q̈_free + γ)/3e-6 and carries the round-off of q̈ times 3e5 (see the xfail below)
NEAR_PAINLEVE = {("re40", 21)}


def _worst_pull(drop) -> float:
    tip, heel = normal_forces(drop.result)
    return float(min(tip.min(), heel.min()))


def test_random_drops_floor_never_pulls(campaign):
    pulling = [
        f"{drop.robot} seed {drop.start.seed}: Fz = {_worst_pull(drop):.3g} N"
        for drop in finished(campaign)
        if (drop.robot, drop.start.seed) not in NEAR_PAINLEVE and _worst_pull(drop) < -1e-9
    ]
    assert not pulling, pulling


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="known limit: near Painlevé's paradox (re40 seed 21, J_z M⁻¹ W_zᵀ → 3e-6) the sliding tip's normal"
    " force is ill-conditioned: it falls from 8.5 N to 0 within ~1e-12 s, so the lift-off row's Fz is the"
    " root's time tolerance times that slope, −1e-3 N give or take round-off (−0.9e-3 … −3.5e-3 N across"
    " engines whose states agree to 1e-12)",
)
def test_random_drops_floor_never_pulls_near_painleve(campaign):
    worst = [_worst_pull(d) for d in finished(campaign) if (d.robot, d.start.seed) in NEAR_PAINLEVE]
    assert worst and min(worst) >= -1e-9, worst


def test_random_drops_friction_opposes_the_slip(floor, campaign):
    wrong = []
    for drop in finished(campaign):
        result = drop.result
        speeds = slip_speeds(floor, result)
        for phase, who in SLIDING.items():
            rows = result.phase == phase
            force = point_force(result, who)
            slip = speeds["tip" if who == "foot" else who]
            bad = rows & (force[:, 1] > 0.0) & (np.abs(slip) > 1e-7) & (force[:, 0] * slip > 0.0)
            if bad.any():
                wrong.append(
                    f"{drop.robot} seed {drop.start.seed} {phase}: {np.abs(slip[bad]).max():.3g} m/s"
                )
    assert not wrong, wrong


def test_random_drops_log_each_event_once(campaign):
    twice = [(drop.robot, drop.start.seed, duplicated_events(drop.result)) for drop in finished(campaign)]
    twice = [entry for entry in twice if entry[2]]
    assert not twice, twice[:5]


# -- 5. a joint driven into its stop --------------------------------------------------------------
@pytest.fixture(scope="module")
def knee_push(robot, floor):
    q0 = np.r_[0.0, 0.0, floor.flat_angle, -1.5, 1.5, -1.2]  # crouched on the flat foot
    controller = holding_pd(robot, q0[3:], kp=60.0, kd=1.5, knee=20.0, gravity_in_air=True)
    return simulate(robot, controller, q0, np.zeros(6), 0.5, phase="ground")


def test_knee_driven_into_its_stop_stays_there_at_rest(robot, floor, knee_push):
    result = knee_push
    model = robot.air.model
    data = model.createData()
    knee, limit = 4, robot.air.limits.upper[4]
    assert result.q[:, knee].max() <= limit + 1e-9
    stops = [e for e in result.events_of("joint_stop") if e.details["joint"] == "knee"]
    assert stops and stops[0].details["bound"] == "upper" and stops[0].details["limit"] == limit
    first = stops[0]
    assert first.details["velocity"] > 0.0 and first.details["impulse"] < 0.0
    assert first.details["energy_loss"] > 0.0
    # the strike: in flight, the stop's row alone; q̇ after is pin.impulseDynamics on e_knee
    before, after = rows_at(result, first.time)[[0, -1]]
    assert result.phase[before] == "air"
    row = np.zeros((1, 6))
    row[0, knee] = 1.0
    q = result.q[before]
    v_after, impulse = impulse_dynamics(model, data, q, result.v[before], row)
    np.testing.assert_allclose(result.v[after], v_after, rtol=0, atol=1e-9)
    assert first.details["impulse"] == pytest.approx(impulse[0], rel=1e-9)
    loss = kinetic_energy(model, data, q, result.v[before]) - kinetic_energy(model, data, q, v_after)
    assert first.details["energy_loss"] == pytest.approx(loss, rel=1e-9)
    # engaged from then on (+20 N m pushes it in; it lands and stays crouched on the stop): at rest there
    releases = [e for e in result.events_of("stop_release") if e.details["joint"] == "knee"]
    end = releases[0].time if releases else math.inf
    engaged = (np.arange(len(result.t)) >= after) & (result.t < end)
    assert engaged.sum() > 100
    assert np.abs(result.q[engaged, knee] - limit).max() <= 1e-9
    assert np.abs(result.v[engaged, knee]).max() <= 1e-9


# -- 6. the mode choice against Pinocchio's ADMM ----------------------------------------------------
def admm_cases(robot) -> dict:
    """name → (μ, q, τ (3,), touching points, joints at their upper stop, the phase it is about); v = 0."""
    model = robot.air.model
    data = model.createData()
    contacts = FloorContacts(model, MU)
    flat = contacts.flat_angle
    stand = np.r_[0.0, 0.0, flat, -flat, 0.3, -0.3]
    gravity = pin.computeGeneralizedGravity(model, data, stand)[3:]
    tilted = np.r_[0.0, 0.0, flat - 0.3, -flat + 0.3, 0.3, -0.3]  # on the tip, the heel up
    on_heel = np.r_[0.0, 0.0, flat + 0.3, -flat + 0.3, 0.3, -0.3]  # on the heel, the tip up
    on_heel[1] = -contacts.heel_offset(on_heel[2])[1]
    crouched = np.r_[0.0, 0.0, flat, -1.4, 2.6, -1.2]  # the knee at its upper stop
    crouched_gravity = pin.computeGeneralizedGravity(model, data, crouched)[3:]
    both = ("tip", "heel")
    return {
        "flat-at-rest": (MU, stand, gravity + [0.5, -0.3, 0.2], both, (), "flat"),
        "flat-heel-lifts": (MU, stand, gravity + [8.0, 0.0, 0.0], both, (), "ground"),
        "flat-tip-lifts": (MU, stand, gravity + [-8.0, 0.0, 0.0], both, (), "heel"),
        "flat-slides-forward": (0.1, stand, gravity + [0.0, -3.0, 6.0], both, (), "flat_slide"),
        "flat-slides-back": (0.1, stand, gravity + [0.0, 3.0, 6.0], both, (), "flat_slide"),
        "tip-only": (MU, tilted, np.array([0.3, -0.2, 0.1]), ("tip",), (), "ground"),
        "heel-only": (MU, on_heel, np.zeros(3), ("heel",), (), "heel"),
        "heel-only-slides": (MU, on_heel, np.array([0.3, -0.2, 0.1]), ("heel",), (), "heel_slide"),
        "knee-on-its-stop": (MU, crouched, crouched_gravity + [0.0, 5.0, 0.0], both, ("knee",), "heel"),
    }


ADMM_CASES = [
    "flat-at-rest",
    "flat-heel-lifts",
    "flat-tip-lifts",
    "flat-slides-forward",
    "flat-slides-back",
    "tip-only",
    "heel-only",
    "heel-only-slides",
    "knee-on-its-stop",
]


def oracle_point_state(force: np.ndarray, acceleration: np.ndarray, tol: float) -> PointContact:
    """The contact state the ADMM solution shows: off without load, sliding with a tangential acceleration."""
    if force[1] <= tol:
        return PointContact.OFF
    if abs(acceleration[0]) <= 1e-6:
        return PointContact.STICK
    return PointContact.SLIDE_FORWARD if acceleration[0] > 0.0 else PointContact.SLIDE_BACK


@pytest.mark.parametrize("name", ADMM_CASES)
def test_mode_choice_matches_pinocchio_admm(robot, name):
    mu, q, tau3, points, upper_stops, phase = admm_cases(robot)[name]
    model = robot.air.model
    data = model.createData()
    contacts = FloorContacts(model, mu)
    for point in ("tip", "heel"):  # the state touches exactly the points given to the oracle
        height = q[1] if point == "tip" else contacts.heel(q)[1]
        assert (abs(height) < 1e-12) == (point in points), (point, height)
    v = np.zeros(6)

    chosen = contacts.select(q, v, pin.aba(model, data, q, v, np.r_[0.0, 0.0, 0.0, tau3]))
    oracle = admm_forces(model, q, v, tau3, points, mu, upper_stops)

    assert oracle.converged, oracle.iterations
    assert chosen.consistent
    scale = max(1.0, np.abs(np.r_[oracle.tip, oracle.heel]).max())
    tol = 1e-6 * scale
    expected = ContactMode(
        *(oracle_point_state(*oracle.point(p), tol) for p in ("tip", "heel")),
        tuple(Stop(model.getJointId(j) - 1, +1) for j in upper_stops),  # (q index = joint id − 1)
    )
    assert expected.phase == phase  # the case is what it is named for
    assert chosen.mode == expected
    for point, mine in (("tip", chosen.tip_force), ("heel", chosen.heel_force)):
        assert mine[1] == pytest.approx(oracle.point(point)[0][1], abs=tol), point
    if chosen.mode.tip.down and chosen.mode.heel.down:  # only the sum of Fx is determined
        total = chosen.tip_force[0] + chosen.heel_force[0]
        assert total == pytest.approx(oracle.tip[0] + oracle.heel[0], abs=tol)
    else:
        assert chosen.tip_force[0] == pytest.approx(oracle.tip[0], abs=tol)
        assert chosen.heel_force[0] == pytest.approx(oracle.heel[0], abs=tol)
    np.testing.assert_allclose(chosen.stop_forces, oracle.stops, rtol=0, atol=tol)


# -- 7. the friction cone on every sticking row ---------------------------------------------------
CONE_MU, CONE_SEEDS = 0.3, range(200, 215)


def test_sticking_rows_stay_inside_the_friction_cone(robot, campaign, rocking_runs, knee_push):
    runs = [(MU, drop.result) for drop in finished(campaign)]
    runs += [(MU, result) for result in rocking_runs.values()] + [(MU, knee_push)]
    flat = FloorContacts(robot.air.model, CONE_MU).flat_angle
    for seed in CONE_SEEDS:  # a slippery floor, so that the cone's edge is reached
        start = random_start(robot, flat, seed)
        try:
            result = simulate(
                robot, start.controller, start.q0, start.v0, CAMPAIGN_T, "air", friction_coefficient=CONE_MU
            )
        except SimulationError:
            continue  # (a failure of the campaign's kind; this test is about the rows of finished runs)
        runs.append((CONE_MU, result))
    checked, worst = 0, -math.inf
    for mu, result in runs:
        for phase, who in STICKING.items():
            rows = result.phase == phase
            if not rows.any():
                continue
            force = point_force(result, who)[rows]
            excess = (np.abs(force[:, 0]) - mu * force[:, 1]).max()
            worst = max(worst, excess)
            checked += int(rows.sum())
            assert excess <= 1e-9, (phase, excess)
    assert checked > 10_000
    assert any(e.kind == "slip" for mu, result in runs if mu == CONE_MU for e in result.events)
    print(f"\ncone: {checked} sticking rows, worst |Fx| − μ Fz = {worst:.3g} N")


# -- the cases the campaign found (bugs fixed since: each must stay fixed) ----------------------------
def test_slide_that_reverses_at_once_sticks_or_turns_instead_of_blowing_up(robot, floor):
    # ideal seed 104 of the campaign from its last control sample before the slip (t = 0.364 s there)
    q0 = np.array(
        [
            0.0007213598444858827,
            0.0,
            0.20887885858897237,
            -0.07791023861295718,
            1.8737668271887171,
            -1.6503576482256483,
        ]
    )
    v0 = np.array(
        [0.0, 0.0, 2.142057824532575, -0.13206347631906373, -0.9929913393799485, 1.7187254526119005]
    )
    start = random_start(robot, floor.flat_angle, 104)
    if start.kp != pytest.approx(47.793630614912054) or start.kd != pytest.approx(1.2903901107219748):
        pytest.fail("premise: the campaign's seed 104 is no longer this PD")  # (not the xfail's exception)

    before_blow_up = simulate(robot, start.controller, q0, v0, 0.007, phase="ground")

    tip = point_force(before_blow_up, "tip")
    slip = before_blow_up.v[:, 0]
    sliding = (before_blow_up.phase == "tip_slide") & (tip[:, 1] > 0.0) & (np.abs(slip) > 1e-7)
    assert before_blow_up.events_of("slip"), before_blow_up.events  # the slide that used to run away
    if sliding.any():
        power = tip[sliding, 0] * slip[sliding]  # friction's power on the slip: never positive
        assert power.max() <= 0.0, (power.max(), before_blow_up.t[sliding][power.argmax()])
    later = simulate(robot, start.controller, q0, v0, 0.02, phase="ground")  # (it used to blow up)
    assert later.end_reason in ("t_final", "fall")


def test_touchdown_that_keeps_the_phase_is_logged_once(knee_push):
    touchdowns = [(e.time, dict(e.details)) for e in knee_push.events_of("touchdown")]
    if not touchdowns:
        pytest.fail("premise: the robot no longer lands in this run")  # (not the xfail's exception)
    assert len({t for t, _ in touchdowns}) == len(touchdowns), touchdowns[:4]


def test_floor_contacts_refuse_bad_input_by_name(robot):
    with pytest.raises(InvalidArgumentError) as info:
        FloorContacts(robot.air.model, -0.1)
    assert info.value.argument == "friction_coefficient"
    floor = FloorContacts(robot.air.model, 0.8)
    with pytest.raises(InvalidArgumentError) as info:
        floor.impact([0.0] * 5, [0.0] * 6)
    assert info.value.argument == "q"
    with pytest.raises(InvalidArgumentError) as info:
        floor.select(np.zeros(6), [0.0, float("nan"), 0, 0, 0, 0], np.zeros(6))
    assert info.value.argument == "v"


def test_the_exact_flat_foot_phase_equals_the_kkt_contact_phase(robot, monkeypatch):
    """Standing flat: the 3-DOF ABA phase (the foot fixed) against the 6-DOF KKT phase of the same mode."""
    from jumpbot_pin.jump.run import run_jump
    from jumpbot_pin.simulation import contact_switch

    exact = run_jump(robot, t_final=1.2).result
    original = contact_switch.PhaseSet.__init__

    def without_flat_phase(self, *args, **kwargs):
        original(self, *args, **kwargs)
        self.flat = None

    monkeypatch.setattr(contact_switch.PhaseSet, "__init__", without_flat_phase)
    kkt = run_jump(robot, t_final=1.2).result
    assert [e.kind for e in exact.events] == [e.kind for e in kkt.events]
    flat_rows = exact.phase == "flat"
    assert flat_rows.sum() > 700 and set(kkt.phase[flat_rows]) == {"flat"}
    np.testing.assert_allclose(exact.q, kkt.q, atol=1e-8)
    np.testing.assert_allclose(exact.v, kkt.v, atol=1e-6)
    np.testing.assert_allclose(exact.heel_force, kkt.heel_force, atol=1e-5)
    np.testing.assert_allclose(exact.grf, kkt.grf, atol=1e-5)


#: starts a review found to lock the simulator (a latched guard on round-off, a joint past its stop between
#: two step ends, the RE 40 envelope's jump at ω = 0): (robot, seed, μ)
REVIEWED_STARTS = [
    ("re40", 1066, 0.3),
    ("re40", 1920, 0.8),
    ("ideal", 1247, 0.8),
    ("ideal", 1780, 0.8),
    ("re40", 1375, 0.8),
    ("re40", 1611, 0.8),
    ("re40", 1972, 0.8),
]


@pytest.mark.parametrize(("kind", "seed", "mu"), REVIEWED_STARTS)
def test_reviewed_starts_run_through(robot, re40_robot, kind, seed, mu):
    jumpbot = robot if kind == "ideal" else re40_robot
    start = random_start(jumpbot, FloorContacts(jumpbot.air.model, mu).flat_angle, seed)
    result = simulate(
        jumpbot, start.controller, start.q0, start.v0, CAMPAIGN_T, phase="air", friction_coefficient=mu
    )
    lower, upper = jumpbot.air.limits.lower[3:], jumpbot.air.limits.upper[3:]
    assert np.all(result.q[:, 3:] >= lower - 1e-9) and np.all(result.q[:, 3:] <= upper + 1e-9)
    assert result.q[:, 1].min() >= -1e-9


def test_a_jam_is_a_stick_event_flagged_in_its_details():
    from jumpbot_pin.simulation.events import ContactDetails, EventKind, details_from_json

    details = ContactDetails("heel", -0.1, "heel", jam=True)
    assert details.to_json() == {"point": "heel", "x": -0.1, "phase": "heel", "jam": True}
    assert details_from_json(EventKind.STICK, details.to_json()) == details
    assert "jam" not in ContactDetails("tip", 0.0, "ground").to_json()  # (a plain stick has no flag)
