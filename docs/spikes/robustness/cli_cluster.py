"""Item 6: a real `dask scheduler` and two `dask worker` processes on localhost, started by subprocess;
the study run through Client(address) (study.py --scheduler) must give the same table as a LocalCluster run.
"""
import os
import re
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

N = int(sys.argv[1]) if len(sys.argv) > 1 else 40
env = dict(os.environ, PYTHONPATH=f"/tmp/spike14/pkgs:{HERE}")
dask_cli = [sys.executable, "-m", "dask"]  # = /tmp/spike14/pkgs/bin/dask; `python -m dask` needs no PATH
base = Path("/tmp/spike14/cli")
shutil.rmtree(base, ignore_errors=True)
base.mkdir(parents=True)
procs = []


def start(args, log):
    p = subprocess.Popen(dask_cli + args, env=env, stdout=open(base / log, "w"), stderr=subprocess.STDOUT,
                         start_new_session=True, cwd=base)
    procs.append(p)
    return p


def wait_for(log, pattern, timeout=60):
    t = time.perf_counter()
    while time.perf_counter() - t < timeout:
        m = re.search(pattern, (base / log).read_text())
        if m:
            return m
        time.sleep(0.05)
    raise TimeoutError(log)


try:
    t0 = time.perf_counter()
    start(["scheduler", "--port", "0", "--host", "127.0.0.1", "--no-dashboard"], "scheduler.log")
    address = wait_for("scheduler.log", r"Scheduler at:\s+(tcp://[0-9.:]+)")[1]
    t_sched = time.perf_counter() - t0
    for k in range(2):
        start(["worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
               "--name", f"w{k}"], f"worker{k}.log")
    from distributed import Client

    with Client(address) as c:
        c.wait_for_workers(2, timeout=60)
    t_all = time.perf_counter() - t0
    print(f"scheduler up in {t_sched:.2f} s at {address}; 2 workers registered after {t_all:.2f} s")
    out = subprocess.run([sys.executable, str(HERE / "study.py"), str(base / "run"), "--samples", str(N),
                          "--scheduler", address], env=env, check=True, capture_output=True, text=True).stdout
    print("study:", " | ".join(line for line in out.splitlines() if "written" not in line))
    rows = study.read_rows(base / "run")
    print(f"rows {len(rows)} on pids {sorted({r['pid'] for r in rows})}")
    ref = Path("/tmp/spike14/resume/ref")
    if ref.exists():
        print("identical to the LocalCluster run:", common.table_bytes(rows) == common.table_bytes(study.read_rows(ref)))
finally:
    t = time.perf_counter()
    for p in reversed(procs):  # workers first, then the scheduler; each by its own process group id
        os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    print(f"stopped in {time.perf_counter() - t:.2f} s; exit codes {[p.returncode for p in procs]}")
