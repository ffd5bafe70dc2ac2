"""The motor, gear and amplifier figures of one joint's actuator, read from a documented TOML file.

The shipped file is ``motors/re40.toml`` (Maxon RE 40, 48 V; every figure names its source, assumptions
are marked); the gear ratio comes from the URDF's ``<transmission>`` elements.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from ..checks import is_real
from ..errors import InvalidArgumentError

__all__ = [
    "DCMotor",
    "ActuatorParameters",
    "MAX_CURRENT_LIMIT",
    "MAX_SUPPLY_VOLTAGE",
    "RE40_FILE",
    "load_actuator_parameters",
]

#: The shipped parameter file of the RE 40 actuators.
RE40_FILE = Path(__file__).resolve().parent / "re40.toml"

_RPM = 2.0 * math.pi / 60.0

#: Largest supply voltage accepted, V (a motor datasheet's range ends far below; beyond, the envelope's
#: no-load speeds and powers leave any physical meaning).
MAX_SUPPLY_VOLTAGE = 1e4
#: Smallest gear efficiency η accepted: below a few per cent the motor could not move the joint at all, and
#: the envelope's division by η overflows near 0 (5e-324 printed a divide-by-zero).
MIN_GEAR_EFFICIENCY = 0.01
#: Largest amplifier current limit accepted, A.
MAX_CURRENT_LIMIT = 1e4


def _real(value) -> float | None:
    """``value`` as a float when it is a real number (int, float, numpy real; not a bool), else None.

    An int too large for a float is None too.
    """
    if not is_real(value):
        return None
    try:
        return float(value)
    except OverflowError:
        return None


@dataclass(frozen=True)
class DCMotor:
    """Datasheet figures of a brushed DC motor, SI units (at the motor shaft).

    Attributes:
        name: what it is. nominal_voltage: V. no_load_speed: rad/s. no_load_current: A.
        torque_constant: k_t = k_e, N m/A (V s/rad). resistance: terminal resistance R, Ω.
        rotor_inertia: kg m². max_continuous_current: A.
        thermal_resistance_winding_housing, thermal_resistance_housing_ambient: K/W.
        thermal_time_constant_winding, thermal_time_constant_motor: s.
        max_winding_temperature: °C.
    """

    name: str
    nominal_voltage: float
    no_load_speed: float
    no_load_current: float
    torque_constant: float
    resistance: float
    rotor_inertia: float
    max_continuous_current: float
    thermal_resistance_winding_housing: float
    thermal_resistance_housing_ambient: float
    thermal_time_constant_winding: float
    thermal_time_constant_motor: float
    max_winding_temperature: float

    @property
    def stall_torque(self) -> float:
        """k_t U_nominal / R, N m (at the motor)."""
        return self.torque_constant * self.nominal_voltage / self.resistance


@dataclass(frozen=True)
class ActuatorParameters:
    """One joint's actuator: motor, gear and amplifier.

    Attributes:
        motor: :class:`DCMotor`. gear_ratio: N (motor turns per joint turn). gear_efficiency: η in (0, 1].
        supply_voltage: U, V. current_limit: the amplifier's peak current, A.
        viscous_friction: N m s/rad at the joint. coulomb_friction: N m at the joint (both 0: off).
        ambient_temperature: °C.
    """

    motor: DCMotor
    gear_ratio: float
    gear_efficiency: float
    supply_voltage: float
    current_limit: float
    viscous_friction: float = 0.0
    coulomb_friction: float = 0.0
    ambient_temperature: float = 25.0

    def __post_init__(self) -> None:
        """Each figure must be a real number (not a bool or a string) in its range; stored as a float."""
        ranges = {
            "gear_ratio": (lambda x: 1e-4 <= x <= 1e4, "a number in [1e-4, 1e4]"),
            "gear_efficiency": (lambda x: MIN_GEAR_EFFICIENCY <= x <= 1, f"in [{MIN_GEAR_EFFICIENCY}, 1]"),
            "supply_voltage": (lambda x: 0 < x <= MAX_SUPPLY_VOLTAGE, f"in (0, {MAX_SUPPLY_VOLTAGE:g}] V"),
            "current_limit": (lambda x: 0 < x <= MAX_CURRENT_LIMIT, f"in (0, {MAX_CURRENT_LIMIT:g}] A"),
            "viscous_friction": (lambda x: 0 <= x <= 1e3, "a number in [0, 1e3]"),
            "coulomb_friction": (lambda x: 0 <= x <= 1e3, "a number in [0, 1e3]"),
            "ambient_temperature": (lambda x: -273.15 < x <= 1e3, "in (-273.15, 1000] °C"),
        }
        for name, (ok, wanted) in ranges.items():
            value = getattr(self, name)
            number = _real(value)
            if number is None or not math.isfinite(number) or not ok(number):
                shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
                raise InvalidArgumentError(name, f"expected {wanted} for an actuator, got {shown}", value)
            object.__setattr__(self, name, number)

    def with_changes(self, **changes) -> ActuatorParameters:
        """A copy with some figures changed (``supply_voltage=24.0``, ...); None values are ignored."""
        return replace(self, **{k: v for k, v in changes.items() if v is not None})


_MOTOR_KEYS = {
    "name": "name",
    "nominal_voltage": "nominal_voltage_V",
    "no_load_current": "no_load_current_A",
    "torque_constant": "torque_constant_Nm_per_A",
    "resistance": "terminal_resistance_ohm",
    "rotor_inertia": "rotor_inertia_kgm2",
    "max_continuous_current": "max_continuous_current_A",
    "thermal_resistance_winding_housing": "thermal_resistance_winding_housing_K_per_W",
    "thermal_resistance_housing_ambient": "thermal_resistance_housing_ambient_K_per_W",
    "thermal_time_constant_winding": "thermal_time_constant_winding_s",
    "thermal_time_constant_motor": "thermal_time_constant_motor_s",
    "max_winding_temperature": "max_winding_temperature_C",
}


def load_actuator_parameters(gear_ratio: float, path: str | Path | None = None) -> ActuatorParameters:
    """Actuator parameters from a TOML file like ``re40.toml`` (default: that file), with gear ratio N.

    Raises:
        InvalidArgumentError: the file is missing, not TOML, lacks a figure or has one out of range.
    """
    path = RE40_FILE if path is None else Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        motor_table, gear, amplifier = data["motor"], data["gear"], data["amplifier"]
        motor = DCMotor(
            no_load_speed=float(motor_table["no_load_speed_rpm"]) * _RPM,
            **{
                name: (str if name == "name" else float)(motor_table[key])
                for name, key in _MOTOR_KEYS.items()
            },
        )
        return ActuatorParameters(
            motor=motor,
            gear_ratio=float(gear_ratio),
            gear_efficiency=float(gear["efficiency"]),
            supply_voltage=float(amplifier["supply_voltage_V"]),
            current_limit=float(amplifier["current_limit_A"]),
            viscous_friction=float(gear.get("viscous_friction_Nms_per_rad", 0.0)),
            coulomb_friction=float(gear.get("coulomb_friction_Nm", 0.0)),
            ambient_temperature=float(data.get("thermal", {}).get("ambient_temperature_C", 25.0)),
        )
    except OSError as exc:
        raise InvalidArgumentError(
            "path", f"cannot read the actuator file ({exc.strerror})", str(path)
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise InvalidArgumentError("path", f"not a TOML file ({exc})", str(path)) from None
    except KeyError as exc:
        raise InvalidArgumentError("path", f"the actuator file lacks {exc}", str(path)) from None
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError("path", f"a figure is not a number ({exc})", str(path)) from None
