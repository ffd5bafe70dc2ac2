"""Item 7: the RE 40 default jump (0.10 m) with the nominal plan and controller on a perturbed plant."""
import sys
from pathlib import Path

sys.path[:0] = ["/tmp/spike14/pkgs", str(Path(__file__).resolve().parent)]
import common  # noqa: E402

CASES = {
    "nominal (η 0.85, 48 V)": {},
    "plant η 0.75 (envelope only)": {"gear_efficiency": 0.75},
    "plant η 0.70 (envelope only)": {"gear_efficiency": 0.70},
    "torque × 0.85 (unmodelled shortfall)": {"torque_scale": 0.85},
    "torque × 0.95": {"torque_scale": 0.95},
    "supply 40 V": {"supply_voltage": 40.0},
    "trunk mass +10 %": {"trunk_scale": 1.1},
    "delay 1 sample": {"delay": 1},
    "delay 2 samples": {"delay": 2},
    "delay 5 samples": {"delay": 5},
}
print("| case | landed | fell | finish | jump height (m) | peak current (A) | torque-limit hits |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for name, p in CASES.items():
    r = common.perturbed_jump(p)
    print(f"| {name} | {r['landed']} | {r['fell']} | {r['finish']} | {r['jump_height_m']:.4f} | "
          f"{r['peak_current_A']:.1f} | {r['torque_limit_hits']} |" + (f" {r['error']}" if r["error"] else ""))
