"""The hybrid ground/air simulator: the paper's direct-dynamics block (Section 3.1.2), built from pieces.

    settings.py SimulationSettings · actuation.py Actuation (the controller's command, clipped, held) ·
    phases.py GroundPhase (4-DOF ABA, tip hinge), FlatPhase (3-DOF ABA, foot flat), AirPhase (6-DOF ABA) ·
    contact_phase.py ContactPhase (any other contact mode: KKT) and ContactGuards (every phase's contacts
    and stops) · guard_families.py (falls, limits of the coordinates without stops) · contact_switch.py
    ContactSwitch (impacts, mode choice, the controller asked again), PhaseSet · location.py (Brent) ·
    log.py · here: the loop.

The loop integrates the current phase's equations of motion (Eq. 1) by Dormand–Prince 5(4) with error
control (rtol, atol on every state entry); steps never cross a control sample, a log time or t_final. At
every step end it evaluates the phase's guard vector g(y, ẏ); a guard that has become ≤ 0 (and is not
latched) is an onset. The earliest onset in the step is located on the step's dense output, the state
there is recomputed by one Runge–Kutta step from the step's start (5th order, time to ~1e-13 s), and the
guards that fire then are handled in guard-vector order: log-only guards log their event (and one row),
a guard with a reset map switches the phase (its events and rows logged by the reset), and the new phase
begins with its families' entry rules. With a sampled controller the torque changes at the samples, so the
torque-dependent guards (the contact forces, the friction margins) are checked again right after each
sample (their events then have ``at_sample``); at every contact switch the controller is asked again.
After each accepted step a contact phase puts its state back on its constraints. "torque_limit" is logged
when a motor's command starts being clipped.

Adding a log-only guard means adding a family to the phases of :func:`robot_phases`; a new contact mode
is a new :class:`~jumpbot_pin.dynamics.foot_contact.ContactMode`; the loop does not change.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable

import numpy as np

from ..checks import as_vector
from ..compiled import resolve_engine
from ..compiled.jump_law import CompiledJumpController
from ..control.protocol import Controller, reset_controller
from ..dynamics.jumpbot import Jumpbot
from ..errors import InvalidArgumentError, SimulationError
from .actuation import Actuation
from .contact_switch import PhaseSet
from .events import EndDetails, EventKind
from .fast_path import CHECK, SAMPLE_ONSET, STEP_ONSET, FastPath
from .guards import Guard
from .location import SAME_TIME, earlier_crossings, locate, refine
from .log import Log
from .phases import HybridPhase
from .progress import ChatterWatch
from .result import SimulationResult
from .settings import SimulationSettings, WorkBudget, check_start
from .time_stepping import TIME_STEP, WALL_CHECK_EVERY, Tumble

__all__ = ["Controller", "HybridSimulator", "SimulationSettings", "robot_phases", "simulate"]

#: s; a smaller step means the integration has failed.
H_MIN = 1e-13
#: events in a row without time advancing: the contact model chatters.
MAX_SAME_TIME_EVENTS = 50
#: accepted steps per control (or log) period, on average, before the run is given up.
MAX_STEPS_PER_SAMPLE = 100


class _Falling(Exception):
    """Raised inside the loop when a named point reaches the floor and the run does not stop on "fall"."""

    def __init__(self, time: float, q: np.ndarray, v: np.ndarray) -> None:
        super().__init__("fall")
        self.time, self.q, self.v = time, q, v


class _Stop(Exception):
    """Raised inside the loop when an event the caller chose to stop on has been logged."""

    def __init__(self, kind: str, time: float) -> None:
        super().__init__(kind)
        self.kind = kind
        self.time = time


def robot_phases(robot: Jumpbot, actuation: Actuation, settings: SimulationSettings) -> PhaseSet:
    """The run's phases, by contact mode, each watching its guard families (the one place that binds them)."""
    return PhaseSet(robot, actuation, settings)


class HybridSimulator:
    """One run: the phases, the actuation, the log and the loop that drives them (see the module)."""

    def __init__(
        self,
        robot: Jumpbot,
        controller: Controller,
        settings: SimulationSettings,
        progress: Callable[[float, float], object] | None = None,
        engine: str = "python",
    ) -> None:
        self.robot = robot
        self.controller = controller
        self.settings = settings
        self.progress = progress
        self.stop_on = settings.stop_on
        self.sampled = settings.sampled
        self.rate = settings.row_rate
        self.actuation = Actuation(controller, robot.actuators)
        self.phases = robot_phases(robot, self.actuation, settings)
        self.log = Log(self.actuation)
        self.phase: HybridPhase | None = None
        self.k1: np.ndarray | None = None
        self.steps = 0
        self.max_steps = int(MAX_STEPS_PER_SAMPLE * (settings.t_final * self.rate + 10))
        self.budget = WorkBudget(settings, self.max_steps)
        self.checkpoint = self.budget.checkpoint  # the budget is checked once self.steps passes it
        self.same_time_events, self.last_event_time = 0, -1.0
        self.tumbled: Tumble | None = None  # the time steps after a fall, once it happened
        self.chatter = ChatterWatch(1.0 / self.rate)
        #: a fall does not end the run: it goes on by time steps (:mod:`.time_stepping`)
        self.tumbles = EventKind.FALL not in self.stop_on
        self.fast = None
        if engine == "compiled" and self.sampled and EventKind.TORQUE_LIMIT not in self.stop_on:
            # (the compiled jump law is called directly only when it is the controller itself, not wrapped)
            law = controller.compiled_law if isinstance(controller, CompiledJumpController) else None
            self.fast = FastPath(self, law)

    # -- the loop ---------------------------------------------------------------------------------
    def run(self, q0: np.ndarray, v0: np.ndarray) -> SimulationResult:
        """Simulate from the air-coordinate state (q0 (6,), v0 (6,)) to t_final or a stopping event."""
        t_final = self.settings.t_final
        t = 0.0
        self.budget.start()
        phase = self.phases[self.settings.phase]
        y = phase.state_of(q0, v0)
        reset_controller(self.controller, 0.0, phase.phase, q0.copy(), v0.copy())
        self.phase = phase
        self.actuation.update(0.0, phase.phase, *phase.air_state(y))
        phase, y = self.phases.switch.start(0.0, phase, *phase.air_state(y), self.log)
        self.phase = phase
        try:
            if not self.sampled:
                phase.stepper.rhs(0.0, y)
                self.account_clips(0.0, y)
            try:
                y = self.enter(0.0, phase, y)  # (it follows itself: its latches are all clear)
                t = self.loop(y)
            except _Falling as fall:
                t = self.tumble(fall.time, fall.q, fall.v)
            reason = "t_final"
        except _Stop as stop:
            reason, t = stop.kind, stop.time
        self.log.event(t, EventKind.END, EndDetails(reason))
        if self.progress is not None:
            self.progress(t, t_final)
        check = None if self.settings.max_wall_time is None else lambda: self.budget.check_wall_time(t)
        derive = None if self.fast is None else self.fast.derived_quantities
        return self.log.result(self.robot, self.settings.to_json(q0, v0), check=check, derive=derive)

    def loop(self, y: np.ndarray) -> float:
        """The event-driven loop from t = 0 (state y) to t_final; the time it ends at.

        A fall not stopped on leaves it by ``_Falling`` (the run goes on in :meth:`tumble`); ``samples``
        counts the samples taken so far.
        """
        t_final = self.settings.t_final
        t, n_samples, next_sample, next_progress = 0.0, 0, 0.0, 0.0
        h = min(1e-4, 1.0 / self.rate)
        self.samples, self.next_progress = 0, 0.0  # (read by tumble when a fall leaves this loop)
        fast = self.fast
        while True:
            kind = None if fast is None else fast.kind_of(self.phase)
            if kind is not None:  # the compiled loop, back at this loop's top (see fast_path.py)
                t_return = next_progress if self.progress is not None else math.inf
                status, t, y, h, n_samples = fast.run(kind, t, y, h, n_samples, t_return)
                self.samples = n_samples
                next_sample = n_samples / self.rate
                if status == CHECK:  # (the budget was checked: on in the compiled loop)
                    continue
                if status == STEP_ONSET:
                    t, y = self.event_in_step(*fast.onset_step(), located=fast.located())
                    continue
                if status == SAMPLE_ONSET:
                    q, v = self.phase.air_state(y)
                    y = self.after_command(t, y, q, v, fast.before_sample())
            if t >= next_sample:
                y = self.sample(t, y, n_samples)
                n_samples += 1
                self.samples = n_samples
                next_sample = n_samples / self.rate
                if self.progress is not None and t >= next_progress:
                    self.progress(t, t_final)
                    next_progress = t + 0.01 * t_final
                self.next_progress = next_progress
            if t >= t_final:
                break
            t, y, h = self.advance(t, y, h, min(next_sample, t_final))
        if not self.log.has_row(t, self.phase.phase):
            self.log_state(t, self.phase, y)
        self.next_progress = next_progress
        return t

    def tumble(self, t: float, q: np.ndarray, v: np.ndarray) -> float:
        """The rest of the run after a fall, by Moreau–Jean time steps (:mod:`.time_stepping`) to t_final.

        The controller is asked at its samples (a continuous one at every step) with the rows' phase (what
        the foot does), a row is logged at every sample (log time), its forces the last step's means; the
        events of new contacts are logged as they happen and end the run if it stops on them. Returns the
        time the run ends at.
        """
        settings, actuation, log = self.settings, self.actuation, self.log
        t_final, period = settings.t_final, 1.0 / self.rate
        floor = self.phases.floor
        tumble = Tumble(self.robot, settings.friction_coefficient, floor.stop_coordinates, q, v)
        self.tumbled = tumble
        n_samples = self.samples
        next_progress = self.next_progress
        tau = np.zeros(6)

        def command(t: float) -> None:
            actuation.update(t, tumble.phase(), q.copy(), v.copy())
            self.account_tumble_clips(t, tumble, q, v)

        def held() -> np.ndarray:
            tau[3:] = actuation.applied(v[3:].tolist()) if actuation.speed_dependent else actuation.tau
            return tau

        if not self.sampled:
            command(t)
        logged = len(log.events)
        while True:
            t_sample = n_samples * period
            if t >= t_sample * (1.0 - 1e-15) and n_samples * period <= t_final:
                if self.sampled and n_samples > 0:
                    command(t)
                log.row(t, tumble.phase(), q.copy(), v.copy(), tumble.forces())
                n_samples += 1
                if self.progress is not None and t >= next_progress:
                    self.progress(t, t_final)
                    next_progress = t + 0.01 * t_final
                continue
            if t >= t_final:
                break
            t_stop = min(t_sample, t_final)
            if self.sampled:
                t, q, v = tumble.advance(t, q, v, held(), t_stop, log)
            else:  # a continuous controller: asked at every step
                while t < t_stop:
                    command(t)
                    t, q, v = tumble.advance(t, q, v, held(), min(t + TIME_STEP, t_stop), log)
            if len(log.events) > logged:
                stop = next((e.kind for e in log.events[logged:] if e.kind in self.stop_on), None)
                logged = len(log.events)
                if stop is not None:
                    log.row(t, tumble.phase(), q.copy(), v.copy(), tumble.forces())
                    raise _Stop(stop, t)
            if tumble.steps % WALL_CHECK_EVERY < 2:
                self.budget.check_wall_time(t)
        if not log.has_row(t, tumble.phase()):
            log.row(t, tumble.phase(), q.copy(), v.copy(), tumble.forces())
        return t

    def account_tumble_clips(self, t: float, tumble, q: np.ndarray, v: np.ndarray) -> None:
        """"torque_limit" for each motor whose clipping starts (the time steps' form of account_clips)."""
        starts = self.actuation.count_clips()
        for details in starts:
            self.log.event(t, EventKind.TORQUE_LIMIT, details)
        if starts and EventKind.TORQUE_LIMIT in self.stop_on:
            self.log.row(t, tumble.phase(), q.copy(), v.copy(), tumble.forces())
            raise _Stop(EventKind.TORQUE_LIMIT, t)

    def sample(self, t: float, y: np.ndarray, n: int) -> np.ndarray:
        """A control sample (or log time): new held torque, a row, clip counts, torque-dependent guards."""
        phase = self.phase
        if not self.sampled:
            self.log_state(t, phase, y)
            return y
        q, v = phase.air_state(y)
        q.flags.writeable = False
        v.flags.writeable = False
        actuation = self.actuation
        before = actuation.snapshot()
        if n > 0:
            actuation.update(t, phase.phase, q, v)
        return self.after_command(t, y, q, v, before)

    def after_command(
        self, t: float, y: np.ndarray, q: np.ndarray, v: np.ndarray, before: tuple
    ) -> np.ndarray:
        """The rest of a sample once its command is held: torque-dependent guards, the row, clip counts.

        ``before``: the actuation's snapshot of the command held before this sample.
        """
        phase, actuation = self.phase, self.actuation
        self.k1 = None
        if phase.sample_checks:
            k1 = phase.stepper.rhs(t, y)
            onsets = phase.after_sample(y, k1)
            if onsets:  # the new torque switches the contacts: the row is the left limit (the old torque)
                after = actuation.snapshot()
                actuation.restore(before)
                self.log.row(t, phase.phase, q, v, phase.contact_forces(t, y))
                actuation.restore(after)
                self.account_clips(t, y)
                logged = len(self.log.events)
                y = self.fire(t, y, k1, onsets, at_sample=True)
                self.chatter.logged(t, self.log.events, logged, 0.0)
                return y
            self.k1 = k1
        self.log.row(t, phase.phase, q, v, phase.contact_forces(t, y, self.k1))
        self.account_clips(t, y)
        return y

    def advance(self, t: float, y: np.ndarray, h: float, t_stop: float) -> tuple[float, np.ndarray, float]:
        """One accepted step towards t_stop (≤ it), and the events in it: (t, y, next step size)."""
        stepper = self.phase.stepper
        if self.k1 is None:
            self.k1 = stepper.rhs(t, y)
        k1 = self.k1
        while True:
            if h >= (t_stop - t) * (1.0 - 1e-9):
                hs, t1 = t_stop - t, t_stop
            else:
                hs, t1 = h, t + h
            y1, err = stepper.step(t, y, hs, k1)
            if err <= 1.0:
                break
            if not math.isfinite(err):
                raise SimulationError("the state became non-finite (unbounded acceleration)", t)
            h = stepper.new_step_size(hs, err, after_reject=True)
            if h < H_MIN:
                raise SimulationError(f"step size fell below {H_MIN:g} s; the dynamics are too stiff", t)
        self.steps += 1
        if self.steps > self.checkpoint:
            self.checkpoint = self.budget.check(self.steps, t, hs)
        h_next = stepper.new_step_size(hs, err, after_reject=False)
        h = max(h, h_next) if t1 == t_stop else h_next
        k7 = stepper.k[6].copy()
        phase = self.phase
        if phase.projects:
            phase.project(y1)
        # guards that fire at the step end: unlatched values ≤ 0; latches of positive values renewed
        values = phase.guard_values(y1, k7)
        bad = values <= 0.0
        active = phase.active
        onsets = []
        if (bad != active).any():
            onsets = np.flatnonzero(bad & ~active).tolist()
            active &= bad
        for watch, offset in phase.watchers:
            watch(y1, values, bad, active, offset, onsets)
        if onsets:
            t, y = self.event_in_step(t, y, hs, k1, t1, y1, onsets)
        else:
            t, y = t1, y1
            self.k1 = k7
        if not self.sampled:
            self.account_clips(t, y)
        return t, y, h

    def event_in_step(self, t, y, hs, k1, t1, y1, onsets, located=None) -> tuple[float, np.ndarray]:
        """Locate the first of ``onsets`` in the step (t, y) → (t1, y1) of size hs, fire it: (t, y) after.

        ``located``: (t, y, guards) of the event found by the compiled core with the same rules, or None.
        """
        if located is None:
            t_event, y_event, first = self.locate_in_step(t, y, hs, k1, t1, y1, onsets)
        else:
            t_event, y_event, first = located
        if t_event - self.last_event_time <= SAME_TIME:
            self.same_time_events += 1
            if self.same_time_events > MAX_SAME_TIME_EVENTS:
                raise SimulationError(
                    f"{self.same_time_events} events in a row without time advancing "
                    "(the contact switches back and forth: "
                    f"{[str(e.kind) for e in self.log.events[-4:]]})",
                    t_event,
                )
        else:
            self.same_time_events, self.last_event_time = 0, t_event
        # the onsets that are not first stay unlatched: they are looked for again from t_event
        logged = len(self.log.events)
        y = self.fire(t_event, y_event, self.left_rate(t_event, y_event), first, at_sample=False)
        self.chatter.logged(t_event, self.log.events, logged, hs)
        return t_event, y

    def left_rate(self, t: float, y: np.ndarray) -> np.ndarray:
        """ẏ at the event (t, y) under the torque of the instant before: the left limit the row reports.

        A continuous controller may switch its law at t (the jump law at the end of its push-off): the event
        is located just right of the switch, where the guard fires, so the controller is asked at the float
        before t for the row before the switch (its forces then are the old law's); the switch asks it again
        at t. A sampled torque is held: ẏ at t.
        """
        stepper = self.phase.stepper
        if self.sampled:
            return stepper.rhs(t, y)
        return stepper.rhs(float(np.nextafter(t, -math.inf)), y)

    def locate_in_step(self, t, y, hs, k1, t1, y1, onsets) -> tuple[float, np.ndarray, list[int]]:
        """(t, y, guards) of the first of ``onsets`` in the step (location.py: locate, refine, earlier)."""
        theta, first = locate(self.phase, t, y, hs, onsets)
        if theta >= 1.0:
            return t1, y1, first
        if theta <= 0.0:
            return t, y, first
        theta = refine(self.phase, t, y, hs, k1, theta, first[0])
        earlier, theta = earlier_crossings(self.phase, t, y, hs, k1, theta)
        if earlier:
            first = earlier
        return t + theta * hs, self.phase.stepper.solution(t, y, theta * hs, k1), first

    # -- events -----------------------------------------------------------------------------------
    def fire(
        self, t: float, y: np.ndarray, dy: np.ndarray, onsets: list[int], *, at_sample: bool
    ) -> np.ndarray:
        """Log the events of guards ``onsets`` at (t, y) in guard order, then apply a reset map if one fired.

        Returns the state to continue from (of the new phase after a reset).
        """
        phase = self.phase
        active = phase.active
        stop = None
        reset: tuple[Guard, bool] | None = None
        logged_row = False
        for i in sorted(onsets):
            guard = phase.guards[i]
            if guard.reset is not None:
                if reset is None:
                    reset = (guard, bool(active[i]))
                continue
            active[i] = True
            family, j = phase.family_of(i)
            self.log.event(t, guard.kind, family.details(j, phase.phase, phase.air_q(y), y, dy, at_sample))
            if not logged_row and reset is None:
                self.log_state(t, phase, y)
                logged_row = True
            if stop is None and guard.kind in self.stop_on:
                stop = guard.kind
        if stop is None and self.tumbles and any(phase.guards[i].kind is EventKind.FALL for i in onsets):
            raise _Falling(t, *phase.air_state(y))  # (a reset that fired with it is the time steps' to make)
        if reset is not None:
            return self.switch(t, y, dy, *reset, stop=stop, at_sample=at_sample)
        if stop is not None:
            raise _Stop(stop, t)
        self.k1 = None
        return y

    def switch(self, t, y, dy, guard: Guard, latched: bool, *, stop, at_sample: bool) -> np.ndarray:
        """Apply ``guard``'s reset map at (t, y); stop there if asked, else begin the next phase."""
        final = stop is not None or guard.kind in self.stop_on
        logged = len(self.log.events)
        transition = guard.reset(t, y, dy, self.log, at_sample=at_sample, latched=latched, final=final)
        if stop is None:
            stop = next((e.kind for e in self.log.events[logged:] if e.kind in self.stop_on), None)
        target = transition.target if transition.target is not None else self.phases[transition.phase]
        if stop is not None:
            self.phase = target
            raise _Stop(stop, t)
        return self.enter(t, target, transition.y)

    def enter(self, t: float, phase: HybridPhase, y: np.ndarray) -> np.ndarray:
        """Begin ``phase`` at (t, y); fire what its families' entry rules say fires at once."""
        previous, self.phase = self.phase, phase
        k1 = phase.stepper.rhs(t, y)
        onsets = phase.begin(t, y, k1, previous, False, False)
        if onsets:
            return self.fire(t, y, k1, onsets, at_sample=False)
        self.k1 = k1
        return y

    def account_clips(self, t: float, y: np.ndarray) -> None:
        """Log "torque_limit" for each motor whose clipping starts with the command now held."""
        starts = self.actuation.count_clips()
        if not starts:
            return
        for details in starts:
            self.log.event(t, EventKind.TORQUE_LIMIT, details)
        if EventKind.TORQUE_LIMIT in self.stop_on:
            if not self.log.t or self.log.t[-1] != t:
                self.log_state(t, self.phase, y)
            raise _Stop(EventKind.TORQUE_LIMIT, t)

    def log_state(self, t: float, phase: HybridPhase, y: np.ndarray) -> None:
        """A row of the phase state y."""
        self.log.row(t, phase.phase, *phase.air_state(y), phase.contact_forces(t, y))


def simulate(
    robot: Jumpbot,
    controller: Controller,
    q0,
    v0,
    t_final: float,
    phase: str = "ground",
    *,
    control_rate: float | None = 1000.0,
    log_rate: float = 1000.0,
    friction_coefficient: float = 0.8,
    slip_min_load: float | None = None,
    stop_on: Iterable[str] = frozenset({"fall"}),
    rtol: float = 1e-9,
    atol: float = 1e-11,
    progress: Callable[[float, float], object] | None = None,
    max_wall_time: float | None = None,
    engine: str | None = None,
) -> SimulationResult:
    """Simulate the jumping robot through ground and air phases (paper, Section 3.1.2).

    Args:
        robot: the robot (:func:`jumpbot_pin.load`).
        controller: ``controller(t, phase, q, v) -> tau``: time (s), a :class:`~jumpbot_pin.dynamics.Phase`
            ("ground" or "air"), air coordinates q (6,) and rates v (6,) (on the ground q1, q2 = the pinned
            tip, v1 = v2 = 0; fresh copies, read-only when sampled) → motor torques (3,) N m (ankle, knee,
            hip), limited by ``robot.actuators`` (ideal: ± the effort limit; geared motors: their
            torque–speed envelope at the joint speeds of every evaluation). Its ``reset(0, phase, q0, v0)``
            is called first.
        q0: (6,) initial air coordinates (m, rad).
        v0: (6,) initial rates (m/s, rad/s).
        t_final: end time, s (> 0).
        phase: "ground" (then q2 = 0 and v1 = v2 = 0 are required) or "air".
        control_rate: controller sampling rate, Hz, zero-order hold; None evaluates the controller at every
            stage of the integrator (torque smooth in time, seen by the event search).
        log_rate: rows per second when ``control_rate`` is None, Hz (with a sampled controller the log has a
            row at every sample).
        friction_coefficient: μ ≥ 0 of the floor: Coulomb friction at the tip and the heel (a point sticks
            while |Fx| ≤ μ Fz, else slides with Fx = ∓μ Fz against its slip).
        slip_min_load: deprecated, no effect (the contacts obey Coulomb's law at every load); a value
            given warns.
        stop_on: event kinds that end the run once logged (default {"fall"}); others are only logged.
        rtol: relative error tolerance of the integrator.
        atol: absolute error tolerance of the integrator (on m, rad, m/s, rad/s).
        progress: optional ``progress(t, t_final)``, called about every 1 % of the run and at the end.
        max_wall_time: the longest the call may take, s of wall-clock time, or None (no limit); checked
            every few integration steps (a controller call that never returns is not interrupted).
        engine: "auto" (default, None: ``$JUMPBOT_ENGINE`` or "auto"), "compiled" or "python"
            (:mod:`jumpbot_pin.compiled`): with a sampled controller the air, tip-hinge and flat-foot phases
            run in the compiled loop (event location too), the rest (impacts, mode choice, other contact
            phases) in Python; a Python controller is called back at every sample.

    Returns:
        :class:`~jumpbot_pin.simulation.result.SimulationResult`; its ``settings`` are
        ``SimulationSettings.to_json(q0, v0)``.

    Raises:
        InvalidArgumentError: wrong shapes, non-finite numbers, t_final ≤ 0, unknown phase or event kind,
            bad rates, tolerances or friction coefficient; a rate above ``MAX_RATE`` (100 kHz) or more than
            ``MAX_LOG_ROWS`` (2e6) rows planned, t_final × rate (see :mod:`.settings`).
        SimulationError: an impossible start (foot tip or another point below the floor, a ground start
            off the floor or with a moving tip, joints outside their limits), a controller output that is
            not 3 finite numbers (with the time), an integration failure, or ``max_wall_time`` exceeded
            (with the simulated time reached).
        CompiledCoreUnavailableError: ``engine="compiled"`` without the compiled core.
    """
    if not isinstance(robot, Jumpbot):
        raise InvalidArgumentError("robot", "expected a Jumpbot (jumpbot_pin.load())", robot)
    if not callable(controller):
        raise InvalidArgumentError(
            "controller", "expected a callable controller(t, phase, q, v) -> tau", controller
        )
    q0 = as_vector(q0, 6, "q0").copy()
    v0 = as_vector(v0, 6, "v0").copy()
    if slip_min_load is not None:
        warnings.warn(
            "slip_min_load has no effect since 0.3: the contacts obey Coulomb's law at every load",
            DeprecationWarning,
            stacklevel=2,
        )
    options = (control_rate, log_rate, friction_coefficient, slip_min_load, stop_on, rtol, atol)
    settings = SimulationSettings(t_final, phase, *options, max_wall_time).for_robot(robot)  # (field order)
    if progress is not None and not callable(progress):
        raise InvalidArgumentError("progress", "expected a callable progress(t, t_final) or None", progress)
    check_start(robot, settings.phase, q0, v0)
    engine = resolve_engine(engine)
    return HybridSimulator(robot, controller, settings, progress, engine).run(q0, v0)
