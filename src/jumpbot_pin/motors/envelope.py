"""What each joint's motor can give: the torque–speed envelope, and the current, voltage and power it takes.

A brushed DC motor on a supply U through an amplifier with current limit I_max, a gear of ratio N and
efficiency η, seen at the joint (joint speed ω, joint torque τ; motor speed N ω):

    back-EMF            e = k_t N ω                                  (k_e = k_t in SI units)
    current range       i ∈ [max(−I_max, (−U − e)/R),  min(I_max, (U − e)/R)]     (voltage and amplifier)
    joint torque        τ = N η k_t i − f(ω)   when the motor drives the load (i ω ≥ 0, and at ω = 0),
                        τ = N k_t i / η − f(ω) when the load drives the motor (i ω < 0),
    gear friction       f(ω) = b ω + c sign(ω)   (viscous b, Coulomb c; both 0 by default)

so the envelope τ_min(ω) ≤ τ ≤ τ_max(ω) is τ at the two ends of the current range (τ grows with i). For a
delivered torque the motor's current, terminal voltage U_t = R i + e, electrical power U_t i and copper
loss R i² follow. At ω = 0 the joint gives N η k_t min(I_max, U / R) (≈ 16.4 N m for the RE 40 at 48 V,
η = 0.85 and the 40 A amplifier, just below the 41 A stall current); the no-load joint speed is U / (k_t N)
(≈ 99.5 rad/s). The terminal resistance is taken at 25 °C: a hot winding (R about 1.5 × at 155 °C) gives
less torque on the voltage line and heats faster.

:class:`IdealActuators` is the paper's idealisation: a torque source of ± the URDF effort limit (20 N m), no
rotor inertia, no electrical figures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidArgumentError
from .parameters import ActuatorParameters

__all__ = ["GearedMotors", "IdealActuators", "MotorSignals"]

#: rad/s at the joint: below this speed the envelope's efficiency side and Coulomb friction blend linearly
SMOOTH_SPEED = 1e-3


@dataclass(frozen=True)
class MotorSignals:
    """Electrical figures of the motors over a log, each (N, n_joints) (SI units).

    Attributes:
        current: motor current, A. voltage: terminal voltage, V. power: electrical power U_t i, W
            (negative: the motor feeds the supply). copper_loss: R i², W. utilisation: τ as a fraction of
            the envelope at that speed (τ / τ_max for τ ≥ 0, τ / τ_min otherwise; 1 = on the line).
    """

    current: np.ndarray
    voltage: np.ndarray
    power: np.ndarray
    copper_loss: np.ndarray
    utilisation: np.ndarray


class IdealActuators:
    """Torque sources of ± ``limit`` N m at any speed (the paper's 20 N m): the envelope is a box.

    Args:
        limit: (n,) torque limits, N m.
    """

    kind = "ideal"

    def __init__(self, limit) -> None:
        self.limit = np.array(limit, dtype=float)
        self.armature = np.zeros(len(self.limit))
        self._limits = self.limit.tolist()

    def torque_limits(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """(τ_min (n,), τ_max (n,)) at joint speeds ω (n,), N m: ∓ the limit."""
        return -self.limit, self.limit.copy()

    def linear_envelope(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cap, stall, slope) (each (n,)) of the box: |τ| ≤ cap; no voltage line (stall = ∞, slope = 0)."""
        n = len(self.limit)
        return self.limit.copy(), np.full(n, np.inf), np.zeros(n)

    def clip(self, tau: list[float], omega: list[float]) -> tuple[list[float], bool]:
        """(τ within the envelope, whether the envelope bound) for torques and speeds as Python floats."""
        out, bound = list(tau), False
        for j, limit in enumerate(self._limits):
            if out[j] > limit:
                out[j], bound = limit, True
            elif out[j] < -limit:
                out[j], bound = -limit, True
        return out, bound

    def signals(self, tau: np.ndarray, omega: np.ndarray) -> MotorSignals | None:
        """No electrical model: None."""
        return None


class GearedMotors:
    """DC motors through gears, one per joint (see the module's equations).

    Args:
        parameters: one :class:`~jumpbot_pin.motors.parameters.ActuatorParameters` per joint.
    """

    kind = "re40"

    def __init__(self, parameters: tuple[ActuatorParameters, ...]) -> None:
        self.parameters = tuple(parameters)
        p = self.parameters
        self.gear_ratio = np.array([a.gear_ratio for a in p])
        self.armature = np.array([a.gear_ratio**2 * a.motor.rotor_inertia for a in p])
        self._joints = [
            (
                a.gear_ratio,
                a.gear_efficiency,
                a.motor.torque_constant,
                a.motor.resistance,
                a.supply_voltage,
                a.current_limit,
                a.viscous_friction,
                a.coulomb_friction,
            )
            for a in p
        ]
        # per joint, for the hot path: (N η k_t, N k_t / η, k_t N / R, U / R, I_max, b, c)
        self._fast = [
            (n * eta * kt, n * kt / eta, kt * n / r, u / r, i_max, b, c)
            for n, eta, kt, r, u, i_max, b, c in self._joints
        ]

    @property
    def envelope_figures(self) -> np.ndarray:
        """(n, 7) per joint (N η k_t, N k_t / η, k_t N / R, U / R, I_max, b, c): what the envelope reads."""
        return np.array(self._fast, dtype=float)

    # -- the envelope ---------------------------------------------------------------------------------
    def _ends(self, j: int, w: float) -> tuple[float, float]:
        """(τ_min, τ_max) of joint j at joint speed w (see the module's equations)."""
        driving, braking, back_emf, free, i_max, b, c = self._fast[j]
        e = back_emf * w  # e / R
        hi = free - e
        if hi > i_max:
            hi = i_max
        lo = -free - e
        if lo < -i_max:
            lo = -i_max
        if hi < lo:  # driven beyond what the amplifier can brake: it saturates at the nearer end
            hi = lo = i_max if hi > 0 else -i_max
        # within SMOOTH_SPEED of rest the gear's efficiency (driving η, braking 1/η) and the Coulomb friction
        # change over linearly instead of jumping: a joint held at rest by a saturated motor keeps a smooth
        # envelope (the integrator cannot step across a jump at ω = 0)
        s = w / SMOOTH_SPEED
        s = -1.0 if s < -1.0 else (1.0 if s > 1.0 else s)
        friction = b * w + c * s
        t_hi = hi * (driving + (braking - driving) * (max(-s, 0.0) if hi > 0.0 else max(s, 0.0))) - friction
        t_lo = lo * (driving + (braking - driving) * (max(s, 0.0) if lo < 0.0 else max(-s, 0.0))) - friction
        return t_lo, t_hi

    def linear_envelope(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cap, stall, slope) (each (n,)): the driving side's lines, a convex inner bound of the envelope.

        −cap ≤ τ ≤ cap (the current limit, N η k_t I_max) and −stall − slope ω ≤ τ ≤ stall − slope ω (the
        supply's line, N η k_t U / R and N² η k_t² / R), N m and N m s/rad. Where the load drives the motor
        the envelope is wider (N k_t / η); the lines use η there too, so they lie inside the envelope. Gear
        friction is not in them: raises InvalidArgumentError when it is configured.
        """
        if any(b or c for *_, b, c in self._joints):
            raise InvalidArgumentError(
                "gear friction", "the linear envelope assumes no gear friction (viscous and Coulomb 0)", True
            )
        cap = np.array([n * eta * kt * i_max for n, eta, kt, _, _, i_max, _, _ in self._joints])
        stall = np.array([n * eta * kt * u / r for n, eta, kt, r, u, _, _, _ in self._joints])
        slope = np.array([n * eta * kt * kt * n / r for n, eta, kt, r, _, _, _, _ in self._joints])
        return cap, stall, slope

    def torque_limits(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """(τ_min (n,), τ_max (n,)) at joint speeds ω (n,) rad/s, N m."""
        ends = [self._ends(j, float(w)) for j, w in enumerate(np.ravel(omega))]
        return np.array([lo for lo, _ in ends]), np.array([hi for _, hi in ends])

    def clip(self, tau: list[float], omega: list[float]) -> tuple[list[float], bool]:
        """(τ within the envelope at ω, whether the envelope bound), torques and speeds as Python floats.

        Fast path: |τ| ≤ N η k_t min(I_max, (U − k_t N |ω|)/R) − b|ω| − c lies inside both bounds (driving is
        the weaker side), so only torques beyond it need the exact ends.
        """
        out, bound = tau, False
        for j, (driving, _, back_emf, free, i_max, b, c) in enumerate(self._fast):
            t, w = tau[j], omega[j]
            speed = -w if w < 0.0 else w
            current = free - back_emf * speed
            if current > i_max:
                current = i_max
            safe = driving * current - b * speed - c
            if -safe <= t <= safe:
                continue
            lo, hi = self._ends(j, w)
            if t > hi:
                out, bound = (list(out) if out is tau else out), True
                out[j] = hi
            elif t < lo:
                out, bound = (list(out) if out is tau else out), True
                out[j] = lo
        return (list(out) if out is tau else out), bound

    # -- electrical figures ---------------------------------------------------------------------------
    def current(self, tau: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Motor current (…, n) A that delivers joint torque τ (…, n) N m at joint speed ω (…, n) rad/s."""
        tau, omega = np.asarray(tau, dtype=float), np.asarray(omega, dtype=float)
        out = np.empty(np.broadcast(tau, omega).shape)
        for j, (n, eta, kt, _, _, _, b, c) in enumerate(self._joints):
            w = omega[..., j]
            gear = tau[..., j] + b * w + c * np.sign(w)
            driving = gear * w >= 0.0
            out[..., j] = np.where(driving, gear / (n * eta * kt), gear * eta / (n * kt))
        return out

    def signals(self, tau: np.ndarray, omega: np.ndarray) -> MotorSignals:
        """:class:`MotorSignals` of joint torques τ (N, n) at joint speeds ω (N, n)."""
        tau, omega = np.atleast_2d(tau), np.atleast_2d(omega)
        current = self.current(tau, omega)
        kt_n = np.array([kt * n for n, _, kt, *_ in self._joints])
        resistance = np.array([r for _, _, _, r, *_ in self._joints])
        voltage = resistance * current + kt_n * omega
        ends = np.array([[self._ends(j, float(w)) for j, w in enumerate(row)] for row in omega])
        lo, hi = ends[..., 0], ends[..., 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            utilisation = np.where(tau >= 0.0, tau / hi, tau / lo)
        return MotorSignals(
            current=current,
            voltage=voltage,
            power=voltage * current,
            copper_loss=resistance * current**2,
            utilisation=np.nan_to_num(utilisation, nan=0.0, posinf=np.inf),
        )

    @property
    def stall_torque(self) -> np.ndarray:
        """τ_max(0) per joint, N m."""
        return self.torque_limits(np.zeros(len(self._joints)))[1]

    @property
    def no_load_speed(self) -> np.ndarray:
        """Joint speed at which τ_max falls to zero, U / (k_t N), rad/s (friction off)."""
        return np.array([u / (kt * n) for n, _, kt, _, u, *_ in self._joints])
