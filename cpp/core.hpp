// The compiled core of jumpbot_pin: the same physics as the Python modules it mirrors, in C++ on Pinocchio.
//
//   plant.cpp     Envelope (motors/envelope.py), PhaseDynamics (simulation/phases.py: ABA of the air, tip-hinge
//                 and flat-foot models, the floor's forces, the guard vector of their families),
//                 DormandPrince (numerics/integrators.py)
//   segment.cpp   FastLoop: the simulator's loop (simulation/simulator.py) inside one phase, until something
//                 needs the Python simulator (an onset, a controller entry, a budget or progress check)
//   location.cpp  FastLoop::locate: the event inside a step (simulation/location.py)
//   jump_law.cpp  JumpLaw: the per-sample laws of control/jump_controller.py (push-off, stop, flight,
//                 landing, standing: Eqs. 8-10, the COG/trunk task solvers, the ZMP bound)
//
// State vectors are those of the Python phases: air y = (q1..q6, v1..v6), ground y = (q3..q6, v3..v6),
// flat y = (q4..q6, v4..v6); q, v of the air model (6) at the edges; units SI.
#pragma once

#include <pinocchio/multibody.hpp>

#include "planar_aba.hpp"

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

namespace jumpbot {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// a model from Pinocchio's binary serialisation (Python: compiled.model_bytes)
pinocchio::Model model_from_binary(const char* bytes, size_t size);

// The motors' torque limits (GearedMotors._ends / clip, IdealActuators.clip).
struct Envelope {
  bool geared = false;
  std::array<double, 3> limit{};                 // ideal: ± limit
  std::array<std::array<double, 7>, 3> fast{};   // geared: (N η k_t, N k_t / η, k_t N / R, U / R, I_max, b, c)
  void ends(int j, double w, double& lo, double& hi) const;
  // out = raw limited at joint speeds omega; returns whether a bound was hit
  bool clip(const double* raw, const double* omega, double* out) const;
};

// guard kinds of the ABA phases' families (PointHeights, JointLimits, ContactGuards' terms)
enum GuardKind : int {
  FRAME_Z = 0,
  Q_LOWER = 1,
  Q_UPPER = 2,
  TIP_HEIGHT = 3,
  HEEL_HEIGHT = 4,
  NORMAL_TIP = 5,
  NORMAL_HEEL = 6,
  FRICTION_TIP = 7,
  FRICTION_HEEL = 8,
  FRICTION_FOOT = 9,
};

enum PhaseKind : int { AIR = 0, GROUND = 1, FLAT = 2 };

struct Floor {
  double mu = 0.8;
  double eps = 0.0;               // GUARD_OFFSET
  double r0x = 0.0, r0z = 0.0;    // the heel from the tip at q3 = 0
  double heel_x = 0.0;            // flat foot: r_x
  void heel_offset(double q3, double& x, double& z) const;
};

// One continuous phase (ABA on its model) with its guard vector.
struct PhaseDynamics {
  int kind = AIR;
  pinocchio::Model model;
  pinocchio::Data data;
  int nq = 0;
  int first = 0;         // air coordinates stored in y from this one on
  Vec6 q_air;            // air configuration buffer (the pinned foot's coordinates)
  Vec tau;               // generalized force buffer (nq)
  // the generated ABA of the model's planar chain and its parameters (planar_aba.hpp); null: pinocchio::aba
  GeneratedAba generated = nullptr;
  std::vector<double> parameters;
  std::string generated_why;  // why there is none
  // guards
  std::vector<int> kinds, index;
  std::vector<double> param, sign;
  std::vector<char> geometric;   // latched geometric guards fire below −ε (ContactGuards.watch)
  std::vector<char> force;       // force guards: checked again after each sample
  std::vector<char> state_only;  // guards of the state alone (location._geometric): earlier crossings
  bool reads_forces = false;

  void setup(int kind_, const pinocchio::Model& m);
  // q̈ = ABA(q, v, τ) (the generated code when there is one) into ddq (nq)
  void aba(const double* q, const double* v, const double* tau_, double* ddq);
  // air configuration of the phase state y (a buffer)
  const Vec6& air_q(const double* y);
  void air_state(const double* y, Vec6& q, Vec6& v) const;
  // ẏ = (q̇, ABA(q, q̇, τ(q̇))) with the held command raw limited by the envelope at the stage speeds
  void rhs(const double* y, const double* raw, const Envelope& env, const double* held, double* dy);
};

struct Plant {
  pinocchio::Model air;
  pinocchio::Data air_data;
  std::array<PhaseDynamics, 3> phases;
  Envelope envelope;
  Floor floor;
  double rtol = 1e-9, atol = 1e-11;

  // floor forces (tip fx, fz, heel fx, fz) at phase state y moving with dy
  void contact_forces(int kind, const double* y, const double* dy, double* out);
  // the phase's guard vector at (y, dy) (dy may be null when no guard reads forces); only the entries of
  // the torque-dependent families if asked; the floor forces (4) into ``forces`` if given
  void guard_values(int kind, const double* y, const double* dy, double* out, bool torque_dependent_only = false,
                    double* forces = nullptr);
};

// Dormand–Prince 5(4) on a phase of the plant (numerics/integrators.py)
struct DormandPrince {
  static const double C[7];
  static const double A[7][7];
  static const double E[7];
  // one step from (y, k1) over h: y1 (n) and the error norm; stages in k (7 x n, row-major)
  static double step(Plant& plant, int kind, const double* raw, const double* held, const double* y,
                     double h, const double* k1, int n, double* k, double* y1, double* ytmp);
  static double new_step_size(double h, double err, bool after_reject);
};

}  // namespace jumpbot

namespace jumpbot {

// What the loop asks for a torque (the compiled jump law, or a Python controller through a callback).
struct Command {
  virtual ~Command() = default;
  // whether torque() can answer at (t, phase kind) without the Python controller (a mode's entry)
  virtual bool ready(double t, int kind) { return true; }
  // the controller's command (3,) N m before limiting; false: let the Python path answer this sample
  virtual bool torque(double t, int kind, const Vec6& q, const Vec6& v, double* out) = 0;
};

struct Held {
  double raw[3] = {0, 0, 0};
  double omega[3] = {0, 0, 0};
  double tau[3] = {0, 0, 0};
  bool within = true;
};

// TOP: back at the top of the Python loop; CHECK: only the work budget's check is due (then run again)
enum Status : int { TOP = 0, SAMPLE_ONSET = 1, STEP_ONSET = 2, CHECK = 3 };

// The simulator's loop inside one ABA phase (HybridSimulator.run / sample / advance, sampled controller).
struct FastLoop {
  Plant* plant = nullptr;
  Command* command = nullptr;
  double rate = 1000.0, t_final = 0.0;
  static constexpr double H_MIN = 1e-13;
  Held held, before;
  bool clipping[3] = {false, false, false};
  bool clipping_any = false;
  long long clips[3] = {0, 0, 0};
  // rows since the last drain: t, q (6), v (6), tau (3), contact (4)
  std::vector<double> row_t, row_q, row_v, row_tau, row_contact;
  // torque-limit onsets: (t, joint, raw, limit)
  std::vector<double> clip_t, clip_raw, clip_limit;
  std::vector<int> clip_joint;
  // the loop state (in and out)
  int kind = AIR;
  double t = 0.0, h = 0.0, t_return = 1e300;
  long long n = 0, steps = 0, checkpoint = 0;
  Vec y, k1;
  bool has_k1 = false;
  std::vector<char> active;
  // the budget's check due after the step from check_t of size check_hs (with any return status)
  bool check_due = false;
  double check_t = 0.0, check_hs = 0.0;
  // the step with onsets (STEP_ONSET)
  double step_t0 = 0, step_hs = 0, step_t1 = 0;
  Vec step_y0, step_y1, step_k1;
  Mat stages;  // 7 x n
  std::vector<int> onsets;
  int last_status = -1;  // what the last run returned (-1: none, or it raised); locate needs STEP_ONSET

  int run();
  // the event in the STEP_ONSET step (location.py): θ, the guards that fire, t and y there; false: let the
  // Python simulator locate it (a non-finite value, no convergence, a missing sign change)
  bool locate(double& theta, std::vector<int>& first, double& t_event, Vec& y_event);
  void sample_row(const Vec6& q, const Vec6& v, const double* dy, const double* forces = nullptr);
  void account_clips();
};

}  // namespace jumpbot

namespace jumpbot {

// planning/polynomials.py Quintic: coefficients (6 x m, row-major) in normalised time s = t / T
struct Quintic {
  double T = 1.0;
  int m = 0;
  std::vector<double> c;
  bool empty() const { return m == 0; }
  void eval(double t, double* p, double* dp, double* ddp) const;
  void feedforward(double t, double kp, double kd, double* out) const;
};

// planning/polynomials.py HermiteTable: coefficients (intervals x rows x 4, row-major)
struct Hermite {
  double start = 0.0, step = 1.0;
  int intervals = 0, rows = 0;
  std::vector<double> coefficients, first, last;
  void eval(double t, double* out) const;
};

enum Mode : int { PUSH_OFF = 0, STOP_ON_GROUND = 1, FLIGHT = 2, LANDING = 3, STANDING = 4 };

// The per-sample laws of control/jump_controller.py JumpController; its mode entries stay in Python, which
// sets the profiles here (the episode) after each of them.
struct JumpLaw : Command {
  pinocchio::Model ground, air;
  pinocchio::Data ground_data, task_data, air_data, flat_data;
  // settings
  double kp = 900.0, kd = 60.0, gravity = 9.81, mass = 0.0;
  double kp_height = 0, kd_height = 0, kp_trunk = 0, kd_trunk = 0, kp_stand = 0, kd_stand = 0;
  double friction_share = -1.0;  // < 0: None
  double zmp_margin = 0.2, middle = 0.0, r0x = 0.0, r0z = 0.0;
  bool finish_flat = true;
  double plan_duration = 0.0;
  Hermite push;
  // the episode
  int mode = PUSH_OFF;
  bool flown = false;
  Quintic stop, foot_turn, landing_height, stand, rise;
  double stop_start = 0.0, touchdown_time = 0.0, rest_height = 0.0, trunk_hold = 0.0, stand_start = 0.0;
  Vec3 last_a2c = Vec3::Zero();
  bool has_last_a2c = false;

  void setup(const pinocchio::Model& ground_model, const pinocchio::Model& air_model);
  bool ready(double t, int kind) override;
  bool torque(double t, int kind, const Vec6& q, const Vec6& v, double* out) override;

  // pieces, public for the tests against the Python laws
  void ground_tracking(const Vec6& q, const Vec6& v, const Vec3& qd, const Vec3& vd, const Vec3& ad,
                       double* out);
  void ground_torque(const Eigen::Vector4d& q, const Eigen::Vector4d& v, const Vec3& a2c, double* out);
  void air_torque(const Vec6& q, const Vec6& v, const Vec3& a2c, double* out);
  bool landing(double t, const Vec6& q, const Vec6& v, double* out);
  bool standing(double t, const Vec6& q, const Vec6& v, double* out);
  // (after standing()'s centroidal pass at (q, v): flat_data holds A_G and the COG, flat_bias = Ȧ_G v)
  bool flat_accelerations(double ax, double az, double at, Vec6& acc) const;
  double zmp(const Vec6& acc) const;
  double flat_mass = 0.0;
  Vec6 flat_bias = Vec6::Zero();  // Ȧ_G v
  double within_friction(double ax, double az) const;
};

}  // namespace jumpbot
