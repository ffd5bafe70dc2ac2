"""Pinocchio's model of a checked description, and the proof that it is the model that was checked.

:func:`build_model` parses the description's own text with ``pin.buildModelFromXML`` (the parser's messages
are captured, not printed) and then holds the built model against the checked description:

- every link is a frame of the model;
- each body of the model (a moving joint and the links fixed to its child) has the mass, COG and rotational
  inertia of its links, summed from the description (parallel-axis theorem, in the joint frame);
- each joint's placement is its URDF origin, composed with the fixed joints above it;
- H(q) at the neutral pose is positive definite (links without ``<inertial>`` are massless frames; a chain
  whose moving bodies carry no inertia cannot be simulated).

Any difference raises :class:`~jumpbot_pin.errors.DescriptionError` naming the link or joint.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pinocchio as pin

from ..errors import DescriptionError
from .urdf import RobotDescription

__all__ = ["build_model", "check_built_model"]

#: Relative tolerance of the cross-check (the parser reads the same decimal text; only round-off differs).
_RTOL = 1e-9


def build_model(description: RobotDescription) -> pin.Model:
    """The ``pin.Model`` of ``description.xml``, cross-checked against ``description``.

    Raises:
        DescriptionError: Pinocchio cannot build it (with the parser's first error line), or what it built
            differs from what was checked.
    """
    model = _build_quietly(description)
    check_built_model(description, model)
    return model


def _build_quietly(description: RobotDescription) -> pin.Model:
    """``pin.buildModelFromXML`` with the parser's stderr (file descriptor 2) captured."""
    with tempfile.TemporaryFile(mode="w+b") as capture:
        saved = os.dup(2)
        try:
            os.dup2(capture.fileno(), 2)
            try:
                return pin.buildModelFromXML(description.xml)
            except Exception as exc:  # Pinocchio raises RuntimeError / ValueError
                error = exc
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        capture.seek(0)
        noise = capture.read().decode("utf-8", "replace")
    lines = [line.strip() for line in noise.splitlines() if line.strip().startswith("Error:")]
    reason = lines[0].removeprefix("Error:").strip() if lines else str(error)
    raise DescriptionError(description.source, f"Pinocchio cannot build the model ({reason})")


def _bodies(description: RobotDescription) -> dict[str, tuple[str, np.ndarray]]:
    """Link → (its body: the moving joint above it, or "universe"; (4, 4) link frame in that joint frame)."""
    by_child = {joint.child: joint for joint in description.joints.values()}
    out: dict[str, tuple[str, np.ndarray]] = {}

    def body_of(link: str) -> tuple[str, np.ndarray]:
        if link not in out:
            joint = by_child.get(link)
            if joint is None:
                out[link] = ("universe", np.eye(4))
            elif joint.type != "fixed":
                out[link] = (joint.name, np.eye(4))
            else:
                body, placement = body_of(joint.parent)
                out[link] = (body, placement @ joint.origin)
        return out[link]

    for link in description.links:
        body_of(link)
    return out


def _expected_inertias(
    description: RobotDescription, bodies
) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """Body → (mass kg, COG (3,) m, inertia about the COG (3, 3) kg m²) in the body's joint frame."""
    parts: dict[str, list[tuple[float, np.ndarray, np.ndarray]]] = {}
    for link, inertial in description.inertials.items():
        body, placement = bodies[link]
        rotation, offset = placement[:3, :3], placement[:3, 3]
        com = rotation @ inertial.com + offset
        parts.setdefault(body, []).append((inertial.mass, com, rotation @ inertial.inertia @ rotation.T))
    out = {}
    for body, items in parts.items():
        mass = sum(m for m, _, _ in items)
        com = sum(m * c for m, c, _ in items) / mass
        inertia = np.zeros((3, 3))
        for m, c, rot_inertia in items:
            d = c - com
            inertia += rot_inertia + m * (d @ d * np.eye(3) - np.outer(d, d))
        out[body] = (mass, com, inertia)
    return out


def _differs(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return not np.allclose(a, b, rtol=_RTOL, atol=_RTOL * max(1.0, float(np.max(np.abs(b)))))


def check_built_model(description: RobotDescription, model: pin.Model) -> None:
    """Raise DescriptionError where ``model`` is not the checked ``description`` (see the module's text)."""
    for link in description.links:
        if not model.existFrame(link):
            raise DescriptionError(link, "the built model has no frame for this link")
    bodies = _bodies(description)
    expected = _expected_inertias(description, bodies)
    for jid in range(model.njoints):
        name = model.names[jid]
        mass, com, inertia = expected.get(name, (0.0, np.zeros(3), np.zeros((3, 3))))
        built = model.inertias[jid]
        if _differs(built.mass, mass) or (
            mass > 0 and (_differs(built.lever, com) or _differs(built.inertia, inertia))
        ):
            link = next((k for k, (b, _) in bodies.items() if b == name and k in description.inertials), name)
            raise DescriptionError(
                link,
                f"Pinocchio built mass {built.mass:.6g} kg where the description has {mass:.6g} kg "
                "(or another COG or inertia)",
            )
        if name == "universe":
            continue
        joint = description.joints[name]
        parent_body, parent_placement = bodies[joint.parent]
        if _differs(model.jointPlacements[jid].homogeneous, parent_placement @ joint.origin):
            raise DescriptionError(name, "Pinocchio placed this joint elsewhere than its URDF origin")
        if model.parents[jid] != (0 if parent_body == "universe" else model.getJointId(parent_body)):
            raise DescriptionError(
                name, f"Pinocchio attached this joint to another body than '{joint.parent}'"
            )
    _check_inertia_matrix(description, model)


def _check_inertia_matrix(description: RobotDescription, model: pin.Model) -> None:
    """H at the neutral pose must be positive definite; name the first joint that carries no inertia."""
    if description.total_mass <= 0.0:
        raise DescriptionError(description.source, "no link has mass: the robot needs <inertial> elements")
    if model.nv == 0:
        return
    H = pin.crba(model, model.createData(), pin.neutral(model))
    H = np.triu(H) + np.triu(H, 1).T
    scale = float(np.max(np.abs(np.diag(H)))) or 1.0
    for k in range(model.nv):
        block = H[: k + 1, : k + 1]
        if np.linalg.eigvalsh(block)[0] <= 1e-12 * scale:
            joint = next(
                model.names[j]
                for j in range(1, model.njoints)
                if model.idx_vs[j] <= k < model.idx_vs[j] + model.nvs[j]
            )
            raise DescriptionError(
                joint, "moves nothing with mass or inertia (H is singular): give its links <inertial> data"
            )
