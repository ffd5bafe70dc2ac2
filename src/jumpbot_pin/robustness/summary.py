"""What a Monte Carlo study says: the success rate with its uncertainty, the distributions, the worst cases.

All functions take the study's rows (:func:`~jumpbot_pin.robustness.trial.run_trial`) as plain dicts.
The success rate's interval is Wilson's 95 % score interval (it stays inside [0, 1] and is honest for rates
near 1, where the normal approximation is not).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["study_summary", "wilson_interval", "worst_cases"]

#: the z of a two-sided 95 % interval
_Z95 = 1.959963984540054


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """Wilson's 95 % interval of a rate from ``successes`` of ``n`` (n > 0)."""
    if n <= 0:
        return (math.nan, math.nan)
    p = successes / n
    z2 = _Z95 * _Z95
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = _Z95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def _stats(values) -> dict:
    x = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if x.size == 0:
        return {"n": 0}
    return {
        "n": int(x.size),
        "mean": float(np.mean(x)),
        "std": float(np.std(x)),
        "min": float(np.min(x)),
        "p5": float(np.percentile(x, 5)),
        "p50": float(np.percentile(x, 50)),
        "p95": float(np.percentile(x, 95)),
        "max": float(np.max(x)),
    }


def study_summary(rows: list[dict]) -> dict:
    """Success rate (with its 95 % interval), how the failures ended, and the outcome distributions."""
    n = len(rows)
    wins = sum(bool(r["success"]) for r in rows)
    failures = [r for r in rows if not r["success"]]
    ends: dict[str, int] = {}
    for r in failures:
        key = "simulation error" if r["error"] else ("fell" if r["fell"] else f"not standing ({r['finish']})")
        ends[key] = ends.get(key, 0) + 1
    low, high = wilson_interval(wins, n)
    return {
        "trials": n,
        "successes": wins,
        "success_rate": wins / n if n else math.nan,
        "success_rate_95": [low, high],
        "failures": ends,
        "jump_height_m": _stats(r["jump_height_m"] for r in rows),
        "height_error_m": _stats(r["height_error_m"] for r in rows),
        "peak_current_A": _stats(r["peak_current_A"] for r in rows),
        "zmp_margin_m": _stats(r["zmp_margin_m"] for r in rows if r["success"]),
        "com_drift_x_m": _stats(r["com_drift_x_m"] for r in rows),
        "torque_limit_hits": _stats(
            float(r["torque_limit_hits"]) for r in rows if r["torque_limit_hits"] >= 0
        ),
    }


def worst_cases(rows: list[dict], count: int = 5) -> list[dict]:
    """The ``count`` worst trials: failures first (lowest jump first), then the smallest ZMP margins.

    Each: sample_id, seed (``jumpbot jump --replay SEED`` reproduces it), why, jump height, ZMP margin.
    """

    def badness(r):
        if not r["success"]:
            height = r["jump_height_m"]
            return (0, height if height is not None and math.isfinite(height) else -1.0)
        margin = r["zmp_margin_m"]
        return (1, margin if margin is not None and math.isfinite(margin) else math.inf)

    out = []
    for r in sorted(rows, key=badness)[:count]:
        if r["error"]:
            why = r["error"]
        elif not r["success"]:
            why = "fell" if r["fell"] else f"did not stand at rest (ended {r['finish']})"
        else:
            why = "landed; smallest ZMP margin"
        out.append(
            {
                "sample_id": int(r["sample_id"]),
                "seed": int(r["seed"]),
                "success": bool(r["success"]),
                "why": why,
                "jump_height_m": r["jump_height_m"],
                "zmp_margin_m": r["zmp_margin_m"],
            }
        )
    return out
