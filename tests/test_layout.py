"""The package's shape: imports flow one way through its folders; old import paths still work, warning."""

from __future__ import annotations

import ast
import importlib
import sys
import warnings
from pathlib import Path

import pytest

import jumpbot_pin
from jumpbot_pin.compat import MOVED_MODULES

PACKAGE = Path(jumpbot_pin.__file__).resolve().parent

#: The order data flows in (docs/architecture.md): a module may import only from its own room or lower ones.
LAYERS = {
    "errors": 0,
    "checks": 0,
    "numerics": 0,
    "interrupt": 0,
    "description": 1,
    "motors": 2,
    "dynamics": 3,
    "planning": 4,
    "optimization": 5,
    "control": 6,
    "compiled": 6.5,
    "simulation": 7,
    "jump": 8,
    "robustness": 9,
    "output": 10,
    "cli": 11,
    "cli_optimize": 11,
    "cli_robustness": 11,
    "__main__": 12,
    "compat": 12,
    "__init__": 12,
}


def _room(module_path: Path) -> str:
    parts = module_path.relative_to(PACKAGE).with_suffix("").parts
    return parts[0]


def _imports(path: Path, text: str | None = None):
    """(target room, names) of every relative import of a module of the package (its text, or ``text``)."""
    tree = ast.parse(path.read_text(encoding="utf-8") if text is None else text)
    package_parts = path.relative_to(PACKAGE).parent.parts
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            base = package_parts[: len(package_parts) - (node.level - 1)]
            target = list(base) + (node.module.split(".") if node.module else [])
            if target:
                yield target[0], [alias.name for alias in node.names]
            else:  # "from . import x" at the top: x is the room
                for alias in node.names:
                    yield alias.name, [alias.name]


MODULES = sorted(p for p in PACKAGE.rglob("*.py"))


def _upward_imports(path: Path, text: str | None = None) -> list[str]:
    room = _room(path)
    return [
        f"{names} from {target}"
        for target, names in _imports(path, text)
        if target not in LAYERS or LAYERS[target] > LAYERS[room]
    ]


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_flow_one_way(path):
    assert _upward_imports(path) == [], f"{path.relative_to(PACKAGE)} imports from further down the flow"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_private_name_crosses_a_module(path):
    for target, names in _imports(path):
        private = [n for n in names if n.startswith("_")]
        assert not private, f"{path.relative_to(PACKAGE)} imports private {private} from {target}"


def test_the_layer_check_catches_an_upward_import():
    module = PACKAGE / "dynamics" / "jumpbot.py"
    assert _upward_imports(module, "from ..description import load_description\n") == []
    assert _upward_imports(module, "from ..simulation.result import Event\n") == ["['Event'] from simulation"]
    assert _upward_imports(PACKAGE / "planning" / "target.py", "from ..control import JointPD\n")


@pytest.mark.parametrize("old", sorted(MOVED_MODULES))
def test_old_import_paths_warn_and_give_the_new_objects(old):
    sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    assert any(issubclass(w.category, DeprecationWarning) and old in str(w.message) for w in caught)
    new = importlib.import_module(MOVED_MODULES[old])
    assert module.__all__, old
    for name in module.__all__:
        assert getattr(module, name) is getattr(new, name), f"{old}.{name}"


def test_readme_names_still_import_from_the_old_places():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from jumpbot_pin.trajectory import JumpTarget, plan_push_off
        from jumpbot_pin.viewer import JumpViewer, record_html
    assert JumpTarget is jumpbot_pin.JumpTarget and plan_push_off is jumpbot_pin.plan_push_off
    assert JumpViewer.__name__ == "JumpViewer" and callable(record_html)
