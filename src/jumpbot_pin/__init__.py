"""jumpbot-pin: model, simulate, control and show a human-inspired planar jumping robot, on Pinocchio.

Quick start::

    import jumpbot_pin
    robot = jumpbot_pin.load()
    q = [0.0, 0.0, 0.5, -0.5, 0.3, -0.2]
    robot.air.mass_matrix(q), robot.air.com(q)
"""

from .controller import JointPD, JumpController, LandingSettings, PartitionedComputedTorque, TrackingGains
from .description import DEFAULT_URDF, JUMPBOT_LINKS, RobotDescription, load_description
from .errors import (
    DescriptionError,
    InfeasibleJumpError,
    InvalidArgumentError,
    JumpbotError,
    SimulationError,
)
from .jump import JumpOutcome, run_jump
from .model import JointLimits, PlanarModel
from .partition import PartitionedDynamics, partition, partition_terms, passive_acceleration
from .robot import (
    ACTUATED_JOINTS,
    AIR_JOINTS,
    CONTACT_POINTS,
    AirModel,
    GroundModel,
    Jumpbot,
    LinkPose,
    load,
    load_planar,
)
from .simulation import Event, SimulationResult, simulate
from .trajectory import JumpPlanningError, JumpTarget, PushOffPlan, plan_push_off

__version__ = "0.1.0"

__all__ = [
    "ACTUATED_JOINTS",
    "AIR_JOINTS",
    "CONTACT_POINTS",
    "DEFAULT_URDF",
    "JUMPBOT_LINKS",
    "AirModel",
    "Event",
    "JointPD",
    "JumpController",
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
    "PlanarModel",
    "RobotDescription",
    "SimulationError",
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
