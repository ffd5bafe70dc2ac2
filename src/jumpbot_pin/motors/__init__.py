"""The joint motors: datasheet figures (``re40.toml``), the torque–speed envelope, current, heat.

``GearedMotors`` (the RE 40 through its gear) and ``IdealActuators`` (the paper's ± 20 N m torque source)
share one interface: ``torque_limits(ω)``, ``clip(τ, ω)``, ``armature`` and ``signals(τ, ω)``.
"""

from .choice import ACTUATOR_KINDS, make_actuators
from .envelope import GearedMotors, IdealActuators, MotorSignals
from .parameters import RE40_FILE, ActuatorParameters, DCMotor, load_actuator_parameters
from .thermal import ThermalModel

__all__ = [
    "ACTUATOR_KINDS",
    "RE40_FILE",
    "ActuatorParameters",
    "DCMotor",
    "GearedMotors",
    "IdealActuators",
    "MotorSignals",
    "ThermalModel",
    "load_actuator_parameters",
    "make_actuators",
]
