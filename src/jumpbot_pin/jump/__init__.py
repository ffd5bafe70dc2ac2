"""A whole jump: plan, control and simulate it (:func:`run_jump`), and measure it (:class:`JumpMetrics`)."""

from .metrics import REST_SPEED, REST_WINDOW, JumpMetrics, TrackingError, summarize
from .run import JumpOutcome, run_jump

__all__ = [
    "REST_SPEED",
    "REST_WINDOW",
    "JumpMetrics",
    "JumpOutcome",
    "TrackingError",
    "run_jump",
    "summarize",
]
