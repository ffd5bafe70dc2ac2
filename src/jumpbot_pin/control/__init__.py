"""Controllers: the computed-torque law of Eqs. (9)-(10), the jump controller, baselines, the protocol."""

from .baselines import JointPD
from .computed_torque import PartitionedComputedTorque, TrackingGains
from .jump_controller import JumpController, JumpMode, LandingSettings
from .protocol import Controller, reset_controller

__all__ = [
    "Controller",
    "JointPD",
    "JumpController",
    "JumpMode",
    "LandingSettings",
    "PartitionedComputedTorque",
    "TrackingGains",
    "reset_controller",
]
