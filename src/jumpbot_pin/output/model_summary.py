"""Human-readable summary of the loaded model: Tab. 1 read back from Pinocchio, total mass, COG."""

from __future__ import annotations

import numpy as np

from ..description import JUMPBOT_LINKS
from ..dynamics.foot_contact import FloorContacts
from ..dynamics.jumpbot import ACTUATED_JOINTS, Jumpbot

__all__ = ["flat_foot_angle", "standing_pose", "link_table", "model_summary", "actuator_table"]


def standing_pose(robot: Jumpbot) -> np.ndarray:
    """Ground pose (4,) standing upright on a flat foot: shank and thigh vertical, trunk upright.

    q3 is the angle at which the heel touches the floor; q4 = −q3 puts the shank vertical.
    """
    q3 = flat_foot_angle(robot)
    return np.array([q3, -q3, 0.0, 0.0])


def flat_foot_angle(robot: Jumpbot) -> float:
    """q3 (rad) at which the heel is on the floor, level with the tip: the floor contacts' ``flat_angle``."""
    return float(FloorContacts(robot.air.model, 0.0).flat_angle)


def link_table(robot: Jumpbot) -> list[dict]:
    """Tab. 1 as loaded: per link mass (kg), length (m), COG (along, perpendicular) (m), inertia (kg m²)."""
    model = robot.air.model
    rows = []
    for link in JUMPBOT_LINKS:
        fid = model.getFrameId(link)
        inertia = model.inertias[model.frames[fid].parentJoint]
        rows.append(
            {
                "link": link,
                "mass_kg": float(inertia.mass),
                "length_m": robot.link_lengths[link],
                "cog_along_m": float(inertia.lever[0]),
                "cog_perpendicular_m": float(inertia.lever[2]),
                "inertia_kgm2": float(inertia.inertia[1, 1]),
            }
        )
    return rows


def model_summary(robot: Jumpbot) -> str:
    """Text summary: Tab. 1 as loaded, total mass, the two models, COG at the standing pose."""
    lines = [
        "jumping robot, loaded from " + robot.description.source,
        "",
        "link    mass/kg  length/mm  COG along/mm  COG perp/mm  inertia/kg mm^2",
    ]
    for row in link_table(robot):
        lines.append(
            f"{row['link']:<7} {row['mass_kg']:7.3f}  {1000 * row['length_m']:9.1f}  "
            f"{1000 * row['cog_along_m']:12.1f}  {1000 * row['cog_perpendicular_m']:11.1f}  "
            f"{1e6 * row['inertia_kgm2']:15.0f}"
        )
    q = standing_pose(robot)
    com = robot.ground.com(q)
    lines += [
        "",
        f"total mass {robot.mass:.3f} kg; motor torque limits {robot.torque_limit.tolist()} N m",
        f"air model {robot.air.nq} DOF {robot.air.joint_names}; ground model {robot.ground.nq} DOF "
        f"{robot.ground.joint_names}",
        f"standing on a flat foot (q3..q6 = {np.round(q, 4).tolist()} rad): COG x = {com[0]:.4f} m, "
        f"z = {com[1]:.4f} m (foot tip at the origin)",
        "",
    ]
    return "\n".join(lines + actuator_table(robot))


def actuator_table(robot: Jumpbot) -> list[str]:
    """Lines describing the joint motors: their figures at the joint, or the ideal torque sources."""
    actuators = robot.actuators
    if actuators.kind == "ideal":
        return [f"actuators: ideal torque sources of +-{robot.torque_limit.tolist()} N m at any speed"]
    lines = [
        f"actuators: {actuators.parameters[0].motor.name}, through the URDF's transmissions",
        "joint  gear  eff.  supply/V  I_max/A  stall/N m  no-load/(rad/s)  armature/kg m^2  continuous/N m",
    ]
    for name, p, stall, speed, armature in zip(
        ACTUATED_JOINTS,
        actuators.parameters,
        actuators.stall_torque,
        actuators.no_load_speed,
        actuators.armature,
        strict=True,
    ):
        continuous = (
            p.gear_ratio * p.gear_efficiency * p.motor.torque_constant * p.motor.max_continuous_current
        )
        lines.append(
            f"{name:<6} {p.gear_ratio:4g}  {p.gear_efficiency:4.2f}  {p.supply_voltage:8.1f}  "
            f"{p.current_limit:7.1f}  {stall:9.2f}  {speed:15.1f}  {armature:15.3e}  {continuous:14.2f}"
        )
    return lines
