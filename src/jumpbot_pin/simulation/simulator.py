"""The hybrid ground/air simulator: the paper's direct-dynamics block (Section 3.1.2).

Two phases, two models (Tab. 2):

    ground  q = (q3 … q6), the foot tip pinned at (q1, q2) on the floor z = 0; q̈ by ABA on the 4-DOF model;
            ground reaction F = (H q̈ + C + g)[0:2] of the air model at (q, q̇, q̈) with the tip at rest (RNEA),
            equal to the rigid-contact multiplier.
    air     q = (q1 … q6), the 6-DOF model; q̈ by ABA.

Switches (states continuous unless stated):

    ground → air   when Fz stops being positive (located as the root of Fz(t)); v1 = v2 = 0 at the switch.
    air → ground   when the foot tip reaches z = 0 moving down: the velocities jump through the plastic
                   impact of Eq. (2), Δq̇ = H⁻¹Sᵀ(SH⁻¹Sᵀ)⁻¹Δv; the tip is then at rest. If Fz right after the
                   impact is not positive the robot leaves again at once (a "touchdown" and an immediate
                   "liftoff" at the same time); the next touchdown is only looked for once the tip has been
                   above the floor again, so the same contact is never detected twice.

Between events the equations of motion (Eq. 1) are integrated by Dormand–Prince 5(4) with error control
(rtol, atol on every state entry); steps never cross a control sample, a log time or t_final. Events are
crossings of scalar functions of the state ("guards"), checked at every step end and located by Brent's
method on the step's dense output, after which the state at the event is recomputed by one Runge–Kutta step
from the step's start (5th-order accurate, time to ~1e-13 s). Each guard fires once when it becomes ≤ 0 and
re-arms when it is positive again:

    heel_contact  z of the heel                          fall        z of ankle, knee, hip points, trunk top
    joint_limit   q − lower, upper − q (URDF limits)     liftoff     Fz (ground)
    slip          μ Fz − |Fx| while Fz ≥ F_min (ground)  touchdown   z of the foot tip (air)

"torque_limit" is logged when a motor's command starts being clipped to ± ``robot.torque_limit``; every
clip is counted. With a sampled controller the torque changes at the samples, so Fz and the friction margin
may jump there: they are checked again right after each sample (such an event has ``"at_sample": True``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np
import pinocchio as pin
from scipy.optimize import brentq

from ..checks import as_positive, as_real_array, as_vector
from ..control.protocol import Controller, reset_controller
from ..dynamics.jumpbot import AIR_JOINTS, Jumpbot, Phase
from ..errors import InvalidArgumentError, SimulationError
from ..numerics import DormandPrince
from .result import EVENT_KINDS, Event, SimulationResult

__all__ = ["simulate", "Controller"]

_HEEL = "heel"
_FALL_POINTS = ("ankle_point", "knee_point", "hip_point", "trunk_top")
_POINTS = (_HEEL,) + _FALL_POINTS
_N_POINTS = len(_POINTS)
_N_COMMON = _N_POINTS + 2 * 6  # point heights, q − lower, upper − q
_LIFTOFF = _N_COMMON  # ground guard index of Fz
_SLIP = _N_COMMON + 1  # ground guard index of μ Fz − |Fx|
_H_MIN = 1e-13  # s; a smaller step means the integration has failed
_SAME_TIME = 1e-12  # s; events this close are handled together
_STOPPABLE = EVENT_KINDS - {"end"}
_MAX_SAME_TIME_EVENTS = 50  # events in a row without time advancing: the contact model chatters
_MAX_STEPS_PER_SAMPLE = (
    100  # accepted steps per control (or log) period, on average, before the run is given up
)


class _Stop(Exception):
    """Raised inside the loop when an event the caller chose to stop on has been logged."""

    def __init__(self, kind: str, time: float) -> None:
        super().__init__(kind)
        self.kind = kind
        self.time = time


class _Hybrid:
    """One run: owns its own Pinocchio datas, buffers, integrators and the growing log."""

    def __init__(
        self,
        robot: Jumpbot,
        controller: Controller,
        control_rate: float | None,
        log_rate: float,
        mu: float,
        slip_min_load: float,
        stop_on: frozenset[str],
        rtol: float,
        atol: float,
        progress: Callable[[float, float], object] | None,
    ) -> None:
        self.robot = robot
        self.controller = controller
        self.zoh = control_rate is not None
        self.rate = control_rate if control_rate is not None else log_rate
        self.mu = mu
        self.slip_min_load = slip_min_load
        self.stop_on = stop_on
        self.progress = progress
        self.ma = robot.air.model
        self.da = self.ma.createData()
        self.mg = robot.ground.model
        self.dg = self.mg.createData()
        self.point_ids = [self.ma.getFrameId(name) for name in _POINTS]
        self.tip_id = self.ma.getFrameId("foot_tip")
        self.lower = np.array(robot.air.limits.lower)
        self.upper = np.array(robot.air.limits.upper)
        self.limit = np.array(robot.torque_limit)
        self.limit_list = self.limit.tolist()
        self.mass = robot.air.total_mass
        self.g0 = float(-self.ma.gravity.linear[2])
        self.joint_ids = [self.ma.getJointId(name) for name in AIR_JOINTS]
        # torque, as generalized forces of each model (ZOH: the held command)
        self.tau = np.zeros(3)
        self.tau_ground = np.zeros(4)
        self.tau_air = np.zeros(6)
        self.raw_tau = np.zeros(3)
        self.within_limits = True
        self.clipping = np.zeros(3, dtype=bool)
        self.clipping_any = False
        self.clips = np.zeros(3, dtype=np.int64)
        # air-coordinate buffers for the ground guard (pivot in q[0:2], v = a = 0 there)
        self.q6 = np.zeros(6)
        self.v6 = np.zeros(6)
        self.a6 = np.zeros(6)
        self.pivot = np.zeros(2)
        if self.zoh:
            rhs_ground, rhs_air = self._rhs_ground_held, self._rhs_air_held
        else:
            rhs_ground, rhs_air = self._rhs_ground_live, self._rhs_air_live
        self.steppers = {
            "ground": DormandPrince(rhs_ground, 8, rtol, atol),
            "air": DormandPrince(rhs_air, 12, rtol, atol),
        }
        self.events: list[Event] = []
        self.rows_t: list[float] = []
        self.rows_phase: list[str] = []
        self.rows_q: list[np.ndarray] = []
        self.rows_v: list[np.ndarray] = []
        self.rows_tau: list[np.ndarray] = []
        self.phase = "ground"
        self.armed = True
        self.hold_ground = False
        self.slip_latched = False
        self.active = np.zeros(_N_COMMON + 2, dtype=bool)

    # -- equations of motion (Eq. 1) --------------------------------------------------------------
    def _rhs_ground_held(self, t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate((y[4:], pin.aba(self.mg, self.dg, y[:4], y[4:], self.tau_ground)))

    def _rhs_air_held(self, t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate((y[6:], pin.aba(self.ma, self.da, y[:6], y[6:], self.tau_air)))

    def _rhs_ground_live(self, t: float, y: np.ndarray) -> np.ndarray:
        q6, v6 = self._air_state("ground", y)
        self._apply(self._command(t, "ground", q6, v6))
        return self._rhs_ground_held(t, y)

    def _rhs_air_live(self, t: float, y: np.ndarray) -> np.ndarray:
        self._apply(self._command(t, "air", y[:6].copy(), y[6:].copy()))
        return self._rhs_air_held(t, y)

    # -- controller -------------------------------------------------------------------------------
    def _air_state(self, phase: str, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fresh air-coordinate (q (6,), v (6,)) of a phase state."""
        if phase == "ground":
            return np.concatenate((self.pivot, y[:4])), np.concatenate((np.zeros(2), y[4:]))
        return y[:6].copy(), y[6:].copy()

    def _command(self, t: float, phase: str, q6: np.ndarray, v6: np.ndarray) -> np.ndarray:
        """The controller's torque, checked (shape (3,), finite) and kept in ``raw_tau``; clipped copy."""
        out = self.controller(t, phase, q6, v6)
        if type(out) is np.ndarray and out.dtype == np.float64:
            raw = out.copy()
        else:
            try:
                raw = np.array(as_real_array(out, "tau", "3 real numbers"))
            except InvalidArgumentError as exc:
                raise SimulationError(
                    f"the controller's output is not 3 real numbers ({exc.problem})", t
                ) from None
        if raw.shape != (3,):
            raise SimulationError(f"the controller returned an array of shape {raw.shape}, expected (3,)", t)
        a, b, c = raw.tolist()
        if not math.isfinite(a + b + c):
            raise SimulationError(f"the controller returned non-finite torques {raw.tolist()}", t)
        self.raw_tau = raw
        la, lb, lc = self.limit_list
        self.within_limits = -la <= a <= la and -lb <= b <= lb and -lc <= c <= lc
        if self.within_limits:
            return raw
        return np.clip(raw, -self.limit, self.limit)

    def _apply(self, tau: np.ndarray) -> None:
        self.tau = tau
        self.tau_ground[1:] = tau
        self.tau_air[3:] = tau

    def _account_clips(self, t: float, y: np.ndarray) -> None:
        """Count clipped commands per motor; log "torque_limit" when a motor starts being clipped."""
        if self.within_limits:  # set by _command for the command now held
            if self.clipping_any:
                self.clipping = np.zeros(3, dtype=bool)
                self.clipping_any = False
            return
        over = np.abs(self.raw_tau) > self.limit
        self.clipping_any = True
        if over.any():
            self.clips += over
            starts = over & ~self.clipping
            if starts.any():
                for j in np.flatnonzero(starts):
                    self._log_event(
                        t,
                        "torque_limit",
                        {
                            "joint": AIR_JOINTS[3 + j],
                            "requested": float(self.raw_tau[j]),
                            "limit": float(self.limit[j]),
                        },
                    )
                self.clipping = over
                if "torque_limit" in self.stop_on:
                    if not self.rows_t or self.rows_t[-1] != t:
                        self._log_row(t, self.phase, y)
                    raise _Stop("torque_limit", t)
                return
        self.clipping = over

    def _slip_margin(self, fx: float, fz: float) -> float:
        """max(μ Fz − |Fx|, F_min − Fz): negative only when the foot slips while carrying at least F_min.

        Near lift-off Fz falls to zero and any tangential force makes |Fx| > μ Fz for an instant that carries
        no load; slip is therefore reported only while Fz ≥ F_min (``slip_min_load``, N).
        """
        return max(self.mu * fz - abs(fx), self.slip_min_load - fz)

    # -- guards -----------------------------------------------------------------------------------
    def _reaction(self, y: np.ndarray, dy: np.ndarray) -> tuple[float, float]:
        """(Fx, Fz) of a ground state y (8,) with ẏ = dy: first rows of RNEA on the air model, N."""
        q6, v6, a6 = self.q6, self.v6, self.a6
        q6[2:] = y[:4]
        v6[2:] = y[4:]
        a6[2:] = dy[4:]
        force = pin.rnea(self.ma, self.da, q6, v6, a6)
        return float(force[0]), float(force[1])

    def _guard(self, phase: str, y: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """Guard values (all > 0: nothing happening): heights, limit margins, (ground) Fz and slip margin."""
        if phase == "ground":
            q6 = self.q6
            q6[2:] = y[:4]
            out = np.empty(_N_COMMON + 2)
        else:
            q6 = y[:6]
            out = np.empty(_N_COMMON)
        pin.framesForwardKinematics(self.ma, self.da, q6)
        oMf = self.da.oMf
        for i, fid in enumerate(self.point_ids):
            out[i] = oMf[fid].translation[2]
        out[_N_POINTS : _N_POINTS + 6] = q6 - self.lower
        out[_N_POINTS + 6 : _N_COMMON] = self.upper - q6
        if phase == "ground":
            fx, fz = self._reaction(y, dy)
            out[_LIFTOFF] = fz
            out[_SLIP] = self._slip_margin(fx, fz)
        return out

    # -- log --------------------------------------------------------------------------------------
    def _log_row(self, t: float, phase: str, y: np.ndarray) -> None:
        q6, v6 = self._air_state(phase, y)
        self.rows_t.append(t)
        self.rows_phase.append(phase)
        self.rows_q.append(q6)
        self.rows_v.append(v6)
        self.rows_tau.append(self.tau)

    def _log_event(self, t: float, kind: str, details: dict) -> None:
        self.events.append(Event(float(t), kind, details))

    # -- phases -----------------------------------------------------------------------------------
    def _free_tip_lift(self, y: np.ndarray) -> float:
        """Vertical acceleration of the foot tip of a ground state y (8,) if released (air ABA), m/s²."""
        q6 = np.concatenate((self.pivot, y[:4]))
        v6 = np.concatenate((np.zeros(2), y[4:]))
        return float(pin.aba(self.ma, self.da, q6, v6, self.tau_air)[1])

    def _enter(self, t: float, phase: str, y: np.ndarray, *, forced: bool = False) -> np.ndarray:
        """Switch to ``phase`` at state y; fire what already holds there (immediate lift-off, slip).

        ``forced``: the ground phase is entered because the tip, just released, went into the floor; the
        foot is then held on the floor (even with Fz ≤ 0) until Fz > 0 again or the released tip would
        move up, which keeps the tip-only contact model from chattering where it has no consistent solution.

        Returns the state to continue from (possibly of the other phase after an immediate lift-off).
        """
        self.phase = phase
        self.stepper = self.steppers[phase]
        if phase == "ground":
            self.q6[:2] = self.pivot
        k1 = self.stepper.rhs(t, y)
        guard = self._guard(phase, y, k1)
        bad = guard <= 0.0
        carried = self.active[:_N_COMMON].copy()
        self.active = np.zeros(guard.shape, dtype=bool)
        self.active[:_N_COMMON] = carried | bad[:_N_COMMON]
        self.hold_ground = False
        if phase == "ground":
            if bad[_LIFTOFF] and not forced and self._free_tip_lift(y) <= 0.0:
                forced = True
            if forced:
                self.hold_ground = True
                self.active[_LIFTOFF] = True
                bad[_LIFTOFF] = False
                if self.slip_latched:
                    self.active[_SLIP] = True
                    bad[_SLIP] = False
            onsets = [i for i in (_LIFTOFF, _SLIP) if bad[i]]
            if onsets:
                return self._fire(t, y, k1, onsets, at_sample=False)
        self.k1 = k1
        return y

    # -- events -----------------------------------------------------------------------------------
    def _fire(
        self, t: float, y: np.ndarray, dy: np.ndarray, onsets: list[int], *, at_sample: bool
    ) -> np.ndarray:
        """Log the events of guards ``onsets`` (and "touchdown" as index −1) at (t, y); apply transitions."""
        phase = self.phase
        stop = None
        transition = None
        logged_row = False
        for i in sorted(onsets):
            if i == -1:
                transition = "touchdown"
                continue
            self.active[i] = True
            if i < _N_POINTS:
                name = _POINTS[i]
                pin.framesForwardKinematics(self.ma, self.da, self._air_state(phase, y)[0])
                x = float(self.da.oMf[self.point_ids[i]].translation[0])
                kind = "heel_contact" if name == _HEEL else "fall"
                details = {"point": name, "x": x, "phase": phase}
            elif i < _N_COMMON:
                j = (i - _N_POINTS) % 6
                bound = "lower" if i < _N_POINTS + 6 else "upper"
                q6 = self._air_state(phase, y)[0]
                limit = self.lower[j] if bound == "lower" else self.upper[j]
                kind = "joint_limit"
                details = {
                    "joint": AIR_JOINTS[j],
                    "bound": bound,
                    "limit": float(limit),
                    "value": float(q6[j]),
                }
            elif i == _LIFTOFF:
                transition = "liftoff"
                continue
            else:
                fx, fz = self._reaction(y, dy)
                kind = "slip"
                ratio = abs(fx) / fz if fz > 0.0 else math.inf
                details = {"Fx": fx, "Fz": fz, "ratio": ratio, "mu": self.mu}
            if at_sample:
                details["at_sample"] = True
            self._log_event(t, kind, details)
            if not logged_row and transition is None:
                self._log_row(t, phase, y)
                logged_row = True
            if kind in self.stop_on and stop is None:
                stop = kind
        if transition == "liftoff":
            fx, fz = self._reaction(y, dy)
            details = {"Fx": fx, "Fz": fz, "x": float(self.pivot[0])}
            if at_sample:
                details["at_sample"] = True
            self._log_event(t, "liftoff", details)
            self._log_row(t, "ground", y)
            self.slip_latched = bool(self.active[_SLIP])
            y = np.concatenate((self.pivot, y[:4], np.zeros(2), y[4:]))
            self._log_row(t, "air", y)
            self.armed = False
            if "liftoff" in self.stop_on and stop is None:
                stop = "liftoff"
            if stop is not None:
                self.phase = "air"
                raise _Stop(stop, t)
            return self._enter(t, "air", y)
        if transition == "touchdown":
            return self._touchdown(t, y, stop)
        if stop is not None:
            raise _Stop(stop, t)
        self.k1 = None
        return y

    def _touchdown(self, t: float, y: np.ndarray, stop: str | None) -> np.ndarray:
        """Plastic impact of Eq. (2) at the foot tip; then the ground phase, or the air at once if Fz ≤ 0."""
        q = y[:6].copy()
        q[1] = 0.0  # the root is within round-off of the floor; put the tip on it
        v_before = y[6:].copy()
        forced = not self.armed
        self._log_row(t, "air", np.concatenate((q, v_before)))
        v_after = self.robot.impact(q, v_before)
        v_after[:2] = 0.0  # S q̇⁺ = 0 up to round-off
        impulse = self.robot.impact_impulse(q, v_before)
        energy_loss = self.robot.air.kinetic_energy(q, v_before) - self.robot.air.kinetic_energy(q, v_after)
        details = {
            "x": float(q[0]),
            "tip_velocity": [float(v_before[0]), float(v_before[1])],
            "impulse": [float(impulse[0]), float(impulse[1])],
            "energy_loss": float(energy_loss),
        }
        if forced:
            details["forced"] = True
        self._log_event(t, "touchdown", details)
        if "touchdown" in self.stop_on and stop is None:
            stop = "touchdown"
        self.pivot = q[:2].copy()
        y_ground = np.concatenate((q[2:], v_after[2:]))
        if stop is not None:
            self.phase = "ground"
            self._log_row(t, "ground", y_ground)
            raise _Stop(stop, t)
        if not forced:
            self.q6[:2] = self.pivot
            fx, fz = self._reaction(y_ground, self.steppers["ground"].rhs(t, y_ground))
            if fz <= 0.0 and self._free_tip_lift(y_ground) > 0.0:
                self._log_event(t, "liftoff", {"Fx": fx, "Fz": fz, "x": float(q[0]), "immediate": True})
                y_air = np.concatenate((q, v_after))
                self._log_row(t, "air", y_air)
                self.armed = False
                if "liftoff" in self.stop_on:
                    raise _Stop("liftoff", t)
                return self._enter(t, "air", y_air)
        self._log_row(t, "ground", y_ground)
        return self._enter(t, "ground", y_ground, forced=forced)

    def _locate(
        self, t0: float, y0: np.ndarray, h: float, onsets: list[int], hold: bool
    ) -> tuple[float, list[int]]:
        """Earliest θ in [0, 1] (time t0 + θh) at which one of the ``onsets`` guards reaches 0, and which."""
        stepper = self.stepper
        phase = self.phase
        rhs = stepper.rhs

        def value(theta: float, i: int) -> float:
            y = stepper.dense(y0, h, theta)
            if i == -1:
                return float(y[1])
            return float(self._guard(phase, y, rhs(t0 + theta * h, y))[i])

        roots = []
        for i in onsets:
            if i == _LIFTOFF and hold:
                # a held ground phase ends at a step end, so that no zero-length phases can repeat
                roots.append((1.0, i))
                continue
            g0 = value(0.0, i)
            if g0 <= 0.0:
                theta = 0.0
            else:
                g1 = value(1.0, i)
                if g1 > 0.0:  # the dense output stays above: take the step end, where the guard is ≤ 0
                    theta = 1.0
                else:
                    theta = brentq(value, 0.0, 1.0, args=(i,), xtol=1e-15, rtol=1e-15, maxiter=200)
            roots.append((theta, i))
        first = min(theta for theta, _ in roots)
        return first, [i for theta, i in roots if (theta - first) * h <= _SAME_TIME]

    # -- main loop --------------------------------------------------------------------------------
    def run(
        self, phase: str, q0: np.ndarray, v0: np.ndarray, t_final: float, settings: dict
    ) -> SimulationResult:
        t = 0.0
        n_samples = 0
        next_sample = 0.0
        next_progress = 0.0
        h = min(1e-4, 1.0 / self.rate)
        self.pivot = q0[:2].copy()
        reset_controller(self.controller, 0.0, Phase(phase), q0.copy(), v0.copy())
        if phase == "ground":
            y = np.concatenate((q0[2:], v0[2:]))
        else:
            y = np.concatenate((q0, v0))
        if self.zoh:
            self._apply(self._command(0.0, phase, *self._air_state(phase, y)))
        else:
            self.stepper = self.steppers[phase]
            self.phase = phase
            self.stepper.rhs(0.0, y)
        steps, max_steps = 0, int(_MAX_STEPS_PER_SAMPLE * (t_final * self.rate + 10))
        same_time_events, last_event_time = 0, -1.0
        try:
            if not self.zoh:
                self._account_clips(0.0, y)
            self.armed = True
            y = self._enter(0.0, phase, y)
            while True:
                if t >= next_sample:
                    if self.zoh:
                        q6, v6 = self._air_state(self.phase, y)
                        q6.flags.writeable = False
                        v6.flags.writeable = False
                        if n_samples > 0:
                            self._apply(self._command(t, self.phase, q6, v6))
                        self.rows_t.append(t)
                        self.rows_phase.append(self.phase)
                        self.rows_q.append(q6)
                        self.rows_v.append(v6)
                        self.rows_tau.append(self.tau)
                        self._account_clips(t, y)
                        self.k1 = None
                        if self.phase == "ground" and not self.hold_ground:
                            k1 = self.stepper.rhs(t, y)
                            fx, fz = self._reaction(y, k1)
                            onsets = []
                            if fz <= 0.0 and not self.active[_LIFTOFF]:
                                if self._free_tip_lift(y) > 0.0:
                                    onsets.append(_LIFTOFF)
                                else:  # released, the tip would go into the floor: hold it there
                                    self.hold_ground = True
                                    self.active[_LIFTOFF] = True
                            if self._slip_margin(fx, fz) <= 0.0 and not self.active[_SLIP]:
                                onsets.append(_SLIP)
                            if onsets:
                                y = self._fire(t, y, k1, onsets, at_sample=True)
                            else:
                                self.k1 = k1
                    else:
                        self._log_row(t, self.phase, y)
                    n_samples += 1
                    next_sample = n_samples / self.rate
                    if self.progress is not None and t >= next_progress:
                        self.progress(t, t_final)
                        next_progress = t + 0.01 * t_final
                if t >= t_final:
                    break
                t_stop = min(next_sample, t_final)
                stepper = self.stepper
                if self.k1 is None:
                    self.k1 = stepper.rhs(t, y)
                k1 = self.k1
                # one accepted step, t → t1 ≤ t_stop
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
                    if h < _H_MIN:
                        raise SimulationError(
                            f"step size fell below {_H_MIN:g} s; the dynamics are too stiff", t
                        )
                steps += 1
                if steps > max_steps:
                    raise SimulationError(
                        f"more than {max_steps} integration steps; the run makes no progress "
                        f"(step {hs:.2e} s)",
                        t,
                    )
                h_next = stepper.new_step_size(hs, err, after_reject=False)
                h = max(h, h_next) if t1 == t_stop else h_next
                k7 = stepper.k[6].copy()
                guard = self._guard(self.phase, y1, k7)
                bad = guard <= 0.0
                onsets = []
                if (bad != self.active).any():
                    onsets = np.flatnonzero(bad & ~self.active).tolist()
                    self.active &= bad
                if self.phase == "air":
                    if self.armed:
                        if y1[1] <= 0.0:
                            onsets.append(-1)
                    elif y1[1] > 0.0:
                        self.armed = True
                    elif y1[1] < 0.0:
                        onsets.append(-1)  # pushed into the floor right after leaving it
                hold = False
                if self.hold_ground:
                    if not bad[_LIFTOFF]:  # Fz > 0 again: an ordinary ground phase
                        self.hold_ground = False
                        self.active[_LIFTOFF] = False
                    elif self._free_tip_lift(y1) > 0.0:  # released now, the tip would leave the floor
                        hold = True
                        self.active[_LIFTOFF] = False
                        onsets.append(_LIFTOFF)
                if onsets:
                    theta, first = self._locate(t, y, hs, onsets, hold)
                    if theta >= 1.0:
                        t_event, y_event = t1, y1
                    elif theta <= 0.0:
                        t_event, y_event = t, y
                    else:
                        t_event = t + theta * hs
                        y_event = stepper.solution(t, y, theta * hs, k1)
                    if t_event - last_event_time <= _SAME_TIME:
                        same_time_events += 1
                        if same_time_events > _MAX_SAME_TIME_EVENTS:
                            raise SimulationError(
                                f"{same_time_events} events in a row without time advancing "
                                "(the contact switches back and forth: "
                                f"{[e.kind for e in self.events[-4:]]})",
                                t_event,
                            )
                    else:
                        same_time_events, last_event_time = 0, t_event
                    dy_event = stepper.rhs(t_event, y_event)
                    # guards that fired but were not the first are re-armed: they are re-checked from t_event
                    for i in onsets:
                        if i >= 0 and i not in first:
                            self.active[i] = False
                    t, y = t_event, self._fire(t_event, y_event, dy_event, first, at_sample=False)
                    if not self.zoh:
                        self._account_clips(t, y)
                else:
                    t, y = t1, y1
                    self.k1 = k7
                    if not self.zoh:
                        self._account_clips(t, y)
            if self.rows_t[-1] != t or self.rows_phase[-1] != self.phase:
                self._log_row(t, self.phase, y)
            reason = "t_final"
        except _Stop as stop:
            reason = stop.kind
            t = stop.time
        self._log_event(t, "end", {"reason": reason})
        if self.progress is not None:
            self.progress(t, t_final)
        return self._result(settings)

    # -- derived quantities -----------------------------------------------------------------------
    def _result(self, settings: dict) -> SimulationResult:
        """Assemble the log and compute GRF, COG, its velocity, ZMP and energy for every row."""
        n = len(self.rows_t)
        q = np.array(self.rows_q).reshape(n, 6)
        v = np.array(self.rows_v).reshape(n, 6)
        tau = np.array(self.rows_tau).reshape(n, 3)
        phase = np.array(self.rows_phase, dtype="U6")
        grf = np.zeros((n, 2))
        com = np.empty((n, 2))
        com_velocity = np.empty((n, 2))
        zmp = np.full(n, np.nan)
        energy = np.empty(n)
        ma, da, mg, dg = self.ma, self.da, self.mg, self.dg
        mass, g0 = self.mass, self.g0
        tau_ground = np.zeros(4)
        a6 = np.zeros(6)
        for i in range(n):
            qi, vi = q[i], v[i]
            if phase[i] == "ground":
                tau_ground[1:] = tau[i]
                a6[2:] = pin.aba(mg, dg, qi[2:], vi[2:], tau_ground)
                pin.computeCentroidalMomentumTimeVariation(ma, da, qi, vi, a6)
                c = da.com[0]
                p = da.hg.linear
                dp = da.dhg.linear
                # Newton: F = ṗ − M g_vec; ZMP from the centroidal moment balance
                grf[i, 0] = dp[0]
                grf[i, 1] = dp[2] + mass * g0
                ldot = -float(da.dhg.angular[1])  # counter-clockwise seen from the right side (about −y)
                zmp[i] = c[0] - (c[2] * dp[0] / mass - ldot / mass) / (dp[2] / mass + g0)
            else:
                pin.computeCentroidalMomentum(ma, da, qi, vi)
                c = da.com[0]
                p = da.hg.linear
            com[i, 0], com[i, 1] = c[0], c[2]
            com_velocity[i, 0], com_velocity[i, 1] = p[0] / mass, p[2] / mass
            energy[i] = pin.computeKineticEnergy(ma, da, qi, vi) + mass * g0 * com[i, 1]
        return SimulationResult(
            t=np.array(self.rows_t),
            phase=phase,
            q=q,
            v=v,
            tau=tau,
            grf=grf,
            com=com,
            com_velocity=com_velocity,
            zmp=zmp,
            energy=energy,
            events=self.events,
            torque_clips=self.clips.copy(),
            settings=settings,
        )


def _check_start(robot: Jumpbot, phase: str, q0: np.ndarray, v0: np.ndarray) -> None:
    """Raise SimulationError if the initial state is not one the hybrid model can start from."""
    if q0[1] < 0.0:
        raise SimulationError(f"the foot tip starts below the floor (q2 = {q0[1]:.6g} m)")
    if phase == "ground":
        if q0[1] != 0.0:
            raise SimulationError(
                f"a ground start needs the foot tip on the floor, q2 = 0 (got {q0[1]:.6g} m)"
            )
        if v0[0] != 0.0 or v0[1] != 0.0:
            raise SimulationError(
                f"a ground start needs the foot tip at rest, v1 = v2 = 0 (got {v0[:2].tolist()})"
            )
    points = robot.air.contact_points(q0)
    below = {name: float(p[1]) for name, p in points.items() if name != "foot_tip" and p[1] < 0.0}
    if below:
        raise SimulationError(f"contact points start below the floor (z, m): {below}")
    lower, upper = robot.air.limits.lower, robot.air.limits.upper
    outside = [AIR_JOINTS[j] for j in range(6) if not lower[j] <= q0[j] <= upper[j]]
    if outside:
        raise SimulationError(f"joints start outside their limits: {outside} (q0 = {q0.tolist()})")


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
) -> SimulationResult:
    """Simulate the jumping robot through ground and air phases (paper, Section 3.1.2).

    Args:
        robot: the robot (:func:`jumpbot_pin.load`).
        controller: ``controller(t, phase, q, v) -> tau``: time (s), "ground" or "air", air coordinates
            q (6,) and rates v (6,) (on the ground q1, q2 = the pinned tip, v1 = v2 = 0; read-only to the
            controller in spirit: they are fresh copies) → motor torques (3,) N m (ankle, knee, hip),
            clipped to ± ``robot.torque_limit``.
        q0: (6,) initial air coordinates (m, rad).
        v0: (6,) initial rates (m/s, rad/s).
        t_final: end time, s (> 0).
        phase: "ground" (then q2 = 0 and v1 = v2 = 0 are required) or "air".
        control_rate: controller sampling rate, Hz, zero-order hold; None evaluates the controller at every
            stage of the integrator (torque smooth in time, seen by the event search).
        log_rate: rows per second when ``control_rate`` is None, Hz (with a sampled controller the log has a
            row at every sample).
        friction_coefficient: μ ≥ 0 of the slip check |Fx| > μ Fz.
        slip_min_load: the slip check applies while Fz ≥ this load, N; default 2 % of the robot's weight
            (at lift-off Fz passes through zero, where any |Fx| exceeds μ Fz without consequence).
        stop_on: event kinds that end the run once logged (default {"fall"}); others are only logged.
        rtol: relative error tolerance of the integrator.
        atol: absolute error tolerance of the integrator (on m, rad, m/s, rad/s).
        progress: optional ``progress(t, t_final)``, called about every 1 % of the run and at the end.

    Returns:
        :class:`~jumpbot_pin.simulation.result.SimulationResult`.

    Raises:
        InvalidArgumentError: wrong shapes, non-finite numbers, t_final ≤ 0, unknown phase or event kind,
            bad rates, tolerances or friction coefficient.
        SimulationError: an impossible start (foot tip or another point below the floor, a ground start
            off the floor or with a moving tip, joints outside their limits), a controller output that is
            not 3 finite numbers (with the time), or an integration failure.
    """
    if not isinstance(robot, Jumpbot):
        raise InvalidArgumentError("robot", "expected a Jumpbot (jumpbot_pin.load())", robot)
    if not callable(controller):
        raise InvalidArgumentError(
            "controller", "expected a callable controller(t, phase, q, v) -> tau", controller
        )
    q0 = as_vector(q0, 6, "q0").copy()
    v0 = as_vector(v0, 6, "v0").copy()
    t_final = as_positive(t_final, "t_final")
    if phase not in ("ground", "air"):
        raise InvalidArgumentError("phase", "expected 'ground' or 'air'", phase)
    if control_rate is not None:
        control_rate = as_positive(control_rate, "control_rate")
    log_rate = as_positive(log_rate, "log_rate")
    mu = as_positive(friction_coefficient, "friction_coefficient", allow_zero=True)
    if slip_min_load is None:
        slip_min_load = 0.02 * robot.air.total_mass * float(-robot.air.model.gravity.linear[2])
    slip_min_load = as_positive(slip_min_load, "slip_min_load", allow_zero=True)
    rtol = as_positive(rtol, "rtol")
    atol = as_positive(atol, "atol")
    if isinstance(stop_on, str):
        raise InvalidArgumentError("stop_on", "expected a collection of event kinds, not one string", stop_on)
    try:
        stop_on = frozenset(stop_on)
    except TypeError:
        raise InvalidArgumentError("stop_on", "expected a collection of event kinds", stop_on) from None
    unknown = stop_on - _STOPPABLE
    if unknown:
        raise InvalidArgumentError(
            "stop_on", f"unknown event kinds {sorted(unknown)}; use {sorted(_STOPPABLE)}", stop_on
        )
    if progress is not None and not callable(progress):
        raise InvalidArgumentError("progress", "expected a callable progress(t, t_final) or None", progress)
    _check_start(robot, phase, q0, v0)
    settings = {
        "t_final": t_final,
        "phase": phase,
        "control_rate": control_rate,
        "log_rate": log_rate if control_rate is None else control_rate,
        "friction_coefficient": mu,
        "slip_min_load": slip_min_load,
        "stop_on": sorted(stop_on),
        "rtol": rtol,
        "atol": atol,
        "q0": q0.tolist(),
        "v0": v0.tolist(),
    }
    sim = _Hybrid(robot, controller, control_rate, log_rate, mu, slip_min_load, stop_on, rtol, atol, progress)
    return sim.run(phase, q0, v0, t_final, settings)
