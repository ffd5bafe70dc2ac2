"""The ``jumpbot`` command line: simulate a jump, check its feasibility, print the model.

``jumpbot jump`` simulates a vertical jump and writes its outputs; ``jumpbot model`` prints the model
summary; ``jumpbot plan`` checks a jump's feasibility without simulating; ``jumpbot optimize`` finds the
highest vertical or a long jump and tracks it in the simulator (:mod:`jumpbot_pin.cli_optimize`).

Testable in-process: ``main(["jump", "--height", "0.1", "--out", "out"])`` returns the exit code (0 ok,
1 the request cannot be done — e.g. an infeasible jump, 2 bad arguments). Errors are one line on stderr.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
from pathlib import Path

from .errors import InfeasibleJumpError, InvalidArgumentError, JumpbotError

#: ``--engine`` (the names of jumpbot_pin.compiled.ENGINES; kept here so ``--help`` needs no Pinocchio)
ENGINE_CHOICES = ("auto", "compiled", "python")

__all__ = ["get_argument_parser", "main"]


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return value


#: Highest controller rate accepted on the command line, Hz (the log has one row per sample).
MAX_CONTROL_RATE = 20_000.0


def _rate(text: str) -> float | None:
    if text.lower() in ("none", "continuous"):
        return None
    value = _positive(text)
    if value > MAX_CONTROL_RATE:
        raise argparse.ArgumentTypeError(f"at most {MAX_CONTROL_RATE:.0f} Hz, got {text}")
    return value


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative number, got {text}")
    return value


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``jumpbot jump: error: …`` (exit status 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_known_args(self, args=None, namespace=None):
        """argparse's, and a single-valued option given ``--`` (``--height=--``) refused.

        argparse takes ``--`` as the end of the options and sets such an option to ``[]`` without calling its
        type; the value would reach the command as a list.
        """
        namespace, rest = super().parse_known_args(args, namespace)
        for action in self._actions:
            if action.option_strings and action.nargs is None and action.type is not None:
                if isinstance(getattr(namespace, action.dest, None), list):
                    self.error(f"argument {'/'.join(action.option_strings)}: expected one value")
        return namespace, rest


def _add_target_arguments(parser: argparse.ArgumentParser) -> None:
    """The options that choose the jump: height or take-off velocity, push-off duration, COG rise."""
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "--height",
        type=_positive,
        default=None,
        help="target jump height in m (apex COG height above the lift-off COG height; default 0.10)",
    )
    which.add_argument(
        "--takeoff-velocity",
        type=_positive,
        default=None,
        help="target vertical COG velocity at lift-off in m/s, instead of --height (h = v^2 / 2g)",
    )
    parser.add_argument(
        "--duration",
        type=_positive,
        default=None,
        help="push-off duration in s (default: derived from the height and --rise)",
    )
    parser.add_argument(
        "--rise", type=_positive, default=0.12, help="COG rise during the push-off, m (default 0.12)"
    )


#: What ``--out`` replaces: the output-path rule (docs/reliability.md), said in every command's help.
OUT_HELP = (
    "output folder: new, empty, or a previous jumpbot output (marked .jumpbot-run); any other existing "
    "path is refused, nothing of yours is deleted"
)
#: What ``--html`` replaces.
HTML_HELP = (
    "also write a recorded 3D animation (HTML); an existing file is replaced only if empty or a page "
    "jumpbot wrote"
)

#: The option of an API argument whose name differs (for the one-line error of an InvalidArgumentError).
OPTION_OF = {"push_off_duration": "duration", "friction_coefficient": "friction"}

#: The longest a simulation may run on the command line unless told otherwise, s of wall-clock time.
DEFAULT_MAX_WALL_TIME = 600.0

#: How a landing may end (``control.jump_controller.FINISHES``, not imported: ``--help`` stays fast; tested).
FINISH_CHOICES = ("flat", "tiptoe")

#: The jump controllers (``robustness.trial.CONTROLLERS``, not imported: ``--help`` stays fast; tested).
CONTROLLER_CHOICES = ("paper", "robust")

#: The actuator model the command line uses unless told otherwise.
DEFAULT_ACTUATORS = "re40"


def _add_actuator_arguments(parser: argparse.ArgumentParser) -> None:
    """The options that choose the motors: the model and the figures that override its data file."""
    parser.add_argument(
        "--actuator",
        choices=("re40", "ideal"),
        default=DEFAULT_ACTUATORS,
        help="motor model: re40 (Maxon RE 40 through gear 8: torque-speed envelope, current limit, rotor "
        f"inertia, heat) or ideal (+-20 N m at any speed, as in the paper) (default {DEFAULT_ACTUATORS})",
    )
    parser.add_argument(
        "--supply-voltage", type=_positive, default=None, help="re40: supply voltage, V (default 48)"
    )
    parser.add_argument(
        "--current-limit", type=_positive, default=None, help="re40: amplifier current limit, A (default 40)"
    )
    parser.add_argument(
        "--gear-efficiency",
        type=_positive,
        default=None,
        help="re40: gear efficiency in (0, 1] (default 0.85)",
    )


def _load_robot(args):
    from .dynamics.jumpbot import load

    return load(
        actuators=args.actuator,
        supply_voltage=args.supply_voltage,
        current_limit=args.current_limit,
        gear_efficiency=args.gear_efficiency,
    )


def get_argument_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``jumpbot`` command."""
    from .cli_robustness import add_robustness_parsers, whole_number

    parser = _Parser(
        prog="jumpbot",
        description="Simulate, control and show the human-inspired planar jumping robot (Pinocchio).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    jump = sub.add_parser("jump", help="simulate a vertical jump and write its outputs")
    _add_target_arguments(jump)
    _add_actuator_arguments(jump)
    jump.add_argument("--t-final", type=_positive, default=2.0, help="simulated time in s (default 2.0)")
    jump.add_argument(
        "--finish",
        choices=FINISH_CHOICES,
        default="flat",
        help="how the landing ends: flat (the heel comes down and the robot stands on its whole foot, ZMP "
        "inside it) or tiptoe (it stays balanced on the toe tip, the paper's point foot) (default flat)",
    )
    jump.add_argument(
        "--max-wall-time",
        type=_positive,
        default=DEFAULT_MAX_WALL_TIME,
        help="give up when the simulation takes longer than this, s of wall time "
        f"(default {DEFAULT_MAX_WALL_TIME:g})",
    )
    jump.add_argument(
        "--control-rate",
        type=_rate,
        default=1000.0,
        help="controller rate in Hz, or 'none' for a continuous controller (default 1000)",
    )
    jump.add_argument(
        "--friction",
        type=_non_negative,
        default=0.8,
        help="friction coefficient of the floor at the tip and the heel (Coulomb) (default 0.8)",
    )
    jump.add_argument(
        "--controller",
        choices=CONTROLLER_CHOICES,
        default="paper",
        help="the jump controller: paper (Eqs. 9-10 on the planned joints, the paper's law) or robust (the "
        "same law with contact-consistent velocities, the COG's drift corrected through Eq. 6, the "
        "envelope respected, and a landing that copes with a wrong model) (default paper)",
    )
    jump.add_argument(
        "--replay",
        type=whole_number("a seed"),
        default=None,
        metavar="SEED",
        help="simulate the perturbed robot of a robustness study's trial (its seed, from summary.json): the "
        "controller keeps the nominal model; the world's control rate and floor friction replace "
        "--control-rate and --friction",
    )
    jump.add_argument(
        "--perturbation",
        type=Path,
        default=None,
        help="with --replay: the study's perturbation file (default: the realistic set)",
    )
    jump.add_argument(
        "--engine",
        choices=ENGINE_CHOICES,
        default=None,
        help="compiled: the simulator's loop and the jump law in C++ (the compiled core, about 25x faster; "
        "its ABA is Pinocchio's, code-generated for the planar chain); python: the reference implementation; "
        "auto: compiled when built, else python (default: $JUMPBOT_ENGINE, else auto; the same jump to 1e-9)",
    )
    jump.add_argument("--out", type=Path, default=Path("out/jump"), help=OUT_HELP + " (default out/jump)")
    jump.add_argument("--html", type=Path, default=None, help=HTML_HELP)
    jump.add_argument("--view", action="store_true", help="play the jump in a live MeshCat viewer")
    jump.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    jump.add_argument(
        "--progress",
        choices=("auto", "on", "off"),
        default="auto",
        help="progress bar on stderr (auto: when stderr is a terminal)",
    )
    jump.add_argument("--quiet", action="store_true", help="print only the output folder")

    plan = sub.add_parser("plan", help="check a jump's feasibility (torques) without simulating")
    _add_target_arguments(plan)
    _add_actuator_arguments(plan)

    model = sub.add_parser("model", help="print the model summary (Tab. 1 as loaded, mass, COG, motors)")
    _add_actuator_arguments(model)
    from .cli_optimize import add_optimize_parser

    add_optimize_parser(sub, _positive, _add_actuator_arguments)
    add_robustness_parsers(sub, _positive)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code.

    Ctrl-C at any point once this runs is one line on stderr and exit 130, with every output folder as it
    was (:mod:`jumpbot_pin.interrupt` remembers the signal even where a library swallowed it).
    """
    from .interrupt import InterruptGuard

    with InterruptGuard() as guard:
        try:
            try:
                code = _main(argv)
                if guard.interrupted and code != 130:  # swallowed by a library, in a command with no folder
                    raise KeyboardInterrupt
                return code
            except Exception:
                # After a Ctrl-C that a library swallowed (trimesh's imports catch BaseException and leave
                # a placeholder that fails later), whatever fails next is the interrupt's consequence.
                if guard.interrupted:
                    raise KeyboardInterrupt from None
                raise
        except KeyboardInterrupt:
            if guard.installed:  # a second Ctrl-C must not break the one line
                signal.signal(signal.SIGINT, signal.SIG_IGN)
            args = _parsed.get("args")
            if args is not None and getattr(args, "command", None) in ("robustness", "sweep"):
                print(f"jumpbot: interrupted; the rows so far are in {args.out}: --resume", file=sys.stderr)
            else:
                print("jumpbot: interrupted; the output folder is as it was", file=sys.stderr)
            if argv is None:  # the command itself, not a call from Python: see _exit_interrupted
                _exit_interrupted()
            return 130


def _exit_interrupted() -> None:
    """End the process with status 130 now (everything of ours is already cleaned up).

    CPython 3.11 remembers a KeyboardInterrupt that went through code run by ``PyRun_*`` (Pinocchio's import
    does so) even when it was caught later, and then ends the process by SIGINT (status -2) instead of the
    status returned; ``os._exit`` after flushing gives the 130 a shell expects.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(130)


#: the arguments of the command being run (for the interrupt message)
_parsed: dict = {}


def _main(argv) -> int:
    """Parse and dispatch; the return value is the exit code (Ctrl-C propagates to :func:`main`)."""
    _parsed.clear()
    parser = get_argument_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed a one-line usage error
        return int(exc.code) if isinstance(exc.code, int) else 2
    _parsed["args"] = args
    engine = os.environ.get("JUMPBOT_ENGINE")
    if engine and engine not in ENGINE_CHOICES:  # (before any folder: a study's trials would all fail)
        print(f"jumpbot: error: $JUMPBOT_ENGINE: expected one of {ENGINE_CHOICES}, got {engine!r}",
              file=sys.stderr)
        return 2
    try:
        if args.command == "model":
            return _model(args)
        if args.command == "plan":
            return _plan(args)
        if args.command == "optimize":
            from .cli_optimize import run_optimize

            return run_optimize(args, _load_robot)
        if args.command in ("robustness", "sweep"):
            from .cli_robustness import run_robustness, run_sweep

            return run_robustness(args) if args.command == "robustness" else run_sweep(args)
        return _jump(args)
    except InfeasibleJumpError as exc:
        _raise_if_interrupted()
        hint = ""
        if args.command in ("jump", "plan"):  # beyond the quintic family: the optimiser may find it
            hint = " (the optimiser finds higher jumps beyond this motion family: jumpbot optimize)"
        print(f"jumpbot: infeasible jump: {exc}{hint}", file=sys.stderr)
        return 1
    except InvalidArgumentError as exc:
        _raise_if_interrupted()
        option = "--" + OPTION_OF.get(exc.argument, exc.argument).replace("_", "-")
        print(f"jumpbot: error: {option}: {exc.problem}", file=sys.stderr)
        return 2
    except JumpbotError as exc:
        _raise_if_interrupted()  # e.g. IPOPT's User_Requested_Stop after Ctrl-C: an interrupt, not a failure
        print(f"jumpbot: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        _raise_if_interrupted()
        print(f"jumpbot: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return 1


def _raise_if_interrupted() -> None:
    from .interrupt import raise_if_interrupted

    raise_if_interrupted()


def _target(args):
    """The JumpTarget of ``--height`` / ``--takeoff-velocity``, ``--duration``, ``--rise``.

    A figure out of range is refused naming the option the user gave (a take-off velocity is checked as
    the height it means, h = v² / 2g, and reported as a velocity).
    """
    from .dynamics.jumpbot import GRAVITY
    from .planning.target import TARGET_BOUNDS, JumpTarget

    if args.takeoff_velocity is not None:
        low, high = (math.sqrt(2 * GRAVITY * h) for h in TARGET_BOUNDS["height"])
        if not low <= args.takeoff_velocity <= high:
            raise InvalidArgumentError(
                "takeoff_velocity",
                # (the bounds shown rounded inwards, so that both are accepted as written)
                f"expected a number in [{math.ceil(low * 1e4) / 1e4:g}, {math.floor(high * 1e4) / 1e4:g}] "
                f"m/s, got {args.takeoff_velocity:g}",
                args.takeoff_velocity,
            )
        height = args.takeoff_velocity**2 / (2 * GRAVITY)
    else:
        height = 0.10 if args.height is None else args.height
    try:
        return JumpTarget(height=height, push_off_duration=args.duration, rise=args.rise)
    except InvalidArgumentError as exc:
        if exc.argument == "step":  # the table's step is not an option: the push-off is what is too long
            if args.duration is not None:
                which = "push_off_duration"
            else:
                which = "takeoff_velocity" if args.takeoff_velocity is not None else "height"
                exc.problem += " (the push-off's duration follows from it and --rise)"
            raise InvalidArgumentError(which, exc.problem, exc.value) from None
        raise


def _model(args) -> int:
    from .output.model_summary import model_summary

    print(model_summary(_load_robot(args)))
    return 0


def _plan(args) -> int:
    from .planning.feasibility import plan_push_off, worst_torque_point

    robot = _load_robot(args)
    target = _target(args)
    plan = plan_push_off(robot, target)
    used = plan.target
    peak = ", ".join(f"{n} {v:.1f}" for n, v in zip(("ankle", "knee", "hip"), plan.peak_torque, strict=True))
    head = (
        f"feasible: {used.height:.3f} m jump, push-off {plan.duration:.3f} s, take-off "
        f"{plan.takeoff_velocity:.2f} m/s, peak torques (N m) {peak}"
    )
    if robot.actuators.kind == "ideal":
        print(
            f"{head} (allowed {used.usable_torque:.1f}: limit {used.torque_limit:.1f} less "
            f"{used.torque_margin:.1f} for feedback)"
        )
    else:
        w = worst_torque_point(robot, used, plan)
        print(
            f"{head}; closest to the RE 40 envelope: {w.joint} {w.torque:.1f} N m at {w.speed:.1f} rad/s "
            f"where it gives {w.available:.1f} ({w.slack:.2f} N m to spare beyond the "
            f"{used.torque_margin:.1f} kept for feedback)"
        )
    return 0


def _progress_bar(mode: str, t_final: float):
    if mode == "off" or (mode == "auto" and not sys.stderr.isatty()):
        return None, None
    from tqdm import tqdm

    bar = tqdm(
        total=round(t_final, 3),
        unit="sim s",
        file=sys.stderr,
        leave=False,
        bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} sim s [{elapsed}<{remaining}]",
    )

    def update(t_sim: float, _t_final: float) -> None:
        bar.n = round(min(t_sim, t_final), 3)
        bar.refresh()

    return bar, update


def _jump(args) -> int:
    from .control.jump_controller import JumpController, LandingSettings
    from .jump.run import run_jump
    from .output.report import human_summary
    from .output.run_folder import OutputFolder

    out: Path = args.out
    html: Path | None = args.html
    extra = [html] if html is not None else []
    with OutputFolder(out, extra=extra, command="jump") as folder:  # checked and locked
        if args.finish != "flat" and (args.controller == "robust" or args.replay is not None):
            raise InvalidArgumentError("finish", "the robust controller and --replay land flat", 1)
        if args.perturbation is not None and args.replay is None:
            raise InvalidArgumentError("perturbation", "applies with --replay SEED only", 1)
        bar, update = _progress_bar(args.progress, args.t_final)
        start = time.perf_counter()
        engine_before = os.environ.get("JUMPBOT_ENGINE")
        from .compiled import resolve_engine

        os.environ["JUMPBOT_ENGINE"] = resolve_engine(args.engine)  # (the replay's trial reads it too)
        try:
            if args.replay is not None:
                from .cli_robustness import replay_trial

                robot, outcome = replay_trial(args, _target(args).height)
            else:
                robot = _load_robot(args)
                controller_type = JumpController
                landing = LandingSettings(finish=args.finish)
                if args.controller == "robust":
                    from .control.robust_jump import RobustJumpController

                    controller_type, landing = RobustJumpController, None
                outcome = run_jump(
                    robot,
                    _target(args),
                    t_final=args.t_final,
                    control_rate=args.control_rate,
                    friction_coefficient=args.friction,
                    landing=landing,
                    progress=update,
                    max_wall_time=args.max_wall_time,
                    controller_type=controller_type,
                )
        finally:
            if engine_before is None:
                del os.environ["JUMPBOT_ENGINE"]
            else:
                os.environ["JUMPBOT_ENGINE"] = engine_before
            if bar is not None:
                bar.close()
        written = _write_outputs(args, robot, outcome, folder, start)
        folder.commit()
    if args.quiet:
        print(out)
    else:
        print(human_summary(outcome.metrics, out, written, html, folder.run_id))
    if args.view:
        _view(robot, outcome.result)
    return 0


def _write_outputs(args, robot, outcome, folder, start: float) -> list[str]:
    """Every file of a jump into the staging folder; summary.json last. Returns the names written."""
    from .output.files import write_csv, write_summary

    result, run_id = outcome.result, folder.run_id
    result.save(folder.path / "trajectory.npz", run_id=run_id)
    motors = robot.actuators.signals(result.tau, result.v[:, 3:])
    write_csv(result, folder.path / "trajectory.csv", run_id=run_id, motors=motors)
    written = ["summary.json", "trajectory.npz", "trajectory.csv"]
    if not args.no_plots:
        from .output.plots import save_jump_figures

        written += [
            path.name for path in save_jump_figures(robot, result, folder.path, plan=outcome.plan).values()
        ]
    if args.html is not None:
        from .output.viewer import record_html

        record_html(robot, result, folder.staged(args.html), title=f"jumpbot jump {run_id}")
    write_summary(
        outcome.metrics,
        folder.path / "summary.json",
        run_id=run_id,
        total_wall_time=time.perf_counter() - start,
    )
    return written


def _view(robot, result) -> None:
    """Live MeshCat viewer: interactive, a looping animation until Enter; otherwise the jump played once."""
    from .output.viewer import JumpViewer

    with JumpViewer(robot) as viewer:
        try:
            if sys.stdin.isatty():
                viewer.record(result, loop=True)
                print(f"live viewer: {viewer.url}  (the jump loops; press Enter to close)", flush=True)
                input()
            else:
                print(f"live viewer: {viewer.url}  (playing the jump once)", flush=True)
                viewer.play(result, speed=1.0)
        except (KeyboardInterrupt, EOFError):
            pass
