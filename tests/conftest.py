"""Shared fixtures: the robot is loaded once per test session (loading is pure; models own their data).

``robot`` is the paper's idealised robot (motors as ± 20 N m torque sources, no rotor inertia), which most
physics tests were written against; ``re40_robot`` has the real motors (the default of ``load()``).
"""

from __future__ import annotations

import numpy as np
import pytest

import jumpbot_pin


@pytest.fixture(scope="session")
def robot() -> jumpbot_pin.Jumpbot:
    return jumpbot_pin.load(actuators="ideal")


@pytest.fixture(scope="session")
def re40_robot() -> jumpbot_pin.Jumpbot:
    return jumpbot_pin.load(actuators="re40")


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)
