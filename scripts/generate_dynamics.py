#!/usr/bin/env python3
"""Write cpp/generated/aba_{air,ground,flat}.{c,h}: Pinocchio's ABA on the planar chains, code-generated.

    .venv/bin/python scripts/generate_dynamics.py [output folder]

Compiles cpp/generate/generate_aba.cpp (pinocchio::aba on casadi::SX; Pinocchio's headers from the pin
wheel's cmeel prefix, CasADi's from the casadi wheel: the project's pinned versions) and runs it. The
generated files are committed; the normal build compiles them and needs no CasADi. Run this again after
changing the generator or the pins of pin or casadi (tests/test_compiled_core.py checks the generated ABA
against pinocchio::aba).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi
import cmeel

ROOT = Path(__file__).resolve().parents[1]
# (pinocchio's CMake target sets these for its boost::variant of 25 joint types)
DEFINES = [
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
    "-DNDEBUG",
]


def main(out: Path) -> None:
    prefix = Path(cmeel.__file__).parent.parent / "cmeel.prefix"
    if not (prefix / "include" / "pinocchio").is_dir():
        prefix = Path(subprocess.check_output([sys.executable, "-m", "cmeel", "cmake"], text=True).strip())
    casadi_dir = Path(casadi.__file__).parent
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "generate_aba"
        command = [
            os.environ.get("CXX", "g++"), "-std=c++17", "-O1", *DEFINES,
            f"-I{prefix / 'include'}", f"-I{prefix / 'include' / 'eigen3'}", f"-I{casadi_dir / 'include'}",
            str(ROOT / "cpp" / "generate" / "generate_aba.cpp"),
            f"-L{casadi_dir}", "-lcasadi", f"-Wl,-rpath,{casadi_dir}", "-o", str(exe),
        ]
        print("compiling the generator (about 2 min) ...", flush=True)
        subprocess.run(command, check=True)
        subprocess.run([str(exe), str(out)], check=True)
    for path in sorted(out.glob("aba_*.[ch]")):
        print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "cpp" / "generated")
