"""One Monte Carlo trial: the nominal plan and controller on one drawn robot, as a row of plain figures.

:func:`run_trial` is the task a study sends to its workers: a pure function of (the study's
:class:`TrialSpec` as a dict, the sample's id) → a flat dict of floats, ints, bools and strings, so only
plain data crosses a process boundary and the same id gives the same row on any worker. The nominal robot
and its plan are built once per process (cached); the plant of each trial is the nominal description with
the world's changes (:func:`~jumpbot_pin.description.vary_description`).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import asdict, dataclass, field

from ..checks import is_real
from ..control.jump_controller import JumpController
from ..description import vary_description
from ..dynamics.jumpbot import Jumpbot, load
from ..errors import InvalidArgumentError, JumpbotError
from ..jump.run import JumpOutcome, run_jump
from ..motors import ACTUATOR_KINDS
from ..planning.feasibility import plan_push_off
from ..planning.target import JumpTarget
from .design import Design, design_robot
from .hardware import HardwareLoop
from .perturbation import Perturbation, World, sample_seed

__all__ = ["CONTROLLERS", "TrialSpec", "controller_class", "perturbed_robot", "run_trial", "run_world"]

#: the jump controllers a study can compare: the paper's joint-space law and the robust one
CONTROLLERS = ("paper", "robust")


def controller_class(name: str) -> type[JumpController]:
    """The controller class of a name in :data:`CONTROLLERS`."""
    if name == "paper":
        return JumpController
    if name == "robust":
        from ..control.robust_jump import RobustJumpController

        return RobustJumpController
    raise InvalidArgumentError("controller", f"expected one of {list(CONTROLLERS)}", name)


@dataclass(frozen=True)
class TrialSpec:
    """What every trial of a study shares.

    Attributes:
        perturbation: the distribution of the robots (:class:`Perturbation`).
        height: the jump's target height, m. controller: "paper" or "robust". actuators: "re40" or "ideal".
        root_seed: the study's seed (sample i draws from sample_seed(root_seed, i)).
        t_final: simulated time, s. max_wall_time: a trial's wall-clock bound, s (a slower one is a failure).
        design: the robot the controller knows and the perturbations are drawn around (:class:`Design`).
    """

    perturbation: Perturbation = field(default_factory=Perturbation.realistic)
    height: float = 0.10
    controller: str = "robust"
    actuators: str = "re40"
    root_seed: int = 2026
    t_final: float = 2.0
    max_wall_time: float = 60.0
    design: Design = field(default_factory=Design)

    def __post_init__(self) -> None:
        controller_class(self.controller)
        if self.actuators not in ACTUATOR_KINDS:
            raise InvalidArgumentError("actuators", f"expected one of {list(ACTUATOR_KINDS)}", self.actuators)
        for name in ("height", "t_final", "max_wall_time"):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value <= 0:
                raise InvalidArgumentError(name, "expected a finite positive number", value)
        sample_seed(self.root_seed, 0)  # checks the root seed

    def to_dict(self) -> dict:
        """Plain data (what crosses to the workers)."""
        out = asdict(self)
        out["perturbation"] = self.perturbation.to_dict()
        out["design"] = self.design.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> TrialSpec:
        """The inverse of :meth:`to_dict`."""
        data = dict(data)
        data["perturbation"] = Perturbation.from_dict(data.get("perturbation", {}))
        data["design"] = Design.from_dict(data.get("design", {}))
        return cls(**data)


def nominal_robot(actuators: str, design: Design = Design()) -> Jumpbot:  # noqa: B008 - frozen
    """The model the controller believes (cached per process)."""
    return design_robot(design, actuators)


@functools.lru_cache(maxsize=256)
def nominal_plan(actuators: str, height: float, design: Design = Design()):  # noqa: B008 - frozen
    """The push-off of the nominal robot (cached per process)."""
    return plan_push_off(nominal_robot(actuators, design), JumpTarget(height=height))


def perturbed_robot(world: World, actuators: str = "re40", design: Design = Design()) -> Jumpbot:  # noqa: B008
    """The plant of ``world``: the nominal description with its link changes, its motors' η and supply."""
    nominal = nominal_robot(actuators, design)
    description = vary_description(nominal.description, world.changes)
    kwargs = {}
    if actuators != "ideal":
        supply = None
        if world.supply_fraction is not None:
            supply = world.supply_fraction * nominal.actuators.parameters[0].supply_voltage
        kwargs = {"gear_efficiency": world.gear_efficiency, "supply_voltage": supply}
    if description is nominal.description and not any(v is not None for v in kwargs.values()):
        return nominal
    return load(description.xml, actuators=actuators, **kwargs)


def run_world(world: World, spec: TrialSpec) -> JumpOutcome:
    """The spec's jump on the robot of ``world`` (the nominal plan and controller, the world's plant).

    Raises:
        JumpbotError: the simulation failed (e.g. it took longer than ``spec.max_wall_time``).
    """
    nominal = nominal_robot(spec.actuators, spec.design)
    plant = perturbed_robot(world, spec.actuators, spec.design)
    efficiency = None
    if spec.actuators != "ideal":
        efficiency = nominal.actuators.parameters[0].gear_efficiency
    floor = 0.8 if world.floor_friction is None else world.floor_friction
    return run_jump(
        nominal,
        JumpTarget(height=spec.height),
        plan=nominal_plan(spec.actuators, spec.height, spec.design),
        plant=plant,
        interface=lambda controller: HardwareLoop(controller, world, efficiency),
        controller_type=controller_class(spec.controller),
        control_rate=world.control_rate,
        friction_coefficient=floor,
        t_final=spec.t_final,
        max_wall_time=spec.max_wall_time,
    )


#: the figures of a trial's outcome, in the table's order (see :func:`run_trial`)
OUTCOME_COLUMNS = (
    "success",
    "fell",
    "finish",
    "jump_height_m",
    "height_error_m",
    "peak_current_A",
    "peak_torque_Nm",
    "zmp_margin_m",
    "com_drift_x_m",
    "torque_limit_hits",
    "liftoff_time_s",
    "touchdown_time_s",
    "error",
)


def _outcome(outcome: JumpOutcome | None, height: float, error: str) -> dict:
    nan = float("nan")
    if outcome is None:
        return dict.fromkeys(OUTCOME_COLUMNS, nan) | {
            "success": False,
            "fell": False,
            "finish": "",
            "torque_limit_hits": -1,
            "error": error,
        }
    s = outcome.summary
    motors = s.get("motors") or {}
    currents = (motors.get("peak_current_A") or {}).values()
    jump = s.get("jump_height_m")

    def number(value) -> float:
        return nan if value is None else float(value)

    return {
        "success": bool(s["landed"]),
        "fell": bool(s["fell"]),
        "finish": str(s.get("final_phase") or ""),
        "jump_height_m": number(jump),
        "height_error_m": nan if jump is None else float(jump) - height,
        "peak_current_A": float(max(currents)) if currents else nan,
        "peak_torque_Nm": float(max(s["peak_torque_Nm"].values())),
        "zmp_margin_m": number(s.get("zmp_margin_m")),
        "com_drift_x_m": number(s.get("com_drift_x_m")),
        "torque_limit_hits": int(s["torque_limit_hits"]),
        "liftoff_time_s": number(s.get("liftoff_time_s")),
        "touchdown_time_s": number(s.get("touchdown_time_s")),
        "error": "",
    }


def run_trial(spec: dict, sample_id: int) -> dict:
    """Trial ``sample_id`` of the study ``spec`` (a :meth:`TrialSpec.to_dict`): its row.

    The row: ``sample_id``, ``seed`` (replays it: ``jumpbot jump --replay SEED``), ``controller``, the
    world's figures (:meth:`World.figures`), the outcome (``success`` = landed and standing: the jump's
    ``landed``; ``fell``, ``finish``, ``jump_height_m``, ``height_error_m``, ``peak_current_A``,
    ``peak_torque_Nm``, ``zmp_margin_m``, ``com_drift_x_m`` (the COG's horizontal travel),
    ``torque_limit_hits``, lift-off and touchdown times, ``error``: why a simulation failed) and
    ``wall_time_s`` (not deterministic). A failed simulation is a failed trial, not an error.
    """
    trial = TrialSpec.from_dict(spec)
    seed = sample_seed(trial.root_seed, sample_id)
    world = trial.perturbation.draw(seed, actuators=trial.actuators)
    start = time.perf_counter()
    try:
        outcome, error = run_world(world, trial), ""
    except JumpbotError as exc:
        outcome, error = None, f"{type(exc).__name__}: {exc}"[:300]
    row = {"sample_id": int(sample_id), "seed": seed, "controller": trial.controller}
    row.update(world.figures())
    row.update(_outcome(outcome, trial.height, error))
    row["wall_time_s"] = time.perf_counter() - start
    return row
