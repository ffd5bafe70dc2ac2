// The planar chains' parameters for the generated ABA (see planar_aba.hpp).
#include "planar_aba.hpp"

#include "generated/aba_air.h"
#include "generated/aba_flat.h"
#include "generated/aba_ground.h"

#include <cmath>

namespace jumpbot {

namespace {

// |x| below this (relative to the entry's scale) is the plane's structural zero
constexpr double ZERO = 1e-14;

bool small(double x, double scale) { return std::abs(x) <= ZERO * scale; }

enum Kind { PX, PZ, RY_MINUS, OTHER };

Kind kind_of(const pinocchio::JointModel& joint) {
  const std::string name = joint.shortname();
  if (name == "JointModelPX") return PX;
  if (name == "JointModelPZ") return PZ;
  if (name == "JointModelRevoluteUnaligned") {
    const auto& axis = boost::get<pinocchio::JointModelRevoluteUnaligned>(joint).axis;
    if (axis[0] == 0.0 && axis[1] == -1.0 && axis[2] == 0.0) return RY_MINUS;
  }
  return OTHER;
}

}  // namespace

GeneratedAba planar_aba(const pinocchio::Model& model, std::vector<double>& p, std::string& why) {
  const int n = model.nq;
  std::vector<Kind> expected;
  GeneratedAba f = nullptr;
  if (n == 6) {
    expected = {PX, PZ, RY_MINUS, RY_MINUS, RY_MINUS, RY_MINUS};
    f = jumpbot_aba_air;
  } else if (n == 4) {
    expected = {RY_MINUS, RY_MINUS, RY_MINUS, RY_MINUS};
    f = jumpbot_aba_ground;
  } else if (n == 3) {
    expected = {RY_MINUS, RY_MINUS, RY_MINUS};
    f = jumpbot_aba_flat;
  } else {
    why = "no generated ABA for nq = " + std::to_string(n);
    return nullptr;
  }
  if (model.nv != n || int(model.njoints) != n + 1) {
    why = "not a chain of one-DOF joints";
    return nullptr;
  }
  p.assign(12 * n + 2, 0.0);
  for (int k = 0; k < n; ++k) {
    const int i = k + 1;
    const std::string at = "joint " + model.names[i] + ": ";
    if (int(model.parents[i]) != k || model.joints[i].idx_q() != k || model.joints[i].idx_v() != k) {
      why = at + "not a serial chain in coordinate order";
      return nullptr;
    }
    if (kind_of(model.joints[i]) != expected[k]) {
      why = at + "type " + model.joints[i].shortname() + " is not the generated chain's";
      return nullptr;
    }
    const auto& M = model.jointPlacements[i];
    const auto& R = M.rotation();
    const auto& t = M.translation();
    const double scale = 1.0 + t.norm();
    if (!(small(R(0, 1), 1) && small(R(1, 0), 1) && small(R(1, 2), 1) && small(R(2, 1), 1) &&
          small(R(1, 1) - 1.0, 1) && small(R(0, 0) - R(2, 2), 1) && small(R(0, 2) + R(2, 0), 1) &&
          small(t[1], scale))) {
      why = at + "placement is not a turn about y in the x-z plane";
      return nullptr;
    }
    const auto& Y = model.inertias[i];
    const auto& c = Y.lever();
    const auto& I = Y.inertia().data();  // (xx, xy, yy, xz, yz, zz)
    const double inertia_scale = I.cwiseAbs().maxCoeff() + 1e-300;
    if (!(small(c[1], 1.0 + c.norm()) && small(I[1], inertia_scale) && small(I[4], inertia_scale))) {
      why = at + "body is not symmetric about the x-z plane";
      return nullptr;
    }
    double* q = p.data() + 12 * k;
    q[0] = R(0, 0);
    q[1] = R(0, 2);
    q[2] = t[0];
    q[3] = t[2];
    q[4] = Y.mass();
    q[5] = c[0];
    q[6] = c[2];
    q[7] = I[0];
    q[8] = I[3];
    q[9] = I[2];
    q[10] = I[5];
    q[11] = model.armature[k];
  }
  const auto& g = model.gravity;
  if (!(g.linear()[1] == 0.0 && g.angular().isZero(0.0))) {
    why = "gravity is not in the x-z plane";
    return nullptr;
  }
  p[12 * n] = g.linear()[0];
  p[12 * n + 1] = g.linear()[2];
  why.clear();
  return f;
}

}  // namespace jumpbot
