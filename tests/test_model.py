"""The two Pinocchio models (air, 6 DOF; ground, 4 DOF) against finite differences and each other."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.finite_differences import christoffel_coriolis, fd_jacobian

import jumpbot_pin
from jumpbot_pin import CONTACT_POINTS, JUMPBOT_LINKS, InvalidArgumentError
from jumpbot_pin.checks import MAX_COORDINATE

GRAVITY = 9.81


def _models(robot):
    return {"air": robot.air, "ground": robot.ground}


@pytest.fixture(params=["air", "ground"])
def model(request, robot):
    return _models(robot)[request.param]


def _states(model, rng, count=4):
    for _ in range(count):
        q = rng.uniform(-1.2, 1.2, model.nq)
        v = rng.normal(size=model.nv) * 2.0
        yield q, v


# -- Jacobians -----------------------------------------------------------------------------------------------
def test_com_jacobian_matches_finite_differences(model, rng):
    for q, _ in _states(model, rng):
        np.testing.assert_allclose(model.com_jacobian(q), fd_jacobian(model.com, q), atol=1e-9)


@pytest.mark.parametrize("frame", CONTACT_POINTS + JUMPBOT_LINKS)
def test_frame_jacobian_matches_finite_differences(model, rng, frame):
    for q, _ in _states(model, rng, count=3):
        fd = fd_jacobian(lambda x, f=frame: model.frame_position(f, x), q)
        np.testing.assert_allclose(model.frame_jacobian(frame, q), fd, atol=1e-9)


def test_link_cog_and_angle_derivatives(model, rng):
    # The COG of each link moves with the Jacobian of a frame at its COG: check the pose's COG against
    # finite differences of the link frame, and the angle rate against the frame's angular Jacobian row.
    for q, v in _states(model, rng, count=3):
        eps = 1e-6
        plus, minus = model.link_poses(q + eps * v), model.link_poses(q - eps * v)
        for link in JUMPBOT_LINKS:
            rate = (plus[link].angle - minus[link].angle) / (2 * eps)
            # absolute angle = sum of the rotational coordinates up to this link
            n_rot = JUMPBOT_LINKS.index(link) + 1
            rotational = v[model.nv - 4 : model.nv - 4 + n_rot]
            assert rate == pytest.approx(rotational.sum(), abs=1e-7)
            angle = model.link_poses(q)[link].angle
            assert angle == pytest.approx(
                np.angle(np.exp(1j * q[model.nq - 4 : model.nq - 4 + n_rot].sum())), abs=1e-12
            )


def test_frame_drift_matches_finite_differences(model, rng):
    # J̇ q̇ = d/dε J(q + ε q̇) q̇ at ε = 0.
    for q, v in _states(model, rng, count=3):
        for frame in ("trunk_top", "heel"):
            fd = fd_jacobian(
                lambda e, f=frame, q=q, v=v: model.frame_jacobian(f, q + e[0] * v) @ v, np.zeros(1)
            )[:, 0]
            np.testing.assert_allclose(model.frame_drift(frame, q, v), fd, atol=1e-7)


def test_frame_and_com_velocities_are_jacobian_times_v(model, rng):
    for q, v in _states(model, rng, count=3):
        np.testing.assert_allclose(model.com_velocity(q, v), model.com_jacobian(q) @ v, atol=1e-13)
        for frame in CONTACT_POINTS:
            np.testing.assert_allclose(
                model.frame_velocity(frame, q, v), model.frame_jacobian(frame, q) @ v, atol=1e-13
            )


def test_com_acceleration_matches_finite_differences(model, rng):
    for q, v in _states(model, rng, count=3):
        a = rng.normal(size=model.nv)
        fd = fd_jacobian(
            lambda e, q=q, v=v, a=a: model.com_jacobian(q + e[0] * v + 0.5 * e[0] ** 2 * a) @ (v + e[0] * a),
            np.zeros(1),
        )[:, 0]
        np.testing.assert_allclose(model.com_acceleration(q, v, a), fd, atol=1e-7)


def test_com_is_mass_weighted_mean_of_link_cogs(robot, model, rng):
    masses = {link: robot.description.inertials[link].mass for link in JUMPBOT_LINKS}
    for q, _ in _states(model, rng):
        poses = model.link_poses(q)
        mean = sum(masses[k] * poses[k].cog for k in JUMPBOT_LINKS) / sum(masses.values())
        np.testing.assert_allclose(model.com(q), mean, atol=1e-14)


def test_link_poses_chain_together(model, rng):
    for q, _ in _states(model, rng):
        poses = model.link_poses(q)
        for lower, upper in zip(JUMPBOT_LINKS[:-1], JUMPBOT_LINKS[1:], strict=True):
            np.testing.assert_allclose(poses[lower].distal, poses[upper].joint, atol=1e-14)
        np.testing.assert_allclose(poses["foot"].joint, model.foot_tip(q), atol=1e-15)
        np.testing.assert_allclose(poses["trunk"].distal, model.frame_position("trunk_top", q), atol=1e-14)


def test_air_foot_tip_is_q1_q2(robot, rng):
    for _ in range(5):
        q = rng.uniform(-2, 2, 6)
        np.testing.assert_allclose(robot.air.foot_tip(q), q[:2], atol=1e-15)


# -- Eq. (1) terms -------------------------------------------------------------------------------------------
def test_mass_matrix_symmetric_positive_definite(model, rng):
    for q, _ in _states(model, rng):
        H = model.mass_matrix(q)
        assert H.shape == (model.nv, model.nv)
        np.testing.assert_array_equal(H, H.T)
        assert np.linalg.eigvalsh(H)[0] > 0.0


def test_coriolis_matches_christoffel_symbols(model, rng):
    for q, v in _states(model, rng):
        expected = christoffel_coriolis(model.mass_matrix, q, v)
        np.testing.assert_allclose(model.coriolis(q, v), expected, rtol=1e-6, atol=1e-8)


def test_coriolis_is_quadratic_in_v(model, rng):
    for q, v in _states(model, rng, count=2):
        np.testing.assert_allclose(
            model.coriolis(q, 3.0 * v), 9.0 * model.coriolis(q, v), rtol=1e-12, atol=1e-13
        )
        np.testing.assert_allclose(model.coriolis(q, np.zeros(model.nv)), 0.0, atol=1e-15)


def test_gravity_is_gradient_of_potential_energy(model, rng):
    for q, _ in _states(model, rng):
        fd = fd_jacobian(lambda x: np.array([model.potential_energy(x)]), q)[0]
        np.testing.assert_allclose(model.gravity(q), fd, rtol=1e-7, atol=1e-8)


def test_potential_energy_is_m_g_z_cog(robot, model, rng):
    for q, _ in _states(model, rng):
        assert model.potential_energy(q) == pytest.approx(robot.mass * GRAVITY * model.com(q)[1], rel=1e-12)


def test_kinetic_energy_is_half_v_h_v(model, rng):
    for q, v in _states(model, rng):
        assert model.kinetic_energy(q, v) == pytest.approx(0.5 * v @ model.mass_matrix(q) @ v, rel=1e-12)


def test_forward_dynamics_matches_mass_matrix_solve(model, rng):
    for q, v in _states(model, rng):
        tau = rng.uniform(-20, 20, 3)
        B = model.selection
        expected = np.linalg.solve(model.mass_matrix(q), B @ tau - model.coriolis(q, v) - model.gravity(q))
        np.testing.assert_allclose(model.forward_dynamics(q, v, tau), expected, rtol=1e-9, atol=1e-9)


def test_inverse_dynamics_inverts_forward_dynamics(model, rng):
    for q, v in _states(model, rng):
        tau = rng.uniform(-20, 20, 3)
        a = model.forward_dynamics(q, v, tau)
        np.testing.assert_allclose(model.inverse_dynamics(q, v, a), model.selection @ tau, atol=1e-9)


def test_selection_maps_motor_torques_to_ankle_knee_hip(model):
    B = model.selection
    assert B.shape == (model.nv, 3)
    names = [model.joint_names[i] for i in np.argmax(B, axis=0)]
    assert names == ["ankle", "knee", "hip"]
    assert B.sum() == 3.0
    np.testing.assert_array_equal(model.full_torque([1.0, 2.0, 3.0]), B @ [1.0, 2.0, 3.0])


def test_ground_model_is_lower_right_block_of_air_model(robot, rng):
    air, ground = robot.air, robot.ground
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, 6)
        v = rng.normal(size=6)
        v[:2] = 0.0  # the tip at rest: the ground model's state
        qg, vg = q[2:], v[2:]
        np.testing.assert_allclose(ground.mass_matrix(qg), air.mass_matrix(q)[2:, 2:], rtol=1e-13, atol=1e-16)
        np.testing.assert_allclose(ground.coriolis(qg, vg), air.coriolis(q, v)[2:], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(ground.gravity(qg), air.gravity(q)[2:], rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(ground.com(qg) + q[:2], air.com(q), atol=1e-14)
        np.testing.assert_allclose(ground.com_jacobian(qg), air.com_jacobian(q)[:, 2:], atol=1e-14)


def test_air_translation_block_is_total_mass(robot, rng):
    q = rng.uniform(-1, 1, 6)
    H = robot.air.mass_matrix(q)
    np.testing.assert_allclose(H[:2, :2], robot.mass * np.eye(2), atol=1e-14)
    # Linear momentum of the translational block: H[:2, :] v = M ṗ_COG
    v = rng.normal(size=6)
    np.testing.assert_allclose(H[:2] @ v, robot.mass * robot.air.com_velocity(q, v), atol=1e-12)


def test_ground_pivot_offsets_positions_only(robot, rng):
    moved = robot.ground_at((0.3, -0.2))
    q = rng.uniform(-1, 1, 4)
    v = rng.normal(size=4)
    np.testing.assert_allclose(moved.com(q), robot.ground.com(q) + [0.3, -0.2], atol=1e-15)
    np.testing.assert_allclose(moved.foot_tip(q), [0.3, -0.2])
    np.testing.assert_allclose(
        moved.link_poses(q)["trunk"].distal, robot.ground.link_poses(q)["trunk"].distal + [0.3, -0.2]
    )
    np.testing.assert_array_equal(moved.mass_matrix(q), robot.ground.mass_matrix(q))
    np.testing.assert_array_equal(moved.coriolis(q, v), robot.ground.coriolis(q, v))
    assert moved.potential_energy(q) == pytest.approx(robot.mass * GRAVITY * moved.com(q)[1], rel=1e-12)


def test_centroidal_map_gives_momentum(model, rng):
    for q, v in _states(model, rng, count=3):
        A = model.centroidal_map(q)
        h = A @ v
        np.testing.assert_allclose(h[:2], model.total_mass * model.com_velocity(q, v), atol=1e-12)
        assert h[2] == pytest.approx(model.centroidal_angular_momentum(q, v), abs=1e-12)


def test_centroidal_angular_momentum_from_link_sum(robot, model, rng):
    # L_COG = Σ m_i (r_i − c) × ṙ_i + I_i ω_i, counter-clockwise in the side view (x right, z up).
    inertials = robot.description.inertials
    for q, v in _states(model, rng, count=3):
        eps = 1e-6
        poses, plus, minus = model.link_poses(q), model.link_poses(q + eps * v), model.link_poses(q - eps * v)
        c = model.com(q)
        total = 0.0
        for link in JUMPBOT_LINKS:
            vel = (plus[link].cog - minus[link].cog) / (2 * eps)
            omega = (plus[link].angle - minus[link].angle) / (2 * eps)
            r = poses[link].cog - c
            m = inertials[link].mass
            total += m * (r[0] * vel[1] - r[1] * vel[0]) + inertials[link].inertia[1, 1] * omega
        assert model.centroidal_angular_momentum(q, v) == pytest.approx(total, rel=1e-7, abs=1e-9)


# -- free fall -----------------------------------------------------------------------------------------------
def test_free_fall_conserves_energy_and_momentum(robot):
    air = robot.air
    q = np.array([0.0, 0.5, 0.3, -0.8, 1.2, -0.9])
    v = np.array([0.4, 1.5, 2.0, -3.0, 4.0, -2.5])
    tau = np.zeros(3)

    def f(state):
        return np.concatenate([state[6:], air.forward_dynamics(state[:6], state[6:], tau)])

    dt, steps = 1e-4, 2000
    state = np.concatenate([q, v])
    e0 = air.energy(q, v)
    l0 = air.centroidal_angular_momentum(q, v)
    c0, cv0 = air.com(q), air.com_velocity(q, v)
    worst_e = worst_l = worst_c = 0.0
    for i in range(1, steps + 1):
        k1 = f(state)
        k2 = f(state + 0.5 * dt * k1)
        k3 = f(state + 0.5 * dt * k2)
        k4 = f(state + dt * k3)
        state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if i % 100 == 0:
            t = i * dt
            qi, vi = state[:6], state[6:]
            worst_e = max(worst_e, abs(air.energy(qi, vi) - e0))
            worst_l = max(worst_l, abs(air.centroidal_angular_momentum(qi, vi) - l0))
            parabola = c0 + cv0 * t + 0.5 * np.array([0.0, -GRAVITY]) * t**2
            worst_c = max(worst_c, float(np.max(np.abs(air.com(qi) - parabola))))
    # the joints move a lot: the check is not vacuous
    assert np.max(np.abs(state[2:6] - q[2:])) > 0.3
    assert worst_e < 1e-7 * max(1.0, abs(e0))
    assert worst_l < 1e-8
    assert worst_c < 1e-9


# -- arrays in, arrays out -----------------------------------------------------------------------------------
def _buffers(model):
    data = model.data
    out = [data.M, data.g, data.nle, data.ddq, data.tau, data.Jcom, data.J, data.C, data.Ag]
    out += [data.com[i] for i in range(len(data.com))]
    out += [data.oMf[i].translation for i in range(len(data.oMf))]
    out += [data.oMi[i].translation for i in range(len(data.oMi))]
    nog = model._data_no_gravity
    out += [nog.nle, nog.M, nog.tau]
    out += [model.model.lowerPositionLimit, model.model.effortLimit]
    return out


def _calls(model, q, v, tau):
    return {
        "mass_matrix": lambda: model.mass_matrix(q),
        "coriolis": lambda: model.coriolis(q, v),
        "gravity": lambda: model.gravity(q),
        "com": lambda: model.com(q),
        "com_jacobian": lambda: model.com_jacobian(q),
        "com_velocity": lambda: model.com_velocity(q, v),
        "forward_dynamics": lambda: model.forward_dynamics(q, v, tau),
        "inverse_dynamics": lambda: model.inverse_dynamics(q, v, v),
        "foot_tip": lambda: model.foot_tip(q),
        "frame_position": lambda: model.frame_position("trunk_top", q),
        "frame_jacobian": lambda: model.frame_jacobian("trunk_top", q),
        "frame_velocity": lambda: model.frame_velocity("trunk_top", q, v),
        "frame_drift": lambda: model.frame_drift("trunk_top", q, v),
        "centroidal_map": lambda: model.centroidal_map(q),
        "link_cog": lambda: model.link_poses(q)["shank"].cog,
        "link_joint": lambda: model.link_poses(q)["shank"].joint,
    }


def test_outputs_never_share_memory(model, rng):
    q = rng.uniform(-1, 1, model.nq)
    v = rng.normal(size=model.nv)
    tau = rng.normal(size=3)
    for name, call in _calls(model, q, v, tau).items():
        first = call()
        second = call()
        assert isinstance(first, np.ndarray), name
        assert not np.shares_memory(first, second), name
        for buffer in _buffers(model):
            assert not np.shares_memory(first, np.asarray(buffer)), name
        assert not np.shares_memory(first, q) and not np.shares_memory(first, v), name
        # Writing into the result does not change the next one.
        keep = second.copy()
        first[...] = 1e9
        np.testing.assert_array_equal(call(), keep, err_msg=name)


def test_results_are_deterministic_and_inputs_untouched(model, rng):
    q = rng.uniform(-1, 1, model.nq)
    v = rng.normal(size=model.nv)
    q_copy, v_copy = q.copy(), v.copy()
    first = {k: c() for k, c in _calls(model, q, v, np.ones(3)).items()}
    # interleave other states so any stale cache would show
    model.mass_matrix(q + 0.5)
    model.forward_dynamics(q - 0.3, v, np.zeros(3))
    second = {k: c() for k, c in _calls(model, q, v, np.ones(3)).items()}
    for k in first:
        np.testing.assert_array_equal(first[k], second[k], err_msg=k)
    np.testing.assert_array_equal(q, q_copy)
    np.testing.assert_array_equal(v, v_copy)


def test_accepts_lists_and_integer_arrays(model):
    q = [0] * model.nq
    np.testing.assert_array_equal(model.mass_matrix(q), model.mass_matrix(np.zeros(model.nq)))
    np.testing.assert_array_equal(
        model.gravity(np.zeros(model.nq, dtype=int)), model.gravity(np.zeros(model.nq))
    )


BAD_VECTORS = {
    "short": lambda n: np.zeros(n - 1),
    "long": lambda n: np.zeros(n + 1),
    "matrix": lambda n: np.zeros((n, 1)),
    "scalar": lambda n: 0.0,
    "nan": lambda n: np.r_[np.zeros(n - 1), np.nan],
    "inf": lambda n: np.r_[-np.inf, np.zeros(n - 1)],
    "bools": lambda n: np.zeros(n, dtype=bool),
    "mixed_string": lambda n: [0.0] * (n - 1) + ["x"],
    "strings": lambda n: ["a"] * n,
    "none": lambda n: None,
    "complex": lambda n: np.ones(n) * 1j,
}


@pytest.mark.parametrize("bad", list(BAD_VECTORS))
def test_bad_arguments_raise_naming_the_argument(model, bad):
    make = BAD_VECTORS[bad]
    q, v, tau = np.zeros(model.nq), np.zeros(model.nv), np.zeros(3)
    cases = [
        ("q", lambda: model.mass_matrix(make(model.nq))),
        ("q", lambda: model.gravity(make(model.nq))),
        ("q", lambda: model.com(make(model.nq))),
        ("q", lambda: model.com_jacobian(make(model.nq))),
        ("q", lambda: model.foot_tip(make(model.nq))),
        ("q", lambda: model.link_poses(make(model.nq))),
        ("q", lambda: model.coriolis(make(model.nq), v)),
        ("v", lambda: model.coriolis(q, make(model.nv))),
        ("q", lambda: model.forward_dynamics(make(model.nq), v, tau)),
        ("v", lambda: model.forward_dynamics(q, make(model.nv), tau)),
        ("tau", lambda: model.forward_dynamics(q, v, make(3))),
    ]
    for argument, call in cases:
        with pytest.raises(InvalidArgumentError) as info:
            call()
        assert info.value.argument == argument
        assert f"'{argument}'" in str(info.value)


def test_strided_and_big_endian_input_give_the_same_results(model, rng):
    wide = rng.uniform(-1, 1, (2 * model.nq,))
    q, v = wide[::2], wide[1::2]  # non-contiguous views
    qc, vc = q.copy(), v.copy()
    swapped = qc.astype(">f8")
    tau = np.array([1.0, -2.0, 3.0])
    np.testing.assert_array_equal(model.mass_matrix(q), model.mass_matrix(qc))
    np.testing.assert_array_equal(model.mass_matrix(swapped), model.mass_matrix(qc))
    np.testing.assert_array_equal(model.coriolis(q, v), model.coriolis(qc, vc))
    np.testing.assert_array_equal(model.coriolis(swapped, vc.astype(">f8")), model.coriolis(qc, vc))
    np.testing.assert_array_equal(
        model.forward_dynamics(q, v, tau[::-1][::-1]), model.forward_dynamics(qc, vc, tau)
    )
    np.testing.assert_array_equal(model.com_jacobian(swapped), model.com_jacobian(qc))


def test_coordinates_up_to_the_bound_are_accepted_beyond_it_refused(model):
    # Every entry at the bound: the norm is above it (the fast test fails), the exact test accepts.
    q = np.full(model.nq, MAX_COORDINATE)
    assert model.mass_matrix(q).shape == (model.nv, model.nv)
    assert model.com(q).shape == (2,)
    q[0] = 1.7e308  # finite, but far beyond any answer's accuracy (the COG Jacobian had a NaN row here)
    with pytest.raises(InvalidArgumentError, match=r"\|q\[0\]\| = 1\.7e\+308 is above 10000") as info:
        model.mass_matrix(q)
    assert info.value.argument == "q"


def test_unknown_frame_raises(model):
    with pytest.raises(InvalidArgumentError) as info:
        model.frame_position("elbow", np.zeros(model.nq))
    assert "elbow" in str(info.value)


def test_overflowing_inputs_raise_instead_of_returning_nan(robot):
    from jumpbot_pin import InvalidArgumentError

    q = np.array([0.0, 0.0, 0.4, -1.2, 2.0, -1.6])
    with pytest.raises(InvalidArgumentError, match="overflow"):
        robot.air.forward_dynamics(q, np.zeros(6), [1e308, 0.0, 0.0])
    with pytest.raises(InvalidArgumentError, match="overflow"):
        robot.air.inverse_dynamics(q, np.full(6, 1e200), np.zeros(6))


# -- inputs too large for a finite result -----------------------------------------------------------------
HUGE_CALLS = {
    "coriolis": (lambda m, q, big: m.coriolis(q, big), "v"),
    "kinetic_energy": (lambda m, q, big: m.kinetic_energy(q, big), "v"),
    "energy": (lambda m, q, big: m.energy(q, big), "v"),
    "inverse_dynamics": (lambda m, q, big: m.inverse_dynamics(q, big, np.zeros(m.nv)), "v"),
    "forward_dynamics": (lambda m, q, big: m.forward_dynamics(q, big, np.zeros(3)), "v"),
    "frame_drift": (lambda m, q, big: m.frame_drift("trunk_top", q, big), "v"),
    "com_acceleration": (lambda m, q, big: m.com_acceleration(q, big, np.zeros(m.nv)), "v"),
}


@pytest.mark.parametrize("call", list(HUGE_CALLS))
def test_results_that_would_overflow_are_refused_naming_the_argument(model, call, recwarn):
    fun, argument = HUGE_CALLS[call]
    q = np.full(model.nq, 0.3)
    big = np.full(model.nv, 1e300)
    with pytest.raises(InvalidArgumentError) as info:
        fun(model, q, big)
    assert info.value.argument == argument and "too large" in str(info.value)
    fun(model, q, np.full(model.nv, 1e3))  # the same call with ordinary numbers is fine
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


@pytest.mark.parametrize("value", [10**400, -(10**400)])
def test_python_ints_too_large_for_a_float_are_refused(model, value):
    q = [0] * model.nq
    q[-1] = value
    with pytest.raises(InvalidArgumentError) as info:
        model.mass_matrix(q)
    assert info.value.argument == "q" and "too large" in str(info.value)


def test_a_prismatic_joint_below_a_revolute_one_can_overflow_h_and_is_refused():
    model = pin.Model()
    hinge = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "hinge")
    slider = model.addJoint(hinge, pin.JointModelPX(), pin.SE3.Identity(), "slider")
    for joint in (hinge, slider):
        model.appendBodyToJoint(joint, pin.Inertia(1.0, np.zeros(3), np.eye(3) * 0.01), pin.SE3.Identity())
    arm = jumpbot_pin.PlanarModel(model, ["hinge", "slider"])
    assert np.all(np.isfinite(arm.mass_matrix([0.3, 1e3])))
    for call in (lambda: arm.mass_matrix([0.3, 1e300]), lambda: arm.gravity([0.3, 1e308])):
        with pytest.raises(InvalidArgumentError) as info:
            call()
        assert info.value.argument == "q"
