"""Choosing the motors of a described robot: ``"re40"`` (geared DC motors) or ``"ideal"`` torque sources."""

from __future__ import annotations

from pathlib import Path

from ..description.urdf import RobotDescription
from ..errors import DescriptionError, InvalidArgumentError
from .envelope import GearedMotors, IdealActuators
from .parameters import load_actuator_parameters

__all__ = ["ACTUATOR_KINDS", "make_actuators"]

#: The actuator models a robot can be loaded with.
ACTUATOR_KINDS = ("re40", "ideal")


def make_actuators(
    description: RobotDescription,
    joints: tuple[str, ...],
    kind: str = "re40",
    *,
    path: str | Path | None = None,
    supply_voltage: float | None = None,
    current_limit: float | None = None,
    gear_efficiency: float | None = None,
) -> GearedMotors | IdealActuators:
    """The actuators of ``joints`` (in the order of τ).

    ``"ideal"``: torque sources of ± each joint's URDF effort limit. ``"re40"``: the motor file (default
    ``re40.toml``) through each joint's ``<transmission>`` ratio; the figures given override the file's.

    Raises:
        InvalidArgumentError: unknown kind or a figure out of range. DescriptionError: a driven joint has no
            transmission (re40).
    """
    if kind == "ideal":
        given = [
            name
            for name, value in (
                ("supply_voltage", supply_voltage),
                ("current_limit", current_limit),
                ("gear_efficiency", gear_efficiency),
                ("path", path),
            )
            if value is not None
        ]
        if given:
            raise InvalidArgumentError(
                given[0], "applies to geared motors only, not to ideal actuators", kind
            )
        return IdealActuators([description.joints[j].effort for j in joints])
    if kind != "re40":
        raise InvalidArgumentError("actuators", f"expected one of {list(ACTUATOR_KINDS)}", kind)
    parameters = []
    for joint in joints:
        if joint not in description.gear_ratios:
            raise DescriptionError(joint, "a motor-driven joint needs a <transmission> with its gear ratio")
        base = load_actuator_parameters(description.gear_ratios[joint], path)
        parameters.append(
            base.with_changes(
                supply_voltage=supply_voltage, current_limit=current_limit, gear_efficiency=gear_efficiency
            )
        )
    return GearedMotors(tuple(parameters))
