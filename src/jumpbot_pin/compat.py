"""Import paths of the previous release, kept for one release: each warns with a DeprecationWarning.

``import jumpbot_pin.trajectory`` (say) gives a module holding the public names of its new home,
``jumpbot_pin.planning``, and warns once per process where it is first imported.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

__all__ = ["MOVED_MODULES", "install"]

#: old module → the module that now holds its public names
MOVED_MODULES = {
    "jumpbot_pin.robot": "jumpbot_pin.dynamics.jumpbot",
    "jumpbot_pin.model": "jumpbot_pin.dynamics.planar_model",
    "jumpbot_pin.task_space": "jumpbot_pin.dynamics.task_space",
    "jumpbot_pin.trajectory": "jumpbot_pin.planning",
    "jumpbot_pin.controller": "jumpbot_pin.control",
    "jumpbot_pin.plots": "jumpbot_pin.output.plots",
    "jumpbot_pin.viewer": "jumpbot_pin.output.viewer",
    "jumpbot_pin.summary": "jumpbot_pin.output.model_summary",
    "jumpbot_pin.simulation.hybrid": "jumpbot_pin.simulation.simulator",
    "jumpbot_pin.simulation.integrator": "jumpbot_pin.numerics.integrators",
}


#: what else changed for the users of an old module
_NOTES = {
    "jumpbot_pin.robot": " (load() now gives the RE 40 motors; load(actuators='ideal') the previous ±20 N m)",
    "jumpbot_pin.controller": " (computed_torque, a transcription for tests, is no longer shipped)",
    "jumpbot_pin.viewer": " (find_chromium and screenshot_html, used by tests only, are no longer shipped)",
}


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds the old module names and fills a fresh module with the new module's public names."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname in MOVED_MODULES:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return None  # the default module object

    def exec_module(self, module) -> None:
        new = MOVED_MODULES[module.__name__]
        note = _NOTES.get(module.__name__, "")
        warnings.warn(
            f"{module.__name__} is deprecated and will be removed in the next release; "
            f"import from {new}{note}",
            DeprecationWarning,
            stacklevel=2,
        )
        target = importlib.import_module(new)
        names = getattr(target, "__all__", [n for n in vars(target) if not n.startswith("_")])
        module.__dict__.update({name: getattr(target, name) for name in names})
        module.__all__ = list(names)


def install() -> None:
    """Register the finder of the old module names (once)."""
    if not any(isinstance(finder, _MovedModuleFinder) for finder in sys.meta_path):
        sys.meta_path.append(_MovedModuleFinder())
