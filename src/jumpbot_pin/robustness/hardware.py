"""The controller on real hardware: encoders, differenced and filtered velocities, delay, torque errors.

:class:`HardwareLoop` wraps a controller (``controller(t, phase, q, v) -> tau``) between the simulator and
it, as the robot's electronics sit between the plant and the control computer:

    measured angles   q̂_k = round(q_k / δ) δ,  δ = 2π / counts            (q3 … q6; q1, q2 passed through)
    velocities        v̂_k = v̂_{k-1} + α ((q̂_k − q̂_{k-1}) / Δt − v̂_{k-1}),   α = 1 − exp(−2π f_c Δt)
                      (updated once per sample; between samples — a contact switch — the last estimate)
    delay             the torque applied at t is the command computed at the latest call at or before
                      t − d / rate (the first command until then)
    delivered torque  τ = (η / η₀) τ_cmd − b ω − c sat(ω / ω_s)      (true joint speeds ω; ω_s 0.05 rad/s)

η₀ is the efficiency the controller's model assumes, η the plant's. With exact sensing, no delay and no
torque error the loop returns the controller's own output: the wrapped run is the unwrapped one.
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.jumpbot import Phase
from .perturbation import World

__all__ = ["HardwareLoop", "COULOMB_SPEED"]

#: rad/s: below this joint speed the Coulomb friction grows linearly from zero (a regularised sign)
COULOMB_SPEED = 0.05


class HardwareLoop:
    """A controller as the real robot runs it (see the module docstring).

    Args:
        controller: the controller on the nominal model.
        world: the figures (:class:`~jumpbot_pin.robustness.perturbation.World`).
        nominal_efficiency: η₀ of the controller's model (None: no torque error, e.g. ideal actuators).

    Attributes:
        commands: the (t, τ_cmd) pairs of the delay line still needed.
    """

    def __init__(self, controller, world: World, nominal_efficiency: float | None = None) -> None:
        self.inner = controller
        self.world = world
        scale = 1.0
        if world.gear_efficiency is not None and nominal_efficiency is not None:
            scale = world.gear_efficiency / nominal_efficiency
        self.torque_scale = scale
        self.coulomb = np.asarray(world.coulomb_friction, dtype=float)
        self.viscous = np.asarray(world.viscous_friction, dtype=float)
        self.friction = bool(self.coulomb.any() or self.viscous.any())
        self.period = 1.0 / world.control_rate
        self.quantum = None if world.encoder_counts is None else 2.0 * math.pi / world.encoder_counts
        self.cutoff = world.velocity_cutoff
        self.exact = self.quantum is None and self.cutoff is None
        self.reset()

    def reset(self, t0: float = 0.0, phase: Phase = Phase.GROUND, q0=None, v0=None) -> None:
        """Start a run: the inner controller's reset; the sensors start at the true state, the line empty."""
        self.inner.reset(t0, phase, q0, v0)
        self.commands: list[tuple[float, np.ndarray]] = []
        self._last_sample = float(t0)
        self._angles: np.ndarray | None = None
        self._velocity: np.ndarray | None = None
        if q0 is not None and v0 is not None:
            self._angles = self._quantize(np.asarray(q0, dtype=float)[2:])
            self._velocity = np.asarray(v0, dtype=float)[2:].copy()

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def _quantize(self, angles: np.ndarray) -> np.ndarray:
        if self.quantum is None:
            return angles.copy()
        return np.round(angles / self.quantum) * self.quantum

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the controller sees at t: (q̂ (6,), v̂ (6,)); the velocity filter steps once per sample."""
        if self.exact:
            return q, v
        angles = self._quantize(q[2:])
        if self._angles is None or self._velocity is None:  # no start state given: the first call's
            self._angles, self._velocity = angles, v[2:].copy()
            self._last_sample = t
        elif t >= self._last_sample + 0.5 * self.period:  # a new sample (not a contact switch between two)
            dt = t - self._last_sample
            if self.cutoff is None:
                self._velocity = v[2:].copy()
            else:
                alpha = 1.0 - math.exp(-2.0 * math.pi * self.cutoff * dt)
                raw = (angles - self._angles) / dt
                self._velocity = self._velocity + alpha * (raw - self._velocity)
            self._angles = angles
            self._last_sample = t
        q_hat = q.copy()
        v_hat = v.copy()
        q_hat[2:] = angles
        v_hat[2:] = self._velocity
        return q_hat, v_hat

    def __call__(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The torque (3,) the motors give at t: the delayed, scaled command less the joints' friction."""
        q_hat, v_hat = self.measure(t, q, v)
        command = np.asarray(self.inner(t, phase, q_hat, v_hat), dtype=float)
        delay = self.world.delay
        if delay:
            line = self.commands
            line.append((t, command))
            due = t - delay * self.period + 1e-9 * self.period
            k = 0
            while k + 1 < len(line) and line[k + 1][0] <= due:
                k += 1
            del line[:k]
            command = line[0][1]
        if self.torque_scale != 1.0:
            command = command * self.torque_scale
        if self.friction:
            omega = v[3:]
            command = (
                command - self.viscous * omega - self.coulomb * np.clip(omega / COULOMB_SPEED, -1.0, 1.0)
            )
        return command
