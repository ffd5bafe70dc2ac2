// The plant: envelope, phase dynamics, floor forces, guard vectors, Dormand–Prince steps (see core.hpp).
#include "core.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/serialization.hpp>

#include <cmath>

namespace jumpbot {

pinocchio::Model model_from_binary(const char* bytes, size_t size) {
  boost::asio::streambuf buffer;
  buffer.sputn(bytes, std::streamsize(size));
  pinocchio::Model model;
  model.loadFromBinary(buffer);
  return model;
}

// -- the envelope ------------------------------------------------------------------------------------
static const double SMOOTH_SPEED = 1e-3;

void Envelope::ends(int j, double w, double& t_lo, double& t_hi) const {
  const auto& f = fast[j];
  const double driving = f[0], braking = f[1], back_emf = f[2], free = f[3], i_max = f[4], b = f[5], c = f[6];
  const double e = back_emf * w;
  double hi = free - e;
  if (hi > i_max) hi = i_max;
  double lo = -free - e;
  if (lo < -i_max) lo = -i_max;
  if (hi < lo) hi = lo = hi > 0 ? i_max : -i_max;
  double s = w / SMOOTH_SPEED;
  s = s < -1.0 ? -1.0 : (s > 1.0 ? 1.0 : s);
  const double friction = b * w + c * s;
  t_hi = hi * (driving + (braking - driving) * (hi > 0.0 ? std::max(-s, 0.0) : std::max(s, 0.0))) - friction;
  t_lo = lo * (driving + (braking - driving) * (lo < 0.0 ? std::max(s, 0.0) : std::max(-s, 0.0))) - friction;
}

bool Envelope::clip(const double* raw, const double* omega, double* out) const {
  bool bound = false;
  for (int j = 0; j < 3; ++j) {
    const double t = raw[j];
    out[j] = t;
    if (!geared) {
      if (t > limit[j]) {
        out[j] = limit[j];
        bound = true;
      } else if (t < -limit[j]) {
        out[j] = -limit[j];
        bound = true;
      }
      continue;
    }
    const auto& f = fast[j];
    const double w = omega[j];
    const double speed = w < 0.0 ? -w : w;
    double current = f[3] - f[2] * speed;
    if (current > f[4]) current = f[4];
    const double safe = f[0] * current - f[5] * speed - f[6];
    if (-safe <= t && t <= safe) continue;
    double lo, hi;
    ends(j, w, lo, hi);
    if (t > hi) {
      out[j] = hi;
      bound = true;
    } else if (t < lo) {
      out[j] = lo;
      bound = true;
    }
  }
  return bound;
}

// -- the floor --------------------------------------------------------------------------------------
void Floor::heel_offset(double q3, double& x, double& z) const {
  const double c = std::cos(q3), s = std::sin(q3);
  x = c * r0x - s * r0z;
  z = s * r0x + c * r0z;
}

// -- phases -----------------------------------------------------------------------------------------
void PhaseDynamics::setup(int kind_, const pinocchio::Model& m) {
  kind = kind_;
  model = m;
  data = pinocchio::Data(model);
  nq = model.nq;
  first = 6 - nq;
  q_air.setZero();
  tau = Vec::Zero(nq);
  generated = planar_aba(model, parameters, generated_why);
}

void PhaseDynamics::aba(const double* q, const double* v, const double* tau_, double* ddq) {
  if (generated) {
    const double* arg[4] = {q, v, tau_, parameters.data()};
    double* res[1] = {ddq};
    generated(arg, res, nullptr, nullptr, 0);
    return;
  }
  Eigen::Map<const Vec> qq(q, nq), vv(v, nq), tt(tau_, nq);
  pinocchio::aba(model, data, qq, vv, tt);
  for (int i = 0; i < nq; ++i) ddq[i] = data.ddq[i];
}

const Vec6& PhaseDynamics::air_q(const double* y) {
  for (int i = first; i < 6; ++i) q_air[i] = y[i - first];
  return q_air;
}

void PhaseDynamics::air_state(const double* y, Vec6& q, Vec6& v) const {
  q = q_air;
  v.setZero();
  for (int i = first; i < 6; ++i) {
    q[i] = y[i - first];
    v[i] = y[nq + i - first];
  }
}

void PhaseDynamics::rhs(const double* y, const double* raw, const Envelope& env, const double* held,
                        double* dy) {
  const int a = nq - 3;
  if (env.geared) {
    double out[3];
    env.clip(raw, y + nq + a, out);
    for (int j = 0; j < 3; ++j) tau[a + j] = out[j];
  } else {
    for (int j = 0; j < 3; ++j) tau[a + j] = held[j];
  }
  for (int i = 0; i < nq; ++i) dy[i] = y[nq + i];
  aba(y, y + nq, tau.data(), dy + nq);
}

// -- floor forces and guards ------------------------------------------------------------------------
void Plant::contact_forces(int kind, const double* y, const double* dy, double* out) {
  for (int i = 0; i < 4; ++i) out[i] = 0.0;
  if (kind == AIR) return;
  PhaseDynamics& p = phases[kind];
  Vec6 q, v, a;
  v.setZero();
  a.setZero();
  if (kind == GROUND) {  // TipContact.reaction: RNEA on the padded state, the tip at the origin
    q.setZero();
    for (int i = 0; i < 4; ++i) {
      q[2 + i] = y[i];
      v[2 + i] = y[4 + i];
      a[2 + i] = dy[4 + i];
    }
    const Vec& f = pinocchio::rnea(air, air_data, q, v, a);
    out[0] = f[0];
    out[1] = f[1];
    return;
  }
  q = p.air_q(y);  // FlatPhase.contact_forces
  for (int i = 0; i < 3; ++i) {
    v[3 + i] = y[3 + i];
    a[3 + i] = dy[3 + i];
  }
  const Vec& f = pinocchio::rnea(air, air_data, q, v, a);
  const double fx = f[0], fz = f[1], moment = f[2];
  const double heel_z = moment / floor.heel_x;
  const double tip_z = fz - heel_z;
  const double load = tip_z + heel_z;
  const double share = load > 0.0 ? tip_z / load : 1.0;
  out[0] = fx * share;
  out[1] = tip_z;
  out[2] = fx * (1.0 - share);
  out[3] = heel_z;
}

void Plant::guard_values(int kind, const double* y, const double* dy, double* out, bool torque_dependent_only,
                         double* forces) {
  PhaseDynamics& p = phases[kind];
  const Vec6 q = p.air_q(y);
  double local[4] = {0, 0, 0, 0};
  double* force = forces ? forces : local;
  if (p.reads_forces) contact_forces(kind, y, dy, force);
  bool kinematics = false;
  const double mu = floor.mu, eps = floor.eps;
  const size_t m = p.kinds.size();
  for (size_t j = 0; j < m; ++j) {
    if (torque_dependent_only && !p.force[j]) continue;
    double value = 0.0;
    switch (p.kinds[j]) {
      case FRAME_Z:
        if (!kinematics) {  // (the joints' placements once, then only the frames watched)
          pinocchio::forwardKinematics(air, air_data, q);
          kinematics = true;
        }
        value = pinocchio::updateFramePlacement(air, air_data, p.index[j]).translation()[2];
        break;
      case Q_LOWER: value = q[p.index[j]] - p.param[j]; break;
      case Q_UPPER: value = p.param[j] - q[p.index[j]]; break;
      case TIP_HEIGHT: value = q[1]; break;
      case HEEL_HEIGHT: {
        double x, z;
        floor.heel_offset(q[2], x, z);
        value = q[1] + z;
        break;
      }
      case NORMAL_TIP: value = force[1] + eps; break;
      case NORMAL_HEEL: value = force[3] + eps; break;
      case FRICTION_TIP: value = mu * force[1] - std::abs(force[0]) + eps; break;
      case FRICTION_HEEL: value = mu * force[3] - std::abs(force[2]) + eps; break;
      case FRICTION_FOOT: {
        const double fx = force[0] + force[2], fz = force[1] + force[3];
        value = mu * fz - std::abs(fx) + eps;
        break;
      }
    }
    out[j] = value * p.sign[j];
  }
}

// -- Dormand–Prince 5(4) ----------------------------------------------------------------------------
const double DormandPrince::C[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
const double DormandPrince::A[7][7] = {
    {0, 0, 0, 0, 0, 0, 0},
    {1.0 / 5, 0, 0, 0, 0, 0, 0},
    {3.0 / 40, 9.0 / 40, 0, 0, 0, 0, 0},
    {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0, 0, 0},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0, 0, 0},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656, 0, 0},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0}};
const double DormandPrince::E[7] = {-71.0 / 57600, 0.0, 71.0 / 16695, -71.0 / 1920, 17253.0 / 339200,
                                    -22.0 / 525, 1.0 / 40};

double DormandPrince::step(Plant& plant, int kind, const double* raw, const double* held, const double* y,
                           double h, const double* k1, int n, double* k, double* y1, double* ytmp) {
  PhaseDynamics& p = plant.phases[kind];
  for (int j = 0; j < n; ++j) k[j] = k1[j];
  for (int i = 1; i < 6; ++i) {
    for (int j = 0; j < n; ++j) {
      double s = 0.0;
      for (int l = 0; l < i; ++l) s += (h * A[i][l]) * k[l * n + j];
      ytmp[j] = y[j] + s;
    }
    p.rhs(ytmp, raw, plant.envelope, held, k + i * n);
  }
  for (int j = 0; j < n; ++j) {
    double s = 0.0;
    for (int l = 0; l < 6; ++l) s += (h * A[6][l]) * k[l * n + j];
    y1[j] = y[j] + s;
  }
  p.rhs(y1, raw, plant.envelope, held, k + 6 * n);
  double sum = 0.0;
  for (int j = 0; j < n; ++j) {
    double e = 0.0;
    for (int l = 0; l < 7; ++l) e += E[l] * k[l * n + j];
    e /= plant.atol + plant.rtol * std::abs(y1[j]);
    sum += e * e;
  }
  return h * std::sqrt(sum) * (1.0 / std::sqrt(double(n)));
}

double DormandPrince::new_step_size(double h, double err, bool after_reject) {
  double factor = err == 0.0 ? 10.0 : 0.9 * std::pow(err, -1.0 / 5.0);
  factor = std::min(std::max(factor, 0.2), after_reject ? 1.0 : 10.0);
  return h * factor;
}

}  // namespace jumpbot
