"""A seeded hostile-input campaign over the command line, the API and the files jumpbot reads.

Every case runs in a worker process (a crash or a hang ends that case only) under a wall-clock limit and is
classified:

- ``clean``: a result (finite numbers), a ``JumpbotError``; on the command line exit 0, 1 or 2 with at most
  one line on stderr (beyond a progress bar) and no traceback;
- ``traceback``: any other exception (its type is recorded), or a traceback printed by the command;
- ``noisy``: a refusal on more than one line;
- ``non-finite``: a NaN or inf returned from finite input;
- ``hang``: over the time limit; ``crash``: the worker died on a signal; ``long``: over the time limit on a
  valid request for much work (``robustness --samples=1_000``), counted apart and not a failure.

Destructive inputs are made inside one temporary folder only (the "devices" are FIFOs made there).

    python scripts/hostile_campaign.py                  # the whole campaign (a few minutes)
    python scripts/hostile_campaign.py --quick          # a seeded sample of every surface (the test's)
    python scripts/hostile_campaign.py --json out.json  # counts by surface and kind, and each failure
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import io
import json
import math
import multiprocessing as mp
import os
import random
import re
import sys
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "robot" / "jumpbot.urdf"

#: Hostile texts for a numeric option.
NUMBER_TEXTS = [
    "",
    " ",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "1e308",
    "1e309",
    "-1e308",
    "1e-308",
    "5e-324",
    "-0",
    "0",
    "-1",
    "1e200",
    "1e-300",
    "99999999999999999999",
    "-99999999999999999999",
    "abc",
    "0x10",
    "1_000",
    "1,5",
    "\u221e",
    "1e",
    "--",
    "None",
    "true",
    "2**64",
    "18446744073709551616",
    "1" * 400,
    "0.1\x00",
]
#: Hostile Python values for a numeric argument.
NUMBER_VALUES = [
    float("nan"),
    float("inf"),
    -float("inf"),
    1e308,
    -1e308,
    1e-308,
    5e-324,
    0,
    -0.0,
    -1,
    10**400,
    -(10**400),
    True,
    False,
    None,
    "0.1",
    b"1",
    [0.1],
    (0.1,),
    {},
    complex(1, 1),
    1e300,
    1e17,
    2**63,
    2**64,
]
#: The model functions and their arguments (q, v (nv,), tau (3,), a (nv,), a frame name).
MODEL_FUNCTIONS = {
    "mass_matrix": "q",
    "coriolis": "qv",
    "gravity": "q",
    "forward_dynamics": "qvt",
    "inverse_dynamics": "qva",
    "com": "q",
    "com_jacobian": "q",
    "com_velocity": "qv",
    "com_acceleration": "qva",
    "frame_position": "fq",
    "frame_jacobian": "fq",
    "frame_velocity": "fqv",
    "frame_drift": "fqv",
    "frame_angle": "fq",
    "centroidal_angular_momentum": "qv",
    "centroidal_map": "q",
    "kinetic_energy": "qv",
    "potential_energy": "q",
    "energy": "qv",
}
FRAMES = ("foot_tip", "heel", "ankle_point", "knee_point", "hip_point", "trunk_top", "trunk")

#: Time limit of one case, s (a jump of the default length takes well under a second).
CASE_LIMIT = 60.0


# -- the surfaces: each yields (name, callable) -------------------------------------------------------------
def cli_cases(tmp: Path, rng: random.Random):
    """``jumpbot COMMAND --option VALUE`` for every numeric option of every command, and path options."""
    quick = {
        "jump": ["--t-final", "0.05", "--max-wall-time", "20", "--no-plots", "--progress", "off", "--quiet"],
        "plan": [],
        "model": [],
        "optimize": [
            "--nodes",
            "4",
            "4",
            "4",
            "--max-wall-time",
            "5",
            "--no-plots",
            "--no-compare",
            "--quiet",
        ],
        "robustness": ["--samples", "2", "--workers", "1", "--no-plots", "--quiet"],
        "sweep": ["gear_ratio=7:9:2", "--no-plots", "--quiet"],
    }
    options = {
        "jump": [
            "--height",
            "--takeoff-velocity",
            "--duration",
            "--rise",
            "--t-final",
            "--max-wall-time",
            "--control-rate",
            "--friction",
            "--replay",
            "--supply-voltage",
            "--current-limit",
            "--gear-efficiency",
        ],
        "plan": [
            "--height",
            "--takeoff-velocity",
            "--duration",
            "--rise",
            "--supply-voltage",
            "--current-limit",
            "--gear-efficiency",
        ],
        "model": ["--supply-voltage", "--current-limit", "--gear-efficiency"],
        "optimize": ["--height", "--distance", "--friction", "--max-wall-time"],
        "robustness": ["--samples", "--workers", "--seed", "--height"],
        "sweep": ["--height", "--seeds"],
    }
    n = 0
    for command, names in options.items():
        for option in names:
            for text in NUMBER_TEXTS:
                n += 1
                out = tmp / f"cli-{n}"
                argv = [command, *quick[command]]
                if command not in ("plan", "model"):
                    argv += ["--out", str(out)]
                argv += [f"{option}={text}"]
                yield f"cli {command} {option}={text[:20]!r}", ("cli", argv)
    # path options: devices, folders of the user's, the run's own files
    fifo = tmp / "fifo"
    user = tmp / "user-folder"
    for path, what in (
        (fifo, "fifo"),
        (user, "user folder"),
        (tmp / "user-folder" / "thesis.tex", "user file"),
    ):
        yield f"cli jump --out {what}", ("cli", ["jump", *quick["jump"], "--out", str(path)])
        yield (
            f"cli jump --html {what}",
            ("cli", ["jump", *quick["jump"], "--out", str(tmp / "h"), "--html", str(path)]),
        )
    out = tmp / "own"
    for name in ("trajectory.npz", "summary.json", ".jumpbot-run", "com.png"):
        yield (
            f"cli jump --html own {name}",
            ("cli", ["jump", *quick["jump"], "--out", str(out), "--html", str(out / name)]),
        )
    for what in ("fifo", "user file", "missing", "urdf"):
        target = {
            "fifo": fifo,
            "user file": user / "thesis.tex",
            "missing": tmp / "missing.npz",
            "urdf": URDF,
        }[what]
        yield (
            f"cli optimize --plan {what}",
            ("cli", ["optimize", *quick["optimize"], "--out", str(tmp / "o"), "--plan", str(target)]),
        )
    for what, target in (("fifo", fifo), ("user folder", user), ("file", user / "thesis.tex")):
        yield (
            f"cli robustness --resume {what}",
            ("cli", ["robustness", *quick["robustness"], "--resume", "--out", str(target)]),
        )
    for axes in (
        "gear_ratio",
        "gear_ratio=1:2",
        "gear_ratio=1:2:0",
        "gear_ratio=1:2:99999999999",
        "nothing=1:2:2",
        "gear_ratio=nan:1:2",
        "gear_ratio=1e308:1e309:2",
    ):
        yield f"cli sweep {axes}", ("cli", ["sweep", axes, "--no-plots", "--quiet", "--out", str(tmp / "s")])
    del rng


def api_cases(tmp: Path, rng: random.Random):
    """The public functions with each numeric argument replaced by a hostile value."""
    load_args = ["supply_voltage", "current_limit", "gear_efficiency"]
    for name in load_args:
        for value in NUMBER_VALUES:
            yield f"load({name}={value!r:.30})", ("load", {name: value})
    for name in (
        "height",
        "push_off_duration",
        "crouch_height",
        "rise",
        "crouch_foot_angle",
        "crouch_trunk_angle",
        "takeoff_trunk_angle",
        "torque_limit",
        "torque_margin",
        "step",
    ):
        for value in NUMBER_VALUES:
            yield f"JumpTarget({name}={value!r:.30})", ("target", {name: value})
    for name in (
        "t_final",
        "control_rate",
        "log_rate",
        "friction_coefficient",
        "rtol",
        "atol",
        "max_wall_time",
    ):
        for value in NUMBER_VALUES:
            yield f"simulate({name}={value!r:.30})", ("simulate", {name: value})
    for model in ("air", "ground"):
        for function in MODEL_FUNCTIONS:
            for k in range(12):
                yield f"{model}.{function} #{k}", ("model", (model, function, rng.randrange(2**32)))


def file_cases(tmp: Path, rng: random.Random):
    """Mutated URDFs, plan files and result files."""
    text = URDF.read_text(encoding="utf-8")
    numbers = list(re.finditer(r'(?<=")-?[0-9.e+-]+(?=")', text))
    for k in range(120):
        match = rng.choice(numbers)
        value = rng.choice(
            [
                "nan",
                "inf",
                "1e300",
                "-1e300",
                "1e308",
                "0",
                "-1",
                "",
                "x",
                "1e-300",
                "1 2",
                "1 2 3 4",
                "0 0 0",
                "1e15",
            ]
        )
        yield (
            f"urdf value #{k} {match.group()!r}->{value!r}",
            ("urdf", ("value", match.start(), match.end(), value)),
        )
    tags = sorted(set(re.findall(r"<(inertial|origin|axis|mass|inertia|limit|joint|link)\b", text)))
    for k in range(40):
        yield f"urdf drop #{k}", ("urdf", ("drop", rng.choice(tags), rng.randrange(10)))
    for encoding in ("utf-16", "latin-1", "utf-32"):
        yield f"urdf encoding {encoding}", ("urdf", ("encoding", encoding))
    for k in range(40):
        yield f"urdf bytes #{k}", ("urdf", ("bytes", rng.randrange(2**32)))
    yield "urdf fifo", ("urdf", ("fifo",))
    for k in range(60):
        yield f"result file #{k}", ("result", rng.randrange(2**32))
    for k in range(40):
        yield f"plan file #{k}", ("plan", rng.randrange(2**32))


SURFACES = {"cli": cli_cases, "api": api_cases, "files": file_cases}


# -- running one case (in the worker) -----------------------------------------------------------------------
def _finite(value) -> bool:
    import numpy as np

    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return math.isfinite(value)
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return bool(np.isfinite(value).all())
    if isinstance(value, (tuple, list)):
        return all(_finite(v) for v in value)
    return True


def _run(kind: str, data, tmp: Path):
    """Run one case; returns (kind of outcome, detail)."""
    import numpy as np

    import jumpbot_pin as jp
    from jumpbot_pin.errors import JumpbotError

    try:
        if kind == "cli":
            from jumpbot_pin.cli import main

            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = main(data)
            lines = [line for line in err.getvalue().splitlines() if line.strip() and "\r" not in line]
            if "Traceback" in err.getvalue():
                return "traceback", err.getvalue()[-300:]
            if code not in (0, 1, 2):
                return "bad exit", f"exit {code}"
            if code and len(lines) > 1:
                return "noisy", f"{len(lines)} lines: {lines[0][:120]}"
            return "clean", f"exit {code}"
        if kind == "load":
            robot = jp.load(**data)
            return ("clean", "") if _finite(robot.mass) else ("non-finite", "mass")
        if kind == "target":
            jp.JumpTarget(**data)
            return "clean", "accepted"
        if kind == "simulate":
            robot = _robot()
            kwargs = {"t_final": 0.02, **data}
            t_final = kwargs.pop("t_final")
            q0 = np.array([0.0, 0.0, 0.6, -0.9, 1.2, -0.6])
            result = jp.simulate(robot, lambda *a: np.zeros(3), q0, np.zeros(6), t_final, "ground", **kwargs)
            return ("clean", "") if _finite(result.q) else ("non-finite", "q")
        if kind == "model":
            model_name, function, seed = data
            local = np.random.default_rng(seed)
            robot = _robot()
            model = getattr(robot, model_name)
            n = model.nq

            def hostile(size):
                x = local.normal(size=size) * (
                    10.0 ** local.uniform(-3, 308) if local.random() < 0.5 else 1.0
                )
                if local.random() < 0.15:
                    x = x.astype(object)
                    x[local.integers(size)] = local.choice([True, None, "1", float("nan"), 10**400])
                if local.random() < 0.1:
                    x = x[: local.integers(size)]
                return x

            scale = 0.0
            args = []
            for kind in MODEL_FUNCTIONS[function]:
                if kind == "f":
                    args.append(str(local.choice(FRAMES + ("nowhere", ""))))
                else:
                    x = hostile(3 if kind == "t" else n)
                    scale = max(
                        scale, float(np.max(np.abs(x.astype(float)), initial=0.0)) if x.dtype != object else 0
                    )
                    args.append(x)
            out = getattr(model, function)(*args)
            return ("clean", "") if _finite(out) else ("non-finite", f"largest input {scale:.1e}")
        if kind == "urdf":
            path = _mutated_urdf(tmp, data)
            robot = jp.load(path)
            return ("clean", "") if _finite(robot.mass) else ("non-finite", "mass")
        if kind == "result":
            path = _mutated_archive(tmp, data, _result_file(tmp))
            result = jp.SimulationResult.load(path)
            return ("clean", "") if _finite(result.q) else ("non-finite", "q")
        if kind == "plan":
            from jumpbot_pin.optimization.plan import OptimalPlan

            path = _mutated_archive(tmp, data, _plan_file(tmp))
            plan = OptimalPlan.load(path)
            return ("clean", "") if _finite(plan.q) else ("non-finite", "q")
        raise AssertionError(kind)
    except JumpbotError:
        return "clean", "refused"
    except Exception as exc:  # noqa: BLE001 - a raw exception is what the campaign looks for
        return (
            "traceback",
            f"{type(exc).__name__}: {str(exc)[:120]} @ {traceback.extract_tb(exc.__traceback__)[-1].name}",
        )


_cache: dict = {}


def _robot():
    if "robot" not in _cache:
        import jumpbot_pin as jp

        _cache["robot"] = jp.load()
    return _cache["robot"]


def _mutated_urdf(tmp: Path, data) -> Path:
    text = URDF.read_text(encoding="utf-8")
    path = tmp / f"mutated-{os.getpid()}.urdf"
    with contextlib.suppress(FileNotFoundError):
        path.unlink()
    if data[0] == "value":
        _, start, end, value = data
        path.write_text(text[:start] + value + text[end:], encoding="utf-8")
    elif data[0] == "drop":
        _, tag, which = data
        spans = [m.span() for m in re.finditer(rf"<{tag}\b[^>]*/>|<{tag}\b.*?</{tag}>", text, re.S)]
        start, end = spans[which % len(spans)]
        path.write_text(text[:start] + text[end:], encoding="utf-8")
    elif data[0] == "encoding":
        path.write_bytes(text.encode(data[1]))
    elif data[0] == "bytes":
        local = random.Random(data[1])
        raw = bytearray(text.encode())
        for _ in range(local.randrange(1, 8)):
            raw[local.randrange(len(raw))] = local.randrange(256)
        path.write_bytes(bytes(raw))
    elif data[0] == "fifo":
        os.mkfifo(path)
    return path


def _result_file(tmp: Path) -> Path:
    path = tmp / "result.npz"
    if not path.exists():
        import numpy as np

        import jumpbot_pin as jp

        result = jp.simulate(
            _robot(),
            lambda *a: np.zeros(3),
            np.array([0.0, 0.0, 0.6, -0.9, 1.2, -0.6]),
            np.zeros(6),
            0.05,
            "ground",
        )
        result.save(path)
    return path


def _plan_file(tmp: Path) -> Path:
    path = tmp / "plan.npz"
    if not path.exists():
        import numpy as np

        from jumpbot_pin.optimization.plan import OptimalPlan, SolveReport

        n, m = 6, 5
        ref = {
            name: (np.linspace(0, 0.1, m), np.zeros((m, 4)), np.zeros((m, 4)), np.zeros((m, 4)))
            for name in ("push_off", "flight", "landing")
        }
        OptimalPlan(
            objective="height",
            actuators="re40",
            t=np.linspace(0, 0.5, n),
            phase=np.array(["push_off"] * 2 + ["flight"] * 2 + ["landing"] * 2),
            q=np.zeros((n, 6)),
            v=np.zeros((n, 6)),
            tau=np.zeros((n, 3)),
            tip_force=np.zeros((n, 2)),
            heel_force=np.zeros(n),
            durations=np.array([0.2, 0.2, 0.1]),
            apex=0.3,
            distance=0.0,
            report=SolveReport("Solve_Succeeded", True, 10, 1.0, 0.5, 1e-9, -0.3, 100, 80),
            reference=ref,
            settings={},
        ).save(path)
    return path


def _mutated_archive(tmp: Path, seed: int, source: Path) -> Path:
    local = random.Random(seed)
    raw = bytearray(source.read_bytes())
    how = local.choice(["truncate", "flip", "flip", "zero", "append"])
    if how == "truncate":
        raw = raw[: local.randrange(len(raw))]
    elif how == "flip":
        for _ in range(local.randrange(1, 4)):
            raw[local.randrange(len(raw))] ^= 1 << local.randrange(8)
    elif how == "zero":
        start = local.randrange(len(raw))
        raw[start : start + local.randrange(1, 64)] = bytes(min(64, len(raw) - start))[
            : len(raw[start : start + 64])
        ]
    else:
        raw += bytes(local.randrange(256) for _ in range(64))
    path = tmp / f"mutated-{os.getpid()}-{seed}.npz"
    path.write_bytes(bytes(raw))
    return path


def _worker(tasks, results, tmp: str) -> None:
    os.environ.setdefault("JUMPBOT_ENGINE", "auto")
    for index, kind, data in iter(tasks.get, None):
        start = time.perf_counter()
        outcome, detail = _run(kind, data, Path(tmp))
        results.put((index, outcome, detail, time.perf_counter() - start))


def _accepted_work(case) -> bool:
    """Whether a command-line case that ran out of time asked for valid work: its option a finite number."""
    kind, data = case
    if kind != "cli" or "=" not in data[-1]:
        return False
    try:
        return math.isfinite(float(data[-1].split("=", 1)[1]))
    except ValueError:
        return False


def _prepare(tmp: Path) -> None:
    os.mkfifo(tmp / "fifo")
    user = tmp / "user-folder"
    user.mkdir()
    (user / "thesis.tex").write_text("mine\n")


def run_campaign(quick: bool = False, seed: int = 2026, per_surface: int | None = None, limit=CASE_LIMIT):
    """Run the campaign; returns {surface: Counter of outcomes} and the list of failures."""
    rng = random.Random(seed)
    counts: dict[str, collections.Counter] = {}
    failures = []
    with tempfile.TemporaryDirectory(prefix="jumpbot-campaign-") as tmp_name:
        tmp = Path(tmp_name)
        _prepare(tmp)
        cases = []
        for surface, make in SURFACES.items():
            listed = list(make(tmp, rng))
            if quick:
                listed = rng.sample(listed, min(per_surface or 25, len(listed)))
            cases += [(surface, name, case) for name, case in listed]
        ctx = mp.get_context("spawn")
        results = ctx.Queue()
        index = 0
        while index < len(cases):
            tasks = ctx.Queue()
            # not daemonic: a study's Dask cluster starts processes of its own
            worker = ctx.Process(target=_worker, args=(tasks, results, tmp_name))
            worker.start()
            for k in range(index, len(cases)):
                tasks.put((k, cases[k][2][0], cases[k][2][1]))
            tasks.put(None)
            while index < len(cases):
                surface, name, _ = cases[index]
                try:
                    k, outcome, detail, took = results.get(timeout=limit)
                except Exception:  # noqa: BLE001 - queue.Empty: a hang, or the worker died
                    outcome = "crash" if not worker.is_alive() else "hang"
                    detail = f"exit {worker.exitcode}" if outcome == "crash" else f"over {limit:g} s"
                    if outcome == "hang" and _accepted_work(cases[index][2]):
                        outcome = (
                            "long"  # a valid request for much work (a study of 1_000 trials): not a defect
                        )
                    worker.kill()
                    worker.join()
                    counts.setdefault(surface, collections.Counter())[outcome] += 1
                    if outcome != "long":
                        failures.append(
                            {"surface": surface, "case": name, "outcome": outcome, "detail": detail}
                        )
                    index += 1
                    break  # a new worker for the rest
                assert k == index
                counts.setdefault(surface, collections.Counter())[outcome] += 1
                if outcome not in ("clean", "long"):
                    failures.append({"surface": surface, "case": name, "outcome": outcome, "detail": detail})
                index += 1
            else:
                worker.join(timeout=10)
                if worker.is_alive():
                    worker.kill()
    return counts, failures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a seeded sample of each surface")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--per-surface", type=int, default=None, help="with --quick: cases per surface")
    parser.add_argument("--json", type=Path, default=None, help="write the counts and failures here")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    counts, failures = run_campaign(args.quick, args.seed, args.per_surface)
    for surface, counter in counts.items():
        tried = sum(counter.values())
        others = ", ".join(f"{kind} {n}" for kind, n in sorted(counter.items()) if kind != "clean")
        print(f"{surface:6s} tried {tried:5d}  clean {counter['clean']:5d}  {others}")
    for failure in failures:
        print(f"  {failure['outcome']:10s} {failure['case']}: {failure['detail']}")
    print(f"{time.perf_counter() - start:.0f} s")
    if args.json:
        args.json.write_text(json.dumps({"counts": counts, "failures": failures}, indent=1) + "\n")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
