"""jumpbot-pin: model, simulate, control and show a human-inspired planar jumping robot, on Pinocchio.

Quick start::

    import jumpbot_pin
    robot = jumpbot_pin.load()
    q = [0.0, 0.0, 0.5, -0.5, 0.3, -0.2]
    robot.air.mass_matrix(q), robot.air.com(q)
"""

from . import compat
from .errors import (
    DescriptionError,
    InfeasibleJumpError,
    InvalidArgumentError,
    JumpbotError,
    JumpPlanningError,
    ResultFileError,
    SimulationError,
    ViewerError,
)

compat.install()

#: public name → the subpackage that holds it. They are imported on first use (PEP 562), so that
#: ``import jumpbot_pin`` (and the ``jumpbot`` command's start, where Ctrl-C must already be handled) does
#: not wait for Pinocchio; ``from jumpbot_pin import load`` imports what it needs.
_LAZY = {
    **dict.fromkeys(
        (
            "JointPD",
            "JumpController",
            "JumpMode",
            "LandingSettings",
            "PartitionedComputedTorque",
            "TrackingGains",
        ),
        "control",
    ),
    **dict.fromkeys(("DEFAULT_URDF", "JUMPBOT_LINKS", "RobotDescription", "load_description"), "description"),
    **dict.fromkeys(
        (
            "ACTUATED_JOINTS",
            "AIR_JOINTS",
            "CONTACT_POINTS",
            "AirModel",
            "GroundModel",
            "JointLimits",
            "Jumpbot",
            "LinkPose",
            "PartitionedDynamics",
            "Phase",
            "PlanarModel",
            "load",
            "load_planar",
            "partition",
            "partition_terms",
            "passive_acceleration",
        ),
        "dynamics",
    ),
    **dict.fromkeys(("JumpMetrics", "JumpOutcome", "run_jump"), "jump"),
    **dict.fromkeys(("JumpTarget", "PushOffPlan", "plan_push_off"), "planning"),
    **dict.fromkeys(("Event", "EventKind", "SimulationResult", "simulate"), "simulation"),
}


def __getattr__(name: str):
    """Import a public name's subpackage on first use (PEP 562)."""
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__version__ = "0.3.0"

__all__ = [
    "ACTUATED_JOINTS",
    "AIR_JOINTS",
    "CONTACT_POINTS",
    "DEFAULT_URDF",
    "JUMPBOT_LINKS",
    "AirModel",
    "Event",
    "EventKind",
    "JointPD",
    "JumpController",
    "JumpMetrics",
    "JumpMode",
    "JumpOutcome",
    "JumpPlanningError",
    "JumpTarget",
    "LandingSettings",
    "PartitionedComputedTorque",
    "PushOffPlan",
    "SimulationResult",
    "TrackingGains",
    "DescriptionError",
    "GroundModel",
    "InfeasibleJumpError",
    "InvalidArgumentError",
    "JointLimits",
    "Jumpbot",
    "JumpbotError",
    "LinkPose",
    "PartitionedDynamics",
    "Phase",
    "PlanarModel",
    "RobotDescription",
    "ResultFileError",
    "SimulationError",
    "ViewerError",
    "load",
    "load_description",
    "load_planar",
    "partition",
    "plan_push_off",
    "run_jump",
    "simulate",
    "partition_terms",
    "passive_acceleration",
]
