"""``jumpbot robustness`` and ``jumpbot sweep``: Monte Carlo studies and design sweeps on Dask.

Both run their trials through :func:`~jumpbot_pin.robustness.engine.run_study` — a LocalCluster of worker
processes by default, ``--scheduler tcp://HOST:PORT`` for an existing Dask cluster, ``--workers 0`` in this
process — with the rows streamed to Parquet parts in the output folder, so ``--resume`` finishes an
interrupted study. Heavy imports (Dask, pyarrow, matplotlib) happen only when a command runs.

Every count is bounded when the options are parsed, before anything is made (exit 2, one line naming the
bound): ``--samples`` (:data:`MAX_SAMPLES`), ``--workers`` (:data:`MAX_WORKERS_PER_CPU` per core), seeds
(``--seed``, ``jump --replay``: numpy seeds, below 2**64), a sweep's axes and cells (``robustness.sweep``).
``--out`` is never someone else's: a file, a symbolic link, a non-empty folder without a study of this
command, or (``--resume``) a folder without one, is refused; nothing is ever deleted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

__all__ = [
    "MAX_SAMPLES",
    "MAX_SEED",
    "MAX_WORKERS_PER_CPU",
    "add_robustness_parsers",
    "replay_trial",
    "run_robustness",
    "run_sweep",
]

#: the controllers a study compares (``robustness.trial.CONTROLLERS``; not imported: ``--help`` stays fast)
CONTROLLER_CHOICES = ("paper", "robust")
#: the most trials per controller (``robustness.engine.MAX_TRIALS``, tested equal: a 0.1 % resolution on a
#: success rate, already days of computing; more is a typo and its id list alone would fill the memory)
MAX_SAMPLES = 1_000_000
#: LocalCluster processes per CPU core at most (``robustness.engine.MAX_WORKERS_PER_CPU``, tested equal)
MAX_WORKERS_PER_CPU = 4
#: the largest seed (``robustness.perturbation.SEED_LIMIT`` − 1: numpy seeds are 64-bit; tested equal)
MAX_SEED = 2**64 - 1
#: the sub-folder of each command's studies, and the task its study.json names (how a folder is recognised)
_STUDY_FOLDERS = {
    "robustness": {name: "jumpbot_pin.robustness.trial:run_trial" for name in CONTROLLER_CHOICES},
    "sweep": {"cells": "jumpbot_pin.robustness.sweep:run_cell"},
}


def max_workers() -> int:
    """The most ``--workers`` on this machine: :data:`MAX_WORKERS_PER_CPU` per core."""
    return MAX_WORKERS_PER_CPU * (getattr(os, "process_cpu_count", os.cpu_count)() or 1)


def _short(text: str) -> str:
    """``text`` for a one-line message: a long one cut, with its length."""
    text = text.strip()
    return text if len(text) <= 40 else f"{text[:24]}... ({len(text)} characters)"


def whole_number(what: str = "a whole number", maximum: int | None = None):
    """An argparse type: an int 0 … ``maximum``, the error naming ``what`` ("a seed", …) and the bound.

    A seed (``what == "a seed"``) is bounded by :data:`MAX_SEED` unless ``maximum`` says otherwise.
    """
    if maximum is None and what == "a seed":
        maximum = MAX_SEED

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {_short(text)!r}") from None
        if value < 0:
            raise argparse.ArgumentTypeError(f"expected {what} >= 0, got {_short(text)}")
        if maximum is not None and value > maximum:
            bound = "2**64 - 1 (numpy seeds are 64-bit)" if maximum == MAX_SEED else f"{maximum:,}"
            raise argparse.ArgumentTypeError(f"expected {what} <= {bound}, got {_short(text)}")
        return value

    return parse


def _workers(text: str) -> int:
    """``--workers``: 0 … :func:`max_workers`."""
    bound = max_workers()
    value = whole_number("a number of workers")(text)
    if value > bound:
        raise argparse.ArgumentTypeError(
            f"at most {bound} worker processes on this machine ({MAX_WORKERS_PER_CPU} per CPU core), "
            f"got {value}"
        )
    return value


_samples = whole_number("a number of trials", MAX_SAMPLES)


def _add_engine_arguments(p) -> None:
    engine = p.add_mutually_exclusive_group()
    engine.add_argument(
        "--workers",
        type=_workers,
        default=None,
        help="Dask LocalCluster worker processes on this machine (default: one per core; 0: no Dask, "
        f"in this process; at most {MAX_WORKERS_PER_CPU} per core)",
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
    p.add_argument(
        "--seed",
        type=whole_number("a seed"),
        default=2026,
        help="the study's root seed (default 2026; below 2**64)",
    )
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
    p.add_argument(
        "--samples",
        type=_samples,
        default=100,
        help=f"trials per controller (default 100, at most {MAX_SAMPLES:,})",
    )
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
        "--out",
        type=Path,
        default=Path("out/robustness"),
        help="output folder: new or empty (a study's own with --resume); nothing of yours is replaced "
        "(default out/robustness)",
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
    s.add_argument(
        "--samples",
        type=_samples,
        default=0,
        help=f"perturbed trials per cell (default 0; at most {MAX_SAMPLES:,} in all the cells)",
    )
    s.add_argument(
        "--perturbation", type=Path, default=None, help="TOML/JSON perturbation (default realistic)"
    )
    s.add_argument("--controller", choices=CONTROLLER_CHOICES, default="robust", help="default robust")
    s.add_argument("--actuator", choices=("re40", "ideal"), default="re40", help="motor model (default re40)")
    s.add_argument(
        "--out",
        type=Path,
        default=Path("out/sweep"),
        help="output folder: new or empty (a sweep's own with --resume) (default out/sweep)",
    )
    _add_engine_arguments(s)


def _perturbation(path: Path | None):
    from .robustness import Perturbation

    return Perturbation.realistic() if path is None else Perturbation.from_file(path)


def _study_kinds(out: Path) -> set[str]:
    """The commands whose studies ``out`` holds (a sub-folder's study.json naming that command's task).

    Raises:
        StudyFileError: a study.json there is unreadable (truncated, not JSON).
    """
    from .robustness.table import read_study_file

    kinds = set()
    for command, folders in _STUDY_FOLDERS.items():
        for name, task in folders.items():
            folder = out / name
            if folder.is_dir() and not folder.is_symlink():
                description = read_study_file(folder)
                if description is not None and description["task"] == task:
                    kinds.add(command)
    return kinds


def _prepare_out(out: Path, resume: bool, command: str) -> None:
    """Refuse an ``--out`` that is not (or may not become) this command's study folder; create nothing.

    A file, a symbolic link (to anywhere), a non-empty folder that holds no study of ``command`` (another
    program's, or the other command's), and with ``--resume`` a non-empty folder without a study, are
    refused, as are study sub-folders that are links or files.
    """
    from .errors import InvalidArgumentError
    from .robustness.engine import check_study_folder

    if out.is_symlink():
        raise InvalidArgumentError("out", f"{out} is a symbolic link: give the folder itself", str(out))
    if out.exists() and not out.is_dir():
        raise InvalidArgumentError("out", f"{out} is a file, not a folder", str(out))
    if not out.exists() or not any(out.iterdir()):
        return
    kinds = _study_kinds(out)
    if not kinds:
        if resume:
            raise InvalidArgumentError("resume", f"{out} holds no jumpbot study", str(out))
        raise InvalidArgumentError(
            "out", f"{out} is not empty and holds no jumpbot study: use a new folder", str(out)
        )
    if kinds != {command}:
        other = " and ".join(sorted(kinds - {command})) or command
        raise InvalidArgumentError(
            "resume" if resume else "out",
            f"{out} holds a jumpbot {other} study, not a {command} one: use another folder",
            str(out),
        )
    if not resume:
        raise InvalidArgumentError(
            "out", f"{out} is not empty: --resume to finish its study, or a new folder", str(out)
        )
    for name in _STUDY_FOLDERS[command]:
        check_study_folder(out / name)


def _interrupted(out: Path, command: str) -> int:
    """Ctrl-C: one line, the rows on disk counted, exit status 130."""
    from .errors import JumpbotError
    from .robustness.table import done_ids

    kept = 0
    for name in _STUDY_FOLDERS[command]:
        try:
            kept += len(done_ids(out / name))
        except (JumpbotError, OSError):  # a folder not begun: nothing kept there
            pass
    print(f"jumpbot: interrupted; {kept} trials kept; --resume to finish", file=sys.stderr)
    return 130


def run_robustness(args) -> int:
    """The ``robustness`` command (Ctrl-C: one line and exit status 130, the rows so far kept)."""
    try:
        return _robustness(args)
    except KeyboardInterrupt:
        return _interrupted(args.out, "robustness")


def _robustness(args) -> int:
    from .robustness import TrialSpec, run_trial
    from .robustness.engine import run_study
    from .robustness.summary import study_summary, worst_cases

    if args.samples < 1:
        from .errors import InvalidArgumentError

        raise InvalidArgumentError("samples", "expected at least 1 trial", args.samples)
    out: Path = args.out
    _prepare_out(out, args.resume, "robustness")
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
    """The ``sweep`` command (Ctrl-C: one line and exit status 130, the rows so far kept)."""
    try:
        return _sweep(args)
    except KeyboardInterrupt:
        return _interrupted(args.out, "sweep")


def _sweep(args) -> int:
    from .robustness import TrialSpec
    from .robustness.engine import run_study
    from .robustness.sweep import SweepSpec, parse_axis, run_cell

    axes = tuple(parse_axis(text) for text in args.axes)
    trial = TrialSpec(
        perturbation=_perturbation(args.perturbation),
        controller=args.controller,
        actuators=args.actuator,
        root_seed=args.seed,
        height=args.height,
    )
    sweep = SweepSpec(axes=axes, height=args.height, samples=args.samples, trial=trial)  # checks its size
    out: Path = args.out
    _prepare_out(out, args.resume, "sweep")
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
