"""The optimiser's plans checked with physics of their own: Pinocchio and the project's simulator, not CasADi.

Two small problems are solved once (``solved_plan``, cached; ``tests/test_cli_optimize.py`` reuses it): the
ideal robot's 0.20 m jump and the RE 40 robot's 0.15 m jump (``PROBLEMS``: 20/16/12 intervals). For both:

1. the constraints, re-evaluated at the node rows: the push-off's floor force by ``Jumpbot.ground_reaction``
   (Pinocchio's constrained forward dynamics) inside the friction cone at both ends of every interval, zero
   at lift-off; the joints inside the URDF limits less the margin; the torques inside
   ``actuators.torque_limits(ω)`` (the true envelope) less the margins at the speeds of both ends of every
   interval; every named point above the floor (the clearance) until touchdown; the touchdown flat on the
   floor; the impact's velocity jump ``pin.impulseDynamics`` on the flat foot's rows (tip x, tip z, heel z),
   its impulses pushing, inside the cone, the kinetic energy not raised; the landing's tip and heel forces
   (``pin.forwardDynamics`` with those rows) each carrying the ZMP margin's share; the end at rest, in static
   balance (the floor carries the weight), the COG over the middle of the foot; the apex vz²/2g of
   ``pin.centerOfMass``'s velocity at lift-off, no spin, the flight's COG on its ballistic parabola.
2. the multiple-shooting defects: each interval integrated from its node with its held torque by a fine
   NumPy RK4 (``FINE_STEP``) of Pinocchio's dynamics (push-off: ``pin.aba`` of the ground model; flight:
   of the air model; landing: the joints with the foot held, ``pin.crba`` / ``pin.nonLinearEffects``)
   reaches the next node.
3. the replay: the push-off's torques held piecewise constant, open loop, in the hybrid simulator
   (continuous controller) lift off at the planned time and reach the planned apex within 1 %.
4. the closed loop (``run_optimal_jump``, the paper's computed-torque law following the plan) lands within
   10 % of the planned apex and keeps the physical constraints on every logged row.

And, with the ideal plan: 5. the plan's files; 6. bad input (and an infeasible problem, solved tiny).
``pytest -s`` prints the solve times and the worst value measured of every check.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from support.contacts import flat_block_rows, impulse_dynamics, point_rows, symmetric
from support.rk4 import rk4

import jumpbot_pin
from jumpbot_pin.dynamics.foot_contact import FloorContacts
from jumpbot_pin.dynamics.jumpbot import CONTACT_POINTS
from jumpbot_pin.errors import InvalidArgumentError, OptimizationError

pytest.importorskip("casadi")
from jumpbot_pin.control.plan_tracking import PlanTracker  # noqa: E402
from jumpbot_pin.jump.optimal import run_optimal_jump  # noqa: E402
from jumpbot_pin.optimization import JumpProblem, OptimalPlan, optimize_jump  # noqa: E402
from jumpbot_pin.simulation.simulator import simulate  # noqa: E402

KINDS = ("ideal", "re40")
#: The solved problems: small (a solve of ~20 s here), a set apex so that the runs have a target.
PROBLEMS = {
    "ideal": JumpProblem(nodes=(20, 16, 12), substeps=(3, 3, 3), limit_margin=0.1, height=0.2),
    "re40": JumpProblem(nodes=(20, 16, 12), substeps=(3, 3, 5), limit_margin=0.1, height=0.15),
}
#: Tolerance on the plan's constraints (IPOPT's solution violates none by more than 1e-6, optimizer.py).
TOL = 1e-6
#: s, the step of the independent RK4 integration of the shooting intervals.
FINE_STEP = 1e-4
#: The clearance points: every named point but the foot tip.
BODY_POINTS = tuple(p for p in CONTACT_POINTS if p != "foot_tip")

#: check → worst value measured (printed at the end with ``pytest -s``); kind → solve wall time, s
MEASURED: dict[str, float] = {}
SOLVE_WALL: dict[str, float] = {}


@functools.cache
def solved_plan(kind: str) -> OptimalPlan:
    """The plan of ``PROBLEMS[kind]`` (solved once per session; shared with tests/test_cli_optimize.py)."""
    robot = jumpbot_pin.load(actuators=kind)
    start = time.perf_counter()
    plan = optimize_jump(robot, PROBLEMS[kind])
    SOLVE_WALL[kind] = time.perf_counter() - start
    return plan


def at_most(what: str, value, bound: float) -> None:
    """Assert value ≤ bound, keeping the worst value of each check for the report."""
    value = float(value)
    MEASURED[what] = max(MEASURED.get(what, -math.inf), value)
    assert value <= bound, f"{what}: {value:.3e} > {bound:.0e}"


@dataclass(frozen=True)
class Solved:
    kind: str
    robot: jumpbot_pin.Jumpbot
    problem: JumpProblem
    plan: OptimalPlan

    def rows(self, phase: str) -> np.ndarray:
        return np.flatnonzero(self.plan.phase == phase)

    @property
    def touchdown_row(self) -> int:
        """The last flight row: the state just before the impact."""
        return int(self.rows("flight")[-1])


@pytest.fixture(scope="module", autouse=True)
def report_measured():
    yield
    print("\nsolve wall time: " + ", ".join(f"{k} {t:.1f} s" for k, t in SOLVE_WALL.items()))
    print("worst values measured:")
    for what, value in sorted(MEASURED.items()):
        print(f"  {what:<62s} {value: .3e}")


@pytest.fixture(scope="module", params=KINDS)
def solved(request, robot, re40_robot) -> Solved:
    kind = request.param
    return Solved(kind, robot if kind == "ideal" else re40_robot, PROBLEMS[kind], solved_plan(kind))


@pytest.fixture(scope="module")
def ideal(robot) -> Solved:
    return Solved("ideal", robot, PROBLEMS["ideal"], solved_plan("ideal"))


@pytest.fixture(scope="module")
def tracked(solved):
    return run_optimal_jump(solved.robot, plan=solved.plan)


def com_state(model: pin.Model, data: pin.Data, q, v) -> tuple[np.ndarray, np.ndarray]:
    """(x, z) of the COG and of its velocity, by Pinocchio."""
    com = pin.centerOfMass(model, data, q, v)
    return np.array(com)[[0, 2]], np.array(data.vcom[0])[[0, 2]]


def held_foot(model: pin.Model, data: pin.Data, q, v, tau3):
    """The flat foot held (tip x, tip z, heel z rows): (q̈ (6,), the floor's (Fx, Fz tip, Fz heel))."""
    rows = point_rows(model, data, q, v)
    (jt, gt), (jh, gh) = rows["tip"], rows["heel"]
    tau = np.r_[0.0, 0.0, 0.0, tau3]
    acc = pin.forwardDynamics(model, data, q, v, tau, np.vstack((jt, jh[1])), np.r_[gt, gh[1]], 0.0)
    return np.array(acc), np.array(data.lambda_c)


class HeldPlanTorque:
    """The plan's push-off torques, held piecewise constant (zero-order hold per shooting interval)."""

    def __init__(self, plan: OptimalPlan) -> None:
        push = np.flatnonzero(plan.phase == "push_off")
        self.t, self.tau = plan.t[push], plan.tau[push]

    def reset(self, t0, phase, q0, v0) -> None:
        pass

    def __call__(self, t, phase, q, v):
        k = int(np.searchsorted(self.t, t, side="right")) - 1
        return self.tau[min(max(k, 0), len(self.t) - 2)].copy()


# -- 1. the constraints, re-evaluated ----------------------------------------------------------------------
@pytest.mark.slow
def test_plan_rows_are_the_three_phases_in_order(solved):
    plan, p = solved.plan, solved.problem
    n1, n2, n3 = p.nodes
    assert plan.report.success and plan.report.violation <= TOL
    assert plan.actuators == solved.kind and plan.objective == "height"
    assert list(plan.phase) == ["push_off"] * (n1 + 1) + ["flight"] * (n2 + 1) + ["landing"] * (n3 + 1)
    assert plan.t[0] == 0.0 and np.all(np.diff(plan.t) >= 0.0)
    np.testing.assert_allclose(
        plan.t[[n1, n1 + 1, n1 + 1 + n2, n1 + 2 + n2]], [plan.liftoff_time] * 2 + [plan.touchdown_time] * 2
    )
    np.testing.assert_allclose(plan.t[-1], plan.duration)
    bounds = (p.push_off_time, p.flight_time, p.landing_time)
    for (lo, hi), duration in zip(bounds, plan.durations, strict=True):
        assert lo - TOL <= duration <= hi + TOL


@pytest.mark.slow
def test_push_off_floor_force_is_pinocchio_s_inside_the_cone_and_zero_at_liftoff(solved):
    plan, robot, mu, kind = solved.plan, solved.robot, solved.problem.friction, solved.kind
    push = solved.rows("push_off")
    np.testing.assert_array_equal(plan.q[push, :2], 0.0)  # the tip on its hinge at the origin
    np.testing.assert_array_equal(plan.v[push, :2], 0.0)
    np.testing.assert_allclose(plan.v[0], 0.0, atol=1e-12)  # from rest
    weight = robot.mass * robot.gravity
    own = np.array([robot.ground_reaction(plan.q[k, 2:], plan.v[k, 2:], plan.tau[k]) for k in push])
    ends = np.array(
        [robot.ground_reaction(plan.q[k + 1, 2:], plan.v[k + 1, 2:], plan.tau[k]) for k in push[:-1]]
    )
    for F in (own, ends):  # both ends of every interval, with the interval's torque
        at_most(f"{kind} push-off: -Fz (N)", -F[:, 1].min(), TOL)
        at_most(f"{kind} push-off: |Fx| - mu Fz (N)", np.max(np.abs(F[:, 0]) - mu * F[:, 1]), TOL)
    gap = np.abs(own - plan.tip_force[push]).max() / weight  # the plan's stored force is Pinocchio's
    at_most(f"{kind} push-off: plan tip_force - ground_reaction (/ weight)", gap, 1e-9)
    # lift-off: the floor lets go at the last push-off row, having carried the robot before
    at_most(f"{kind} lift-off: |Fz| at the last push-off row (N)", abs(own[-1, 1]), TOL)
    assert own[:-1, 1].max() > weight


@pytest.mark.slow
def test_joints_stay_inside_the_urdf_limits_less_the_margin(solved):
    model, p, plan, kind = solved.robot.air.model, solved.problem, solved.plan, solved.kind
    lower = np.array(model.lowerPositionLimit)[3:] + p.limit_margin
    upper = np.array(model.upperPositionLimit)[3:] - p.limit_margin
    q, w = plan.q[:, 3:], plan.v[:, 3:]
    at_most(
        f"{kind} joints: beyond the limits less the margin (rad)",
        np.max(np.maximum(lower - q, q - upper)),
        TOL,
    )
    at_most(f"{kind} joints: |speed| - speed_limit (rad/s)", np.abs(w).max() - p.speed_limit, TOL)


@pytest.mark.slow
def test_torques_stay_inside_the_actuators_envelope_at_both_ends_of_every_interval(solved):
    plan, actuators, p = solved.plan, solved.robot.actuators, solved.problem
    margins = {"push_off": p.torque_margin, "flight": p.torque_margin, "landing": p.landing_torque_margin}
    worst = -math.inf
    for phase, margin in margins.items():
        rows = solved.rows(phase)
        for j, k in enumerate(rows):  # row k's torque is held from its node to the next one
            for w in [plan.v[k, 3:]] + ([plan.v[rows[j + 1], 3:]] if j + 1 < len(rows) else []):
                lo, hi = actuators.torque_limits(w)
                worst = max(worst, np.max(np.maximum(plan.tau[k] - hi, lo - plan.tau[k])) + margin)
    at_most(f"{solved.kind}: torque beyond the envelope less the margin (N m)", worst, TOL)
    if solved.kind == "re40":  # the envelope binds somewhere: not an idle plan
        assert worst > -1.0


@pytest.mark.slow
def test_every_point_stays_above_the_floor_until_touchdown(solved):
    plan, robot, p, kind = solved.plan, solved.robot, solved.problem, solved.kind
    before = np.arange(solved.touchdown_row)  # the push-off, the flight but its touchdown row
    points = [robot.air.contact_points(plan.q[k]) for k in before]
    tip = np.array([pts["foot_tip"][1] for pts in points])
    body = np.array([[pts[name][1] for name in BODY_POINTS] for pts in points])
    at_most(f"{kind} before touchdown: -z of the tip (m)", -tip.min(), 1e-9)
    at_most(f"{kind} before touchdown: clearance - z of the other points (m)", p.clearance - body.min(), TOL)
    assert np.all(plan.q[solved.rows("flight")[1:-1], 1] > 0.0)  # in the air between lift-off and touchdown


@pytest.mark.slow
def test_touchdown_is_flat_and_its_impact_is_pinocchio_s_impulse_dynamics(solved):
    plan, robot, mu, kind = solved.plan, solved.robot, solved.problem.friction, solved.kind
    model, data = robot.air.model, robot.air.model.createData()
    td = solved.touchdown_row
    q, v_before, v_after = plan.q[td], plan.v[td], plan.v[td + 1]
    points = robot.air.contact_points(q)
    assert abs(points["foot_tip"][1]) <= TOL and abs(points["heel"][1]) <= TOL  # both on the floor
    assert abs(q[2] - FloorContacts(model, 0.0).flat_angle) <= TOL
    assert abs(q[0]) <= TOL  # the height objective lands where it took off
    assert v_before[1] < 0.0  # coming down
    assert plan.t[td + 1] == plan.t[td]
    np.testing.assert_allclose(plan.q[td + 1], q, atol=TOL)
    expected, impulse = impulse_dynamics(model, data, q, v_before, flat_block_rows(model, data, q))
    gap = np.abs(v_after - expected).max() / np.abs(v_before).max()
    at_most(f"{kind} impact: q̇⁺ - pin.impulseDynamics (/ max|q̇⁻|)", gap, 1e-8)
    px, pz_tip, pz_heel = impulse
    at_most(f"{kind} impact: -impulse Pz of the tip or the heel (N s)", -min(pz_tip, pz_heel), TOL)
    at_most(f"{kind} impact: |Px| - mu Pz (N s)", abs(px) - mu * (pz_tip + pz_heel), TOL)
    H = symmetric(pin.crba(model, data, q))
    assert v_after @ H @ v_after <= v_before @ H @ v_before  # plastic: no energy gained


@pytest.mark.slow
def test_landing_holds_the_foot_shares_the_load_and_ends_standing_at_rest(solved):
    plan, robot, p, kind = solved.plan, solved.robot, solved.problem, solved.kind
    model, data = robot.air.model, robot.air.model.createData()
    land = solved.rows("landing")
    foot = plan.q[solved.touchdown_row, :3]
    np.testing.assert_allclose(plan.q[land, :3], np.tile(foot, (len(land), 1)), atol=TOL)
    np.testing.assert_array_equal(plan.v[land, :3], 0.0)
    own, ends = [], []
    for j, k in enumerate(land):
        acc, force = held_foot(model, data, plan.q[k], plan.v[k], plan.tau[k])
        np.testing.assert_allclose(acc[:3], 0.0, atol=1e-9)
        own.append(force)
        if j + 1 < len(land):
            ends.append(held_foot(model, data, plan.q[land[j + 1]], plan.v[land[j + 1]], plan.tau[k])[1])
    own, ends = np.array(own), np.array(ends)
    for F in (own, ends):
        normal = F[:, 1] + F[:, 2]
        share = np.max(p.zmp_margin * normal - np.minimum(F[:, 1], F[:, 2]))
        at_most(f"{kind} landing: ZMP margin's share - tip's or heel's Fz (N)", share, TOL)
        at_most(f"{kind} landing: |Fx| - mu Fz (N)", np.max(np.abs(F[:, 0]) - p.friction * normal), TOL)
    weight = robot.mass * robot.gravity
    stored = np.column_stack([plan.tip_force[land], plan.heel_force[land]])
    at_most(
        f"{kind} landing: plan forces - pin.forwardDynamics (/ weight)",
        np.abs(stored - own).max() / weight,
        1e-9,
    )
    # the end: at rest, in static balance (the floor carries the weight), the COG over the foot's middle
    q_end = plan.q[-1]
    at_most(f"{kind} end: max |q̇| (rad/s)", np.abs(plan.v[-1]).max(), TOL)
    gravity = pin.rnea(model, data, q_end, np.zeros(6), np.zeros(6))[3:]
    at_most(
        f"{kind} end: |τ - g(q)| (/ max|g|)",
        np.abs(plan.tau[-1] - gravity).max() / np.abs(gravity).max(),
        TOL,
    )
    at_most(f"{kind} end: |Fz - weight| (/ weight)", abs(own[-1, 1] + own[-1, 2] - weight) / weight, TOL)
    at_most(f"{kind} end: |Fx| (/ weight)", abs(own[-1, 0]) / weight, TOL)
    points = robot.air.contact_points(q_end)
    com, _ = com_state(model, data, q_end, np.zeros(6))
    middle = 0.5 * (points["foot_tip"][0] + points["heel"][0])
    at_most(f"{kind} end: |x_COG - middle of the foot| (m)", abs(com[0] - middle), TOL)
    assert com[1] >= p.stand_height - TOL


@pytest.mark.slow
def test_apex_is_the_liftoff_com_velocity_and_the_flight_is_ballistic(solved):
    plan, robot, kind = solved.plan, solved.robot, solved.kind
    model, data, g = robot.air.model, robot.air.model.createData(), robot.gravity
    flight = solved.rows("flight")
    k0 = flight[0]
    np.testing.assert_allclose(plan.q[k0], plan.q[k0 - 1], atol=1e-12)  # lift-off: one state, two rows
    np.testing.assert_allclose(plan.v[k0], plan.v[k0 - 1], atol=1e-12)
    com0, vcom0 = com_state(model, data, plan.q[k0], plan.v[k0])
    assert vcom0[1] > 0.0
    at_most(
        f"{kind} apex: plan / (vz²/2g of pin.centerOfMass) - 1",
        abs(plan.apex / (vcom0[1] ** 2 / (2 * g)) - 1),
        1e-9,
    )
    assert abs(plan.apex - solved.problem.height) <= TOL  # the requested apex
    spin = pin.computeCentroidalMomentum(model, data, plan.q[k0], plan.v[k0]).angular[1]
    at_most(f"{kind} lift-off: |angular momentum about the COG| (kg m²/s)", abs(spin), TOL)
    # in flight the COG falls freely from its lift-off state, on the parabola whose top is the apex
    # (the plan's RK4 steps are ~9 ms in flight: 0.16 mm off it over the flight, measured)
    dt = plan.t[flight] - plan.t[k0]
    got = np.array([com_state(model, data, plan.q[k], plan.v[k])[0] for k in flight])
    ballistic = np.column_stack([com0[0] + vcom0[0] * dt, com0[1] + vcom0[1] * dt - 0.5 * g * dt**2])
    at_most(f"{kind} flight: COG off the ballistic parabola (m)", np.abs(got - ballistic).max(), 1e-3)
    assert dt[-1] > vcom0[1] / g  # the touchdown comes after the top


# -- 2. the shooting defects against an independent integrator ---------------------------------------------
def phase_state(plan: OptimalPlan, phase: str, k: int) -> np.ndarray:
    """A row's integrated state: push-off (q3..q6, q̇3..q̇6), flight (q, q̇), landing (q4..q6, q̇4..q̇6)."""
    first = {"push_off": 2, "flight": 0, "landing": 3}[phase]
    return np.r_[plan.q[k, first:], plan.v[k, first:]]


def pinocchio_rhs(robot, phase: str, u: np.ndarray, foot: np.ndarray):
    """ẋ(x) of a phase with the torques u held, from Pinocchio's algorithms alone."""
    air, ground = robot.air.model, robot.ground.model
    adata, gdata = air.createData(), ground.createData()
    tau = np.r_[0.0, 0.0, 0.0, u]
    if phase == "push_off":
        return lambda y: np.r_[y[4:], pin.aba(ground, gdata, y[:4], y[4:], tau[2:])]
    if phase == "flight":
        return lambda y: np.r_[y[6:], pin.aba(air, adata, y[:6], y[6:], tau)]

    def landing(y):  # the foot held at rest: H₃₃ q̈ = τ − b₃
        q, v = np.r_[foot, y[:3]], np.r_[0.0, 0.0, 0.0, y[3:]]
        H = symmetric(pin.crba(air, adata, q))
        b = pin.nonLinearEffects(air, adata, q, v)
        return np.r_[y[3:], np.linalg.solve(H[3:, 3:], u - b[3:])]

    return landing


@pytest.mark.slow
@pytest.mark.parametrize("phase", ["push_off", "flight", "landing"])
def test_each_interval_integrated_from_its_node_reaches_the_next_node(solved, phase):
    plan = solved.plan
    rows = solved.rows(phase)
    foot = plan.q[solved.touchdown_row, :3]
    errors, changes = [], []
    for a, b in zip(rows[:-1], rows[1:], strict=True):
        h = plan.t[b] - plan.t[a]
        x0, x1 = phase_state(plan, phase, a), phase_state(plan, phase, b)
        fine = rk4(pinocchio_rhs(solved.robot, phase, plan.tau[a], foot), x0, h, math.ceil(h / FINE_STEP))
        errors.append(np.abs(fine - x1))
        changes.append(np.abs(x1 - x0))
    errors, changes = np.array(errors), np.array(changes)
    half = errors.shape[1] // 2
    for part, cols in (("q", slice(0, half)), ("q̇", slice(half, None))):
        # every interval's defect against the largest change of the same state over one interval
        relative = errors[:, cols].max() / changes[:, cols].max()
        at_most(
            f"{solved.kind} {phase}: defect of {part} (/ largest change over an interval)", relative, 1e-3
        )


# -- 3. the push-off replayed open loop in the simulator ---------------------------------------------------
@pytest.mark.slow
def test_push_off_torques_replayed_open_loop_reach_the_planned_apex(solved):
    plan, robot, kind = solved.plan, solved.robot, solved.kind
    q0, v0 = plan.start
    stop = {"liftoff", "fall"}
    result = simulate(
        robot, HeldPlanTorque(plan), q0, v0, plan.liftoff_time + 0.05, control_rate=None, stop_on=stop
    )
    liftoff = result.first_event("liftoff")
    assert liftoff is not None and result.first_event("fall") is None
    at_most(f"{kind} replay: |lift-off time / plan's - 1|", abs(liftoff.time / plan.liftoff_time - 1), 0.01)
    k = int(np.flatnonzero(result.t == liftoff.time)[-1])  # the row just after the lift-off
    assert result.phase[k] == "air"
    _, vcom = com_state(robot.air.model, robot.air.model.createData(), result.q[k], result.v[k])
    apex = vcom[1] ** 2 / (2 * robot.gravity)
    at_most(f"{kind} replay: |apex / plan's - 1|", abs(apex / plan.apex - 1), 0.01)
    n1 = solved.problem.nodes[0]
    at_most(
        f"{kind} replay: lift-off pose - plan's (rad)", np.abs(result.q[k, 2:] - plan.q[n1, 2:]).max(), 1e-3
    )


# -- 4. the closed loop: the plan tracked by the computed-torque law ---------------------------------------
@pytest.mark.slow
def test_tracked_plan_lands_near_the_planned_apex(solved, tracked):
    result, plan, robot = tracked.result, solved.plan, solved.robot
    checks = tracked.metrics.simulated["landing_checks"]
    assert tracked.metrics.landed is True and all(checks.values()), checks
    liftoff, touchdown = result.first_event("liftoff"), result.first_event("touchdown")
    assert liftoff is not None and touchdown is not None and touchdown.time > liftoff.time
    rows = np.flatnonzero((result.phase == "air") & (result.t >= liftoff.time) & (result.t <= touchdown.time))
    vz = np.maximum(result.com_velocity[rows, 1], 0.0)
    apex = np.max(result.com[rows, 1] + vz**2 / (2 * robot.gravity)) - result.com[rows[0], 1]
    at_most(f"{solved.kind} closed loop: |apex / plan's - 1|", abs(apex / plan.apex - 1), 0.10)
    assert tracked.metrics.simulated["jump_height_m"] == pytest.approx(apex, rel=1e-12)


@pytest.mark.slow
def test_tracked_plan_keeps_the_physical_constraints_on_every_row(solved, tracked):
    result, robot, kind = tracked.result, solved.robot, solved.kind
    lo, hi = map(np.array, zip(*(robot.actuators.torque_limits(w) for w in result.v[:, 3:]), strict=True))
    excess = np.max(np.maximum(result.tau - hi, lo - result.tau))
    at_most(f"{kind} closed loop: torque beyond the envelope (N m)", excess, 1e-9)
    floor = result.phase != "air"
    heel, total = result.heel_force[floor], result.grf[floor]
    for name, F in (("total", total), ("tip", total - heel), ("heel", heel)):
        at_most(f"{kind} closed loop: -Fz of the {name} (N)", -F[:, 1].min(), 1e-6)
        loaded = F[:, 1] > 0.0
        friction = np.max(np.abs(F[loaded, 0]) - 0.8 * F[loaded, 1], initial=-np.inf)
        at_most(f"{kind} closed loop: |Fx| - 0.8 Fz of the {name} (N)", friction, 1e-6)
    np.testing.assert_array_equal(result.grf[~floor], 0.0)
    lowest = min(min(z for _, z in robot.air.contact_points(q).values()) for q in result.q)
    at_most(f"{kind} closed loop: -z of the lowest point (m)", -lowest, 1e-9)
    model = robot.air.model
    lower, upper = np.array(model.lowerPositionLimit)[3:], np.array(model.upperPositionLimit)[3:]
    beyond = np.max(np.maximum(lower - result.q[:, 3:], result.q[:, 3:] - upper))
    at_most(f"{kind} closed loop: joint beyond its URDF limit (rad)", beyond, 1e-9)


# -- 5. the plan's files -----------------------------------------------------------------------------------
@pytest.mark.slow
def test_plan_save_load_round_trip_keeps_everything(ideal, tmp_path):
    plan = ideal.plan
    back = OptimalPlan.load(plan.save(tmp_path / "plan.npz"))
    for name in ("t", "phase", "q", "v", "tau", "tip_force", "heel_force", "durations"):
        np.testing.assert_array_equal(getattr(back, name), getattr(plan, name), err_msg=name)
    assert back.report == plan.report
    assert (back.objective, back.actuators) == (plan.objective, plan.actuators)
    assert (back.apex, back.distance) == (plan.apex, plan.distance)
    assert back.settings == plan.settings and back.settings["nodes"] == list(ideal.problem.nodes)
    assert back.reference.keys() == plan.reference.keys()
    for phase, arrays in plan.reference.items():
        for got, want in zip(back.reference[phase], arrays, strict=True):
            np.testing.assert_array_equal(got, want, err_msg=phase)
    np.testing.assert_array_equal(back.sampler("flight")(0.1), plan.sampler("flight")(0.1))


@pytest.mark.slow
def test_plan_csv_has_a_header_and_one_row_per_node(ideal, tmp_path):
    plan = ideal.plan
    lines = plan.to_csv(tmp_path / "plan.csv").read_text(encoding="utf-8").splitlines()
    head = lines[0].split(",")
    assert head[:2] == ["t", "phase"] and len(head) == 2 + 6 + 6 + 3 + 2 + 1 and len(set(head)) == len(head)
    assert len(lines) == 1 + len(plan.t)
    assert [line.split(",")[1] for line in lines[1:]] == list(plan.phase)
    table = np.genfromtxt(lines[1:], delimiter=",", dtype=float)
    for cols, want in ((0, plan.t), (slice(2, 8), plan.q), (slice(14, 17), plan.tau), (19, plan.heel_force)):
        np.testing.assert_allclose(table[:, cols], want, rtol=1e-8, atol=1e-9)


@pytest.mark.slow
def test_loading_what_is_not_a_plan_is_invalid_argument(ideal, tmp_path):
    text = tmp_path / "notes.npz"
    text.write_text("not a plan", encoding="utf-8")
    q0, v0 = ideal.plan.start
    run = simulate(ideal.robot, HeldPlanTorque(ideal.plan), q0, v0, 0.01, control_rate=None)
    trajectory = run.save(tmp_path / "trajectory.npz")  # an .npz of the project's, not a plan
    for path in (text, trajectory, tmp_path / "missing.npz"):
        with pytest.raises(InvalidArgumentError, match="not a saved plan") as info:
            OptimalPlan.load(path)
        assert info.value.argument == "path" and info.value.value == str(path)


# -- 6. bad input ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "settings, argument",
    [
        ({"objective": "sideways"}, "objective"),
        ({"nodes": (2, 2, 2)}, "nodes"),
        ({"objective": "distance", "height": 0.3}, "height"),
        ({"objective": "distance", "distance": -0.2}, "distance"),
        ({"zmp_margin": 0.7}, "zmp_margin"),
    ],
)
def test_bad_problem_settings_name_the_argument(settings, argument):
    with pytest.raises(InvalidArgumentError) as info:
        JumpProblem(**settings)
    assert info.value.argument == argument and f"'{argument}'" in str(info.value)


def test_infeasible_problem_raises_optimization_error_with_the_solver_s_account(robot):
    with pytest.raises(OptimizationError) as info:  # a 5 m apex: far beyond the motors
        optimize_jump(robot, JumpProblem(height=5.0, nodes=(4, 4, 4), max_iterations=60))
    error = info.value
    assert isinstance(error.status, str) and error.status and error.status != "Solve_Succeeded"
    assert 0 < error.iterations <= 60 and error.violation > TOL
    assert error.status in str(error) and f"{error.iterations} iterations" in str(error)


@pytest.mark.slow
@pytest.mark.parametrize("tilt", [-1.0, 0.5, float("nan")])
def test_plan_tracker_refuses_a_bad_touchdown_tilt(ideal, tilt):
    with pytest.raises(InvalidArgumentError) as info:
        PlanTracker(ideal.robot, ideal.plan, touchdown_tilt=tilt)
    assert info.value.argument == "touchdown_tilt"
