"""Item 5: kill a study's driver (and its LocalCluster) after N rows are on disk, resume, compare tables.

The reference is an uninterrupted run of the same study in another folder.
"""
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = ["/tmp/spike14/pkgs", str(HERE)]
import common  # noqa: E402
import study  # noqa: E402

N, KILL_AFTER = int(sys.argv[1]) if len(sys.argv) > 1 else 40, 12
base = Path("/tmp/spike14/resume")
shutil.rmtree(base, ignore_errors=True)
ref, cut = base / "ref", base / "cut"
env = dict(os.environ, PYTHONPATH=f"/tmp/spike14/pkgs:{HERE}")
cmd = [sys.executable, str(HERE / "study.py")]

subprocess.run(cmd + [str(ref), "--samples", str(N)], env=env, check=True, capture_output=True)
proc = subprocess.Popen(cmd + [str(cut), "--samples", str(N)], env=env, start_new_session=True,
                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
while len(study.read_rows(cut)) < KILL_AFTER and proc.poll() is None:
    time.sleep(0.05)
os.killpg(proc.pid, signal.SIGKILL)  # the driver and the LocalCluster processes it started (its own group)
proc.wait()
have = len(study.read_rows(cut))
t_kill = time.perf_counter()
left = ["?"]
while left and time.perf_counter() - t_kill < 20:
    left = subprocess.run(["pgrep", "-g", str(proc.pid)], capture_output=True, text=True).stdout.split()
    time.sleep(0.1)
print(f"killed after {have} rows on disk; its process group empty after {time.perf_counter() - t_kill:.1f} s "
      f"(left: {left})")
out = subprocess.run(cmd + [str(cut), "--samples", str(N), "--resume"], env=env, check=True,
                     capture_output=True, text=True).stdout
print("resume:", " | ".join(line for line in out.splitlines() if "written" not in line))
a, b = study.read_rows(ref), study.read_rows(cut)
print(f"rows: reference {len(a)}, resumed {len(b)}; parts in resumed folder: {len(list(cut.glob('part-*')))}")
print("identical:", common.table_bytes(a) == common.table_bytes(b))
c = Path("/tmp/spike14/table_cluster.txt")
if c.exists() and N == 40:
    print("identical to cluster_bench's in-memory table:", c.read_bytes() == common.table_bytes(a))
