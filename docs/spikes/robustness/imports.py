"""Item 1: versions and cold import times of dask.distributed and pyarrow (each in a fresh interpreter)."""
import subprocess
import sys

PKGS = "/tmp/spike14/pkgs"
SNIPPETS = {
    "numpy (baseline)": "import numpy",
    "jumpbot_pin": "import jumpbot_pin, jumpbot_pin.jump.run",
    "dask": "import dask",
    "distributed": "import distributed",
    "pyarrow + parquet": "import pyarrow, pyarrow.parquet",
    "all of the above": "import jumpbot_pin.jump.run, distributed, pyarrow.parquet",
}
for name, code in SNIPPETS.items():
    times = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", f"import sys,time; sys.path.insert(0,{PKGS!r}); "
                              f"t=time.perf_counter(); {code}; print(time.perf_counter()-t)"],
                             capture_output=True, text=True, check=True)
        times.append(float(out.stdout))
    print(f"{name:20s} min {min(times):.3f} s  (runs {', '.join(f'{t:.3f}' for t in times)})")
import importlib.metadata as md  # noqa: E402
from pathlib import Path  # noqa: E402
for d in sorted(Path(PKGS).glob("*.dist-info")):
    print("target:", d.name.removesuffix(".dist-info"))
for name in ("tornado", "psutil", "pyyaml", "packaging", "sortedcontainers"):
    print("from the venv:", name, md.version(name))
