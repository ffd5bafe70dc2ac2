"""Vertical push-off on the tip hinge: direct multiple shooting, RK4, IPOPT. Usage: nlp.py [ideal|re40] [N]"""
import sys, time, json, numpy as np, pinocchio as pin
from model import build, ca
mode = sys.argv[1] if len(sys.argv) > 1 else 'ideal'; N = int(sys.argv[2]) if len(sys.argv) > 2 else 50
import jumpbot_pin
from jumpbot_pin.planning import plan_push_off, JumpTarget
robot = jumpbot_pin.load(actuators="ideal" if mode == 'ideal' else "re40")
robot, f, P = build(robot)
g0 = -P['grav'][2]; M = P['M']; nq = P['n']; nu = P['nu']
plan = plan_push_off(robot, JumpTarget(height=0.10)); q0, v0 = np.array(plan.q[0]), np.array(plan.v[0])
lim = robot.air.limits; qlo, qhi, vmax = lim.lower[2:], lim.upper[2:], lim.velocity[2:]
x = ca.SX.sym('x', 2*nq); u = ca.SX.sym('u', nu); h = ca.SX.sym('h')
def xdot(x, u): return ca.vertcat(x[nq:], f['fd'](x[:nq], x[nq:], u))
k1 = xdot(x, u); k2 = xdot(x + h/2*k1, u); k3 = xdot(x + h/2*k2, u); k4 = xdot(x + h*k3, u)
rk4 = ca.Function('rk4', [x, u, h], [x + h/6*(k1 + 2*k2 + 2*k3 + k4)])
path = ca.Function('path', [x, u], [f['grf'](x[:nq], x[nq:], u)])
opti = ca.Opti()
X = opti.variable(2*nq, N+1); U = opti.variable(nu, N); T = opti.variable()
opti.subject_to(X[:, 0] == np.r_[q0, v0])
opti.subject_to(X[:, 1:] == rk4.map(N)(X[:, :-1], U, T/N))
import os; Tfix = os.environ.get('TFIX'); Tmax = float(os.environ.get('TMAX', 0.6))
opti.subject_to(T == float(Tfix)) if Tfix else opti.subject_to(opti.bounded(0.08, T, Tmax))
for k in range(N+1):
    opti.subject_to(f['points_z'](X[:nq, k]) >= 0)   # heel, joints, trunk above the floor
    opti.subject_to(opti.bounded(qlo, X[:nq, k], qhi)); opti.subject_to(opti.bounded(-vmax, X[nq:, k], vmax))
G = path.map(N)(X[:, :-1], U)   # ground reaction at each interval start (lin: x, y, z)
opti.subject_to(G[2, :] >= 0); opti.subject_to(opti.bounded(-0.8*G[2, :], G[0, :], 0.8*G[2, :]))
if mode == 'ideal':
    opti.subject_to(opti.bounded(-20, U, 20))
else:   # RE 40 envelope as linear inequalities in (tau, omega) per joint, evaluated at interval start
    env = []
    for j, (n, eta, kt, R, Us, imax, b, c) in enumerate(robot.actuators._joints):
        assert b == 0 and c == 0
        w = X[nq + 1 + j, :-1]   # actuated joints are ground indices 1..3
        # driving side (tau*w >= 0): tau <= N eta kt (U - kt N w)/R and tau <= N eta kt Imax (and mirror)
        # braking side (load drives motor) gives the looser N kt / eta bound -> take the conservative driving line
        opti.subject_to(U[j, :] <= n*eta*kt*imax); opti.subject_to(U[j, :] >= -n*eta*kt*imax)
        opti.subject_to(U[j, :] <= n*eta*kt*(Us - kt*n*w)/R + 0*w); opti.subject_to(U[j, :] >= n*eta*kt*(-Us - kt*n*w)/R)
        env.append((n*eta*kt*imax, n*eta*kt*Us/R, n*eta*kt*kt*n/R))
    print('envelope per joint (Imax torque, stall torque on voltage line, slope N m/(rad/s)):', env)
xf = X[:, -1]; vc = f['vcom'](xf[:nq], xf[nq:])
opti.subject_to(f['com'](xf[:nq])[0] == 0)             # COG above the tip
opti.subject_to(f['L'](xf[:nq], xf[nq:]) == 0)          # no spin in flight
opti.subject_to(vc[2] >= 0)
if not os.environ.get('NOLIFT'):   # lift-off: the floor no longer pushes at the final node (Fz(x_N, u_{N-1}) = 0)
    opti.subject_to(path(xf, U[:, -1])[2] == 0)
opti.minimize(-vc[2]**2/(2*g0) + 1e-6*ca.sumsqr(U) / N + 1e-5*ca.sumsqr(U[:, 1:] - U[:, :-1]))
# initial guess: hold the crouch with the static torques
ug = np.array(f['g'](q0)).ravel()[1:]
opti.set_initial(X, np.tile(np.r_[q0, v0][:, None], N+1)); opti.set_initial(U, np.tile(ug[:, None], N)); opti.set_initial(T, 0.3)
jit = {'jit': True, 'compiler': 'shell', 'jit_options': {'flags': ['-O1'], 'verbose': False}} if os.environ.get('JIT') else {}
xo = {'expand': True} if os.environ.get('EXPAND') else {}
ho = {'hessian_approximation': 'limited-memory'} if os.environ.get('LBFGS') else {}
opti.solver('ipopt', {'print_time': 0, **jit, **xo}, {'max_iter': 1000, 'print_level': 0, 'linear_solver': 'mumps', 'tol': 1e-8, **ho})
t = time.perf_counter()
try: sol = opti.solve(); ok = True
except RuntimeError as e: sol = opti.debug; ok = False; print('FAILED', e)
ts = time.perf_counter() - t; st = opti.stats()
Xs, Us, Ts = sol.value(X), sol.value(U), sol.value(T)
vcf = np.array(f['vcom'](Xs[:nq, -1], Xs[nq:, -1])).ravel(); Gs = sol.value(G)
out = dict(Fz_final=float(sol.value(path(xf, U[:, -1])[2])), expand=bool(xo), lbfgs=bool(ho), nx=opti.nx, ng=opti.ng, t_wall={k: round(v, 3) for k, v in st.items() if k.startswith('t_wall')}, n_eval={k: v for k, v in st.items() if k.startswith('n_call')}, jit=bool(jit), tfix=Tfix, mode=mode, N=N, status=st['return_status'], iters=st['iter_count'], solve_s=ts, T=Ts,
           height=vcf[2]**2/(2*g0), vcom_f=vcf[[0, 2]].tolist(), peak_tau=np.abs(Us).max(1).tolist(),
           peak_w=np.abs(Xs[nq:]).max(1).tolist(), min_Fz=Gs[2].min(), max_Fx_over_Fz=float(np.max(np.abs(Gs[0])/np.maximum(Gs[2], 1e-9))),
           com_x_f=float(f['com'](Xs[:nq, -1])[0]), L_f=float(f['L'](Xs[:nq, -1], Xs[nq:, -1])))
# open-loop replay through pin.aba, RK4 at 1e-4 s, zero-order hold on the torques
m = robot.ground.model; d = m.createData(); S = P['S']; dt_n = Ts/N; sub = max(1, int(round(dt_n/1e-4))); hh = dt_n/sub
def fx(q, v, tau): return v, pin.aba(m, d, q, v, tau)
q, v = q0.copy(), v0.copy(); minFz = np.inf
for k in range(N):
    tau = S @ Us[:, k]
    minFz = min(minFz, robot.ground_reaction(q, v, Us[:, k])[1])
    for _ in range(sub):
        a1 = fx(q, v, tau); a2 = fx(q + hh/2*a1[0], v + hh/2*a1[1], tau); a3 = fx(q + hh/2*a2[0], v + hh/2*a2[1], tau); a4 = fx(q + hh*a3[0], v + hh*a3[1], tau)
        q = q + hh/6*(a1[0] + 2*a2[0] + 2*a3[0] + a4[0]); v = v + hh/6*(a1[1] + 2*a2[1] + 2*a3[1] + a4[1])
vr = robot.ground.com_velocity(q, v)
out.update(replay_vcom=vr.tolist(), replay_vcom_err=float(np.linalg.norm(vr - vcf[[0, 2]])), replay_rel=float(np.linalg.norm(vr - vcf[[0, 2]])/np.linalg.norm(vcf)),
           replay_height=vr[1]**2/(2*g0), replay_minFz=minFz, replay_h=hh, q_f=Xs[:nq, -1].tolist(), v_f=Xs[nq:, -1].tolist())
if mode != 'ideal':
    viol = 0
    for k in range(N):
        lo, hi = robot.actuators.torque_limits(Xs[nq+1:, k]); viol = max(viol, np.max(Us[:, k] - hi), np.max(lo - Us[:, k]))
    out['envelope_violation_vs_project'] = float(viol)
print(json.dumps(out, indent=1, default=float))
np.savez(f'/tmp/spike/sol_{mode}_{N}_{os.environ.get("TFIX","free")}.npz', X=Xs, U=Us, T=Ts)
