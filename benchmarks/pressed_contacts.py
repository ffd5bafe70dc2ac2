"""Issue 23's campaign: seeded starts that press contacts and stops, on both engines.

Each start (RE 40 robot, default ``stop_on``, 0.4 s) is one of

    constant  a ground start, constant torques uniform in ±20 N m, ``control_rate=None``;
    pd        a ground start, a joint PD at 1 kHz (kp 20–150 N m/rad, kd 0.5–3 N m s/rad) towards references
              up to 0.3 rad past the joints' limits;
    drop      a flight start 0.05–0.4 m above the floor (lowest point), constant torques or the PD (even
              starts) or zero torque (every fourth start: the energy check);

and runs on the Python engine (even starts) or the compiled one (odd). Limp falls with ``stop_on=()`` are
another module's (the robot's other points made contacts) and are not in this campaign.

Checked for each run: it reaches t_final or its fall with no ``SimulationError``; the tip and the heel never
below −1e-9 m; the floor's normal forces ≥ −1e-9 N; with zero torque, the energy of a row never above the
row before it at the same instant (an event's left and right limits) by more than 1e-12 relative; a lift-off
under a normal force > 1e-3 N only where an impact threw the foot off (flagged ``impact``), at a sample, or
where a stick at its cone's edge has no consistent slide, the slide being Painlevé's (flagged ``painleve``).
At most ``BURST_BOUND`` contact events (every kind but ``torque_limit`` and ``end``) in one accumulation
(events within 1 ms of each other), ``EVENT_BOUND`` in a run. Printed: the distribution of contact events per
run and of a run's largest accumulation, the failures, the wall time.

Run: ``.venv/bin/python -m benchmarks.pressed_contacts`` (300 starts; ``--quick``: 24; ``--seed N``).
"""

from __future__ import annotations

import argparse
import collections
import time
from dataclasses import dataclass, field

import numpy as np

import jumpbot_pin
from jumpbot_pin import compiled
from jumpbot_pin.dynamics.foot_contact import FloorContacts
from jumpbot_pin.errors import JumpbotError

#: m, N: how far below the floor a point, and below zero a normal force, may be
POINT_TOLERANCE = 1e-9
FORCE_TOLERANCE = 1e-9
#: relative: how far an event's right limit may be above its left limit in energy (zero torque)
ENERGY_TOLERANCE = 1e-12
#: N: a lift-off under more than this is "under load"
LOADED = 1e-3
#: contact events one accumulation may log (its events each within BURST_GAP of the one before). Not "a few
#: tens": a converging Zeno sequence of three coupled constraints (two stops and the tip, or three stops in
#: flight; each plastic impact over all of them throwing the others off, about 0.5 per cycle of ~10 events)
#: takes log2(v0 / ZENO_VELOCITY) cycles from v0 down to the cut-off: ~130 events from 1 m/s (the campaign's
#: largest: 139); the old chatter logged thousands.
BURST_BOUND = 200
#: s: the quiet that ends an accumulation
BURST_GAP = 1e-3
#: contact events a run may log: a run may land into several accumulations (seed 23's #53: a leg in flight
#: bouncing between its knee, ankle and hip stops, bursts 12 → 1 ms apart, two of 129 and 139 events; 528)
EVENT_BOUND = 1000
#: s of simulated time of each run, and the wall time a run may take before it counts as a failure
T_FINAL = 0.4
MAX_WALL = 60.0


@dataclass
class Outcome:
    """One run's outcome: what it was, its event count and the conditions it broke (empty: none)."""

    index: int  # (of the start: ``start(index, …)`` after the draws of the starts before it)
    kind: str
    engine: str
    events: int = 0
    burst: int = 0  # (the events of its largest accumulation)
    wall: float = 0.0
    end: str = ""
    failures: list[str] = field(default_factory=list)
    counts: collections.Counter = field(default_factory=collections.Counter)


class PD:
    """A joint PD towards fixed references (rad), gains kp (N m/rad), kd (N m s/rad)."""

    def __init__(self, reference, kp: float, kd: float) -> None:
        self.reference, self.kp, self.kd = np.asarray(reference), kp, kd

    def __call__(self, t, phase, q, v):
        return self.kp * (self.reference - q[3:]) - self.kd * v[3:]


def start(index: int, rng: np.random.Generator, robot) -> tuple[str, dict]:
    """The start ``index``: its kind and the arguments of ``simulate``."""
    lower, upper = robot.air.limits.lower, robot.air.limits.upper
    q0 = np.zeros(6)
    q0[2] = rng.uniform(-0.8, 1.2)
    q0[3:] = rng.uniform(lower[3:] + 0.05, upper[3:] - 0.05)
    tau = rng.uniform(-20.0, 20.0, 3)
    pd = PD(rng.uniform(lower[3:] - 0.3, upper[3:] + 0.3), rng.uniform(20.0, 150.0), rng.uniform(0.5, 3.0))
    kind = ("constant", "pd", "drop")[index % 3]
    args = {"q0": q0, "v0": np.zeros(6), "t_final": T_FINAL, "phase": "ground"}
    if kind == "constant":
        args |= {"controller": lambda t, p, q, v: tau, "control_rate": None}
    elif kind == "pd":
        args |= {"controller": pd, "control_rate": 1000.0}
    else:
        args["phase"] = "air"
        lowest = min(0.0, float(FloorContacts(robot.air.model, 0.8).heel(q0)[1]))
        q0[1] = rng.uniform(0.05, 0.4) - lowest
        if index % 4 == 0:
            kind = "drop/limp"
            args |= {"controller": lambda t, p, q, v: np.zeros(3), "control_rate": None}
        elif index % 2 == 0:
            kind = "drop/pd"
            args |= {"controller": pd, "control_rate": 1000.0}
        else:
            kind = "drop/constant"
            args |= {"controller": lambda t, p, q, v: tau, "control_rate": None}
    return kind, args


def check(result, robot, zero_torque: bool) -> list[str]:
    """The conditions of the module the result breaks (empty: none)."""
    out = []
    floor = FloorContacts(robot.air.model, 0.8)
    q = np.asarray(result.q)
    heel = q[:, 1] + np.array([floor.heel_offset(a)[1] for a in q[:, 2]])
    lowest = float(min(q[:, 1].min(), heel.min()))
    if lowest < -POINT_TOLERANCE:
        out.append(f"a point {lowest:.3g} m below the floor")
    grf = np.asarray(result.grf)
    heel_force = np.zeros_like(grf) if result.heel_force is None else np.asarray(result.heel_force)
    normal = float(min((grf[:, 1] - heel_force[:, 1]).min(), heel_force[:, 1].min()))
    if normal < -FORCE_TOLERANCE:
        out.append(f"a normal force of {normal:.3g} N")
    if zero_torque:
        t, energy = np.asarray(result.t), np.asarray(result.energy)
        same = np.flatnonzero(np.diff(t) == 0.0)
        rise = (energy[same + 1] - energy[same]) / np.maximum(np.abs(energy[same]), 1.0)
        if len(rise) and rise.max() > ENERGY_TOLERANCE:
            out.append(f"the energy rises by {rise.max():.3g} (relative) at an event")
    for _, kind, details in result.events:
        if kind == "liftoff" and details["Fz"] > LOADED:
            if not (details.get("impact") or details.get("at_sample") or details.get("painleve")):
                out.append(f"a lift-off under Fz = {details['Fz']:.3g} N")
    return out


def run(count: int, seed: int) -> list[Outcome]:
    """The first ``count`` starts of the campaign of ``seed``."""
    robot = jumpbot_pin.load(actuators="re40")
    rng = np.random.default_rng(seed)
    engines = ["python", "compiled"] if compiled.available() else ["python"]
    outcomes = []
    index = 0
    while len(outcomes) < count:
        kind, args = start(index, rng, robot)
        engine = engines[index % len(engines)]
        index += 1
        outcome = Outcome(index - 1, kind, engine)
        begin = time.perf_counter()
        try:
            result = jumpbot_pin.simulate(robot, engine=engine, max_wall_time=MAX_WALL, **args)
        except JumpbotError as error:
            if "start" in str(error) and "floor" in str(error):
                continue  # (a posture with a point under the floor: not a start; drawn again)
            outcome.failures.append(f"{type(error).__name__}: {str(error)[:120]}")
            outcome.wall = time.perf_counter() - begin
            outcomes.append(outcome)
            continue
        outcome.wall = time.perf_counter() - begin
        contact = [e for e in result.events if e.kind not in ("torque_limit", "end")]
        outcome.events = len(contact)
        times = np.array([e.time for e in contact])
        if len(times):
            outcome.burst = int(
                np.diff(np.r_[0, np.flatnonzero(np.diff(times) > BURST_GAP) + 1, len(times)]).max()
            )
        outcome.counts = collections.Counter(str(e.kind) for e in contact)
        outcome.end = result.end_reason
        outcome.failures = check(result, robot, kind == "drop/limp")
        if outcome.events > EVENT_BOUND:
            outcome.failures.append(f"{outcome.events} contact events (bound {EVENT_BOUND})")
        if outcome.burst > BURST_BOUND:
            outcome.failures.append(
                f"{outcome.burst} contact events in one accumulation (bound {BURST_BOUND})"
            )
        outcomes.append(outcome)
    return outcomes


def report(outcomes: list[Outcome], wall: float) -> None:
    """Print the distribution of events per run, the failures and the wall time."""
    events = np.array([o.events for o in outcomes])
    print(
        f"{len(outcomes)} runs ({collections.Counter(o.kind for o in outcomes)}), "
        f"engines {collections.Counter(o.engine for o in outcomes)}"
    )
    print(
        f"contact events per run: median {np.median(events):g}, p95 {np.percentile(events, 95):g}, "
        f"max {events.max()}; runs over {BURST_BOUND}: {int((events > BURST_BOUND).sum())}"
    )
    bursts = np.array([o.burst for o in outcomes])
    print(
        f"the largest accumulation of a run (events ≤ {BURST_GAP:g} s apart): median {np.median(bursts):g}, "
        f"p95 {np.percentile(bursts, 95):g}, max {bursts.max()}"
    )
    total = sum((o.counts for o in outcomes), collections.Counter())
    print("by kind:", dict(total.most_common()))
    print("ends:", dict(collections.Counter(o.end or "error" for o in outcomes)))
    walls = np.array([o.wall for o in outcomes])
    print(f"wall: {wall:.1f} s in all; a run median {np.median(walls):.2f} s, max {walls.max():.2f} s")
    failed = [o for o in outcomes if o.failures]
    print(f"failures: {len(failed)}")
    for o in failed:
        print(f"  #{o.index} {o.kind} {o.engine}: {'; '.join(o.failures)}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="24 starts instead of 300")
    parser.add_argument("--seed", type=int, default=23)
    args = parser.parse_args(argv)
    begin = time.perf_counter()
    outcomes = run(24 if args.quick else 300, args.seed)
    report(outcomes, time.perf_counter() - begin)


if __name__ == "__main__":
    main()
