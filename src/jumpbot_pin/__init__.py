"""jumpbot-pin: model, simulate, control and show a human-inspired planar jumping robot, on Pinocchio.

Quick start::

    import jumpbot_pin
    robot = jumpbot_pin.load()
    q = [0.0, 0.0, 0.5, -0.5, 0.3, -0.2]
    robot.air.mass_matrix(q), robot.air.com(q)
"""

from . import compat
from .control import (
    JointPD,
    JumpController,
    JumpMode,
    LandingSettings,
    PartitionedComputedTorque,
    TrackingGains,
)
from .description import DEFAULT_URDF, JUMPBOT_LINKS, RobotDescription, load_description
from .dynamics import (
    ACTUATED_JOINTS,
    AIR_JOINTS,
    CONTACT_POINTS,
    AirModel,
    GroundModel,
    JointLimits,
    Jumpbot,
    LinkPose,
    PartitionedDynamics,
    Phase,
    PlanarModel,
    load,
    load_planar,
    partition,
    partition_terms,
    passive_acceleration,
)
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
from .jump import JumpMetrics, JumpOutcome, run_jump
from .planning import JumpTarget, PushOffPlan, plan_push_off
from .simulation import Event, EventKind, SimulationResult, simulate

compat.install()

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
