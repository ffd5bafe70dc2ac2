"""Shared fixtures: the robot is loaded once per test session (loading is pure; models own their data)."""

from __future__ import annotations

import numpy as np
import pytest

import jumpbot_pin


@pytest.fixture(scope="session")
def robot() -> jumpbot_pin.Jumpbot:
    return jumpbot_pin.load()


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)
