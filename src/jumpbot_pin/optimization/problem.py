"""What jump to optimise, and under which margins: :class:`JumpProblem` (frozen, checked)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..checks import is_real
from ..errors import InvalidArgumentError
from ..planning.target import JumpTarget

__all__ = ["OBJECTIVES", "JumpProblem"]

#: What the optimiser can maximise: the apex of the COG above its lift-off height, or the tip's displacement.
OBJECTIVES = ("height", "distance")


@dataclass(frozen=True)
class JumpProblem:
    """A jump to optimise: push-off on the tip hinge → flight → flat touchdown → landing to rest (SI units).

    Attributes:
        objective: "height" (the highest apex of the COG above its lift-off height, the foot landing where it
            took off) or "distance" (the tip's displacement from take-off to touchdown).
        height: with "height", the apex to reach, m (the highest jump capped at it: the plan reaches it when
            the robot can); None: the highest jump.
        distance: with "distance", the displacement to reach, m (the effort is then minimised); None: the
            longest jump.
        nodes: shooting intervals of the push-off, flight and landing (the torque held over each).
        substeps: RK4 steps per interval in each phase. The default (2, 2, 2) takes steps of about 3.5 ms in
            the push-off (the apex then agrees with a fine integration of the same torques to ~0.1 %), 6 ms
            in flight and 14 ms on the flat foot, where the closed loop absorbs the plan's error.
        push_off_time, flight_time, landing_time: (lower, upper) bounds of each phase's duration, s.
        friction: μ of the friction cone the plan keeps (below the floor's, for the feedback's sake).
        torque_margin: torque each motor keeps free for feedback, N m (push-off and flight).
        landing_torque_margin: the same on the flat foot, N m: the landing meets the simulated touchdown's
            errors (a few ms early or late, the foot rolling onto its heel), so it keeps more.
        zmp_margin: on the flat foot, the tip and the heel each carry at least this share of the normal force
            (the ZMP stays this share of the foot's length inside its ends).
        clearance: the heel and the joints stay this high above the floor before touchdown, m.
        touchdown_speed: the tip and the heel meet the floor no faster than this (each velocity component),
            m/s: the motors, not a rigid impact, absorb the fall (a stiff leg would stop the robot in one
            impulse of many kN).
        approach_nodes: the last this many flight nodes before touchdown keep the same slow foot
            (``touchdown_speed``) and turn it no faster than ``approach_foot_rate`` (rad/s).
        stand_height: at the end of the landing the COG is at least this high above the floor, m.
        stand_lean: … and the trunk within this angle of upright, rad.
        limit_margin: joint angles stay this far inside the URDF limits, rad.
        speed_limit: joint speeds stay below this, rad/s (the RE 40's no-load speed at the joint is 99.5).
        crouch: the start (the crouch of this target, at rest on the tip).
        effort_weight: weight of ∫|τ|² dt (N² m² s) in the objective.
        smoothness_weight: weight of Σ|Δτ|² between intervals (N² m²).
        max_iterations: IPOPT iterations at most. tolerance: IPOPT's tolerance.
        max_wall_time: IPOPT's wall-clock limit, s.
    """

    objective: str = "height"
    height: float | None = None
    distance: float | None = None
    nodes: tuple[int, int, int] = (50, 50, 40)
    substeps: tuple[int, int, int] = (2, 2, 2)
    push_off_time: tuple[float, float] = (0.15, 0.6)
    flight_time: tuple[float, float] = (0.08, 1.2)
    landing_time: tuple[float, float] = (0.3, 1.2)
    friction: float = 0.6
    torque_margin: float = 1.0
    landing_torque_margin: float = 4.0
    zmp_margin: float = 0.15
    clearance: float = 0.005
    touchdown_speed: float = 0.5
    approach_nodes: int = 3
    approach_foot_rate: float = 1.0
    stand_height: float = 0.35
    stand_lean: float = 0.2
    limit_margin: float = 0.1
    speed_limit: float = 60.0
    crouch: JumpTarget = field(default_factory=JumpTarget)
    effort_weight: float = 1e-4
    smoothness_weight: float = 1e-4
    max_iterations: int = 3000
    tolerance: float = 1e-6
    max_wall_time: float = 600.0

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise InvalidArgumentError("objective", f"expected one of {OBJECTIVES}", self.objective)
        if self.height is not None:
            if self.objective != "height":
                raise InvalidArgumentError("height", "a height is for the 'height' objective", self.height)
            _positive("height", self.height)
        if self.distance is not None:
            if self.objective != "distance":
                raise InvalidArgumentError(
                    "distance", "a distance is for the 'distance' objective", self.distance
                )
            _positive("distance", self.distance)
        nodes = self.nodes
        if len(nodes) != 3 or not all(
            isinstance(n, int) and not isinstance(n, bool) and 4 <= n <= 400 for n in nodes
        ):
            raise InvalidArgumentError("nodes", "expected three integers in [4, 400]", nodes)
        steps = self.substeps
        if len(steps) != 3 or not all(
            isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 20 for n in steps
        ):
            raise InvalidArgumentError("substeps", "expected three integers in [1, 20]", steps)
        for name in ("push_off_time", "flight_time", "landing_time"):
            lo, hi = getattr(self, name)
            _positive(name, lo)
            _positive(name, hi)
            if lo > hi:
                raise InvalidArgumentError(name, "expected (lower, upper) with lower ≤ upper", (lo, hi))
        for name in (
            "friction",
            "speed_limit",
            "tolerance",
            "max_wall_time",
            "touchdown_speed",
            "stand_height",
            "approach_foot_rate",
        ):
            _positive(name, getattr(self, name))
        for name in (
            "torque_margin",
            "landing_torque_margin",
            "clearance",
            "stand_lean",
            "limit_margin",
            "effort_weight",
            "smoothness_weight",
        ):
            _positive(name, getattr(self, name), allow_zero=True)
        if not (is_real(self.zmp_margin) and 0 <= self.zmp_margin < 0.5):
            raise InvalidArgumentError("zmp_margin", "expected a share in [0, 0.5)", self.zmp_margin)
        if not (isinstance(self.approach_nodes, int) and 0 <= self.approach_nodes < self.nodes[1]):
            raise InvalidArgumentError(
                "approach_nodes", "expected an integer in [0, flight nodes)", self.approach_nodes
            )
        if not (isinstance(self.max_iterations, int) and self.max_iterations > 0):
            raise InvalidArgumentError("max_iterations", "expected a positive integer", self.max_iterations)


def _positive(name: str, value, allow_zero: bool = False) -> None:
    ok = is_real(value) and math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise InvalidArgumentError(
            name, "expected a finite " + ("number ≥ 0" if allow_zero else "positive number"), value
        )
