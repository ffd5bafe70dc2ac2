"""The jump controller with its per-sample laws compiled (``cpp/jump_law.cpp``).

:class:`CompiledJumpController` is a :class:`~jumpbot_pin.control.jump_controller.JumpController`: the
same arguments, modes and outputs. Every mode's entry (fitting the stop, foot-turn, landing and standing
profiles, the standing height) runs in the Python class, which then hands the episode to the compiled law;
every other call — the push-off tracking (Eqs. 9-10 on the plan's Hermite table), the stop, the flight
(Eqs. 8-10 on the air model), the landing (the COG/trunk task solver) and the standing law (Eq. 9 on the
flat foot, the ZMP kept inside it) — runs in C++, from the compiled simulator loop without Python, or from
Python through ``__call__``. ``finish="tiptoe"``'s landing stays in Python.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import as_vector, is_real
from ..control.jump_controller import JumpController, JumpMode
from ..dynamics.jumpbot import Phase
from ..errors import InvalidArgumentError
from . import core, model_bytes

__all__ = ["CompiledJumpController"]

#: the core's phase kinds
KIND = {Phase.AIR: 0, Phase.GROUND: 1, Phase.FLAT: 2}
MODES = tuple(JumpMode)  # (the order of cpp/core.hpp's Mode)


def _profile(quintic) -> tuple[float, np.ndarray | None]:
    if quintic is None:
        return 1.0, None
    c = np.asarray(quintic.coefficients, dtype=float)
    return float(quintic.duration), np.ascontiguousarray(c.reshape(6, -1))


class CompiledJumpController(JumpController):
    """:class:`~jumpbot_pin.control.jump_controller.JumpController` with its laws in C++ (see the module).

    Attributes:
        compiled_law: the ``_core.JumpLaw`` the compiled simulator loop calls directly.

    Raises:
        CompiledCoreUnavailableError: the compiled core is not available.
    """

    def __init__(self, robot, plan, gains=None, landing=None) -> None:
        c = core()
        self.compiled_law = None
        super().__init__(robot, plan, gains=gains, landing=landing)
        law = c.JumpLaw(model_bytes(robot.ground.model), model_bytes(robot.air.model))
        settings = self.landing
        law.kp, law.kd = float(self.gains.kp), float(self.gains.kd)
        law.gravity = float(self.gravity)
        law.kp_height, law.kd_height = settings.kp_height, settings.kd_height
        law.kp_trunk, law.kd_trunk = settings.kp_trunk, settings.kd_trunk
        law.kp_stand, law.kd_stand = settings.kp_stand, settings.kd_stand
        law.friction_share = -1.0 if settings.friction_share is None else float(settings.friction_share)
        law.zmp_margin = settings.zmp_margin
        law.finish_flat = settings.finish == "flat"
        law.middle = 0.5 * float(self.foot.heel_offset(self.foot.flat_angle)[0])
        law.r0x, law.r0z = (float(x) for x in self.foot.r0)
        law.plan_duration = float(self.plan.duration)
        table = self._push_off
        law.set_push(
            table.start,
            table.step,
            np.ascontiguousarray(table.coefficients, dtype=float),
            np.ascontiguousarray(table.first, dtype=float),
            np.ascontiguousarray(table.last, dtype=float),
        )
        self.compiled_law = law
        self._hand_over()

    def reset(self, t0: float = 0.0, phase: Phase = Phase.GROUND, q0=None, v0=None) -> None:
        """As :meth:`JumpController.reset`; the compiled law starts the same episode."""
        super().reset(t0, phase, q0, v0)
        if self.compiled_law is not None:
            self._hand_over()

    @property
    def mode(self) -> JumpMode:
        """Current regime, a :class:`JumpMode` (the compiled law's)."""
        self._take_back()
        return self._episode.mode

    def __call__(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m, as :meth:`JumpController.__call__` (compiled unless a mode begins).

        The arguments are checked before the compiled law reads them (its bindings refuse them too, with a
        bare ValueError): t a finite time in s, ``phase`` a :class:`~jumpbot_pin.dynamics.jumpbot.Phase`,
        q and v finite (6,) air coordinates and rates.

        Raises:
            InvalidArgumentError: a non-finite or non-real t, an unknown phase, q or v not finite (6,).
        """
        if not is_real(t) or not math.isfinite(t):
            raise InvalidArgumentError("t", "expected a finite time (s)", t)
        try:
            phase = Phase(phase)
        except (ValueError, TypeError):
            names = [p.value for p in Phase]
            raise InvalidArgumentError("phase", f"expected one of {names}", phase) from None
        q, v = as_vector(q, 6, "q"), as_vector(v, 6, "v")
        law = self.compiled_law
        kind = KIND.get(phase)
        if kind is not None and law.ready(t, kind):
            q, v = np.ascontiguousarray(q), np.ascontiguousarray(v)
            out = law.torque(t, kind, q, v)
            if out is not None:
                return out
        self._take_back()
        out = super().__call__(t, phase, q, v)
        self._hand_over()
        return out

    def _take_back(self) -> None:
        """What the compiled law changes on its own: the mode and the last control acceleration."""
        law, ep = self.compiled_law, self._episode
        if law is None:
            return
        ep.mode = MODES[law.mode]
        a2c = law.get_last_a2c()
        if a2c is not None:
            ep.last_a2c = a2c

    def _hand_over(self) -> None:
        """The Python episode → the compiled law."""
        law, ep = self.compiled_law, self._episode
        law.mode = MODES.index(ep.mode)
        law.flown = bool(ep.flown)
        law.set_profile("stop", *_profile(ep.stop))
        law.stop_start = float(ep.stop_start)
        law.set_profile("foot_turn", *_profile(ep.foot_turn))
        law.set_profile("landing_height", *_profile(ep.landing_height))
        law.touchdown_time = float(ep.touchdown_time or 0.0)
        law.rest_height = float(ep.rest_height)
        law.trunk_hold = float(ep.trunk_hold)
        law.set_profile("stand", *_profile(ep.stand))
        law.set_profile("rise", *_profile(ep.rise))
        law.stand_start = float(ep.stand_start)
        law.set_last_a2c(None if ep.last_a2c is None else np.ascontiguousarray(ep.last_a2c, dtype=float))
