"""Symbolic (CasADi SX) ground-phase model of the jumpbot, parameters read from the Pinocchio model."""
import sys; sys.path.insert(0, '/tmp/spike/pkgs')
import casadi as ca, numpy as np, pinocchio as pin, jumpbot_pin
ca.GlobalOptions.setNumpyMode(-1)

def rot(axis, q):
    a = np.asarray(axis, float); K = ca.SX(np.array([[0,-a[2],a[1]],[a[2],0,-a[0]],[-a[1],a[0],0]]))
    return ca.SX.eye(3) + ca.sin(q)*K + (1-ca.cos(q))*(K@K)   # Rodrigues

def build(robot=None):
    robot = robot or jumpbot_pin.load(actuators="ideal")
    g = robot.ground; m = g.model; n = m.nv
    J = [dict(parent=m.parents[i], R=np.array(m.jointPlacements[i].rotation), p=np.array(m.jointPlacements[i].translation),
              axis=np.array(m.joints[i].extract().axis), mass=m.inertias[i].mass, c=np.array(m.inertias[i].lever),
              Ic=np.array(m.inertias[i].inertia)) for i in range(1, m.njoints)]
    grav = np.array(m.gravity.linear)
    q, v, a = ca.SX.sym('q', n), ca.SX.sym('v', n), ca.SX.sym('a', n)
    # forward kinematics (world) + RNEA in body frames, spatial vectors (lin, ang) as Pinocchio
    Rw, pw, V, A, F = [], [], [], [], []
    for k, j in enumerate(J):
        Rj = j['R'] @ rot(j['axis'], q[k]); p = ca.SX(j['p']); RT = Rj.T; ax = ca.SX(j['axis'])
        if j['parent'] == 0:
            Rp, pp, vl, vw, al, aw = ca.SX.eye(3), ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.zeros(3), ca.SX(-grav), ca.SX.zeros(3)
        else:
            i0 = j['parent'] - 1; Rp, pp = Rw[i0], pw[i0]; (vl, vw), (al, aw) = V[i0], A[i0]
        Rw.append(Rp @ Rj); pw.append(pp + Rp @ p)
        # M.actInv on motion: w' = R^T w, v' = R^T (v - p x w)
        w_i = RT @ vw + ax*v[k]; l_i = RT @ (vl - ca.cross(p, vw))
        aw_i = RT @ aw + ax*a[k] + ca.cross(w_i, ax*v[k]); al_i = RT @ (al - ca.cross(p, aw)) + ca.cross(l_i, ax*v[k])
        V.append((l_i, w_i)); A.append((al_i, aw_i))
        ms, c, Ic = j['mass'], ca.SX(j['c']), ca.SX(j['Ic'])
        def I_act(l, w): f = ms*(l - ca.cross(c, w)); return f, Ic@w + ca.cross(c, f) - 0 * f[0]  # n about origin
        # inertia about origin: n = Ic w + c x f  with f = m(l - c x w) -> correct for spatial inertia
        f_a = I_act(al_i, aw_i); f_v = I_act(l_i, w_i)
        f = f_a[0] + ca.cross(w_i, f_v[0]); nn = f_a[1] + ca.cross(w_i, f_v[1]) + ca.cross(l_i, f_v[0])
        F.append([f, nn, Rj, p, ax])
    tau = [None]*n
    for k in reversed(range(n)):
        f, nn, Rj, p, ax = F[k]; tau[k] = ca.dot(ax, nn)
        pk = J[k]['parent'] - 1
        if pk >= 0:  # M.act on force: f_p = R f, n_p = R n + p x R f
            fp = Rj @ f; F[pk][0] = F[pk][0] + fp; F[pk][1] = F[pk][1] + Rj @ nn + ca.cross(p, fp)
    tau = ca.vertcat(*tau) + ca.SX(np.array(m.armature)) * a   # rotor inertia N^2 J on the diagonal (as pin.crba/aba)
    H = ca.jacobian(tau, a); H = ca.substitute(H, a, ca.SX.zeros(n))
    nle = ca.substitute(tau, a, ca.SX.zeros(n))
    gq = ca.substitute(nle, v, ca.SX.zeros(n)); C = nle - gq
    M = sum(j['mass'] for j in J)
    com = sum(j['mass']*(pw[k] + Rw[k] @ ca.SX(j['c'])) for k, j in enumerate(J)) / M
    vcom = ca.jtimes(com, q, v)
    # centroidal angular momentum about the plane normal
    nrm = np.array(g.normal, float); L = 0
    for k, j in enumerate(J):
        ck = pw[k] + Rw[k] @ ca.SX(j['c']); vk = ca.jtimes(ck, q, v); ww = Rw[k] @ V[k][1]
        L += ca.dot(nrm, j['mass']*ca.cross(ck - com, vk) + Rw[k] @ ca.SX(j['Ic']) @ V[k][1])
    S = np.zeros((n, len(g.actuated_indices))); S[g.actuated_indices, range(len(g.actuated_indices))] = 1
    u = ca.SX.sym('u', S.shape[1])
    qdd = ca.solve(H, S @ u - nle)
    acom = ca.jtimes(vcom, q, v) + ca.jtimes(com, q, qdd)  # c̈ = J q̈ + J̇ q̇
    grf = M*(acom - grav)
    pts = ['heel', 'ankle_point', 'knee_point', 'hip_point', 'trunk_top']
    pz = []
    for name in pts:
        fr = m.frames[m.getFrameId(name)]; k = fr.parentJoint - 1
        pz.append((pw[k] + Rw[k] @ ca.SX(np.array(fr.placement.translation)))[2])
    f = dict(points_z=ca.Function('points_z', [q], [ca.vertcat(*pz)]),
        H=ca.Function('H', [q], [H]), nle=ca.Function('nle', [q, v], [nle]), g=ca.Function('g', [q], [gq]),
        C=ca.Function('C', [q, v], [C]), rnea=ca.Function('rnea', [q, v, a], [tau]),
        fd=ca.Function('fd', [q, v, u], [qdd]), com=ca.Function('com', [q], [com]),
        vcom=ca.Function('vcom', [q, v], [vcom]), L=ca.Function('L', [q, v], [L]),
        grf=ca.Function('grf', [q, v, u], [grf]))
    return robot, f, dict(M=M, grav=grav, S=S, n=n, nu=S.shape[1])
