"""The MeshCat libraries, imported in one place: meshcat 0.3.2 and Pinocchio's MeshcatVisualizer.

meshcat 0.3.2 imports ``zmq.eventloop.ioloop``, deprecated since pyzmq 17, and so does Pinocchio's
``visualize`` package through it; nothing in jumpbot-pin uses that event loop, so its DeprecationWarning
is silenced here, once, and every viewer module imports MeshCat from this one.
"""

from __future__ import annotations

import warnings

with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation, AnimationFrameVisualizer
    from pinocchio.visualize import MeshcatVisualizer

__all__ = ["Animation", "AnimationFrameVisualizer", "MeshcatVisualizer", "meshcat", "mg"]
