// Event location inside the step the loop stopped at (STEP_ONSET): simulation/location.py in C++.
//
// The same rules in the same order: each onset guard's root θ on the step's dense output (Brent's method,
// xtol = rtol = 1e-15, scipy's brentq step for step), a latched guard by the scan of its excursion or its
// firing level −ε, the first root found again on the 5th-order solution (refine), guards that dipped
// below −ε before it (earlier_crossings), the nearest θ to the right where a jumping guard is ≤ 0. Anything
// unusual (a non-finite value, no convergence, no sign change where the Python code would raise) answers
// "not located" and the Python simulator locates the event itself, with its own errors.
#include "core.hpp"

#include <algorithm>
#include <cmath>

namespace jumpbot {

namespace {

// Dormand–Prince's dense output (numerics/integrators.py _P): y(θ) = y0 + h Σ_l (P_l · [θ, θ², θ³, θ⁴]) k_l
const double P[7][4] = {
    {1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0, -12715105075.0 / 11282082432.0},
    {0.0, 0.0, 0.0, 0.0},
    {0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0, 87487479700.0 / 32700410799.0},
    {0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0, -10690763975.0 / 1880347072.0},
    {0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0, 701980252875.0 / 199316789632.0},
    {0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0, -1453857185.0 / 822651844.0},
    {0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0}};

const double SAME_TIME = 1e-12;  // s (location.SAME_TIME)
const double ROUND_OFF = 1e-15;  // location.ROUND_OFF
const double TOL = 1e-15;        // brentq's xtol and rtol there

// location.SCAN: 2^-40 … 2^-6, then 1/32 … 1 (a latched guard's excursion above zero)
std::vector<double> make_scan() {
  std::vector<double> s;
  for (int k = -40; k < -5; ++k) s.push_back(std::ldexp(1.0, k));
  for (int j = 1; j <= 32; ++j) s.push_back(j / 32.0);
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}
const std::vector<double> scan = make_scan();

enum BrentStatus { CONVERGED = 0, SIGN_ERROR = 1, NOT_CONVERGED = 2, NOT_FINITE = 3 };

struct Failed {
  int status;
};

// scipy.optimize.brentq (scipy/optimize/Zeros/brentq.c), with its wrapper's NaN check
template <class F>
double brentq(F&& f, double xa, double xb, int iter, int& status) {
  double xpre = xa, xcur = xb, xblk = 0.0, fblk = 0.0, spre = 0.0, scur = 0.0;
  auto call = [&](double x) {
    const double v = f(x);
    if (std::isnan(v)) throw Failed{NOT_FINITE};
    return v;
  };
  double fpre = call(xpre), fcur = call(xcur);
  status = CONVERGED;
  if (fpre == 0.0) return xpre;
  if (fcur == 0.0) return xcur;
  if (std::signbit(fpre) == std::signbit(fcur)) {
    status = SIGN_ERROR;
    return 0.0;
  }
  for (int i = 0; i < iter; ++i) {
    if (fpre != 0.0 && fcur != 0.0 && std::signbit(fpre) != std::signbit(fcur)) {
      xblk = xpre;
      fblk = fpre;
      spre = scur = xcur - xpre;
    }
    if (std::fabs(fblk) < std::fabs(fcur)) {
      xpre = xcur;
      xcur = xblk;
      xblk = xpre;
      fpre = fcur;
      fcur = fblk;
      fblk = fpre;
    }
    const double delta = (TOL + TOL * std::fabs(xcur)) / 2.0;
    const double sbis = (xblk - xcur) / 2.0;
    if (fcur == 0.0 || std::fabs(sbis) < delta) return xcur;
    if (std::fabs(spre) > delta && std::fabs(fcur) < std::fabs(fpre)) {
      double stry;
      if (xpre == xblk) {
        stry = -fcur * (xcur - xpre) / (fcur - fpre);  // interpolate
      } else {
        const double dpre = (fpre - fcur) / (xpre - xcur);  // extrapolate
        const double dblk = (fblk - fcur) / (xblk - xcur);
        stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre));
      }
      if (2.0 * std::fabs(stry) < std::min(std::fabs(spre), 3.0 * std::fabs(sbis) - delta)) {
        spre = scur;  // good short step
        scur = stry;
      } else {
        spre = sbis;  // bisect
        scur = sbis;
      }
    } else {
      spre = sbis;
      scur = sbis;
    }
    xpre = xcur;
    fpre = fcur;
    xcur += std::fabs(scur) > delta ? scur : (sbis > 0.0 ? delta : -delta);
    fcur = call(xcur);
  }
  status = NOT_CONVERGED;
  return xcur;
}

// brentq where the Python code lets every error through
template <class F>
double root(F&& f, double a, double b, int iter) {
  int status;
  const double r = brentq(f, a, b, iter, status);
  if (status != CONVERGED) throw Failed{status};
  return r;
}

// location._right_of_jump
template <class F>
double right_of_jump(F&& value, double theta) {
  for (int k = 0; k < 16; ++k) {
    if (theta >= 1.0 || value(theta) <= 0.0) return theta;
    theta = std::nextafter(theta, 2.0);
  }
  return theta;
}

}  // namespace

bool FastLoop::locate(double& theta_out, std::vector<int>& first_out, double& t_event, Vec& y_event) {
  Plant& plant_ = *plant;
  PhaseDynamics& ph = plant_.phases[kind];
  const int n = int(step_y0.size());
  const size_t m = ph.kinds.size();
  const double t0 = step_t0, h = step_hs, eps = plant_.floor.eps;
  const double* y0 = step_y0.data();
  std::vector<double> values(m), ybuf(n), dybuf(n), kk(7 * n), ytmp(n);

  auto guards_at = [&](const double* yy, bool always_rhs) {
    const double* dy = nullptr;
    if (always_rhs || ph.reads_forces) {
      ph.rhs(yy, held.raw, plant_.envelope, held.tau, dybuf.data());
      dy = dybuf.data();
    }
    plant_.guard_values(kind, yy, dy, values.data());
  };
  // guard i on the dense output at θ (location.locate's value)
  auto dense_value = [&](double theta, int i) {
    const double pw[4] = {theta, theta * theta, std::pow(theta, 3.0), std::pow(theta, 4.0)};
    double w[7];
    for (int l = 0; l < 7; ++l) w[l] = P[l][0] * pw[0] + P[l][1] * pw[1] + P[l][2] * pw[2] + P[l][3] * pw[3];
    for (int j = 0; j < n; ++j) {
      double s = 0.0;
      for (int l = 0; l < 7; ++l) s += w[l] * stages(l, j);
      ybuf[j] = y0[j] + h * s;
    }
    guards_at(ybuf.data(), false);
    return values[i];
  };
  // the 5th-order solution over θh (stepper.solution)
  auto solution = [&](double theta, double* out) {
    const double hh = theta * h;
    if (hh == 0.0) {
      for (int j = 0; j < n; ++j) out[j] = y0[j];
      return;
    }
    DormandPrince::step(plant_, kind, held.raw, held.tau, y0, hh, step_k1.data(), n, kk.data(), out, ytmp.data());
  };
  auto solution_value = [&](double theta, int i) {
    solution(theta, ybuf.data());
    guards_at(ybuf.data(), false);
    return values[i];
  };

  try {
    // locate
    std::vector<std::pair<double, int>> roots;
    for (int i : onsets) {
      auto value = [&](double theta) { return dense_value(theta, i); };
      double theta;
      if (value(0.0) <= 0.0) {  // _latched_root
        double rising = -1.0;
        theta = -1.0;
        for (double s : scan) {
          const double g = value(s);
          if (rising < 0.0) {
            if (g > ROUND_OFF) rising = s;
          } else if (g <= 0.0) {
            theta = root(value, rising, s, 200);
            break;
          }
        }
        if (theta < 0.0) {
          auto shifted = [&](double x) { return value(x) + eps; };
          if (shifted(0.0) <= 0.0)
            theta = 0.0;
          else if (shifted(1.0) > 0.0)
            theta = 1.0;
          else
            theta = root(shifted, 0.0, 1.0, 200);
        }
      } else if (value(1.0) > 0.0) {
        theta = 1.0;
      } else {
        theta = right_of_jump(value, root(value, 0.0, 1.0, 200));
      }
      roots.emplace_back(theta, i);
    }
    double first = 2.0;
    for (auto& r : roots) first = std::min(first, r.first);
    std::vector<int> firsts;
    for (auto& r : roots)
      if ((r.first - first) * h <= SAME_TIME) firsts.push_back(r.second);
    double theta = first;
    y_event.resize(n);
    if (theta >= 1.0) {
      t_event = step_t1;
      y_event = step_y1;
    } else if (theta <= 0.0) {
      t_event = t0;
      y_event = step_y0;
    } else {
      {  // refine
        const int i = firsts[0];
        auto value = [&](double x) { return solution_value(x, i); };
        const double low = std::max(theta - 1e-3, 0.0), high = std::min(theta + 1e-3, 1.0);
        // (NaN values and brentq's ValueError leave θ as it is, as the Python code's except does)
        const double v_low = value(low);
        if (v_low > 0.0 && 0.0 >= value(high)) {
          int status;
          double r = 0.0;
          try {
            r = brentq(value, low, high, 100, status);
          } catch (const Failed& f) {
            status = f.status;
          }
          if (status == NOT_CONVERGED) throw Failed{status};
          if (status == CONVERGED) theta = right_of_jump(value, r);
        }  // (a NaN at either end compares false, in Python too: θ unchanged)
      }
      {  // earlier_crossings
        solution(theta, ybuf.data());
        guards_at(ybuf.data(), true);
        std::vector<int> past;
        for (size_t i = 0; i < m; ++i)
          if (values[i] < -eps && !active[i] && ph.state_only[i]) past.push_back(int(i));
        if (!past.empty()) {
          std::vector<std::pair<double, int>> earlier;
          const double upper = theta;
          for (int i : past) {
            auto value = [&](double x) { return solution_value(x, i); };
            if (value(0.0) > 0.0) earlier.emplace_back(right_of_jump(value, root(value, 0.0, upper, 100)), i);
          }
          if (!earlier.empty()) {
            double e_first = 2.0;
            for (auto& r : earlier) e_first = std::min(e_first, r.first);
            firsts.clear();
            for (auto& r : earlier)
              if ((r.first - e_first) * h <= SAME_TIME) firsts.push_back(r.second);
            theta = e_first;
          }
        }
      }
      t_event = t0 + theta * h;
      solution(theta, y_event.data());
    }
    theta_out = theta;
    first_out = firsts;
    return true;
  } catch (const Failed&) {
    return false;
  }
}

}  // namespace jumpbot
