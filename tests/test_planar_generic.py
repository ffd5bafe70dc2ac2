"""The description checks and the Pinocchio layer on another planar robot.

The robot: example-robot-data's double pendulum, which swings in the y-z plane.
"""

from __future__ import annotations

import sysconfig
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from support.finite_differences import christoffel_coriolis, fd_jacobian

import jumpbot_pin
from jumpbot_pin import DescriptionError, InvalidArgumentError, load_description


def _double_pendulum_dir() -> Path | None:
    for key in ("purelib", "platlib"):
        root = Path(sysconfig.get_paths()[key])
        candidate = root / "cmeel.prefix/share/example-robot-data/robots/double_pendulum_description/urdf"
        if candidate.is_dir():
            return candidate
    return None


URDF_DIR = _double_pendulum_dir()
pytestmark = pytest.mark.skipif(URDF_DIR is None, reason="example-robot-data is not installed")
PLANE = (1, 2)  # the double pendulum swings in the y-z plane


@pytest.fixture(scope="module")
def pendulum():
    return jumpbot_pin.load_planar(URDF_DIR / "double_pendulum.urdf", plane=PLANE)


def _states(rng, count=5):
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, 2), rng.normal(size=2) * 3.0


def test_description_checks_pass_and_read_the_masses(pendulum):
    desc = load_description(URDF_DIR / "double_pendulum.urdf", plane_normal=(1.0, 0.0, 0.0))
    assert desc.total_mass == pytest.approx(pendulum.total_mass, rel=1e-12)
    assert pendulum.nq == 2 and pendulum.joint_names == ("joint1", "joint2")
    np.testing.assert_array_equal(pendulum.normal, [1.0, 0.0, 0.0])


def test_wrong_plane_is_rejected():
    # In the x-z plane the joints' x axes are not normal to the plane: the check names the first joint.
    with pytest.raises(DescriptionError) as info:
        jumpbot_pin.load_planar(URDF_DIR / "double_pendulum.urdf", plane=(0, 2))
    assert info.value.element == "joint1"


def test_continuous_variant_is_rejected():
    with pytest.raises(DescriptionError) as info:
        jumpbot_pin.load_planar(URDF_DIR / "double_pendulum_continuous.urdf", plane=PLANE)
    assert "continuous" in str(info.value)


def test_com_and_frame_jacobians_match_finite_differences(pendulum, rng):
    frames = [f.name for f in pendulum.model.frames if f.name != "universe"]
    for q, _ in _states(rng):
        np.testing.assert_allclose(pendulum.com_jacobian(q), fd_jacobian(pendulum.com, q), atol=1e-9)
        for frame in frames:
            fd = fd_jacobian(lambda x, f=frame: pendulum.frame_position(f, x), q)
            np.testing.assert_allclose(pendulum.frame_jacobian(frame, q), fd, atol=1e-9, err_msg=frame)


def test_com_stays_in_the_plane(pendulum, rng):
    model, data = pendulum.model, pendulum.data
    x0 = pin.centerOfMass(model, data, np.zeros(2))[0]
    for q, _ in _states(rng):
        assert pin.centerOfMass(model, data, q)[0] == pytest.approx(x0, abs=1e-14)


def test_coriolis_matches_christoffel_symbols(pendulum, rng):
    for q, v in _states(rng):
        expected = christoffel_coriolis(pendulum.mass_matrix, q, v)
        np.testing.assert_allclose(pendulum.coriolis(q, v), expected, rtol=1e-6, atol=1e-9)


def test_gravity_is_gradient_of_potential(pendulum, rng):
    for q, _ in _states(rng):
        fd = fd_jacobian(lambda x: np.array([pendulum.potential_energy(x)]), q)[0]
        np.testing.assert_allclose(pendulum.gravity(q), fd, rtol=1e-7, atol=1e-10)


def test_aba_matches_mass_matrix_solve(pendulum, rng):
    for q, v in _states(rng):
        tau = rng.normal(size=2)
        H = pendulum.mass_matrix(q)
        expected = np.linalg.solve(H, tau - pendulum.coriolis(q, v) - pendulum.gravity(q))
        np.testing.assert_allclose(pendulum.forward_dynamics(q, v, tau), expected, rtol=1e-9, atol=1e-9)
        assert np.linalg.eigvalsh(H)[0] > 0.0


def test_angular_quantities_are_about_the_plane_normal(pendulum, rng):
    # Both joints turn about +x, the normal e_y × e_z: the frame angle of link2 is q1 + q2.
    for q, v in _states(rng):
        assert pendulum.frame_angle("link2", q) == pytest.approx(np.angle(np.exp(1j * q.sum())), abs=1e-12)
        assert pendulum.kinetic_energy(q, v) == pytest.approx(
            0.5 * v @ pendulum.mass_matrix(q) @ v, rel=1e-12
        )


def test_bad_arguments(pendulum):
    with pytest.raises(InvalidArgumentError) as info:
        pendulum.mass_matrix(np.zeros(3))
    assert info.value.argument == "q"
    with pytest.raises(InvalidArgumentError) as info:
        pendulum.forward_dynamics(np.zeros(2), np.zeros(2), [np.nan, 0.0])
    assert info.value.argument == "tau"
    for plane in ((1, 1), (1, 3), (1,), "yz", (1.0, 2.0)):
        with pytest.raises(InvalidArgumentError) as info:
            jumpbot_pin.load_planar(URDF_DIR / "double_pendulum.urdf", plane=plane)
        assert info.value.argument == "plane"
