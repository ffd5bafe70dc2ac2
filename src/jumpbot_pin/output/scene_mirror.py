"""A copy of the MeshCat scene kept in this process, and the self-contained HTML page made from it.

Every drawing command the viewer sends is recorded here as well, as the MeshCat server keeps it: a tree
of nodes, each with its object, properties, transform and animation (as packed msgpack bytes). The page
embeds MeshCat's viewer script and replays those commands, so it works offline and needs no server.
"""

from __future__ import annotations

import base64
from pathlib import Path

from ..errors import ViewerError
from .meshcat_lib import meshcat

__all__ = ["SceneMirror", "SceneNode"]


class SceneNode:
    """One node of the mirrored scene tree: the last command of each kind that reached it."""

    __slots__ = ("children", "object", "properties", "transform", "animation")

    def __init__(self) -> None:
        self.children: dict[str, SceneNode] = {}
        self.object: bytes | None = None
        self.properties: list[bytes] = []
        self.transform: bytes | None = None
        self.animation: bytes | None = None

    def find(self, path: list[str]) -> SceneNode:
        """The node at ``path`` (names from this node down), created with its parents if missing."""
        node = self
        for name in path:
            node = node.children.setdefault(name, SceneNode())
        return node

    def walk(self):
        """Yield this node, then every node below it, parents before children."""
        yield self
        for child in self.children.values():
            yield from child.walk()


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
function jumpbotCommand(b64) {{
  var s = atob(b64), a = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(a);
}}
{commands}
</script>
</body>
</html>
"""


class SceneMirror:
    """A copy of the scene held in this process, as the MeshCat server keeps it, that renders to one page.

    The page applies its commands synchronously in a fixed order (objects, properties and transforms
    from the root down, the animation last), so it needs no server and its state right after loading
    is known — which a screenshot relies on.
    """

    def __init__(self) -> None:
        self.tree = SceneNode()

    def record(self, kind: str, path: str, packed: bytes) -> None:
        """Apply one command of type ``kind`` at ``path`` ("/meshcat/jumpbot/..."); ``packed``: its bytes.

        ``kind`` is ``set_object``, ``set_transform``, ``set_property``, ``set_animation`` or ``delete``.
        """
        names = [name for name in path.split("/") if name]
        if kind == "delete":
            if not names:
                self.tree = SceneNode()
                return
            parent = self.tree.find(names[:-1])
            parent.children.pop(names[-1], None)
            return
        node = self.tree.find(names)
        if kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def html(self, title: str = "jumpbot") -> str:
        """The scene as one self-contained HTML page (MeshCat's script embedded)."""
        lines, animations = [], []
        for node in self.tree.walk():
            blobs = [node.object, *node.properties, node.transform]
            lines.extend(_command_line(blob) for blob in blobs if blob is not None)
            if node.animation is not None:
                animations.append(_command_line(node.animation))
        return _PAGE.format(title=title, viewer_js=_viewer_js(), commands="\n".join(lines + animations))


def _command_line(packed: bytes) -> str:
    return f'jumpbotCommand("{base64.b64encode(packed).decode("ascii")}");'


def _viewer_js() -> str:
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ViewerError(f"cannot read MeshCat's viewer script {path} ({exc})") from exc
