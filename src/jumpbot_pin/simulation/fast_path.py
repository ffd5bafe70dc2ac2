"""The compiled loop inside the simulator: the air, tip-hinge and flat-foot phases run in C++.

:class:`FastPath` hands the simulator's loop (:mod:`.simulator`) to ``_core.FastLoop`` (``cpp/segment.cpp``)
while the run is in one of the three ABA phases with a sampled controller. The C++ loop does what the
Python one does there — the samples (controller, envelope, torque-dependent guards, the row, the clip
counts) and the Dormand–Prince steps with the guard vector at each step end — and returns at the top of
the Python loop before anything else: an onset in a step (located in C++ by ``location.py``'s rules,
:meth:`FastPath.located`; Python fires it), an onset right after a sample (Python finishes that sample),
a sample the compiled jump law leaves to Python (a mode entry), a progress check, an integration failure
(Python repeats the step and raises); when only the work budget's check is due (CHECK) Python makes it and
the compiled loop goes on. So resets, impacts, mode choice and every other contact phase stay the Python
reference code.

The guard vector of a phase is read from its families (:class:`~.guard_families.PointHeights`,
:class:`~.guard_families.JointLimits`, :class:`~.contact_phase.ContactGuards`); a phase that watches any
other family runs in Python. A controller that is not compiled is called back (``Actuation.checked``).
"""

from __future__ import annotations

import numpy as np

from ..compiled import core, model_bytes
from ..dynamics.jumpbot import ACTUATED_JOINTS, Phase
from .contact_phase import EPSILON, ContactGuards
from .events import EventKind, TorqueLimitDetails
from .guard_families import JointLimits, PointHeights
from .location import state_only

__all__ = ["FastPath", "guard_layout"]

AIR, GROUND, FLAT = 0, 1, 2
STEP_ONSET, SAMPLE_ONSET, CHECK = 2, 1, 3
#: phase kinds of the core, by Phase (the controller's argument)
PHASE_OF_KIND = (Phase.AIR, Phase.GROUND, Phase.FLAT)

# guard kinds of cpp/core.hpp
FRAME_Z, Q_LOWER, Q_UPPER, TIP_HEIGHT, HEEL_HEIGHT = 0, 1, 2, 3, 4
NORMAL = {"tip": 5, "heel": 6}
FRICTION = {"tip": 7, "heel": 8, "foot": 9}
HEIGHT = {"tip": TIP_HEIGHT, "heel": HEEL_HEIGHT}


def guard_layout(phase) -> tuple[list, ...] | None:
    """The phase's guard vector as the core's lists (kinds, index, param, sign, geometric, force), or None.

    None: a family the core does not evaluate (the phase then runs in Python).
    """
    kinds, index, param, geometric, force = [], [], [], [], []
    checked = {id(family) for family, _ in phase.sample_checks}
    for family in phase.families:
        start = len(kinds)
        if type(family) is PointHeights:
            for fid in family.frames:
                kinds.append(FRAME_Z), index.append(int(fid)), param.append(0.0)
        elif type(family) is JointLimits:
            for k, low in zip(family.index.tolist(), family.lower.tolist(), strict=True):
                kinds.append(Q_LOWER), index.append(k), param.append(low)
            for k, high in zip(family.index.tolist(), family.upper.tolist(), strict=True):
                kinds.append(Q_UPPER), index.append(k), param.append(high)
        elif type(family) is ContactGuards:
            floor = family.floor
            for what, who, sign in family.terms:
                if what == "normal":
                    kinds.append(NORMAL[who]), index.append(0), param.append(0.0)
                elif what == "friction":
                    kinds.append(FRICTION[who]), index.append(0), param.append(0.0)
                elif what == "height":
                    kinds.append(HEIGHT[who]), index.append(0), param.append(0.0)
                elif what == "margin":
                    low = sign < 0
                    limit = floor.lower[who] if low else floor.upper[who]
                    kinds.append(Q_LOWER if low else Q_UPPER)
                    index.append(int(who)), param.append(float(limit))
                else:  # slip, stop forces: not in an ABA phase
                    return None
        else:
            return None
        size = len(kinds) - start
        if size != family.size:
            return None
        geometric.extend(
            j in family.geometric if type(family) is ContactGuards else False for j in range(size)
        )
        force.extend([id(family) in checked] * size)
    signs = [-float(guard.direction) for guard in phase.guards]
    return kinds, index, param, signs, [int(g) for g in geometric], [int(f) for f in force]


class FastPath:
    """The compiled loop of one run (see the module); ``kind_of(phase)`` says whether it covers a phase.

    Args:
        simulator: the :class:`~.simulator.HybridSimulator` (its robot, phases, actuation, settings, log).
        law: the compiled command (``_core.JumpLaw``) or None (the controller is called back).
    """

    def __init__(self, simulator, law=None) -> None:
        c = core()
        self.sim = simulator
        phases, robot, settings = simulator.phases, simulator.robot, simulator.settings
        flat = phases.flat
        ground = model_bytes(robot.ground.model)
        # (a phase set without its exact flat-foot phase runs the flat mode in its KKT phase, in Python)
        self.plant = c.Plant(
            model_bytes(robot.air.model), ground, ground if flat is None else model_bytes(flat.model)
        )
        actuators = robot.actuators
        if actuators.kind == "ideal":
            self.plant.set_envelope(False, np.asarray(actuators.limit, dtype=float), np.zeros((3, 7)))
        else:
            figures = actuators.envelope_figures
            self.plant.set_envelope(True, np.zeros(3), np.ascontiguousarray(figures))
        floor = phases.floor
        heel_x = 0.0 if flat is None else flat.heel_x
        self.plant.set_floor(float(floor.mu), EPSILON, float(floor.r0[0]), float(floor.r0[1]), heel_x)
        self.plant.set_tolerances(settings.rtol, settings.atol)
        self.kinds: dict[int, int] = {}
        for kind, phase in ((AIR, phases.air), (GROUND, phases.ground), (FLAT, flat)):
            if phase is None:
                continue
            layout = guard_layout(phase)
            if layout is None or any(f.watches and type(f) is not ContactGuards for f in phase.families):
                continue
            self.plant.set_guards(kind, *layout)
            self.plant.set_state_only(kind, [int(state_only(phase, i)) for i in range(phase.size)])
            self.kinds[id(phase)] = kind
        actuation = simulator.actuation
        if law is None:
            checked = actuation.checked

            def callback(t, kind, q, v):
                q.flags.writeable = False
                v.flags.writeable = False
                return checked(t, PHASE_OF_KIND[kind], q, v)

            law = c.PythonCommand(callback)
        self.command = law
        self.loop = c.FastLoop(self.plant, law, float(simulator.rate), float(settings.t_final))

    def kind_of(self, phase) -> int | None:
        """The core's phase kind of ``phase``, None if it runs in Python."""
        return self.kinds.get(id(phase))

    def run(self, kind: int, t: float, y: np.ndarray, h: float, n: int, t_return: float):
        """Run the compiled loop from the top of the Python loop; returns (status, t, y, h, n).

        The simulator's k1, latches, step count, actuation and log are brought up to date.
        """
        sim, loop, phase = self.sim, self.loop, self.sim.phase
        actuation = sim.actuation
        if kind != AIR:
            self.plant.set_pinned(kind, *phase.pinned())
        raw, omega, tau, *clips = actuation.state()
        loop.set_held(
            np.asarray(raw, dtype=float), np.asarray(omega, dtype=float), np.asarray(tau, dtype=float), *clips
        )
        k1 = sim.k1
        status = loop.run(
            kind, t, np.ascontiguousarray(y, dtype=float), h, n,
            None if k1 is None else np.ascontiguousarray(k1, dtype=float),
            phase.active.astype(int).tolist(), sim.steps, sim.checkpoint, t_return,
        )
        t, y, h, n, k1, active, steps = loop.state()
        sim.k1 = k1
        phase.active = np.array(active, dtype=bool)
        sim.steps = steps
        raw, omega, tau, within = loop.held(False)
        actuation.set_state(raw, omega, tau, within, *loop.clip_state())
        self._drain(phase.phase)
        if loop.check_due:  # the work budget's check after that step, where advance makes it (it may raise)
            sim.checkpoint = sim.budget.check(steps, loop.check_t, loop.check_hs)
        return status, t, y, h, n

    def before_sample(self):
        """The command held before the sample that the loop returned from (SAMPLE_ONSET), a snapshot."""
        raw, omega, tau, within = self.loop.held(True)
        return (np.array(tau), np.array(raw), raw.tolist(), omega.tolist(), bool(within))

    def onset_step(self):
        """(t0, y0, hs, k1, t1, y1, onsets) of the step with onsets; the phase's stepper gets its stages."""
        t0, y0, hs, k1, t1, y1, stages = self.loop.onset_step()
        self.sim.phase.stepper.k[:] = stages
        return t0, y0, hs, k1, t1, y1, list(self.loop.onsets)

    def located(self) -> tuple[float, np.ndarray, list[int]] | None:
        """The event in that step located in C++ (location.py's rules): (t, y, guards that fire), or None.

        None when the core met what the Python code raises on (a non-finite value, no convergence): the
        simulator then locates it itself.
        """
        found = self.loop.locate()
        if found is None:
            return None
        _, first, t_event, y_event = found
        return t_event, y_event, list(first)

    def derived_quantities(self, robot, phase, q, v, contact, check=None) -> dict[str, np.ndarray]:
        """:func:`~.log.derived_quantities` in C++ (the same formulas; ``check`` called once first)."""
        if check is not None:
            check()
        on_floor = (np.asarray(phase) != Phase.AIR.value).astype(int).tolist()
        com, com_velocity, zmp, energy = self.plant.derived(
            np.ascontiguousarray(q, dtype=float),
            np.ascontiguousarray(v, dtype=float),
            np.ascontiguousarray(contact, dtype=float),
            on_floor,
            float(robot.mass),
            float(robot.gravity),
        )
        grf = contact[:, :2] + contact[:, 2:]
        return {"grf": grf, "com": com, "com_velocity": com_velocity, "zmp": zmp, "energy": energy}

    def _drain(self, phase: Phase) -> None:
        log = self.sim.log
        t, q, v, tau, contact = self.loop.drain_rows()
        if len(t):
            log.rows(t, phase, q, v, tau, contact)
        for time, j, raw, limit in self.loop.drain_clips():
            log.event(time, EventKind.TORQUE_LIMIT, TorqueLimitDetails(ACTUATED_JOINTS[j], raw, limit))
