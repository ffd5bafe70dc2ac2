// JumpLaw: control/jump_controller.py's per-sample laws (with control/computed_torque.py,
// dynamics/task_space.py GroundTaskSolver and control/flat_stance.py FlatFootLaw), term by term.
#include "core.hpp"

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <cmath>

namespace jumpbot {

// -- profiles ---------------------------------------------------------------------------------------
void Quintic::eval(double t, double* p, double* dp, double* ddp) const {
  const double s = std::min(std::max(t / T, 0.0), 1.0);
  const double s2 = s * s, s3 = s2 * s, u = 1.0 / T, w = 1.0 / (T * T);
  const double b0[6] = {1.0, s, s2, s3, s2 * s2, s3 * s2};
  const double b1[6] = {0.0, u, 2 * s * u, 3 * s2 * u, 4 * s3 * u, 5 * s2 * s2 * u};
  const double b2[6] = {0.0, 0.0, 2 * w, 6 * s * w, 12 * s2 * w, 20 * s3 * w};
  for (int j = 0; j < m; ++j) {
    double x = 0, y = 0, z = 0;
    for (int i = 0; i < 6; ++i) {
      const double ci = c[i * m + j];
      x += b0[i] * ci;
      y += b1[i] * ci;
      z += b2[i] * ci;
    }
    p[j] = x;
    dp[j] = y;
    ddp[j] = z;
  }
}

void Quintic::feedforward(double t, double kp, double kd, double* out) const {
  const double s = std::min(std::max(t / T, 0.0), 1.0);
  const double s2 = s * s, s3 = s2 * s, u = kd / T, w = 1.0 / (T * T);
  const double b[6] = {kp,
                       kp * s + u,
                       kp * s2 + 2 * s * u + 2 * w,
                       kp * s3 + 3 * s2 * u + 6 * s * w,
                       kp * s2 * s2 + 4 * s3 * u + 12 * s2 * w,
                       kp * s3 * s2 + 5 * s2 * s2 * u + 20 * s3 * w};
  for (int j = 0; j < m; ++j) {
    double x = 0;
    for (int i = 0; i < 6; ++i) x += b[i] * c[i * m + j];
    out[j] = x;
  }
}

void Hermite::eval(double t, double* out) const {
  double s = (t - start) / step;
  if (s <= 0.0) {
    for (int i = 0; i < rows; ++i) out[i] = first[i];
    return;
  }
  // (s >= intervals before int(s): a huge or NaN s is the last row, not an int overflow and a stray index)
  if (!(s < intervals)) {
    for (int i = 0; i < rows; ++i) out[i] = last[i];
    return;
  }
  const int k = int(s);
  if (k >= intervals) {
    for (int i = 0; i < rows; ++i) out[i] = last[i];
    return;
  }
  s -= k;
  const double b[4] = {1.0, s, s * s, s * s * s};
  const double* c = coefficients.data() + size_t(k) * rows * 4;
  for (int i = 0; i < rows; ++i) {
    double x = 0;
    for (int l = 0; l < 4; ++l) x += c[i * 4 + l] * b[l];
    out[i] = x;
  }
}

// -- the laws ---------------------------------------------------------------------------------------
void JumpLaw::setup(const pinocchio::Model& ground_model, const pinocchio::Model& air_model) {
  ground = ground_model;
  air = air_model;
  ground_data = pinocchio::Data(ground);
  task_data = pinocchio::Data(ground);
  air_data = pinocchio::Data(air);
  flat_data = pinocchio::Data(air);
}

static void symmetrize(Mat& M) { M.triangularView<Eigen::StrictlyLower>() = M.transpose(); }

void JumpLaw::ground_torque(const Eigen::Vector4d& q, const Eigen::Vector4d& v, const Vec3& a2c, double* out) {
  Eigen::Vector4d acc;
  acc << 0.0, a2c;
  pinocchio::crba(ground, ground_data, q);
  symmetrize(ground_data.M);
  const Vec& r = pinocchio::rnea(ground, ground_data, q, v, acc);  // (data.tau: no copy)
  const Mat& H = ground_data.M;
  for (int i = 0; i < 3; ++i) out[i] = r[1 + i] - H(1 + i, 0) * (r[0] / H(0, 0));
}

void JumpLaw::air_torque(const Vec6& q, const Vec6& v, const Vec3& a2c, double* out) {
  Vec6 acc;
  acc << 0.0, 0.0, 0.0, a2c;
  pinocchio::crba(air, air_data, q);
  symmetrize(air_data.M);
  const Vec& r = pinocchio::rnea(air, air_data, q, v, acc);
  const Mat& H = air_data.M;
  Vec3 x;
  if (H(0, 1) == 0.0 && H(0, 0) == H(1, 1)) {
    const double m = H(0, 0), a = H(0, 2), b = H(1, 2), inertia = H(2, 2);
    const double x3 = (r[2] - (a * r[0] + b * r[1]) / m) / (inertia - (a * a + b * b) / m);
    x << (r[0] - a * x3) / m, (r[1] - b * x3) / m, x3;
  } else {
    x = H.topLeftCorner(3, 3).partialPivLu().solve(r.head(3));
  }
  const Vec3 tau = r.tail(3) - H.bottomLeftCorner(3, 3) * x;
  for (int i = 0; i < 3; ++i) out[i] = tau[i];
}

void JumpLaw::ground_tracking(const Vec6& q, const Vec6& v, const Vec3& qd, const Vec3& vd, const Vec3& ad,
                              double* out) {
  const Vec3 a2c = ad + kp * (qd - q.tail(3)) + kd * (vd - v.tail(3));
  last_a2c = a2c;
  has_last_a2c = true;
  ground_torque(q.tail(4), v.tail(4), a2c, out);
}

double JumpLaw::within_friction(double ax, double az) const {
  if (friction_share < 0.0) return ax;
  const double room = friction_share * std::max(gravity + az, 0.0);
  return std::min(std::max(ax, -room), room);
}

bool JumpLaw::landing(double t, const Vec6& q6, const Vec6& v6, double* out) {
  const Eigen::Vector4d q = q6.tail(4), v = v6.tail(4);
  pinocchio::centerOfMass(ground, task_data, q, v, false);
  const double x = task_data.com[0][0], z = task_data.com[0][2];
  const double vx = task_data.vcom[0][0], vz = task_data.vcom[0][2];
  const double trunk = q[0] + q[1] + q[2] + q[3];
  const double trunk_rate = v[0] + v[1] + v[2] + v[3];
  const double elapsed = t - touchdown_time;
  double zd, dzd, ddzd;
  if (elapsed < landing_height.T) {
    landing_height.eval(elapsed, &zd, &dzd, &ddzd);
  } else {
    zd = rest_height;
    dzd = ddzd = 0.0;
  }
  const double az = ddzd + kp_height * (zd - z) + kd_height * (dzd - vz);
  const double at = kp_trunk * (trunk_hold - trunk) - kd_trunk * trunk_rate;
  const double ax = kp_stand * (middle - x) - kd_stand * vx;
  // GroundTaskSolver.solve
  pinocchio::crba(ground, task_data, q);
  symmetrize(task_data.M);
  const Eigen::Vector4d bias = pinocchio::nonLinearEffects(ground, task_data, q, v);
  const Mat& H = task_data.M;  // (references into the data: nothing below changes M or Jcom)
  const auto& jac = pinocchio::jacobianCenterOfMass(ground, task_data, q, false);
  pinocchio::centerOfMass(ground, task_data, q, v, Eigen::Vector4d::Zero().eval(), false);
  const Vec3 drift = task_data.acom[0];
  Eigen::Matrix4d lhs;
  lhs.row(0) = H.row(0);
  lhs.row(1) = jac.row(0);
  lhs.row(2) = jac.row(2);
  lhs.row(3).setOnes();
  Eigen::Vector4d rhs;
  rhs << -bias[0], within_friction(ax, az) - drift[0], az - drift[2], at;
  const Eigen::Vector4d acc = lhs.partialPivLu().solve(rhs);
  if (!acc.allFinite()) return false;  // singular (the Python law raises)
  const Eigen::Vector4d tau = H * acc + bias;
  for (int i = 0; i < 3; ++i) out[i] = tau[1 + i];
  return true;
}

bool JumpLaw::flat_accelerations(double ax, double az, double at, Vec6& acc) const {
  // J_G,x q̈ + drift_x = ax, J_G,z q̈ + drift_z = az, Σ q̈ = at over the joints (q̈1..3 = 0: the foot is fixed)
  Eigen::Matrix3d lhs;
  lhs.row(0) = flat_data.Ag.block(0, 3, 1, 3) / flat_mass;
  lhs.row(1) = flat_data.Ag.block(2, 3, 1, 3) / flat_mass;
  lhs.row(2).setOnes();
  const Vec3 rhs(ax - flat_bias[0] / flat_mass, az - flat_bias[2] / flat_mass, at);
  acc.setZero();
  acc.tail(3) = lhs.partialPivLu().solve(rhs);
  return acc.allFinite();  // false: singular (the Python law raises)
}

double JumpLaw::zmp(const Vec6& acc) const {
  // ḣ_G = A_G q̈ + Ȧ_G v about the COG: x_ZMP = x_G − (z_G ṗ_x − L̇_y) / (ṗ_z + M g)
  const Vec6 dh = flat_data.Ag * acc + flat_bias;
  const Vec3& c = flat_data.com[0];
  const double ldot = -dh[4];
  return c[0] - (c[2] * dh[0] - ldot) / (dh[2] + flat_mass * -air.gravity.linear()[2]);
}

bool JumpLaw::standing(double t, const Vec6& q, const Vec6& v, double* out) {
  // one pass gives the COG, the centroidal map A_G and its rate: p = A_G,lin v (so v_G = p / M),
  // J_G = A_G,lin / M, the COG's drift Ȧ_G,lin v / M, and ḣ_G for any q̈ (control/flat_stance.py reads the
  // same quantities from centerOfMass, jacobianCenterOfMass and the centroidal momentum's rate)
  // (Pinocchio 4.1 reads data.vcom[0] there without setting it; zero keeps Ȧ_G v exact — the term it adds to
  // the angular rows is Σ A_G,lin,i v_i × vcom = M v_G × vcom, zero for vcom = 0 as for vcom = v_G — though
  // Ȧ_G's angular rows alone then lack A_G,lin × v_G: only Ȧ_G v is used)
  flat_data.vcom[0].setZero();
  pinocchio::computeCentroidalMapTimeVariation(air, flat_data, q, v);
  flat_mass = flat_data.oYcrb[0].mass();
  flat_bias = flat_data.dAg * v;
  const Vec6 h = flat_data.Ag * v;
  const double x = flat_data.com[0][0], z = flat_data.com[0][2];
  const double vx = h[0] / flat_mass, vz = h[2] / flat_mass;
  const double trunk = q[2] + q[3] + q[4] + q[5], trunk_rate = v[2] + v[3] + v[4] + v[5];
  const double elapsed = t - stand_start;
  double p[3], dp[3], ddp[3];
  if (elapsed <= stand.T)
    stand.eval(elapsed, p, dp, ddp);
  else
    rise.eval(elapsed - stand.T, p, dp, ddp);
  double ax = ddp[0] + kp_stand * (p[0] - x) + kd_stand * (dp[0] - vx);
  double az = ddp[1] + kp_stand * (p[1] - z) + kd_stand * (dp[1] - vz);
  const double at = ddp[2] + kp_stand * (p[2] - trunk) + kd_stand * (dp[2] - trunk_rate);
  az = std::max(az, -0.5 * gravity);
  ax = within_friction(ax, az);
  const double c3 = std::cos(q[2]), s3 = std::sin(q[2]);
  const double tip = q[0], heel = q[0] + (c3 * r0x - s3 * r0z);
  const double margin = zmp_margin * std::abs(tip - heel);
  const double low = std::min(tip, heel) + margin, high = std::max(tip, heel) - margin;
  Vec6 acc;
  if (!flat_accelerations(ax, az, at, acc)) return false;
  const double z0 = zmp(acc);
  if (!(low <= z0 && z0 <= high)) {
    Vec6 shifted;
    if (!flat_accelerations(ax + 1.0, az, at, shifted)) return false;
    const double slope = zmp(shifted) - z0;
    if (slope != 0.0) {
      const double edge = std::min(std::max(z0, low), high);
      const double ax2 = ax + (edge - z0) / slope;
      if (!flat_accelerations(ax2, az, at, acc)) return false;
    }
  }
  const Vec& tau = pinocchio::rnea(air, flat_data, q, v, acc);
  for (int i = 0; i < 3; ++i) out[i] = tau[3 + i];
  return true;
}

bool JumpLaw::ready(double t, int kind) {
  if (kind == AIR) return flown && mode == FLIGHT && !stop.empty();
  if (flown) {
    if (kind == GROUND) return finish_flat && !landing_height.empty();
    return mode == STANDING && !stand.empty() && !rise.empty();  // (the Python mode entry sets both)
  }
  if (t <= plan_duration) return push.intervals > 0;
  return !stop.empty();
}

bool JumpLaw::torque(double t, int kind, const Vec6& q, const Vec6& v, double* out) {
  if (kind == AIR) {
    Vec3 acc;
    stop.feedforward(t - stop_start, kp, kd, acc.data());
    acc -= kp * q.tail(3) + kd * v.tail(3);
    if (!foot_turn.empty()) {
      double q3d, v3d, a3d;
      foot_turn.eval(t - stop_start, &q3d, &v3d, &a3d);
      acc[0] = -a3d + kp * (q[2] - q3d) + kd * (v[2] - v3d);
    }
    air_torque(q, v, acc, out);
    return true;
  }
  if (flown) {
    if (kind == GROUND) {
      mode = LANDING;
      return landing(t, q, v, out);
    }
    return standing(t, q, v, out);
  }
  Vec3 qd, vd, ad;
  if (t <= plan_duration) {
    mode = PUSH_OFF;
    double d[9];
    push.eval(t, d);
    qd << d[0], d[1], d[2];
    vd << d[3], d[4], d[5];
    ad << d[6], d[7], d[8];
  } else {
    stop.eval(t - stop_start, qd.data(), vd.data(), ad.data());
  }
  ground_tracking(q, v, qd, vd, ad, out);
  return true;
}

}  // namespace jumpbot
