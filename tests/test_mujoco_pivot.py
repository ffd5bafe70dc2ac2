"""Held-out cross-check of the passive foot-tip pivot (the 4-DOF ground model) against MuJoCo.

The MuJoCo model (tests/support/mujoco_pivot.py) is written from Tab. 1 of the paper, not from our URDF.
(a) H, C, g, link poses and the pivot reaction agree at random states; (b) a passive fall over the tip with
zero torque and (c) a run under constant torques: our ``simulate(..., phase="ground")`` against MuJoCo's
RK4 until the first event of ours (while the tip is still a hinge): q3..q6, q̇, the tip force, the energy.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq

pytest.importorskip("mujoco")

from support.contacts import symmetric  # noqa: E402
from support.mujoco_pivot import LINKS, TABLE_1, PivotRobot  # noqa: E402

from jumpbot_pin import simulate  # noqa: E402

STOP_ON = frozenset({"heel_strike", "fall", "liftoff", "slip", "joint_stop"})
MU = 50.0  # the tip sticks until the normal force all but vanishes
Q_TOL = 1e-9  # rad (measured ≈ 2e-12 and 3e-12)
V_TOL = 1e-7  # rad/s (measured ≈ 1e-11 and 1e-10)
F_TOL = 1e-6  # N, of forces up to ≈ 30 N (measured ≈ 2e-11 and 5e-10)
E_TOL = 1e-9  # J (measured ≈ 3e-13 and 3e-11)


@pytest.fixture(scope="module")
def mj(robot) -> PivotRobot:
    return PivotRobot(robot.gravity)


@pytest.fixture(scope="module")
def states() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(20260413)
    return [
        (rng.uniform(-np.pi, np.pi, 4), rng.uniform(-10.0, 10.0, 4), rng.uniform(-20.0, 20.0, 3))
        for _ in range(20)
    ]


def relative(ours: np.ndarray, theirs: np.ndarray) -> float:
    return float(np.abs(ours - theirs).max() / max(np.abs(theirs).max(), 1e-300))


# -- (a) the model itself ------------------------------------------------------------------------------------
def test_mujoco_model_has_the_mass_of_table_1(robot, mj):
    assert mj.mass == pytest.approx(sum(row.mass for row in TABLE_1.values()), rel=1e-15)
    assert robot.mass == pytest.approx(mj.mass, rel=1e-12)


def test_mass_matrix_coriolis_and_gravity_agree_at_random_states(robot, mj, states):
    model = robot.ground.model
    data = model.createData()
    worst = {"H": 0.0, "C": 0.0, "g": 0.0}
    for q, v, _ in states:
        H = symmetric(pin.crba(model, data, q))
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        C = pin.nonLinearEffects(model, data, q, v) - g
        g_mj = mj.gravity_vector(q)
        worst["H"] = max(worst["H"], relative(H, mj.mass_matrix(q)))
        worst["g"] = max(worst["g"], relative(g, g_mj))
        worst["C"] = max(worst["C"], relative(C, mj.bias(q, v) - g_mj))
    assert max(worst.values()) < 1e-9, worst


def test_link_poses_agree_at_random_states(robot, mj, states):
    for q, _, _ in states:
        ours = robot.ground.link_poses(q)
        theirs = mj.poses(q)
        for link in LINKS:
            joint, cog, distal = theirs[link]
            np.testing.assert_allclose(ours[link].joint, joint, rtol=0, atol=1e-14)
            np.testing.assert_allclose(ours[link].cog, cog, rtol=0, atol=1e-14)
            np.testing.assert_allclose(ours[link].distal, distal, rtol=0, atol=1e-14)


def test_pivot_reaction_and_acceleration_agree_at_random_states(robot, mj, states):
    model = robot.ground.model
    data = model.createData()
    for q, v, tau in states:
        acc_mj, force_mj = mj.forward(q, v, tau)
        acc = pin.aba(model, data, q, v, np.r_[0.0, tau])
        assert relative(acc, acc_mj) < 1e-9
        assert relative(robot.ground_reaction(q, v, tau), force_mj) < 1e-9
        # MuJoCo's own constraint force against Newton on its own motion
        assert relative(mj.newton_force(q, v, acc_mj), force_mj) < 1e-9


# -- (b), (c) runs -------------------------------------------------------------------------------------------
def stance(mj: PivotRobot, q3: float, q5: float, q6: float, cog_x: float) -> np.ndarray:
    """Ground q (4,) with the ankle chosen so that the COG is ``cog_x`` ahead of the tip (MuJoCo's COG)."""
    q4 = brentq(lambda q4: mj.com([q3, q4, q5, q6])[0] - cog_x, -1.75, 0.35, xtol=1e-14)
    return np.array([q3, q4, q5, q6])


def compare(robot, mj, q_ground, tau) -> tuple[dict[str, float], str, float]:
    """Our run against MuJoCo's up to our first event: (max differences, that event's kind, its time)."""
    tau = np.asarray(tau, dtype=float)
    result = simulate(
        robot,
        lambda t, phase, q, v: tau,
        np.r_[0.0, 0.0, q_ground],
        np.zeros(6),
        1.0,
        phase="ground",
        control_rate=None,
        friction_coefficient=MU,
        stop_on=STOP_ON,
    )
    first = result.events[0]
    hinge = result.t < first.time
    assert set(result.phase[hinge]) == {"ground"}
    run = mj.run(q_ground, np.zeros(4), result.t[hinge], tau=tau)
    diffs = {
        "q": float(np.abs(result.q[hinge, 2:] - run.q).max()),
        "v": float(np.abs(result.v[hinge, 2:] - run.v).max()),
        "force": float(np.abs(result.grf[hinge] - run.force).max()),
        "newton": float(np.abs(run.newton_force - run.force).max()),
        "energy": float(np.abs(result.energy[hinge] - run.energy).max()),
        "mujoco_energy_drift": float(np.abs(run.energy - run.energy[0]).max()),
        "motion": float(np.abs(run.q - q_ground).max()),
    }
    return diffs, str(first.kind), float(first.time)


def check(diffs: dict[str, float], constant_energy: bool) -> None:
    assert diffs["q"] < Q_TOL, diffs
    assert diffs["v"] < V_TOL, diffs
    assert diffs["force"] < F_TOL, diffs
    assert diffs["newton"] < F_TOL, diffs
    assert diffs["energy"] < E_TOL, diffs
    if constant_energy:
        assert diffs["mujoco_energy_drift"] < E_TOL, diffs


def test_passive_fall_over_the_tip_matches_mujoco(robot, mj):
    q0 = stance(mj, q3=0.0, q5=0.3, q6=-0.3, cog_x=0.005)  # COG 5 mm ahead of the tip, zero torque
    diffs, kind, t_event = compare(robot, mj, q0, np.zeros(3))
    assert kind == "heel_strike"  # the limp ankle lets the foot fold back onto its heel
    assert t_event > 0.15  # measured 0.203 s
    assert diffs["motion"] > 0.5  # a real fall, not a few samples at rest (measured ≈ 1.5 rad)
    check(diffs, constant_energy=True)


def test_constant_torque_run_matches_mujoco(robot, mj):
    q0 = stance(mj, q3=0.4, q5=1.0, q6=-0.8, cog_x=0.0)
    tau = mj.gravity_vector(q0)[1:] + np.array([-0.5, 1.0, -1.0])  # holding torques, then off by ±0.5-1 N m
    diffs, kind, t_event = compare(robot, mj, q0, tau)
    assert kind in STOP_ON
    assert t_event > 0.15  # measured 0.231 s (slip, as Fz → 0)
    assert diffs["motion"] > 0.5  # measured ≈ 1.17 rad
    check(diffs, constant_energy=False)
