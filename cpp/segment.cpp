// FastLoop: HybridSimulator's loop (simulation/simulator.py) for a sampled controller inside one ABA phase.
//
// It returns to the Python simulator, at the top of its loop, before anything it does not do itself: a
// sample the compiled law cannot answer (a mode entry), a progress check, an integration failure (Python
// repeats the step and raises); after a sample whose new torque switches a contact (SAMPLE_ONSET: Python
// finishes the sample); after an accepted step in which a guard fired (STEP_ONSET: FastLoop::locate finds
// the event, Python fires it); after a step that makes the work budget's check due (CHECK: Python checks,
// then runs this loop again). Rows and torque-limit onsets are buffered for the Python log.
#include "core.hpp"

#include <cmath>

namespace jumpbot {

void FastLoop::sample_row(const Vec6& q, const Vec6& v, const double* dy, const double* forces) {
  row_t.push_back(t);
  for (int i = 0; i < 6; ++i) row_q.push_back(q[i]);
  for (int i = 0; i < 6; ++i) row_v.push_back(v[i]);
  for (int j = 0; j < 3; ++j) row_tau.push_back(held.tau[j]);
  double f[4];
  if (forces)
    for (int i = 0; i < 4; ++i) f[i] = forces[i];
  else
    plant->contact_forces(kind, y.data(), dy, f);
  for (int i = 0; i < 4; ++i) row_contact.push_back(f[i]);
}

void FastLoop::account_clips() {
  if (held.within) {
    if (clipping_any) {
      for (bool& c : clipping) c = false;
      clipping_any = false;
    }
    return;
  }
  const Envelope& env = plant->envelope;
  clipping_any = true;
  for (int j = 0; j < 3; ++j) {
    double lo, hi;
    if (env.geared) {
      env.ends(j, held.omega[j], lo, hi);
    } else {
      lo = -env.limit[j];
      hi = env.limit[j];
    }
    const double r = held.raw[j];
    const bool over = r > hi || r < lo;
    clips[j] += over;
    if (over && !clipping[j]) {
      clip_t.push_back(t);
      clip_joint.push_back(j);
      clip_raw.push_back(r);
      clip_limit.push_back(r > hi ? hi : -lo);
    }
    clipping[j] = over;
  }
}

int FastLoop::run() {
  Plant& P = *plant;
  PhaseDynamics& phase = P.phases[kind];
  const int ny = 2 * phase.nq;
  const size_t m = phase.kinds.size();
  std::vector<double> values(m), k(7 * ny), ytmp(ny);
  Vec y1(ny), dy(ny);
  Vec6 q, v;
  double out[3], forces[4];
  check_due = false;
  for (;;) {
    double next_sample = double(n) / rate;
    if (t >= next_sample) {
      if (t >= t_return) return TOP;
      if (n > 0 && !command->ready(t, kind)) return TOP;
      phase.air_state(y.data(), q, v);
      before = held;
      if (n > 0) {
        if (!command->torque(t, kind, q, v, out)) return TOP;
        Held now;
        for (int j = 0; j < 3; ++j) {
          now.raw[j] = out[j];
          now.omega[j] = P.envelope.geared ? v[3 + j] : before.omega[j];
        }
        double applied[3];
        const bool bound = P.envelope.clip(now.raw, now.omega, applied);
        now.within = !bound;
        for (int j = 0; j < 3; ++j) now.tau[j] = bound ? applied[j] : now.raw[j];
        held = now;
      }
      has_k1 = false;
      if (phase.reads_forces) {
        k1.resize(ny);
        phase.rhs(y.data(), held.raw, P.envelope, held.tau, k1.data());
        P.guard_values(kind, y.data(), k1.data(), values.data(), true, forces);
        onsets.clear();
        for (size_t j = 0; j < m; ++j)
          if (phase.force[j] && values[j] <= 0.0 && !active[j]) onsets.push_back(int(j));
        if (!onsets.empty()) {
          n += 1;
          return SAMPLE_ONSET;
        }
        has_k1 = true;
      }
      if (has_k1) {
        sample_row(q, v, k1.data(), forces);
      } else {
        if (phase.kind != AIR) phase.rhs(y.data(), held.raw, P.envelope, held.tau, dy.data());
        sample_row(q, v, dy.data());
      }
      account_clips();
      n += 1;
      next_sample = double(n) / rate;
    }
    if (t >= t_final) return TOP;
    // advance: one accepted step towards t_stop
    const double t_stop = std::min(next_sample, t_final);
    if (!has_k1) {
      k1.resize(ny);
      phase.rhs(y.data(), held.raw, P.envelope, held.tau, k1.data());
      has_k1 = true;
    }
    double hh = h, hs, t1, err;
    for (;;) {
      if (hh >= (t_stop - t) * (1.0 - 1e-9)) {
        hs = t_stop - t;
        t1 = t_stop;
      } else {
        hs = hh;
        t1 = t + hh;
      }
      err = DormandPrince::step(P, kind, held.raw, held.tau, y.data(), hs, k1.data(), ny, k.data(),
                                y1.data(), ytmp.data());
      if (err <= 1.0) break;
      if (!std::isfinite(err)) return TOP;  // (Python repeats the step and raises)
      hh = DormandPrince::new_step_size(hs, err, true);
      if (hh < H_MIN) return TOP;
    }
    steps += 1;
    if (steps > checkpoint) {  // the work budget's check is due after this step (Python does it)
      check_due = true;
      check_t = t;
      check_hs = hs;
    }
    const double h_next = DormandPrince::new_step_size(hs, err, false);
    h = t1 == t_stop ? std::max(hh, h_next) : h_next;
    const double* k7 = k.data() + 6 * ny;
    P.guard_values(kind, y1.data(), k7, values.data());
    onsets.clear();
    for (size_t j = 0; j < m; ++j) {
      const bool bad = values[j] <= 0.0;
      if (bad && !active[j]) onsets.push_back(int(j));
      active[j] = active[j] && bad;
    }
    for (size_t j = 0; j < m; ++j)  // ContactGuards.watch: a latched geometric guard gone below −ε
      if (phase.geometric[j] && active[j] && values[j] < -P.floor.eps) onsets.push_back(int(j));
    if (!onsets.empty()) {
      step_t0 = t;
      step_hs = hs;
      step_t1 = t1;
      step_y0 = y;
      step_y1 = y1;
      step_k1 = k1;
      stages = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          k.data(), 7, ny);
      return STEP_ONSET;
    }
    t = t1;
    y = y1;
    k1 = Eigen::Map<const Vec>(k7, ny);
    if (check_due) return CHECK;
  }
}

}  // namespace jumpbot
