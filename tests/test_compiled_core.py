"""The compiled core against the Python reference: the same physics, one algorithm against the other.

Piece by piece (the envelope, each phase's right-hand side, floor forces, guard vector, a Dormand–Prince
step, the derived quantities, the jump law in every mode) and whole runs: the default jump (RE 40 and
ideal), a drop, a Python controller called back, a tiptoe landing, the robust controller, perturbed
robots behind the hardware loop, clipped torques, progress and a wall-clock limit — states to 1e-9 and
event times to 1e-9 s, the same events in the same order.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import jumpbot_pin
from jumpbot_pin import compiled
from jumpbot_pin.control.jump_controller import JumpController, LandingSettings
from jumpbot_pin.errors import CompiledCoreUnavailableError, InvalidArgumentError
from jumpbot_pin.jump.run import run_jump
from jumpbot_pin.planning.feasibility import plan_push_off
from jumpbot_pin.planning.target import JumpTarget
from jumpbot_pin.simulation.simulator import HybridSimulator, SimulationSettings, simulate

ROOT = Path(__file__).resolve().parents[1]
TOLERANCE = 1e-9

needs_core = pytest.mark.skipif(
    not compiled.available(), reason=f"no compiled core: {compiled.unavailable_reason()}"
)


def test_the_compiled_core_is_built_where_a_compiler_is():
    """CI and this machine have a C++ compiler: the install must have built the core (not fallen back)."""
    if shutil.which("c++") is None and shutil.which("g++") is None:
        pytest.skip("no C++ compiler on this machine: the Python path is the install")
    assert compiled.available(), compiled.unavailable_reason()


@needs_core
def test_the_core_was_built_against_the_pinocchio_in_use_and_pyproject_pins_it():
    core = compiled.core()
    assert core.PINOCCHIO_VERSION == pin.__version__ == "4.1.0"
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "pin==4.1.0" in project["build-system"]["requires"]
    assert "pin==4.1.0" in project["project"]["dependencies"]


def assert_same_run(a, b, tolerance=TOLERANCE):
    """Two SimulationResults: the same events (kinds, order, times) and rows (states, torques, forces)."""
    assert [e.kind for e in a.events] == [e.kind for e in b.events]
    times = np.array([[e.time for e in a.events], [e.time for e in b.events]])
    assert np.abs(times[0] - times[1]).max() <= tolerance
    assert a.t.shape == b.t.shape
    assert np.abs(a.t - b.t).max() <= tolerance
    assert list(a.phase) == list(b.phase)
    for name in ("q", "v", "com", "com_velocity", "energy"):
        assert np.abs(getattr(a, name) - getattr(b, name)).max() <= tolerance, name
    scale = 1.0 + np.abs(a.tau).max()
    assert np.abs(a.tau - b.tau).max() <= tolerance * scale
    assert np.abs(a.grf - b.grf).max() <= tolerance * 1e3  # N (forces of ~100 N: relative 1e-11)
    np.testing.assert_array_equal(a.torque_clips, b.torque_clips)


# -- piece by piece ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module", params=["re40", "ideal"])
def simulator(request):
    robot = jumpbot_pin.load(actuators=request.param)
    plan = plan_push_off(robot, JumpTarget())
    controller = JumpController(robot, plan)
    settings = SimulationSettings(2.0, "ground").for_robot(robot)
    return HybridSimulator(robot, controller, settings, engine="compiled")


def _random_state(phase, rng):
    n = phase.nq
    y = np.concatenate((0.3 * rng.standard_normal(n), 2.0 * rng.standard_normal(n)))
    if n == 6:
        y[1] = 0.2 + abs(y[1])
    return y


@needs_core
def test_each_phase_right_hand_side_forces_and_guards_match_python(simulator):
    rng = np.random.default_rng(3)
    fast, phases, actuation = simulator.fast, simulator.phases, simulator.actuation
    for phase in (phases.air, phases.ground, phases.flat):
        kind = fast.kind_of(phase)
        assert kind is not None
        if kind:
            fast.plant.set_pinned(kind, *phase.pinned())
        for _ in range(10):
            y = _random_state(phase, rng)
            raw = 40.0 * rng.standard_normal(3)  # beyond the envelope too
            actuation.raw, actuation._raw_list = raw, raw.tolist()
            applied, _ = actuation._clip(raw.tolist(), [0.0, 0.0, 0.0])
            actuation.hold(np.array(applied))
            dy = phase.stepper.rhs(0.0, y)
            dy_c = fast.plant.rhs(kind, y, raw, np.array(applied))
            assert np.abs(dy - dy_c).max() <= 1e-12 * (1 + np.abs(dy).max())
            forces = np.concatenate(phase.contact_forces(0.0, y, dy)[:2])
            assert np.abs(forces - fast.plant.contact_forces(kind, y, dy)).max() <= 1e-10
            values = phase.guard_values(y, dy)
            assert np.abs(values - fast.plant.guard_values(kind, y, dy)).max() <= 1e-10
            k1 = dy.copy()
            y1, err = phase.stepper.step(0.0, y, 1e-3, k1)
            y1_c, err_c, stages = fast.plant.step(kind, y, 1e-3, k1, raw, np.array(applied))
            assert np.abs(y1 - y1_c).max() <= 1e-12 * (1 + np.abs(y1).max())
            # (the error estimate is a difference of the 5th- and 4th-order solutions: round-off of the
            # stages, ~1e-16 relative, shows in it ~1e7 times larger)
            assert err_c == pytest.approx(err, rel=1e-6, abs=1e-12)
            assert np.abs(stages - phase.stepper.k).max() <= 1e-10 * (1 + np.abs(stages).max())


@needs_core
def test_the_cores_pinocchio_aba_is_pin_aba_bit_for_bit():
    """The same model (serialised) and the same library: the extension's generic pinocchio::aba (the bare C++
    loop's, and the phases' where the generated one does not fit) equals pin.aba exactly. (The generated ABA
    the phases run: to round-off, the tests below.)"""
    robot = jumpbot_pin.load()
    model = robot.air.model
    ground = compiled.model_bytes(robot.ground.model)
    plant = compiled.core().Plant(compiled.model_bytes(model), ground, ground)
    data, rng = model.createData(), np.random.default_rng(5)
    for _ in range(20):
        q, v, tau = rng.standard_normal(6), 3.0 * rng.standard_normal(6), 10.0 * rng.standard_normal(6)
        np.testing.assert_array_equal(plant.aba_air(q, v, tau), pin.aba(model, data, q, v, tau))


def _phase_models(robot):
    from jumpbot_pin.dynamics.foot_contact import FloorContacts
    from jumpbot_pin.simulation.phases import flat_foot_model

    flat = flat_foot_model(robot, FloorContacts(robot.air.model, 0.0).flat_angle)
    return {0: robot.air.model, 1: robot.ground.model, 2: flat}


def _plant(models):
    return compiled.core().Plant(*(compiled.model_bytes(models[k]) for k in (0, 1, 2)))


@needs_core
@pytest.mark.parametrize("seed", [None, 3, 11])
def test_the_generated_aba_is_pinocchios_aba_on_every_phase_model(seed):
    """cpp/generated (pinocchio::aba code-generated on the planar chain) against pin.aba: the default robot
    and perturbed ones (other masses, COGs, inertias), random states and torques, to round-off."""
    from jumpbot_pin.robustness.perturbation import Perturbation
    from jumpbot_pin.robustness.trial import perturbed_robot

    robot = jumpbot_pin.load() if seed is None else perturbed_robot(Perturbation.realistic().draw(seed))
    models = _phase_models(robot)
    plant = _plant(models)
    rng = np.random.default_rng(7 if seed is None else seed)
    for kind, model in models.items():
        generated, why = plant.generated_aba(kind)
        assert generated, why
        data, n = model.createData(), model.nq
        for _ in range(25):
            q, v = rng.uniform(-1.5, 1.5, n), 4.0 * rng.standard_normal(n)
            torque = 15.0 * rng.standard_normal(3)
            tau = np.concatenate((np.zeros(n - 3), torque))
            reference = pin.aba(model, data, q, v, tau)
            ddq = plant.rhs(kind, np.concatenate((q, v)), torque, torque)[n:]
            assert np.abs(ddq - reference).max() <= 1e-12 * (1 + np.abs(reference).max())


@needs_core
def test_a_model_off_the_generated_chain_runs_pinocchios_aba_and_says_why():
    """A body that is not symmetric about the x-z plane (a product of inertia Ixy): no generated code for it,
    and the phase's ABA is then pin.aba itself, bit for bit; the switch to Pinocchio's ABA is exact too."""
    robot = jumpbot_pin.load()
    models = _phase_models(robot)
    skewed = models[0].copy()
    inertia = skewed.inertias[4]
    matrix = inertia.inertia.copy()
    matrix[0, 1] = matrix[1, 0] = 0.1 * matrix[1, 1]
    skewed.inertias[4] = pin.Inertia(inertia.mass, inertia.lever, matrix)
    plant = _plant({**models, 0: skewed})
    generated, why = plant.generated_aba(0)
    assert not generated and "x-z plane" in why and "ankle" in why
    data, rng = skewed.createData(), np.random.default_rng(2)
    for _ in range(10):
        q, v, torque = rng.standard_normal(6), rng.standard_normal(6), 10.0 * rng.standard_normal(3)
        ddq = plant.rhs(0, np.concatenate((q, v)), torque, torque)[6:]
        np.testing.assert_array_equal(ddq, pin.aba(skewed, data, q, v, np.concatenate((np.zeros(3), torque))))
    plant = _plant(models)
    with pytest.raises(ValueError, match="kind"):
        plant.generated_aba(3)
    with pytest.raises(ValueError, match="raw"):
        plant.rhs(2, np.zeros(6), np.zeros(2), np.zeros(3))
    plant.set_generated_aba(False)
    assert plant.generated_aba(2) == (False, "")
    data, q, v = models[2].createData(), rng.standard_normal(3), rng.standard_normal(3)
    torque = rng.standard_normal(3)
    ddq = plant.rhs(2, np.concatenate((q, v)), torque, torque)[3:]
    np.testing.assert_array_equal(ddq, pin.aba(models[2], data, q, v, torque))


def test_the_generator_script_refuses_bad_output_and_compiler_in_one_line(tmp_path):
    """scripts/generate_dynamics.py: a file as the output folder, a compiler that does not exist — one line,
    exit 1, nothing written (no compile attempted)."""
    script = ROOT / "scripts" / "generate_dynamics.py"
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    bad = subprocess.run([sys.executable, str(script), str(a_file)], capture_output=True, text=True)
    assert bad.returncode == 1 and bad.stderr.strip().splitlines() == [
        f"generate_dynamics: error: output folder {a_file} is a file"
    ]
    out = tmp_path / "out"
    env = {**os.environ, "CXX": str(tmp_path / "no-such-compiler")}
    bad = subprocess.run([sys.executable, str(script), str(out)], capture_output=True, text=True, env=env)
    assert bad.returncode == 1 and "no C++ compiler" in bad.stderr and len(bad.stderr.splitlines()) == 1
    assert not out.exists()


@needs_core
def test_the_guard_layout_is_the_phases_own():
    """A family changed in Python is seen: the guard vector's names and count come from the phase."""
    robot = jumpbot_pin.load()
    plan = plan_push_off(robot, JumpTarget())
    settings = SimulationSettings(2.0, "ground").for_robot(robot)
    sim = HybridSimulator(robot, JumpController(robot, plan), settings, engine="compiled")
    from jumpbot_pin.simulation.fast_path import guard_layout

    for phase in (sim.phases.air, sim.phases.ground, sim.phases.flat):
        kinds, *_ = guard_layout(phase)
        assert len(kinds) == phase.size == len(phase.guards)


@needs_core
def test_events_located_in_the_core_are_where_the_python_rules_put_them(monkeypatch):
    """Every step with an onset (a jump: lift-off, touchdown, heel strike; a drop): the core's event against
    location.py's on the same step — the same guards, the time and the state to round-off."""
    from jumpbot_pin.simulation.fast_path import FastPath

    pairs = []
    original = FastPath.located

    def both(self):
        core = original(self)
        python = self.sim.locate_in_step(*self.onset_step())  # (onset_step gives the stepper its stages)
        pairs.append((core, python))
        return core

    monkeypatch.setattr(FastPath, "located", both)
    robot = jumpbot_pin.load()
    run_jump(robot, engine="compiled")
    controller = JumpController(robot, plan_push_off(robot, JumpTarget()))
    controller.start_in_flight()
    q0 = np.r_[0.0, 0.04, controller.plan.q[-1]]
    simulate(robot, controller, q0, np.zeros(6), 0.6, phase="air", engine="compiled")
    assert len(pairs) >= 4
    for core, python in pairs:
        assert core is not None
        assert core[2] == python[2]
        assert abs(core[0] - python[0]) <= 1e-12
        assert np.abs(core[1] - python[1]).max() <= 1e-12


# -- whole runs ---------------------------------------------------------------------------------------------


def _jump(robot, engine, **kwargs):
    return run_jump(robot, engine=engine, **kwargs)


@needs_core
@pytest.mark.parametrize("actuators", ["re40", "ideal"])
def test_the_default_jump_is_the_same_on_both_paths(actuators):
    robot = jumpbot_pin.load(actuators=actuators)
    python = _jump(robot, "python")
    fast = _jump(robot, "compiled")
    assert_same_run(python.result, fast.result)
    assert fast.metrics.jump_height_m == pytest.approx(python.metrics.jump_height_m, abs=TOLERANCE)
    assert [str(e.kind) for e in fast.result.events][:3] == ["liftoff", "touchdown", "heel_strike"]


@needs_core
def test_jumpbot_jump_uses_the_compiled_jump_law():
    from jumpbot_pin.compiled.jump_law import CompiledJumpController

    robot = jumpbot_pin.load()
    plan = plan_push_off(robot, JumpTarget())
    reference = JumpController(robot, plan)
    compiled_law = CompiledJumpController(robot, plan)
    q0, v0 = reference.initial_state
    a = simulate(robot, reference, q0, v0, 2.0, engine="python")
    b = simulate(robot, compiled_law, q0, v0, 2.0, engine="compiled")
    assert_same_run(a, b)
    assert compiled_law.mode == reference.mode == "standing"


@needs_core
def test_a_drop_and_a_tiptoe_landing_agree():
    robot = jumpbot_pin.load()
    plan = plan_push_off(robot, JumpTarget())
    for landing in (LandingSettings(), LandingSettings(finish="tiptoe")):
        runs = []
        for engine in ("python", "compiled"):
            controller = JumpController(robot, plan, landing=landing)
            controller.start_in_flight()  # the joints held, then the landing
            q0 = np.r_[0.0, 0.04, plan.q[-1]]  # the lift-off pose, 4 cm up, at rest
            runs.append(simulate(robot, controller, q0, np.zeros(6), 1.0, phase="air", engine=engine))
        assert_same_run(*runs)
        assert "touchdown" in [str(e.kind) for e in runs[0].events]


@needs_core
def test_a_python_controller_plugs_in_and_clipped_torques_are_counted_alike():
    """A PD law in Python, called back every 1 ms, its feed-forward beyond the ±20 N m of the ideal motors.

    (Gains a 1 ms sample-and-hold keeps stable on the light foot: stiffer ones make the sampled loop chaotic,
    and two correct integrations then part at the tolerance's level, on either path.)
    """
    robot = jumpbot_pin.load(actuators="ideal")
    q_ref = np.array([-0.5, 0.9, -0.4])
    calls = {"python": 0, "compiled": 0}

    def run(engine):
        def controller(t, phase, q, v):
            calls[engine] += 1
            feed_forward = np.array([30.0 * np.sin(20 * t), -25.0, 10.0 * np.cos(7 * t)])
            return 30.0 * (q_ref - q[-3:]) - 2.0 * v[-3:] + feed_forward

        q0 = np.array([0.0, 0.3, 0.2, -0.3, 0.6, -0.2])  # a flight of 0.2 s (no contact)
        return simulate(robot, controller, q0, np.zeros(6), 0.2, phase="air", engine=engine, stop_on=())

    a, b = run("python"), run("compiled")
    assert_same_run(a, b)
    assert calls["python"] == calls["compiled"] > 190
    assert a.torque_clips.sum() > 0
    assert sum(str(e.kind) == "torque_limit" for e in a.events) > 0


@needs_core
def test_the_python_jump_controller_called_back_agrees():
    """The jump controller as a plain callable: the compiled loop calls the Python law back (RE 40)."""
    robot = jumpbot_pin.load()
    plan = plan_push_off(robot, JumpTarget())
    runs = []
    for engine in ("python", "compiled"):
        controller = JumpController(robot, plan)
        q0, v0 = controller.initial_state
        runs.append(simulate(robot, lambda t, phase, q, v, c=controller: c(t, phase, q, v), q0, v0, 1.0,
                             engine=engine))
    assert_same_run(*runs)
    assert [str(e.kind) for e in runs[0].events][:2] == ["liftoff", "touchdown"]


@needs_core
def test_a_bad_controller_output_is_the_same_error_on_both_paths():
    from jumpbot_pin.errors import SimulationError

    robot = jumpbot_pin.load()
    messages = []
    for engine in ("python", "compiled"):

        def controller(t, phase, q, v):
            return np.array([0.0, np.nan if t > 0.01 else 0.0, 0.0])

        with pytest.raises(SimulationError) as caught:
            simulate(robot, controller, np.array([0, 0.3, 0.2, -0.5, 0.9, -0.4]), np.zeros(6), 0.1, "air",
                     engine=engine)
        messages.append(str(caught.value))
    assert messages[0] == messages[1]
    assert "non-finite" in messages[0]


@needs_core
def test_progress_and_the_wall_clock_limit_still_work():
    robot = jumpbot_pin.load()
    seen = []
    outcome = run_jump(robot, engine="compiled", progress=lambda t, total: seen.append(t))
    assert len(seen) >= 100 and seen[-1] == pytest.approx(2.0)
    reference = run_jump(robot, engine="python")
    assert_same_run(outcome.result, reference.result)


@needs_core
def test_the_robust_controller_and_perturbed_robots_agree():
    from jumpbot_pin.robustness.perturbation import Perturbation
    from jumpbot_pin.robustness.trial import TrialSpec, run_trial

    for controller in ("paper", "robust"):
        for index in (0, 7):
            spec = TrialSpec(perturbation=Perturbation.realistic(), controller=controller, t_final=1.2)
            rows = []
            for engine in ("python", "compiled"):
                os.environ["JUMPBOT_ENGINE"] = engine
                try:
                    rows.append(run_trial(spec.to_dict(), index))
                finally:
                    del os.environ["JUMPBOT_ENGINE"]
            a, b = rows
            assert a["success"] == b["success"]
            for key, value in a.items():
                if isinstance(value, float) and np.isfinite(value) and key != "wall_time_s":
                    assert abs(value - b[key]) <= TOLERANCE * (1 + abs(value)), key


# -- engines ------------------------------------------------------------------------------------------------


def test_engine_names_are_checked():
    with pytest.raises(InvalidArgumentError, match="engine"):
        compiled.resolve_engine("fast")
    assert compiled.resolve_engine("python") == "python"


def test_without_the_core_auto_falls_back_once_and_compiled_says_why(monkeypatch):
    monkeypatch.setattr(compiled, "_core", None)
    monkeypatch.setattr(compiled, "_reason", "not built (test)")
    monkeypatch.setattr(compiled, "_told", False)
    with pytest.warns(RuntimeWarning, match="Python path: not built"):
        assert compiled.resolve_engine("auto") == "python"
    assert compiled.resolve_engine("auto") == "python"  # (said once)
    with pytest.raises(CompiledCoreUnavailableError, match="not built"):
        compiled.resolve_engine("compiled")
    robot = jumpbot_pin.load()
    result = run_jump(robot, engine="auto", t_final=0.2).result
    assert result.t[-1] == 0.2 and str(result.events[0].kind) == "liftoff"


@pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake")
def test_cmake_without_a_compiler_configures_the_python_path(tmp_path):
    """The build's fallback: no C++ compiler → CMake warns, builds nothing, installs the URDF."""
    env = dict(os.environ, CXX=str(tmp_path / "no-such-compiler"))
    done = subprocess.run(
        ["cmake", "-S", str(ROOT), "-B", str(tmp_path / "build"), f"-DPython_EXECUTABLE={sys.executable}"],
        env=env, capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "no C++ compiler found" in done.stderr
    done = subprocess.run(
        ["cmake", "--install", str(tmp_path / "build"), "--prefix", str(tmp_path / "site")],
        capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 0, done.stderr
    installed = sorted(p.relative_to(tmp_path / "site").as_posix() for p in (tmp_path / "site").rglob("*.*"))
    assert installed == ["jumpbot_pin/description/jumpbot.urdf"]


def test_a_bad_engine_in_the_environment_is_one_line_before_anything_runs(tmp_path, monkeypatch, capsys):
    """A study would otherwise record every trial as failed: refused at the start, no folder made."""
    from jumpbot_pin import cli

    monkeypatch.setenv("JUMPBOT_ENGINE", "fast")
    with pytest.raises(InvalidArgumentError, match="JUMPBOT_ENGINE"):
        compiled.resolve_engine(None)
    out = tmp_path / "study"
    assert cli.main(["robustness", "--samples", "2", "--workers", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    expected = "jumpbot: error: $JUMPBOT_ENGINE: expected one of ('auto', 'compiled', 'python'), got 'fast'"
    assert err == [expected]
    assert not out.exists()
    monkeypatch.setenv("JUMPBOT_ENGINE", "python")  # the jump command's default engine is the variable's
    args = cli.get_argument_parser().parse_args(["jump"])
    assert args.engine is None and compiled.resolve_engine(args.engine) == "python"


def test_the_cli_offers_the_engines_the_api_knows(capsys):
    from jumpbot_pin import cli

    assert cli.ENGINE_CHOICES == compiled.ENGINES
    assert cli.main(["jump", "--engine", "fast"]) == 2
    assert "invalid choice: 'fast'" in capsys.readouterr().err


@needs_core
def test_the_benchmark_runs_quick_and_its_engines_agree(tmp_path, capsys):
    """``benchmarks.compiled_core --quick``: the rows printed, the JSON written, the jump the same to 1e-9."""
    import json

    from benchmarks import compiled_core

    compiled_core.main(quick=True, out_dir=tmp_path)
    result = json.loads((tmp_path / "compiled_core-quick.json").read_text())
    assert set(result) == {"default_jump", "phase_rhs", "controller_step", "monte_carlo"}
    assert max(result["default_jump"]["agreement"].values()) <= TOLERANCE
    assert len(result["phase_rhs"]) == 3
    assert all(r["generated_ns"] > 0 and r["pinocchio_ns"] > 0 for r in result["phase_rhs"].values())
    assert set(result["controller_step"]) == {"push_off", "flight", "landing", "standing"}
    assert all(r["step_ns"] > 0 and r["pinocchio_ns"] > 0 for r in result["controller_step"].values())
    assert result["monte_carlo"]["success"]["python"] == result["monte_carlo"]["success"]["compiled"]
    assert "compiled / bare Python" in capsys.readouterr().out
