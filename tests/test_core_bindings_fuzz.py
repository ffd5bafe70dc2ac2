"""A seeded fuzz of every binding of the compiled core (``jumpbot_pin.compiled._core``, cpp/module.cpp).

Each binding gets bad kinds and indices (-2**31, -1, n, huge), arrays of the wrong length, shape and dtype,
NaN and inf, and finite but huge numbers; it must raise (ValueError or IndexError naming the argument, or
nanobind's TypeError for a wrong type) or return finite values — never crash, never read out of bounds
(a wrong length that still gives numbers), never hand back a NaN or an inf silently. The fuzz runs in a
subprocess: a segfault shows as a failing test with its signal, not as a dead pytest. :data:`CASES` has one
entry per public name of the module (its classes' methods and properties too): a new binding without a
fuzz case fails :func:`test_every_binding_has_a_fuzz_case`.

Run by hand: ``python tests/test_core_bindings_fuzz.py [seed]`` (prints the failures, exit 1 if any).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from jumpbot_pin import compiled

SEED = 20261222
TIMEOUT = 120.0  # s, the subprocess's wall-clock bound (it takes a few seconds)

needs_core = pytest.mark.skipif(
    not compiled.available(), reason=f"no compiled core: {compiled.unavailable_reason()}"
)

VALUE = (ValueError, IndexError)  # the bindings' own refusals (std::invalid_argument, std::out_of_range)
RAISES = (ValueError, IndexError, TypeError)  # TypeError: nanobind's, for an argument of the wrong type


def public_names(core) -> set[str]:
    """The module's public names, with ``Class.member`` for each class's own methods, properties, __init__."""
    names = set()
    for name in dir(core):
        if name.startswith("_"):
            continue
        names.add(name)
        obj = getattr(core, name)
        if isinstance(obj, type):
            names.update(f"{name}.{a}" for a in vars(obj) if not a.startswith("_") or a == "__init__")
    return names


# -- the fuzz (in the subprocess) -------------------------------------------------------------------------


def non_finite(out) -> bool:
    """Whether ``out`` (numbers, arrays, tuples, lists; None, strings, bools skipped) holds a NaN or inf."""
    if out is None or isinstance(out, (str, bool, bytes)):
        return False
    if isinstance(out, (tuple, list)):
        return any(non_finite(x) for x in out)
    if isinstance(out, np.ndarray):
        return out.dtype.kind in "fc" and not np.isfinite(out).all()
    if isinstance(out, (int, np.integer)):
        return False
    if isinstance(out, (float, np.floating)):
        return not math.isfinite(out)
    return False


class Fuzz:
    """The checks of one binding's case: ``ok`` (valid), ``bad`` (must raise), ``any`` (raise or finite)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.case = ""
        self.calls = 0
        self.failures: list[str] = []

    def _fail(self, what: str, args) -> None:
        self.failures.append(f"{self.case}: {what} (arguments {_short(args)})")

    def ok(self, fn, *args, allow: Callable | None = None):
        """A valid call: it must return, and only finite values (``allow(out)`` strips allowed NaNs)."""
        self.calls += 1
        try:
            out = fn(*args)
        except Exception as exc:  # noqa: BLE001 (a failure to report, whatever it is)
            self._fail(f"a valid call raised {type(exc).__name__}: {exc}", args)
            return None
        if non_finite(allow(out) if allow else out):
            self._fail(f"a valid call returned a non-finite value: {_short(out)}", args)
        return out

    def bad(self, match: str | None, fn, *args, types=VALUE) -> None:
        """A bad call: it must raise one of ``types``, its message naming ``match`` (if given)."""
        self.calls += 1
        try:
            out = fn(*args)
        except types as exc:
            if match is not None and match not in str(exc):
                self._fail(f"{type(exc).__name__} without '{match}' in its message: {exc}", args)
            return
        except Exception as exc:  # noqa: BLE001
            self._fail(f"raised {type(exc).__name__} ({exc}), expected {[t.__name__ for t in types]}", args)
            return
        self._fail(f"a bad call returned {_short(out)} instead of raising", args)

    def any(self, fn, *args, allow: Callable | None = None) -> None:
        """A fuzzed call that may be valid: it raises (ValueError, IndexError, TypeError) or gives finite."""
        self.calls += 1
        try:
            out = fn(*args)
        except RAISES:
            return
        except Exception as exc:  # noqa: BLE001
            self._fail(f"raised {type(exc).__name__} ({exc})", args)
            return
        if non_finite(allow(out) if allow else out):
            self._fail(f"returned a non-finite value silently: {_short(out)}", args)


def _short(x) -> str:
    text = repr(x)
    return text if len(text) <= 160 else text[:157] + "..."


# argument specs: (kind, match, valid value, size); mutations give (value, "value" | "raises" | "any")
def _kind_mutations(rng, n=3):
    for k in (-(2**31), -1, n, 2**31 - 1, int(rng.integers(n, 2**31))):
        yield k, "value"
    for k in (2**31, -(2**31) - 1, 2**64, "0", 0.5, None):
        yield k, "raises"


def _vector_mutations(rng, n):
    for length in sorted({0, n - 1, n + 1, int(rng.integers(n + 2, 4 * n + 9))} - {n}):
        yield rng.standard_normal(length), "value"
    for bad in (np.nan, np.inf, -np.inf):
        x = rng.standard_normal(n)
        x[rng.integers(n)] = bad
        yield x, "value"
    yield np.zeros((n, 1)), "raises"
    yield np.array(["a"] * n), "raises"
    yield np.zeros(n, dtype=complex), "raises"
    yield None, "raises"
    yield [0.0] * n, "any"
    yield np.arange(n), "any"  # (int64: converted)
    yield np.zeros(2 * n)[::2], "any"  # (strided: copied)
    yield np.ones(n, dtype=np.float32), "any"
    for _ in range(3):  # finite, from tiny to huge: finite results or a refusal (an overflow)
        yield rng.standard_normal(n) * 10.0 ** rng.uniform(-3.0, 300.0), "any"


def _matrix_mutations(rng, shape):
    rows, cols = shape
    for r, c in {(rows + 1, cols), (rows, cols + 1), (max(rows - 1, 0), cols), (rows, max(cols - 1, 0))}:
        if (r, c) != shape:
            yield rng.standard_normal((r, c)), "value"
    for bad in (np.nan, np.inf):
        x = rng.standard_normal(shape)
        if x.size:
            x.flat[rng.integers(x.size)] = bad
            yield x, "value"
    yield np.zeros(rows * cols), "raises"
    yield np.zeros((rows, cols, 1)), "raises"
    yield np.full(shape, "a"), "raises"
    yield rng.standard_normal(shape) * 10.0 ** rng.uniform(100.0, 300.0), "any"


def _number_mutations(rng, positive=False):
    for bad in (np.nan, np.inf, -np.inf):
        yield bad, "value"
    if positive:
        for bad in (0.0, -1.0, -1e-300):
            yield bad, "value"
    yield "x", "raises"
    yield None, "raises"
    yield float(rng.standard_normal() * 10.0 ** rng.uniform(0.0, 300.0)), "any"


def _count_mutations(rng, low, high):
    for bad in (-(2**31), low - 1, -(2**63)):
        yield bad, "value"
    if high is not None:
        yield high + 1, "value"
        yield 2**62, "value"
    yield 2**64, "raises"
    yield 1.5, "raises"


def mutations(spec, rng):
    kind = spec[0]
    if kind == "kind":
        return _kind_mutations(rng)
    if kind == "vec":
        return _vector_mutations(rng, spec[3])
    if kind == "mat":
        return _matrix_mutations(rng, spec[3])
    if kind == "num":
        return _number_mutations(rng)
    if kind == "pos":
        return _number_mutations(rng, positive=True)
    if kind == "calls":
        return _count_mutations(rng, 1, spec[3])
    if kind == "count":
        return _count_mutations(rng, 0, spec[3])
    if kind == "t_return":
        return iter([(np.nan, "value"), (np.inf, "any"), (-np.inf, "any"), ("x", "raises")])
    return iter(())  # "free": not mutated


def K(valid=0, match="kind"):
    return ("kind", match, valid, None)


def V(match, valid):
    return ("vec", match, np.asarray(valid, dtype=float), len(valid))


def M(match, valid):
    valid = np.asarray(valid, dtype=float)
    return ("mat", match, valid, valid.shape)


def N(match, valid):
    return ("num", match, float(valid), None)


def P(match, valid):
    return ("pos", match, float(valid), None)


def C(match, valid, high):
    return ("calls", match, valid, high)


def F(valid):
    return ("free", None, valid, None)


def generic(method: Callable, *specs, allow: Callable | None = None, before: Callable | None = None):
    """A case: the valid call, then each argument replaced by each of its mutations (the others valid)."""

    def case(fz: Fuzz, ctx: dict) -> None:
        fn = method(ctx)

        def valid():
            return [s[2].copy() if isinstance(s[2], np.ndarray) else s[2] for s in specs]

        if before:
            before(ctx)
        fz.ok(fn, *valid(), allow=allow)
        for i, spec in enumerate(specs):
            for value, expect in mutations(spec, fz.rng):
                args = valid()
                args[i] = value
                if before:
                    before(ctx)
                if expect == "value":
                    fz.bad(spec[1], fn, *args)
                elif expect == "raises":
                    fz.bad(None, fn, *args, types=RAISES)
                else:
                    fz.any(fn, *args, allow=allow)

    return case


def finite_property(cls: str, name: str, valid: float = 1.0):
    def case(fz: Fuzz, ctx: dict) -> None:
        obj = ctx[cls]
        old = getattr(obj, name)
        fz.ok(lambda: getattr(obj, name))
        for bad in (np.nan, np.inf, -np.inf):
            fz.bad(name, setattr, obj, name, bad)
            if getattr(obj, name) != old:
                fz.failures.append(f"{cls}.{name}: a refused value was kept")
        fz.bad(None, setattr, obj, name, "x", types=RAISES)
        fz.ok(setattr, obj, name, valid)
        fz.ok(setattr, obj, name, old)

    return case


def flag_property(cls: str, name: str):
    def case(fz: Fuzz, ctx: dict) -> None:
        obj = ctx[cls]
        old = getattr(obj, name)
        fz.bad(None, setattr, obj, name, "x", types=RAISES)
        fz.ok(setattr, obj, name, not old)
        fz.ok(setattr, obj, name, old)

    return case


def read_only(cls: str, name: str):
    def case(fz: Fuzz, ctx: dict) -> None:
        obj = ctx[cls]
        fz.ok(lambda: getattr(obj, name))
        fz.bad(None, setattr, obj, name, 0, types=(AttributeError,))

    return case


def constant(name: str, kind: type):
    def case(fz: Fuzz, ctx: dict) -> None:
        value = getattr(ctx["core"], name)
        if not isinstance(value, kind):
            fz.failures.append(f"{name}: {value!r} is not a {kind.__name__}")

    return case


# -- the context: a configured plant (the simulator's own), a loop, a law with profiles -------------------

AIR_Y = np.array([0.0, 0.5, 0.2, -0.5, 0.9, -0.4, 0.1, -0.2, 0.3, 0.5, -0.4, 0.2])
DROP_Y = np.array([0.0, 0.004, 0.2, -0.5, 0.9, -0.4, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0])  # lands in ~4 ms


def make_context() -> dict:
    import jumpbot_pin
    from jumpbot_pin.dynamics.foot_contact import FloorContacts
    from jumpbot_pin.simulation.phases import flat_foot_model
    from jumpbot_pin.simulation.simulator import HybridSimulator, SimulationSettings

    core = compiled.core()
    robot = jumpbot_pin.load()
    settings = SimulationSettings(0.05, "air").for_robot(robot)
    sim = HybridSimulator(robot, lambda t, phase, q, v: np.zeros(3), settings, engine="compiled")
    plant = sim.fast.plant  # (guards, envelope, floor and tolerances as FastPath sets them)
    flat = flat_foot_model(robot, FloorContacts(robot.air.model, 0.0).flat_angle)
    blobs = {
        "air": compiled.model_bytes(robot.air.model),
        "ground": compiled.model_bytes(robot.ground.model),
        "flat": compiled.model_bytes(flat),
    }
    sizes = {0: len(plant.guard_values(0, AIR_Y, np.zeros(12))), 1: None, 2: None}
    sizes[1] = len(plant.guard_values(1, AIR_Y[2:10], np.zeros(8)))
    sizes[2] = len(plant.guard_values(2, np.zeros(6), np.zeros(6)))

    def command(t, kind, q, v):
        return np.zeros(3)

    law = core.JumpLaw(blobs["ground"], blobs["air"])
    rng = np.random.default_rng(1)
    law.plan_duration = 0.3
    law.set_push(0.0, 0.1, 0.1 * rng.standard_normal((3, 9, 4)), np.zeros(9), np.zeros(9))
    for name, columns in (("stop", 3), ("foot_turn", 1), ("landing_height", 1), ("stand", 3), ("rise", 3)):
        c = 0.1 * rng.standard_normal((6, columns))
        if name == "landing_height":
            c[0] += 0.5
        law.set_profile(name, 0.2, c)
    return {
        "core": core,
        "robot": robot,
        "blobs": blobs,
        "Plant": plant,
        "phases": sim.phases,
        "Scratch": core.Plant(blobs["air"], blobs["ground"], blobs["flat"]),
        "sizes": sizes,
        "command": core.PythonCommand(command),
        "FastLoop": core.FastLoop(plant, core.PythonCommand(command), 1000.0, 0.02),
        "JumpLaw": law,
        "nframes": robot.air.model.nframes,
    }


def _y(kind):
    return {0: AIR_Y, 1: AIR_Y[2:10].copy(), 2: np.concatenate((AIR_Y[3:6], AIR_Y[9:12]))}[kind]


def _phase_vectors(method, extra=()):
    """Cases for a (kind, y, ...) binding on each phase: the kind mutated, the y of that phase's length."""

    def case(fz: Fuzz, ctx: dict) -> None:
        for kind in (0, 1, 2):
            n = len(_y(kind))
            specs = [K(kind), V("y", _y(kind)), *[s(n) for s in extra]]
            generic(method, *specs)(fz, ctx)

    return case


FLIPS = 60  # corrupted copies of each model archive


def _flipped(blob: bytes, rng) -> bytes:
    """``blob`` with one to three bytes set to random values (a corrupted archive that may still parse)."""
    b = bytearray(blob)
    for _ in range(int(rng.integers(1, 4))):
        b[int(rng.integers(len(b)))] = int(rng.integers(256))
    return bytes(b)


def plant_init(fz: Fuzz, ctx: dict) -> None:
    core, b, rng = ctx["core"], ctx["blobs"], fz.rng
    fz.ok(core.Plant, b["air"], b["ground"], b["flat"])
    fz.ok(core.Plant, b["air"], b["ground"], b["ground"])  # (no flat-foot model: the flat phase is Python's)
    for i, name in enumerate(("air", "ground", "flat")):
        for wrong in (
            b["flat"] if name != "flat" else b["air"],
            b"",
            b"\0" * 16,
            rng.bytes(300),
            b[name][: int(rng.integers(1, len(b[name])))],
            b[name][:8],
        ):
            args = [b["air"], b["ground"], b["flat"]]
            args[i] = wrong
            fz.bad(name, core.Plant, *args)
        args = [b["air"], b["ground"], b["flat"]]
        args[i] = "not bytes"
        fz.bad(None, core.Plant, *args, types=RAISES)
    # compiled.model_bytes' trailer: b"JBPM" and the archive's CRC-32; one byte changed anywhere is refused
    blob = b["air"]
    if blob[-8:-4] != b"JBPM" or int.from_bytes(blob[-4:], "little") != zlib.crc32(blob[:-8]):
        fz.failures.append("compiled.model_bytes: no JBPM trailer with the archive's CRC-32")
    for at in (0, len(blob) // 2, len(blob) - 9, len(blob) - 1):
        changed = bytearray(blob)
        changed[at] ^= 0x01
        fz.bad("air", core.Plant, bytes(changed), b["ground"], b["flat"])
    body = bytearray(blob[:-8])
    body[len(body) // 3] ^= 0x10
    fz.bad("CRC-32", core.Plant, bytes(body) + blob[-8:], b["ground"], b["flat"])
    fz.bad("JBPM", core.Plant, blob[:-8], b["ground"], b["flat"])
    # corrupted archives (a few bytes changed): refused by name, or a consistent model the plant runs on
    for _ in range(FLIPS):
        for i, name in enumerate(("air", "ground", "flat")):
            args = [b["air"], b["ground"], b["flat"]]
            args[i] = _flipped(b[name], rng)
            try:
                plant = core.Plant(*args)
            except VALUE as exc:
                if name not in str(exc):
                    fz.failures.append(
                        f"Plant.__init__: a corrupted {name} model, refused without its name: {exc}"
                    )
                continue
            fz.calls += 1
            kind = i
            n = len(_y(kind))
            fz.any(plant.rhs, kind, _y(kind), np.zeros(3), np.zeros(3))
            fz.any(plant.aba_air, AIR_Y[:6], AIR_Y[6:], np.zeros(6))
            fz.any(
                plant.derived,
                np.tile(AIR_Y[:6], (2, 1)),
                np.tile(AIR_Y[6:], (2, 1)),
                np.ones((2, 4)),
                [1, 0],
                20.0,
                9.81,
                allow=lambda out: (out[0], out[1], out[3]),
            )
            fz.any(plant.step, kind, _y(kind), 1e-4, np.zeros(n), np.zeros(3), np.zeros(3))
    # (a plant without the flat-foot model refuses the flat phase's floor forces and loop)
    plant = core.Plant(b["air"], b["ground"], b["ground"])
    plant.set_floor(0.8, 1e-9, -0.1, 0.0, 0.1)
    fz.bad("flat", plant.contact_forces, 2, np.zeros(8), np.zeros(8))
    fz.ok(plant.rhs, 2, np.zeros(8), np.zeros(3), np.zeros(3))


def plant_set_guards(fz: Fuzz, ctx: dict) -> None:
    core, b = ctx["core"], ctx["blobs"]
    plant = core.Plant(b["air"], b["ground"], b["flat"])
    plant.set_floor(0.8, 1e-9, -0.1, 0.0, 0.1)
    n_frames = ctx["nframes"]

    def guards(kinds, index, param=None, sign=None):
        n = len(kinds)
        return (kinds, index, param or [0.0] * n, sign or [1.0] * n, [0] * n, [0] * n)

    for kind in (0, 1, 2):
        fz.ok(plant.set_guards, kind, *guards([0, 1, 2, 3, 4, 5, 9], [n_frames - 1, 5, 0, 0, 0, 0, 0]))
        fz.ok(plant.guard_values, kind, _y(kind), np.zeros(len(_y(kind))))
    for bad_kind, _ in _kind_mutations(fz.rng):
        fz.bad(None, plant.set_guards, bad_kind, *guards([0], [1]), types=RAISES)
    for k in (-(2**31), -1, 10, 2**31 - 1):
        fz.bad("kinds", plant.set_guards, 0, *guards([k], [0]))
    for i in (-(2**31), -1, n_frames, n_frames + 1, 2**31 - 1):
        fz.bad("index", plant.set_guards, 0, *guards([0], [i]), types=(IndexError,))
    for i in (-(2**31), -1, 6, 2**31 - 1):
        for k in (1, 2):
            fz.bad("index", plant.set_guards, 1, *guards([k], [i]), types=(IndexError,))
    fz.bad("param", plant.set_guards, 0, *guards([1], [0], param=[np.nan]))
    fz.bad("sign", plant.set_guards, 0, *guards([1], [0], sign=[np.inf]))
    fz.bad("lengths", plant.set_guards, 0, [0, 1], [0], [0.0], [1.0], [0], [0])
    fz.bad(None, plant.set_guards, 0, [0], [2**40], [0.0], [1.0], [0], [0], types=RAISES)
    fz.bad(None, plant.set_guards, 0, [0], ["x"], [0.0], [1.0], [0], [0], types=RAISES)
    # after a refusal the guards are the last ones set (7 of them, all finite)
    out = fz.ok(plant.guard_values, 0, AIR_Y, np.zeros(12))
    if out is not None and len(out) != 7:
        fz.failures.append(f"Plant.set_guards: a refused layout was kept ({len(out)} guards)")


def plant_set_state_only(fz: Fuzz, ctx: dict) -> None:
    plant, sizes = ctx["Plant"], ctx["sizes"]
    for kind in (0, 1, 2):
        fz.ok(plant.set_state_only, kind, [0] * sizes[kind])
        fz.bad("state_only", plant.set_state_only, kind, [0] * (sizes[kind] + 1))
    for bad_kind, expect in _kind_mutations(fz.rng):
        fz.bad(
            "kind" if expect == "value" else None,
            plant.set_state_only,
            bad_kind,
            [],
            types=VALUE if expect == "value" else RAISES,
        )


def plant_generated_aba(fz: Fuzz, ctx: dict) -> None:
    generic(lambda c: c["Plant"].generated_aba, K(0))(fz, ctx)
    generic(lambda c: c["Plant"].generated_aba, K(2))(fz, ctx)


def plant_set_generated_aba(fz: Fuzz, ctx: dict) -> None:
    plant = ctx["Plant"]
    fz.ok(plant.set_generated_aba, False)
    fz.ok(plant.set_generated_aba, True)
    fz.bad(None, plant.set_generated_aba, "x", types=RAISES)


def plant_derived(fz: Fuzz, ctx: dict) -> None:
    plant, rng = ctx["Plant"], fz.rng
    n = 5
    q = np.tile(AIR_Y[:6], (n, 1))
    v = np.tile(AIR_Y[6:], (n, 1))
    contact = np.abs(rng.standard_normal((n, 4)))
    on = [1, 0, 1, 1, 0]

    def zmp_allowed(out):  # (the ZMP is NaN off the floor or unloaded, as in simulation/log.py)
        return out[0], out[1], out[3]

    specs = [M("q", q), M("v", v), M("contact", contact), F(on), P("mass", 20.0), N("g0", 9.81)]
    generic(lambda c: c["Plant"].derived, *specs, allow=zmp_allowed)(fz, ctx)
    for bad in (np.nan, np.inf):
        for i, name in enumerate(("q", "v", "contact")):
            args = [q.copy(), v.copy(), contact.copy()]
            args[i][rng.integers(n), rng.integers(args[i].shape[1])] = bad
            fz.bad(name, plant.derived, *args, on, 20.0, 9.81)
    fz.bad("on_floor", plant.derived, q, v, contact, on[:-1], 20.0, 9.81)
    fz.ok(plant.derived, np.zeros((0, 6)), np.zeros((0, 6)), np.zeros((0, 4)), [], 20.0, 9.81)


def plant_set_pinned(fz: Fuzz, ctx: dict) -> None:
    for kind in (1, 2):
        generic(lambda c: c["Plant"].set_pinned, K(kind), N("x", 0.0), N("z", 0.0), N("foot_angle", 0.0))(
            fz, ctx
        )
    ctx["Plant"].set_pinned(1, 0.0, 0.0, 0.0)
    ctx["Plant"].set_pinned(2, 0.0, 0.0, 0.0)


def law_set_profile(fz: Fuzz, ctx: dict) -> None:
    law, rng = ctx["JumpLaw"], fz.rng
    for name, columns in (("stop", 3), ("foot_turn", 1), ("landing_height", 1), ("stand", 3), ("rise", 3)):
        c = 0.1 * rng.standard_normal((6, columns))
        fz.ok(law.set_profile, name, 0.2, c)
        for shape in ((6, columns + 1), (6, 0), (5, columns), (7, columns), (6, 10)):
            fz.bad(name, law.set_profile, name, 0.2, rng.standard_normal(shape))
        for bad in (np.nan, np.inf):
            x = c.copy()
            x[rng.integers(6), rng.integers(columns)] = bad
            fz.bad(name, law.set_profile, name, 0.2, x)
        for T in (0.0, -1.0, np.nan, np.inf):
            fz.bad("duration", law.set_profile, name, T, c)
        fz.bad(name, law.set_profile, name, 0.2, "x")
        fz.bad(name, law.set_profile, name, 0.2, np.zeros(6))
        fz.ok(law.set_profile, name, 0.2, c)
    fz.bad("profile", law.set_profile, "moon", 0.2, np.zeros((6, 3)))
    fz.bad(None, law.set_profile, None, 0.2, None, types=RAISES)


def law_set_push(fz: Fuzz, ctx: dict) -> None:
    rng = fz.rng
    specs = [
        N("start", 0.0),
        P("step", 0.1),
        ("free", None, 0.1 * rng.standard_normal((3, 9, 4)), None),
        V("first", np.zeros(9)),
        V("last", np.zeros(9)),
    ]
    generic(lambda c: c["JumpLaw"].set_push, *specs)(fz, ctx)
    law = ctx["JumpLaw"]
    for shape in ((3, 8, 4), (3, 9, 3), (3, 10, 4)):
        fz.bad("push", law.set_push, 0.0, 0.1, rng.standard_normal(shape), np.zeros(9), np.zeros(9))
    c = rng.standard_normal((3, 9, 4))
    c[1, 2, 3] = np.nan
    fz.bad("coefficients", law.set_push, 0.0, 0.1, c, np.zeros(9), np.zeros(9))
    fz.bad(None, law.set_push, 0.0, 0.1, np.zeros((3, 9)), np.zeros(9), np.zeros(9), types=RAISES)
    fz.ok(law.set_push, 0.0, 0.1, 0.1 * rng.standard_normal((3, 9, 4)), np.zeros(9), np.zeros(9))
    # (a huge or NaN-free far time is the table's last row, not an int overflow into a stray index)
    law.flown, law.mode = False, 0
    law.plan_duration = 1e300
    for t in (1e18, 1e300, 2.0**31 * 0.1):
        fz.ok(law.torque, t, 1, AIR_Y[:6], AIR_Y[6:])
    law.plan_duration = 0.3


def law_last_a2c(fz: Fuzz, ctx: dict) -> None:
    law = ctx["JumpLaw"]
    fz.ok(law.set_last_a2c, np.ones(3))
    out = fz.ok(law.get_last_a2c)
    if out is None or list(out) != [1.0, 1.0, 1.0]:
        fz.failures.append(f"JumpLaw.get_last_a2c: {out!r}")
    fz.ok(law.set_last_a2c, None)
    if law.get_last_a2c() is not None:
        fz.failures.append("JumpLaw.set_last_a2c(None) kept a value")
    for value, expect in _vector_mutations(fz.rng, 3):
        if expect == "value":
            fz.bad("last_a2c", law.set_last_a2c, value)
        elif expect == "raises" and value is not None:
            fz.bad("last_a2c", law.set_last_a2c, value, types=RAISES)
        else:
            fz.any(law.set_last_a2c, value)
    fz.ok(law.set_last_a2c, None)


def law_mode(fz: Fuzz, ctx: dict) -> None:
    law = ctx["JumpLaw"]
    for mode in range(5):
        fz.ok(setattr, law, "mode", mode)
    for bad in (-(2**31), -1, 5, 2**31 - 1):
        fz.bad("mode", setattr, law, "mode", bad)
    fz.bad(None, setattr, law, "mode", 2**40, types=RAISES)
    law.mode = 0


def _law_in_each_mode(ctx):
    """(law settings, t, kind) in which the law answers: push-off, stop, flight, landing, standing."""
    return [(False, 0, 0.1, 1), (False, 1, 0.5, 1), (True, 2, 0.5, 0), (True, 3, 0.5, 1), (True, 4, 0.5, 2)]


def law_torque(fz: Fuzz, ctx: dict) -> None:
    law = ctx["JumpLaw"]
    q, v = AIR_Y[:6].copy(), AIR_Y[6:].copy()
    for flown, mode, t, kind in _law_in_each_mode(ctx):

        def before(c, flown=flown, mode=mode):
            c["JumpLaw"].flown, c["JumpLaw"].mode = flown, mode

        # (None: the Python controller answers there — not ready, or singular)
        generic(lambda c: c["JumpLaw"].torque, N("t", t), K(kind), V("q", q), V("v", v), before=before)(
            fz, ctx
        )
    law.flown, law.mode = False, 0
    # not ready: a mode's entry is the Python controller's (None, no read of an empty profile)
    law.set_profile("rise", 1.0, None)
    law.flown, law.mode = True, 4
    out = fz.ok(law.torque, 0.5, 2, q, v)
    if out is not None:
        fz.failures.append("JumpLaw.torque: answered in standing without a rise profile")
    law.set_profile("rise", 0.2, 0.1 * np.ones((6, 3)))
    law.flown, law.mode = False, 0


def law_ready(fz: Fuzz, ctx: dict) -> None:
    generic(lambda c: c["JumpLaw"].ready, N("t", 0.1), K(1))(fz, ctx)


def law_time_torque(fz: Fuzz, ctx: dict) -> None:
    law = ctx["JumpLaw"]
    law.flown, law.mode = False, 0
    max_calls = ctx["core"].MAX_CALLS
    q, v = AIR_Y[:6].copy(), AIR_Y[6:].copy()
    generic(
        lambda c: c["JumpLaw"].time_torque, N("t", 0.1), K(1), V("q", q), V("v", v), C("calls", 3, max_calls)
    )(fz, ctx)
    law.set_profile("stop", 1.0, None)
    fz.bad("ready", law.time_torque, 0.5, 1, q, v, 3)
    law.set_profile("stop", 0.2, 0.1 * np.ones((6, 3)))


def law_time_pinocchio_calls(fz: Fuzz, ctx: dict) -> None:
    max_calls = ctx["core"].MAX_CALLS
    q, v = AIR_Y[:6].copy(), AIR_Y[6:].copy()
    for kind in (0, 1, 2):
        generic(
            lambda c: c["JumpLaw"].time_pinocchio_calls,
            K(kind),
            V("q", q),
            V("v", v),
            C("calls", 3, max_calls),
        )(fz, ctx)


def law_init(fz: Fuzz, ctx: dict) -> None:
    core, b, rng = ctx["core"], ctx["blobs"], fz.rng
    fz.ok(core.JumpLaw, b["ground"], b["air"])
    for i, name in enumerate(("ground", "air")):
        for wrong in (
            b["flat"],
            b["air"] if name == "ground" else b["ground"],
            b"",
            rng.bytes(200),
            b[name][: int(rng.integers(1, len(b[name])))],
        ):
            args = [b["ground"], b["air"]]
            args[i] = wrong
            fz.bad(name, core.JumpLaw, *args)
    for _ in range(FLIPS):
        for i, name in enumerate(("ground", "air")):
            args = [b["ground"], b["air"]]
            args[i] = _flipped(b[name], rng)
            try:
                law = core.JumpLaw(*args)
            except VALUE as exc:
                if name not in str(exc):
                    fz.failures.append(
                        f"JumpLaw.__init__: a corrupted {name} model, refused without its name: {exc}"
                    )
                continue
            fz.calls += 1
            fz.any(law.time_pinocchio_calls, 0, AIR_Y[:6], AIR_Y[6:], 2)
            fz.any(law.time_pinocchio_calls, 1, AIR_Y[:6], AIR_Y[6:], 2)


def command(fz: Fuzz, ctx: dict) -> None:
    fz.bad(None, ctx["core"].Command, types=(TypeError,))


def python_command(fz: Fuzz, ctx: dict) -> None:
    core, plant = ctx["core"], ctx["Plant"]
    fz.ok(core.PythonCommand, lambda t, kind, q, v: np.zeros(3))
    fz.bad(None, core.PythonCommand, 3, types=RAISES)
    fz.bad(None, core.PythonCommand, None, types=RAISES)
    m = ctx["sizes"][0]
    for answer, match in (
        (np.array([0.0, np.nan, 0.0]), "torque"),
        (np.array([np.inf, 0, 0]), "torque"),
        (np.zeros(2), "3 numbers"),
        (np.zeros(4), "3 numbers"),
        ("x", "3 numbers"),
        (np.zeros((3, 1)), "3 numbers"),
        (None, "3 numbers"),
    ):
        loop = core.FastLoop(plant, core.PythonCommand(lambda t, kind, q, v, a=answer: a), 1000.0, 0.02)
        # (the first sample holds the command already set; the callback is asked from the second on)
        fz.bad(match, loop.run, 0, 0.0, AIR_Y, 1e-4, 1, None, [0] * m, 0, 10**9, math.inf)

    def boom(t, kind, q, v):
        raise KeyError("boom")

    loop = core.FastLoop(plant, core.PythonCommand(boom), 1000.0, 0.02)
    fz.bad("boom", loop.run, 0, 0.0, AIR_Y, 1e-4, 1, None, [0] * m, 0, 10**9, math.inf, types=(KeyError,))


def loop_init(fz: Fuzz, ctx: dict) -> None:
    core = ctx["core"]
    specs = [F(ctx["Plant"]), F(ctx["command"]), P("rate", 1000.0), N("t_final", 0.02)]
    generic(lambda c: core.FastLoop, *specs)(fz, ctx)
    fz.bad(None, core.FastLoop, None, ctx["command"], 1000.0, 0.02, types=RAISES)
    fz.bad(None, core.FastLoop, ctx["Plant"], ctx["Plant"], 1000.0, 0.02, types=RAISES)
    fz.bad(None, core.FastLoop, ctx["Plant"], None, 1000.0, 0.02, types=RAISES)


def loop_set_held(fz: Fuzz, ctx: dict) -> None:
    z = np.zeros(3)
    specs = [V("raw", z), V("omega", z), V("tau", z), F(True), F([0, 0, 0]), F(False), F([0, 0, 0])]
    generic(lambda c: c["FastLoop"].set_held, *specs)(fz, ctx)
    loop = ctx["FastLoop"]
    for flags in ([0, 0], [0, 0, 0, 0], []):
        fz.bad("clipping", loop.set_held, z, z, z, True, flags, False, [0, 0, 0])
        fz.bad("clips", loop.set_held, z, z, z, True, [0, 0, 0], False, flags)
    fz.bad("clips", loop.set_held, z, z, z, True, [0, 0, 0], False, [0, -1, 0])
    fz.bad(None, loop.set_held, z, z, z, True, [0, 0, 0], False, [2**64, 0, 0], types=RAISES)
    loop.set_held(z, z, z, True, [0, 0, 0], False, [0, 0, 0])


def loop_run(fz: Fuzz, ctx: dict) -> None:
    core, sizes = ctx["core"], ctx["sizes"]
    loop = core.FastLoop(ctx["Plant"], ctx["command"], 1000.0, 0.02)
    ctx["run_loop"] = loop
    for kind in (0, 1, 2):
        y = _y(kind)
        if kind:
            ctx["Plant"].set_pinned(kind, 0.0, 0.0, 0.0)
        specs = [
            K(kind),
            N("t", 0.0),
            V("y", y),
            P("h", 1e-4),
            ("count", "n", 0, None),
            F(None),
            F([0] * sizes[kind]),
            ("count", "steps", 0, None),
            F(10**9),
            ("t_return", "t_return", math.inf, None),
        ]
        generic(lambda c: loop.run, *specs)(fz, ctx)
        args = [kind, 0.0, y, 1e-4, 0, None, [0] * sizes[kind], 0, 10**9, math.inf]
        for k1, expect in _vector_mutations(fz.rng, len(y)):
            args[5] = k1
            if expect == "value":
                fz.bad("k1", loop.run, *args)
            elif expect == "raises" and k1 is not None:
                fz.bad("k1", loop.run, *args, types=RAISES)
            else:
                fz.any(loop.run, *args)
        args[5] = None
        for active in ([0] * (sizes[kind] + 1), [0] * max(sizes[kind] - 1, 0) if sizes[kind] else [0]):
            args[6] = active
            fz.bad("active", loop.run, *args)
    # the flat phase needs the flat-foot model
    plant = core.Plant(ctx["blobs"]["air"], ctx["blobs"]["ground"], ctx["blobs"]["ground"])
    plant.set_floor(0.8, 1e-9, -0.1, 0.0, 0.1)
    other = core.FastLoop(plant, ctx["command"], 1000.0, 0.02)
    fz.bad("flat", other.run, 2, 0.0, np.zeros(8), 1e-4, 0, None, [], 0, 10**9, math.inf)


def _onset(ctx):
    """A loop that stopped at a step with an onset (the tip reaches the floor)."""
    core = ctx["core"]
    loop = core.FastLoop(ctx["Plant"], ctx["command"], 1000.0, 0.05)
    status = loop.run(0, 0.0, DROP_Y, 1e-4, 0, None, [0] * ctx["sizes"][0], 0, 10**9, math.inf)
    return loop, status


def loop_locate(fz: Fuzz, ctx: dict) -> None:
    core = ctx["core"]
    fresh = core.FastLoop(ctx["Plant"], ctx["command"], 1000.0, 0.02)
    fz.bad("onset", fresh.locate)  # (before any run: no step to locate in, nothing read)
    loop, status = _onset(ctx)
    if status != 2:
        fz.failures.append(f"FastLoop.locate: the drop did not stop at an onset (status {status})")
        return
    fz.ok(loop.locate)
    fz.ok(loop.locate)
    # the plant's guards changed since that run: refused, not read with the old sizes
    plant = ctx["Plant"]
    m = ctx["sizes"][0]
    plant.set_guards(
        0, [3] * (m + 2), [0] * (m + 2), [0.0] * (m + 2), [1.0] * (m + 2), [0] * (m + 2), [0] * (m + 2)
    )
    fz.bad("guards", loop.locate)
    fz.ok(loop.run, 0, 0.0, AIR_Y, 1e-4, 0, None, [0] * (m + 2), 0, 10**9, 0.0)
    fz.bad("onset", loop.locate)  # (the last run did not stop at an onset)
    _restore_guards(ctx)


def _restore_guards(ctx):
    from jumpbot_pin.simulation.fast_path import guard_layout
    from jumpbot_pin.simulation.location import state_only

    sim_phases = ctx["phases"]
    for kind, phase in enumerate((sim_phases.air, sim_phases.ground, sim_phases.flat)):
        ctx["Plant"].set_guards(kind, *guard_layout(phase))
        ctx["Plant"].set_state_only(kind, [int(state_only(phase, i)) for i in range(phase.size)])


def loop_onset_step(fz: Fuzz, ctx: dict) -> None:
    core = ctx["core"]
    fresh = core.FastLoop(ctx["Plant"], ctx["command"], 1000.0, 0.02)
    fz.bad("onset", fresh.onset_step)
    loop, status = _onset(ctx)
    if status == 2:
        fz.ok(loop.onset_step)


def loop_reads(name):
    def case(fz: Fuzz, ctx: dict) -> None:
        loop, _ = _onset(ctx)
        args = (False,) if name == "held" else ()
        fz.ok(getattr(loop, name), *args)
        fresh = ctx["core"].FastLoop(ctx["Plant"], ctx["command"], 1000.0, 0.02)
        fz.ok(getattr(fresh, name), *args)
        if name == "held":
            fz.ok(loop.held, True)
            fz.bad(None, loop.held, "x", types=RAISES)

    return case


def _plant_cases() -> dict:
    max_calls = 10_000_000
    z3 = np.zeros(3)
    return {
        "Plant": lambda fz, ctx: None,
        "Plant.__init__": plant_init,
        "Plant.set_envelope": generic(
            lambda c: c["Scratch"].set_envelope,
            F(True),
            V("limit", [30.0, 30.0, 30.0]),
            M("fast", np.abs(np.random.default_rng(0).standard_normal((3, 7)))),
        ),
        "Plant.set_floor": generic(
            lambda c: c["Scratch"].set_floor,
            N("mu", 0.8),
            N("eps", 1e-9),
            N("r0x", -0.1),
            N("r0z", 0.0),
            N("heel_x", 0.1),
        ),
        "Plant.set_state_only": plant_set_state_only,
        "Plant.generated_aba": plant_generated_aba,
        "Plant.set_generated_aba": plant_set_generated_aba,
        "Plant.time_rhs": _phase_vectors(
            lambda c: c["Plant"].time_rhs,
            extra=(lambda n: V("raw", z3), lambda n: V("held", z3), lambda n: C("calls", 3, max_calls)),
        ),
        "Plant.set_tolerances": generic(
            lambda c: c["Scratch"].set_tolerances, P("rtol", 1e-9), P("atol", 1e-11)
        ),
        "Plant.set_pinned": plant_set_pinned,
        "Plant.set_guards": plant_set_guards,
        "Plant.rhs": _phase_vectors(
            lambda c: c["Plant"].rhs, extra=(lambda n: V("raw", z3), lambda n: V("held", z3))
        ),
        "Plant.contact_forces": _phase_vectors(
            lambda c: c["Plant"].contact_forces, extra=(lambda n: V("dy", np.zeros(n)),)
        ),
        "Plant.guard_values": _phase_vectors(
            lambda c: c["Plant"].guard_values, extra=(lambda n: V("dy", np.zeros(n)),)
        ),
        "Plant.step": _phase_vectors(
            lambda c: c["Plant"].step,
            extra=(
                lambda n: N("h", 1e-4),
                lambda n: V("k1", np.zeros(n)),
                lambda n: V("raw", z3),
                lambda n: V("held", z3),
            ),
        ),
        "Plant.derived": plant_derived,
        "Plant.aba_air": generic(
            lambda c: c["Plant"].aba_air, V("q", AIR_Y[:6]), V("v", AIR_Y[6:]), V("tau", np.zeros(6))
        ),
        "Plant.aba_air_rk4_loop": generic(
            lambda c: c["Plant"].aba_air_rk4_loop,
            V("q0", AIR_Y[:6]),
            V("v0", AIR_Y[6:]),
            V("tau", np.zeros(6)),
            N("h", 1e-3),
            ("count", "steps", 5, max_calls),
        ),
    }


def _law_cases() -> dict:
    cases = {
        "Command": command,
        "Command.__init__": command,
        "PythonCommand": lambda fz, ctx: None,
        "PythonCommand.__init__": python_command,
        "JumpLaw": lambda fz, ctx: None,
        "JumpLaw.__init__": law_init,
        "JumpLaw.mode": law_mode,
        "JumpLaw.finish_flat": flag_property("JumpLaw", "finish_flat"),
        "JumpLaw.flown": flag_property("JumpLaw", "flown"),
        "JumpLaw.set_push": law_set_push,
        "JumpLaw.set_profile": law_set_profile,
        "JumpLaw.get_last_a2c": law_last_a2c,
        "JumpLaw.set_last_a2c": law_last_a2c,
        "JumpLaw.time_torque": law_time_torque,
        "JumpLaw.time_pinocchio_calls": law_time_pinocchio_calls,
        "JumpLaw.ready": law_ready,
        "JumpLaw.torque": law_torque,
    }
    for name in (
        "kp",
        "kd",
        "gravity",
        "kp_height",
        "kd_height",
        "kp_trunk",
        "kd_trunk",
        "kp_stand",
        "kd_stand",
        "friction_share",
        "zmp_margin",
        "middle",
        "r0x",
        "r0z",
        "plan_duration",
        "stop_start",
        "touchdown_time",
        "rest_height",
        "trunk_hold",
        "stand_start",
    ):
        cases[f"JumpLaw.{name}"] = finite_property("JumpLaw", name)
    return cases


def _loop_cases() -> dict:
    return {
        "FastLoop": lambda fz, ctx: None,
        "FastLoop.__init__": loop_init,
        "FastLoop.set_held": loop_set_held,
        "FastLoop.held": loop_reads("held"),
        "FastLoop.clip_state": loop_reads("clip_state"),
        "FastLoop.run": loop_run,
        "FastLoop.state": loop_reads("state"),
        "FastLoop.onset_step": loop_onset_step,
        "FastLoop.onsets": read_only("FastLoop", "onsets"),
        "FastLoop.check_due": read_only("FastLoop", "check_due"),
        "FastLoop.check_t": read_only("FastLoop", "check_t"),
        "FastLoop.check_hs": read_only("FastLoop", "check_hs"),
        "FastLoop.locate": loop_locate,
        "FastLoop.drain_rows": loop_reads("drain_rows"),
        "FastLoop.drain_clips": loop_reads("drain_clips"),
    }


#: one fuzz case per public name of ``_core`` (classes, their members, the module's constants)
CASES: dict[str, Callable[[Fuzz, dict], None]] = {
    "PINOCCHIO_VERSION": constant("PINOCCHIO_VERSION", str),
    "EIGEN_VERSION": constant("EIGEN_VERSION", str),
    "SIZEOF_DATA": constant("SIZEOF_DATA", int),
    "MAX_CALLS": constant("MAX_CALLS", int),
    **_plant_cases(),
    **_law_cases(),
    **_loop_cases(),
}


def main(seed: int = SEED) -> int:
    """Run every case (seeded); print a JSON summary; 1 if any check failed."""
    ctx = make_context()
    names = public_names(ctx["core"])
    fz = Fuzz(np.random.default_rng(seed))
    missing = sorted(names - set(CASES))
    for name in sorted(CASES):
        fz.case = name
        try:
            CASES[name](fz, ctx)
        except Exception as exc:  # noqa: BLE001 (a case that itself broke: a failure, named)
            fz.failures.append(f"{name}: the case raised {type(exc).__name__}: {exc}")
    print(json.dumps({"calls": fz.calls, "failures": fz.failures, "missing": missing}))
    return 1 if fz.failures or missing else 0


# -- the tests --------------------------------------------------------------------------------------------


@needs_core
def test_every_binding_has_a_fuzz_case():
    """The table's keys are the module's public names: a new binding, method or property needs its case."""
    assert public_names(compiled.core()) == set(CASES)


def _run(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONFAULTHANDLER": "1"}
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        env=env,
        cwd=Path(__file__).parent,
    )


@needs_core
def test_the_fuzz_of_every_binding_raises_or_returns_finite_values_and_never_crashes():
    """The seeded fuzz in a subprocess: exit 0 (no signal), every check passed, thousands of calls made."""
    done = _run(f"import sys, test_core_bindings_fuzz as f; sys.exit(f.main({SEED}))")
    assert done.returncode >= 0, f"the fuzz died of signal {-done.returncode}:\n{done.stderr[-3000:]}"
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["missing"] == []
    assert summary["failures"] == [], "\n".join(summary["failures"][:40])
    assert done.returncode == 0, done.stderr[-3000:]
    assert summary["calls"] > 2000


CAMPAIGN = r"""
import json, math, numpy as np, jumpbot_pin
from jumpbot_pin import compiled
from jumpbot_pin.simulation.simulator import HybridSimulator, SimulationSettings
core = compiled.core()
robot = jumpbot_pin.load()
sim = HybridSimulator(robot, lambda t, p, q, v: np.zeros(3), SimulationSettings(0.05, "air").for_robot(robot),
                      engine="compiled")
plant = sim.fast.plant
y, dy = np.zeros(12), np.zeros(12)
calls = {
    "guard_values(-2**31)": lambda: plant.guard_values(-2**31, y, dy),
    "guard_values(3)": lambda: plant.guard_values(3, y, dy),
    "set_guards(-1)": lambda: plant.set_guards(-1, [0], [0], [0.0], [1.0], [0], [0]),
    "set_guards(frame -2**31)": lambda: plant.set_guards(0, [0], [-2**31], [0.0], [1.0], [0], [0]),
    "set_guards(q index 6)": lambda: plant.set_guards(0, [1], [6], [0.0], [1.0], [0], [0]),
    "contact_forces(-2**31)": lambda: plant.contact_forces(-2**31, y, dy),
    "contact_forces(7)": lambda: plant.contact_forces(7, y, dy),
    "contact_forces(short y)": lambda: plant.contact_forces(1, np.zeros(2), np.zeros(2)),
    "aba_air(short q)": lambda: plant.aba_air(np.zeros(2), np.zeros(6), np.zeros(6)),
    "aba_air(short v)": lambda: plant.aba_air(np.zeros(6), np.zeros(1), np.zeros(6)),
    "aba_air(short tau)": lambda: plant.aba_air(np.zeros(6), np.zeros(6), np.zeros(3)),
    "aba_air(nan q)": lambda: plant.aba_air(np.full(6, np.nan), np.zeros(6), np.zeros(6)),
    "rhs(kind 3)": lambda: plant.rhs(3, y, np.zeros(3), np.zeros(3)),
    "set_state_only(-1)": lambda: plant.set_state_only(-1, []),
}
out = {}
for name, call in calls.items():
    try:
        r = call()
        out[name] = ["returned", repr(r)[:80]]
    except Exception as e:
        out[name] = [type(e).__name__, str(e)]
print(json.dumps(out))
"""

EXPECTED = {  # the campaign's defects (segfaults, out-of-bounds reads, NaN) and what they raise now
    "guard_values(-2**31)": ("ValueError", "kind"),
    "guard_values(3)": ("ValueError", "kind"),
    "set_guards(-1)": ("ValueError", "kind"),
    "set_guards(frame -2**31)": ("IndexError", "frame -2147483648"),
    "set_guards(q index 6)": ("IndexError", "coordinate 6"),
    "contact_forces(-2**31)": ("ValueError", "kind"),
    "contact_forces(7)": ("ValueError", "kind"),
    "contact_forces(short y)": ("ValueError", "y: wrong length 2, expected 8"),
    "aba_air(short q)": ("ValueError", "q: wrong length 2, expected 6"),
    "aba_air(short v)": ("ValueError", "v: wrong length 1, expected 6"),
    "aba_air(short tau)": ("ValueError", "tau: wrong length 3, expected 6"),
    "aba_air(nan q)": ("ValueError", "q: non-finite entry nan at index 0"),
    "rhs(kind 3)": ("ValueError", "kind"),
    "set_state_only(-1)": ("ValueError", "kind"),
}


@needs_core
def test_the_campaigns_crashes_and_stray_reads_are_named_errors():
    """issue 30 item 4's calls (old core: exit 139/135, numbers read out of bounds, NaN): named errors now."""
    done = _run(CAMPAIGN)
    assert done.returncode == 0, f"exit {done.returncode}:\n{done.stderr[-3000:]}"
    out = json.loads(done.stdout.strip().splitlines()[-1])
    for name, (kind, words) in EXPECTED.items():
        assert out[name][0] == kind and words in out[name][1], (name, out[name])


@needs_core
def test_the_compiled_controller_checks_its_arguments_before_the_core():
    """CompiledJumpController(t, phase, q, v): InvalidArgumentError naming the argument (not the core's
    bare ValueError, nor a read of a short array)."""
    import jumpbot_pin
    from jumpbot_pin.compiled.jump_law import CompiledJumpController
    from jumpbot_pin.dynamics.jumpbot import Phase
    from jumpbot_pin.errors import InvalidArgumentError
    from jumpbot_pin.planning.feasibility import plan_push_off
    from jumpbot_pin.planning.target import JumpTarget

    robot = jumpbot_pin.load()
    controller = CompiledJumpController(robot, plan_push_off(robot, JumpTarget()))
    q, v = np.array([0.0, 0.0, 0.2, -0.5, 0.9, -0.4]), np.zeros(6)
    reference = controller(0.01, Phase.GROUND, q, v)
    assert reference.shape == (3,) and np.isfinite(reference).all()
    for args, name in (
        ((math.nan, Phase.GROUND, q, v), "t"),
        ((math.inf, Phase.GROUND, q, v), "t"),
        (("0.1", Phase.GROUND, q, v), "t"),
        ((0.01, "moon", q, v), "phase"),
        ((0.01, [1], q, v), "phase"),
        ((0.01, Phase.GROUND, q[:5], v), "q"),
        ((0.01, Phase.GROUND, np.append(q, 0.0), v), "q"),
        ((0.01, Phase.GROUND, q, np.full(6, np.nan)), "v"),
        ((0.01, Phase.GROUND, q, "v"), "v"),
    ):
        with pytest.raises(InvalidArgumentError) as caught:
            controller(*args)
        assert caught.value.argument == name, (args, caught.value)
    np.testing.assert_array_equal(controller(0.01, "ground", q, v), reference)
    with pytest.raises(InvalidArgumentError) as caught:
        compiled.model_bytes("not a model")
    assert caught.value.argument == "model"


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else SEED))
