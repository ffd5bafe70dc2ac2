"""Partitioned dynamics, Eqs. (4)-(8): the model of the actuated coordinates against the full model."""

from __future__ import annotations

import numpy as np
import pytest

from jumpbot_pin import InvalidArgumentError, partition, partition_terms, passive_acceleration

#: Number of leading unactuated coordinates: ground model q3; air model q1, q2, q3 (paper, Sec. 3.2).
PASSIVE = {"ground": 1, "air": 3}


@pytest.fixture(params=["air", "ground"])
def case(request, robot):
    return getattr(robot, request.param), PASSIVE[request.param]


def test_passive_coordinates_are_the_first(case):
    model, p = case
    np.testing.assert_array_equal(model.passive_indices, np.arange(p))
    np.testing.assert_array_equal(model.actuated_indices, np.arange(p, model.nv))


def test_eq8_and_eq6_reproduce_the_full_model(case, rng):
    # τ1 = 0; q̈2 from Eq. (8), q̈1 from Eq. (6), against the articulated body algorithm of the full model.
    model, p = case
    for _ in range(10):
        q = rng.uniform(-1.2, 1.2, model.nq)
        v = rng.normal(size=model.nv) * 2.0
        tau2 = rng.uniform(-20.0, 20.0, 3)
        H, C, g = model.mass_matrix(q), model.coriolis(q, v), model.gravity(q)
        H_new, C_new, g_new = partition(H, C, g, p)
        a2 = np.linalg.solve(H_new, tau2 - C_new - g_new)
        a1 = passive_acceleration(H, C, g, p, a2)
        full = model.forward_dynamics(q, v, tau2)
        np.testing.assert_allclose(np.r_[a1, a2], full, rtol=1e-9, atol=1e-9)
        # Eq. (6) written out: q̈1 = −H11⁻¹ (H12 q̈2 + C1 + g1)
        expected_a1 = -np.linalg.solve(H[:p, :p], H[:p, p:] @ a2 + C[:p] + g[:p])
        np.testing.assert_allclose(a1, expected_a1, rtol=1e-10, atol=1e-10)


def test_eq8_terms_written_out(case, rng):
    model, p = case
    q = rng.uniform(-1, 1, model.nq)
    v = rng.normal(size=model.nv)
    H, C, g = model.mass_matrix(q), model.coriolis(q, v), model.gravity(q)
    H11inv = np.linalg.inv(H[:p, :p])
    H21 = H[p:, :p]
    H_new, C_new, g_new = partition(H, C, g, p)
    np.testing.assert_allclose(H_new, -H21 @ H11inv @ H[:p, p:] + H[p:, p:], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(C_new, -H21 @ H11inv @ C[:p] + C[p:], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(g_new, -H21 @ H11inv @ g[:p] + g[p:], rtol=1e-10, atol=1e-12)
    terms = partition_terms(H, C, g, p)
    np.testing.assert_allclose(terms.coupling, H11inv @ H[:p, p:], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(terms.passive_bias, H11inv @ (C[:p] + g[:p]), rtol=1e-10, atol=1e-12)


def test_h_new_is_symmetric_positive_definite(case, rng):
    model, p = case
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, model.nq)
        H_new = partition(model.mass_matrix(q), np.zeros(model.nv), np.zeros(model.nv), p)[0]
        np.testing.assert_allclose(H_new, H_new.T, rtol=1e-12, atol=1e-16)
        assert np.linalg.eigvalsh(H_new)[0] > 0.0
        # Schur complement: H_new⁻¹ is the actuated block of H⁻¹.
        np.testing.assert_allclose(
            np.linalg.inv(H_new), np.linalg.inv(model.mass_matrix(q))[p:, p:], rtol=1e-8, atol=1e-10
        )


def test_controller_eq9_tracks_the_requested_acceleration(case, rng):
    # Eq. (9): τ2c = H_new q̈2c + C_new + g_new makes the full model's actuated acceleration q̈2c.
    model, p = case
    q = rng.uniform(-1, 1, model.nq)
    v = rng.normal(size=model.nv)
    H_new, C_new, g_new = partition(model.mass_matrix(q), model.coriolis(q, v), model.gravity(q), p)
    wanted = rng.normal(size=3) * 5.0
    tau = H_new @ wanted + C_new + g_new
    np.testing.assert_allclose(model.forward_dynamics(q, v, tau)[p:], wanted, rtol=1e-9, atol=1e-9)


def test_numpy_integer_n_passive_is_accepted():
    H = np.diag([2.0, 3.0, 4.0])
    np.testing.assert_array_equal(partition(H, np.zeros(3), np.zeros(3), np.int64(1))[0], np.diag([3.0, 4.0]))


def test_outputs_are_fresh_arrays(rng):
    A = rng.normal(size=(5, 5))
    H = A @ A.T + 5 * np.eye(5)
    C, g = rng.normal(size=5), rng.normal(size=5)
    H_copy, C_copy, g_copy = H.copy(), C.copy(), g.copy()
    out = partition(H, C, g, 2)
    for array in out:
        for given in (H, C, g):
            assert not np.shares_memory(array, given)
    np.testing.assert_array_equal(H, H_copy)
    np.testing.assert_array_equal(C, C_copy)
    np.testing.assert_array_equal(g, g_copy)


@pytest.mark.parametrize(
    ("args", "argument"),
    [
        ((np.eye(3), np.zeros(3), np.zeros(3), 0), "n_passive"),
        ((np.eye(3), np.zeros(3), np.zeros(3), 3), "n_passive"),
        ((np.eye(3), np.zeros(3), np.zeros(3), 1.5), "n_passive"),
        ((np.eye(3), np.zeros(3), np.zeros(3), True), "n_passive"),
        ((np.eye(3), np.zeros(3), np.zeros(3), "1"), "n_passive"),
        ((np.eye(3), np.zeros(3), np.zeros(3), "x"), "n_passive"),
        ((np.eye(3), np.zeros(3), np.zeros(3), None), "n_passive"),
        ((np.eye(3), np.zeros(3), np.zeros(3), 1.0), "n_passive"),
        ((np.ones((3, 2)), np.zeros(3), np.zeros(3), 1), "H"),
        ((np.eye(3), np.zeros(2), np.zeros(3), 1), "C"),
        ((np.eye(3), np.zeros(3), np.zeros((3, 1)), 1), "g"),
        ((np.diag([np.nan, 1, 1]), np.zeros(3), np.zeros(3), 1), "H"),
        ((np.eye(3), np.array([0, np.inf, 0]), np.zeros(3), 1), "C"),
        ((np.eye(3), np.zeros(3), ["a", "b", "c"], 1), "g"),
        ((np.diag([0.0, 1.0, 1.0]), np.zeros(3), np.zeros(3), 1), "H"),
    ],
)
def test_bad_arguments(args, argument):
    with pytest.raises(InvalidArgumentError) as info:
        partition(*args)
    assert info.value.argument == argument
    assert f"'{argument}'" in str(info.value)


def test_bad_actuated_acceleration():
    with pytest.raises(InvalidArgumentError) as info:
        passive_acceleration(np.eye(3), np.zeros(3), np.zeros(3), 1, np.zeros(3))
    assert info.value.argument == "actuated_acceleration"
    with pytest.raises(InvalidArgumentError) as info:
        passive_acceleration(np.eye(3), np.zeros(3), np.zeros(3), 1, [np.nan, 0.0])
    assert info.value.argument == "actuated_acceleration"
