// Writes the ABA of the three phase models as C code (CasADi's code generation of Pinocchio's own
// pinocchio::aba templated on casadi::SX): cpp/generated/aba_{air,ground,flat}.c. Run by
// scripts/generate_dynamics.py; the generated files are committed (the normal build needs no CasADi).
//
// The models are serial planar chains in the x-z plane (the joints turn about ±y or slide along x, z);
// their parameters are the function's inputs, so one file serves every robot of that structure:
//   p per joint (12): placement (c, s, x, z) of R_y = [[c,0,s],[0,1,0],[-s,0,c]], translation (x, 0, z);
//                     inertia (m, cx, cz, Ixx, Ixz, Iyy, Izz) about the COG (cx, 0, cz); armature;
//   then gravity (gx, gz).
// Inputs: q (nq), v (nq), tau (nq), p (12 nq + 2); output: ddq (nq).
#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>

#include <casadi/casadi.hpp>

#include <iostream>
#include <string>
#include <vector>

using SX = casadi::SX;
using Model = pinocchio::ModelTpl<SX>;
using Data = pinocchio::DataTpl<SX>;

enum Kind { PX, PZ, RY_MINUS };

static void generate(const std::string& name, const std::vector<Kind>& kinds, const std::string& dir) {
  const int n = int(kinds.size());
  SX q = SX::sym("q", n), v = SX::sym("v", n), tau = SX::sym("tau", n), p = SX::sym("p", 12 * n + 2);
  Model model;
  using SE3 = pinocchio::SE3Tpl<SX>;
  using Inertia = pinocchio::InertiaTpl<SX>;
  const SX zero = SX(0.0), one = SX(1.0);
  for (int i = 0; i < n; ++i) {
    auto P = [&](int k) { return SX(p(12 * i + k)); };
    SE3::Matrix3 R;
    R << P(0), zero, P(1), zero, one, zero, -P(1), zero, P(0);
    SE3::Vector3 t(P(2), zero, P(3));
    const SE3 placement(R, t);
    pinocchio::JointIndex id = 0;
    const std::string joint = "j" + std::to_string(i);
    if (kinds[i] == PX)
      id = model.addJoint(i, pinocchio::JointModelPrismaticTpl<SX, 0, 0>(), placement, joint);
    else if (kinds[i] == PZ)
      id = model.addJoint(i, pinocchio::JointModelPrismaticTpl<SX, 0, 2>(), placement, joint);
    else
      id = model.addJoint(
        i, pinocchio::JointModelRevoluteUnalignedTpl<SX>(zero, -one, zero), placement, joint);
    const Inertia::Symmetric3 I(P(7), zero, P(9), P(8), zero, P(10));  // (xx, xy, yy, xz, yz, zz)
    model.appendBodyToJoint(id, Inertia(P(4), Inertia::Vector3(P(5), zero, P(6)), I), SE3::Identity());
    model.armature[i] = P(11);
  }
  model.gravity.linear() << SX(p(12 * n)), zero, SX(p(12 * n + 1));
  Data data(model);
  Model::ConfigVectorType qs(n), vs(n), ts(n);
  for (int i = 0; i < n; ++i) {
    qs[i] = q(i);
    vs[i] = v(i);
    ts[i] = tau(i);
  }
  pinocchio::aba(model, data, qs, vs, ts);
  SX ddq = SX::zeros(n);
  for (int i = 0; i < n; ++i) ddq(i) = data.ddq[i];
  casadi::Function f("jumpbot_aba_" + name, {q, v, tau, p}, {ddq});
  std::cerr << name << ": " << f.n_instructions() << " instructions, work " << f.sz_w() << "\n";
  casadi::Dict options{{"with_header", true}, {"casadi_real", "double"}, {"casadi_int", "long long int"},
                       {"prefix", std::string("jumpbot_aba_") + name + "_"}};
  casadi::CodeGenerator gen("aba_" + name + ".c", options);
  gen.add(f);
  gen.generate(dir + "/");
}

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : ".";
  generate("air", {PX, PZ, RY_MINUS, RY_MINUS, RY_MINUS, RY_MINUS}, dir);
  generate("ground", {RY_MINUS, RY_MINUS, RY_MINUS, RY_MINUS}, dir);
  generate("flat", {RY_MINUS, RY_MINUS, RY_MINUS}, dir);
  return 0;
}
