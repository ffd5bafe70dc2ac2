"""Design sweeps: a grid of designs, each judged by its largest feasible jump and its success rate.

A sweep is ``NAME=LOW:HIGH:N`` axes over :data:`~jumpbot_pin.robustness.design.DESIGN_PARAMETERS` (N
evenly spaced values, both ends included); every point of their product is a cell, the cell's id its index
in C order. :func:`run_cell` — the task a study sends to its workers — builds the cell's robot and measures

- ``largest_height_m``: the largest jump of the quintic push-off family within the motors' envelope
  (:func:`~jumpbot_pin.planning.feasibility.largest_feasible_height`, searched up to ``max_height``);
- at the sweep's target height, when feasible: the unperturbed jump (``nominal_success``,
  ``nominal_height_m``) and, with ``samples`` > 0, the success rate of that many perturbed trials (the
  same seeds in every cell: common random numbers, so cells differ by their design, not by their luck).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..checks import is_real
from ..errors import InvalidArgumentError, JumpbotError
from ..planning.feasibility import largest_feasible_height
from ..planning.target import JumpTarget
from .design import DESIGN_PARAMETERS, Design, design_robot
from .engine import MAX_TRIALS
from .perturbation import World
from .summary import study_summary
from .trial import TrialSpec, run_trial, run_world

__all__ = ["MAX_AXIS_VALUES", "MAX_CELLS", "SweepAxis", "SweepSpec", "grid_values", "parse_axis", "run_cell"]

#: the most values on one axis (a 1000-point line is already finer than any design choice)
MAX_AXIS_VALUES = 1000
#: the most cells in a sweep (100,000 designs at ~1 s each is a day on two cores; more is a typo: six
#: 1000-point axes would be 10**18 cells)
MAX_CELLS = 100_000


@dataclass(frozen=True)
class SweepAxis:
    """One axis: ``name`` (a design parameter) over ``values`` (floats, SI units)."""

    name: str
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.name not in DESIGN_PARAMETERS:
            raise InvalidArgumentError(
                "axis", f"unknown design parameter; known: {sorted(DESIGN_PARAMETERS)}", self.name
            )
        if len(self.values) > MAX_AXIS_VALUES:
            raise InvalidArgumentError(
                self.name,
                f"at most {MAX_AXIS_VALUES} values on an axis, got {len(self.values)}",
                len(self.values),
            )
        if not self.values or not all(is_real(v) and math.isfinite(v) and v > 0 for v in self.values):
            raise InvalidArgumentError(self.name, "expected positive finite values", self.values)
        object.__setattr__(self, "values", tuple(float(v) for v in self.values))


def parse_axis(text: str) -> SweepAxis:
    """``NAME=LOW:HIGH:N`` (N ≥ 1 evenly spaced values) or ``NAME=V1,V2,…`` → :class:`SweepAxis`."""
    name, sep, spec = text.partition("=")
    if not sep or not name:
        raise InvalidArgumentError("axis", "expected NAME=LOW:HIGH:N or NAME=V1,V2,...", text)
    try:
        if ":" in spec:
            low, high, n = spec.split(":")
            count = int(n)
            if count < 1 or count > MAX_AXIS_VALUES:
                raise ValueError
            low, high = float(low), float(high)
            if not (math.isfinite(low) and math.isfinite(high) and math.isfinite(high - low)):
                raise ValueError
            values = tuple(np.linspace(low, high, count)) if count > 1 else (low,)
        else:
            if spec.count(",") >= MAX_AXIS_VALUES:  # before the list is built
                raise ValueError
            values = tuple(float(v) for v in spec.split(","))
        if not all(math.isfinite(v) for v in values):  # (1e309 reads as inf; linspace of it warns)
            raise ValueError
    except ValueError:
        raise InvalidArgumentError(
            name,
            f"expected LOW:HIGH:N (N a whole number 1-{MAX_AXIS_VALUES}) or V1,V2,... "
            f"(at most {MAX_AXIS_VALUES} values, finite numbers)",
            spec[:100],
        ) from None
    return SweepAxis(name.strip(), values)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: its axes and what each cell measures.

    Attributes:
        axes: the grid (at least one axis, distinct names). height: the target jump, m.
        samples: perturbed trials per cell (0: none). trial: the trials' spec (perturbation, controller,
            seeds; its ``design`` is replaced by each cell's). max_height: the search bound of the largest
            feasible jump, m.
    """

    axes: tuple[SweepAxis, ...]
    height: float = 0.10
    samples: int = 0
    trial: TrialSpec = field(default_factory=TrialSpec)
    max_height: float = 0.40

    def __post_init__(self) -> None:
        names = [a.name for a in self.axes]
        if not names or len(set(names)) != len(names):
            raise InvalidArgumentError("axes", "expected at least one axis and no name twice", names)
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 0:
            raise InvalidArgumentError("samples", "expected a whole number ≥ 0", self.samples)
        if self.cells > MAX_CELLS:
            raise InvalidArgumentError(
                "axes",
                f"at most {MAX_CELLS:,} cells in a sweep, got {self.cells:,} (shape {self.shape})",
                self.cells,
            )
        if self.cells * self.samples > MAX_TRIALS:
            raise InvalidArgumentError(
                "samples",
                f"at most {MAX_TRIALS:,} perturbed trials in a sweep, "
                f"got {self.cells:,} cells × {self.samples:,}",
                self.samples,
            )
        for name in ("height", "max_height"):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value <= 0:
                raise InvalidArgumentError(name, "expected a finite positive height, m", value)

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid's shape (one length per axis)."""
        return tuple(len(a.values) for a in self.axes)

    @property
    def cells(self) -> int:
        """How many cells."""
        return math.prod(self.shape)

    def design(self, cell: int) -> Design:
        """The design of cell ``cell`` (C order)."""
        if not 0 <= cell < self.cells:
            raise InvalidArgumentError("cell", f"expected 0 ≤ cell < {self.cells}", cell)
        index = np.unravel_index(cell, self.shape)
        return Design(**{a.name: a.values[k] for a, k in zip(self.axes, index, strict=True)})

    def to_dict(self) -> dict:
        """Plain data (what crosses to the workers)."""
        return {
            "axes": [[a.name, list(a.values)] for a in self.axes],
            "height": self.height,
            "samples": self.samples,
            "trial": self.trial.to_dict(),
            "max_height": self.max_height,
        }

    @classmethod
    def from_dict(cls, data: dict) -> SweepSpec:
        """The inverse of :meth:`to_dict`."""
        return cls(
            axes=tuple(SweepAxis(name, tuple(values)) for name, values in data["axes"]),
            height=data["height"],
            samples=data["samples"],
            trial=TrialSpec.from_dict(data["trial"]),
            max_height=data["max_height"],
        )


def run_cell(spec: dict, cell: int) -> dict:
    """Cell ``cell`` of the sweep ``spec`` (a :meth:`SweepSpec.to_dict`): its row (see the module docstring).

    A design that is not a valid robot, or whose jumps fail to simulate, is a row with its ``error``.
    """
    sweep = SweepSpec.from_dict(spec)
    design = sweep.design(cell)
    row: dict = {"sample_id": int(cell)}
    row.update({name: float(getattr(design, name)) for name in (a.name for a in sweep.axes)})
    nan = float("nan")
    row.update(
        largest_height_m=nan,
        feasible=False,
        nominal_success=False,
        nominal_height_m=nan,
        success_rate=nan,
        mean_height_m=nan,
        peak_current_A=nan,
        error="",
    )
    trial = replace(sweep.trial, height=sweep.height, design=design)
    try:
        robot = design_robot(design, trial.actuators)
        largest = largest_feasible_height(robot, JumpTarget(height=sweep.max_height))
        row["largest_height_m"] = 0.0 if largest is None else float(largest)
        row["feasible"] = largest is not None and largest >= sweep.height
        if row["feasible"]:
            nominal = run_world(World(), trial).summary
            row["nominal_success"] = bool(nominal["landed"])
            row["nominal_height_m"] = float(nominal["jump_height_m"] or nan)
            if sweep.samples:  # the study's trials 0 … K−1 of this design: the same seeds in every cell
                spec = trial.to_dict()
                s = study_summary([run_trial(spec, k) for k in range(sweep.samples)])
                row["success_rate"] = s["success_rate"]
                row["mean_height_m"] = s["jump_height_m"].get("mean", nan)
                row["peak_current_A"] = s["peak_current_A"].get("max", nan)
    except JumpbotError as exc:
        row["error"] = f"{type(exc).__name__}: {exc}"[:300]
    return row


def grid_values(rows: list[dict], sweep: SweepSpec, column: str) -> np.ndarray:
    """The ``column`` of a sweep's rows as an array of the grid's shape (NaN where a cell is missing)."""
    out = np.full(sweep.cells, np.nan)
    for row in rows:
        value = row.get(column)
        out[int(row["sample_id"])] = float(value) if value is not None else np.nan
    return out.reshape(sweep.shape)
