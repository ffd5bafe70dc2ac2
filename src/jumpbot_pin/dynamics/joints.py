"""The joints of a planar model: their limits, and the one question of the tree the overflow checks ask."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["JointLimits", "prismatic_below_revolute"]


@dataclass(frozen=True)
class JointLimits:
    """Position, velocity and effort limits of the coordinates, from the description.

    Attributes:
        lower, upper: (nq,) position limits (rad or m).
        velocity: (nv,) speed limits (rad/s or m/s).
        effort: (nv,) torque or force limits (N m or N); 0 for unactuated coordinates.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def _is_prismatic(model: pin.Model, joint: int) -> bool:
    name = model.joints[joint].shortname()
    return name.startswith("JointModelP") and not name.startswith("JointModelPlanar")


def _has_revolute_ancestor(model: pin.Model, joint: int) -> bool:
    """Whether a revolute joint lies between ``joint`` and the root."""
    parent = model.parents[joint]
    while parent > 0:
        if model.joints[parent].shortname().startswith("JointModelR"):
            return True
        parent = model.parents[parent]
    return False


def prismatic_below_revolute(model: pin.Model) -> bool:
    """Whether a prismatic joint moves below a revolute one (then H(q) and g(q) grow with that coordinate).

    Otherwise H and g depend on the coordinates only through the joint angles (sines and cosines).
    """
    return any(_is_prismatic(model, j) and _has_revolute_ancestor(model, j) for j in range(1, model.njoints))
