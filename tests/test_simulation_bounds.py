"""The simulator's bounds on work that makes no progress, and on its arguments (issue 30: items 5, 21, 22).

- Constant torques pressing two joints into their stops (issue 30 saw each impact release the other stop,
  microseconds apart, until the chatter bound stopped the run): since issue 23 the two stops strike in turn
  a few times with ever smaller speeds, then both hold; the run reaches its fall on both engines within a
  fraction of a second of wall time, whatever t_final.
- A run whose steps stop advancing simulated time ends at the stall window, on both engines.
- The paper's jump law run continuously (control_rate=None) lifts off at the end of its push-off and lands
  (before: "51 events in a row without time advancing" at the push-off's end).
- SimulationSettings refuses a bool or a string where a number is expected, naming the argument.
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

from jumpbot_pin import compiled, load, simulate
from jumpbot_pin.errors import InvalidArgumentError, SimulationError
from jumpbot_pin.jump.run import run_jump
from jumpbot_pin.simulation import progress
from jumpbot_pin.simulation.settings import SimulationSettings

ENGINES = [
    "python",
    pytest.param(
        "compiled",
        marks=pytest.mark.skipif(not compiled.available(), reason=f"{compiled.unavailable_reason()}"),
    ),
]

#: s of wall time a stuck run may take to be stopped (it takes about 0.2 s; the old step budget, 50-90 s)
WALL_BOUND = 5.0
#: s: the subprocess's own limit (import, load and the run; a run that goes on past it is the defect)
SUBPROCESS_TIMEOUT = 120.0

PRESSED = """
import json, sys, time
import numpy as np
from jumpbot_pin import load, simulate
from jumpbot_pin.errors import SimulationError
robot = load(actuators="ideal")
start = time.perf_counter()
try:
    result = simulate(robot, lambda *a: np.full(3, 20.0), [0, 0.3, 0.2, -0.5, 0.9, -0.4], np.zeros(6),
                      float(sys.argv[2]), "air", engine=sys.argv[1])
    events = [(t, str(k), d.get("joint"), d.get("velocity"))
              for t, k, d in result.events if k != "torque_limit"]
    out = {"error": None, "events": events}
except SimulationError as error:
    out = {"error": type(error).__name__, "message": str(error), "time": error.time}
out["wall"] = time.perf_counter() - start
print(json.dumps(out))
"""


@pytest.mark.parametrize("t_final", [0.05, 2.0])
@pytest.mark.parametrize("engine", ENGINES)
def test_joints_pressed_into_their_stops_both_hold(engine, t_final):
    """Old: 363 stop impacts and 362 releases from 0.0452 s on, then the chatter error; now both hold."""
    try:
        done = subprocess.run(
            [sys.executable, "-c", PRESSED, engine, str(t_final)],
            capture_output=True,
            text=True,
            timeout=SUBPROCESS_TIMEOUT,
            check=False,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"the pressed run was still going after {SUBPROCESS_TIMEOUT:g} s of wall time")
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["error"] is None, out
    assert out["wall"] < WALL_BOUND, out
    events = out["events"]
    burst = [e for e in events if 0.043 <= e[0] <= 0.046 and e[1] in ("joint_stop", "stop_release")]
    # the ankle and the hip strike in turn with falling speeds (each impact over both stops together) ...
    speeds = [abs(e[3]) for e in burst if e[1] == "joint_stop"]
    assert 3 <= len(speeds) <= 10 and all(b < a for a, b in zip(speeds, speeds[1:], strict=False)), burst
    # ... and from the last one on both stay engaged: no release while they are pressed
    last = max(e[0] for e in burst)
    assert not [e for e in events if e[0] > last and e[1] == "stop_release"], events
    assert {e[2] for e in burst if e[1] == "joint_stop"} == {"ankle", "hip"}
    if t_final > 1.0:
        assert events[-1][1] == "end" and events[-2][1] == "fall", events[-3:]


class Event:
    """A stand-in for a logged event: a stop struck (or released) at ``velocity`` rad/s."""

    def __init__(self, kind, joint, velocity=0.0):
        self.kind, self.details = kind, {"joint": joint, "bound": "upper", "velocity": velocity}


def test_the_chatter_window_ignores_the_campaigns_bursts():
    """Three instants in a microsecond, then quiet: no error; CHATTER_SWITCHES instants at once: the error."""
    watch = progress.ChatterWatch(1e-3)
    events = []
    for k in range(3 * progress.CHATTER_SWITCHES):  # one instant every 10 µs: 20 span 0.19 ms > 0.1 ms
        events.append(Event("joint_stop", "knee"))
        watch.logged(1e-5 * k, events, len(events) - 1, 1e-4)
    with pytest.raises(SimulationError, match=r"20 event instants within .* \(joint_stop hip upper ×20\)"):
        for k in range(progress.CHATTER_SWITCHES):
            events.append(Event("joint_stop", "hip"))
            watch.logged(1.0 + 1e-7 * k, events, len(events) - 1, 1e-4)


def _cascade(watch, ratio, cycles, t0=0.0):
    """Cycles 1 µs apart of a hip strike releasing the knee, then a knee strike; speeds × ratio a cycle."""
    events = []
    for k in range(cycles):
        speed = 0.03 * ratio**k
        t = t0 + 2e-6 * k
        events += [Event("joint_stop", "hip", speed), Event("stop_release", "knee")]
        watch.logged(t, events, len(events) - 2, 1e-4)
        events.append(Event("joint_stop", "knee", 0.5 * speed))
        watch.logged(t + 1e-6, events, len(events) - 1, 1e-4)


def test_a_converging_accumulation_is_not_chatter():
    """Strikes falling by 0.5 a cycle (issue 23's three stops in flight): 30 instants in 60 µs, no error.

    Before: "the contacts chatter: 20 event instants within 3.8e-05 s" (the campaign's #53, #209, #345).
    """
    watch = progress.ChatterWatch(1e-3)
    _cascade(watch, 0.5, 15)
    assert watch.converging == 30 - progress.CHATTER_SWITCHES + 1


@pytest.mark.parametrize("ratio", [1.0, 0.99])
def test_a_repeating_cycle_is_chatter_at_its_first_full_window(ratio):
    """The same speeds each cycle (or 0.99 a cycle: 0.95 > CHATTER_FALL a half window): the error at 20."""
    watch = progress.ChatterWatch(1e-3)
    with pytest.raises(SimulationError, match=r"20 event instants within .*joint_stop hip upper ×10") as info:
        _cascade(watch, ratio, 15)
    assert info.value.time == pytest.approx(2e-6 * 9 + 1e-6)  # the 20th instant


def test_an_accumulation_that_goes_on_converging_is_capped(monkeypatch):
    """Windows that converge in a row stop the run all the same after CHATTER_CONVERGING instants."""
    monkeypatch.setattr(progress, "CHATTER_CONVERGING", 40)
    watch = progress.ChatterWatch(1e-3)
    with pytest.raises(SimulationError, match="40 event instants in converging windows in a row"):
        _cascade(watch, 0.7, 100)
    assert watch.converging == 40


#: the campaign's start #53 (seed 23): a drop, constant torques pressing the knee, ankle and hip into stops
CONVERGING_START = {
    "q0": [
        0.0,
        0.2928196964630913,
        -0.2536746903830376,
        -1.3448182358868437,
        1.3393725216701535,
        -0.4986745347055477,
    ],
    "tau": [15.718857902711605, -14.021168441726557, 15.89877227808006],
}


def test_three_stops_struck_in_turn_in_flight_converge_and_the_run_goes_on():
    """Before: "the contacts chatter" at 0.2269 s; now the accumulation converges to its cut-off and lands.

    The leg in flight strikes its hip, knee and ankle stops in turn, each plastic impact over the three
    throwing the other two off; the hip's strike speeds fall by about 0.5 a cycle down to ZENO_VELOCITY.
    """
    robot = load(actuators="re40")
    tau = np.array(CONVERGING_START["tau"])
    result = simulate(
        robot, lambda *a: tau, CONVERGING_START["q0"], np.zeros(6), 0.2285, "air", control_rate=None
    )
    assert result.end_reason == "t_final"
    burst = [e for e in result.events if 0.2266 <= e.time <= 0.22689 and e.kind == "joint_stop"]
    hip = [abs(e.details["velocity"]) for e in burst if e.details["joint"] == "hip"]
    assert len(hip) >= 6 and all(0.3 < b / a < 0.7 for a, b in zip(hip, hip[1:], strict=False)), hip
    instants = sorted({e.time for e in result.events if 0.2268 <= e.time <= 0.22689})
    assert len(instants) > progress.CHATTER_SWITCHES  # (what the old window stopped)
    assert result.first_event("touchdown") is not None and result.first_event("touchdown").time > 0.2275


def test_the_repeating_cycle_without_the_zeno_cut_off_is_stopped_at_once(monkeypatch):
    """The two pressed stops with the cut-off taken away: the ε cycle (the same strike speeds microseconds
    apart, issue 30) comes back, and the chatter window stops it at its first 20 instants."""
    from jumpbot_pin.dynamics.foot_contact import FloorContacts

    monkeypatch.setattr(FloorContacts, "persist", lambda self, q, v: v.copy())
    robot = load(actuators="ideal")
    q0 = [0, 0.3, 0.2, -0.5, 0.9, -0.4]
    with pytest.raises(SimulationError, match=r"the contacts chatter: 20 event instants within") as info:
        simulate(robot, lambda *a: np.full(3, 20.0), q0, np.zeros(6), 2.0, "air")
    assert "joint_stop hip upper ×10" in str(info.value) and 0.045 < info.value.time < 0.0453


@pytest.mark.parametrize("engine", ENGINES)
def test_steps_that_stop_advancing_time_end_at_the_stall_window(robot, engine, monkeypatch):
    """The stall window is checked on both engines' steps (its span made huge: an ordinary flight stalls).

    The flight (thrown up at 5 m/s from 3 m: 1.44 s, more than STALL_STEPS steps of at most the 1 ms sample)
    reaches the window before it lands; without the window the run would end at its fall, with no error.
    (It used to be kept going past the landing by ``stop_on=()``; a fall now goes on by time steps.)
    """
    monkeypatch.setattr(progress, "STALL_SPAN", 1e3)
    q0 = np.array([0.1, 3.0, 0.3, -0.4, 0.6, -0.3])
    v0 = np.array([0.0, 5.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(SimulationError, match="the integration stalls: 1000 steps advanced") as info:
        simulate(robot, lambda *a: np.zeros(3), q0, v0, 5.0, "air", engine=engine)
    assert "cannot progress" in str(info.value) and info.value.time < 1.4  # (in the flight)


def test_an_ordinary_run_is_not_a_stall(robot):
    """A long flight with a fine log rate, 2000+ steps: the stall window passes it."""
    q0 = np.array([0.1, 3.0, 0.3, -0.4, 0.6, -0.3])
    result = simulate(
        robot, lambda *a: np.zeros(3), q0, np.zeros(6), 0.7, "air", stop_on=(), control_rate=5000.0
    )
    assert result.end_reason == "t_final"


# -- 21: the jump law run continuously -------------------------------------------------------------
def test_the_continuous_jump_law_lifts_off_at_the_push_offs_end_and_lands(robot):
    continuous = run_jump(robot, control_rate=None, engine="python")
    sampled = run_jump(robot, engine="python")
    result = continuous.result
    liftoff = result.first_event("liftoff")
    assert liftoff is not None and result.end_reason == "t_final", result.events
    duration = continuous.plan.duration
    # the law switches right after its push-off: the lift-off is the next float, not the instant before
    assert duration < liftoff.time <= duration + 1e-12
    # the row before the switch is the left limit: the push-off's (nearly) zero normal force, not the pull
    # the next law would need (−26 N) to keep the tip on the floor
    assert 0.0 <= liftoff.details["Fz"] < 0.01
    s, ref = continuous.summary, sampled.summary
    assert s["landed"] and ref["landed"]
    assert abs(s["jump_height_m"] - 0.10) < 5e-4  # (exact tracking; sampled at 1 kHz it is 0.1008 m)
    assert abs(s["jump_height_m"] - ref["jump_height_m"]) < 2e-3
    assert abs(s["touchdown_time_s"] - ref["touchdown_time_s"]) < 2e-3
    assert [e.kind for e in result.events] == [e.kind for e in sampled.result.events]


# -- 22: a bool or a string is not a number --------------------------------------------------------
@pytest.mark.parametrize(
    "argument, value",
    [
        ("t_final", "1"),
        ("t_final", True),
        ("t_final", np.True_),
        ("control_rate", "1000"),
        ("control_rate", True),
        ("log_rate", "1000"),
        ("friction_coefficient", "0.8"),
        ("friction_coefficient", False),
        ("rtol", True),
        ("atol", "1e-11"),
        ("max_wall_time", True),
        ("slip_min_load", "1"),
    ],
)
def test_settings_refuse_a_bool_or_a_string_for_a_number(robot, argument, value):
    kind = "bool" if isinstance(value, (bool, np.bool_)) else "string"
    fields = {"t_final": 0.1, "phase": "air", argument: value}
    with pytest.raises(InvalidArgumentError, match=f"expected a number, got a {kind}") as info:
        SimulationSettings(**fields)
    assert info.value.argument == argument
    q0 = [0.0, 0.3, 0.3, -0.3, 0.2, -0.2]
    with pytest.raises(InvalidArgumentError) as info, warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # (slip_min_load: deprecated, warns first)
        simulate(robot, lambda *a: np.zeros(3), q0, np.zeros(6), **fields)
    assert info.value.argument == argument


def test_settings_still_take_numpy_and_integer_numbers():
    settings = SimulationSettings(np.float64(0.5), "air", control_rate=np.int64(500), friction_coefficient=1)
    assert settings.t_final == 0.5 and settings.control_rate == 500.0 and settings.friction_coefficient == 1.0
    assert type(settings.control_rate) is float
