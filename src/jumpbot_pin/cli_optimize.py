"""``jumpbot optimize``: the optimal vertical or long jump, tracked in the simulator, with its outputs.

Writes into ``--out``: plan.npz and plan.csv (the optimiser's nodes, status, iterations, time, violation),
the simulated run's trajectory.npz / trajectory.csv / figures, comparison.png (the plan, its run and the
hand-planned jump), summary.json (plan, run and their gap) and, with ``--html``, the 3D animation.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from .cli import HTML_HELP, OUT_HELP

__all__ = ["add_optimize_parser", "run_optimize"]


def add_optimize_parser(sub, positive, actuator_arguments) -> None:
    """The ``optimize`` sub-command's options (``positive``: the CLI's number parser)."""
    p = sub.add_parser(
        "optimize",
        help="find the highest vertical jump or a long jump (CasADi + IPOPT), track it in the simulator",
        description="Optimise a jump (push-off on the tip, flight, flat touchdown, landing to a standing "
        "stance; actuator envelope, joint limits, friction cone, clearance all hard constraints), then "
        "track the plan with the paper's computed-torque controller in the hybrid simulator. Needs "
        "casadi==3.8.2 (pip install 'jumpbot-pin[optimize]'). A solve takes 1-4 min here.",
    )
    p.add_argument(
        "--objective",
        choices=("height", "distance"),
        default="height",
        help="height: the highest apex of the COG above lift-off, landing where it took off; "
        "distance: the tip's displacement at touchdown (default height)",
    )
    p.add_argument(
        "--height",
        type=positive,
        default=None,
        help="with --objective height: the highest jump capped at this apex (m)",
    )
    p.add_argument(
        "--distance",
        type=positive,
        default=None,
        help="with --objective distance: reach this displacement (m) instead of the longest",
    )
    p.add_argument(
        "--nodes",
        type=int,
        nargs=3,
        default=(50, 50, 40),
        metavar=("PUSH", "FLIGHT", "LAND"),
        help="shooting intervals of the push-off, flight and landing (default 50 50 40)",
    )
    actuator_arguments(p)
    p.add_argument(
        "--friction", type=positive, default=0.8, help="floor friction in the simulation (default 0.8)"
    )
    p.add_argument("--plan", type=Path, default=None, help="track a saved plan.npz instead of solving")
    p.add_argument(
        "--out", type=Path, default=Path("out/optimize"), help=OUT_HELP + " (default out/optimize)"
    )
    p.add_argument("--html", type=Path, default=None, help=HTML_HELP)
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-compare", action="store_true", help="skip simulating the hand-planned jump")
    p.add_argument(
        "--max-wall-time",
        type=positive,
        default=900.0,
        help="give up a solve or simulation after this many s of wall time (default 900)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress; print only the output folder")


def run_optimize(args, load_robot) -> int:
    """Run ``jumpbot optimize``; returns the exit code (errors are raised to the CLI's handler)."""
    from .errors import InvalidArgumentError
    from .jump.optimal import run_optimal_jump
    from .output.run_folder import OutputFolder

    if args.height is not None and args.objective != "height":
        raise InvalidArgumentError("height", "--height is for --objective height", args.height)
    if args.distance is not None and args.objective != "distance":
        raise InvalidArgumentError("distance", "--distance is for --objective distance", args.distance)
    extra = [args.html] if args.html is not None else []
    with OutputFolder(args.out, extra=extra, command="optimize") as folder:
        robot = load_robot(args)
        plan = problem = None
        if args.plan is not None:
            from .optimization.plan import OptimalPlan

            try:
                plan = OptimalPlan.load(args.plan)
            except InvalidArgumentError as exc:
                raise InvalidArgumentError("plan", exc.problem, str(args.plan)) from exc
            if plan.actuators != robot.actuators.kind:
                raise InvalidArgumentError(
                    "plan",
                    f"the plan is for {plan.actuators} actuators, not {robot.actuators.kind} "
                    f"(use --actuator {plan.actuators})",
                    str(args.plan),
                )
        else:
            from .optimization.problem import JumpProblem

            problem = JumpProblem(
                objective=args.objective,
                height=args.height,
                distance=args.distance,
                nodes=tuple(args.nodes),
                max_wall_time=args.max_wall_time,
            )
        start = time.perf_counter()
        outcome = run_optimal_jump(
            robot,
            problem,
            plan=plan,
            friction_coefficient=args.friction,
            solve_progress=None if args.quiet else _solve_progress(),
            max_wall_time=args.max_wall_time,
        )
        if not args.quiet:
            print(file=sys.stderr)
        written = _write(args, robot, outcome, folder, start)
        folder.commit()
    if args.quiet:
        print(args.out)
    else:
        print(_report(outcome, args.out, written))
    return 0


def _solve_progress():
    start = time.perf_counter()

    def show(iteration: int, objective: float, violation: float) -> None:
        if iteration % 5 == 0:
            print(
                f"\rIPOPT iteration {iteration:4d}  objective {objective:+.4f}  violation {violation:.1e}  "
                f"{time.perf_counter() - start:5.0f} s",
                end="",
                file=sys.stderr,
                flush=True,
            )

    return show


def _write(args, robot, outcome, folder, start) -> list[str]:
    from .output.files import write_csv

    plan, result, run_id = outcome.plan, outcome.result, folder.run_id
    plan.save(folder.path / "plan.npz")
    plan.to_csv(folder.path / "plan.csv")
    result.save(folder.path / "trajectory.npz", run_id=run_id)
    motors = robot.actuators.signals(result.tau, result.v[:, 3:])
    write_csv(result, folder.path / "trajectory.csv", run_id=run_id, motors=motors)
    written = ["summary.json", "plan.npz", "plan.csv", "trajectory.npz", "trajectory.csv"]
    if not args.no_plots:
        from .output.optimal_plots import save_comparison
        from .output.plots import save_jump_figures

        written += [p.name for p in save_jump_figures(robot, result, folder.path).values()]
        hand = None if args.no_compare else _hand_planned(robot)
        save_comparison(robot, plan, result, folder.path / "comparison.png", hand)
        written.append("comparison.png")
    if args.html is not None:
        from .output.viewer import record_html

        record_html(robot, result, folder.staged(args.html), title=f"jumpbot optimize {run_id}")
    summary = outcome.summary
    summary["run_id"] = run_id
    summary["total_wall_time_s"] = time.perf_counter() - start
    (folder.path / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return written


def _hand_planned(robot):
    """The simulated run of the largest feasible hand-planned (quintic) jump, or None."""
    from .jump.run import run_jump
    from .planning.feasibility import largest_feasible_height
    from .planning.target import JumpTarget

    height = largest_feasible_height(robot, JumpTarget(height=0.3))
    return None if height is None else run_jump(robot, JumpTarget(height=height)).result


def _report(outcome, out: Path, written: list[str]) -> str:
    m = outcome.metrics
    sim, plan, gap = m.simulated, m.plan, m.gap
    solve = plan["solve"]
    height = sim["jump_height_m"]
    lines = [
        f"optimal {m.objective} jump ({m.actuators}): simulated jump {height:.3f} m "
        f"(plan {plan['apex_m']:.3f} m)"
        if height is not None
        else f"optimal {m.objective} jump ({m.actuators}): no lift-off in the simulation",
        f"  tip displacement at touchdown {sim['distance_m'] or 0.0:.3f} m (plan {plan['distance_m']:.3f} m)",
        f"  landed: {'yes' if m.landed else 'no'} (final phase {sim['final_phase']}); "
        + ", ".join(f"{k} {'ok' if v else 'FAILED'}" for k, v in sim["landing_checks"].items()),
        f"  IPOPT {solve['status']} in {solve['iterations']} iterations, {solve['solve_time']:.1f} s, "
        f"largest violation {solve['violation']:.1e}",
        f"  gap (simulated - plan): apex {_mm(gap['apex_m'])}, lift-off {_ms(gap['liftoff_time_s'])}, "
        f"touchdown {_ms(gap['touchdown_time_s'])}; joints {gap['joint_error_rms_rad'] or 0.0:.4f} rad rms",
        "  peak torques (N m) "
        + ", ".join(f"{k} {v:.1f}" for k, v in sim["peak_torque_Nm"].items())
        + f"; envelope excess {sim['envelope_excess_Nm']:.1e} N m",
        f"outputs in {out}: " + ", ".join(written),
    ]
    return "\n".join(lines)


def _mm(x):
    return "n/a" if x is None else f"{1000 * x:+.1f} mm"


def _ms(x):
    return "n/a" if x is None else f"{1000 * x:+.1f} ms"
