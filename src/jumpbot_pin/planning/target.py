"""What vertical jump to make: :class:`JumpTarget` (height, push-off duration, crouch, trunk lean, limits)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..checks import is_real
from ..dynamics.jumpbot import GRAVITY, Jumpbot
from ..errors import InvalidArgumentError

__all__ = ["JumpTarget", "TARGET_BOUNDS", "MAX_PLAN_SAMPLES"]

#: The range of each figure of a :class:`JumpTarget` (SI units), (lowest, highest). Wide for this robot
#: (4.4 kg, legs of 0.55 m, 20 N m joints) yet bounded so that no figure overflows the planner's arithmetic or
#: asks for unbounded work: a 1 mm jump is the smallest worth planning, 10 m (14 m/s at take-off) is beyond
#: any motor, a push-off lasts at most 10 s, a COG height or rise is at most 2 m, angles lie within ±2π.
TARGET_BOUNDS = {
    "height": (1e-3, 10.0),
    "push_off_duration": (1e-3, 10.0),
    "crouch_height": (1e-3, 2.0),
    "rise": (1e-4, 2.0),
    "crouch_foot_angle": (-2 * math.pi, 2 * math.pi),
    "crouch_trunk_angle": (-2 * math.pi, 2 * math.pi),
    "takeoff_trunk_angle": (-2 * math.pi, 2 * math.pi),
    "torque_limit": (1e-3, 1e4),
    "torque_margin": (0.0, 1e4),
    "step": (1e-6, 0.05),
}

#: Most samples of the desired push-off (duration / step): the plan is a table of this many rows at most.
MAX_PLAN_SAMPLES = 200_000


@dataclass(frozen=True)
class JumpTarget:
    """What jump to make and how (SI units).

    Attributes:
        height: apex COG height above the lift-off COG height, m (> 0).
        push_off_duration: T, from the crouch at rest to lift-off, s. None: the longest T whose COG
            profile starts upward with a margin, T solving 1.25 (0.4 v_to T + 0.05 g T²) = rise (the cubic
            coefficient of the quintic is then positive).
        crouch_height: COG height above the tip at the start, m.
        rise: COG rise during the push-off, m.
        crouch_foot_angle: q3 at the start, rad (foot raised on its tip: below 0.87 rad, the flat foot).
        crouch_trunk_angle, takeoff_trunk_angle: θ_trunk = q3+q4+q5+q6 at start and lift-off, rad.
        torque_limit: a motor torque cap, N m; None: the robot's own — the URDF effort limit (20 N m) for
            ideal actuators, the torque–speed envelope alone for geared motors.
        torque_margin: torque the desired push-off must leave free for the feedback of Eq. (10), N m; a
            push-off is feasible when its torques stay inside the envelope (and the cap) less this margin.
        step: integration step of the desired motion, s.
    """

    height: float = 0.10
    push_off_duration: float | None = None
    crouch_height: float = 0.32
    rise: float = 0.12
    crouch_foot_angle: float = 0.45
    crouch_trunk_angle: float = -0.45
    takeoff_trunk_angle: float = -0.15
    torque_limit: float | None = None
    torque_margin: float = 1.0
    step: float = 5e-4

    def __post_init__(self) -> None:
        for name, (low, high) in TARGET_BOUNDS.items():
            value = getattr(self, name)
            if value is None and name in ("push_off_duration", "torque_limit"):
                continue
            if not is_real(value):
                raise InvalidArgumentError(name, f"expected a real number, got {type(value).__name__}", value)
            try:
                number = float(value)
            except OverflowError:
                number = math.inf
            if not math.isfinite(number) or not low <= number <= high:
                raise InvalidArgumentError(
                    name, f"expected a number in [{low:g}, {high:g}], got {value!r:.40}", value
                )
            object.__setattr__(self, name, number)
        if self.duration / self.step > MAX_PLAN_SAMPLES:
            raise InvalidArgumentError(
                "step",
                f"a push-off of {self.duration:.3g} s in steps of {self.step:g} s has more than "
                f"{MAX_PLAN_SAMPLES} samples",
                self.step,
            )
        limit = math.inf if self.torque_limit is None else self.torque_limit
        if not (is_real(self.torque_margin) and 0 <= self.torque_margin < limit):
            raise InvalidArgumentError(
                "torque_margin", "expected a number in [0, torque_limit) N m", self.torque_margin
            )
        if self.step > self.duration / 20:
            if self.push_off_duration is not None:
                raise InvalidArgumentError(
                    "push_off_duration",
                    f"a push-off of {self.duration:.4f} s is too short: at least {20 * self.step:.3f} s",
                    self.push_off_duration,
                )
            raise InvalidArgumentError("step", "must be at most 1/20 of the push-off duration", self.step)

    @staticmethod
    def default_duration(height: float, rise: float, margin: float = 1.25) -> float:
        """Push-off duration T (s) solving margin · (0.4 v_to T + 0.05 g T²) = rise, v_to = sqrt(2 g h)."""
        for name, value in (("height", height), ("rise", rise)):
            if not (is_real(value) and math.isfinite(value) and value > 0):
                raise InvalidArgumentError(name, "expected a finite positive number", value)
        v = math.sqrt(2.0 * GRAVITY * height)
        a, b, c = 0.05 * GRAVITY, 0.4 * v, -rise / margin
        return (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)

    @property
    def usable_torque(self) -> float:
        """torque_limit − torque_margin, N m: the most the desired push-off may need (inf when unset)."""
        return math.inf if self.torque_limit is None else self.torque_limit - self.torque_margin

    def for_robot(self, robot: Jumpbot) -> JumpTarget:
        """The target with ``torque_limit`` set, when None, to the effort limit of ideal actuators.

        Geared motors keep None: their speed-dependent envelope is the limit.
        """
        if self.torque_limit is not None or robot.actuators.kind != "ideal":
            return self
        return replace(self, torque_limit=float(np.min(robot.torque_limit)))

    @property
    def duration(self) -> float:
        """The push-off duration used, s: ``push_off_duration`` or, when None, :meth:`default_duration`."""
        if self.push_off_duration is not None:
            return float(self.push_off_duration)
        return self.default_duration(self.height, self.rise)

    @property
    def takeoff_velocity(self) -> float:
        """v_to = sqrt(2 g h), m/s (g = GRAVITY = 9.81 m/s²)."""
        return math.sqrt(2.0 * GRAVITY * self.height)
