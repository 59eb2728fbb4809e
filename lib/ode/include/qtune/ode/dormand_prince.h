// Dormand-Prince 5(4) with the semantics of MATLAB's ode45, which the paper uses for every scenario (Sec. 2.7.1,
// Table 4). "Semantics" means the same step sequence in exact arithmetic:
//  - error estimate: err = |h| * || (sum_i E_i k_i) ./ max(max(|y|, |y_new|), atol / rtol) ||_inf, a step is
//    accepted when err <= rtol (the mixed error test of ode45, normcontrol off, scalar tolerances);
//  - step-size control: after a rejection h *= max(0.1, 0.8 (rtol/err)^(1/5)) the first time in a step and
//    h /= 2 after that; after an acceptance without rejection h /= max(0.2, 1.25 (err/rtol)^(1/5)) (so h grows at
//    most 5x); no growth after a step that needed a rejection;
//  - initial step: min(max_step, first output interval), cut to 1/rh with
//    rh = ||f(t0, y0) ./ max(|y0|, atol/rtol)||_inf / (0.8 rtol^(1/5)), and at least 16 eps(t0);
//  - maximum step: 0.1 |tf - t0| unless set; a step within 10 % of the end is stretched to land on tf;
//  - minimum step 16 eps(t): a rejection at that size is a step-size underflow;
//  - FSAL: the last stage of an accepted step is the first of the next (6 right-hand-side calls per attempt);
//  - dense output: ode45's quartic interpolant (ntrp45), evaluated in Hairer's form (DenseStep): the same
//    polynomial, so the same values to rounding;
//  - terminal events: g_i(t, y) crossing from < 0 to >= 0 between two step ends stops the integration at the
//    crossing, located on the dense output (Illinois regula falsi) to 128 eps(t).
// A reimplementation rather than Boost.Odeint: odeint's controlled_runge_kutta uses a different error norm
// (max of |err_i| / (atol + rtol * (|x_i| + |dxdt_i| h))), different growth limits and no ode45 initial-step rule,
// so its step sequences, and hence every tolerance-level digit of the published metrics, would differ. The loop
// here is a few hundred lines, fixed-size, and allocation-free.
//
// Cost: 6 right-hand-side calls per attempted step (plus 1 at the start), O(N) work besides; no allocation (all
// state is fixed-size Eigen vectors on the stack when N is a compile-time size).
// Thread safety: Integrate is reentrant; the system, observer and events are called on the calling thread only.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <string_view>
#include <type_traits>

#include "qtune/core/error.h"

namespace qtune::ode {

enum class Status {
  kReachedEnd,          // integrated to tf
  kEvent,               // a terminal event fired; Result::t is the event time
  kStepSizeUnderflow,   // a step was rejected at the minimum step size 16 eps(t)
  kRhsCallCap,          // the next attempt would exceed Options::max_rhs_calls
  kNonFinite,           // a right-hand side or error estimate was not finite
  kStopped,             // the observer asked to stop (returned false); Result::t is the end of its last step
};
std::string_view StatusName(Status status);

struct Options {
  double rtol = 1e-3;                  // relative tolerance, >= 100 eps
  double atol = 1e-6;                  // absolute tolerance (all components), > 0
  double max_step = 0.0;               // [time] 0: ode45's default 0.1 |tf - t0|
  double initial_step = 0.0;           // [time] 0: ode45's automatic choice
  double first_output_interval = 0.0;  // [time] ode45's htspan (tspan(2) - tspan(1)); 0: tf - t0
  long max_rhs_calls = 0;              // 0: no cap
  // Throws qtune::InvalidInput naming the bad field.
  void Validate() const;
};

struct Stats {
  long steps = 0;      // accepted steps
  long rejected = 0;   // rejected attempts
  long rhs_calls = 0;  // right-hand-side evaluations
};

struct Result {
  Status status = Status::kReachedEnd;
  double t = 0.0;  // time reached: tf, the event time, or the last accepted time on failure
  Stats stats;
  int event = -1;  // index of the terminal event that fired (status kEvent)
};

// The Dormand-Prince tableau of ode45.
struct DormandPrinceTableau {
  static constexpr double c[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
  static constexpr double a21 = 1.0 / 5;
  static constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
  static constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
  static constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                          a54 = -212.0 / 729;
  static constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                          a65 = -5103.0 / 18656;
  static constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                          b6 = 11.0 / 84;
  // Error coefficients (5th minus 4th order weights), ode45's E.
  static constexpr double e[7] = {71.0 / 57600,     0.0,          -71.0 / 16695, 71.0 / 1920,
                                  -17253.0 / 339200, 22.0 / 525, -1.0 / 40};
  // ntrp45: y(t + s h) = y + h sum_i k_i (bi[i][0] s + bi[i][1] s^2 + bi[i][2] s^3 + bi[i][3] s^4).
  static constexpr double bi[7][4] = {{1.0, -183.0 / 64, 37.0 / 12, -145.0 / 128},
                                      {0.0, 0.0, 0.0, 0.0},
                                      {0.0, 1500.0 / 371, -1000.0 / 159, 1000.0 / 371},
                                      {0.0, -125.0 / 32, 125.0 / 12, -375.0 / 64},
                                      {0.0, 9477.0 / 3392, -729.0 / 106, 25515.0 / 6784},
                                      {0.0, -11.0 / 7, 11.0 / 3, -55.0 / 28},
                                      {0.0, 3.0 / 2, -4.0, 5.0 / 2}};
};

// One accepted step with its dense output, handed to the observer. Valid only during the observer call.
template <int N>
class DenseStep {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  // y_full: the state at t0 + h (the step's own end); y_end: the state at t_end (= y_full unless an event cut
  // the step short, then the interpolant there).
  DenseStep(double t0, double h, double t_end, const Vec& y0, const Vec& y_full, const Vec& y_end,
            const std::array<Vec, 7>& k)
      : t0_(t0), h_(h), t_end_(t_end), y0_(y0), y_full_(y_full), y_end_(y_end), k_(k) {}

  double t_begin() const { return t0_; }
  // End of the step: t0 + h, or the event time when a terminal event cut the step short.
  double t_end() const { return t_end_; }
  // The step's length h, whose interpolant this is (t_end() - t_begin() unless an event cut the step).
  double h() const { return h_; }
  const Vec& y_begin() const { return y0_; }
  const Vec& y_end() const { return y_end_; }
  // Stage derivatives: k(0) = f(t_begin, y_begin); k(6) = f(t0 + h, y(t0 + h)).
  const Vec& k(int i) const { return k_[i]; }

  // ode45's interpolant at t in [t_begin, t_begin + h]; 4th-order accurate, continuous across steps.
  void Evaluate(double t, Vec* y) const { EvaluateRange(At(&t, 1), 0, N, y->data(), N); }
  // Components first .. first + count - 1 of the same interpolant, into out[0 .. count): for an observer that
  // needs a few states of a larger system.
  void EvaluateRange(double t, int first, int count, double* out) const {
    EvaluateRange(At(&t, 1), first, count, out, count);
  }

  // The same at up to kBatch times at once: each component's polynomial is formed once for the batch, and
  // the loops run across the times (independent of each other), which the compiler vectorizes. Every form
  // computes a value with the same operations in the same order: the same bits as Evaluate.
  static constexpr int kBatch = 8;
  struct Times {
    int count;            // times in the batch, 0 < count <= kBatch
    double s[kBatch];     // (t - t_begin) / h
    double s1[kBatch];    // 1 - s
  };
  Times At(const double* t, int count) const {
    assert(count > 0 && count <= kBatch);
    Times out;
    out.count = count;
    for (int m = 0; m < count; ++m) {
      out.s[m] = (t[m] - t0_) / h_;
      out.s1[m] = 1.0 - out.s[m];
    }
    return out;
  }
  // Components first .. first + count - 1 at the batch's times: out[m * stride + (c - first)] is component c
  // at time m.
  void EvaluateRange(const Times& times, int first, int count, double* out, int stride) const {
    assert(first >= 0 && count >= 0 && first + count <= N);
    const double* s = times.s;
    const double* s1 = times.s1;
    for (int c = first; c < first + count; ++c) {
      // ntrp45 in Hairer's form (the contd5 of DOPRI5, with ntrp45's own quartic coefficient; the same
      // polynomial as ode45's y + h sum_i k_i (bi_i1 s + bi_i2 s^2 + bi_i3 s^3 + bi_i4 s^4), checked
      // exactly in rational arithmetic):
      // y(s) = y0 + s (r1 + (1 - s) (r2 + s (r3 + (1 - s) r4))), where r1 = y(t0 + h) - y0, r2 = h k0 - r1,
      // r3 = r1 - h k6 - r2 (the end values and slopes) and r4 = h sum_i bi_i4 k_i. Four multiplications and
      // four additions per time instead of ntrp45's seven weights and six products.
      using T = DormandPrinceTableau;
      const double y0 = y0_[c];
      const double r1 = y_full_[c] - y0;
      const double r2 = h_ * k_[0][c] - r1;
      const double r3 = (r1 - h_ * k_[6][c]) - r2;
      const double r4 = h_ * (T::bi[0][3] * k_[0][c] + T::bi[2][3] * k_[2][c] + T::bi[3][3] * k_[3][c] +
                              T::bi[4][3] * k_[4][c] + T::bi[5][3] * k_[5][c] + T::bi[6][3] * k_[6][c]);
      for (int m = 0; m < times.count; ++m)
        out[m * stride + (c - first)] = y0 + s[m] * (r1 + s1[m] * (r2 + s[m] * (r3 + s1[m] * r4)));
    }
  }

 private:
  double t0_, h_, t_end_;
  const Vec& y0_;
  const Vec& y_full_;
  const Vec& y_end_;
  const std::array<Vec, 7>& k_;
};

// No terminal events.
struct NoEvents {
  static constexpr int kCount = 0;
  template <class Vec>
  void operator()(double, const Vec&, double*) const {}
};

// Observer that ignores every step.
struct NoObserver {
  template <class Step>
  void operator()(const Step&) {}
};

// Calls the observer; true unless it returns a bool and that is false (a request to stop).
template <class Observer, class Step>
bool Observe(Observer& observe, const Step& step) {
  if constexpr (std::is_same_v<decltype(observe(step)), bool>) {
    return observe(step);
  } else {
    observe(step);
    return true;
  }
}

namespace detail {
// MATLAB's eps(t): the spacing of doubles at |t|.
inline double Spacing(double t) {
  const double a = std::fabs(t);
  return std::nextafter(a, std::numeric_limits<double>::infinity()) - a;
}
}  // namespace detail

// Integrates y' = f(t, y) from t0 to tf > t0, in place on y. 
//  f(double t, const Vec& y, Vec& dy) computes the right-hand side;
//  observe(const DenseStep<N>&) is called after every accepted step (not after failures); if it returns bool,
//    false stops the integration after that step with Status::kStopped (an objective that knows enough);
//  events(double t, const Vec& y, double* g) fills Events::kCount values (see NoEvents).
// On return y holds the state at Result::t. Options are validated (qtune::InvalidInput); numerical failures are
// statuses.
template <int N, class System, class Observer = NoObserver, class Events = NoEvents>
Result Integrate(System&& f, double t0, double tf, Eigen::Matrix<double, N, 1>& y, const Options& options,
                 Observer&& observe = {}, const Events& events = {}) {
  static_assert(N > 0, "Integrate needs a compile-time state size");
  using Vec = Eigen::Matrix<double, N, 1>;
  using T = DormandPrinceTableau;
  options.Validate();
  Require(std::isfinite(t0) && std::isfinite(tf) && tf > t0, "ode: time span",
          "needs finite t0 < tf");

  Result result;
  result.t = t0;
  const double rtol = options.rtol;
  const double threshold = options.atol / rtol;
  constexpr double kPow = 1.0 / 5.0;
  const double hmax = options.max_step > 0.0 ? options.max_step : 0.1 * (tf - t0);
  const double htspan = options.first_output_interval > 0.0 ? options.first_output_interval : tf - t0;

  std::array<Vec, 7> k;
  Vec y_stage, y_new, err_vec;
  double g_old[Events::kCount > 0 ? Events::kCount : 1];
  double g_new[Events::kCount > 0 ? Events::kCount : 1];

  double t = t0;
  f(t, y, k[0]);
  result.stats.rhs_calls = 1;
  if (!k[0].allFinite() || !y.allFinite()) {
    result.status = Status::kNonFinite;
    return result;
  }
  if constexpr (Events::kCount > 0) events(t, y, g_old);

  // Initial step (ode45).
  double hmin = 16.0 * detail::Spacing(t);
  double absh;
  if (options.initial_step > 0.0) {
    absh = std::min(hmax, std::max(hmin, options.initial_step));
  } else {
    absh = std::min(hmax, htspan);
    const double rh = (k[0].array().abs() / y.array().abs().max(threshold)).maxCoeff() / (0.8 * std::pow(rtol, kPow));
    if (absh * rh > 1.0) absh = 1.0 / rh;
    absh = std::max(absh, hmin);
  }

  bool done = false;
  while (!done) {
    hmin = 16.0 * detail::Spacing(t);
    absh = std::min(hmax, std::max(hmin, absh));
    double h = absh;
    if (1.1 * absh >= std::fabs(tf - t)) {  // stretch the last step onto tf
      h = tf - t;
      absh = std::fabs(h);
      done = true;
    }

    bool no_failed = true;
    double err = 0.0;
    double t_new = t;
    for (;;) {
      if (options.max_rhs_calls > 0 && result.stats.rhs_calls + 6 > options.max_rhs_calls) {
        result.status = Status::kRhsCallCap;
        result.t = t;
        return result;
      }
      y_stage = y + (h * T::a21) * k[0];
      f(t + T::c[1] * h, y_stage, k[1]);
      y_stage = y + h * (T::a31 * k[0] + T::a32 * k[1]);
      f(t + T::c[2] * h, y_stage, k[2]);
      y_stage = y + h * (T::a41 * k[0] + T::a42 * k[1] + T::a43 * k[2]);
      f(t + T::c[3] * h, y_stage, k[3]);
      y_stage = y + h * (T::a51 * k[0] + T::a52 * k[1] + T::a53 * k[2] + T::a54 * k[3]);
      f(t + T::c[4] * h, y_stage, k[4]);
      y_stage = y + h * (T::a61 * k[0] + T::a62 * k[1] + T::a63 * k[2] + T::a64 * k[3] + T::a65 * k[4]);
      f(t + h, y_stage, k[5]);
      t_new = done ? tf : t + h;
      h = t_new - t;
      y_new = y + h * (T::b1 * k[0] + T::b3 * k[2] + T::b4 * k[3] + T::b5 * k[4] + T::b6 * k[5]);
      f(t_new, y_new, k[6]);
      result.stats.rhs_calls += 6;

      err_vec = T::e[0] * k[0] + T::e[2] * k[2] + T::e[3] * k[3] + T::e[4] * k[4] + T::e[5] * k[5] +
                T::e[6] * k[6];
      err = absh * (err_vec.array().abs() / y.array().abs().max(y_new.array().abs()).max(threshold)).maxCoeff();
      if (!std::isfinite(err) || !y_new.allFinite() || !k[6].allFinite()) {
        result.status = Status::kNonFinite;
        result.t = t;
        return result;
      }
      if (err <= rtol) break;

      ++result.stats.rejected;
      if (absh <= hmin) {
        result.status = Status::kStepSizeUnderflow;
        result.t = t;
        return result;
      }
      if (no_failed) {
        no_failed = false;
        absh = std::max(hmin, absh * std::max(0.1, 0.8 * std::pow(rtol / err, kPow)));
      } else {
        absh = std::max(hmin, 0.5 * absh);
      }
      h = absh;
      done = false;
    }
    ++result.stats.steps;

    // Terminal events: a crossing from < 0 to >= 0 between t and t_new.
    double t_end = t_new;
    int fired = -1;
    if constexpr (Events::kCount > 0) {
      events(t_new, y_new, g_new);
      DenseStep<N> probe(t, h, t_new, y, y_new, y_new, k);
      for (int i = 0; i < Events::kCount; ++i) {
        if (!(g_old[i] < 0.0 && g_new[i] >= 0.0)) continue;
        // Illinois regula falsi on the interpolant for the earliest crossing among the events.
        double ta = t, tb = t_new, ga = g_old[i], gb = g_new[i];
        int side = 0;
        Vec y_probe;
        double g_probe[Events::kCount];
        for (int it = 0; it < 200 && tb - ta > 128.0 * detail::Spacing(tb); ++it) {
          double tc = tb - gb * (tb - ta) / (gb - ga);
          if (!(tc > ta && tc < tb)) tc = 0.5 * (ta + tb);
          probe.Evaluate(tc, &y_probe);
          events(tc, y_probe, g_probe);
          const double gc = g_probe[i];
          if (gc >= 0.0) {
            tb = tc;
            gb = gc;
            if (side == +1) ga *= 0.5;
            side = +1;
          } else {
            ta = tc;
            ga = gc;
            if (side == -1) gb *= 0.5;
            side = -1;
          }
        }
        if (fired < 0 || tb < t_end) {
          t_end = tb;
          fired = i;
        }
      }
      if (fired >= 0) {
        probe.Evaluate(t_end, &y_stage);
        if (t_end >= t_new) y_stage = y_new;
        Observe(observe, DenseStep<N>(t, h, t_end, y, y_new, y_stage, k));  // the run ends here either way
        y = y_stage;
        result.status = Status::kEvent;
        result.event = fired;
        result.t = t_end;
        return result;
      }
      for (int i = 0; i < Events::kCount; ++i) g_old[i] = g_new[i];
    }

    if (!Observe(observe, DenseStep<N>(t, h, t_new, y, y_new, y_new, k))) {
      y = y_new;
      result.t = t_new;
      result.status = Status::kStopped;
      return result;
    }
    if (done) break;
    if (no_failed) {
      const double temp = 1.25 * std::pow(err / rtol, kPow);
      absh = temp > 0.2 ? absh / temp : 5.0 * absh;
    }
    t = t_new;
    y = y_new;
    k[0] = k[6];
  }
  y = y_new;
  result.t = tf;
  result.status = Status::kReachedEnd;
  return result;
}

}  // namespace qtune::ode
