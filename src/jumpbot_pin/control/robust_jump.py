"""A jump controller for a robot that is not its model: the paper's law, fed what decides the jump.

The paper's controller (:class:`~jumpbot_pin.control.jump_controller.JumpController`) is exact on an exact
model. On the real robot — masses, COGs and inertias a few per cent off, gears of another efficiency,
encoders differenced at 1 kHz through a filter, a command 1–2 samples late — its push-off and flight still
work, but 7–10 % of the landings fail (``jumpbot robustness``, README). :class:`RobustJumpController` keeps
Eqs. 9-10 (same torque law, same passive hinge, same plan) and changes what they are fed:

- **push-off**: the planned joint motion, with the COG's horizontal position and velocity regulated to the
  plan's through Eq. 6 — on the tip hinge q̈3 = c0 + c·q̈a, so ẍ_c is affine in the actuated accelerations
  and the least change of q̈2c along ∂ẍ_c/∂q̈a adds k_p (x_d − x) + k_d (ẋ_d − ẋ) to it (the indirect
  control of the passive DOF the paper points to); **torque-envelope aware**: where the torques would leave
  the motors' envelope at the joints' speeds (less ``torque_margin``) the upward push is reduced along
  ∂z̈_c/∂q̈a until they fit — a lower jump, not a clipped balance;
- **contact-consistent velocities**: the rates the floor holds (the tip's on the tip, the foot's on the flat
  foot) are taken as zero, not as the lagging estimate of a differenced encoder;
- **landing**: once the foot is within ``roll_window`` of flat after touchdown it is about to lie flat (it
  lands 0.03 rad short): the flat-foot law runs at once, so a command that a delayed amplifier applies after
  the heel strike is already the flat foot's (the tip law's ankle torque, applied late, lifts the heel);
  on the flat foot the COG and trunk are held stiffer (k_p 196 /s², k_d 28 /s against 100 and 20), the ZMP
  kept ≥ 8 % of the foot inside its ends (20 % leaves a wrong model's COG no room to come back), the COG's
  horizontal acceleration within μ_c (z̈_c + g) of friction, and the standing knee bent 0.6 rad, away from
  the straight knee where the COG height task is singular (:data:`ROBUST_LANDING`).

Each of these was kept because the Monte Carlo study measured it (``docs/robustness.md``: ablations).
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

__all__ = ["ROBUST_LANDING", "RobustJumpController", "RobustSettings", "contact_consistent"]

#: the robust controller's landing (see the module docstring)
ROBUST_LANDING = LandingSettings(
    friction_share=0.4, stand_knee=0.6, zmp_margin=0.08, kp_stand=196.0, kd_stand=28.0
)


@dataclass(frozen=True)
class RobustSettings:
    """What the robust controller adds to the paper's (SI units).

    Attributes:
        kp_com, kd_com: the push-off's horizontal COG regulation, 1/s², 1/s.
        torque_margin: N m the push-off keeps free inside the envelope.
        roll_window: rad from flat within which the foot, on its tip after touchdown, is rolling flat.
    """

    kp_com: float = 10.0
    kd_com: float = 3.0
    torque_margin: float = 0.5
    roll_window: float = 0.06

    def __post_init__(self) -> None:
        for name in ("kp_com", "kd_com", "torque_margin", "roll_window"):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value < 0:
                raise InvalidArgumentError(name, "expected a finite number ≥ 0", value)


#: phase → the coordinates whose rates the floor holds at zero (q1 tip x, q2 tip height, q3 foot angle)
_HELD_RATES = {
    Phase.GROUND: (0, 1),
    Phase.TIP_SLIDE: (1,),
    Phase.FLAT: (0, 1, 2),
    Phase.FLAT_SLIDE: (1, 2),
}


def contact_consistent(phase: Phase, v: np.ndarray) -> np.ndarray:
    """The velocity estimate (6,) with the rates the contact holds set to zero (a copy if any changes).

    A differenced, filtered encoder rate lags an impact: at the heel strike it still reads the foot turning
    at ~10 rad/s; the contact itself tells the true value of those rates.
    """
    held = _HELD_RATES.get(Phase(phase))
    if not held or not any(v[i] for i in held):
        return v
    v = v.copy()
    v[list(held)] = 0.0
    return v


class RobustJumpController(JumpController):
    """The jump controller of the module docstring (:class:`JumpController`'s arguments, and ``robust``).

    ``landing`` defaults to :data:`ROBUST_LANDING`.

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
        super().__init__(robot, plan, gains=gains, landing=landing or ROBUST_LANDING)
        self.envelope_cuts = 0

    def reset(self, t0: float = 0.0, phase: Phase = Phase.GROUND, q0=None, v0=None) -> None:
        """Start a new episode (see :meth:`JumpController.reset`)."""
        super().reset(t0, phase, q0, v0)
        self.envelope_cuts = 0

    def __call__(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m, as :meth:`JumpController.__call__`, from contact-consistent velocities."""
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
