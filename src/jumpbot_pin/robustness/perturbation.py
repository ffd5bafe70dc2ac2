"""A perturbed world, described as data: how the real robot may differ from the model, and one draw of it.

:class:`Perturbation` is a distribution (frozen, plain figures; a TOML/JSON file or :meth:`realistic`);
:meth:`Perturbation.draw` turns a seed into a :class:`World`, one robot with its figures fixed. The draws
come from ``numpy.random.default_rng(seed)`` in a fixed order, so a seed names a world for ever.

What a world changes, and where (the controller always keeps the nominal model):

- links (:mod:`jumpbot_pin.description.variants`): mass × (1 + σ_m N(0,1)), COG + σ_c N(0,1) m on each
  in-plane axis, inertia × (1 + σ_I N(0,1)); normal draws clipped at ±3 σ;
- motors: the plant's gear efficiency η (the controller converts torque to current with the model's η, so
  the delivered torque is η/η₀ of the command) and supply voltage under load, a fraction of the nominal
  supply (the envelope), joint friction
  (Coulomb c and viscous b: τ ← τ − b ω − c sat(ω/ω_s));
- floor: the friction coefficient μ;
- sensing (:mod:`jumpbot_pin.robustness.hardware`): encoders of ``encoder_counts`` counts per revolution
  on q3 … q6, velocities by differencing them at the sample rate through a first-order filter of
  ``velocity_cutoff`` Hz; the command applied ``delay`` samples late; the sample rate.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from ..checks import is_real
from ..description import JUMPBOT_LINKS, DescriptionChanges
from ..errors import InvalidArgumentError

__all__ = ["SEED_LIMIT", "Perturbation", "World", "check_seed", "sample_seed"]

#: seeds are numpy's 64-bit seeds: 0 ≤ seed < SEED_LIMIT (every seed a study writes is below 2**63)
SEED_LIMIT = 2**64


def check_seed(name: str, value) -> int:
    """``value`` as a seed, 0 ≤ value < :data:`SEED_LIMIT`; else InvalidArgumentError of ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise InvalidArgumentError(name, "expected a non-negative integer", value)
    if value >= SEED_LIMIT:
        raise InvalidArgumentError(name, f"expected a seed below 2**64 = {SEED_LIMIT}, got {value}", value)
    return int(value)


#: the figures that are ranges (low, high), drawn uniformly; low == high is a fixed figure, None: the model's
_RANGES = ("gear_efficiency", "supply_fraction", "coulomb_friction", "viscous_friction", "floor_friction")


def sample_seed(root_seed: int, sample_id: int) -> int:
    """The seed of sample ``sample_id`` of a study seeded ``root_seed``: a 63-bit integer.

    ``SeedSequence(root_seed, spawn_key=(sample_id,))`` — the ``sample_id``-th child of the root's
    ``spawn()`` — so each sample's world is independent and any worker can compute it alone.
    """
    root_seed, sample_id = check_seed("root_seed", root_seed), check_seed("sample_id", sample_id)
    sequence = np.random.SeedSequence(int(root_seed), spawn_key=(int(sample_id),))
    return int(sequence.generate_state(1, np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class World:
    """One robot of a perturbed world: every figure fixed (SI units; None: the model's own figure).

    Attributes:
        seed: the seed it was drawn from (None for a hand-made world).
        changes: the links' mass, COG and inertia changes (:class:`DescriptionChanges`).
        gear_efficiency: the plant's gears' η; supply_fraction: its supply voltage as a fraction of the
            model's (geared motors only).
        coulomb_friction: (3,) N m, viscous_friction: (3,) N m s/rad, at the joints.
        floor_friction: μ of the floor.
        encoder_counts: counts per revolution of q3 … q6 (None: exact angles).
        velocity_cutoff: Hz of the velocity filter (None: exact velocities).
        delay: samples between a measurement and its command's torque.
        control_rate: samples per second.
    """

    seed: int | None = None
    changes: DescriptionChanges = field(default_factory=DescriptionChanges)
    gear_efficiency: float | None = None
    supply_fraction: float | None = None
    coulomb_friction: tuple[float, float, float] = (0.0, 0.0, 0.0)
    viscous_friction: tuple[float, float, float] = (0.0, 0.0, 0.0)
    floor_friction: float | None = None
    encoder_counts: int | None = None
    velocity_cutoff: float | None = None
    delay: int = 0
    control_rate: float = 1000.0

    def figures(self) -> dict[str, float]:
        """The world as flat columns of a study's table (names → floats; NaN for "the model's")."""
        out: dict[str, float] = {}
        for link in JUMPBOT_LINKS:
            out[f"{link}_mass_scale"] = float(self.changes.mass_scale.get(link, 1.0))
            dx, dz = self.changes.com_shift.get(link, (0.0, 0.0))
            out[f"{link}_com_dx_m"], out[f"{link}_com_dz_m"] = float(dx), float(dz)
            out[f"{link}_inertia_scale"] = float(self.changes.inertia_scale.get(link, 1.0))
        nan = float("nan")
        out["gear_efficiency"] = nan if self.gear_efficiency is None else float(self.gear_efficiency)
        out["supply_fraction"] = nan if self.supply_fraction is None else float(self.supply_fraction)
        for j, joint in enumerate(("ankle", "knee", "hip")):
            out[f"{joint}_coulomb_Nm"] = float(self.coulomb_friction[j])
            out[f"{joint}_viscous_Nms"] = float(self.viscous_friction[j])
        out["floor_friction"] = nan if self.floor_friction is None else float(self.floor_friction)
        out["encoder_counts"] = nan if self.encoder_counts is None else float(self.encoder_counts)
        out["velocity_cutoff_Hz"] = nan if self.velocity_cutoff is None else float(self.velocity_cutoff)
        out["delay_samples"] = float(self.delay)
        out["control_rate_Hz"] = float(self.control_rate)
        return out


@dataclass(frozen=True)
class Perturbation:
    """The distribution of the real robot around the model (see the module docstring).

    Attributes:
        mass_sigma: relative σ of every link's mass. com_sigma: σ of every COG coordinate, m.
        inertia_sigma: relative σ of every link's inertia about its COG.
        gear_efficiency, supply_fraction (of the model's supply voltage), coulomb_friction (N m),
            viscous_friction (N m s/rad), floor_friction (μ): (low, high) uniform ranges, or None for the
            model's figure.
        encoder_counts: counts per revolution (None: exact). velocity_cutoff: Hz (None: exact velocities).
        delay: (low, high) samples, an integer drawn uniformly from low … high.
        control_rate: Hz.
    """

    mass_sigma: float = 0.0
    com_sigma: float = 0.0
    inertia_sigma: float = 0.0
    gear_efficiency: tuple[float, float] | None = None
    supply_fraction: tuple[float, float] | None = None
    coulomb_friction: tuple[float, float] | None = None
    viscous_friction: tuple[float, float] | None = None
    floor_friction: tuple[float, float] | None = None
    encoder_counts: int | None = None
    velocity_cutoff: float | None = None
    delay: tuple[int, int] = (0, 0)
    control_rate: float = 1000.0

    def __post_init__(self) -> None:
        for name in ("mass_sigma", "com_sigma", "inertia_sigma"):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value < 0:
                raise InvalidArgumentError(name, "expected a finite σ ≥ 0", value)
        if self.mass_sigma >= 1 / 3 or self.inertia_sigma >= 1 / 3:
            raise InvalidArgumentError("mass_sigma", "relative σ must stay below 1/3 (a mass at -3σ > 0)", 1)
        limits = {
            "gear_efficiency": (0.0, 1.0),
            "supply_fraction": (0.0, 1.5),
            "coulomb_friction": (0.0, math.inf),
            "viscous_friction": (0.0, math.inf),
            "floor_friction": (0.0, math.inf),
        }
        for name in _RANGES:
            value = getattr(self, name)
            if value is None:
                continue
            lo, hi = limits[name]
            ok = (
                isinstance(value, tuple | list)
                and len(value) == 2
                and all(is_real(v) and math.isfinite(v) for v in value)
                and value[0] <= value[1]
                and value[0] >= lo
                and value[1] <= hi
                and (name not in ("gear_efficiency", "supply_fraction") or value[0] > 0)
            )
            if not ok:
                raise InvalidArgumentError(name, f"expected a range (low, high) within [{lo}, {hi}]", value)
            object.__setattr__(self, name, (float(value[0]), float(value[1])))
        counts = self.encoder_counts
        if counts is not None and (isinstance(counts, bool) or not isinstance(counts, int) or counts < 4):
            raise InvalidArgumentError(
                "encoder_counts", "expected an integer ≥ 4 counts per revolution", counts
            )
        cutoff = self.velocity_cutoff
        if cutoff is not None and (not is_real(cutoff) or not math.isfinite(cutoff) or cutoff <= 0):
            raise InvalidArgumentError("velocity_cutoff", "expected a positive frequency, Hz", cutoff)
        delay = self.delay
        if (
            not isinstance(delay, tuple | list)
            or len(delay) != 2
            or not all(isinstance(d, int) and not isinstance(d, bool) and d >= 0 for d in delay)
            or delay[0] > delay[1]
        ):
            raise InvalidArgumentError("delay", "expected (low, high) whole samples, 0 ≤ low ≤ high", delay)
        object.__setattr__(self, "delay", (int(delay[0]), int(delay[1])))
        rate = self.control_rate
        if not is_real(rate) or not math.isfinite(rate) or rate <= 0:
            raise InvalidArgumentError("control_rate", "expected a positive sample rate, Hz", rate)
        if cutoff is not None and cutoff >= rate / 2:
            raise InvalidArgumentError(
                "velocity_cutoff", "must be below half the sample rate (Nyquist)", cutoff
            )

    # -- constructors ----------------------------------------------------------------------------------
    @classmethod
    def realistic(cls) -> Perturbation:
        """The documented "realistic" set (README, "Robustness"; the reason for each figure there).

        Links σ 3 % mass, 3 mm COG, 10 % inertia; η 0.80–0.90 (the model's 0.85); supply 92–100 % of the
        nominal 48 V (44–48 V); Coulomb
        0–0.1 N m and viscous 0–0.002 N m s/rad at each joint; floor μ 0.5–1.0; 16 000 counts per joint
        revolution (a 500-line quadrature encoder on the motor, ×4 ×8); velocity filter 150 Hz; delay 1–2
        samples; 1 kHz.
        """
        return cls(
            mass_sigma=0.03,
            com_sigma=0.003,
            inertia_sigma=0.10,
            gear_efficiency=(0.80, 0.90),
            supply_fraction=(0.92, 1.0),
            coulomb_friction=(0.0, 0.1),
            viscous_friction=(0.0, 0.002),
            floor_friction=(0.5, 1.0),
            encoder_counts=16000,
            velocity_cutoff=150.0,
            delay=(1, 2),
            control_rate=1000.0,
        )

    @classmethod
    def from_dict(cls, data: dict) -> Perturbation:
        """From plain figures (a TOML table or JSON object); unknown names are refused by name."""
        if not isinstance(data, dict):
            raise InvalidArgumentError("perturbation", "expected a table of figures", type(data).__name__)
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InvalidArgumentError(
                "perturbation", f"unknown figure(s) {unknown}; known: {sorted(known)}", 0
            )
        values = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        if values.get("encoder_counts") is not None and isinstance(values["encoder_counts"], float):
            if values["encoder_counts"].is_integer():
                values["encoder_counts"] = int(values["encoder_counts"])
        return cls(**values)

    @classmethod
    def from_file(cls, path: str | Path) -> Perturbation:
        """From a TOML file (``.toml``, figures at the top level or under ``[perturbation]``) or JSON."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise InvalidArgumentError(
                "perturbation", f"cannot read {path} ({exc.strerror})", str(path)
            ) from None
        try:
            data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
        except (ValueError, tomllib.TOMLDecodeError) as exc:
            raise InvalidArgumentError(
                "perturbation", f"{path} is not valid TOML/JSON ({exc})", str(path)
            ) from None
        if "perturbation" in data and isinstance(data["perturbation"], dict):
            data = data["perturbation"]
        try:
            return cls.from_dict(data)
        except InvalidArgumentError as exc:  # name the file and its figure, not an option that does not exist
            raise InvalidArgumentError(
                "perturbation", f"{path}: {exc.argument}: {exc.problem}", exc.value
            ) from None

    def to_dict(self) -> dict:
        """Plain figures (lists for ranges), the inverse of :meth:`from_dict`."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    # -- draws -----------------------------------------------------------------------------------------
    def draw(self, seed: int, *, actuators: str = "re40") -> World:
        """The world of ``seed``: every figure drawn in a fixed order from ``default_rng(seed)``.

        ``actuators="ideal"`` leaves out the motor figures (η, supply) that ideal torque sources lack.
        """
        rng = np.random.default_rng(check_seed("seed", seed))

        def normal(sigma: float) -> float:
            return float(sigma * np.clip(rng.standard_normal(), -3.0, 3.0))

        mass, shift, inertia = {}, {}, {}
        for link in JUMPBOT_LINKS:  # always four draws per link, so a σ of 0 does not shift the others
            m, dx, dz, i = (
                normal(self.mass_sigma),
                normal(self.com_sigma),
                normal(self.com_sigma),
                normal(self.inertia_sigma),
            )
            if self.mass_sigma:
                mass[link] = 1.0 + m
            if self.com_sigma:
                shift[link] = (dx, dz)
            if self.inertia_sigma:
                inertia[link] = 1.0 + i

        def uniform(name: str, size: int | None = None):
            lo_hi = getattr(self, name)
            u = rng.uniform(0.0, 1.0, size)  # always drawn, for a fixed order
            if lo_hi is None:
                return None
            lo, hi = lo_hi
            return lo + (hi - lo) * u

        efficiency = uniform("gear_efficiency")
        voltage = uniform("supply_fraction")
        coulomb = uniform("coulomb_friction", 3)
        viscous = uniform("viscous_friction", 3)
        floor = uniform("floor_friction")
        delay = int(rng.integers(self.delay[0], self.delay[1] + 1))
        geared = actuators != "ideal"
        return World(
            seed=int(seed),
            changes=DescriptionChanges(mass_scale=mass, com_shift=shift, inertia_scale=inertia),
            gear_efficiency=float(efficiency) if efficiency is not None and geared else None,
            supply_fraction=float(voltage) if voltage is not None and geared else None,
            coulomb_friction=tuple(float(c) for c in coulomb) if coulomb is not None else (0.0, 0.0, 0.0),
            viscous_friction=tuple(float(c) for c in viscous) if viscous is not None else (0.0, 0.0, 0.0),
            floor_friction=float(floor) if floor is not None else None,
            encoder_counts=self.encoder_counts,
            velocity_cutoff=self.velocity_cutoff,
            delay=delay,
            control_rate=float(self.control_rate),
        )
