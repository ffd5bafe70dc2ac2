"""A jump controller with feedback on what decides the jump: the COG, its velocity and the angular momentum.

The paper's push-off (:class:`~jumpbot_pin.control.jump_controller.JumpController`) tracks the planned
joint motion and lets the passive foot angle go where the dynamics take it: on a robot that is not its
model the COG leaves the tip with a forward velocity and the body spinning, and the landing fails.
:class:`RobustJumpController` keeps the paper's Eqs. 9-10 (same torque law, same passive hinge) but chooses
the control accelerations in task space, from the measured state, through the passive row of Eq. (5) —
the indirect control of the unactuated DOF that Eq. (6) allows
(:class:`~jumpbot_pin.dynamics.task_space.GroundTaskSolver`):

    z̈_c* = z̈_d + k_pz (z_d − z_c) + k_dz (ż_d − ż_c)             the plan's COG height profile
    θ̈*  = θ̈_d + k_pθ (θ_d − θ) + k_dθ (θ̇_d − θ̇)                  the plan's trunk profile
    ẍ_c* = −k1 x − k2 ẋ − k3 ℓ,  ℓ = L / (M z_c)                  COG over the tip, at rest, L → 0

with (k1, k2, k3) placing the poles of the centroidal dynamics L̇ = M z_c ẍ_c − M (z̈_c + g) x
(:func:`~jumpbot_pin.dynamics.task_space.balance_gains`), |ẍ_c*| ≤ μ_c (z̈_c* + g) so the foot does not
slide, and **torque-envelope awareness**: the torques are affine in z̈_c*; where they leave the motors'
envelope at the joints' speeds (less ``torque_margin``) the push upwards is reduced until they fit — the jump
comes out lower but balanced, instead of the motors clipping the balance away. Flight and landing are the
paper controller's (the landing already regulates the COG and L in task space).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..checks import is_real
from ..dynamics.jumpbot import Jumpbot, Phase
from ..errors import InvalidArgumentError
from ..planning.push_off import PushOffPlan
from .computed_torque import TrackingGains
from .jump_controller import JumpController, LandingSettings

__all__ = ["RobustJumpController", "RobustSettings", "contact_consistent"]


@dataclass(frozen=True)
class RobustSettings:
    """Gains and margins of the robust push-off (SI units).

    Attributes:
        kp_height, kd_height: COG height tracking, 1/s², 1/s. kp_trunk, kd_trunk: trunk angle, 1/s², 1/s.
        balance_poles: poles (1/s) of (x, ẋ, ℓ) under the balance law.
        min_omega2: floor of ω² = (g + z̈)/z in the balance gains, 1/s² (near lift-off z̈ → −g).
        friction_share: μ_c, the floor friction the law counts on (below the floor's).
        torque_margin: N m kept free inside the envelope.
        estimator_time_constant: s, the velocity estimator's time constant (1 / (2π f_c) of its filter): at a
            contact the model's impact jump is added to the estimate and fades at this rate; 0: off.
        stand_knee: the knee of the standing pose, rad: bent enough that a COG height computed on a wrong
            model stays reachable (the paper controller's 0.35 rad is close to the straight knee, where the
            COG task's Jacobian is singular).
    """

    kp_com: float = 10.0
    kd_com: float = 3.0
    friction_share: float = 0.4
    torque_margin: float = 0.5
    stand_knee: float = 0.6
    zmp_margin: float = 0.08
    zmp_hard_margin: float | None = 0.03
    kp_stand: float = 196.0
    kd_stand: float = 28.0
    estimator_time_constant: float = 1.06e-3
    roll_window: float = 0.06

    def __post_init__(self) -> None:
        for name in ("kp_com", "kd_com", "friction_share", "zmp_margin"):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value <= 0:
                raise InvalidArgumentError(name, "expected a finite positive number", value)
        if not is_real(self.torque_margin) or not math.isfinite(self.torque_margin) or self.torque_margin < 0:
            raise InvalidArgumentError(
                "torque_margin", "expected a finite number ≥ 0 (N m)", self.torque_margin
            )


#: phase → the coordinates whose rates the floor holds at zero (q1 tip x, q2 tip height, q3 foot angle)
_HELD_RATES = {
    Phase.GROUND: (0, 1),
    Phase.TIP_SLIDE: (1,),
    Phase.FLAT: (0, 1, 2),
    Phase.FLAT_SLIDE: (1, 2),
}


def contact_consistent(phase: Phase, v: np.ndarray) -> np.ndarray:
    """The velocity estimate (6,) with the rates the contact holds set to zero (a copy if any is changed).

    A differenced, filtered encoder rate lags an impact: at the heel strike it still reads the foot turning
    at ~10 rad/s, and a flat-foot law fed with it asks the ankle for its whole torque and lifts the heel.
    The contact itself tells the true value of those rates.
    """
    held = _HELD_RATES.get(phase)
    if not held or not any(v[i] for i in held):
        return v
    v = v.copy()
    v[list(held)] = 0.0
    return v


def _plastic_impact(model, data, q: np.ndarray, v: np.ndarray, held) -> np.ndarray:
    """v⁺ (6,) of a plastic impact that stops the coordinates ``held``: the M-metric projection of ``v``.

    v⁺ = v − M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹ J v,   J = the rows of the held coordinates (so J M⁻¹ Jᵀ = M⁻¹[held, held])
    """
    minv = pin.computeMinverse(model, data, q)
    minv = np.triu(minv) + np.triu(minv, 1).T
    idx = list(held)
    return v - minv[:, idx] @ np.linalg.solve(minv[np.ix_(idx, idx)], v[idx])


class RobustJumpController(JumpController):
    """The jump controller with the robust push-off of the module docstring (same arguments, plus ``robust``).

    Attributes:
        envelope_cuts: how many push-off commands had their upward push reduced to fit the envelope.
    """

    def __init__(
        self,
        robot: Jumpbot,
        plan: PushOffPlan,
        gains: TrackingGains | None = None,
        landing: LandingSettings | None = None,
        robust: RobustSettings | None = None,
    ) -> None:
        self.robust = robust or RobustSettings()
        if landing is None:  # the landing counts on the same share of friction as the push-off
            landing = LandingSettings(
                friction_share=self.robust.friction_share,
                stand_knee=self.robust.stand_knee,
                zmp_margin=self.robust.zmp_margin,
                zmp_hard_margin=self.robust.zmp_hard_margin,
                kp_stand=self.robust.kp_stand,
                kd_stand=self.robust.kd_stand,
            )
        self._model = robot.air.model
        self._data = robot.air.model.createData()
        super().__init__(robot, plan, gains=gains, landing=landing)
        self.envelope_cuts = 0

    def reset(self, t0: float = 0.0, phase: Phase = Phase.GROUND, q0=None, v0=None) -> None:
        """Start a new episode (see :meth:`JumpController.reset`)."""
        super().reset(t0, phase, q0, v0)
        self.envelope_cuts = 0
        self._phase = None
        self._impact_time = 0.0
        self._impact_jump = None


    def __call__(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m, as :meth:`JumpController.__call__`, from impact-aware velocities."""
        phase = Phase(phase)
        held = _HELD_RATES.get(phase, ())
        if (
            phase is not self._phase
            and self._phase is not None
            and set(held) - set(_HELD_RATES.get(self._phase, ()))
        ):
            # a contact was made: the estimate still reads the rates before the impact; add the jump the
            # model's plastic impact predicts, fading as the estimator catches up
            before = contact_consistent(self._phase, v)
            after = _plastic_impact(self._model, self._data, q, before, held)
            self._impact_time, self._impact_jump = t, after - before
        self._phase = phase
        if self._impact_jump is not None and self.robust.estimator_time_constant > 0:
            fade = math.exp(-max(t - self._impact_time, 0.0) / self.robust.estimator_time_constant)
            if fade < 1e-3:
                self._impact_jump = None
            else:
                v = v + fade * self._impact_jump
        return super().__call__(t, phase, q, contact_consistent(phase, v))

    def _landing(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """On the tip after touchdown, the foot within ``roll_window`` of flat: the flat-foot law at once.

        The foot is rolling onto its heel (it lands 0.03 rad short of flat and lies flat a few ms later): a
        command computed for the tip hinge would still be applied after the heel strike by a delayed
        amplifier, and the tip law's ankle torque that fights the roll then lifts the heel.
        """
        if abs(q[2] - self.foot.flat_angle) <= self.robust.roll_window:
            held = v.copy()
            held[:3] = 0.0
            return self._standing(t, q, held)
        return super()._landing(t, q, v)

    def _push_off_command(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Eqs. 9-10 on the planned joints, the COG's horizontal motion corrected through Eq. 6."""
        s = self.robust
        qg, vg = q[2:], v[2:]
        d = self._push_off(t)
        a = d[6:9] + self.gains.kp * (d[0:3] - q[3:]) + self.gains.kd * (d[3:6] - v[3:])
        model, data = self.task.model, self.task.data
        H = pin.crba(model, data, qg)
        jac = pin.jacobianCenterOfMass(model, data, qg, False)
        pin.centerOfMass(model, data, qg, vg, np.zeros(4), False)
        x, vx = float(data.com[0][0]), float(data.vcom[0][0])
        # Eq. 6 on the tip hinge: q̈3 = c0 + c·q̈a, so a COG acceleration changes by (J0 c + J_a) δq̈a
        c = -H[0, 1:] / H[0, 0]
        row_x = jac[0, 0] * c + jac[0, 1:]
        row_z = jac[2, 0] * c + jac[2, 1:]
        xd, vxd = (
            np.interp(t, self.plan.t, self.plan.com[:, 0]),
            np.interp(t, self.plan.t, self.plan.com_velocity[:, 0]),
        )
        correction = s.kp_com * (xd - x) + s.kd_com * (vxd - vx)  # m/s² more of ẍ_c than the joint law gives
        a = a + row_x * (correction / (row_x @ row_x))
        torque = self.ground_law.torque(qg, vg, a)
        lo, hi = self.robot.actuators.torque_limits(v[3:])
        lo, hi = lo + s.torque_margin, hi - s.torque_margin
        if np.any(torque > hi) or np.any(torque < lo):
            a, torque = self._fit_envelope(qg, vg, a, row_z, torque, lo, hi)
        self._episode.last_a2c = a
        return torque

    def _fit_envelope(self, qg, vg, a, row_z, torque, lo, hi):
        """Less upward push (along ∂z̈_c/∂q̈a) until the torques fit [lo, hi]; unchanged if no push does it."""
        step = row_z / (row_z @ row_z)  # q̈a change per m/s² of z̈_c
        slope = self.ground_law.torque(qg, vg, a + step) - torque  # dτ/dz̈ (the torque is affine in q̈a)
        upper, lower = 0.0, -self.gravity  # never push harder than asked; at most g less
        for j in range(3):
            if slope[j] > 1e-12:
                upper = min(upper, (hi[j] - torque[j]) / slope[j])
                lower = max(lower, (lo[j] - torque[j]) / slope[j])
            elif slope[j] < -1e-12:
                upper = min(upper, (lo[j] - torque[j]) / slope[j])
                lower = max(lower, (hi[j] - torque[j]) / slope[j])
            elif torque[j] > hi[j] or torque[j] < lo[j]:
                lower = math.inf  # this joint cannot be helped by the vertical push
        if lower > upper:
            return a, torque
        self.envelope_cuts += 1
        a = a + upper * step
        return a, self.ground_law.torque(qg, vg, a)
