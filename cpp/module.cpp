// nanobind module jumpbot_pin.compiled._core: the plant, the fast loop, the jump law and a Python command.
#include "core.hpp"

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/tuple.h>

#include <chrono>
#include <limits>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace nb = nanobind;
using namespace jumpbot;
using Array = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using Array2 = nb::ndarray<nb::numpy, double, nb::ndim<2>>;
using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using In3 = nb::ndarray<const double, nb::ndim<3>, nb::c_contig, nb::device::cpu>;

static Array array(const double* data, size_t n) {
  double* copy = new double[n];
  std::copy(data, data + n, copy);
  nb::capsule owner(copy, [](void* p) noexcept { delete[] (double*)p; });
  return Array(copy, {n}, owner);
}

static Array2 array2(const double* data, size_t rows, size_t cols) {
  double* copy = new double[rows * cols];
  std::copy(data, data + rows * cols, copy);
  nb::capsule owner(copy, [](void* p) noexcept { delete[] (double*)p; });
  return Array2(copy, {rows, cols}, owner);
}

static void need(const In& a, size_t n, const char* name) {
  if (a.shape(0) != n) throw nb::value_error((std::string(name) + ": wrong length").c_str());
}

// A Python controller as the loop's command: callable(t, kind, q (6,), v (6,)) -> (3,) float64 array.
struct PythonCommand : Command {
  nb::callable call;
  explicit PythonCommand(nb::callable c) : call(std::move(c)) {}
  bool torque(double t, int kind, const Vec6& q, const Vec6& v, double* out) override {
    nb::object r = call(t, kind, array(q.data(), 6), array(v.data(), 6));
    auto a = nb::cast<In>(r);
    if (a.shape(0) != 3) throw nb::value_error("the command callback must return 3 numbers");
    for (int j = 0; j < 3; ++j) out[j] = a.data()[j];
    return true;
  }
};

static PhaseDynamics& phase_of(Plant& p, int kind) {
  if (kind < AIR || kind > FLAT) throw nb::value_error("kind: expected 0 (air), 1 (ground) or 2 (flat)");
  return p.phases[kind];
}

static pinocchio::Model model(const nb::bytes& b) { return model_from_binary(b.c_str(), b.size()); }

static void set_quintic(Quintic& target, double T, In2 c) {
  if (c.shape(0) != 6) throw nb::value_error("a quintic has 6 coefficient rows");
  target.T = T;
  target.m = int(c.shape(1));
  target.c.assign(c.data(), c.data() + 6 * c.shape(1));
}

NB_MODULE(_core, m) {
  m.doc() = "jumpbot_pin's compiled core (see cpp/core.hpp)";
  // A simulator kept in a script's globals outlives nanobind's own teardown at interpreter exit; the
  // report nanobind prints then is about that order, not a leak (run-to-run, instances are collected).
  nb::set_leak_warnings(false);
  m.attr("PINOCCHIO_VERSION") = JUMPBOT_PINOCCHIO_VERSION;
  m.attr("EIGEN_VERSION") = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
                            "." + std::to_string(EIGEN_MINOR_VERSION);
  m.attr("SIZEOF_DATA") = sizeof(pinocchio::Data);

  nb::class_<Plant>(m, "Plant")
      .def("__init__",
           [](Plant* p, nb::bytes air, nb::bytes ground, nb::bytes flat) {
             new (p) Plant();
             p->air = model(air);
             p->air_data = pinocchio::Data(p->air);
             p->phases[AIR].setup(AIR, p->air);
             p->phases[GROUND].setup(GROUND, model(ground));
             p->phases[FLAT].setup(FLAT, model(flat));
           },
           "the air, ground and flat-foot models as compiled.model_bytes")
      .def("set_envelope",
           [](Plant& p, bool geared, In limit, In2 fast) {
             need(limit, 3, "limit");
             p.envelope.geared = geared;
             for (int j = 0; j < 3; ++j) p.envelope.limit[j] = limit.data()[j];
             if (geared) {
               if (fast.shape(0) != 3 || fast.shape(1) != 7) throw nb::value_error("fast: expected (3, 7)");
               for (int j = 0; j < 3; ++j)
                 for (int i = 0; i < 7; ++i) p.envelope.fast[j][i] = fast.data()[j * 7 + i];
             }
           })
      .def("set_floor",
           [](Plant& p, double mu, double eps, double r0x, double r0z, double heel_x) {
             p.floor = Floor{mu, eps, r0x, r0z, heel_x};
           })
      .def("set_state_only",
           [](Plant& p, int kind, std::vector<int> flags) {
             PhaseDynamics& ph = p.phases[kind];
             if (flags.size() != ph.kinds.size()) throw nb::value_error("state_only: one flag per guard");
             ph.state_only.assign(flags.begin(), flags.end());
           })
      .def("generated_aba",
           [](Plant& p, int kind) {
             const PhaseDynamics& ph = phase_of(p, kind);
             return nb::make_tuple(ph.generated != nullptr, ph.generated_why);
           },
           "(whether the phase's ABA is the generated code, why not)")
      .def("set_generated_aba",
           [](Plant& p, bool on) {
             for (PhaseDynamics& ph : p.phases)
               ph.generated = on ? planar_aba(ph.model, ph.parameters, ph.generated_why) : nullptr;
           },
           "use the generated ABA where the model fits it (True, the default) or pinocchio::aba everywhere")
      .def("time_rhs",
           [](Plant& p, int kind, In y, In raw, In held, int calls) {
             // ns for one right-hand side of the phase (its ABA and the envelope), best of 5 rounds
             PhaseDynamics& ph = phase_of(p, kind);
             const int ny = 2 * ph.nq;
             need(y, ny, "y");
             need(raw, 3, "raw");
             need(held, 3, "held");
             std::vector<double> dy(ny);
             double best = 1e300;
             for (int round = 0; round < 5; ++round) {
               const auto t0 = std::chrono::steady_clock::now();
               for (int i = 0; i < calls; ++i) ph.rhs(y.data(), raw.data(), p.envelope, held.data(), dy.data());
               const auto t1 = std::chrono::steady_clock::now();
               best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / calls);
             }
             return best;
           })
      .def("set_tolerances", [](Plant& p, double rtol, double atol) { p.rtol = rtol; p.atol = atol; })
      .def("set_pinned",
           [](Plant& p, int kind, double x, double z, double foot_angle) {
             PhaseDynamics& ph = p.phases[kind];
             ph.q_air[0] = x;
             ph.q_air[1] = z;
             if (kind == FLAT) ph.q_air[2] = foot_angle;
           })
      .def("set_guards",
           [](Plant& p, int kind, std::vector<int> kinds, std::vector<int> index, std::vector<double> param,
              std::vector<double> sign, std::vector<int> geometric, std::vector<int> force) {
             PhaseDynamics& ph = p.phases[kind];
             const size_t n = kinds.size();
             if (index.size() != n || param.size() != n || sign.size() != n || geometric.size() != n ||
                 force.size() != n)
               throw nb::value_error("guards: lists of different lengths");
             ph.kinds = kinds;
             ph.index = index;
             ph.param = param;
             ph.sign = sign;
             ph.geometric.assign(geometric.begin(), geometric.end());
             ph.force.assign(force.begin(), force.end());
             ph.state_only.assign(n, 0);
             ph.reads_forces = false;
             for (int k : kinds)
               if (k >= NORMAL_TIP) ph.reads_forces = true;
           })
      .def("rhs",
           [](Plant& p, int kind, In y, In raw, In held) {
             const int ny = 2 * phase_of(p, kind).nq;
             need(y, ny, "y");
             need(raw, 3, "raw");
             need(held, 3, "held");
             std::vector<double> dy(ny);
             p.phases[kind].rhs(y.data(), raw.data(), p.envelope, held.data(), dy.data());
             return array(dy.data(), ny);
           })
      .def("contact_forces",
           [](Plant& p, int kind, In y, In dy) {
             double out[4];
             p.contact_forces(kind, y.data(), dy.data(), out);
             return array(out, 4);
           })
      .def("guard_values",
           [](Plant& p, int kind, In y, In dy) {
             std::vector<double> out(p.phases[kind].kinds.size());
             p.guard_values(kind, y.data(), dy.data(), out.data());
             return array(out.data(), out.size());
           })
      .def("step",
           [](Plant& p, int kind, In y, double h, In k1, In raw, In held) {
             const int ny = 2 * p.phases[kind].nq;
             need(y, ny, "y");
             std::vector<double> k(7 * ny), y1(ny), tmp(ny);
             const double err = DormandPrince::step(p, kind, raw.data(), held.data(), y.data(), h, k1.data(), ny,
                                                    k.data(), y1.data(), tmp.data());
             return nb::make_tuple(array(y1.data(), ny), err, array2(k.data(), 7, ny));
           })
      .def("derived",
           [](Plant& p, In2 q, In2 v, In2 contact, std::vector<int> on_floor, double mass, double g0) {
             // simulation/log.py derived_quantities: COG, its velocity p / M, the ZMP, the energy (rotors too)
             const size_t n = q.shape(0);
             if (v.shape(0) != n || contact.shape(0) != n || on_floor.size() != n || q.shape(1) != 6 ||
                 v.shape(1) != 6 || contact.shape(1) != 4)
               throw nb::value_error("derived: inconsistent shapes");
             std::vector<double> com(2 * n), vcom(2 * n), zmp(n), energy(n);
             const Vec armature = p.air.armature;
             for (size_t i = 0; i < n; ++i) {
               Eigen::Map<const Vec> qi(q.data() + 6 * i, 6), vi(v.data() + 6 * i, 6);
               const double* f = contact.data() + 4 * i;
               pinocchio::computeCentroidalMomentum(p.air, p.air_data, qi, vi);
               const Vec3 c = p.air_data.com[0];
               const Vec3 lin = p.air_data.hg.linear();
               const double load = f[1] + f[3];
               zmp[i] = std::numeric_limits<double>::quiet_NaN();
               if (on_floor[i] && load > 0.0) {
                 double hx, hz;
                 p.floor.heel_offset(qi[2], hx, hz);
                 zmp[i] = (qi[0] * f[1] + (qi[0] + hx) * f[3]) / load;
               }
               com[2 * i] = c[0];
               com[2 * i + 1] = c[2];
               vcom[2 * i] = lin[0] / mass;
               vcom[2 * i + 1] = lin[2] / mass;
               double rotors = 0.0;
               for (int j = 0; j < 6; ++j) rotors += armature[j] * (vi[j] * vi[j]);
               energy[i] = pinocchio::computeKineticEnergy(p.air, p.air_data, qi, vi) + 0.5 * rotors +
                           mass * g0 * c[2];
             }
             return nb::make_tuple(array2(com.data(), n, 2), array2(vcom.data(), n, 2), array(zmp.data(), n),
                                   array(energy.data(), n));
           })
      .def("aba_air",
           [](Plant& p, In q, In v, In tau) {
             Eigen::Map<const Vec> qq(q.data(), 6), vv(v.data(), 6), tt(tau.data(), 6);
             pinocchio::aba(p.air, p.air_data, qq, vv, tt);
             return array(p.air_data.ddq.data(), 6);
           })
      .def("aba_air_rk4_loop",
           [](Plant& p, In q0, In v0, In tau, double h, int steps) {
             // the bare loop of the benchmarks: RK4 of q̈ = ABA(q, q̇, τ) with a fixed τ, in C++
             Vec6 q = Eigen::Map<const Vec>(q0.data(), 6), v = Eigen::Map<const Vec>(v0.data(), 6);
             const Vec6 t = Eigen::Map<const Vec>(tau.data(), 6);
             auto a = [&](const Vec6& qq, const Vec6& vv) -> Vec6 {
               pinocchio::aba(p.air, p.air_data, qq, vv, t);
               return p.air_data.ddq;
             };
             for (int i = 0; i < steps; ++i) {
               const Vec6 k1v = a(q, v), k1q = v;
               const Vec6 k2q = v + 0.5 * h * k1v, k2v = a(q + 0.5 * h * k1q, v + 0.5 * h * k1v);
               const Vec6 k3q = v + 0.5 * h * k2v, k3v = a(q + 0.5 * h * k2q, v + 0.5 * h * k2v);
               const Vec6 k4q = v + h * k3v, k4v = a(q + h * k3q, v + h * k3v);
               q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
               v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
             }
             return nb::make_tuple(array(q.data(), 6), array(v.data(), 6));
           });

  nb::class_<Command>(m, "Command");
  nb::class_<PythonCommand, Command>(m, "PythonCommand").def(nb::init<nb::callable>());

  nb::class_<JumpLaw, Command>(m, "JumpLaw")
      .def("__init__",
           [](JumpLaw* law, nb::bytes ground, nb::bytes air) {
             new (law) JumpLaw();
             law->setup(model(ground), model(air));
           })
      .def_rw("kp", &JumpLaw::kp)
      .def_rw("kd", &JumpLaw::kd)
      .def_rw("gravity", &JumpLaw::gravity)
      .def_rw("kp_height", &JumpLaw::kp_height)
      .def_rw("kd_height", &JumpLaw::kd_height)
      .def_rw("kp_trunk", &JumpLaw::kp_trunk)
      .def_rw("kd_trunk", &JumpLaw::kd_trunk)
      .def_rw("kp_stand", &JumpLaw::kp_stand)
      .def_rw("kd_stand", &JumpLaw::kd_stand)
      .def_rw("friction_share", &JumpLaw::friction_share)
      .def_rw("zmp_margin", &JumpLaw::zmp_margin)
      .def_rw("middle", &JumpLaw::middle)
      .def_rw("r0x", &JumpLaw::r0x)
      .def_rw("r0z", &JumpLaw::r0z)
      .def_rw("finish_flat", &JumpLaw::finish_flat)
      .def_rw("plan_duration", &JumpLaw::plan_duration)
      .def_rw("mode", &JumpLaw::mode)
      .def_rw("flown", &JumpLaw::flown)
      .def_rw("stop_start", &JumpLaw::stop_start)
      .def_rw("touchdown_time", &JumpLaw::touchdown_time)
      .def_rw("rest_height", &JumpLaw::rest_height)
      .def_rw("trunk_hold", &JumpLaw::trunk_hold)
      .def_rw("stand_start", &JumpLaw::stand_start)
      .def("set_push",
           [](JumpLaw& law, double start, double step, In3 coefficients, In first, In last) {
             Hermite& h = law.push;
             h.start = start;
             h.step = step;
             h.intervals = int(coefficients.shape(0));
             h.rows = int(coefficients.shape(1));
             if (h.rows != 9 || coefficients.shape(2) != 4) throw nb::value_error("push: expected (n, 9, 4)");
             h.coefficients.assign(coefficients.data(), coefficients.data() + coefficients.size());
             h.first.assign(first.data(), first.data() + first.size());
             h.last.assign(last.data(), last.data() + last.size());
           })
      .def("set_profile",
           [](JumpLaw& law, const std::string& name, double T, nb::object coefficients) {
             Quintic* q = name == "stop"             ? &law.stop
                          : name == "foot_turn"      ? &law.foot_turn
                          : name == "landing_height" ? &law.landing_height
                          : name == "stand"          ? &law.stand
                          : name == "rise"           ? &law.rise
                                                     : nullptr;
             if (q == nullptr) throw nb::value_error("unknown profile");
             if (coefficients.is_none()) {
               *q = Quintic();
               return;
             }
             set_quintic(*q, T, nb::cast<In2>(coefficients));
           },
           nb::arg("name"), nb::arg("duration"), nb::arg("coefficients").none())
      .def("get_last_a2c",
           [](JumpLaw& law) -> nb::object {
             if (!law.has_last_a2c) return nb::none();
             return nb::cast(array(law.last_a2c.data(), 3));
           })
      .def(
          "set_last_a2c",
          [](JumpLaw& law, nb::object value) {
            if (value.is_none()) {
              law.has_last_a2c = false;
              return;
            }
            auto a = nb::cast<In>(value);
            need(a, 3, "last_a2c");
            law.last_a2c = Eigen::Map<const Vec>(a.data(), 3);
            law.has_last_a2c = true;
          },
          nb::arg("value").none())
      .def("time_torque",
           [](JumpLaw& law, double t, int kind, In q, In v, int calls) {
             // ns per compiled law call at (t, q, v), best of 5 rounds (the benchmark of the controller step)
             const Vec6 qq = Eigen::Map<const Vec>(q.data(), 6), vv = Eigen::Map<const Vec>(v.data(), 6);
             double out[3], best = 1e300, sink = 0.0;
             for (int round = 0; round < 5; ++round) {
               const auto t0 = std::chrono::steady_clock::now();
               for (int i = 0; i < calls; ++i) {
                 law.torque(t, kind, qq, vv, out);
                 sink += out[0];
               }
               const auto t1 = std::chrono::steady_clock::now();
               best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / calls);
             }
             return nb::make_tuple(best, sink);
           })
      .def("time_pinocchio_calls",
           [](JumpLaw& law, int kind, In q, In v, int calls) {
             // ns for the Pinocchio calls alone that one law call makes in this mode (same models, data)
             const Vec6 qq = Eigen::Map<const Vec>(q.data(), 6), vv = Eigen::Map<const Vec>(v.data(), 6);
             const Eigen::Vector4d qg = qq.tail(4), vg = vv.tail(4), zero4 = Eigen::Vector4d::Zero();
             const Vec6 zero6 = Vec6::Zero();
             double best = 1e300, sink = 0.0;
             for (int round = 0; round < 5; ++round) {
               const auto t0 = std::chrono::steady_clock::now();
               for (int i = 0; i < calls; ++i) {
                 if (kind == AIR) {
                   pinocchio::crba(law.air, law.air_data, qq);
                   sink += pinocchio::rnea(law.air, law.air_data, qq, vv, zero6)[0];
                 } else if (!law.flown) {
                   pinocchio::crba(law.ground, law.ground_data, qg);
                   sink += pinocchio::rnea(law.ground, law.ground_data, qg, vg, zero4)[0];
                 } else if (kind == GROUND) {
                   pinocchio::centerOfMass(law.ground, law.task_data, qg, vg, false);
                   pinocchio::crba(law.ground, law.task_data, qg);
                   sink += pinocchio::nonLinearEffects(law.ground, law.task_data, qg, vg)[0];
                   sink += pinocchio::jacobianCenterOfMass(law.ground, law.task_data, qg, false)(0, 0);
                   pinocchio::centerOfMass(law.ground, law.task_data, qg, vg, zero4, false);
                 } else {
                   sink += pinocchio::computeCentroidalMapTimeVariation(law.air, law.flat_data, qq, vv)(0, 0);
                   sink += pinocchio::rnea(law.air, law.flat_data, qq, vv, zero6)[0];
                 }
               }
               const auto t1 = std::chrono::steady_clock::now();
               best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / calls);
             }
             return nb::make_tuple(best, sink);
           })
      .def("ready", &JumpLaw::ready)
      .def("torque", [](JumpLaw& law, double t, int kind, In q, In v) -> nb::object {
        need(q, 6, "q");
        need(v, 6, "v");
        const Vec6 qq = Eigen::Map<const Vec>(q.data(), 6), vv = Eigen::Map<const Vec>(v.data(), 6);
        double out[3];
        if (!law.torque(t, kind, qq, vv, out)) return nb::none();
        return nb::cast(array(out, 3));
      });

  nb::class_<FastLoop>(m, "FastLoop")
      .def("__init__",
           [](FastLoop* f, Plant& plant, Command& command, double rate, double t_final) {
             new (f) FastLoop();
             f->plant = &plant;
             f->command = &command;
             f->rate = rate;
             f->t_final = t_final;
           },
           nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>())
      .def("set_held",
           [](FastLoop& f, In raw, In omega, In tau, bool within, std::vector<int> clipping, bool clipping_any,
              std::vector<long long> clips) {
             for (int j = 0; j < 3; ++j) {
               f.held.raw[j] = raw.data()[j];
               f.held.omega[j] = omega.data()[j];
               f.held.tau[j] = tau.data()[j];
               f.clipping[j] = clipping.at(j) != 0;
               f.clips[j] = clips.at(j);
             }
             f.held.within = within;
             f.clipping_any = clipping_any;
           })
      .def("held",
           [](FastLoop& f, bool previous) {
             const Held& h = previous ? f.before : f.held;
             return nb::make_tuple(array(h.raw, 3), array(h.omega, 3), array(h.tau, 3), h.within);
           })
      .def("clip_state",
           [](FastLoop& f) {
             return nb::make_tuple(std::vector<int>{f.clipping[0], f.clipping[1], f.clipping[2]}, f.clipping_any,
                                   std::vector<long long>{f.clips[0], f.clips[1], f.clips[2]});
           })
      .def("run",
           [](FastLoop& f, int kind, double t, In y, double h, long long n, nb::object k1, std::vector<int> active,
              long long steps, long long checkpoint, double t_return) {
             const int ny = 2 * f.plant->phases[kind].nq;
             need(y, ny, "y");
             if (active.size() != f.plant->phases[kind].kinds.size()) throw nb::value_error("active: wrong length");
             f.kind = kind;
             f.t = t;
             f.y = Eigen::Map<const Vec>(y.data(), ny);
             f.h = h;
             f.n = n;
             f.has_k1 = !k1.is_none();
             if (f.has_k1) {
               auto a = nb::cast<In>(k1);
               need(a, ny, "k1");
               f.k1 = Eigen::Map<const Vec>(a.data(), ny);
             }
             f.active.assign(active.begin(), active.end());
             f.steps = steps;
             f.checkpoint = checkpoint;
             f.t_return = t_return;
             return f.run();
           },
           nb::arg("kind"), nb::arg("t"), nb::arg("y"), nb::arg("h"), nb::arg("n"), nb::arg("k1").none(),
           nb::arg("active"), nb::arg("steps"), nb::arg("checkpoint"), nb::arg("t_return"))
      .def("state",
           [](FastLoop& f) {
             nb::object k1 = f.has_k1 ? nb::cast(array(f.k1.data(), f.k1.size())) : nb::none();
             std::vector<int> active(f.active.begin(), f.active.end());
             return nb::make_tuple(f.t, array(f.y.data(), f.y.size()), f.h, f.n, k1, active, f.steps);
           })
      .def("onset_step",
           [](FastLoop& f) {
             const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> k = f.stages;
             return nb::make_tuple(f.step_t0, array(f.step_y0.data(), f.step_y0.size()), f.step_hs,
                                   array(f.step_k1.data(), f.step_k1.size()), f.step_t1,
                                   array(f.step_y1.data(), f.step_y1.size()), array2(k.data(), 7, k.cols()));
           })
      .def_ro("onsets", &FastLoop::onsets)
      .def_ro("check_due", &FastLoop::check_due)
      .def_ro("check_t", &FastLoop::check_t)
      .def_ro("check_hs", &FastLoop::check_hs)
      .def("locate",
           [](FastLoop& f) -> nb::object {
             double theta = 0.0, t_event = 0.0;
             std::vector<int> first;
             Vec y_event;
             if (!f.locate(theta, first, t_event, y_event)) return nb::none();
             return nb::make_tuple(theta, first, t_event, array(y_event.data(), y_event.size()));
           })
      .def("drain_rows",
           [](FastLoop& f) {
             const size_t k = f.row_t.size();
             auto out = nb::make_tuple(array(f.row_t.data(), k), array2(f.row_q.data(), k, 6),
                                       array2(f.row_v.data(), k, 6), array2(f.row_tau.data(), k, 3),
                                       array2(f.row_contact.data(), k, 4));
             f.row_t.clear();
             f.row_q.clear();
             f.row_v.clear();
             f.row_tau.clear();
             f.row_contact.clear();
             return out;
           })
      .def("drain_clips", [](FastLoop& f) {
        std::vector<std::tuple<double, int, double, double>> out;
        for (size_t i = 0; i < f.clip_t.size(); ++i)
          out.emplace_back(f.clip_t[i], f.clip_joint[i], f.clip_raw[i], f.clip_limit[i]);
        f.clip_t.clear();
        f.clip_joint.clear();
        f.clip_raw.clear();
        f.clip_limit.clear();
        return out;
      });
}
