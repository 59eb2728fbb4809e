// Known-answer tests of the Dormand-Prince integrator: convergence order on ODEs with closed-form solutions,
// the ode45 step-control rules, events, failure statuses, and no allocation per step.
#include "qtune/ode/dormand_prince.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <iomanip>
#include <cmath>
#include <cstdlib>
#include <new>
#include <utility>
#include <vector>

#include "../support/allocation_counter.h"

namespace qtune::ode {
namespace {

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec1 = Eigen::Matrix<double, 1, 1>;

// Harmonic oscillator y'' = -y: y = (cos t, -sin t) from (1, 0).
struct Oscillator {
  void operator()(double, const Vec2& y, Vec2& dy) const { dy << y[1], -y[0]; }
};

struct HalfCrossing {
  static constexpr int kCount = 1;
  void operator()(double, const Vec1& y, double* g) const { g[0] = y[0] - 0.5; }
};
struct CosineCrossing {
  static constexpr int kCount = 1;
  void operator()(double, const Vec2& y, double* g) const { g[0] = -y[0] - 0.5; }
};

// Integrates with a fixed step h: loose tolerances so that every step is accepted at max_step.
double FixedStepError(double h, double tf) {
  Options o;
  o.rtol = 0.5;
  o.atol = 1e3;
  o.max_step = h;
  o.initial_step = h;
  Vec2 y(1.0, 0.0);
  const Result r = Integrate<2>(Oscillator{}, 0.0, tf, y, o);
  EXPECT_EQ(r.status, Status::kReachedEnd);
  EXPECT_EQ(r.stats.rejected, 0);
  return (y - Vec2(std::cos(tf), -std::sin(tf))).norm();
}

TEST(DormandPrince, FifthOrderConvergenceOfTheSolution) {
  // Global error of a 5th-order method: halving h divides it by 2^5 = 32.
  const double e1 = FixedStepError(0.1, 4.0);
  const double e2 = FixedStepError(0.05, 4.0);
  const double e3 = FixedStepError(0.025, 4.0);
  const double order12 = std::log2(e1 / e2);
  const double order23 = std::log2(e2 / e3);
  EXPECT_NEAR(order12, 5.0, 0.3);
  EXPECT_NEAR(order23, 5.0, 0.3);
}

TEST(DormandPrince, DenseOutputIsFourthOrder) {
  // The ntrp45 interpolant's local error inside a step is O(h^5): halving h divides it by ~32 (global
  // interpolation error O(h^4 .. h^5)); check at least 4th order.
  auto max_interp_error = [](double h) {
    Options o;
    o.rtol = 0.5;
    o.atol = 1e3;
    o.max_step = h;
    o.initial_step = h;
    Vec2 y(1.0, 0.0);
    double worst = 0.0;
    auto observe = [&](const DenseStep<2>& step) {
      Vec2 yi;
      for (double s : {0.25, 0.5, 0.75}) {
        const double t = step.t_begin() + s * (step.t_end() - step.t_begin());
        step.Evaluate(t, &yi);
        worst = std::max(worst, (yi - Vec2(std::cos(t), -std::sin(t))).norm());
      }
    };
    Integrate<2>(Oscillator{}, 0.0, 2.0, y, o, observe);
    return worst;
  };
  const double order = std::log2(max_interp_error(0.1) / max_interp_error(0.05));
  EXPECT_GT(order, 3.8);
}

TEST(DormandPrince, DenseOutputMatchesStepEnds) {
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-9;
  Vec2 y(1.0, 0.0);
  auto observe = [&](const DenseStep<2>& step) {
    Vec2 a, b;
    step.Evaluate(step.t_begin(), &a);
    step.Evaluate(step.t_end(), &b);
    EXPECT_NEAR((a - step.y_begin()).norm(), 0.0, 1e-15);
    EXPECT_NEAR((b - step.y_end()).norm(), 0.0, 1e-14);
  };
  Integrate<2>(Oscillator{}, 0.0, 3.0, y, o, observe);
}

// The batched and ranged forms of the interpolant are the single-time form, bit for bit, at every time of
// every step (they exist for speed: the metric sampling of step_objective.h relies on the equality).
TEST(DormandPrince, BatchedAndRangedInterpolantsEqualEvaluateToTheBit) {
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-9;
  Vec2 y(1.0, 0.0);
  int steps = 0;
  auto observe = [&](const DenseStep<2>& step) {
    ++steps;
    constexpr int kBatch = DenseStep<2>::kBatch;
    for (int n = 1; n <= kBatch; ++n) {
      double t[kBatch];
      for (int m = 0; m < n; ++m) t[m] = step.t_begin() + (step.t_end() - step.t_begin()) * (m + 1) / (n + 1);
      const auto times = step.At(t, n);
      double batch[kBatch][2];
      step.EvaluateRange(times, 0, 2, &batch[0][0], 2);
      double second_only[kBatch];
      step.EvaluateRange(times, 1, 1, second_only, 1);
      for (int m = 0; m < n; ++m) {
        Vec2 single;
        step.Evaluate(t[m], &single);
        double ranged[2];
        step.EvaluateRange(t[m], 0, 2, ranged);
        for (int c = 0; c < 2; ++c) {
          EXPECT_EQ(batch[m][c], single[c]) << "t " << t[m] << " component " << c << " batch of " << n;
          EXPECT_EQ(ranged[c], single[c]);
        }
        EXPECT_EQ(second_only[m], single[1]);
      }
    }
  };
  Integrate<2>(Oscillator{}, 0.0, 3.0, y, o, observe);
  EXPECT_GT(steps, 10);
}

// The interpolant is evaluated in Hairer's form from the step's end values and slopes; it must be ode45's
// ntrp45, y0 + h sum_i k_i (bi_i1 s + bi_i2 s^2 + bi_i3 s^3 + bi_i4 s^4), computed here independently from
// the stages alone, to rounding: at every step, and at the step an event cut short (whose interpolant is the
// full step's, not one through the event state).
TEST(DormandPrince, InterpolantIsOde45sNtrp45ToRounding) {
  using T = DormandPrinceTableau;
  auto ntrp45 = [](const DenseStep<2>& step, double h, double t) {
    const double s = (t - step.t_begin()) / h;
    Vec2 y = step.y_begin();
    for (int i = 0; i < 7; ++i) {
      const auto& b = T::bi[i];
      y += h * (b[0] * s + b[1] * s * s + b[2] * s * s * s + b[3] * s * s * s * s) * step.k(i);
    }
    return y;
  };
  for (const bool with_event : {false, true}) {
    Options o;
    o.rtol = 1e-6;
    o.atol = 1e-9;
    Vec2 y(1.0, 0.0);
    int steps = 0;
    bool cut = false;
    double worst = 0.0;
    auto observe = [&](const DenseStep<2>& step) {
      ++steps;
      const double h = step.h();
      cut = cut || step.t_end() < step.t_begin() + h;
      for (double share : {0.0, 0.1, 0.37, 0.5, 0.81, 1.0}) {
        const double t = step.t_begin() + share * (step.t_end() - step.t_begin());
        Vec2 hairer;
        step.Evaluate(t, &hairer);
        worst = std::max(worst, (hairer - ntrp45(step, h, t)).cwiseAbs().maxCoeff());
      }
    };
    const Result r = with_event ? Integrate<2>(Oscillator{}, 0.0, 10.0, y, o, observe, CosineCrossing{})
                                : Integrate<2>(Oscillator{}, 0.0, 10.0, y, o, observe);
    EXPECT_EQ(r.status, with_event ? Status::kEvent : Status::kReachedEnd);
    EXPECT_GT(steps, 10);
    EXPECT_EQ(cut, with_event);
    EXPECT_LT(worst, 1e-15) << (with_event ? "with" : "without") << " the event";
  }
}

TEST(DormandPrince, ToleranceControlsTheError) {
  // Exponential decay y' = -y, y(10) = e^-10: the error follows the tolerance.
  auto error = [](double rtol) {
    Options o;
    o.rtol = rtol;
    o.atol = rtol * 1e-3;
    Vec1 y;
    y << 1.0;
    Integrate<1>([](double, const Vec1& x, Vec1& dx) { dx = -x; }, 0.0, 10.0, y, o);
    return std::fabs(y[0] - std::exp(-10.0)) / std::exp(-10.0);
  };
  EXPECT_LT(error(1e-6), 1e-5);
  EXPECT_LT(error(1e-9), 1e-8);
  EXPECT_LT(error(1e-9), error(1e-6));
}

TEST(DormandPrince, Ode45InitialStepRule) {
  // For y' = -y, y0 = 1, rtol 1e-3, atol 1e-6: rh = |f0| / max(|y0|, atol/rtol) / (0.8 rtol^(1/5)) = 1/(0.8*0.2512)
  // so h0 = 0.8 * 1e-3^(1/5) = 0.200951 < hmax = 1 (0.1 * 10).
  Options o;
  o.rtol = 1e-3;
  o.atol = 1e-6;
  Vec1 y;
  y << 1.0;
  double first_h = 0.0;
  bool first = true;
  auto observe = [&](const DenseStep<1>& s) {
    if (first) first_h = s.t_end() - s.t_begin();
    first = false;
  };
  const Result r = Integrate<1>([](double, const Vec1& x, Vec1& dx) { dx = -x; }, 0.0, 10.0, y, o, observe);
  EXPECT_EQ(r.status, Status::kReachedEnd);
  // The first attempt uses h0; it is accepted for this smooth problem.
  EXPECT_NEAR(first_h, 0.8 * std::pow(1e-3, 0.2), 1e-12);
  // The first output interval caps the initial step, as ode45's htspan.
  o.first_output_interval = 0.01;
  first = true;
  Integrate<1>([](double, const Vec1& x, Vec1& dx) { dx = -x; }, 0.0, 10.0, y, o, observe);
  EXPECT_DOUBLE_EQ(first_h, 0.01);
}

TEST(DormandPrince, StepGrowthIsAtMostFiveFoldAndLandsOnTf) {
  Options o;
  o.rtol = 1e-4;
  o.atol = 1e-7;
  Vec1 y;
  y << 1.0;
  double last_h = 0.0, last_end = 0.0;
  bool ok = true;
  auto observe = [&](const DenseStep<1>& s) {
    const double h = s.t_end() - s.t_begin();
    if (last_h > 0.0 && h > 5.0 * last_h * (1 + 1e-12)) ok = false;
    last_h = h;
    last_end = s.t_end();
  };
  const Result r = Integrate<1>([](double, const Vec1& x, Vec1& dx) { dx = -0.1 * x; }, 0.0, 7.3, y, o, observe);
  EXPECT_TRUE(ok);
  EXPECT_EQ(last_end, 7.3);
  EXPECT_EQ(r.t, 7.3);
  // Max step: 0.1 |tf - t0|.
  EXPECT_LE(last_h, 0.73 * (1 + 1e-12));
  EXPECT_EQ(r.stats.rhs_calls, 1 + 6 * (r.stats.steps + r.stats.rejected));
}

TEST(DormandPrince, TerminalEventLocatedOnDenseOutput) {
  // y' = 1 from 0: the event y - 0.5 >= 0 fires at t = 0.5 exactly (linear solution, exact interpolant).
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-9;
  Vec1 y;
  y << 0.0;
  double observed_end = -1.0;
  auto observe = [&](const DenseStep<1>& s) { observed_end = s.t_end(); };
  const Result r =
      Integrate<1>([](double, const Vec1&, Vec1& dx) { dx << 1.0; }, 0.0, 2.0, y, o, observe, HalfCrossing{});
  EXPECT_EQ(r.status, Status::kEvent);
  EXPECT_EQ(r.event, 0);
  EXPECT_NEAR(r.t, 0.5, 1e-12);
  EXPECT_NEAR(y[0], 0.5, 1e-12);
  EXPECT_EQ(observed_end, r.t);
}

TEST(DormandPrince, EventOnOscillatorMatchesClosedForm) {
  // cos t reaches -0.5 first at t = 2 pi / 3; event g = -y0 - 0.5.
  Options o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  Vec2 y(1.0, 0.0);
  const Result r = Integrate<2>(Oscillator{}, 0.0, 10.0, y, o, NoObserver{}, CosineCrossing{});
  EXPECT_EQ(r.status, Status::kEvent);
  EXPECT_NEAR(r.t, 2.0 * M_PI / 3.0, 1e-8);
}

TEST(DormandPrince, BlowUpIsAStatusNotACrash) {
  // y' = y^2, y(0) = 1 blows up at t = 1.
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-9;
  Vec1 y;
  y << 1.0;
  const Result r = Integrate<1>([](double, const Vec1& x, Vec1& dx) { dx = x.cwiseProduct(x); }, 0.0, 2.0, y, o);
  EXPECT_TRUE(r.status == Status::kStepSizeUnderflow || r.status == Status::kNonFinite ||
              r.status == Status::kRhsCallCap)
      << StatusName(r.status);
  // The numerical pole sits within the accumulated error (rtol 1e-6) of the true one at t = 1.
  EXPECT_NEAR(r.t, 1.0, 1e-5) << StatusName(r.status);
}

TEST(DormandPrince, NonFiniteRightHandSide) {
  Options o;
  Vec1 y;
  y << 1.0;
  const Result r = Integrate<1>(
      [](double t, const Vec1&, Vec1& dx) { dx << (t > 0.5 ? std::nan("") : 1.0); }, 0.0, 1.0, y, o);
  EXPECT_EQ(r.status, Status::kNonFinite);
  EXPECT_LE(r.t, 0.5);
}

TEST(DormandPrince, RhsCallCap) {
  Options o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  o.max_rhs_calls = 100;
  Vec2 y(1.0, 0.0);
  const Result r = Integrate<2>(Oscillator{}, 0.0, 100.0, y, o);
  EXPECT_EQ(r.status, Status::kRhsCallCap);
  EXPECT_LE(r.stats.rhs_calls, 100);
  EXPECT_GT(r.stats.rhs_calls, 100 - 6);
}

TEST(DormandPrince, BadOptionsThrow) {
  Vec1 y;
  y << 1.0;
  auto f = [](double, const Vec1& x, Vec1& dx) { dx = -x; };
  Options o;
  o.rtol = 0.0;
  EXPECT_THROW(Integrate<1>(f, 0.0, 1.0, y, o), qtune::InvalidInput);
  o = Options{};
  o.atol = std::nan("");
  EXPECT_THROW(Integrate<1>(f, 0.0, 1.0, y, o), qtune::InvalidInput);
  o = Options{};
  o.max_step = -1.0;
  EXPECT_THROW(Integrate<1>(f, 0.0, 1.0, y, o), qtune::InvalidInput);
  o = Options{};
  EXPECT_THROW(Integrate<1>(f, 1.0, 0.0, y, o), qtune::InvalidInput);
}

TEST(DormandPrince, NoAllocationPerStep) {
  Options o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  Vec2 y(1.0, 0.0);
  long steps_seen = 0;
  auto observe = [&](const DenseStep<2>& s) {
    Vec2 yi;
    s.Evaluate(0.5 * (s.t_begin() + s.t_end()), &yi);
    ++steps_seen;
  };
  const long before = g_allocations.load();
  const Result r = Integrate<2>(Oscillator{}, 0.0, 50.0, y, o, observe);
  const long after = g_allocations.load();
  EXPECT_GT(r.stats.steps, 1000);
  EXPECT_EQ(steps_seen, r.stats.steps);
  EXPECT_EQ(after - before, 0);
}

}  // namespace
}  // namespace qtune::ode

namespace qtune::ode {
namespace {

TEST(DormandPrince, SameStepStatisticsAsMatlabOde45) {
  // MATLAB: ode45(@(t,x) -2*x + t, [0 10], 0, odeset('Stats','on')) with the default tolerances (rtol 1e-3,
  // atol 1e-6) prints "14 successful steps, 2 failed attempts, 97 function evaluations" (MATLAB Answers 480688,
  // 2019; its refine-4 output has 57 = 14 * 4 + 1 points). The same step sequence is the point of the
  // reimplementation: every tolerance-level digit of the published metrics depends on it.
  Options o;  // rtol 1e-3, atol 1e-6: ode45's defaults
  Vec1 y;
  y << 0.0;
  const Result r = Integrate<1>([](double t, const Vec1& x, Vec1& dx) { dx << -2.0 * x[0] + t; }, 0.0, 10.0, y, o);
  EXPECT_EQ(r.status, Status::kReachedEnd);
  EXPECT_EQ(r.stats.steps, 14);
  EXPECT_EQ(r.stats.rejected, 2);
  EXPECT_EQ(r.stats.rhs_calls, 97);
  EXPECT_NEAR(y[0], 4.75 + 0.25 * std::exp(-20.0), 1e-4);  // x(t) = t/2 - 1/4 + e^(-2t)/4
}

// The rejection branch of the step control against ode45's rule, recomputed here from the right-hand-side
// calls: after a first rejection of a step h_new = max(0.1, 0.8 (rtol/err)^(1/5)) h, after a further one
// h_new = h / 2 (the rule of MATLAB's ode45.m, which lib/ode follows). y' = f(t) is a quadrature, so every
// stage derivative is the logged value of f at the logged time, and err follows from Dormand & Prince's error
// weights E = b - b* (ode45's E) without the integrator: err = |h| |sum E_i k_i| / max(|y|, |y_new|,
// atol/rtol), with atol = rtol and |y| < 1 so that the denominator is 1. A narrow Gaussian bump makes the
// steps that reach it fail: three first rejections (none at the 0.1 floor) and three halvings. Fails if the
// rejection's safety factor (0.8), its exponent, the halving or the acceptance test err <= rtol changed.
TEST(DormandPrince, RejectedStepsShrinkByOde45sRuleFromTheirError) {
  constexpr double kTc = 5.0, kWidth = 0.05;
  auto f = [](double t) { return std::exp(-((t - kTc) / kWidth) * ((t - kTc) / kWidth)); };
  struct Call {
    double t, dy;
  };
  std::vector<Call> calls;
  std::vector<std::pair<double, double>> accepted;  // (t_begin, t_end) of each accepted step
  Options o;
  o.rtol = 1e-6;
  o.atol = 1e-6;
  Vec1 y;
  y << 0.0;
  const Result r = Integrate<1>(
      [&](double t, const Vec1&, Vec1& dy) {
        dy << f(t);
        calls.push_back({t, dy[0]});
      },
      0.0, 10.0, y, o, [&](const DenseStep<1>& s) { accepted.emplace_back(s.t_begin(), s.t_end()); });
  ASSERT_EQ(r.status, Status::kReachedEnd);
  ASSERT_LT(std::fabs(y[0]), 1.0);  // the integral of the bump, 0.0886: atol/rtol = 1 is the error's scale
  ASSERT_EQ(calls.size(), 1 + 6 * static_cast<std::size_t>(r.stats.steps + r.stats.rejected));
  // Dormand & Prince 1980, E = b - b* (the 5th-order weights less the embedded 4th-order ones), as in ode45.
  constexpr double kE[7] = {71.0 / 57600,      0.0,        -71.0 / 16695, 71.0 / 1920,
                            -17253.0 / 339200, 22.0 / 525, -1.0 / 40};
  // Walk the attempts: each is six calls (the stages at t + c_i h, i = 2..7, the last at t + h); its first
  // stage is the last call of the previous accepted attempt (FSAL), or the initial call.
  double t = 0.0, k0 = calls[0].dy;
  std::size_t next_accepted = 0;
  int first_rejections = 0, unclamped = 0, further_rejections = 0;
  bool rejected_before = false;  // in the current step
  double predicted_h = 0.0;      // after a rejection: the h the rule gives for the next attempt
  for (std::size_t a = 1; a + 6 <= calls.size(); a += 6) {
    const double h = calls[a + 5].t - t;
    SCOPED_TRACE(::testing::Message() << "attempt at t = " << t << ", h = " << h);
    if (predicted_h > 0.0) {
      EXPECT_NEAR(h, predicted_h, 1e-9 * predicted_h);
    }
    double sum = kE[0] * k0;
    for (int i = 1; i < 7; ++i) sum += kE[i] * calls[a + i - 1].dy;
    const double err = std::fabs(h) * std::fabs(sum);
    const bool was_accepted = next_accepted < accepted.size() && accepted[next_accepted].first == t &&
                              accepted[next_accepted].second == calls[a + 5].t;
    EXPECT_EQ(was_accepted, err <= o.rtol) << "err " << err;
    if (was_accepted) {
      ++next_accepted;
      t = calls[a + 5].t;
      k0 = calls[a + 5].dy;
      rejected_before = false;
      predicted_h = 0.0;
      continue;
    }
    if (!rejected_before) {
      const double factor = 0.8 * std::pow(o.rtol / err, 0.2);
      predicted_h = std::max(0.1, factor) * h;
      ++first_rejections;
      if (factor > 0.1) ++unclamped;
    } else {
      predicted_h = 0.5 * h;
      ++further_rejections;
    }
    rejected_before = true;
  }
  EXPECT_EQ(next_accepted, accepted.size());
  EXPECT_EQ(first_rejections + further_rejections, r.stats.rejected);
  // Both branches are exercised, the first one above its 0.1 floor.
  EXPECT_GE(unclamped, 2);
  EXPECT_GE(further_rejections, 2);
}

}  // namespace
}  // namespace qtune::ode
