"""The robot description: the shipped URDF (Tab. 1) and the checks that keep out what cannot be simulated."""

from .build import build_model, check_built_model
from .urdf import DEFAULT_URDF, JUMPBOT_LINKS, Inertial, JointInfo, RobotDescription, load_description

__all__ = [
    "DEFAULT_URDF",
    "JUMPBOT_LINKS",
    "Inertial",
    "JointInfo",
    "RobotDescription",
    "build_model",
    "check_built_model",
    "load_description",
]
