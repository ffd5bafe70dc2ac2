"""The robot description: the shipped URDF (Tab. 1) and the checks that keep out what cannot be simulated.

The data types of a description (``Inertial``, ``JointInfo``) live in :mod:`jumpbot_pin.description.urdf`.
"""

from .build import build_model, check_built_model
from .urdf import DEFAULT_URDF, JUMPBOT_LINKS, RobotDescription, load_description
from .variants import DescriptionChanges, vary_description

__all__ = ["DEFAULT_URDF", "JUMPBOT_LINKS", "RobotDescription", "build_model", "check_built_model"]
__all__ += ["load_description", "DescriptionChanges", "vary_description"]
