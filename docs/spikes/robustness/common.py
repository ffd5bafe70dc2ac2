"""Shared pieces of the robustness spike (issue 14): one Monte Carlo sample = one simulated default jump.

Run scripts with  PYTHONPATH=/tmp/spike14/pkgs:docs/spikes/robustness /work/main/.venv/bin/python ...
(dask, distributed and pyarrow live in /tmp/spike14/pkgs, not in the venv).

Only plain data crosses the wire: (sample_id, root_seed) in, a flat dict of floats/ints/bools out. The pin
models stay inside the worker process (module-level caches below: each worker loads the robot once).
"""

from __future__ import annotations

import functools
import os
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, "/tmp/spike14/pkgs")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

URDF = Path(__file__).resolve().parents[3] / "robot" / "jumpbot.urdf"
HEIGHT = 0.10


# -- worker-side caches: built once per process, never pickled -------------------------------------------
@functools.cache
def nominal_robot():
    import jumpbot_pin

    return jumpbot_pin.load()  # RE 40 motors, gear_efficiency 0.85 (re40.toml), 48 V, 40 A


@functools.cache
def nominal_plan(height: float = HEIGHT):
    from jumpbot_pin.planning import JumpTarget
    from jumpbot_pin.planning.feasibility import plan_push_off

    return plan_push_off(nominal_robot(), JumpTarget(height=height))


@functools.cache
def scaled_trunk_urdf(scale: float) -> str:
    """A copy of the URDF with the trunk's mass and inertia times ``scale`` (same COG), in a temp file."""
    text = URDF.read_text()
    start = text.index('<link name="trunk">')
    end = text.index("</link>", start)
    block = text[start:end]
    block = re.sub(r'<mass value="([0-9.eE+-]+)"/>', lambda m: f'<mass value="{float(m[1]) * scale!r}"/>', block)
    block = re.sub(
        r'(i[xyz]{2})="([0-9.eE+-]+)"', lambda m: f'{m[1]}="{float(m[2]) * scale!r}"', block
    )
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix=f"jumpbot_trunk{scale}_")
    with os.fdopen(fd, "w") as f:
        f.write(text[:start] + block + text[end:])
    return path


@functools.lru_cache(maxsize=64)
def plant_robot(gear_efficiency=None, supply_voltage=None, trunk_scale=1.0):
    import jumpbot_pin

    path = None if trunk_scale == 1.0 else scaled_trunk_urdf(trunk_scale)
    return jumpbot_pin.load(path, gear_efficiency=gear_efficiency, supply_voltage=supply_voltage)


# -- perturbed-world wrappers ----------------------------------------------------------------------------
class Perturbed:
    """Wraps the nominal controller: the command delayed by ``delay`` calls and scaled by ``torque_scale``.

    The simulator calls the controller once per 1 kHz sample, and again at every contact switch, so the delay
    is "delay controller calls" (≈ samples); good enough for a spike, the real feature belongs in Actuation.
    """

    def __init__(self, inner, delay: int = 0, torque_scale: float = 1.0):
        self.inner, self.delay, self.torque_scale = inner, int(delay), float(torque_scale)
        self._queue: list[np.ndarray] = []

    def reset(self, t0, phase, q0, v0):
        self.inner.reset(t0, phase, q0, v0)
        self._queue = []

    def __call__(self, t, phase, q, v):
        tau = np.asarray(self.inner(t, phase, q, v), dtype=float) * self.torque_scale
        self._queue.append(tau)
        if len(self._queue) <= self.delay:
            return self._queue[0]  # the first command is held until the delay line fills
        return self._queue.pop(0)

    def __getattr__(self, name):
        return getattr(self.inner, name)


def perturbed_jump(params: dict, height: float = HEIGHT) -> dict:
    """One jump: nominal plan + nominal controller on a perturbed plant. Returns a flat row."""
    from jumpbot_pin.control.jump_controller import JumpController
    from jumpbot_pin.dynamics.jumpbot import Phase
    from jumpbot_pin.jump.metrics import summarize
    from jumpbot_pin.simulation.simulator import simulate

    nominal, plan = nominal_robot(), nominal_plan(height)
    plant = plant_robot(params.get("gear_efficiency"), params.get("supply_voltage"), params.get("trunk_scale", 1.0))
    controller = JumpController(nominal, plan)
    q0, v0 = controller.initial_state
    wrapped = Perturbed(controller, params.get("delay", 0), params.get("torque_scale", 1.0))
    start = time.perf_counter()
    err = ""
    try:
        result = simulate(plant, wrapped, q0, v0, 2.0, phase=Phase.GROUND, control_rate=1000.0,
                          friction_coefficient=0.8, max_wall_time=30.0)
        s = summarize(plant, plan, result, wall_time=time.perf_counter() - start).to_json()
    except Exception as exc:  # a failed simulation is a result too
        s, err = {}, f"{type(exc).__name__}: {exc}"[:200]
    motors = s.get("motors") or {}
    return {
        "landed": bool(s.get("landed", False)),
        "fell": bool(s.get("fell", False)),
        "jump_height_m": float(s.get("jump_height_m") or float("nan")),
        "peak_current_A": float(max((motors.get("peak_current_A") or {"-": float("nan")}).values())),
        "torque_limit_hits": int(s.get("torque_limit_hits", -1)),
        "finish": str(s.get("finish", "")),
        "error": err,
        "wall_s": time.perf_counter() - start,  # not part of the deterministic table
    }


# -- the Monte Carlo sample ------------------------------------------------------------------------------
def sample_params(sample_id: int, root_seed: int) -> tuple[int, dict]:
    """The perturbation of sample ``sample_id``: a function of (root_seed, sample_id) only.

    SeedSequence(root_seed, spawn_key=(sample_id,)) is exactly SeedSequence(root_seed).spawn(n)[sample_id],
    without creating the n-1 others, so any worker can rebuild any sample's stream on its own.
    """
    ss = np.random.SeedSequence(root_seed, spawn_key=(sample_id,))
    seed = int(ss.generate_state(1, np.uint64)[0])  # one 64-bit figure that names the sample's stream
    rng = np.random.default_rng(ss)
    params = {
        "gear_efficiency": float(rng.uniform(0.75, 0.85)),  # plant only; the controller keeps 0.85
        "supply_voltage": float(rng.uniform(42.0, 48.0)),
        "torque_scale": float(rng.normal(1.0, 0.03)),        # unmodelled torque error
        "delay": int(rng.integers(0, 3)),                    # 0-2 controller calls
    }
    return seed, params


def run_sample(sample_id: int, root_seed: int = 2026) -> dict:
    seed, params = sample_params(sample_id, root_seed)
    row = {"sample_id": int(sample_id), "seed": seed, **params}
    row.update(perturbed_jump(params))
    row["pid"] = os.getpid()
    return row


DETERMINISTIC = ["sample_id", "seed", "gear_efficiency", "supply_voltage", "torque_scale", "delay",
                 "landed", "fell", "jump_height_m", "peak_current_A", "torque_limit_hits", "finish", "error"]


def table_bytes(rows) -> bytes:
    """A canonical byte string of the deterministic columns, sorted by sample id (floats via repr: exact)."""
    rows = sorted(rows, key=lambda r: r["sample_id"])
    return "\n".join(",".join(repr(r[k]) for k in DETERMINISTIC) for r in rows).encode()


def trivial(x):
    return x + 1
