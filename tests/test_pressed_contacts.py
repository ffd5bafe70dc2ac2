"""Issue 23, parts 1 and 3: contacts and stops engaged while pressed; energy never rises at a switch.

Before: after an impact on one stop, the other touching constraint was left separating at 1e-6…3e-5 (m/s,
rad/s), dropped from the mode choice (which kept only constraints at rest to 1e-7), and its latched guard
struck again at −ε: a limit cycle of impacts and releases sized by ε (the two-stops case: 150 impact/release
pairs per stop by 0.052 s; the loaded sliding tip: 26–33 lift-offs under 20–80 N, each with a touchdown
microseconds later; the issue's case 3: the no-progress error at 0.07 s). Velocity projections zeroed
coordinates one at a time, which raised the kinetic energy by up to 1e-6 relative.

Now (docs/contact-solvers.md): every constraint touching within the gap tolerance is in the switch's set;
rows separating slower than ZENO_VELOCITY after an impact are made persistent (a mass-metric projection);
the mode is the first consistent one with the fewest constraints released; every velocity projection is
the metric one; a switch's position snap is given back from the kinetic energy.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import jumpbot_pin
from jumpbot_pin import compiled
from jumpbot_pin.dynamics.contact import metric_projection
from jumpbot_pin.dynamics.contact_mode import GAP_TOLERANCE, ZENO_VELOCITY
from jumpbot_pin.dynamics.foot_contact import ContactMode, FloorContacts, PointContact

ENGINES = [
    "python",
    pytest.param(
        "compiled",
        marks=pytest.mark.skipif(not compiled.available(), reason=f"{compiled.unavailable_reason()}"),
    ),
]

#: the two stops: a ground start lifts off, the ankle held on its upper stop, the hip pushed into its lower
TWO_STOPS = ([0, 0, 0.45, -1.2224116, 2.25885295, -1.93644135], [5.67, -11.41, -18.38])
#: the loaded tip: it slides under 20–80 N while the hip strikes its upper stop
LOADED_TIP = ([0.0, 0.0, -0.2570, 0.2041, 1.1056, 0.3951], [0.62, 0.85, 15.86])
#: the issue's case 3 (old: "no progress" at t = 0.0727 s on both engines)
CASE3 = ([0, 0, -0.4359, -0.5351, 1.8446, 0.2819], [-8.29, -19.94, 18.94])


def constant(robot, case, engine, t_final=0.4):
    q0, tau = (np.array(x, dtype=float) for x in case)
    return jumpbot_pin.simulate(
        robot, lambda t, p, q, v: tau, q0, np.zeros(6), t_final, "ground", control_rate=None, engine=engine
    )


def contact_events(result):
    return [e for e in result.events if e.kind not in ("torque_limit", "end")]


def check_physics(robot, result):
    """No point below −1e-9 m, no normal force below −1e-9 N, no unflagged lift-off under load."""
    floor = FloorContacts(robot.air.model, 0.8)
    q = np.asarray(result.q)
    heel = q[:, 1] + np.array([floor.heel_offset(a)[1] for a in q[:, 2]])
    assert min(q[:, 1].min(), heel.min()) >= -1e-9
    heel_force = np.zeros_like(result.grf) if result.heel_force is None else result.heel_force
    assert min((result.grf[:, 1] - heel_force[:, 1]).min(), heel_force[:, 1].min()) >= -1e-9
    for t, kind, details in result.events:
        if kind == "liftoff" and details["Fz"] > 1e-3:
            assert details.get("impact") or details.get("at_sample") or details.get("painleve"), (t, details)


def test_the_zeno_cut_off_is_the_gap_tolerance_under_gravity():
    assert ZENO_VELOCITY == pytest.approx(np.sqrt(2 * 9.81 * GAP_TOLERANCE))
    assert 1e-4 < ZENO_VELOCITY < 2e-4


@pytest.mark.parametrize("engine", ENGINES)
def test_two_stops_pressed_at_once_both_hold(robot, engine):
    """The ankle on its upper stop, the hip pushed into its lower: a few impacts in turn, then both hold."""
    result = constant(robot, TWO_STOPS, engine)
    events = contact_events(result)
    assert result.end_reason == "t_final"
    burst = [e for e in events if 0.046 <= e.time < 0.0526 and e.kind in ("joint_stop", "stop_release")]
    strikes = [e for e in burst if e.kind == "joint_stop"]
    assert {e.details["joint"] for e in strikes} == {"ankle", "hip"}
    speeds = [abs(e.details["velocity"]) for e in strikes]
    assert 3 <= len(strikes) <= 8 and all(b < a for a, b in zip(speeds, speeds[1:], strict=False)), burst
    # from the last strike to the touchdown (0.0526 s) both stops are held: no release under their load
    last = strikes[-1].time
    assert not [e for e in events if last < e.time < 0.0526 and e.kind == "stop_release"], events
    assert len(events) < 60, len(events)  # (old: 300 stop events by 0.052 s)
    check_physics(robot, result)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_loaded_sliding_tip_stays_on_the_floor_unless_an_impact_throws_it(robot, engine):
    """Old: 26–33 lift-offs under load, each followed by a touchdown 0.4 µs later; now a few, each thrown."""
    result = constant(robot, LOADED_TIP, engine)
    events = contact_events(result)
    liftoffs = [e for e in events if e.kind == "liftoff"]
    loaded = [e for e in liftoffs if e.details["Fz"] > 1e-3]
    assert len(liftoffs) <= 8, liftoffs
    for e in loaded:
        # thrown off by a stop's impact at that instant (the plastic impact over every touching row), never
        # released by the mode choice under load
        assert e.details.get("impact"), e
        assert any(s.kind == "joint_stop" and s.time == e.time for s in events), e
    assert len([e for e in events if e.kind == "touchdown"]) <= 8
    assert len(events) < 60, len(events)
    check_physics(robot, result)


@pytest.mark.parametrize("engine", ENGINES)
def test_the_issues_case_3_runs_to_its_end(robot, engine):
    """Old: the no-progress error at t = 0.0727 s (thousands of stop events) on both engines."""
    result = constant(robot, CASE3, engine)
    assert result.end_reason in ("t_final", "fall")
    assert len(contact_events(result)) < 300
    check_physics(robot, result)


def limp_drops(robot, count: int, seed: int):
    """Zero-torque drops from 0.05–0.4 m, random postures (default stop_on: a fall ends the run)."""
    rng = np.random.default_rng(seed)
    floor = FloorContacts(robot.air.model, 0.8)
    lower, upper = robot.air.limits.lower, robot.air.limits.upper
    for _ in range(count):
        q0 = np.zeros(6)
        q0[2] = rng.uniform(-0.8, 1.2)
        q0[3:] = rng.uniform(lower[3:] + 0.05, upper[3:] - 0.05)
        q0[1] = rng.uniform(0.05, 0.4) - min(0.0, float(floor.heel(q0)[1]))
        yield q0


@pytest.mark.parametrize("engine", ENGINES)
def test_energy_never_rises_at_a_switch_with_zero_torque(robot, engine):
    """Across every event (left and right limits, same t) T + V rises by at most 1e-12 relative."""
    worst = -np.inf
    for q0 in limp_drops(robot, 6, seed=5):
        result = jumpbot_pin.simulate(
            robot, lambda *a: np.zeros(3), q0, np.zeros(6), 0.4, "air", control_rate=None, engine=engine
        )
        t, energy = result.t, result.energy
        same = np.flatnonzero(np.diff(t) == 0.0)
        assert len(same) > 0
        rise = (energy[same + 1] - energy[same]) / np.maximum(np.abs(energy[same]), 1.0)
        worst = max(worst, float(rise.max()))
        check_physics(robot, result)
        for e in result.events:  # what a switch could not give back is reported, and small
            assert e.details.get("energy_gain", 0.0) < 1e-7
    assert worst <= 1e-12, worst


def test_the_metric_projection_never_raises_the_kinetic_energy(robot):
    """Zeroing the held rates one at a time raises T (the old projections); the metric projection never."""
    model = robot.air.model
    data = model.createData()
    rng = np.random.default_rng(0)
    worst_zeroed, worst_metric = -np.inf, -np.inf
    for trial in range(400):
        q = np.r_[
            0.0,
            0.0,
            rng.uniform(-0.8, 1.2),
            rng.uniform(model.lowerPositionLimit[3:], model.upperPositionLimit[3:]),
        ]
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        v = np.r_[rng.uniform(-1e-7, 1e-7, 3), rng.normal(0.0, 3.0, 3)]
        rows = np.eye(6)[:3] if trial % 2 else np.eye(6)[[int(rng.integers(3, 6))]]
        v[np.flatnonzero(rows.any(0))] = rng.uniform(-1e-7, 1e-7, int(rows.any(0).sum()))
        kinetic = 0.5 * v @ mass @ v
        zeroed = v.copy()
        zeroed[np.flatnonzero(rows.any(0))] = 0.0
        metric = metric_projection(pin.computeMinverse(model, data, q), rows, v)[0]
        assert np.abs(rows @ metric).max() < 1e-15
        worst_zeroed = max(worst_zeroed, (0.5 * zeroed @ mass @ zeroed - kinetic) / kinetic)
        worst_metric = max(worst_metric, (0.5 * metric @ mass @ metric - kinetic) / kinetic)
    assert worst_zeroed > 1e-9  # (the defect: up to ~1e-6)
    assert worst_metric <= 1e-14


def test_a_small_seeded_campaign_has_no_failure():
    """benchmarks.pressed_contacts on 6 starts (constant, PD, drops; both engines): every check holds."""
    from benchmarks import pressed_contacts

    outcomes = pressed_contacts.run(6, seed=23)
    assert len(outcomes) == 6
    assert not [(o.index, o.kind, o.engine, o.failures) for o in outcomes if o.failures]


#: the campaign's (seed 23) #87: from the ground, the sticking tip reaches its cone's edge at 3.6 ms (185 N)
STICK_AT_PAINLEVE = (
    [0.0, 0.0, -0.35792436324629007, -0.49963981974194405, 0.36976653771312545, -2.2885228558471744],
    [9.342328961845766, -15.27059013226934, 4.8568415134965015],
)
#: the campaign's #143: a drop; a hip strike leaves the tip slipping at 1.3e-4 m/s into Painlevé's region
SLIP_AT_PAINLEVE = (
    [
        0.0,
        0.12666468480070395,
        -0.08589253227325466,
        -0.4420767100777663,
        1.8019550637317192,
        -0.402837079610745,
    ],
    [17.43453584684707, -4.440008764308034, 6.058932533681876],
)


def test_a_stick_at_its_cone_whose_slide_is_painleves_lifts_off_flagged(re40_robot):
    """#87: stick at |Fx|/Fz = μ under 185 N; the slide friction calls for has a normal compliance < 0.

    No slide is consistent there (the slide back accelerates forward, by an amount growing with the cone's
    breach) and the free tip accelerates up: the lift-off is the one consistent mode, its Fz dropping from
    185 N to 0. Before, it was logged with neither flag (a lift-off under load unexplained); now painleve.
    """
    q0, tau = (np.array(x) for x in STICK_AT_PAINLEVE)
    result = jumpbot_pin.simulate(
        re40_robot, lambda *a: tau, q0, np.zeros(6), 0.004, "ground", control_rate=None
    )
    liftoff = result.first_event("liftoff")
    assert liftoff is not None and 0.0036 < liftoff.time < 0.0037, result.events
    details = liftoff.details
    assert details["Fz"] == pytest.approx(185.04, abs=0.01) and abs(details["Fx"]) == pytest.approx(
        0.8 * details["Fz"], rel=1e-9
    )
    assert details.get("painleve") and not details.get("impact") and not details.get("at_sample")
    # the flag's premise: the slide back from the tip's stick is Painlevé's (and the slide forward is not)
    floor = FloorContacts(re40_robot.air.model, 0.8)
    i = int(np.flatnonzero(result.t == liftoff.time)[0])
    q, v = result.q[i], result.v[i]
    stick = ContactMode(PointContact.STICK)
    assert floor.slide_is_painleve(stick, q, v, details["Fx"])
    assert not floor.slide_is_painleve(stick, q, v, -details["Fx"])


def test_a_slip_left_by_an_impact_in_painleves_region_is_not_kept_under_kilonewtons(re40_robot):
    """#143: a hip strike at 0.1304 s leaves the tip slipping at 1.3e-4 m/s; the slide (normal compliance
    −0.022) and the lift-off were both solutions. Before: the slide, under Fz = 7.9 kN, reversed 1.3 ns later
    and the tip lifted off under 7.9 kN with neither flag; now the lift-off, at the strike (flagged impact).
    """
    q0, tau = (np.array(x) for x in SLIP_AT_PAINLEVE)
    result = jumpbot_pin.simulate(
        re40_robot, lambda *a: tau, q0, np.zeros(6), 0.131, "air", control_rate=None
    )
    events = [e for e in contact_events(result) if 0.13035 < e.time < 0.13036]
    kinds = [e.kind for e in events]
    assert "liftoff" in kinds and "slip" not in kinds, events
    liftoff = next(e for e in events if e.kind == "liftoff")
    assert liftoff.details.get("impact") and liftoff.details["Fz"] < 100.0, liftoff
    assert any(e.kind == "joint_stop" and e.time == liftoff.time for e in events)
    assert max(result.grf[:, 1]) < 1000.0  # (old: 7909 N)
    check_physics(re40_robot, result)


#: the campaign's #210: constant torques from the ground; the tip hops on its ankle stop's strikes
HOPS = (
    [0.0, 0.0, 0.37555573497753736, 0.015395136411564314, 1.179602116414492, -2.230858150858775],
    [12.30782320315366, -0.17737621515432522, 5.970315875565717],
)


def test_an_accumulation_of_hops_converges_to_the_cut_off_in_boundedly_many_events(re40_robot):
    """#210 (283 events, over the campaign's old bound of 200 a run): genuine, not chatter.

    The tip lands, its ankle's stop strikes and throws it off (the plastic impact over every touching
    constraint), the knee and ankle strike in turn, the tip lands again: each cycle's touchdown speed ~0.65
    of the one before, down to the cut-off; one accumulation of ~130 events that ends (the campaign's bound:
    BURST_BOUND a burst, EVENT_BOUND a run).
    """
    from benchmarks.pressed_contacts import BURST_BOUND

    q0, tau = (np.array(x) for x in HOPS)
    result = jumpbot_pin.simulate(
        re40_robot, lambda *a: tau, q0, np.zeros(6), 0.22, "ground", control_rate=None
    )
    burst = [e for e in contact_events(result) if 0.2145 <= e.time <= 0.2193]
    assert 60 < len(burst) < BURST_BOUND
    speeds = [-e.details["tip_velocity"][1] for e in burst if e.kind == "touchdown"]
    assert speeds[-1] == 0.0  # (the last: at rest, below the cut-off, it lands without an impulse)
    falls = [b / a for a, b in zip(speeds[:-1], speeds[1:-1], strict=False)]
    assert len(falls) >= 8 and all(0.4 < f < 0.8 for f in falls), speeds
    loaded = [e for e in burst if e.kind == "liftoff"]
    assert loaded and all(e.details.get("impact") for e in loaded)  # (each thrown off by a strike)
    assert not [e for e in contact_events(result) if 0.2193 < e.time <= 0.22], "the accumulation ended"
    check_physics(re40_robot, result)


# -- review of issue 23, item 11: Painlevé's test is a P-matrix test of every principal minor ----------------
def _painleve_of(robot, monkeypatch, mode, layout, K):
    """FloorContacts.painleve with J M⁻¹ Wᵀ = K (M⁻¹ = W = I) and the rows ``layout``, every slide counted."""
    floor = FloorContacts(robot.air.model, 0.8)
    K = np.asarray(K, dtype=float)
    monkeypatch.setattr(floor, "_system", lambda *a: (K, np.eye(len(K)), None, layout))
    return floor.painleve(mode, np.zeros(6), np.zeros(6), np.eye(len(K)), from_rest=True)


def test_painleve_tests_every_principal_minor_of_two_sliding_points(robot, monkeypatch):
    """Tip and heel slide: S = [[1, 2], [−2, −1]] has leading minors 1 and 3 > 0, yet S[1, 1] = −1 < 0.

    Before: only the leading minors were tested, and this S passed as "not Painlevé" (0). Now the heel's
    1 × 1 minor counts: −1 ⇒ 1.
    """
    from jumpbot_pin.dynamics.foot_contact import FORCE_TOLERANCE

    both = ContactMode(PointContact.SLIDE_FORWARD, PointContact.SLIDE_BACK)
    layout = [("tip", "z"), ("heel", "z")]
    assert _painleve_of(robot, monkeypatch, both, layout, [[1.0, 2.0], [-2.0, -1.0]]) == pytest.approx(1.0)
    assert _painleve_of(robot, monkeypatch, both, layout, [[-1.0, 2.0], [-2.0, 1.0]]) == pytest.approx(1.0)
    assert _painleve_of(robot, monkeypatch, both, layout, [[1.0, 0.5], [-0.5, 2.0]]) == 0.0  # a P-matrix
    # a zero minor counts (a singular S: the slide's normal force is undetermined)
    singular = _painleve_of(robot, monkeypatch, both, layout, [[1.0, 1.0], [1.0, 1.0]])
    assert singular > FORCE_TOLERANCE


def test_painleve_counts_a_minor_at_zero_to_the_matrix_scale(robot, monkeypatch):
    """One sliding row: S = 0 exactly, or 1e-13 left by the Schur complement of K's other row (scale 1).

    Before: −min(minors) = 0 and −1e-13, both "not Painlevé"; now both are, above the consistency tolerance.
    A compliance well above the tolerance (1e-6 of the scale) is not.
    """
    from jumpbot_pin.dynamics.foot_contact import FORCE_TOLERANCE

    tip = ContactMode(PointContact.SLIDE_FORWARD)
    assert _painleve_of(robot, monkeypatch, tip, [("tip", "z")], [[0.0]]) > FORCE_TOLERANCE
    with_heel = ContactMode(PointContact.SLIDE_FORWARD, PointContact.STICK)
    layout = [("tip", "z"), ("heel", "x")]
    for s, painleve in ((1e-13, True), (1e-6, False)):
        measure = _painleve_of(robot, monkeypatch, with_heel, layout, [[1.0 + s, 1.0], [1.0, 1.0]])
        assert (measure > FORCE_TOLERANCE) is painleve and (measure == 0.0) is not painleve, (s, measure)


def test_painleve_measure_of_three_rows_finds_a_non_leading_minor():
    """The rows {0, 2} of a 3 × 3 S have a negative minor while every leading minor is positive."""
    from jumpbot_pin.dynamics.foot_contact import painleve_measure

    S = np.array([[1.0, 0.0, 2.0], [0.0, 1.0, 0.0], [-2.5, 0.0, -1.0]])
    assert min(np.linalg.det(S[:k, :k]) for k in (1, 2, 3)) > 0.0
    assert painleve_measure(S, 1.0) == pytest.approx(1.0)  # (the least minor: S[2, 2] = −1)
    assert painleve_measure(np.eye(3), 1.0) == 0.0
    assert painleve_measure(np.zeros((0, 0)), 1.0) == 0.0


# -- review of issue 23, item 12: a switch's energy gain is reported once, and never dropped -----------------
GAIN = 1e-6  # J: the gain injected at the run's first switch (as a robot at rest on a snapped stop gets)


def _limp_start_with_a_gain(robot, monkeypatch, phase):
    """A limp robot at rest with its tip on the floor, 0.2 s; its start switch gains GAIN it cannot give back.

    (A real gain needs T < ΔE at a snap of ≤ 1e-9 m, which no admissible start gives: it is injected into
    ContactSwitch._conserve at the first switch.)
    """
    from jumpbot_pin.simulation.contact_switch import ContactSwitch

    real, calls = ContactSwitch._conserve, []

    def conserve(self, *args):
        calls.append(None)
        return real(self, *args) - (GAIN if len(calls) == 1 else 0.0)

    monkeypatch.setattr(ContactSwitch, "_conserve", conserve)
    q0 = np.array([0.0, 0.0, 0.0, -0.5, 1.0, -0.5])
    return jumpbot_pin.simulate(
        robot, lambda *a: np.zeros(3), q0, np.zeros(6), 0.2, phase, control_rate=None
    )


def test_a_gain_at_a_zero_impulse_event_is_reported_once_and_its_loss_is_not_negative(robot, monkeypatch):
    """From the air phase the start logs a zero-impulse touchdown. Before: energy_loss = −GAIN and
    energy_gain = GAIN (the gain reported twice); now energy_loss = 0, energy_gain = GAIN."""
    result = _limp_start_with_a_gain(robot, monkeypatch, "air")
    first = result.events[0]
    assert first.kind == "touchdown" and first.time == 0.0 and first.details["impulse"] == [0.0, 0.0]
    assert first.details["energy_loss"] == 0.0
    assert first.details["energy_gain"] == pytest.approx(GAIN, rel=1e-6)
    assert sum(e.details.get("energy_gain", 0.0) for e in result.events) == pytest.approx(GAIN, rel=1e-6)
    assert all(e.details.get("energy_loss", 0.0) >= 0.0 for e in result.events)


def test_a_gain_at_a_switch_without_an_event_is_carried_to_the_next_event(robot, monkeypatch):
    """From the ground phase the start switch logs nothing. Before: its gain was dropped; now the next
    event a switch logs (the ankle striking its stop at 0.1785 s) carries it."""
    result = _limp_start_with_a_gain(robot, monkeypatch, "ground")
    events = contact_events(result)
    assert events and events[0].kind == "joint_stop" and events[0].time > 0.17, events
    assert events[0].details["energy_gain"] == pytest.approx(GAIN, rel=1e-6)
    assert sum(e.details.get("energy_gain", 0.0) for e in result.events) == pytest.approx(GAIN, rel=1e-6)
