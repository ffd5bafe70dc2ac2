"""The contact switch: the one reset map of every contact and stop event, and the phases it switches between.

At an event of a :class:`~.contact_phase.ContactGuards` guard at (t, y) the switch

1. logs the row just before the event (the left limit: the old phase, its forces and torque);
2. if a point on the floor or a joint at its stop is moving into it, applies the plastic impact of every
   point and stop on which the robot sits (Eq. 2 with their stacked rows, the impact's mode chosen by
   Signorini–Coulomb at the velocity level, :meth:`FloorContacts.impact`); the state's velocities jump;
3. chooses the contact mode at the acceleration level (:meth:`FloorContacts.select`; when a held contact's
   guard fired, ``release``, that mode is tried last) under the torque the plant applies; if the phase
   changes, the controller is asked again in the new phase (as firmware does on a contact switch) and the
   mode re-chosen under its torque, until the phase stays (at most :data:`MAX_CONTROLLER_CALLS` times).
   When no mode is consistent (Painlevé's paradox: a slipping point that would have to be pulled to slide
   and would sink if let go), the slip is stopped by an impulse (Génot and Brogliato's "impact without
   collision": the velocity-level problem with the point sticking), logged as "stick" with ``jam``,
   and the mode is chosen again;
4. logs what changed (lift-off, touchdown, heel strike, tip or heel lift, slip, stick, joint stop, stop
   release) and the row just after (the right limit), and enters the mode's phase with the state put on its
   constraints.

:class:`PhaseSet` holds the phases: the air phase (free flight), the ground phase (the tip hinge, the paper's
4-DOF model), the flat-foot phase (both points sticking on an upright foot: the 3-DOF model of the joints)
and, made when first needed, one :class:`~.contact_phase.ContactPhase` per other mode; every phase watches
its contact guards, the fall points and the limits of the coordinates without stops.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..dynamics.contact_mode import GUARD_OFFSET
from ..dynamics.foot_contact import (
    POINTS,
    VELOCITY_TOLERANCE,
    ContactMode,
    ContactSolution,
    FloorContacts,
    PointContact,
)
from ..dynamics.jumpbot import AIR_JOINTS, Jumpbot, Phase
from .actuation import Actuation
from .contact_phase import ContactGuards, ContactPhase, free_acceleration
from .events import (
    ContactDetails,
    EventKind,
    ImpactDetails,
    JointLimitDetails,
    LiftoffDetails,
    SlipDetails,
    StopDetails,
    TouchdownDetails,
)
from .guard_families import FALL_POINTS, JointLimits, PointHeights
from .guards import Transition
from .phases import AirPhase, FlatPhase, GroundPhase, HybridPhase
from .settings import SimulationSettings

__all__ = ["MAX_CONTROLLER_CALLS", "ContactSwitch", "PhaseSet"]


def _carries_gain(event) -> bool:
    """Whether the event's details have an ``energy_gain`` field (every contact event's do)."""
    return "energy_gain" in {f.name for f in dataclasses.fields(event.details)}

#: how often the controller is asked again at one contact switch before the mode is taken as it is
MAX_CONTROLLER_CALLS = 4

AIR_MODE = ContactMode()
TIP_HINGE = ContactMode(PointContact.STICK)
FLAT_FOOT = ContactMode(PointContact.STICK, PointContact.STICK)


class PhaseSet:
    """The phases of one run, by contact mode (see the module).

    Args:
        robot, actuation: the robot and the run's actuation.
        settings: the run's :class:`~.settings.SimulationSettings` (sampling, tolerances, μ of the floor).
    """

    def __init__(self, robot: Jumpbot, actuation: Actuation, settings: SimulationSettings) -> None:
        self.robot, self.actuation = robot, actuation
        sampled, rtol, atol = settings.sampled, settings.rtol, settings.atol
        self.options = (sampled, rtol, atol)
        self.floor = FloorContacts(robot.air.model, settings.friction_coefficient)
        self.switch = ContactSwitch(robot, actuation, self)
        self.falls = PointHeights(robot, [(name, EventKind.FALL) for name in FALL_POINTS])
        stopped = set(self.floor.stop_coordinates)
        self.limits = JointLimits(robot, [k for k in range(6) if k not in stopped])
        self.air = AirPhase(robot, actuation, sampled, rtol, atol)
        self.ground = GroundPhase(robot, actuation, sampled, rtol, atol)
        self.air.mode, self.ground.mode = AIR_MODE, TIP_HINGE
        self._phases: dict[ContactMode, HybridPhase] = {}
        for phase in (self.air, self.ground):
            self._add(phase)
        flat = self.floor.flat_angle
        #: the foot flat and sticking, upright: the exact 3-DOF model (None: the KKT contact phase instead)
        self.flat: FlatPhase | None = FlatPhase(
            robot, actuation, self.options, flat, float(self.floor.heel_offset(flat)[0])
        )
        self.flat.mode = FLAT_FOOT
        self.flat.watch((ContactGuards(self.flat, self.floor, self.switch), self.falls, self.limits))

    def _add(self, phase: HybridPhase) -> None:
        phase.watch((ContactGuards(phase, self.floor, self.switch), self.falls, self.limits))
        self._phases[phase.mode] = phase

    def __getitem__(self, phase: Phase) -> HybridPhase:
        """The air or the ground phase."""
        return {Phase.AIR: self.air, Phase.GROUND: self.ground}[Phase(phase)]

    def for_mode(self, mode: ContactMode, q: np.ndarray | None = None) -> HybridPhase:
        """The phase of ``mode`` at the configuration q (made on first use).

        The exact flat-foot phase when both points stick on an upright flat foot, else one contact phase
        per mode.
        """
        if mode == FLAT_FOOT and self.flat is not None and q is not None:
            if abs(q[2] - self.floor.flat_angle) < 1e-6:
                return self.flat
        phase = self._phases.get(mode)
        if phase is None:
            phase = ContactPhase(self.robot, self.actuation, *self.options, self.floor, mode)
            self._add(phase)
        return phase

    def all(self) -> list[HybridPhase]:
        """Every phase made so far."""
        return list(self._phases.values()) + ([self.flat] if self.flat is not None else [])


class ContactSwitch:
    """The reset map of the contact guards (see the module); ``phases`` gives the phase of each mode."""

    def __init__(self, robot: Jumpbot, actuation: Actuation, phases: PhaseSet) -> None:
        self.actuation = actuation
        self.phases = phases
        self.kinetic = robot.air.kinetic_energy
        self.energy = robot.air.energy
        #: J ≥ 0: energy that switches logging no event added and could not give back, not yet reported
        #: (carried to the next event a switch logs; see :meth:`settle`)
        self.unreported_gain = 0.0

    @property
    def floor(self) -> FloorContacts:
        """The floor's contacts of the phases."""
        return self.phases.floor

    def __call__(
        self, phase: HybridPhase, release, t, y, dy, log, *, at_sample: bool, latched: bool, final: bool
    ) -> Transition:
        """Switch at the event (t, y) of a guard of ``phase``.

        ``release``: False (a point or joint strikes), True (a held contact's condition fails) or the name
        of a point whose normal force has reached zero (the modes where it lifts are tried first).
        """
        q, v = phase.air_state(y)
        if not at_sample:  # (at a sample the simulator has logged it, with the torque held before)
            log.row(t, phase.phase, q.copy(), v.copy(), phase.contact_forces(t, y, dy))
        events = len(log.events)
        unreported = self.unreported_gain
        target, y_new = self.settle(
            t, phase.mode, q, v, log, release=release, final=final, at_sample=at_sample
        )
        impacted = len(log.events) > events
        if target is phase and not release and not final and not impacted:
            # a point (joint) that had just left sinks at once without speed: its release was at the
            # boundary of consistency; the mode it left is not kept (choose again without it)
            self.unreported_gain = unreported  # (the discarded switch's gain is not the run's)
            q, v = phase.air_state(y)
            target, y_new = self.settle(
                t, phase.mode, q, v, log, release=True, final=final, at_sample=at_sample
            )
        log.row(t, target.phase, *target.air_state(y_new), target.contact_forces(t, y_new))
        return Transition(target.phase, y_new, target=target)

    def start(
        self, t: float, phase: HybridPhase, q: np.ndarray, v: np.ndarray, log
    ) -> tuple[HybridPhase, np.ndarray]:
        """The phase and state a run starts in from (q, v) (``phase``: the one asked for)."""
        return self.settle(
            t, phase.mode, q.copy(), v.copy(), log, release=False, final=False, at_sample=False
        )

    # -- the steps of a switch ----------------------------------------------------------------------
    def settle(self, t, old: ContactMode, q, v, log, *, release: bool, final: bool, at_sample: bool):
        """Impact, mode choice (controller re-asked) and events from (q, v) in mode ``old``: (phase, y)."""
        floor = self.floor
        q_left, v_left = q.copy(), v.copy()
        events = len(log.events)
        self._put_on_floor(q, v)
        if not self.phases.options[0] and not final:  # a continuous controller: its torque at this instant
            self.actuation.update(t, old.phase, q.copy(), v.copy())
        arriving = self._arriving(q, v)
        impact = None
        asked = old.phase
        if arriving:
            impact = floor.impact(q, v)
            v_after = floor.persist(q, impact.result)  # the Zeno cut-off: slow separations persist
            self._log_impact(t, q, v, impact, v_after, arriving, log)
            v = v_after
            if not final and impact.mode.phase != asked:  # the controller learns of the new contact at once
                asked = impact.mode.phase
                self.actuation.update(t, asked, q.copy(), v.copy())
        else:
            v = floor.persist(q, v)
        solution = self._choose(t, old, q, v, asked, release=release, final=final)
        if not solution.consistent and not final:
            # No mode is consistent (Painlevé: a slipping point whose sliding force would pull, yet free it
            # would sink): the slip is stopped by an impulse (an impact without collision), then choose again.
            jam = floor.impact(q, v)
            if jam.consistent and not np.array_equal(jam.result, v):
                stuck = [name for name in POINTS if jam.mode.point(name) is PointContact.STICK] or ["tip"]
                x = float(floor.point_state(stuck[0], q, v)[0][0])
                v = floor.persist(q, jam.result)
                point = "foot" if len(stuck) == 2 else stuck[0]
                details = ContactDetails(point, x, jam.mode.phase, at_sample=at_sample, jam=True)
                log.event(t, EventKind.STICK, details)
                solution = self._choose(t, old, q, v, solution.mode.phase, release=release, final=final)
        target = self.phases.for_mode(solution.mode, q)
        y = target.state_of(q, v)
        loss = self._conserve(q_left, v_left, target, y)
        # A gain the velocity could not give back (loss < 0) is reported once, as ``energy_gain`` of the
        # switch's last event; the zero-impulse events' ``energy_loss`` is then 0, not the gain negated. A
        # switch that logs no event carries its gain to the next event a switch of the run logs (that
        # event's ``energy_gain`` is every gain since the last one reported; ``unreported_gain`` holds it
        # meanwhile, and what is left at the run's end).
        self._log_changes(t, old, solution, q, v, impact, arriving, log, at_sample, max(loss, 0.0))
        self.unreported_gain += max(-loss, 0.0)
        if self.unreported_gain > 0.0 and len(log.events) > events and _carries_gain(log.events[-1]):
            log.report_gain(self.unreported_gain)
            self.unreported_gain = 0.0
        return target, y

    def _conserve(self, q_left, v_left, target: HybridPhase, y: np.ndarray) -> float:
        """The energy the switch lost (J, < 0: gained), after giving back what the positions' snap added.

        The switch moves q by at most ``GAP_TOLERANCE`` (points put on the floor, joints on their stops, the
        flat foot at its angle); against gravity and the springs of the motors' torque that changes the
        potential energy by ~1e-9 J, more than round-off. Impulses and metric projections only ever remove
        kinetic energy. If the whole switch would still raise T + V by ΔE > 0, the velocity of the new state
        is scaled by sqrt(1 − ΔE/T) (every held velocity constraint is linear in q̇, so it still holds): the
        energy is then no higher than before the switch. When T < ΔE (a robot at rest) the gain is left
        and returned as a negative loss, which the caller reports as the ``energy_gain`` of the switch's
        last event (or, when the switch logs none, of the next event a switch logs).
        """
        before = self.energy(q_left, v_left)
        q, v = target.air_state(y)
        after = self.energy(q, v)
        gain = after - before
        if gain > 0.0:
            kinetic = self.kinetic(q, v)
            if kinetic > gain:
                half = len(y) // 2
                y[half:] *= np.sqrt(1.0 - gain / kinetic)
                q, v = target.air_state(y)
                after = self.energy(q, v)
                gain = after - before
                if gain > 0.0:  # round-off of the scaling itself: take a few ulps more
                    y[half:] *= 1.0 - 4.0 * np.finfo(float).eps
                    q, v = target.air_state(y)
                    gain = self.energy(q, v) - before
        return float(-gain)

    def _put_on_floor(self, q, v) -> None:
        """Put the points that touch exactly on the floor, and joints at a stop exactly on it (q in place)."""
        floor = self.floor
        tip = floor.touching("tip", q, v, impact=True)
        heel = floor.touching("heel", q, v, impact=True)
        if tip and heel:
            q[1], q[2] = 0.0, floor.flat_angle_near(q[2])
        elif tip:
            q[1] = 0.0
        elif heel:
            q[1] = -floor.heel_offset(q[2])[1]
        for k in floor.stop_coordinates:
            for bound in floor.stops_at(k, q, v, impact=True):
                q[k] = floor.upper[k] if bound > 0 else floor.lower[k]

    def _arriving(self, q, v) -> list:
        """Points on the floor moving into it, and joints at a stop moving out of range."""
        floor = self.floor
        out = []
        for name in POINTS:
            if (
                floor.touching(name, q, v, impact=True)
                and floor.point_state(name, q, v)[1][1] < -VELOCITY_TOLERANCE
            ):
                out.append(name)
        for k in floor.stop_coordinates:
            for bound in floor.stops_at(k, q, v, impact=True):
                if bound * v[k] > VELOCITY_TOLERANCE:
                    out.append((k, bound))
        return out

    def _choose(
        self, t, old: ContactMode, q, v, asked: Phase, *, release: bool, final: bool
    ) -> ContactSolution:
        """The consistent mode under the applied torque (the controller last asked in phase ``asked``).

        The controller is asked again while the phase changes. If its torque sends the robot back to a phase
        already tried (its law in one phase undoes the contact of the other), a sampled controller's last
        torque holds until its next sample and the mode is the one consistent under it; for a continuous
        controller (asked again at every instant) the phase whose own law's torque breaks its conditions
        least is taken, with that torque.
        """
        floor, actuation = self.floor, self.actuation
        exclude = old if release else None
        tried = {asked: actuation.snapshot()}
        solution = None
        for _ in range(MAX_CONTROLLER_CALLS):
            free = free_acceleration(self.phases.air, np.concatenate((q, v)))
            solution = floor.select(
                q, v, free, exclude=exclude, lift=release if isinstance(release, str) else None
            )
            if final or solution.mode.phase == asked:
                return solution
            if solution.mode.phase in tried:
                break
            asked = solution.mode.phase
            actuation.update(t, asked, q.copy(), v.copy())
            tried[asked] = actuation.snapshot()
        if self.phases.options[0]:  # sampled: the torque of the last call holds to the next sample
            free = free_acceleration(self.phases.air, np.concatenate((q, v)))
            return floor.select(q, v, free)
        best = None
        for phase, snapshot in tried.items():
            actuation.restore(snapshot)
            free = free_acceleration(self.phases.air, np.concatenate((q, v)))
            own = floor.select(q, v, free, phase=phase)
            if own.mode.phase == phase and (best is None or own.violation < best[0].violation):
                best = (own, snapshot)
        if best is None:
            return solution
        actuation.restore(best[1])
        return best[0]

    # -- events -------------------------------------------------------------------------------------
    def _log_impact(self, t, q, v_before, impact: ContactSolution, v_after, arriving, log) -> None:
        """The impact's events: impulses of its LCP; energy lost through it and the Zeno cut-off (v_after)."""
        floor = self.floor
        loss = max(0.0, float(self.kinetic(q, v_before) - self.kinetic(q, v_after)))  # (≥ 0 but round-off)
        for item in arriving:
            if item == "tip":
                log.event(
                    t,
                    EventKind.TOUCHDOWN,
                    TouchdownDetails(
                        x=float(q[0]),
                        tip_velocity=(float(v_before[0]), float(v_before[1])),
                        impulse=tuple(float(f) for f in impact.tip_force),
                        energy_loss=loss,
                    ),
                )
            elif item == "heel":
                position, velocity = floor.point_state("heel", q, v_before)
                log.event(
                    t,
                    EventKind.HEEL_STRIKE,
                    ImpactDetails(
                        "heel",
                        float(position[0]),
                        (float(velocity[0]), float(velocity[1])),
                        tuple(float(f) for f in impact.heel_force),
                        loss,
                    ),
                )
            else:
                k, bound = item
                impulses = dict(zip(impact.mode.stops, impact.stop_forces.tolist(), strict=True))
                impulse = next((f for s, f in impulses.items() if s.coordinate == k), 0.0)
                limit = floor.upper[k] if bound > 0 else floor.lower[k]
                side = "upper" if bound > 0 else "lower"
                log.event(
                    t,
                    EventKind.JOINT_STOP,
                    StopDetails(AIR_JOINTS[k], side, float(limit), float(v_before[k]), float(impulse), loss),
                )

    def _log_changes(
        self, t, old: ContactMode, new: ContactSolution, q, v, impact, arriving, log, at_sample, loss: float
    ):
        """The events of the switch; ``loss``: the energy the whole switch lost (J, ≥ 0), zero-impulse ones.

        (A gain is not a negative loss here: the caller reports it once, as ``energy_gain``.)
        """
        floor, mode = self.floor, new.mode
        phase = mode.phase
        lifted = [name for name in POINTS if old.point(name).down and not mode.point(name).down]
        if lifted and phase is Phase.AIR:
            left = log.last_contact()  # the row just before the switch
            force = left[:2] + left[2:]  # the whole foot's (tip and heel)
            loaded = not arriving and not at_sample and force[1] > GUARD_OFFSET
            painleve = loaded and floor.slide_is_painleve(old, q, v, float(force[0]))
            log.event(
                t,
                EventKind.LIFTOFF,
                LiftoffDetails(
                    float(force[0]),
                    float(force[1]),
                    float(q[0]),
                    at_sample=at_sample,
                    impact=bool(arriving),
                    painleve=painleve,
                ),
            )
        flat_foot = old.tip.down and old.heel.down and mode.tip.down and mode.heel.down
        for name in POINTS:
            before, after = old.point(name), mode.point(name)
            x = float(floor.point_state(name, q, v)[0][0])
            if flat_foot and name == "heel":
                continue  # the flat foot slides or sticks as one body: logged once, as the foot's
            if before.down and not after.down and phase is not Phase.AIR:
                kind = EventKind.TIP_LIFT if name == "tip" else EventKind.HEEL_LIFT
                log.event(t, kind, ContactDetails(name, x, phase, at_sample=at_sample))
            elif not before.down and after.down and name not in arriving:
                self._log_resting_strike(t, name, q, v, log, loss)
            elif before.down and after.down and before is not after:
                who = "foot" if flat_foot else name
                if after is PointContact.STICK:
                    log.event(t, EventKind.STICK, ContactDetails(who, x, phase, at_sample=at_sample))
                else:
                    force = new.tip_force if name == "tip" else new.heel_force
                    if flat_foot:
                        force = new.tip_force + new.heel_force
                    fz = float(force[1])
                    ratio = abs(float(force[0])) / fz if fz > 0.0 else float("inf")
                    log.event(
                        t,
                        EventKind.SLIP,
                        SlipDetails(float(force[0]), fz, ratio, floor.mu, who, at_sample=at_sample),
                    )
        engaged_before = set(old.stops)
        engaged_after = set(mode.stops)
        for stop in sorted(engaged_before - engaged_after):
            k = stop.coordinate
            limit = floor.upper[k] if stop.bound > 0 else floor.lower[k]
            side = "upper" if stop.bound > 0 else "lower"
            log.event(
                t,
                EventKind.STOP_RELEASE,
                JointLimitDetails(AIR_JOINTS[k], side, float(limit), float(q[k]), at_sample=at_sample),
            )
        for stop in sorted(engaged_after - engaged_before):
            if (stop.coordinate, stop.bound) in arriving:
                continue
            k = stop.coordinate
            limit = floor.upper[k] if stop.bound > 0 else floor.lower[k]
            side = "upper" if stop.bound > 0 else "lower"
            details = StopDetails(AIR_JOINTS[k], side, float(limit), float(v[k]), 0.0, loss)
            log.event(t, EventKind.JOINT_STOP, details)

    def _log_resting_strike(self, t, name, q, v, log, loss: float) -> None:
        """A point that reaches the floor with no speed into it (no impulse; ``loss``: the switch's, J)."""
        position, velocity = self.floor.point_state(name, q, v)
        if name == "tip":
            details = TouchdownDetails(float(q[0]), (float(v[0]), float(v[1])), (0.0, 0.0), loss)
            log.event(t, EventKind.TOUCHDOWN, details)
        else:
            details = ImpactDetails(
                name, float(position[0]), (float(velocity[0]), float(velocity[1])), (0.0, 0.0), loss
            )
            log.event(t, EventKind.HEEL_STRIKE, details)
