"""Items 2-4: LocalCluster start/stop, per-task overhead, worker warm-up, throughput (serial, 1, 2 workers),
and the bit-for-bit table across worker counts.

    PYTHONPATH=/tmp/spike14/pkgs:docs/spikes/robustness .venv/bin/python docs/spikes/robustness/cluster_bench.py [N]
"""
import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
os.environ["PYTHONPATH"] = os.pathsep.join(["/tmp/spike14/pkgs", str(HERE), os.environ.get("PYTHONPATH", "")])
sys.path[:0] = ["/tmp/spike14/pkgs", str(HERE)]

import numpy as np  # noqa: E402
from distributed import Client, LocalCluster, WorkerPlugin, as_completed  # noqa: E402

import common  # noqa: E402

N = int(sys.argv[1]) if len(sys.argv) > 1 else 40
ROOT = 2026


class WarmUp(WorkerPlugin):
    """Loads the nominal robot and plan once per worker process, before its first task."""

    def setup(self, worker):
        import common as c

        t = time.perf_counter()
        c.nominal_plan()
        c.plant_robot(None, None, 1.0)
        worker.warmup_s = time.perf_counter() - t


def warm_cost(dask_worker):
    return getattr(dask_worker, "warmup_s", None)


def run_study(client, ids):
    futures = [client.submit(common.run_sample, i, ROOT, key=f"sample-{i}") for i in ids]
    rows = []
    for fut in as_completed(futures):
        rows.append(fut.result())
        fut.release()
    return rows


def main():
    # the SeedSequence shortcut used by common.sample_params is the same stream as spawn()
    kids = np.random.SeedSequence(ROOT).spawn(5)
    assert all(np.random.SeedSequence(ROOT, spawn_key=(i,)).generate_state(4).tolist()
               == k.generate_state(4).tolist() for i, k in enumerate(kids))

    # serial reference (this process; robot/plan loaded once up front)
    t = time.perf_counter(); common.nominal_plan(); warm_serial = time.perf_counter() - t
    t = time.perf_counter(); serial = [common.run_sample(i, ROOT) for i in range(N)]; t_serial = time.perf_counter() - t
    print(f"serial: warm-up (load + plan) {warm_serial:.2f} s; {N} samples {t_serial:.1f} s "
          f"= {60 * N / t_serial:.1f} samples/min")
    tables = {"serial": common.table_bytes(serial)}
    rates = {"serial": 60 * N / t_serial}

    for n in (1, 2):
        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        t_start = time.perf_counter() - t0
        # trivial-task overhead: 200 tasks submitted together, and 50 round trips one by one
        t = time.perf_counter(); client.gather(client.map(common.trivial, range(200), pure=False))
        batch = (time.perf_counter() - t) / 200
        t = time.perf_counter()
        for i in range(50):
            client.submit(common.trivial, i, pure=False).result()
        rtt = (time.perf_counter() - t) / 50
        t = time.perf_counter(); client.register_plugin(WarmUp(), name="warmup"); t_plugin = time.perf_counter() - t
        warm = client.run(warm_cost)
        t = time.perf_counter(); rows = run_study(client, range(N)); t_study = time.perf_counter() - t
        pids = sorted({r["pid"] for r in rows})
        t = time.perf_counter(); client.close(); cluster.close(); t_stop = time.perf_counter() - t
        rates[n] = 60 * N / t_study
        tables[n] = common.table_bytes(rows)
        print(f"{n} worker(s): start {t_start:.2f} s, stop {t_stop:.2f} s; trivial task {1e3 * batch:.2f} ms "
              f"(batched) / {1e3 * rtt:.2f} ms (round trip); plugin {t_plugin:.2f} s, worker warm-up "
              f"{[round(v, 2) for v in warm.values()]} s; {N} samples {t_study:.1f} s = {rates[n]:.1f} samples/min "
              f"on pids {pids}")
    print(f"scaling 2 vs 1 worker: {rates[2] / rates[1]:.2f}x; 1 worker vs serial {rates[1] / rates['serial']:.2f}x")
    same = len({v for v in tables.values()}) == 1
    print(f"tables bit-identical (serial, 1, 2 workers): {same}")
    landed = sum(r["landed"] for r in serial)
    print(f"landed {landed}/{N}; 1000 samples at 2 workers ≈ {1000 / rates[2]:.1f} min")
    (Path("/tmp/spike14") / "table_cluster.txt").write_bytes(tables[2])


if __name__ == "__main__":
    main()
