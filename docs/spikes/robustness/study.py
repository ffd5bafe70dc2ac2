"""Items 5-6: a Monte Carlo study that streams its rows to Parquet part files and can resume.

    PYTHONPATH=/tmp/spike14/pkgs:docs/spikes/robustness .venv/bin/python docs/spikes/robustness/study.py \
        OUT_DIR --samples 40 [--workers 2 | --scheduler tcp://HOST:PORT] [--resume] [--batch 5] [--seed 2026]

Rows are written as they complete (distributed.as_completed), a part file per batch, each written to a
temporary name and renamed (an interrupted write leaves no half file). --resume reads the parts, and submits
only the sample ids that have no row. A sample's row is a function of (seed, sample id) only.
"""
import argparse
import os
import sys
import time
import uuid
from pathlib import Path

HERE = Path(__file__).resolve().parent
os.environ["PYTHONPATH"] = os.pathsep.join(["/tmp/spike14/pkgs", str(HERE), os.environ.get("PYTHONPATH", "")])
sys.path[:0] = ["/tmp/spike14/pkgs", str(HERE)]

import pyarrow as pa  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402

import common  # noqa: E402

SCHEMA = pa.schema([
    ("sample_id", pa.int64()), ("seed", pa.uint64()), ("gear_efficiency", pa.float64()),
    ("supply_voltage", pa.float64()), ("torque_scale", pa.float64()), ("delay", pa.int64()),
    ("landed", pa.bool_()), ("fell", pa.bool_()), ("jump_height_m", pa.float64()),
    ("peak_current_A", pa.float64()), ("torque_limit_hits", pa.int64()), ("finish", pa.string()),
    ("error", pa.string()), ("wall_s", pa.float64()), ("pid", pa.int64()),
])


def read_rows(out: Path) -> list[dict]:
    parts = sorted(out.glob("part-*.parquet"))
    if not parts:
        return []
    rows = pa.concat_tables([pq.read_table(p, schema=SCHEMA) for p in parts]).to_pylist()
    by_id = {r["sample_id"]: r for r in rows}  # a sample written twice (resumed mid-batch) is the same row
    return [by_id[k] for k in sorted(by_id)]


def write_part(out: Path, rows: list[dict]) -> None:
    name = f"part-{time.time_ns()}-{uuid.uuid4().hex[:8]}.parquet"
    tmp = out / f".{name}.tmp"
    pq.write_table(pa.Table.from_pylist(rows, schema=SCHEMA), tmp)
    os.replace(tmp, out / name)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("out", type=Path)
    ap.add_argument("--samples", type=int, default=40)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scheduler")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--batch", type=int, default=5)
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    done = {r["sample_id"] for r in read_rows(a.out)} if a.resume else set()
    if not a.resume and any(a.out.glob("part-*.parquet")):
        sys.exit(f"{a.out} has results: pass --resume or use an empty folder")
    todo = [i for i in range(a.samples) if i not in done]
    print(f"{len(done)} done, {len(todo)} to run", flush=True)

    from distributed import Client, LocalCluster, as_completed

    t0 = time.perf_counter()
    if a.scheduler:
        cluster, client = None, Client(a.scheduler)
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    print(f"connected in {time.perf_counter() - t0:.2f} s to {len(client.scheduler_info()['workers'])} workers",
          flush=True)
    t0 = time.perf_counter()
    futures = [client.submit(common.run_sample, i, a.seed, key=f"s{a.seed}-{i}") for i in todo]
    buffer, written = [], 0
    for fut in as_completed(futures):
        buffer.append(fut.result())
        fut.release()
        if len(buffer) >= a.batch:
            write_part(a.out, buffer)
            written += len(buffer)
            buffer = []
            print(f"written {written}/{len(todo)}", flush=True)
    if buffer:
        write_part(a.out, buffer)
        written += len(buffer)
    dt = time.perf_counter() - t0
    print(f"{written} samples in {dt:.1f} s = {60 * written / max(dt, 1e-9):.1f} samples/min", flush=True)
    client.close()
    if cluster is not None:
        cluster.close()


if __name__ == "__main__":
    main()
