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

// Integrates y' = f(t, y) from t0 to tf > t0 in place on y, by the rules in this file's opening comment.
//
//  f(double t, const Vec& y, Vec& dy): the right-hand side, dy = f(t, y); Vec is Eigen::Matrix<double, N, 1>,
//  and
//    dy never aliases y. It may be called at any t in [t0, tf] (stage times), not in increasing order.
//  observe(const DenseStep<N>& step): called after every accepted step (never after a rejected attempt or a
//    failure), with the step's dense output, valid during the call only. If it returns bool, false stops the
//    integration after that step with Status::kStopped (an objective that already knows enough).
//  events(double t, const Vec& y, double* g): fills g[0 .. Events::kCount) (see NoEvents); a g_i that goes
//  from
//    < 0 at one step end to >= 0 at the next is a terminal event: the run ends at the crossing
//    (Status::kEvent, Result::event = i, the earliest crossing when several fire in one step), and the
//    observer sees the last step cut there.
//  y: the initial state on entry; on return the state at Result::t (tf, the event time, or the last accepted
//    time when the integration failed or was stopped).
//
// Failure modes: invalid options or a time span that is not finite t0 < tf are qtune::InvalidInput (misuse);
// every numerical outcome is a status of the Result, never an exception: kNonFinite (a right-hand side, the
// initial state or the error estimate not finite), kStepSizeUnderflow (a rejection at 16 eps(t)), kRhsCallCap
// (the next attempt would pass options.max_rhs_calls). An exception thrown by f, observe or events propagates
// unchanged; y then holds the state of the last accepted step.
// Cost and memory: 6 calls of f per attempt, 1 more at the start; every buffer is a fixed-size Vec on the
// stack (N must be a compile-time size), so nothing is allocated. Reentrant; f, observe and events run on the
// calling thread. The body is in qtune/ode/detail/integrate.h.
template <int N, class System, class Observer = NoObserver, class Events = NoEvents>
Result Integrate(System&& f, double t0, double tf, Eigen::Matrix<double, N, 1>& y, const Options& options,
                 Observer&& observe = {}, const Events& events = {});

}  // namespace qtune::ode

#include "qtune/ode/detail/integrate.h"  // IWYU pragma: export
