"""How the cost of the dynamic model grows with the number of degrees of freedom (part C).

Two views, both as log-log slopes p of time ∝ nᵖ (1 is linear, 2 quadratic, 3 cubic):

1. Every tool of :mod:`benchmarks.fig3` on the planar chains n = 2..10 (the same run's figures when Fig. 3
   was measured just before in this process, else measured afresh).
2. Bare Pinocchio ``crba`` / ``rnea`` / ``aba`` on (a) the planar chain up to 64 links and (b) legged robots
   of example-robot-data, floating base (free-flyer root joint): bolt, solo8, solo12, talos_legs (Talos
   with everything but the legs locked), talos_reduced, talos_full_v2, against nv.

Before timing, each robot passes a consistency check between algorithms: aba(q, v, τ) equals
H⁻¹ (τ − nle) from crba and nonLinearEffects, and rnea(q, v, aba(q, v, τ)) returns τ, to 1e-9 relative.
"""

from __future__ import annotations

import json
import sysconfig
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import environment, environment_line
from . import fig3 as _fig3
from .chains import chain_model
from .fig3 import FUNCTIONS, TOLERANCE, finish_figure, time_interleaved

__all__ = ["ROBOTS", "RobotCase", "GrowthRecord", "fit_slope", "load_robot", "measure_pinocchio", "main"]

PIN_FUNCTIONS = {"mass_matrix": "crba", "inverse_dynamics": "rnea", "forward_dynamics": "aba"}


@dataclass(frozen=True)
class RobotCase:
    """A robot of example-robot-data: URDF path below ``robots/``, and the joints to keep (None: all)."""

    name: str
    urdf: str
    keep: str | None = None  # keep only joints whose name contains this (others locked at neutral)


ROBOTS = (
    RobotCase("bolt", "bolt_description/robots/bolt.urdf"),
    RobotCase("solo8", "solo_description/robots/solo.urdf"),
    RobotCase("solo12", "solo_description/robots/solo12.urdf"),
    RobotCase("talos_legs", "talos_data/robots/talos_reduced.urdf", keep="leg_"),
    RobotCase("talos_reduced", "talos_data/robots/talos_reduced.urdf"),
    RobotCase("talos_full_v2", "talos_data/robots/talos_full_v2.urdf"),
)
CHAIN_NS = (2, 4, 8, 16, 32, 64)
DEFAULT_OUT = Path(__file__).resolve().parent


@dataclass(frozen=True)
class GrowthRecord:
    """Median cost per call (s) of one Pinocchio algorithm on one model with nv velocities."""

    family: str
    model: str
    nv: int
    function: str
    seconds: float


def robots_root() -> Path:
    """example-robot-data's ``robots`` folder inside the environment's cmeel prefix."""
    return Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"


def load_robot(case: RobotCase) -> pin.Model:
    """Pinocchio model of ``case`` with a free-flyer root joint (reduced to the kept joints if any)."""
    path = robots_root() / case.urdf
    if not path.is_file():
        raise FileNotFoundError(f"{case.name}: no URDF at {path} (is example-robot-data installed?)")
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    if case.keep is not None:
        lock = [
            j for j in range(2, model.njoints) if case.keep not in model.names[j]
        ]  # joint 1 is the free flyer
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
    return model


def random_robot_state(model: pin.Model, rng: np.random.Generator):
    """(q, v, τ): q = neutral ⊕ small random displacement (unit quaternion kept), v and τ uniform."""
    q = pin.integrate(model, pin.neutral(model), rng.uniform(-0.5, 0.5, model.nv))
    return q, rng.uniform(-1.0, 1.0, model.nv), rng.uniform(-5.0, 5.0, model.nv)


def check_robot(model: pin.Model, rng: np.random.Generator, name: str, states: int = 3) -> float:
    """aba against crba + nonLinearEffects and against rnea; raise :class:`fig3.AgreementError`.

    Returns:
        the largest relative deviation.
    """
    data = model.createData()
    worst = 0.0
    for _ in range(states):
        q, v, tau = random_robot_state(model, rng)
        acc = np.array(pin.aba(model, data, q, v, tau))
        mass = np.array(pin.crba(model, data, q))
        nle = np.array(pin.nonLinearEffects(model, data, q, v))
        pairs = (
            ("aba vs crba+nle", acc, np.linalg.solve(mass, tau - nle)),
            ("rnea(aba) vs tau", np.array(pin.rnea(model, data, q, v, acc)), tau),
        )
        for label, value, ref in pairs:
            error = float(np.max(np.abs(value - ref))) / max(1.0, float(np.max(np.abs(ref))))
            if not error <= TOLERANCE:
                raise _fig3.AgreementError(name, label, model.nv, value, ref)
            worst = max(worst, error)
    return worst


def measure_pinocchio(
    models: Sequence[tuple[str, str, pin.Model]], runs: int, target: float, seed: int = 1
) -> list[GrowthRecord]:
    """Time crba, rnea and aba on each (family, name, model), all interleaved in one set of runs."""
    rng = np.random.default_rng(seed)
    calls = {}
    nvs = {}
    for family, name, model in models:
        data = model.createData()
        q, v, tau = random_robot_state(model, rng)
        nvs[name] = (family, model.nv)
        calls[(name, "mass_matrix")] = lambda m=model, d=data, q=q: pin.crba(m, d, q)
        calls[(name, "inverse_dynamics")] = lambda m=model, d=data, q=q, v=v, a=tau: pin.rnea(m, d, q, v, a)
        calls[(name, "forward_dynamics")] = lambda m=model, d=data, q=q, v=v, t=tau: pin.aba(m, d, q, v, t)
    timed = time_interleaved(calls, runs, target, seed=seed)
    return [
        GrowthRecord(nvs[name][0], name, nvs[name][1], function, med)
        for (name, function), (med, _, _, _) in timed.items()
    ]


def fit_slope(nv: Sequence[float], seconds: Sequence[float]) -> float:
    """Least-squares slope of log(seconds) against log(nv); NaN with fewer than two distinct nv."""
    x, y = np.log(np.asarray(nv, dtype=float)), np.log(np.asarray(seconds, dtype=float))
    if len(set(x.tolist())) < 2:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def _fig3_slopes(result) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for tool in _fig3._tools_in(result.records):
        out[tool] = {}
        for function in FUNCTIONS:
            ns, secs = _fig3._series(result.records, tool, function)
            out[tool][function] = fit_slope(ns, secs)
    return out


def _family_slopes(records: Sequence[GrowthRecord]) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for family in sorted({r.family for r in records}):
        out[family] = {}
        for function in FUNCTIONS:
            rows = [r for r in records if r.family == family and r.function == function]
            out[family][function] = fit_slope([r.nv for r in rows], [r.seconds for r in rows])
    return out


def markdown_tables(chain_slopes, records, family_slopes) -> str:
    """Slopes of the Fig. 3 tools, Pinocchio's times on the robots and long chains, and their slopes."""
    head = "| | " + " | ".join(f"{f} ({PIN_FUNCTIONS[f]})" for f in FUNCTIONS) + " |"
    rule = "|---|" + "---:|" * len(FUNCTIONS)
    lines = [
        "Log-log slope of cost vs DOF, planar chains of Fig. 3:",
        "",
        head.replace(" (crba)", "").replace(" (rnea)", "").replace(" (aba)", ""),
        rule,
    ]
    for tool, slopes in chain_slopes.items():
        lines.append(f"| {tool} | " + " | ".join(f"{slopes[f]:.2f}" for f in FUNCTIONS) + " |")
    lines += [
        "",
        "Bare Pinocchio, µs per call (median) vs nv:",
        "",
        "| model | nv | " + " | ".join(PIN_FUNCTIONS[f] for f in FUNCTIONS) + " |",
        "|---|---:|" + "---:|" * len(FUNCTIONS),
    ]
    by = {(r.model, r.function): r for r in records}
    models = sorted({(r.family, r.nv, r.model) for r in records})
    for _family, nv, model in models:
        cells = [f"{by[(model, f)].seconds * 1e6:.3g}" for f in FUNCTIONS]
        lines.append(f"| {model} | {nv} | " + " | ".join(cells) + " |")
    lines += ["", "Log-log slope vs nv, bare Pinocchio:", "", head, rule]
    for family, slopes in family_slopes.items():
        lines.append(f"| {family} | " + " | ".join(f"{slopes[f]:.2f}" for f in FUNCTIONS) + " |")
    return "\n".join(lines)


def plot(records: Sequence[GrowthRecord], path: Path, title_suffix: str = "") -> Path:
    """Log-log cost vs nv of crba, rnea, aba on chains and robots."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    for ax, function in zip(axes, FUNCTIONS, strict=True):
        for family, style in (("planar chain", "o-"), ("robots", "s")):
            rows = sorted(
                (r.nv, r.seconds, r.model) for r in records if r.family == family and r.function == function
            )
            if not rows:
                continue
            ax.loglog([r[0] for r in rows], [r[1] * 1e6 for r in rows], style, label=family)
            if family == "robots":
                for nv, sec, name in rows:
                    ax.annotate(name, (nv, sec * 1e6), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set_title(f"{PIN_FUNCTIONS[function]} ({function.replace('_', ' ')})")
        ax.set_xlabel("nv")
        ax.set_xticks([2, 4, 8, 16, 32, 64])
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    return finish_figure(
        fig, axes, "Growth of bare Pinocchio's cost with the number of DOF" + title_suffix, path
    )


def main(quick: bool = False, out_dir: Path | str | None = None) -> dict:
    """Run part C: slopes of the Fig. 3 tools, then Pinocchio on long chains and robots; write growth.*."""
    if out_dir is None:
        out_dir = DEFAULT_OUT if not quick else Path("out") / "benchmarks-quick"
    out_dir = Path(out_dir)
    ns_fig3 = (2, 3) if quick else tuple(range(2, 11))
    result = _fig3.last_records()
    if result is None or sorted({r.n for r in result.records}) != list(ns_fig3):
        print("growth: measuring the Fig. 3 chains first")
        result = _fig3.measure(ns_fig3, runs=3 if quick else 31, target=2e-4 if quick else 1e-3)
    chain_slopes = _fig3_slopes(result)

    rng = np.random.default_rng(7)
    cases = ROBOTS[:1] if quick else ROBOTS
    chain_ns = (2, 4) if quick else CHAIN_NS
    models = [("planar chain", f"chain_{n}", chain_model(n)) for n in chain_ns]
    skipped = []
    worst = 0.0
    for case in cases:
        try:
            model = load_robot(case)
        except (FileNotFoundError, ValueError, RuntimeError) as exc:
            skipped.append(f"{case.name}: {exc}")
            continue
        worst = max(worst, check_robot(model, rng, case.name))
        models.append(("robots", case.name, model))
    for _, name, model in models[: len(chain_ns)]:
        worst = max(worst, check_robot(model, rng, name))
    runs, target = (3, 2e-4) if quick else (31, 1e-3)
    records = measure_pinocchio(models, runs, target)
    family_slopes = _family_slopes(records)

    print(
        f"Growth with DOF: {len(models)} models, {runs} interleaved runs; aba/crba/rnea consistent "
        f"(largest relative deviation {worst:.1e})"
    )
    for note in skipped:
        print(f"  skipped: {note}")
    print()
    print(markdown_tables(chain_slopes, records, family_slopes))
    print()
    print(environment_line())
    png = plot(records, out_dir / "growth.png", title_suffix=f"\n{environment_line()}")
    payload = {
        "environment": environment(),
        "fig3_slopes": chain_slopes,
        "pinocchio_records": [asdict(r) for r in records],
        "pinocchio_slopes": family_slopes,
        "skipped": skipped,
    }
    js = out_dir / "growth.json"
    js.write_text(json.dumps(payload, indent=1), encoding="utf-8")
    print(f"wrote {png} and {js}")
    return payload
