"""Monte Carlo robustness and study throughput on Dask: the paper's law and the robust one, side by side.

1. Throughput: the same trials (the default jump on the realistic perturbation set, robust controller) in
   this process, on a LocalCluster of 1 worker and of 2 workers, one after the other in one run — trials
   per minute and the ratios; the tables' digests must agree.
2. The study: ``--samples`` trials (default 1000) of each controller on the same robots, on 2 workers —
   success rates with Wilson 95 % intervals, how the failures ended, height error, peak current, ZMP margin
   and the spread of the lift-off COG drift, and the wall time.

Run: ``.venv/bin/python -m benchmarks.robustness [--samples N] [--out DIR]`` (``--quick``: 8 trials,
throughput on 6). Results: ``benchmarks/robustness.json`` (or ``--out``).
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from benchmarks import environment_line, write_result
from jumpbot_pin.robustness import TrialSpec, run_trial
from jumpbot_pin.robustness.engine import run_study
from jumpbot_pin.robustness.summary import study_summary, worst_cases
from jumpbot_pin.robustness.table import table_digest


def throughput(trials: int) -> dict:
    spec = TrialSpec(controller="robust").to_dict()
    out, digests = {}, set()
    for label, workers in (("serial", 0), ("1 worker", 1), ("2 workers", 2)):
        folder = Path(tempfile.mkdtemp(prefix="jumpbot-throughput-"))
        try:
            run = run_study(run_trial, spec, range(trials), folder, workers=workers)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        digests.add(table_digest(run.rows))
        out[label] = {"wall_time_s": run.wall_time, "trials_per_minute": run.rate}
        print(f"  {label:10s} {trials} trials in {run.wall_time:6.1f} s = {run.rate:6.1f} trials/min")
    assert len(digests) == 1, "the tables differ between engines"
    out["two_vs_one"] = out["2 workers"]["trials_per_minute"] / out["1 worker"]["trials_per_minute"]
    print(f"  2 workers / 1 worker: {out['two_vs_one']:.2f}x (same table: yes)")
    return out


def study(samples: int, workers: int, keep: Path | None) -> dict:
    out = {}
    for name in ("paper", "robust"):
        folder = Path(tempfile.mkdtemp(prefix=f"jumpbot-study-{name}-")) if keep is None else keep / name
        spec = TrialSpec(controller=name).to_dict()
        run = run_study(run_trial, spec, range(samples), folder, workers=workers, resume=True, progress=True)
        s = study_summary(run.rows)
        out[name] = {"summary": s, "worst_cases": worst_cases(run.rows), "wall_time_s": run.wall_time}
        low, high = s["success_rate_95"]
        print(
            f"  {name:6s} success {s['successes']}/{s['trials']} = {100 * s['success_rate']:.1f} % "
            f"(95 % {100 * low:.1f}-{100 * high:.1f}); failures {s['failures']}; "
            f"height error {1000 * s['height_error_m']['mean']:+.1f} "
            f"± {1000 * s['height_error_m']['std']:.1f} mm; "
            f"peak current p95 {s['peak_current_A']['p95']:.1f} A; ZMP margin p5 "
            f"{1000 * s['zmp_margin_m'].get('p5', float('nan')):.1f} mm; COG drift std "
            f"{1000 * s['com_drift_x_m']['std']:.1f} mm; {run.wall_time:.0f} s"
        )
        if keep is None:
            shutil.rmtree(folder, ignore_errors=True)
    return out


def main(
    quick: bool = False, samples: int = 1000, out_dir: Path | None = None, keep: Path | None = None
) -> None:
    print(environment_line())
    n = 8 if quick else samples
    print(f"throughput ({6 if quick else 60} trials each, one run):")
    result = {"throughput": throughput(6 if quick else 60)}
    print(f"study: {n} perturbed robots (realistic set), 0.10 m jump, RE 40, 2 workers:")
    result["study"] = study(n, 2, keep)
    result["samples"] = n
    write_result(result, "robustness", quick, out_dir)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--keep", type=Path, default=None, help="keep the study folders here (resumable)")
    args = parser.parse_args()
    main(args.quick, args.samples, args.out, args.keep)
