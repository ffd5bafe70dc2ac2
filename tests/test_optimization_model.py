"""The optimiser's CasADi model of the robot against Pinocchio's own algorithms, for both actuator kinds.

At 20 seeded random states (joints within the URDF limits, foot angle q3 in [0, 1.2] rad, |q̇| ≤ 10,
|q̈| ≤ 100, |u| ≤ 20 N m), for the ideal robot and the RE 40 one (rotor armature on the driven joints):

- ``SymbolicRobot``: rnea vs ``pin.rnea``; mass_matrix vs ``pin.crba`` (symmetrized); bias vs
  ``pin.nonLinearEffects``; com / com_velocity vs ``pin.centerOfMass``; momentum vs the angular part of
  ``pin.computeCentroidalMomentum`` about the plane normal (0, −1, 0); heel vs ``FloorContacts.heel`` and the
  "heel" frame; points vs the heights of the frames of ``CLEARANCE_POINTS``.
- ``PhaseDynamics``: air_rhs vs ``pin.aba``; ground_rhs vs ``pin.aba`` on the 4-DOF ground model and
  ground_force vs ``Jumpbot.ground_reaction`` (``pin.forwardDynamics`` with the tip rows); flat_rhs and
  flat_force vs ``pin.forwardDynamics`` with the flat foot's three rows (tip x, tip z, heel z: Pinocchio's
  frame Jacobians and drifts); flat_impact vs ``pin.impulseDynamics`` on the same rows; heel_velocity vs the
  heel frame's velocity; step(phase, 2) of every phase vs a NumPy RK4 of the Pinocchio references.
- Derivatives: the CasADi Jacobian of air_rhs's accelerations w.r.t. (q, q̇, u) vs
  ``pin.computeABADerivatives`` and central differences of ``pin.aba``; the CasADi Jacobian of
  step("flight", 1) vs central differences of the same function and vs the chain rule through the RK4
  stages with ``pin.computeABADerivatives`` (differences: a five-point stencil, see ``FD_STEP``).
- The pinned binaries: CASADI_VERSION == casadi.__version__ == "3.8.2" and IPOPT (MUMPS) solves a
  constrained Rosenbrock problem to its KKT point.

Errors are norm-wise relative, max|model − reference| / max|reference| per state; the worst state is
reported on failure. ``pytest -s`` prints the worst error measured for each check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from support.contacts import flat_block_rows, impulse_dynamics, point_rows, symmetric
from support.rk4 import rk4

import jumpbot_pin
from jumpbot_pin.dynamics.foot_contact import FloorContacts

casadi = pytest.importorskip("casadi")
from jumpbot_pin.optimization.casadi_import import CASADI_VERSION, ca  # noqa: E402
from jumpbot_pin.optimization.phase_dynamics import PhaseDynamics  # noqa: E402
from jumpbot_pin.optimization.symbolic import symbolic_robot  # noqa: E402

KINDS = ("ideal", "re40")
N_STATES = 20
SEED = 20261217
NORMAL = np.array([0.0, -1.0, 0.0])  # the plane's normal: the axis of the model's angular momentum
POINT_FRAMES = ("heel", "ankle_point", "knee_point", "hip_point", "trunk_top")
H_STEP = 0.005  # s, the RK4 step of the step() checks: the longest the problem's settings advise
#: step of the five-point central differences, in the units of (q, q̇, u). The model's flight accelerations
#: carry round-off of ~1e-11 relative (CasADi's symbolic solve; accelerations reach 2e4 rad/s² here), so a
#: 1e-6 step would measure that noise (~1e-3), not the Jacobian; at 3e-3 the stencil's truncation is ~1e-9.
FD_STEP = 3e-3
LWA = pin.LOCAL_WORLD_ALIGNED
XZ = [0, 2]

#: check name → worst relative error measured (printed at the end with ``pytest -s``)
MEASURED: dict[str, float] = {}


# -- helpers ----------------------------------------------------------------------------------------
def num(value) -> np.ndarray:
    """A CasADi DM (or a float) as a NumPy array, columns flattened."""
    out = np.array(value, dtype=float)
    return out.ravel() if out.ndim == 2 and 1 in out.shape else out


def assert_relative(what: str, model, reference, rtol: float) -> None:
    """Per state (first axis): max|model − reference| / max|reference| ≤ rtol, the worst state reported."""
    model = np.asarray(model, dtype=float).reshape(len(model), -1)
    reference = np.asarray(reference, dtype=float).reshape(len(reference), -1)
    assert model.shape == reference.shape, f"{what}: shape {model.shape} != {reference.shape}"
    errors = np.abs(model - reference).max(axis=1) / np.maximum(np.abs(reference).max(axis=1), 1e-300)
    k = int(np.argmax(errors))
    MEASURED[what] = max(MEASURED.get(what, 0.0), float(errors[k]))
    assert errors[k] <= rtol, (
        f"{what}: relative error {errors[k]:.3e} > {rtol:.0e} at state {k}\n"
        f"  model     {model[k]}\n  reference {reference[k]}"
    )


def torque(u: np.ndarray) -> np.ndarray:
    """Generalized force (6,) of the motor torques u (3,) on the driven joints q4..q6."""
    return np.r_[0.0, 0.0, 0.0, u]


def held_foot_rows(model: pin.Model, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(J (3, 6), γ (3,)) of a flat foot held on the floor, tip x, tip z, heel z: Pinocchio's frame rows."""
    rows = point_rows(model, model.createData(), q, v)
    (jt, gt), (jh, gh) = rows["tip"], rows["heel"]
    return np.vstack((jt, jh[1])), np.r_[gt, gh[1]]


def central_jacobian(fun, z: np.ndarray, step: float = FD_STEP) -> np.ndarray:
    """Five-point central-difference Jacobian (m, n) of fun: R^n → R^m at z (error O(step⁴))."""
    columns = []
    for k in range(z.size):
        e = np.zeros_like(z)
        e[k] = step
        columns.append((8 * (fun(z + e) - fun(z - e)) - (fun(z + 2 * e) - fun(z - 2 * e))) / (12 * step))
    return np.stack(columns, axis=-1)


def flight_step_jacobian(model: pin.Model, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """∂x⁺/∂(x, u) (12, 15) of one RK4 step of the flight by the chain rule through its four stages, each
    stage's ∂ẋ/∂(x, u) from ``pin.computeABADerivatives``."""
    data = model.createData()
    dz_x, dz_u = np.hstack((np.eye(12), np.zeros((12, 3)))), np.hstack((np.zeros((3, 12)), np.eye(3)))

    def rate(y, dy):  # (ẋ (12,), dẋ/dz (12, 15)) at y with dy = dy/dz
        ddq_dq, ddq_dv, minv = pin.computeABADerivatives(model, data, y[:6], y[6:], torque(u))
        acc = np.array(data.ddq)
        a_x = np.vstack((np.hstack((np.zeros((6, 6)), np.eye(6))), np.hstack((ddq_dq, ddq_dv))))
        b_u = np.vstack((np.zeros((6, 3)), np.array(minv)[:, 3:]))
        return np.r_[y[6:], acc], a_x @ dy + b_u @ dz_u

    k1, d1 = rate(x, dz_x)
    k2, d2 = rate(x + 0.5 * h * k1, dz_x + 0.5 * h * d1)
    k3, d3 = rate(x + 0.5 * h * k2, dz_x + 0.5 * h * d2)
    _, d4 = rate(x + h * k3, dz_x + h * d3)
    return dz_x + h / 6.0 * (d1 + 2 * d2 + 2 * d3 + d4)


def casadi_jacobian(fun, sizes: tuple[int, ...], wrt: tuple[int, ...], output=slice(None)):
    """A CasADi Function: the Jacobian of ``fun``'s output (rows ``output``) w.r.t. the arguments ``wrt``."""
    args = [ca.SX.sym(f"a{i}", n) for i, n in enumerate(sizes)]
    out = fun(*args)[output]
    return ca.Function("jacobian_of", args, [ca.jacobian(out, ca.vertcat(*(args[i] for i in wrt)))])


# -- the robot, its CasADi model and the random states -----------------------------------------------
@dataclass(frozen=True)
class Case:
    kind: str
    robot: jumpbot_pin.Jumpbot
    phases: PhaseDynamics
    floor: FloorContacts
    q: np.ndarray  # (N, 6) air coordinates
    v: np.ndarray  # (N, 6)
    a: np.ndarray  # (N, 6) accelerations for the inverse dynamics
    u: np.ndarray  # (N, 3) motor torques

    @property
    def model(self) -> pin.Model:
        return self.robot.air.model

    @property
    def sym(self):
        return self.phases.robot

    def flat_q(self, k: int) -> np.ndarray:
        """State k's joints with the foot flat on the floor: (x, 0, flat angle, q4..q6)."""
        return np.r_[self.q[k, 0], 0.0, self.floor.flat_angle, self.q[k, 3:]]

    def flat_v(self, k: int) -> np.ndarray:
        """State k's joint rates with the foot at rest."""
        return np.r_[0.0, 0.0, 0.0, self.v[k, 3:]]


@pytest.fixture(scope="module", params=KINDS)
def case(request) -> Case:
    robot = jumpbot_pin.load(actuators=request.param)
    rng = np.random.default_rng(SEED)
    lower, upper = robot.air.limits.lower, robot.air.limits.upper
    q = np.column_stack(
        (
            rng.uniform(-1.0, 1.0, (N_STATES, 2)),
            rng.uniform(0.0, 1.2, N_STATES),
            rng.uniform(lower[3:], upper[3:], (N_STATES, 3)),
        )
    )
    return Case(
        kind=request.param,
        robot=robot,
        phases=PhaseDynamics(symbolic_robot(robot.air.model)),
        floor=FloorContacts(robot.air.model, 0.8),
        q=q,
        v=rng.uniform(-10.0, 10.0, (N_STATES, 6)),
        a=rng.uniform(-100.0, 100.0, (N_STATES, 6)),
        u=rng.uniform(-20.0, 20.0, (N_STATES, 3)),
    )


@pytest.fixture(scope="module", autouse=True)
def report_measured():
    yield
    print("\nworst relative errors measured:")
    for what, error in sorted(MEASURED.items()):
        print(f"  {what:<45s} {error:.2e}")


def test_states_cover_the_requested_box(case):
    limits = case.robot.air.limits
    assert np.all(case.q[:, 3:] >= limits.lower[3:]) and np.all(case.q[:, 3:] <= limits.upper[3:])
    assert np.all((case.q[:, 2] >= 0.0) & (case.q[:, 2] <= 1.2))
    assert np.abs(case.v).max() <= 10.0 and np.abs(case.u).max() <= 20.0
    if case.kind == "re40":  # the armature is really there, so the two kinds test different models
        assert np.all(np.array(case.model.armature)[3:] > 0.0)


# -- 1. inverse dynamics, mass matrix, bias, flight ---------------------------------------------------
def test_rnea_mass_matrix_bias_match_pinocchio(case):
    model, data, sym = case.model, case.model.createData(), case.sym
    states = list(zip(case.q, case.v, case.a, strict=True))
    assert_relative(
        f"{case.kind}: rnea vs pin.rnea",
        [num(sym.rnea(q, v, a)) for q, v, a in states],
        [pin.rnea(model, data, q, v, a) for q, v, a in states],
        1e-9,
    )
    assert_relative(
        f"{case.kind}: mass_matrix vs pin.crba",
        [num(sym.mass_matrix(q)) for q in case.q],
        [symmetric(pin.crba(model, data, q)) for q in case.q],
        1e-9,
    )
    assert_relative(
        f"{case.kind}: bias vs pin.nonLinearEffects",
        [num(sym.bias(q, v)) for q, v, _ in states],
        [pin.nonLinearEffects(model, data, q, v) for q, v, _ in states],
        1e-9,
    )


def test_air_rhs_is_aba(case):
    model, data = case.model, case.model.createData()
    rhs = [num(case.phases.air_rhs(np.r_[q, v], u)) for q, v, u in zip(case.q, case.v, case.u, strict=True)]
    np.testing.assert_array_equal(np.array(rhs)[:, :6], case.v, err_msg="air_rhs: q̇ must be the state's")
    assert_relative(
        f"{case.kind}: air_rhs q̈ vs pin.aba",
        [r[6:] for r in rhs],
        [pin.aba(model, data, q, v, torque(u)) for q, v, u in zip(case.q, case.v, case.u, strict=True)],
        1e-9,
    )


# -- 2. push-off on the tip hinge ------------------------------------------------------------------------
def test_ground_rhs_is_aba_on_the_ground_model_and_ground_force_the_reaction(case):
    ground = case.robot.ground.model
    data = ground.createData()
    q4, v4 = case.q[:, 2:], case.v[:, 2:]
    states = list(zip(q4, v4, case.u, strict=True))
    rhs = np.array([num(case.phases.ground_rhs(np.r_[q, v], u)) for q, v, u in states])
    np.testing.assert_array_equal(rhs[:, :4], v4, err_msg="ground_rhs: q̇ must be the state's")
    assert_relative(
        f"{case.kind}: ground_rhs q̈ vs pin.aba (ground model)",
        rhs[:, 4:],
        [pin.aba(ground, data, q, v, np.r_[0.0, u]) for q, v, u in states],
        1e-9,
    )
    assert_relative(
        f"{case.kind}: ground_force vs ground_reaction",
        [num(case.phases.ground_force(np.r_[q, v], u)) for q, v, u in states],
        [case.robot.ground_reaction(q, v, u) for q, v, u in states],
        1e-9,
    )


# -- 3. and 4. the flat foot: held (forward dynamics) and struck (impact) ---------------------------------
def test_flat_rhs_and_flat_force_are_constrained_forward_dynamics(case):
    model, data, phases = case.model, case.model.createData(), case.phases
    model_acc, model_force, ref_acc, ref_force = [], [], [], []
    for k in range(N_STATES):
        q, v, u = case.flat_q(k), case.flat_v(k), case.u[k]
        assert abs(case.floor.heel(q)[1]) < 1e-12, "the flat state must have the heel on the floor"
        x, foot = np.r_[q[3:], v[3:]], q[:3]
        rhs = num(phases.flat_rhs(x, u, foot))
        np.testing.assert_array_equal(rhs[:3], v[3:], err_msg="flat_rhs: q̇ must be the state's")
        model_acc.append(rhs[3:])
        model_force.append(num(phases.flat_force(x, u, foot)))
        jac, drift = held_foot_rows(model, q, v)
        acc = pin.forwardDynamics(model, data, q, v, torque(u), jac, drift, 0.0)
        np.testing.assert_allclose(acc[:3], 0.0, atol=1e-9, err_msg="reference: the foot must stay held")
        ref_acc.append(acc[3:])
        ref_force.append(np.array(data.lambda_c))  # (Fx, Fz tip, Fz heel) of the floor on the robot
    assert_relative(f"{case.kind}: flat_rhs q̈ vs pin.forwardDynamics", model_acc, ref_acc, 1e-8)
    assert_relative(f"{case.kind}: flat_force vs pin.forwardDynamics λ", model_force, ref_force, 1e-8)


def test_flat_impact_is_impulse_dynamics_on_tip_x_tip_z_heel_z(case):
    model, data = case.model, case.model.createData()
    model_after, model_impulse, ref_after, ref_impulse = [], [], [], []
    for k in range(N_STATES):
        q, v_before = case.flat_q(k), case.v[k]
        after, impulse = case.phases.flat_impact(q, v_before)
        model_after.append(num(after))
        model_impulse.append(num(impulse))
        v_after, impulses = impulse_dynamics(model, data, q, v_before, flat_block_rows(model, data, q))
        np.testing.assert_allclose(v_after[:3], 0.0, atol=1e-9, err_msg="reference: the foot must stop")
        ref_after.append(v_after[3:])
        ref_impulse.append(impulses)
    assert_relative(f"{case.kind}: flat_impact q̇⁺ vs pin.impulseDynamics", model_after, ref_after, 1e-9)
    assert_relative(f"{case.kind}: flat_impact P vs pin.impulseDynamics", model_impulse, ref_impulse, 1e-9)


# -- 5. COG, momentum, heel and clearance points ------------------------------------------------------------
def test_com_com_velocity_and_momentum_match_pinocchio(case):
    model, data, sym = case.model, case.model.createData(), case.sym
    com, vcom, momentum = [], [], []
    for q, v in zip(case.q, case.v, strict=True):
        pin.centerOfMass(model, data, q, v)
        com.append(np.array(data.com[0])[XZ])
        vcom.append(np.array(data.vcom[0])[XZ])
        momentum.append(NORMAL @ pin.computeCentroidalMomentum(model, data, q, v).angular)
    states = list(zip(case.q, case.v, strict=True))
    assert_relative(f"{case.kind}: com vs pin.centerOfMass", [num(sym.com(q)) for q in case.q], com, 1e-9)
    assert_relative(
        f"{case.kind}: com_velocity vs pin.centerOfMass",
        [num(sym.com_velocity(q, v)) for q, v in states],
        vcom,
        1e-9,
    )
    assert_relative(
        f"{case.kind}: momentum vs pin.computeCentroidalMomentum",
        [num(sym.momentum(q, v)) for q, v in states],
        np.array(momentum)[:, None],
        1e-9,
    )
    assert sym.mass == pytest.approx(case.robot.mass, rel=1e-12)


def test_heel_and_points_match_the_frames(case):
    model, data, sym = case.model, case.model.createData(), case.sym
    frame_heights, heel_frame, heel_velocity = [], [], []
    for q, v in zip(case.q, case.v, strict=True):
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        frame_heights.append([data.oMf[model.getFrameId(name)].translation[2] for name in POINT_FRAMES])
        heel = model.getFrameId("heel")
        heel_frame.append(data.oMf[heel].translation[XZ])
        heel_velocity.append(pin.getFrameVelocity(model, data, heel, LWA).linear[XZ])
    heel_model = [num(sym.heel(q)) for q in case.q]
    assert_relative(
        f"{case.kind}: heel vs FloorContacts.heel", heel_model, [case.floor.heel(q) for q in case.q], 1e-9
    )
    assert_relative(f"{case.kind}: heel vs the heel frame", heel_model, heel_frame, 1e-9)
    assert_relative(
        f"{case.kind}: heel_velocity vs the heel frame",
        [num(case.phases.heel_velocity(q, v)) for q, v in zip(case.q, case.v, strict=True)],
        heel_velocity,
        1e-9,
    )
    assert_relative(
        f"{case.kind}: points vs frame heights", [num(sym.points(q)) for q in case.q], frame_heights, 1e-9
    )


# -- 6. derivatives and the RK4 steps --------------------------------------------------------------------
def test_air_rhs_jacobian_matches_aba_derivatives_and_finite_differences(case):
    model, data = case.model, case.model.createData()
    jac = casadi_jacobian(case.phases.air_rhs, (12, 3), wrt=(0, 1), output=slice(6, 12))
    blocks = {"q": slice(0, 6), "q̇": slice(6, 12), "u": slice(12, 15)}
    model_j, analytic, finite = [], [], []
    for q, v, u in zip(case.q, case.v, case.u, strict=True):
        model_j.append(num(jac(np.r_[q, v], u)))
        ddq_dq, ddq_dv, minv = pin.computeABADerivatives(model, data, q, v, torque(u))
        analytic.append(np.hstack((ddq_dq, ddq_dv, np.array(minv)[:, 3:])))

        def aba(z, q=q, v=v, u=u):  # z = (q, q̇, u) stacked
            return pin.aba(model, data, z[:6], z[6:12], torque(z[12:]))

        finite.append(central_jacobian(aba, np.r_[q, v, u]))
    model_j, analytic, finite = np.array(model_j), np.array(analytic), np.array(finite)
    for name, cols in blocks.items():
        assert_relative(
            f"{case.kind}: ∂q̈/∂{name} vs computeABADerivatives",
            model_j[:, :, cols],
            analytic[:, :, cols],
            1e-7,
        )
        assert_relative(
            f"{case.kind}: ∂q̈/∂{name} vs FD of pin.aba", model_j[:, :, cols], finite[:, :, cols], 1e-7
        )


def test_flight_step_jacobian_matches_finite_differences_and_the_chain_rule(case):
    step = case.phases.step("flight", 1)
    jac = casadi_jacobian(step, (12, 3, 1), wrt=(0, 1))
    model_j, finite, chained = [], [], []
    for q, v, u in zip(case.q, case.v, case.u, strict=True):
        model_j.append(num(jac(np.r_[q, v], u, H_STEP)))
        finite.append(central_jacobian(lambda z: num(step(z[:12], z[12:], H_STEP)), np.r_[q, v, u]))
        chained.append(flight_step_jacobian(case.model, np.r_[q, v], u, H_STEP))
    assert_relative(f"{case.kind}: ∂step(flight)/∂(x, u) vs FD of step", model_j, finite, 1e-6)
    assert_relative(f"{case.kind}: ∂step(flight)/∂(x, u) vs RK4 chain rule", model_j, chained, 1e-7)


def reference_rates(case: Case, u: np.ndarray, foot: np.ndarray) -> dict:
    """Phase → ẋ(x) by Pinocchio with the torques u held: the flight's ABA, the ground model's ABA, the
    forward dynamics with the flat foot held at ``foot`` (tip x, tip z, heel z rows)."""
    model, data = case.model, case.model.createData()
    ground, gdata = case.robot.ground.model, case.robot.ground.model.createData()

    def flight(y):
        return np.r_[y[6:], pin.aba(model, data, y[:6], y[6:], torque(u))]

    def push_off(y):
        return np.r_[y[4:], pin.aba(ground, gdata, y[:4], y[4:], np.r_[0.0, u])]

    def landing(y):
        q, v = np.r_[foot, y[:3]], np.r_[0.0, 0.0, 0.0, y[3:]]
        jac, drift = held_foot_rows(model, q, v)
        return np.r_[y[3:], pin.forwardDynamics(model, data, q, v, torque(u), jac, drift, 0.0)[3:]]

    return {"flight": flight, "push_off": push_off, "landing": landing}


def test_steps_of_every_phase_are_rk4_of_the_pinocchio_references(case):
    got = {"flight": [], "push_off": [], "landing": []}
    want = {"flight": [], "push_off": [], "landing": []}
    for k in range(N_STATES):
        q, v, u, foot = case.q[k], case.v[k], case.u[k], case.flat_q(k)[:3]
        states = {"flight": np.r_[q, v], "push_off": np.r_[q[2:], v[2:]], "landing": np.r_[q[3:], v[3:]]}
        rates = reference_rates(case, u, foot)
        for phase, x in states.items():
            extra = (foot,) if phase == "landing" else ()
            got[phase].append(num(case.phases.step(phase, 2)(x, u, H_STEP, *extra)))
            want[phase].append(rk4(rates[phase], x, H_STEP, 2))
    for phase in got:
        assert_relative(f"{case.kind}: step({phase}, 2) vs RK4 of Pinocchio", got[phase], want[phase], 1e-9)


# -- 7. the pinned CasADi / IPOPT binaries -----------------------------------------------------------------
def test_casadi_is_the_pinned_version():
    assert CASADI_VERSION == "3.8.2"
    assert casadi.__version__ == CASADI_VERSION, (
        f"casadi {casadi.__version__} installed, pinned {CASADI_VERSION}"
    )


def test_ipopt_with_mumps_solves_a_constrained_rosenbrock():
    """min (1 − x)² + 100 (y − x²)² s.t. x² + y² ≤ 1: the optimum is on the circle, at a KKT point."""
    z = ca.SX.sym("z", 2)
    f = (1 - z[0]) ** 2 + 100 * (z[1] - z[0] ** 2) ** 2
    g = z[0] ** 2 + z[1] ** 2
    options = {
        "ipopt.linear_solver": "mumps",
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
        "ipopt.tol": 1e-12,
    }
    solver = ca.nlpsol("rosenbrock", "ipopt", {"x": z, "f": f, "g": g}, options)
    sol = solver(x0=[0.5, 0.5], lbg=-np.inf, ubg=1.0)
    assert solver.stats()["return_status"] == "Solve_Succeeded"
    x, lam = num(sol["x"]), float(sol["lam_g"])
    grad_f = num(ca.Function("grad", [z], [ca.gradient(f, z)])(x))
    assert x @ x == pytest.approx(1.0, abs=1e-7), "g active (IPOPT relaxes bounds by 1e-8)"
    assert lam > 0.0
    np.testing.assert_allclose(grad_f + lam * 2 * x, 0.0, atol=1e-7, err_msg="stationarity ∇f + λ ∇g = 0")
