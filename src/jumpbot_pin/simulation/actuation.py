"""The motors between the controller and the equations of motion: checked, limited, held torques.

:class:`Actuation` calls the controller, checks its output (3 finite real numbers), limits it to what the
robot's actuators (:mod:`jumpbot_pin.motors`) can give and holds the result as generalized forces of both
models:

    τ (3,) N m (ankle, knee, hip)   →   τ_ground = (0, τ) (4,),   τ_air = (0, 0, 0, τ) (6,)

With a sampled controller the command is held between samples (zero-order hold); run continuously it is
replaced at every integrator stage.

- ideal actuators: the command is clipped to ± the effort limit once per command (the envelope does not
  depend on the speed);
- geared motors: the torque applied is the command limited to the envelope τ_min(ω) … τ_max(ω) at the
  joint speeds ω of *every* right-hand-side evaluation (:meth:`Actuation.applied`), so the motor's
  torque–speed line acts as physics between samples too; ``tau`` (what the log records) is the command
  limited at the sample's own speeds.

:meth:`Actuation.count_clips` counts, per motor, every command that the limit cut (at its sample) and
reports the motors whose limiting has just started (a "torque_limit" event each).
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import as_real_array
from ..control.protocol import Controller
from ..dynamics.jumpbot import ACTUATED_JOINTS, Phase
from ..errors import InvalidArgumentError, SimulationError
from .events import TorqueLimitDetails

__all__ = ["Actuation"]


class Actuation:
    """The controller's torque as the models see it (see the module docstring).

    Args:
        controller: ``controller(t, phase, q, v) -> tau``.
        actuators: the robot's actuators (``robot.actuators``): ideal or geared motors.

    Attributes:
        tau: (3,) the applied (limited) torque at the command's instant; a fresh array at every new command
            (logged rows keep it).
        ground_tau: (4,), flat_tau: (3,) and air_tau: (6,) the same as generalized forces (of the tip-hinge,
            flat-foot and air models), updated in place.
        raw: (3,) the controller's last command before limiting.
        clips: (3,) int64, how many commands were limited, per motor.
        speed_dependent: whether the limit depends on the joint speeds (geared motors): the phases then
            limit the command at every evaluation through :meth:`applied`.
    """

    def __init__(self, controller: Controller, actuators) -> None:
        self.controller = controller
        self.actuators = actuators
        self.speed_dependent = actuators.kind != "ideal"
        self._raw_list = [0.0, 0.0, 0.0]
        self._omega = [0.0, 0.0, 0.0]
        self._clip = actuators.clip
        self.tau = np.zeros(3)
        self.ground_tau = np.zeros(4)
        self.flat_tau = np.zeros(3)
        self.air_tau = np.zeros(6)
        self.raw = np.zeros(3)
        self.within_limits = True
        self.clipping = np.zeros(3, dtype=bool)
        self._clipping_any = False
        self.clips = np.zeros(3, dtype=np.int64)

    def command(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The controller's torque at (t, q (6,), v (6,)), checked and kept in ``raw``; clipped if needed.

        Raises:
            SimulationError: the output is not 3 finite real numbers (with the time).
        """
        raw = self.checked(t, phase, q, v)
        if self.speed_dependent:
            self._omega = v[3:].tolist()
        applied, bound = self._clip(self._raw_list, self._omega)
        self.within_limits = not bound
        return raw if not bound else np.array(applied)

    def checked(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The controller's command (3,) at (t, q (6,), v (6,)), checked, kept in ``raw``; not yet limited.

        Raises:
            SimulationError: the output is not 3 finite real numbers (with the time).
        """
        out = self.controller(t, phase, q, v)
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
        self.raw = raw
        self._raw_list = [a, b, c]
        return raw

    def applied(self, omega: list[float]) -> list[float]:
        """The held command limited to the envelope at joint speeds ω (3 floats, rad/s): the torque (3,)."""
        return self._clip(self._raw_list, omega)[0]

    def hold(self, tau: np.ndarray) -> None:
        """Apply ``tau`` (3,) from now on, to both models."""
        self.tau = tau
        self.ground_tau[1:] = tau
        self.flat_tau[:] = tau
        self.air_tau[3:] = tau

    def snapshot(self) -> tuple:
        """The held command, to :meth:`restore` later (the left limit of a row at a switch)."""
        return (self.tau, self.raw, self._raw_list, self._omega, self.within_limits)

    def set_state(self, raw, omega, tau, within: bool, clipping, clipping_any: bool, clips) -> None:
        """Hold the command of another implementation of this class (the compiled loop's): (3,) each."""
        self.raw = np.array(raw, dtype=float)
        self._raw_list = self.raw.tolist()
        self._omega = np.asarray(omega, dtype=float).tolist()
        self.within_limits = bool(within)
        self.clipping = np.array(clipping, dtype=bool)
        self._clipping_any = bool(clipping_any)
        self.clips = np.array(clips, dtype=np.int64)
        self.hold(np.array(tau, dtype=float))

    def state(self) -> tuple:
        """(raw, ω, τ, within, clipping, clipping_any, clips) of the held command, for :meth:`set_state`."""
        return (
            self.raw, self._omega, self.tau, self.within_limits, self.clipping.tolist(),
            self._clipping_any, self.clips.tolist(),
        )

    def restore(self, snapshot: tuple) -> None:
        """Hold again the command of a :meth:`snapshot`."""
        tau, self.raw, self._raw_list, self._omega, self.within_limits = snapshot
        self.hold(tau)

    def update(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> None:
        """Ask the controller and hold its (clipped) torque: one sample of the zero-order hold."""
        self.hold(self.command(t, phase, q, v))

    def count_clips(self) -> list[TorqueLimitDetails]:
        """Count the clipped motors of the command now held; the details of each clipping that starts now."""
        if self.within_limits:
            if self._clipping_any:
                self.clipping = np.zeros(3, dtype=bool)
                self._clipping_any = False
            return []
        lo, hi = self.actuators.torque_limits(self._omega)
        over = (self.raw > hi) | (self.raw < lo)
        self._clipping_any = True
        self.clips += over
        starts = over & ~self.clipping
        self.clipping = over
        if not starts.any():
            return []
        return [
            TorqueLimitDetails(
                ACTUATED_JOINTS[j], float(self.raw[j]), float(hi[j] if self.raw[j] > hi[j] else -lo[j])
            )
            for j in np.flatnonzero(starts)
        ]
