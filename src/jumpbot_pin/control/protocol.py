"""What the simulator expects of a controller: an explicit lifecycle, plain arrays in and out.

A controller is called once per control sample (or at every integrator stage when it runs continuously)::

    controller.reset(t0, phase, q0, v0)        # once, by the simulator, at the start of every run
    tau = controller(t, phase, q, v)            # then at every sample

t in s; phase a :class:`~jumpbot_pin.dynamics.Phase` (a ``str``: "ground" or "air"); q, v the (6,) air
coordinates and rates (on the ground q1, q2 = the pinned tip, v1 = v2 = 0; read-only arrays); tau the (3,)
motor torques in N m (ankle, knee, hip). ``reset`` is optional: a plain function ``f(t, phase, q, v)`` is a
controller without state.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from ..dynamics.jumpbot import Phase

__all__ = ["Controller", "reset_controller"]


@runtime_checkable
class Controller(Protocol):
    """A controller: ``__call__(t, phase, q, v) -> tau``; ``reset(t0, phase, q0, v0)`` starts a run."""

    def __call__(self, t: float, phase: Phase, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m at time t (s) for the air-coordinate state (q (6,), v (6,))."""
        ...


def reset_controller(controller, t0: float, phase: Phase, q0: np.ndarray, v0: np.ndarray) -> None:
    """Start a run: call ``controller.reset(t0, phase, q0, v0)`` when the controller has one."""
    reset = getattr(controller, "reset", None)
    if callable(reset):
        reset(t0, phase, q0, v0)
