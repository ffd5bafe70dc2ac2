"""A held-out MuJoCo model of the robot on its foot tip (the paper's 4-DOF ground model), for cross-checks.

Built from Tab. 1 of Omrcen et al. ("Human-inspired jumping robot - development and control of dynamic
model") directly, NOT from robot/jumpbot.urdf: the numbers below are transcribed from the paper's table,
the chain is laid out by hand in MJCF. Nothing in this file reads the URDF or the jumpbot_pin model.

Layout (the repository's convention, docs/conventions.md; the paper does not define its COG frame):

- World x forward, z up, y to the robot's left; the robot moves in the x-z plane.
- Angles counter-clockwise seen from the robot's right side (x to the right, z up): every hinge turns
  about -y. The foot tip is a hinge fixed to the world at the origin (q3), then ankle (q4), knee (q5) and
  hip (q6), q = (q3, q4, q5, q6).
- At q = 0 every link points straight up from the tip; MJCF body frames are then aligned with the world,
  each joint sits a link length above the previous one.
- Tab. 1's COG pair (a, b) is (along the link from its proximal joint, across it) where "across" is the
  link axis turned 90 deg counter-clockwise in the side view; at q = 0 the link axis is +z and "across" is
  -x, so the COG sits at world (x, z) = (-b, a) relative to the link's proximal joint.
- Tab. 1's inertia is the in-plane moment about the COG (axis y). The two out-of-plane moments do not
  enter planar motion (the angular velocity stays along a principal axis); they are set to 0.7 of it.

No joint limits, no contacts, no damping, no armature. Integration: MuJoCo's RK4 on fixed steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["TABLE_1", "LINKS", "Link", "PivotRobot", "PivotRun", "mjcf"]


@dataclass(frozen=True)
class Link:
    """One row of Tab. 1 in SI units."""

    mass: float  # kg
    length: float  # m, joint to joint (the foot: tip to ankle; the trunk: hip to top)
    cog: tuple[float, float]  # m, (along the link, across it)
    inertia: float  # kg m², about the COG, in the plane


def _row(mass_kg: float, length_mm: float, cog_mm: tuple[float, float], inertia_kg_mm2: float) -> Link:
    return Link(mass_kg, length_mm * 1e-3, (cog_mm[0] * 1e-3, cog_mm[1] * 1e-3), inertia_kg_mm2 * 1e-6)


#: Tab. 1 "Properties of the robot links": mass/kg, length/mm, pos. of COG/mm, inertia/kg mm².
TABLE_1 = {
    "foot": _row(0.399, 93.5, (70.7, -3.4), 1057.0),
    "shank": _row(0.963, 255.0, (127.8, 10.5), 7487.0),
    "thigh": _row(1.033, 254.0, (119.2, -12.0), 7440.0),
    "trunk": _row(2.031, 370.0, (186.4, -12.0), 20366.0),
}
#: The chain from the foot tip upwards; the joint below each link.
LINKS = ("foot", "shank", "thigh", "trunk")
JOINTS = ("toe", "ankle", "knee", "hip")

OUT_OF_PLANE = 0.7  # ixx = izz = 0.7 iyy: positive, meets the triangle inequality, no effect in the plane


def mjcf(gravity: float, timestep: float = 1e-4) -> str:
    """The MJCF text of the pinned robot (see the module docstring), gravity ``gravity`` m/s² along -z."""
    body_xml = ""
    for depth, (link, joint) in reversed(list(enumerate(zip(LINKS, JOINTS, strict=True)))):
        row = TABLE_1[link]
        below = 0.0 if depth == 0 else TABLE_1[LINKS[depth - 1]].length
        a, b = row.cog
        i = row.inertia
        body_xml = (
            f'<body name="{link}" pos="0 0 {below!r}">'
            f'<joint name="{joint}" type="hinge" axis="0 -1 0" pos="0 0 0" limited="false"/>'
            f'<inertial pos="{-b!r} 0 {a!r}" mass="{row.mass!r}" '
            f'diaginertia="{OUT_OF_PLANE * i!r} {i!r} {OUT_OF_PLANE * i!r}"/>'
            f"{body_xml}</body>"
        )
    return (
        '<mujoco model="jumpbot_pivot_tab1">'
        '<compiler angle="radian" inertiafromgeom="false" autolimits="false"/>'
        f'<option timestep="{timestep!r}" gravity="0 0 {-gravity!r}" integrator="RK4">'
        '<flag contact="disable" frictionloss="disable" energy="enable"/></option>'
        f"<worldbody>{body_xml}</worldbody></mujoco>"
    )


@dataclass(frozen=True)
class PivotRun:
    """A MuJoCo integration sampled at given times.

    Attributes:
        t: (N,) s.
        q: (N, 4) q3..q6, rad.
        v: (N, 4) rad/s.
        acc: (N, 4) rad/s², the forward dynamics at each sample.
        force: (N, 2) the world's force on the foot at the pivot (x, z), N, from mj_rnePostConstraint.
        energy: (N,) kinetic + potential energy (potential zero at z = 0), J.
        newton_force: (N, 2) the same by Newton from the links' motion, Σ m_i (a_i + g e_z), N.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    force: np.ndarray
    energy: np.ndarray
    newton_force: np.ndarray


class PivotRobot:
    """The MuJoCo model of :func:`mjcf` with its own data; dynamics terms and a fixed-step RK4 run."""

    def __init__(self, gravity: float, timestep: float = 1e-4) -> None:
        self.gravity = float(gravity)
        self.model = mujoco.MjModel.from_xml_string(mjcf(self.gravity, timestep))
        self.data = mujoco.MjData(self.model)
        self.foot = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "foot")
        self.mass = float(self.model.body_subtreemass[self.foot])

    def _set(self, q, v=None, tau=None) -> None:
        d = self.data
        d.qpos[:] = q
        d.qvel[:] = 0.0 if v is None else v
        d.qfrc_applied[:] = 0.0
        if tau is not None:
            d.qfrc_applied[1:] = tau
        d.ctrl[:] = 0.0

    def mass_matrix(self, q) -> np.ndarray:
        """H(q) (4, 4)."""
        self._set(q)
        mujoco.mj_forward(self.model, self.data)
        H = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, H)
        return H

    def bias(self, q, v) -> np.ndarray:
        """C(q, q̇) + g(q) (4,), MuJoCo's qfrc_bias."""
        self._set(q, v)
        mujoco.mj_forward(self.model, self.data)
        return self.data.qfrc_bias.copy()

    def gravity_vector(self, q) -> np.ndarray:
        """g(q) (4,)."""
        return self.bias(q, np.zeros(self.model.nv))

    def com(self, q) -> np.ndarray:
        """World (x, z) of the COG, m."""
        self._set(q)
        mujoco.mj_forward(self.model, self.data)
        return self.data.subtree_com[self.foot][[0, 2]].copy()

    def energy(self, q, v) -> float:
        """Kinetic + potential energy, J (potential zero at z = 0)."""
        self._set(q, v)
        mujoco.mj_forward(self.model, self.data)
        return float(self.data.energy.sum())

    def _sample(self) -> tuple[np.ndarray, np.ndarray]:
        """(q̈ (4,), pivot force (2,)) at the data's state (forward dynamics, then the body forces)."""
        mujoco.mj_forward(self.model, self.data)
        mujoco.mj_rnePostConstraint(self.model, self.data)
        # cfrc_int: [torque, force] the parent exerts on the body; its force part is the same at any point
        return self.data.qacc.copy(), self.data.cfrc_int[self.foot][3:6][[0, 2]].copy()

    def forward(self, q, v, tau=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """(q̈ (4,), the world's force on the foot at the pivot (x, z) N) under joint torques ``tau`` (3,)."""
        self._set(q, v, tau)
        return self._sample()

    def poses(self, q) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """{link: (proximal joint (x, z), COG (x, z), distal end (x, z))}, world, m."""
        self._set(q)
        mujoco.mj_forward(self.model, self.data)
        out = {}
        for link in LINKS:
            body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, link)
            origin = self.data.xpos[body]
            axis = self.data.xmat[body].reshape(3, 3)[:, 2]  # the link's axis: body z (up at q = 0)
            distal = origin + TABLE_1[link].length * axis
            out[link] = (origin[[0, 2]].copy(), self.data.xipos[body][[0, 2]].copy(), distal[[0, 2]])
        return out

    def newton_force(self, q, v, acc) -> np.ndarray:
        """Σ m_i (a_i + g e_z) over the links: a_i = J_i q̈ + J̇_i q̇ at each COG (mj_jac, mj_jacDot), N."""
        self._set(q, v)
        mujoco.mj_forward(self.model, self.data)
        nv = self.model.nv
        total = np.zeros(3)
        for body in range(1, self.model.nbody):
            point = self.data.xipos[body].copy()
            jac, jac_dot = np.zeros((3, nv)), np.zeros((3, nv))
            mujoco.mj_jac(self.model, self.data, jac, None, point, body)
            mujoco.mj_jacDot(self.model, self.data, jac_dot, None, point, body)
            total += self.model.body_mass[body] * (jac @ acc + jac_dot @ np.asarray(v))
        return total[[0, 2]] + self.mass * np.array([0.0, self.gravity])

    def run(self, q0, v0, times, tau=(0.0, 0.0, 0.0), max_step: float = 1e-4) -> PivotRun:
        """Integrate from (q0, v0) at t = times[0] under constant joint torques ``tau`` (ankle, knee, hip).

        MuJoCo's RK4 (mj_step), on each interval between samples with the fewest equal steps ≤ ``max_step``
        that land on the sample exactly.
        """
        times = np.asarray(times, dtype=float)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self._set(q0, v0, tau)
        tau_full = d.qfrc_applied.copy()
        qs, vs, accs, forces, energies, newton = [], [], [], [], [], []

        def record() -> None:
            acc, force = self._sample()
            qs.append(d.qpos.copy())
            vs.append(d.qvel.copy())
            accs.append(acc)
            forces.append(force)
            energies.append(float(d.energy.sum()))

        if np.any(np.diff(times) <= 0.0):
            raise ValueError("the sample times must increase")
        timestep = m.opt.timestep
        record()
        try:
            for t0, t1 in zip(times[:-1], times[1:], strict=True):
                n = max(1, int(np.ceil((t1 - t0) / max_step - 1e-9)))
                m.opt.timestep = (t1 - t0) / n
                for _ in range(n):
                    d.qfrc_applied[:] = tau_full
                    mujoco.mj_step(m, d)
                record()
        finally:
            m.opt.timestep = timestep
        for q, v, acc in zip(qs, vs, accs, strict=True):
            newton.append(self.newton_force(q, v, acc))
        return PivotRun(times, *(np.array(x) for x in (qs, vs, accs, forces, energies, newton)))
