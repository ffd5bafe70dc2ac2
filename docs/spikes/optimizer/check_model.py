import time, numpy as np, pinocchio as pin
from model import build, ca
t=time.time(); import sys, jumpbot_pin; robot, f, P = build(jumpbot_pin.load(actuators=sys.argv[1] if len(sys.argv) > 1 else 'ideal')); print('armature', robot.ground.model.armature); print('build s', time.time()-t)
g = robot.ground; m = g.model; d = m.createData(); rng = np.random.default_rng(0)
lo, hi = m.lowerPositionLimit, m.upperPositionLimit
err = {k: 0.0 for k in ['H','nle','g','aba','com','vcom','L','grf']}
def rel(a, b): return np.linalg.norm(np.ravel(a)-np.ravel(b))/max(np.linalg.norm(b), 1e-12)
S = P['S']; samples=[]
for _ in range(100):
    q = rng.uniform(np.maximum(lo,-3), np.minimum(hi,3)); v = rng.uniform(-20, 20, 4); u = rng.uniform(-20, 20, 3)
    samples.append((q,v,u))
    err['H'] = max(err['H'], rel(f['H'](q), pin.crba(m, d, q)))
    err['nle'] = max(err['nle'], rel(f['nle'](q, v), pin.nonLinearEffects(m, d, q, v)))
    err['g'] = max(err['g'], rel(f['g'](q), pin.computeGeneralizedGravity(m, d, q)))
    err['aba'] = max(err['aba'], rel(f['fd'](q, v, u), pin.aba(m, d, q, v, S@u)))
    err['com'] = max(err['com'], rel(np.array(f['com'](q)).ravel()[[0,2]], g.com(q)))
    err['vcom'] = max(err['vcom'], rel(np.array(f['vcom'](q, v)).ravel()[[0,2]], g.com_velocity(q, v)))
    err['L'] = max(err['L'], rel(f['L'](q, v), g.centroidal_angular_momentum(q, v)))
    G = np.array(f['grf'](q, v, u)).ravel(); err['grf'] = max(err['grf'], rel(G[[0,2]], robot.ground_reaction(q, v, u)))
print('max rel err over 100 random states:', {k: f'{e:.1e}' for k, e in err.items()})
print('vcom shape', g.com_velocity(q,v).shape, 'grf', robot.ground_reaction(q,v,u), G)
# timing
fd = f['fd']; N = 20000; q, v, u = samples[0]; tau = S@u
t = time.perf_counter(); [fd(q, v, u) for _ in range(N)]; t_ca = (time.perf_counter()-t)/N
t = time.perf_counter(); [pin.aba(m, d, q, v, tau) for _ in range(N)]; t_pin = (time.perf_counter()-t)/N
# numeric-call overhead-free: casadi Function on a batch via map
fmap = fd.map(1000); Q = np.array([s[0] for s in samples]*10).T; Vv = np.array([s[1] for s in samples]*10).T; U = np.array([s[2] for s in samples]*10).T
t = time.perf_counter(); [fmap(Q, Vv, U) for _ in range(20)]; t_map = (time.perf_counter()-t)/20000
print(f'fd call: casadi {t_ca*1e6:.1f} us, pin.aba {t_pin*1e6:.1f} us, casadi map(1000) {t_map*1e6:.2f} us/eval')
x = ca.SX.sym('x', 8); uu = ca.SX.sym('u', 3)
t = time.perf_counter(); jac = ca.Function('jfd', [x, uu], [ca.jacobian(fd(x[:4], x[4:], uu), ca.vertcat(x, uu))]); tb = time.perf_counter()-t
print('jacobian build s', tb, 'n_nodes fd', fd.n_nodes(), 'jac', jac.n_nodes())
xx = np.r_[q, v]
t = time.perf_counter(); [jac(xx, u) for _ in range(N)]; t_jac = (time.perf_counter()-t)/N
t = time.perf_counter(); [pin.computeABADerivatives(m, d, q, v, tau) for _ in range(N)]; t_pd = (time.perf_counter()-t)/N
pin.computeABADerivatives(m, d, q, v, tau)
Jc = np.array(jac(xx, u)); Jp = np.hstack([d.ddq_dq, d.ddq_dv, d.Minv @ S])
print(f'jac call: casadi {t_jac*1e6:.1f} us, pin.computeABADerivatives {t_pd*1e6:.1f} us, rel diff {rel(Jc, Jp):.1e}')
zs = 0
for q, v, u in samples:
    pin.framesForwardKinematics(m, d, q)
    ref = [d.oMf[m.getFrameId(n)].translation[2] for n in ['heel', 'ankle_point', 'knee_point', 'hip_point', 'trunk_top']]
    zs = max(zs, np.max(np.abs(np.array(f['points_z'](q)).ravel() - ref)))
print('points_z max abs err', zs)
