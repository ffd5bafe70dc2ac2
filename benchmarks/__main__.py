"""Run the benchmarks: ``python -m benchmarks [--quick] [--only NAME ...] [--out DIR]``.

Each benchmark is a module of this package with a ``main(quick: bool)`` function (and optionally an
``out_dir`` keyword for where it writes pictures and JSON). Modules that are not there are skipped with a
message. Versions and the machine are printed once, at the top.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from . import environment

#: benchmark modules, in the order they run
BENCHMARKS = (
    "fig3",
    "growth",
    "api_calls",
    "simulation_speed",
    "control_loop",
    "compiled_core",
    "optimizer",
    "robustness",
)


def get_argument_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="a smoke run of a few seconds (few repeats, n ≤ 3)"
    )
    parser.add_argument(
        "--only", nargs="+", metavar="NAME", choices=BENCHMARKS, help="run only these benchmarks"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder for pictures and JSON (default: benchmarks/, or out/benchmarks-quick with --quick)",
    )
    return parser


def _load(name: str):
    """The benchmark module, or None when it does not exist (other import errors propagate)."""
    qualified = f"{__package__ or 'benchmarks'}.{name}"
    try:
        return importlib.import_module(qualified)
    except ModuleNotFoundError as exc:
        if exc.name == qualified:
            return None
        raise


def main(argv: Sequence[str] | None = None) -> int:
    args = get_argument_parser().parse_args(argv)
    names = args.only or BENCHMARKS
    env = environment()
    print(
        f"python {env['python']} | pin {env['pinocchio']} | numpy {env['numpy']} | sympy {env['sympy']} | "
        f"mujoco {env['mujoco']} | matplotlib {env['matplotlib']}"
    )
    print(f"{env['processor']} | {env['cpu_count']} CPUs | {env['platform']}")
    failed = []
    for name in names:
        module = _load(name)
        print(f"\n=== {name} " + "=" * max(0, 70 - len(name)))
        if module is None or not hasattr(module, "main"):
            print(f"skipped: benchmarks.{name} is not available")
            continue
        kwargs = {}
        if args.out is not None and "out_dir" in inspect.signature(module.main).parameters:
            kwargs["out_dir"] = args.out
        start = time.perf_counter()
        try:
            module.main(args.quick, **kwargs)
        except Exception as exc:  # report and go on with the other benchmarks
            print(f"FAILED: {name}: {type(exc).__name__}: {exc}", file=sys.stderr)
            failed.append(name)
        print(f"--- {name}: {time.perf_counter() - start:.1f} s")
    if failed:
        print(f"failed benchmarks: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
