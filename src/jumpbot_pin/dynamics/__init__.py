"""Dynamics of the planar robot: its two models, contact and impact, partitioned dynamics, task solver.

The air model (6 DOF) and ground model (4 DOF) of one URDF, the tip contact and the impact of Eq. (2),
the partitioned dynamics of Eqs. (4)-(8) and the COG/trunk task solver.
"""

from .contact import TipContact, pad_ground_state
from .joints import JointLimits
from .jumpbot import (
    ACTUATED_JOINTS,
    AIR_JOINTS,
    CONTACT_POINTS,
    GRAVITY,
    AirModel,
    GroundModel,
    Jumpbot,
    LinkPose,
    Phase,
    load,
    load_planar,
)
from .partition import PartitionedDynamics, partition, partition_terms, passive_acceleration
from .planar_model import PlanarModel
from .task_space import GroundTaskSolver, GroundTaskState, balance_gains

__all__ = [
    "ACTUATED_JOINTS",
    "AIR_JOINTS",
    "CONTACT_POINTS",
    "GRAVITY",
    "AirModel",
    "GroundModel",
    "GroundTaskSolver",
    "GroundTaskState",
    "JointLimits",
    "Jumpbot",
    "LinkPose",
    "PartitionedDynamics",
    "Phase",
    "PlanarModel",
    "TipContact",
    "balance_gains",
    "load",
    "load_planar",
    "pad_ground_state",
    "partition",
    "partition_terms",
    "passive_acceleration",
]
