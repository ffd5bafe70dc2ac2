"""Falls the run does not stop on: every named point is a contact, and the robot comes to rest on the floor.

With ``stop_on=()`` a fall goes on by Moreau–Jean time steps (src/jumpbot_pin/simulation/time_stepping.py).
Before them the ankle, knee, hip and trunk top passed through the floor (the trunk top ended 0.88 m under it
in the ground start below). Checked here: limp falls (zero torque, a weak joint PD) come to rest with every
named point on or above the floor, the energy never rises after the fall begins (beyond the torque's work),
the resting posture is MuJoCo's (its own soft contacts, the links from the paper's Tab. 1), the default still
ends the run at the fall, and the compiled engine hands the time steps to the same Python code.
"""

from __future__ import annotations

import numpy as np
import pytest
from support.contacts import random_start

from jumpbot_pin import simulate
from jumpbot_pin.dynamics.foot_contact import FloorContacts

T_FINAL = 1.5  # s: every start below is at rest by then (measured: final speed ≤ 1e-14 m/s, rad/s)
REST_SPEED = 1e-3  # m/s, rad/s
FLOOR = -1e-9  # m: the lowest any named point may go
ENERGY_RISE = 1e-12  # relative, between rows (beyond the torque's work over the row)
ON_FLOOR = 2e-3  # m: a point this low at rest lies on the floor (MuJoCo's soft contacts sink ~1e-4 m)
#: rad: the trunk's angle at rest. Lying on two of its points (hip and trunk top) it is set by geometry alone,
#: ±π/2; on a knee and the trunk top by the joints' stops; MuJoCo's soft contacts and its Tab. 1 model (no
#: URDF) move it by ~1e-2 rad at most (measured: 0 to 8e-3)
TRUNK_ANGLE = 0.03
#: seeds of support.contacts.random_start, three resting classes (foot, hip and trunk top; tip, knee and trunk
#: top; hip and trunk top). Of seeds 0–8, 0, 3 and 6 end in another class in MuJoCo: 0 and 6 by a point
#: resting within ~2 mm of the floor in one and on it in the other (the ankle, the tip), 3 balanced on the
#: tip and ankle here, tipping on to the trunk top there
SEEDS = (1, 2, 4)


# -- MuJoCo: the robot of the paper's Tab. 1 (tests/support/mujoco_pivot.py) on a floor, with soft contacts --
def fall_mjcf(robot, mu: float, timestep: float = 2e-4, radius: float = 1e-3) -> str:
    """MJCF of the free robot (slide x, slide z, the toe hinge), Tab. 1's links, our stops and armature, a
    sphere of ``radius`` at each named point, a floor with friction μ (elliptic cones)."""
    from support.mujoco_pivot import LINKS, OUT_OF_PLANE, TABLE_1

    lower, upper = robot.air.limits.lower, robot.air.limits.upper
    armature = np.asarray(robot.air.model.armature)
    heel = [float(c) for c in robot.air.contact_points(np.zeros(6))["heel"]]
    sphere = f'<geom type="sphere" size="{radius!r}"'
    body = ""
    for depth in reversed(range(4)):
        link, row = LINKS[depth], TABLE_1[LINKS[depth]]
        below = 0.0 if depth == 0 else TABLE_1[LINKS[depth - 1]].length
        a, b = row.cog
        inertia = row.inertia
        if depth == 0:
            joint = (
                '<joint name="x" type="slide" axis="1 0 0"/><joint name="z" type="slide" axis="0 0 1"/>'
                '<joint name="toe" type="hinge" axis="0 -1 0"/>'
            )
            spheres = f'{sphere} pos="0 0 0"/>{sphere} pos="{heel[0]!r} 0 {heel[1]!r}"/>'
        else:
            k = depth + 2
            joint = (
                f'<joint name="{("ankle", "knee", "hip")[depth - 1]}" type="hinge" axis="0 -1 0" '
                f'limited="true" range="{float(lower[k])!r} {float(upper[k])!r}" '
                f'armature="{float(armature[k])!r}"/>'
            )
            spheres = f'{sphere} pos="0 0 0"/>'
            if depth == 3:
                spheres += f'{sphere} pos="0 0 {row.length!r}"/>'
        body = (
            f'<body name="{link}" pos="0 0 {below!r}">{joint}'
            f'<inertial pos="{-b!r} 0 {a!r}" mass="{row.mass!r}" '
            f'diaginertia="{OUT_OF_PLANE * inertia!r} {inertia!r} {OUT_OF_PLANE * inertia!r}"/>'
            f"{spheres}{body}</body>"
        )
    return (
        '<mujoco><compiler angle="radian" inertiafromgeom="false" autolimits="false"/>'
        f'<option timestep="{timestep!r}" gravity="0 0 {-robot.gravity!r}" integrator="implicitfast" '
        'cone="elliptic" impratio="10"/>'
        f'<default><geom contype="1" conaffinity="0" condim="3" friction="{mu!r} 0 0" solref="0.002 1"/>'
        '</default><worldbody><geom type="plane" size="10 10 0.1" contype="0" conaffinity="1"/>'
        f"{body}</worldbody></mujoco>"
    )


def mujoco_fall(robot, q0, v0, mu: float, t_final: float, radius: float = 1e-3):
    """MuJoCo's state (q (6,), v (6,)) at t_final from (q0, v0), zero torque (the spheres' centres ``radius``
    above our points, so q2 is shifted by it)."""
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(fall_mjcf(robot, mu, radius=radius))
    data = mujoco.MjData(model)
    data.qpos[:] = np.asarray(q0, dtype=float) + np.array([0.0, radius, 0.0, 0.0, 0.0, 0.0])
    data.qvel[:] = v0
    for _ in range(int(round(t_final / model.opt.timestep))):
        mujoco.mj_step(model, data)
    return data.qpos - np.array([0.0, radius, 0.0, 0.0, 0.0, 0.0]), data.qvel.copy()


def zero_torque(t, phase, q, v):
    return np.zeros(3)


@pytest.fixture(scope="module")
def flat_angle(robot) -> float:
    return FloorContacts(robot.air.model, 0.8).flat_angle


@pytest.fixture(scope="module")
def starts(robot, flat_angle) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
    """(name, phase, q0, v0): the ground start that tips over backwards and seeded air starts."""
    out = [("ground tip-over", "ground", np.array([0.0, 0.0, flat_angle, 0.1, 0.6, -0.4]), np.zeros(6))]
    for seed in SEEDS:
        s = random_start(robot, flat_angle, seed)
        out.append((f"seed {seed}", "air", s.q0, s.v0))
    return out


@pytest.fixture(scope="module")
def limp_falls(robot, starts):
    return [
        (name, simulate(robot, zero_torque, q0, v0, T_FINAL, phase, stop_on=()))
        for name, phase, q0, v0 in starts
    ]


def heights(robot, q) -> dict[str, float]:
    return {name: float(p[1]) for name, p in robot.air.contact_points(q).items()}


def lowest_point(robot, result) -> float:
    return min(min(heights(robot, q).values()) for q in result.q)


def fall_row(result) -> int:
    """The first row at or after the first fall event."""
    return int(np.searchsorted(result.t, result.events_of("fall")[0].time))


def check_energy(result, i0: int) -> float:
    """The largest rise of E between rows from row i0 on, less the torque's work, relative to |E|."""
    e = result.energy[i0:]
    work = np.einsum("ij,ij->i", result.tau[i0:-1], np.diff(result.q[i0:, 3:], axis=0))
    return float(np.max((np.diff(e) - work) / np.abs(e[:-1])))


def test_a_fall_not_stopped_on_comes_to_rest_on_the_floor(robot, limp_falls):
    for name, r in limp_falls:
        assert r.events_of("fall"), name
        assert r.events[-1].details["reason"] == "t_final", name
        assert np.isclose(r.t[-1], T_FINAL), name
        assert np.abs(r.v[-1]).max() < REST_SPEED, (name, r.v[-1])
        assert lowest_point(robot, r) >= FLOOR, (name, lowest_point(robot, r))
        at_rest = heights(robot, r.q[-1])
        down = [p for p, z in at_rest.items() if z < ON_FLOOR and p not in ("foot_tip", "heel")]
        assert down, (name, heights(robot, r.q[-1]))  # the body lies on the floor, not only the foot
        assert check_energy(r, fall_row(r)) <= ENERGY_RISE, name


def test_the_fall_that_went_through_the_floor(robot, limp_falls):
    """Regression: the ground start's trunk top ended 0.88 m under the floor; it now lies on it, flat."""
    name, r = limp_falls[0]
    z = heights(robot, r.q[-1])
    assert z["trunk_top"] == pytest.approx(0.0, abs=1e-9) and z["hip_point"] == pytest.approx(0.0, abs=1e-9)
    assert r.q[-1][2:].sum() == pytest.approx(np.pi / 2, abs=1e-9)  # the trunk flat on the floor
    kinds = [(e.kind, e.details.get("point")) for e in r.events]
    assert ("fall", "hip_point") in kinds and ("fall", "trunk_top") in kinds


def test_a_weak_joint_pd_fall_rests_and_never_gains_more_than_its_work(robot, flat_angle):
    reference = np.array([0.2, 1.0, -0.5])

    def pd(t, phase, q, v):
        return 5.0 * (reference - q[3:]) - 0.3 * v[3:]

    q0 = np.array([0.0, 0.0, flat_angle, 0.1, 0.6, -0.4])
    r = simulate(robot, pd, q0, np.zeros(6), T_FINAL, "ground", stop_on=())
    assert r.events_of("fall")
    assert np.abs(r.v[-1]).max() < REST_SPEED
    assert lowest_point(robot, r) >= FLOOR
    assert check_energy(r, fall_row(r)) <= ENERGY_RISE


def test_the_resting_posture_is_mujocos(robot, starts, limp_falls):
    for (name, _, q0, v0), (_, r) in zip(starts, limp_falls, strict=True):
        q_mj, v_mj = mujoco_fall(robot, q0, v0, 0.8, T_FINAL + 0.5)
        assert np.abs(v_mj).max() < 1e-2, name  # MuJoCo is at rest too
        ours = {p for p, z in heights(robot, r.q[-1]).items() if z < ON_FLOOR}
        theirs = {p for p, z in heights(robot, q_mj).items() if z < ON_FLOOR}
        assert ours == theirs, name
        assert r.q[-1][2:].sum() == pytest.approx(q_mj[2:].sum(), abs=TRUNK_ANGLE), name


def test_the_default_still_ends_at_the_fall(robot, starts):
    name, phase, q0, v0 = starts[0]
    r = simulate(robot, zero_torque, q0, v0, T_FINAL, phase)
    fall = r.events_of("fall")
    assert len(fall) == 1 and r.events[-1].details["reason"] == "fall"
    assert r.t[-1] == pytest.approx(fall[0].time, abs=0.0)
    assert fall[0].details["point"] == "hip_point"


def test_the_compiled_engine_hands_the_time_steps_to_python(robot, starts, limp_falls):
    pytest.importorskip("jumpbot_pin.compiled._core")
    name, phase, q0, v0 = starts[0]
    r = simulate(robot, zero_torque, q0, v0, T_FINAL, phase, stop_on=(), engine="compiled")
    python = limp_falls[0][1]
    assert [e.kind for e in r.events] == [e.kind for e in python.events]
    assert np.abs(r.q[-1] - python.q[-1]).max() < 1e-6
    assert lowest_point(robot, r) >= FLOOR
    assert check_energy(r, fall_row(r)) <= ENERGY_RISE


def test_stopping_on_a_contact_after_the_fall(robot, starts):
    """The time steps' events stop the run like any other: the heel leaving the floor as the trunk lands."""
    name, phase, q0, v0 = starts[3]  # (seed 4)
    r = simulate(robot, zero_torque, q0, v0, T_FINAL, phase, stop_on=("heel_lift",))
    assert r.events[-1].details["reason"] == "heel_lift"
    assert r.t[-1] == r.events[-2].time and r.t[-1] > r.events_of("fall")[0].time  # (after the hip's fall)
