"""Benchmarks of jumpbot-pin: the cost of dynamic models (the paper's Fig. 3 again), their growth with the
number of degrees of freedom, and the cost of the project's API, simulation and control loop.

Run them all with ``python -m benchmarks`` (``--quick`` for a few-second smoke run, ``--only NAME``).
"""

from __future__ import annotations

import importlib
import json
import os
import platform
import sys
from pathlib import Path

__all__ = ["environment", "environment_line", "write_result"]

_PACKAGES = ("pinocchio", "numpy", "sympy", "mujoco", "matplotlib")


def environment() -> dict[str, str]:
    """Versions (python and the packages benchmarked) and machine, as strings; "absent" if not installed."""
    info = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            info[name] = str(importlib.import_module(name).__version__)
        except ImportError:
            info[name] = "absent"
    info["platform"] = platform.platform()
    info["machine"] = platform.machine()
    info["processor"] = _cpu_name()
    info["cpu_count"] = str(os.cpu_count())
    if hasattr(os, "getloadavg"):
        info["load_average_1min"] = f"{os.getloadavg()[0]:.2f}"
    info["executable"] = sys.executable
    return info


def environment_line() -> str:
    """One line naming the versions and the machine, printed with every result."""
    e = environment()
    load = e.get("load_average_1min", "?")
    return (
        f"python {e['python']}, pin {e['pinocchio']}, numpy {e['numpy']}, sympy {e['sympy']}, "
        f"mujoco {e['mujoco']}; {e['processor']} ({e['cpu_count']} CPUs, load {load}), "
        f"{e['platform']}"
    )


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def write_result(result: dict, stem: str, quick: bool, out_dir: Path | None) -> Path:
    """Write ``result`` as ``STEM.json`` (``STEM-quick.json`` when quick) in out_dir or here; the path."""
    path = (out_dir or Path(__file__).parent) / (f"{stem}-quick.json" if quick else f"{stem}.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2, default=float) + "\n")
    print(f"written {path}")
    return path
