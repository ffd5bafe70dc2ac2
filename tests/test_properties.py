"""Property-based checks over random states (hypothesis): finite outputs, H SPD, energy identities."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from support.oracles import ground_dynamics

import jumpbot_pin

ROBOT = jumpbot_pin.load()  # hypothesis does not mix with function-scoped fixtures; loading is pure
SETTINGS = settings(max_examples=60, deadline=None, derandomize=True)

angles = st.floats(-np.pi, np.pi, allow_nan=False, allow_infinity=False)
positions = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False)
rates = st.floats(-30.0, 30.0, allow_nan=False, allow_infinity=False)
torques = arrays(np.float64, 3, elements=st.floats(-20.0, 20.0, allow_nan=False))


@st.composite
def air_states(draw):
    q = np.array([draw(positions), draw(positions)] + [draw(angles) for _ in range(4)])
    v = draw(arrays(np.float64, 6, elements=rates))
    return q, v


@st.composite
def ground_states(draw):
    return draw(arrays(np.float64, 4, elements=angles)), draw(arrays(np.float64, 4, elements=rates))


def _check_model(model, q, v, tau):
    H = model.mass_matrix(q)
    outputs = {
        "H": H,
        "C": model.coriolis(q, v),
        "g": model.gravity(q),
        "com": model.com(q),
        "Jcom": model.com_jacobian(q),
        "qdd": model.forward_dynamics(q, v, tau),
        "tip": model.foot_tip(q),
    }
    for name, value in outputs.items():
        assert np.all(np.isfinite(value)), name
    assert np.array_equal(H, H.T)
    eigen = np.linalg.eigvalsh(H)
    assert eigen[0] > 1e-9 * eigen[-1]
    ke = 0.5 * v @ H @ v
    # the links' energy (Pinocchio's) plus the rotors' through the gears, ½ Σ armature_i q̇_i²
    reference = pin.computeKineticEnergy(model.model, model.data, q, v) + 0.5 * model.model.armature @ (v * v)
    assert model.model.armature.max() > 0  # ROBOT has the RE 40 motors
    assert abs(ke - reference) <= 1e-12 * max(1.0, abs(reference))
    assert abs(model.kinetic_energy(q, v) - reference) <= 1e-12 * max(1.0, abs(reference))
    for poses in model.link_poses(q).values():
        assert np.all(np.isfinite(poses.cog)) and np.isfinite(poses.angle)


@SETTINGS
@given(air_states(), torques)
def test_air_model_properties(state, tau):
    q, v = state
    _check_model(ROBOT.air, q, v, tau)
    after = ROBOT.impact(q, v)
    assert np.all(np.isfinite(after))
    assert ROBOT.air.kinetic_energy(q, after) <= ROBOT.air.kinetic_energy(q, v) * (1 + 1e-12) + 1e-12


@SETTINGS
@given(ground_states(), torques)
def test_ground_model_properties(state, tau):
    q, v = state
    _check_model(ROBOT.ground, q, v, tau)
    acc, force = ground_dynamics(ROBOT, q, v, tau)
    assert np.all(np.isfinite(acc)) and np.all(np.isfinite(force))


@SETTINGS
@given(ground_states())
def test_coriolis_power_identity(state):
    # q̇ᵀ C(q, q̇) = ½ q̇ᵀ Ḣ q̇ (the kinetic-energy identity behind Ḣ − 2C skew symmetry), Ḣ by differences.
    q, v = state
    model = ROBOT.ground
    eps = 1e-6
    Hdot = (model.mass_matrix(q + eps * v) - model.mass_matrix(q - eps * v)) / (2 * eps)
    lhs = v @ model.coriolis(q, v)
    rhs = 0.5 * v @ Hdot @ v
    assert abs(lhs - rhs) <= 1e-6 * max(1.0, abs(rhs))


@SETTINGS
@given(
    st.integers(min_value=0, max_value=308),
    st.lists(st.floats(min_value=-1.0, max_value=1.0), min_size=6, max_size=6),
)
def test_any_magnitude_gives_a_finite_answer_or_a_named_refusal(exponent, direction):
    q = np.array([0.0, 0.0, 0.45, -1.2, 2.3, -1.9])
    v = np.array(direction) * 10.0**exponent
    for call in (
        lambda: ROBOT.air.coriolis(q, v),
        lambda: ROBOT.air.kinetic_energy(q, v),
        lambda: ROBOT.air.inverse_dynamics(q, v, v),
        lambda: ROBOT.ground_reaction(q[2:], v[2:], v[3:]),
        lambda: ROBOT.impact(q, v),
    ):
        try:
            out = np.asarray(call(), dtype=float)
        except jumpbot_pin.InvalidArgumentError as exc:
            assert exc.argument in ("v", "tau", "a", "v_air") and "too large" in exc.problem
        else:
            assert np.all(np.isfinite(out))
