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
import shutil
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


class GenerationError(Exception):
    """Why the files could not be generated (one line for the command line)."""


def main(out: Path) -> None:
    """Generate into a temporary folder, then copy the six files to ``out`` (nothing written on failure)."""
    if out.exists() and not out.is_dir():
        raise GenerationError(f"output folder {out} is a file")
    compiler = os.environ.get("CXX", "g++")
    if shutil.which(compiler) is None:
        raise GenerationError(f"no C++ compiler {compiler!r} (set CXX)")
    prefix = Path(cmeel.__file__).parent.parent / "cmeel.prefix"
    if not (prefix / "include" / "pinocchio").is_dir():
        prefix = Path(subprocess.check_output([sys.executable, "-m", "cmeel", "cmake"], text=True).strip())
    casadi_dir = Path(casadi.__file__).parent
    with tempfile.TemporaryDirectory() as tmp:
        exe, generated = Path(tmp) / "generate_aba", Path(tmp) / "generated"
        generated.mkdir()
        command = [
            compiler, "-std=c++17", "-O1", *DEFINES,
            f"-I{prefix / 'include'}", f"-I{prefix / 'include' / 'eigen3'}", f"-I{casadi_dir / 'include'}",
            str(ROOT / "cpp" / "generate" / "generate_aba.cpp"),
            f"-L{casadi_dir}", "-lcasadi", f"-Wl,-rpath,{casadi_dir}", "-o", str(exe),
        ]
        print("compiling the generator (about 2 min) ...", flush=True)
        if subprocess.run(command).returncode != 0:
            raise GenerationError("the generator did not compile (its errors above)")
        if subprocess.run([str(exe), str(generated)]).returncode != 0:
            raise GenerationError("the generator failed (its message above)")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise GenerationError(f"cannot make the output folder {out}: {exc.strerror}") from None
        for path in sorted(generated.glob("aba_*.[ch]")):
            shutil.copyfile(path, out / path.name)
            target = out / path.name
            print(f"wrote {target.relative_to(ROOT) if target.is_relative_to(ROOT) else target}")


if __name__ == "__main__":
    try:
        main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "cpp" / "generated")
    except GenerationError as error:
        print(f"generate_dynamics: error: {error}", file=sys.stderr)
        sys.exit(1)
