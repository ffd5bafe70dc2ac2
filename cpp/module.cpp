// nanobind module jumpbot_pin.compiled._core: the plant, the fast loop, the jump law and a Python command.
#include "core.hpp"

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/tuple.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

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

// -- the bindings' checks -------------------------------------------------------------------------------
// Every binding checks its kinds, indices, lengths and numbers before the core reads them: a bad one raises
// (std::invalid_argument -> ValueError, std::out_of_range -> IndexError, std::range_error -> ValueError for
// a non-finite result of finite arguments) instead of reading out of bounds or returning NaN silently. The
// checks are O(arguments) per call, outside the compiled loop (FastLoop::run does none of its own).

// the most calls a timing binding makes per round, and steps of the bare RK4 loop (a bound on their time)
static constexpr long long MAX_CALLS = 10000000;

static std::string num(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", x);
  return text;
}

static void need(const In& a, size_t n, const char* name) {
  if (a.shape(0) != n)
    throw std::invalid_argument(std::string(name) + ": wrong length " + std::to_string(a.shape(0)) +
                                ", expected " + std::to_string(n));
}

static void finite(const double* x, size_t n, const char* name) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(x[i]))
      throw std::invalid_argument(std::string(name) + ": non-finite entry " + num(x[i]) + " at index " +
                                  std::to_string(i));
}

// a finite array of length n
static const double* vector(const In& a, size_t n, const char* name) {
  need(a, n, name);
  finite(a.data(), n, name);
  return a.data();
}

static double finite_number(double x, const char* name) {
  if (!std::isfinite(x)) throw std::invalid_argument(std::string(name) + ": expected a finite number, got " + num(x));
  return x;
}

static double positive(double x, const char* name) {
  if (!(std::isfinite(x) && x > 0.0))
    throw std::invalid_argument(std::string(name) + ": expected a finite positive number, got " + num(x));
  return x;
}

static int calls_of(long long calls, const char* name) {
  if (calls < 1 || calls > MAX_CALLS)
    throw std::invalid_argument(std::string(name) + ": expected 1 to " + std::to_string(MAX_CALLS) + ", got " +
                                std::to_string(calls));
  return int(calls);
}

// results: a non-finite value of finite arguments (an overflow) raises rather than returning it
static void finite_result(const double* x, size_t n, const char* what) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(x[i]))
      throw std::range_error(std::string(what) + ": the result is not finite for these (finite) arguments "
                             "(too large: floating-point overflow)");
}

static int phase_kind(int kind) {
  if (kind < AIR || kind > FLAT)
    throw std::invalid_argument("kind: expected 0 (air), 1 (ground) or 2 (flat), got " + std::to_string(kind));
  return kind;
}

// A Python controller as the loop's command: callable(t, kind, q (6,), v (6,)) -> (3,) float64 array.
struct PythonCommand : Command {
  nb::callable call;
  explicit PythonCommand(nb::callable c) : call(std::move(c)) {}
  bool torque(double t, int kind, const Vec6& q, const Vec6& v, double* out) override {
    nb::object r = call(t, kind, array(q.data(), 6), array(v.data(), 6));
    In a;
    if (!nb::try_cast<In>(r, a) || a.shape(0) != 3)
      throw std::invalid_argument("the command callback must return a float64 array of 3 numbers");
    for (int j = 0; j < 3; ++j) out[j] = a.data()[j];
    finite(out, 3, "the command callback's torque");
    return true;
  }
};

static PhaseDynamics& phase_of(Plant& p, int kind) { return p.phases[phase_kind(kind)]; }

// the phase of a call that reads the floor's forces: the flat foot's need its own model and heel
static PhaseDynamics& forces_phase(Plant& p, int kind) {
  PhaseDynamics& ph = phase_of(p, kind);
  if (kind == FLAT && (ph.nq != 3 || p.floor.heel_x == 0.0))
    throw std::invalid_argument("kind: 2 (flat) needs the flat-foot model (3 joints) and set_floor's heel_x != 0");
  return ph;
}

// What pinocchio::Data(model) and the algorithms index by, checked on a model read from bytes: a corrupted
// archive that still parses (a flipped byte in a count, an index or a size) would otherwise make them read
// or write out of bounds. A chain of one-coordinate joints, each after its parent, every size consistent.
static void check_structure(const pinocchio::Model& m, const std::string& name) {
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument(name + ": an inconsistent model (" + what + "): not Pinocchio's serialisation "
                                "of a model (a corrupted one?)");
  };
  if (m.njoints < 1 || m.nframes < 0) fail("njoints, nframes");
  const size_t nj = size_t(m.njoints);
  const size_t per_joint[] = {m.joints.size(),      m.parents.size(),     m.children.size(),  m.names.size(),
                              m.supports.size(),    m.subtrees.size(),    m.nqs.size(),       m.idx_qs.size(),
                              m.nvs.size(),         m.idx_vs.size(),      m.nvExtendeds.size(),
                              m.idx_vExtendeds.size(), m.inertias.size(), m.jointPlacements.size(),
                              m.mimic_joint_supports.size()};
  for (size_t size : per_joint)
    if (size != nj) fail("per-joint lists of another length than njoints");
  if (!m.mimicking_joints.empty() || !m.mimicked_joints.empty()) fail("mimic joints");
  if (m.nq != m.nv || m.nvExtended != m.nv) fail("nq, nv");
  if (m.nqs[0] != 0 || m.nvs[0] != 0 || m.nvExtendeds[0] != 0) fail("the universe joint");
  int k = 0;
  for (size_t i = 1; i < nj; ++i) {
    const auto& j = m.joints[i];
    if (j.id() != i || j.nq() != 1 || j.nv() != 1 || j.nvExtended() != 1 || m.nqs[i] != 1 || m.nvs[i] != 1 ||
        m.nvExtendeds[i] != 1)
      fail("joint " + std::to_string(i) + ": not a one-coordinate joint");
    if (j.idx_q() != k || j.idx_v() != k || j.idx_vExtended() != k || m.idx_qs[i] != k || m.idx_vs[i] != k ||
        m.idx_vExtendeds[i] != k)
      fail("joint " + std::to_string(i) + ": its coordinate index");
    if (m.parents[i] >= i) fail("joint " + std::to_string(i) + ": its parent");
    ++k;
  }
  if (k != m.nq) fail("nq");
  const std::vector<std::vector<pinocchio::JointIndex>>* lists[] = {&m.children, &m.supports, &m.subtrees,
                                                                    &m.mimic_joint_supports};
  for (const auto* list : lists)
    for (const auto& ids : *list)
      for (auto id : ids)
        if (id >= nj) fail("a joint index");
  if (m.frames.size() != size_t(m.nframes)) fail("frames");
  for (const auto& f : m.frames) {
    if (f.parentJoint >= nj || f.parentFrame >= size_t(m.nframes)) fail("a frame's parent");
    if (!f.placement.translation().allFinite() || !f.placement.rotation().allFinite()) fail("a frame's placement");
  }
  const pinocchio::Model::VectorXs* nv_sized[] = {
      &m.armature, &m.rotorInertia, &m.rotorGearRatio, &m.lowerDryFrictionLimit, &m.upperDryFrictionLimit,
      &m.damping, &m.lowerEffortLimit, &m.upperEffortLimit, &m.lowerVelocityLimit, &m.upperVelocityLimit,
      &m.lowerAccelerationLimit, &m.upperAccelerationLimit, &m.lowerJerkLimit, &m.upperJerkLimit};
  for (const auto* x : nv_sized)
    if (x->size() != m.nv) fail("a joint property's length");
  const pinocchio::Model::VectorXs* nq_sized[] = {&m.lowerPositionLimit, &m.upperPositionLimit,
                                                  &m.positionLimitMargin};
  for (const auto* x : nq_sized)
    if (x->size() != m.nq) fail("a position limit's length");
  if (!m.armature.allFinite() || !m.gravity.toVector().allFinite()) fail("armature, gravity");
  for (size_t i = 0; i < nj; ++i) {
    const auto& Y = m.inertias[i];
    const auto& M = m.jointPlacements[i];
    if (!std::isfinite(Y.mass()) || !Y.lever().allFinite() || !Y.inertia().data().allFinite() ||
        !M.translation().allFinite() || !M.rotation().allFinite())
      fail("joint " + std::to_string(i) + ": a non-finite inertia or placement");
  }
}

// compiled.model_bytes' trailer: "JBPM" and the CRC-32 (zlib's) of the archive before it, little-endian. Boost's
// binary archive is not safe to parse when corrupted (a changed byte can crash inside its loader): only
// archives that arrive as written are parsed.
static uint32_t crc32(const unsigned char* data, size_t n) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    c ^= data[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

// a model from its binary serialisation with nq = nv in [low, high] (the planar chains of the robot)
static pinocchio::Model model(const nb::bytes& b, const char* name, int low, int high) {
  const auto* data = reinterpret_cast<const unsigned char*>(b.c_str());
  const size_t size = b.size();
  if (size < 8 || std::memcmp(data + size - 8, "JBPM", 4) != 0)
    throw std::invalid_argument(std::string(name) + ": not compiled.model_bytes' output (no JBPM trailer)");
  uint32_t stored = 0;
  for (int i = 0; i < 4; ++i) stored |= uint32_t(data[size - 4 + i]) << (8 * i);
  if (crc32(data, size - 8) != stored)
    throw std::invalid_argument(std::string(name) + ": a corrupted model archive (its CRC-32 does not match)");
  pinocchio::Model m;
  try {
    m = model_from_binary(b.c_str(), size - 8);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string(name) + ": not a Pinocchio model in binary serialisation (" +
                                e.what() + ")");
  }
  check_structure(m, name);
  if (m.nq != m.nv || m.nq < low || m.nq > high)
    throw std::invalid_argument(std::string(name) + ": expected a model of " + std::to_string(low) +
                                (low == high ? "" : " or " + std::to_string(high)) +
                                " one-coordinate joints, got nq = " + std::to_string(m.nq) + ", nv = " +
                                std::to_string(m.nv));
  return m;
}

// a profile's coefficients: 6 rows, one column per coordinate the law reads from it (cpp/jump_law.cpp)
static void set_quintic(Quintic& target, const std::string& name, double T, In2 c, size_t columns) {
  if (c.shape(0) != 6 || c.shape(1) != columns)
    throw std::invalid_argument(name + ": expected coefficients of shape (6, " + std::to_string(columns) +
                                "), got (" + std::to_string(c.shape(0)) + ", " + std::to_string(c.shape(1)) + ")");
  finite(c.data(), 6 * columns, name.c_str());
  target.T = positive(T, "duration");
  target.m = int(columns);
  target.c.assign(c.data(), c.data() + 6 * columns);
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
  m.attr("MAX_CALLS") = MAX_CALLS;

  nb::class_<Plant>(m, "Plant")
      .def("__init__",
           [](Plant* p, nb::bytes air, nb::bytes ground, nb::bytes flat) {
             pinocchio::Model a = model(air, "air", 6, 6), g = model(ground, "ground", 4, 4),
                              f = model(flat, "flat", 3, 4);
             new (p) Plant();
             p->air = a;
             p->air_data = pinocchio::Data(p->air);
             p->phases[AIR].setup(AIR, p->air);
             p->phases[GROUND].setup(GROUND, g);
             p->phases[FLAT].setup(FLAT, f);
           },
           "the air (6 joints), ground (4) and flat-foot (3; or the ground model: no flat phase) models as "
           "compiled.model_bytes")
      .def("set_envelope",
           [](Plant& p, bool geared, In limit, In2 fast) {
             vector(limit, 3, "limit");
             for (int j = 0; j < 3; ++j)
               if (limit.data()[j] < 0.0) throw std::invalid_argument("limit: expected limits >= 0");
             if (geared) {
               if (fast.shape(0) != 3 || fast.shape(1) != 7) throw std::invalid_argument("fast: expected (3, 7)");
               finite(fast.data(), 21, "fast");
             }
             p.envelope.geared = geared;
             for (int j = 0; j < 3; ++j) p.envelope.limit[j] = limit.data()[j];
             if (geared)
               for (int j = 0; j < 3; ++j)
                 for (int i = 0; i < 7; ++i) p.envelope.fast[j][i] = fast.data()[j * 7 + i];
           })
      .def("set_floor",
           [](Plant& p, double mu, double eps, double r0x, double r0z, double heel_x) {
             p.floor = Floor{finite_number(mu, "mu"), finite_number(eps, "eps"), finite_number(r0x, "r0x"),
                             finite_number(r0z, "r0z"), finite_number(heel_x, "heel_x")};
           })
      .def("set_state_only",
           [](Plant& p, int kind, std::vector<int> flags) {
             PhaseDynamics& ph = phase_of(p, kind);
             if (flags.size() != ph.kinds.size()) throw std::invalid_argument("state_only: one flag per guard");
             ph.state_only.assign(flags.size(), 0);
             for (size_t j = 0; j < flags.size(); ++j) ph.state_only[j] = flags[j] != 0;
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
           [](Plant& p, int kind, In y, In raw, In held, long long calls_) {
             // ns for one right-hand side of the phase (its ABA and the envelope), best of 5 rounds
             PhaseDynamics& ph = phase_of(p, kind);
             const int ny = 2 * ph.nq;
             vector(y, ny, "y");
             vector(raw, 3, "raw");
             vector(held, 3, "held");
             const int calls = calls_of(calls_, "calls");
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
      .def("set_tolerances",
           [](Plant& p, double rtol, double atol) {
             p.rtol = positive(rtol, "rtol");
             p.atol = positive(atol, "atol");
           })
      .def("set_pinned",
           [](Plant& p, int kind, double x, double z, double foot_angle) {
             PhaseDynamics& ph = phase_of(p, kind);
             finite_number(x, "x");
             finite_number(z, "z");
             finite_number(foot_angle, "foot_angle");
             ph.q_air[0] = x;
             ph.q_air[1] = z;
             if (kind == FLAT) ph.q_air[2] = foot_angle;
           })
      .def("set_guards",
           [](Plant& p, int kind, std::vector<int> kinds, std::vector<int> index, std::vector<double> param,
              std::vector<double> sign, std::vector<int> geometric, std::vector<int> force) {
             PhaseDynamics& ph = phase_of(p, kind);
             const size_t n = kinds.size();
             if (index.size() != n || param.size() != n || sign.size() != n || geometric.size() != n ||
                 force.size() != n)
               throw std::invalid_argument("guards: lists of different lengths");
             for (size_t j = 0; j < n; ++j) {  // (cpp/core.hpp GuardKind; frames of the air model, its q)
               const std::string at = " (guard " + std::to_string(j) + ")";
               if (kinds[j] < FRAME_Z || kinds[j] > FRICTION_FOOT)
                 throw std::invalid_argument("kinds: expected a guard kind 0 to 9, got " + std::to_string(kinds[j]) + at);
               if (kinds[j] == FRAME_Z && (index[j] < 0 || index[j] >= int(p.air.nframes)))
                 throw std::out_of_range("index: frame " + std::to_string(index[j]) + " of a model with " +
                                         std::to_string(p.air.nframes) + " frames" + at);
               if ((kinds[j] == Q_LOWER || kinds[j] == Q_UPPER) && (index[j] < 0 || index[j] >= 6))
                 throw std::out_of_range("index: coordinate " + std::to_string(index[j]) + " of 6" + at);
               finite_number(param[j], "param");
               finite_number(sign[j], "sign");
             }
             ph.kinds = kinds;
             ph.index = index;
             ph.param = param;
             ph.sign = sign;
             ph.geometric.assign(n, 0);
             ph.force.assign(n, 0);
             for (size_t j = 0; j < n; ++j) {
               ph.geometric[j] = geometric[j] != 0;
               ph.force[j] = force[j] != 0;
             }
             ph.state_only.assign(n, 0);
             ph.reads_forces = false;
             for (int k : kinds)
               if (k >= NORMAL_TIP) ph.reads_forces = true;
           })
      .def("rhs",
           [](Plant& p, int kind, In y, In raw, In held) {
             PhaseDynamics& ph = phase_of(p, kind);
             const int ny = 2 * ph.nq;
             vector(y, ny, "y");
             vector(raw, 3, "raw");
             vector(held, 3, "held");
             std::vector<double> dy(ny);
             ph.rhs(y.data(), raw.data(), p.envelope, held.data(), dy.data());
             finite_result(dy.data(), ny, "rhs");
             return array(dy.data(), ny);
           })
      .def("contact_forces",
           [](Plant& p, int kind, In y, In dy) {
             const int ny = 2 * forces_phase(p, kind).nq;
             vector(y, ny, "y");
             vector(dy, ny, "dy");
             double out[4];
             p.contact_forces(kind, y.data(), dy.data(), out);
             finite_result(out, 4, "contact_forces");
             return array(out, 4);
           })
      .def("guard_values",
           [](Plant& p, int kind, In y, In dy) {
             PhaseDynamics& ph = phase_of(p, kind);
             if (ph.reads_forces) forces_phase(p, kind);
             const int ny = 2 * ph.nq;
             vector(y, ny, "y");
             vector(dy, ny, "dy");
             std::vector<double> out(ph.kinds.size());
             p.guard_values(kind, y.data(), dy.data(), out.data());
             finite_result(out.data(), out.size(), "guard_values");
             return array(out.data(), out.size());
           })
      .def("step",
           [](Plant& p, int kind, In y, double h, In k1, In raw, In held) {
             const int ny = 2 * phase_of(p, kind).nq;
             vector(y, ny, "y");
             finite_number(h, "h");
             vector(k1, ny, "k1");
             vector(raw, 3, "raw");
             vector(held, 3, "held");
             std::vector<double> k(7 * ny), y1(ny), tmp(ny);
             const double err = DormandPrince::step(p, kind, raw.data(), held.data(), y.data(), h, k1.data(), ny,
                                                    k.data(), y1.data(), tmp.data());
             finite_result(y1.data(), ny, "step");
             finite_result(&err, 1, "step");
             finite_result(k.data(), 7 * ny, "step");
             return nb::make_tuple(array(y1.data(), ny), err, array2(k.data(), 7, ny));
           })
      .def("derived",
           [](Plant& p, In2 q, In2 v, In2 contact, std::vector<int> on_floor, double mass, double g0) {
             // simulation/log.py derived_quantities: COG, its velocity p / M, the ZMP, the energy (rotors too)
             // (the ZMP is NaN, as there, where the foot is off the floor or unloaded)
             const size_t n = q.shape(0);
             const std::string rows = "(" + std::to_string(n) + ", ";
             if (q.shape(1) != 6) throw std::invalid_argument("q: expected shape (n, 6)");
             if (v.shape(0) != n || v.shape(1) != 6) throw std::invalid_argument("v: expected shape " + rows + "6) as q");
             if (contact.shape(0) != n || contact.shape(1) != 4)
               throw std::invalid_argument("contact: expected shape " + rows + "4) as q");
             if (on_floor.size() != n) throw std::invalid_argument("on_floor: expected one flag per row of q");
             finite(q.data(), 6 * n, "q");
             finite(v.data(), 6 * n, "v");
             finite(contact.data(), 4 * n, "contact");
             positive(mass, "mass");
             finite_number(g0, "g0");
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
                 finite_result(&zmp[i], 1, "derived");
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
             finite_result(com.data(), 2 * n, "derived");
             finite_result(vcom.data(), 2 * n, "derived");
             finite_result(energy.data(), n, "derived");
             return nb::make_tuple(array2(com.data(), n, 2), array2(vcom.data(), n, 2), array(zmp.data(), n),
                                   array(energy.data(), n));
           })
      .def("aba_air",
           [](Plant& p, In q, In v, In tau) {
             Eigen::Map<const Vec> qq(vector(q, 6, "q"), 6), vv(vector(v, 6, "v"), 6), tt(vector(tau, 6, "tau"), 6);
             pinocchio::aba(p.air, p.air_data, qq, vv, tt);
             finite_result(p.air_data.ddq.data(), 6, "aba_air");
             return array(p.air_data.ddq.data(), 6);
           })
      .def("aba_air_rk4_loop",
           [](Plant& p, In q0, In v0, In tau, double h, long long steps) {
             // the bare loop of the benchmarks: RK4 of q̈ = ABA(q, q̇, τ) with a fixed τ, in C++
             Vec6 q = Eigen::Map<const Vec>(vector(q0, 6, "q0"), 6), v = Eigen::Map<const Vec>(vector(v0, 6, "v0"), 6);
             const Vec6 t = Eigen::Map<const Vec>(vector(tau, 6, "tau"), 6);
             finite_number(h, "h");
             if (steps < 0 || steps > MAX_CALLS)
               throw std::invalid_argument("steps: expected 0 to " + std::to_string(MAX_CALLS) + ", got " +
                                           std::to_string(steps));
             auto a = [&](const Vec6& qq, const Vec6& vv) -> Vec6 {
               pinocchio::aba(p.air, p.air_data, qq, vv, t);
               return p.air_data.ddq;
             };
             for (long long i = 0; i < steps; ++i) {
               const Vec6 k1v = a(q, v), k1q = v;
               const Vec6 k2q = v + 0.5 * h * k1v, k2v = a(q + 0.5 * h * k1q, v + 0.5 * h * k1v);
               const Vec6 k3q = v + 0.5 * h * k2v, k3v = a(q + 0.5 * h * k2q, v + 0.5 * h * k2v);
               const Vec6 k4q = v + h * k3v, k4v = a(q + h * k3q, v + h * k3v);
               q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
               v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
             }
             finite_result(q.data(), 6, "aba_air_rk4_loop");
             finite_result(v.data(), 6, "aba_air_rk4_loop");
             return nb::make_tuple(array(q.data(), 6), array(v.data(), 6));
           });

  nb::class_<Command>(m, "Command");
  nb::class_<PythonCommand, Command>(m, "PythonCommand").def(nb::init<nb::callable>());

  nb::class_<JumpLaw, Command> law(m, "JumpLaw");
  law.def("__init__",
          [](JumpLaw* law, nb::bytes ground, nb::bytes air) {
            pinocchio::Model g = model(ground, "ground", 4, 4), a = model(air, "air", 6, 6);
            new (law) JumpLaw();
            law->setup(g, a);
          });
  // the settings and the episode's numbers: finite (friction_share < 0: None)
  using Field = std::pair<const char*, double JumpLaw::*>;
  for (const Field& field : std::initializer_list<Field>{
           {"kp", &JumpLaw::kp}, {"kd", &JumpLaw::kd}, {"gravity", &JumpLaw::gravity},
           {"kp_height", &JumpLaw::kp_height}, {"kd_height", &JumpLaw::kd_height},
           {"kp_trunk", &JumpLaw::kp_trunk}, {"kd_trunk", &JumpLaw::kd_trunk},
           {"kp_stand", &JumpLaw::kp_stand}, {"kd_stand", &JumpLaw::kd_stand},
           {"friction_share", &JumpLaw::friction_share}, {"zmp_margin", &JumpLaw::zmp_margin},
           {"middle", &JumpLaw::middle}, {"r0x", &JumpLaw::r0x}, {"r0z", &JumpLaw::r0z},
           {"plan_duration", &JumpLaw::plan_duration}, {"stop_start", &JumpLaw::stop_start},
           {"touchdown_time", &JumpLaw::touchdown_time}, {"rest_height", &JumpLaw::rest_height},
           {"trunk_hold", &JumpLaw::trunk_hold}, {"stand_start", &JumpLaw::stand_start}}) {
    const char* name = field.first;
    double JumpLaw::*member = field.second;
    law.def_prop_rw(
        name, [member](const JumpLaw& l) { return l.*member; },
        [member, name](JumpLaw& l, double x) { l.*member = finite_number(x, name); });
  }
  law.def_rw("finish_flat", &JumpLaw::finish_flat)
      .def_rw("flown", &JumpLaw::flown)
      .def_prop_rw(
          "mode", [](const JumpLaw& l) { return l.mode; },
          [](JumpLaw& l, int mode) {
            if (mode < PUSH_OFF || mode > STANDING)
              throw std::invalid_argument("mode: expected 0 to 4 (cpp/core.hpp Mode), got " + std::to_string(mode));
            l.mode = mode;
          })
      .def("set_push",
           [](JumpLaw& law, double start, double step, In3 coefficients, In first, In last) {
             if (coefficients.shape(1) != 9 || coefficients.shape(2) != 4)
               throw std::invalid_argument("push: expected (n, 9, 4)");
             finite(coefficients.data(), coefficients.size(), "coefficients");
             vector(first, 9, "first");
             vector(last, 9, "last");
             Hermite& h = law.push;
             h.start = finite_number(start, "start");
             h.step = positive(step, "step");
             h.intervals = int(coefficients.shape(0));
             h.rows = 9;
             h.coefficients.assign(coefficients.data(), coefficients.data() + coefficients.size());
             h.first.assign(first.data(), first.data() + 9);
             h.last.assign(last.data(), last.data() + 9);
           })
      .def("set_profile",
           [](JumpLaw& law, const std::string& name, double T, nb::object coefficients) {
             // (the columns each law reads: the joints' stop, the foot's turn, the COG height, (x, z, trunk))
             Quintic* q = name == "stop"             ? &law.stop
                          : name == "foot_turn"      ? &law.foot_turn
                          : name == "landing_height" ? &law.landing_height
                          : name == "stand"          ? &law.stand
                          : name == "rise"           ? &law.rise
                                                     : nullptr;
             if (q == nullptr) throw std::invalid_argument("name: unknown profile '" + name + "'");
             if (coefficients.is_none()) {
               *q = Quintic();
               return;
             }
             In2 c;
             if (!nb::try_cast<In2>(coefficients, c))
               throw std::invalid_argument(name + ": expected a float64 array of shape (6, columns) or None");
             const size_t columns = (name == "foot_turn" || name == "landing_height") ? 1 : 3;
             set_quintic(*q, name, T, c, columns);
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
            In a;
            if (!nb::try_cast<In>(value, a)) throw std::invalid_argument("last_a2c: expected 3 numbers or None");
            law.last_a2c = Eigen::Map<const Vec>(vector(a, 3, "last_a2c"), 3);
            law.has_last_a2c = true;
          },
          nb::arg("value").none())
      .def("time_torque",
           [](JumpLaw& law, double t, int kind, In q, In v, long long calls_) {
             // ns per compiled law call at (t, q, v), best of 5 rounds (the benchmark of the controller step)
             const char* what = "time_torque";
             finite_number(t, "t");
             phase_kind(kind);
             const Vec6 qq = Eigen::Map<const Vec>(vector(q, 6, "q"), 6), vv = Eigen::Map<const Vec>(vector(v, 6, "v"), 6);
             const int calls = calls_of(calls_, "calls");
             if (!law.ready(t, kind))
               throw std::invalid_argument("kind: the law is not ready at (t, kind): a mode entry is the Python "
                                           "controller's");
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
             finite_result(&sink, 1, what);  // (the checksum that keeps the calls: the law is finite there)
             return nb::make_tuple(best, sink);
           })
      .def("time_pinocchio_calls",
           [](JumpLaw& law, int kind, In q, In v, long long calls_) {
             // ns for the Pinocchio calls alone that one law call makes in this mode (same models, data)
             const char* what = "time_pinocchio_calls";
             phase_kind(kind);
             const Vec6 qq = Eigen::Map<const Vec>(vector(q, 6, "q"), 6), vv = Eigen::Map<const Vec>(vector(v, 6, "v"), 6);
             const int calls = calls_of(calls_, "calls");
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
             finite_result(&sink, 1, what);  // (the checksum that keeps the calls: the law is finite there)
             return nb::make_tuple(best, sink);
           })
      .def("ready",
           [](JumpLaw& law, double t, int kind) { return law.ready(finite_number(t, "t"), phase_kind(kind)); })
      .def("torque", [](JumpLaw& law, double t, int kind, In q, In v) -> nb::object {
        // None: the Python controller answers (the law is not ready there: a mode entry; or it is singular
        // or not finite there: the Python law says what is wrong)
        finite_number(t, "t");
        phase_kind(kind);
        const Vec6 qq = Eigen::Map<const Vec>(vector(q, 6, "q"), 6), vv = Eigen::Map<const Vec>(vector(v, 6, "v"), 6);
        double out[3];
        if (!law.ready(t, kind) || !law.torque(t, kind, qq, vv, out)) return nb::none();
        for (double x : out)
          if (!std::isfinite(x)) return nb::none();
        return nb::cast(array(out, 3));
      });

  nb::class_<FastLoop>(m, "FastLoop")
      .def("__init__",
           [](FastLoop* f, Plant& plant, Command& command, double rate, double t_final) {
             positive(rate, "rate");
             finite_number(t_final, "t_final");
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
             vector(raw, 3, "raw");
             vector(omega, 3, "omega");
             vector(tau, 3, "tau");
             if (clipping.size() != 3) throw std::invalid_argument("clipping: expected 3 flags");
             if (clips.size() != 3) throw std::invalid_argument("clips: expected 3 counts");
             for (int j = 0; j < 3; ++j)
               if (clips[j] < 0) throw std::invalid_argument("clips: expected counts >= 0");
             for (int j = 0; j < 3; ++j) {
               f.held.raw[j] = raw.data()[j];
               f.held.omega[j] = omega.data()[j];
               f.held.tau[j] = tau.data()[j];
               f.clipping[j] = clipping[j] != 0;
               f.clips[j] = clips[j];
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
             PhaseDynamics& ph = forces_phase(*f.plant, kind);  // (its rows carry the floor's forces)
             const int ny = 2 * ph.nq;
             finite_number(t, "t");
             vector(y, ny, "y");
             positive(h, "h");
             if (n < 0) throw std::invalid_argument("n: expected a sample count >= 0, got " + std::to_string(n));
             if (active.size() != ph.kinds.size())
               throw std::invalid_argument("active: wrong length " + std::to_string(active.size()) + ", expected " +
                                           std::to_string(ph.kinds.size()));
             if (steps < 0) throw std::invalid_argument("steps: expected a step count >= 0, got " + std::to_string(steps));
             if (std::isnan(t_return)) throw std::invalid_argument("t_return: expected a number, got nan");
             In k1a;
             const bool has_k1 = !k1.is_none();
             if (has_k1) {
               if (!nb::try_cast<In>(k1, k1a)) throw std::invalid_argument("k1: expected a float64 array or None");
               vector(k1a, ny, "k1");
             }
             f.last_status = -1;
             f.kind = kind;
             f.t = t;
             f.y = Eigen::Map<const Vec>(y.data(), ny);
             f.h = h;
             f.n = n;
             f.has_k1 = has_k1;
             if (has_k1) f.k1 = Eigen::Map<const Vec>(k1a.data(), ny);
             f.active.assign(active.size(), 0);
             for (size_t j = 0; j < active.size(); ++j) f.active[j] = active[j] != 0;
             f.steps = steps;
             f.checkpoint = checkpoint;
             f.t_return = t_return;
             f.last_status = f.run();
             return f.last_status;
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
             if (f.last_status != STEP_ONSET) throw std::invalid_argument("onset_step: the last run found no onset in a step");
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
             // the step of the last run's STEP_ONSET, on the plant's guards as they were then
             if (f.last_status != STEP_ONSET) throw std::invalid_argument("locate: the last run found no onset in a step");
             const PhaseDynamics& ph = f.plant->phases[f.kind];
             const size_t m = ph.kinds.size(), ny = 2 * size_t(ph.nq);
             bool same = f.active.size() == m && ph.state_only.size() == m && size_t(f.step_y0.size()) == ny &&
                         size_t(f.step_y1.size()) == ny && size_t(f.step_k1.size()) == ny &&
                         f.stages.rows() == 7 && size_t(f.stages.cols()) == ny;
             for (int i : f.onsets) same = same && i >= 0 && size_t(i) < m;
             if (!same) throw std::invalid_argument("locate: the plant's guards changed since the run");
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
