"""The benchmark robot: a planar serial chain of n revolute links, the same for every modelling tool.

The chain hangs from a fixed base at the world origin and moves in the x-z plane (gravity −z, 9.81 m/s²).
Every joint turns about −y, so a positive angle is counter-clockwise when the plane is drawn with x to the
right and z up (the project's convention for ``plane=(0, 2)``). At q = 0 every link points along +x.

Link i (i = 1..n) is a uniform rod: mass m, length l, COG at c = l/2 from its joint, radius r; inertia
about its COG I_yy = I_zz = m (3 r² + l²)/12 (the planar one), I_xx = m r²/2. Joint i+1 sits at the far end
of link i. The same :class:`ChainParameters` feed the URDF (this project, bare Pinocchio), the MJCF
(MuJoCo), the textbook recursive Newton–Euler and the symbolic model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = [
    "ChainParameters",
    "DEFAULT_CHAIN",
    "chain_urdf",
    "chain_mjcf",
    "chain_model",
    "random_state",
]


@dataclass(frozen=True)
class ChainParameters:
    """Physical parameters of every link of the chain (SI units).

    Attributes:
        mass: link mass, kg.
        length: link length (joint to joint), m.
        com: distance from a link's joint to its COG along the link, m.
        radius: rod radius, m (gives the small inertia about the rod's own axis).
        gravity: magnitude of gravity along −z, m/s².
    """

    mass: float = 1.0
    length: float = 0.3
    com: float = 0.15
    radius: float = 0.01
    gravity: float = 9.81

    @property
    def inertia_planar(self) -> float:
        """Rod inertia about the COG, about the joint axis (y): m (3 r² + l²)/12, kg m²."""
        return self.mass * (3.0 * self.radius**2 + self.length**2) / 12.0

    @property
    def inertia_axial(self) -> float:
        """Rod inertia about its own axis (x): m r²/2, kg m²."""
        return self.mass * self.radius**2 / 2.0


DEFAULT_CHAIN = ChainParameters()


def _check_n(n: int) -> int:
    if not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"the chain needs a positive integer number of links, got {n!r}")
    return int(n)


def chain_urdf(n: int, params: ChainParameters = DEFAULT_CHAIN) -> str:
    """URDF text of the n-link chain: links ``base``, ``link_1``..``link_n``; joints ``joint_1``..``joint_n``.

    Joints are ``revolute`` (limits ±10π, so they never bind) about (0, −1, 0).
    """
    n = _check_n(n)
    p = params
    iy, ix = p.inertia_planar, p.inertia_axial
    parts = ['<?xml version="1.0"?>', f'<robot name="planar_chain_{n}">', '  <link name="base"/>']
    for i in range(1, n + 1):
        parent = "base" if i == 1 else f"link_{i - 1}"
        x0 = 0.0 if i == 1 else p.length
        limit = 10.0 * math.pi
        parts += [
            f'  <link name="link_{i}">',
            "    <inertial>",
            f'      <origin xyz="{p.com!r} 0 0" rpy="0 0 0"/>',
            f'      <mass value="{p.mass!r}"/>',
            f'      <inertia ixx="{ix!r}" ixy="0" ixz="0" iyy="{iy!r}" iyz="0" izz="{iy!r}"/>',
            "    </inertial>",
            "  </link>",
            f'  <joint name="joint_{i}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link_{i}"/>',
            f'    <origin xyz="{x0!r} 0 0" rpy="0 0 0"/>',
            '    <axis xyz="0 -1 0"/>',
            f'    <limit lower="{-limit!r}" upper="{limit!r}" effort="1000" velocity="1000"/>',
            "  </joint>",
        ]
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def chain_mjcf(n: int, params: ChainParameters = DEFAULT_CHAIN) -> str:
    """MJCF text of the same n-link chain for MuJoCo: hinge joints about −y, no limits, damping,
    armature, contacts or actuators; gravity (0, 0, −g)."""
    n = _check_n(n)
    p = params
    iy, ix = p.inertia_planar, p.inertia_axial
    body = ""
    for i in range(n, 0, -1):
        x0 = 0.0 if i == 1 else p.length
        body = (
            f'<body name="link_{i}" pos="{x0!r} 0 0">'
            f'<joint name="joint_{i}" type="hinge" axis="0 -1 0" limited="false" damping="0" armature="0"/>'
            f'<inertial pos="{p.com!r} 0 0" mass="{p.mass!r}" diaginertia="{ix!r} {iy!r} {iy!r}"/>'
            f"{body}</body>"
        )
    return (
        f'<mujoco model="planar_chain_{n}">'
        f'<option gravity="0 0 {-p.gravity!r}" timestep="0.001"><flag contact="disable"/></option>'
        f"<worldbody>{body}</worldbody></mujoco>"
    )


def chain_model(n: int, params: ChainParameters = DEFAULT_CHAIN) -> pin.Model:
    """Pinocchio model of the n-link chain, built from :func:`chain_urdf` (gravity (0, 0, −g))."""
    model = pin.buildModelFromXML(chain_urdf(n, params))
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity]), np.zeros(3))
    return model


def random_state(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random state (q rad, q̇ rad/s, q̈ or τ) of an n-link chain, each (n,), entries in [−π, π]."""
    return tuple(rng.uniform(-np.pi, np.pi, n) for _ in range(3))
