"""``jumpbot robustness`` and ``jumpbot sweep``: Monte Carlo studies and design sweeps on Dask.

Both run their trials through :func:`~jumpbot_pin.robustness.engine.run_study` — a LocalCluster of worker
processes by default, ``--scheduler tcp://HOST:PORT`` for an existing Dask cluster, ``--workers 0`` in this
process — with the rows streamed to Parquet parts in the output folder, so ``--resume`` finishes an
interrupted study. Heavy imports (Dask, pyarrow, matplotlib) happen only when a command runs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["add_robustness_parsers", "run_robustness", "run_sweep", "replay_trial"]

#: the controllers a study compares (``robustness.trial.CONTROLLERS``; not imported: ``--help`` stays fast)
CONTROLLER_CHOICES = ("paper", "robust")


def whole_number(what: str = "a whole number"):
    """An argparse type: an int >= 0, the error naming ``what`` ("a seed", …)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < 0:
            raise argparse.ArgumentTypeError(f"expected {what} >= 0, got {text}")
        return value

    return parse


_whole = whole_number()


def _add_engine_arguments(p) -> None:
    engine = p.add_mutually_exclusive_group()
    engine.add_argument(
        "--workers",
        type=_whole,
        default=None,
        help="Dask LocalCluster worker processes on this machine (default: one per core; 0: no Dask, "
        "in this process)",
    )
    engine.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on an existing Dask cluster, e.g. tcp://HOST:8786 (its workers need jumpbot-pin installed)",
    )
    p.add_argument(
        "--resume", action="store_true", help="finish an interrupted study in --out (same options)"
    )
    p.add_argument("--seed", type=_whole, default=2026, help="the study's root seed (default 2026)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar; print only the output folder")


def add_robustness_parsers(sub, positive) -> None:
    """The ``robustness`` and ``sweep`` subcommands."""
    p = sub.add_parser(
        "robustness",
        help="Monte Carlo: the jump on many perturbed robots (Dask), success rate and worst cases",
        description="Simulate the jump on --samples robots drawn from a perturbation (link masses, COGs and "
        "inertias, gear efficiency, supply, joint friction, floor friction, encoders, velocity filter, "
        "delay; the controller keeps the nominal model) and report the success rate (landed and standing), "
        "the distributions of height error, peak current and ZMP margin, and the worst cases with the seed "
        "that replays each (jumpbot jump --replay SEED).",
    )
    p.add_argument("--samples", type=_whole, default=100, help="trials per controller (default 100)")
    p.add_argument("--height", type=positive, default=0.10, help="target jump height, m (default 0.10)")
    p.add_argument(
        "--perturbation",
        type=Path,
        default=None,
        help="TOML/JSON file of the perturbation's figures (default: the documented realistic set)",
    )
    p.add_argument(
        "--controller",
        choices=(*CONTROLLER_CHOICES, "both"),
        default="both",
        help="the paper's joint-space law, the robust one, or both side by side on the same robots "
        "(default both)",
    )
    p.add_argument("--actuator", choices=("re40", "ideal"), default="re40", help="motor model (default re40)")
    p.add_argument(
        "--t-final",
        type=positive,
        default=2.0,
        help="simulated time per trial, s (default 2.0; a success needs the robot at rest at the end)",
    )
    p.add_argument(
        "--out", type=Path, default=Path("out/robustness"), help="output folder (default out/robustness)"
    )
    _add_engine_arguments(p)

    s = sub.add_parser(
        "sweep",
        help="design sweep (Dask): largest feasible jump and success rate over a grid, as heat maps",
        description="Sweep design parameters over a grid, e.g. jumpbot sweep gear_ratio=6:12:7 "
        "trunk_mass=1.5:2.5:5, and measure in every cell the largest feasible jump height (quintic push-off "
        "within the motors' envelope) and, at --height, the unperturbed jump and (--samples K) the success "
        "rate of K perturbed robots. Parameters: gear_ratio, supply_voltage (V), trunk_mass (kg), "
        "shank_length, thigh_length, trunk_length (m).",
    )
    s.add_argument("axes", nargs="+", metavar="NAME=LOW:HIGH:N", help="grid axes (N values, ends included)")
    s.add_argument("--height", type=positive, default=0.10, help="target jump height, m (default 0.10)")
    s.add_argument("--samples", type=_whole, default=0, help="perturbed trials per cell (default 0)")
    s.add_argument(
        "--perturbation", type=Path, default=None, help="TOML/JSON perturbation (default realistic)"
    )
    s.add_argument("--controller", choices=CONTROLLER_CHOICES, default="robust", help="default robust")
    s.add_argument("--actuator", choices=("re40", "ideal"), default="re40", help="motor model (default re40)")
    s.add_argument("--out", type=Path, default=Path("out/sweep"), help="output folder (default out/sweep)")
    _add_engine_arguments(s)


def _perturbation(path: Path | None):
    from .robustness import Perturbation

    return Perturbation.realistic() if path is None else Perturbation.from_file(path)


def _prepare_out(out: Path, resume: bool) -> None:
    from .errors import InvalidArgumentError

    if out.exists() and not out.is_dir():
        raise InvalidArgumentError("out", "is a file, not a folder", str(out))
    if out.exists() and any(out.iterdir()) and not resume:
        raise InvalidArgumentError(
            "out", f"{out} is not empty: --resume to finish its study, or a new folder", str(out)
        )


def run_robustness(args) -> int:
    """The ``robustness`` command."""
    from .robustness import TrialSpec, run_trial
    from .robustness.engine import run_study
    from .robustness.summary import study_summary, worst_cases

    if args.samples < 1:
        from .errors import InvalidArgumentError

        raise InvalidArgumentError("samples", "expected at least 1 trial", args.samples)
    out: Path = args.out
    _prepare_out(out, args.resume)
    perturbation = _perturbation(args.perturbation)
    controllers = CONTROLLER_CHOICES if args.controller == "both" else (args.controller,)
    report: dict = {
        "samples": args.samples,
        "height_m": args.height,
        "seed": args.seed,
        "actuators": args.actuator,
    }
    report["perturbation"] = perturbation.to_dict()
    tables = {}
    for name in controllers:
        spec = TrialSpec(
            perturbation=perturbation,
            height=args.height,
            controller=name,
            actuators=args.actuator,
            root_seed=args.seed,
            t_final=args.t_final,
        )
        run = run_study(
            run_trial,
            spec.to_dict(),
            range(args.samples),
            out / name,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=not args.quiet,
        )
        tables[name] = run.rows
        worst = worst_cases(run.rows)
        for case in worst:
            case["replay"] = _replay_command(case["seed"], name, args)
        report[name] = {
            "summary": study_summary(run.rows),
            "worst_cases": worst,
            "ran": run.ran,
            "wall_time_s": run.wall_time,
            "workers": run.workers,
            "trials_per_minute": run.rate,
        }
    (out / "summary.json").write_text(json.dumps(report, indent=2, default=float) + "\n")
    if not args.no_plots:
        from .output.robustness_plots import save_study_figures

        save_study_figures(tables, out)
    if args.quiet:
        print(out)
    else:
        print(_robustness_text(report, controllers, out))
    return 0


def _replay_command(seed: int, controller: str, args) -> str:
    parts = [
        "jumpbot",
        "jump",
        "--replay",
        str(seed),
        "--controller",
        controller,
        "--height",
        f"{args.height:g}",
    ]
    if args.actuator != "re40":
        parts += ["--actuator", args.actuator]
    if args.perturbation is not None:
        parts += ["--perturbation", str(args.perturbation)]
    return " ".join(parts)


def _robustness_text(report: dict, controllers, out: Path) -> str:
    lines = [f"{report['samples']} perturbed robots, {report['height_m']:g} m jump ({report['actuators']}):"]
    for name in controllers:
        s = report[name]["summary"]
        low, high = s["success_rate_95"]
        err = s["height_error_m"]
        cur = s["peak_current_A"]
        lines.append(
            f"  {name:6s}  success {s['successes']}/{s['trials']} = {100 * s['success_rate']:.1f} % "
            f"(95 % {100 * low:.1f}-{100 * high:.1f}); height error "
            f"{1000 * err.get('mean', float('nan')):+.1f} ± {1000 * err.get('std', float('nan')):.1f} mm; "
            f"peak current p95 {cur.get('p95', float('nan')):.1f} A; "
            f"{report[name]['trials_per_minute']:.0f} trials/min"
        )
        failed = [c for c in report[name]["worst_cases"] if not c["success"]]
        if failed:
            lines.append(f"          worst: {failed[0]['why']}: {failed[0]['replay']}")
    lines.append(f"written to {out}/ (summary.json, parts per controller, figures)")
    return "\n".join(lines)


def run_sweep(args) -> int:
    """The ``sweep`` command."""
    from .robustness import TrialSpec
    from .robustness.engine import run_study
    from .robustness.sweep import SweepSpec, parse_axis, run_cell

    axes = tuple(parse_axis(text) for text in args.axes)
    out: Path = args.out
    _prepare_out(out, args.resume)
    trial = TrialSpec(
        perturbation=_perturbation(args.perturbation),
        controller=args.controller,
        actuators=args.actuator,
        root_seed=args.seed,
        height=args.height,
    )
    sweep = SweepSpec(axes=axes, height=args.height, samples=args.samples, trial=trial)
    run = run_study(
        run_cell,
        sweep.to_dict(),
        range(sweep.cells),
        out / "cells",
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=not args.quiet,
    )
    best = max(
        run.rows,
        key=lambda r: r["largest_height_m"] if r["largest_height_m"] == r["largest_height_m"] else -1,
    )
    report = {
        "axes": {a.name: list(a.values) for a in axes},
        "height_m": args.height,
        "samples": args.samples,
        "cells": run.rows,
        "best_largest_height": best,
        "wall_time_s": run.wall_time,
        "workers": run.workers,
    }
    (out / "summary.json").write_text(json.dumps(report, indent=2, default=float) + "\n")
    if not args.no_plots:
        from .output.robustness_plots import save_sweep_figures

        save_sweep_figures(sweep, run.rows, out)
    if args.quiet:
        print(out)
    else:
        names = ", ".join(f"{a.name} {best[a.name]:g}" for a in axes)
        print(
            f"{sweep.cells} designs in {run.wall_time:.1f} s; largest feasible jump "
            f"{best['largest_height_m']:.3f} m "
            f"at {names}; written to {out}/ (summary.json, cells/, heat maps)"
        )
    return 0


def replay_trial(args, height: float):
    """The trial ``--replay SEED`` names, at ``height`` (m): (the plant robot, the outcome).

    Raises:
        InvalidArgumentError: an option that would change the study's robot (its motor figures).
    """
    from .errors import InvalidArgumentError
    from .robustness import TrialSpec, perturbed_robot, run_world

    for name in ("supply_voltage", "current_limit", "gear_efficiency"):
        if getattr(args, name) is not None:
            raise InvalidArgumentError(
                name, "--replay runs the study's robot: leave its motor figures to the seed", 1
            )
    spec = TrialSpec(
        perturbation=_perturbation(args.perturbation),
        height=height,
        controller=args.controller,
        actuators=args.actuator,
        max_wall_time=args.max_wall_time,
        t_final=args.t_final,
    )
    world = spec.perturbation.draw(args.replay, actuators=spec.actuators)
    return perturbed_robot(world, spec.actuators), run_world(world, spec)
