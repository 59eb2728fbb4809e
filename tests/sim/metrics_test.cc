// Known-answer tests of the metrics of Secs. 2.5.2, 2.7.4, 2.8 and 3.4 (docs/model.md section 4). Every expected
// value is an independent closed form (or, for the second-order settling time, a dense root search on the
// analytic response), never the output of the implementation under test.
#include "qtune/sim/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>
#include <vector>

#include "qtune/core/error.h"
#include "qtune/io/data.h"

namespace qtune::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Sampled {
  std::vector<double> t;
  std::vector<double> v;
  SignalView View() const { return {t, v}; }
};

// f sampled at n + 1 equally spaced points of [t_begin, t_end].
Sampled Sample(const std::function<double(double)>& f, double t_begin, double t_end, std::size_t n) {
  Sampled s;
  for (std::size_t i = 0; i <= n; ++i) {
    const double t = t_begin + (t_end - t_begin) * static_cast<double>(i) / static_cast<double>(n);
    s.t.push_back(t);
    s.v.push_back(f(t));
  }
  return s;
}

// A polyline through (t, v) breakpoints, evaluated independently of the library.
class Polyline {
 public:
  explicit Polyline(std::vector<std::pair<double, double>> points) : points_(std::move(points)) {}
  double At(double t) const {
    if (t <= points_.front().first) return points_.front().second;
    for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
      const auto [ta, va] = points_[i];
      const auto [tb, vb] = points_[i + 1];
      if (t <= tb) return va + (vb - va) * (t - ta) / (tb - ta);
    }
    return points_.back().second;
  }
  const std::vector<std::pair<double, double>>& points() const { return points_; }

 private:
  std::vector<std::pair<double, double>> points_;
};

// A time grid of spacing about dt over [t_begin, t_end] that contains every breakpoint of `lines`, so the
// sampled signals are exactly the polylines.
std::vector<double> GridWithBreakpoints(const std::vector<const Polyline*>& lines, double t_begin,
                                        double t_end, double dt) {
  std::vector<double> t;
  const auto n = static_cast<std::size_t>(std::llround((t_end - t_begin) / dt));
  for (std::size_t i = 0; i <= n; ++i)
    t.push_back(t_begin + (t_end - t_begin) * static_cast<double>(i) / static_cast<double>(n));
  for (const Polyline* line : lines) {
    for (const auto& [tp, vp] : line->points()) {
      if (tp >= t_begin && tp <= t_end) t.push_back(tp);
    }
  }
  std::sort(t.begin(), t.end());
  std::vector<double> unique;
  for (double x : t) {
    if (unique.empty() || x - unique.back() > 1e-9) unique.push_back(x);
  }
  return unique;
}

std::vector<double> Eval(const Polyline& line, const std::vector<double>& t) {
  std::vector<double> v;
  for (double x : t) v.push_back(line.At(x));
  return v;
}

// Root of f on [lo, hi] with f(lo), f(hi) of opposite signs.
double Bisect(const std::function<double(double)>& f, double lo, double hi) {
  const bool lo_negative = f(lo) < 0.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if ((f(mid) < 0.0) == lo_negative) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

// -----------------------------------------------------------------------------------------------------------
// Primitives on smooth signals: closed-form integrals, O(dt^2) convergence.

// Error ratio when the sample spacing halves: ~4 for a second-order accurate rule.
double ConvergenceRatio(const std::function<double(std::size_t)>& error_at_n, std::size_t n) {
  return std::abs(error_at_n(n)) / std::abs(error_at_n(2 * n));
}

TEST(MetricsPrimitives, IntegralOfShiftedSineIsSecondOrderOnAnOffGridWindow) {
  const double a = 0.2345;
  const double b = 2.8765;
  const double truth = std::cos(a) - std::cos(b) + 0.5 * (b - a);  // int_a^b (sin t + 0.5) dt
  const auto error = [&](std::size_t n) {
    const Sampled s = Sample([](double t) { return std::sin(t) + 0.5; }, 0.0, 3.0, n);
    return Integral(s.View(), a, b) - truth;
  };
  EXPECT_NEAR(error(2000), 0.0, 1e-6);
  EXPECT_NEAR(ConvergenceRatio(error, 400), 4.0, 0.3);
}

TEST(MetricsPrimitives, IntegralAbsOfSineOverAFullPeriodIsFour) {
  // The zero crossings at pi and 2 pi fall inside pieces; a window of length 2 pi not on samples.
  const double a = 0.3;
  const double b = 0.3 + 2.0 * kPi;
  const auto error = [&](std::size_t n) {
    const Sampled s = Sample([](double t) { return std::sin(t); }, 0.0, 7.0, n);
    return IntegralAbs(s.View(), a, b) - 4.0;
  };
  EXPECT_NEAR(error(7000), 0.0, 1e-6);
  EXPECT_NEAR(ConvergenceRatio(error, 700), 4.0, 0.3);
}

TEST(MetricsPrimitives, IntegralSquareOfExponential) {
  const double truth = 0.5 * (1.0 - std::exp(-6.0));  // int_0^3 exp(-2t) dt
  const auto error = [&](std::size_t n) {
    const Sampled s = Sample([](double t) { return std::exp(-t); }, 0.0, 3.0, n);
    return IntegralSquare(s.View(), -kInf, kInf) - truth;
  };
  EXPECT_NEAR(error(3000), 0.0, 1e-6);
  EXPECT_NEAR(ConvergenceRatio(error, 300), 4.0, 0.3);
}

TEST(MetricsPrimitives, ItaeOfFirstOrderStepErrorMatchesClosedForm) {
  // e = exp(-(t - t0)/tau): int_t0^T (t - t0) e dt = tau^2 (1 - e^-x (1 + x)), x = (T - t0)/tau.
  const double t0 = 0.1;
  const double tau = 0.5;
  const double t_end = 4.0;
  const double x = (t_end - t0) / tau;
  const double truth = tau * tau * (1.0 - std::exp(-x) * (1.0 + x));
  const auto error = [&](std::size_t n) {
    const Sampled s = Sample([&](double t) { return std::exp(-(t - t0) / tau); }, t0, t_end, n);
    return IntegralTimeWeightedAbs(s.View(), t0, t0, t_end) - truth;
  };
  EXPECT_NEAR(error(4000), 0.0, 1e-6);
  EXPECT_NEAR(ConvergenceRatio(error, 400), 4.0, 0.3);
}

TEST(MetricsPrimitives, TimeAtOrAboveOnASine) {
  // sin t >= 0.5 on [pi/6, 5 pi/6]: measure 2 pi / 3 over one period.
  const Sampled s = Sample([](double t) { return std::sin(t); }, 0.0, 2.0 * kPi, 6283);
  EXPECT_NEAR(TimeAtOrAbove(s.View(), 0.5, 0.0, 2.0 * kPi), 2.0 * kPi / 3.0, 1e-6);
  // Half of it, pi/3, in [0, pi/2].
  EXPECT_NEAR(TimeAtOrAbove(s.View(), 0.5, 0.0, kPi / 2.0), kPi / 3.0, 1e-6);
  // A level above the signal and one below it.
  EXPECT_DOUBLE_EQ(TimeAtOrAbove(s.View(), 1.5, 0.0, 2.0 * kPi), 0.0);
  EXPECT_NEAR(TimeAtOrAbove(s.View(), -1.5, 1.0, 2.0), 1.0, 1e-12);
}

// -----------------------------------------------------------------------------------------------------------
// Primitives on a piecewise-linear signal: exact values, hand-integrated piece by piece.

// v: 2 -> -2 on [0, 1] (zero at 0.5), -2 -> 2 on [1, 3] (zero at 2), 2 on [3, 4].
Sampled Zigzag() { return {{0.0, 1.0, 3.0, 4.0}, {2.0, -2.0, 2.0, 2.0}}; }

TEST(MetricsPrimitives, ExactOnPiecewiseLinearSignalOverTheSamples) {
  const Sampled s = Zigzag();
  EXPECT_NEAR(Integral(s.View(), 0.0, 4.0), 0.0 + 0.0 + 2.0, 1e-14);
  // Four triangles of area 0.5, 0.5, 1, 1 and the rectangle 2 (a trapezoid rule on |v| would give 8).
  EXPECT_NEAR(IntegralAbs(s.View(), 0.0, 4.0), 5.0, 1e-14);
  // h (a^2 + ab + b^2) / 3 per piece: 4/3 + 8/3 + 4.
  EXPECT_NEAR(IntegralSquare(s.View(), 0.0, 4.0), 8.0, 1e-14);
  // int t |v|: [0, .5] 1/12, [.5, 1] 5/12, [1, 2] 4/3, [2, 3] 8/3, [3, 4] 7.
  EXPECT_NEAR(IntegralTimeWeightedAbs(s.View(), 0.0, 0.0, 4.0), 11.5, 1e-13);
  // v >= 1 on [0, 0.25], [2.5, 3] and [3, 4].
  EXPECT_NEAR(TimeAtOrAbove(s.View(), 1.0, 0.0, 4.0), 1.75, 1e-14);
}

TEST(MetricsPrimitives, ExactOnPiecewiseLinearSignalOverAnOffSampleWindow) {
  const Sampled s = Zigzag();
  // [0.25, 3.5]: v(0.25) = 1, v(3.5) = 2.
  EXPECT_NEAR(Integral(s.View(), 0.25, 3.5), -0.375 + 0.0 + 1.0, 1e-14);
  // [0.25, 0.5] 0.125, [0.5, 1] 0.5, [1, 3] 2, [3, 3.5] 1.
  EXPECT_NEAR(IntegralAbs(s.View(), 0.25, 3.5), 3.625, 1e-14);
  // 0.75 (1 - 2 + 4) / 3 + 2 (4 - 4 + 4) / 3 + 0.5 * 12 / 3.
  EXPECT_NEAR(IntegralSquare(s.View(), 0.25, 3.5), 0.75 + 8.0 / 3.0 + 2.0, 1e-14);
  // int t |v|: [.25, .5] 1/24, [.5, 1] 5/12, [1, 2] 4/3, [2, 3] 8/3, [3, 3.5] 13/4: 185/24.
  EXPECT_NEAR(IntegralTimeWeightedAbs(s.View(), 0.0, 0.25, 3.5), 185.0 / 24.0, 1e-13);
  // The weight is linear in t_ref: int (t - 1)|v| = 185/24 - 3.625.
  EXPECT_NEAR(IntegralTimeWeightedAbs(s.View(), 1.0, 0.25, 3.5), 185.0 / 24.0 - 3.625, 1e-13);
  EXPECT_NEAR(TimeAtOrAbove(s.View(), 1.0, 0.25, 3.5), 1.0, 1e-14);
}

TEST(MetricsPrimitives, MaximaOverWindowsUseInterpolatedEnds) {
  const Sampled s = Zigzag();
  EXPECT_DOUBLE_EQ(MaxValue(s.View(), 0.25, 0.75), 1.0);  // v(0.25) = 1, v(0.75) = -1
  EXPECT_DOUBLE_EQ(MaxAbs(s.View(), 0.25, 0.75), 1.0);
  EXPECT_NEAR(MaxValue(s.View(), 0.6, 2.0), 0.0, 1e-15);  // v(0.6) = -0.4, v(1) = -2, v(2) = 0
  EXPECT_DOUBLE_EQ(MaxAbs(s.View(), 0.6, 2.0), 2.0);      // the interior sample
  EXPECT_DOUBLE_EQ(MaxValue(s.View(), -kInf, kInf), 2.0);
  EXPECT_DOUBLE_EQ(MaxValue(s.View(), 1.5, 1.5), -1.0);  // a point window inside the samples
  EXPECT_DOUBLE_EQ(MaxAbs(Sampled{{0.0, 1.0}, {-3.0, 1.0}}.View(), 0.0, 1.0), 3.0);
}

TEST(MetricsPrimitives, WindowsAreClippedAndEmptyWindowsGiveZero) {
  const Sampled s = Zigzag();
  EXPECT_NEAR(IntegralAbs(s.View(), -1.0, 0.5), 0.5, 1e-15);  // clipped to [0, 0.5]
  EXPECT_NEAR(IntegralAbs(s.View(), 3.5, 10.0), 1.0, 1e-15);  // clipped to [3.5, 4]
  EXPECT_DOUBLE_EQ(Integral(s.View(), 5.0, 6.0), 0.0);        // entirely outside
  EXPECT_DOUBLE_EQ(IntegralAbs(s.View(), -3.0, -1.0), 0.0);
  EXPECT_DOUBLE_EQ(IntegralSquare(s.View(), 2.0, 1.0), 0.0);  // reversed: empty
  EXPECT_DOUBLE_EQ(IntegralTimeWeightedAbs(s.View(), 0.0, 2.0, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(TimeAtOrAbove(s.View(), 0.0, 4.5, 9.0), 0.0);
  EXPECT_THROW(MaxValue(s.View(), 5.0, 6.0), qtune::InvalidInput);
  EXPECT_THROW(MaxAbs(s.View(), 2.0, 1.0), qtune::InvalidInput);
  EXPECT_THROW(Integral(s.View(), kNaN, 1.0), qtune::InvalidInput);
}

TEST(MetricsPrimitives, BadSignalsThrowInvalidInput) {
  const std::vector<double> t3 = {0.0, 1.0, 2.0};
  const std::vector<double> v2 = {0.0, 1.0};
  const std::vector<double> v3 = {0.0, 1.0, 2.0};
  const std::vector<double> one = {0.0};
  const std::vector<double> flat = {0.0, 1.0, 1.0};
  const std::vector<double> back = {0.0, 2.0, 1.0};
  const std::vector<double> nan_t = {0.0, kNaN, 2.0};
  const SignalView mismatched{t3, v2};
  const SignalView single{one, one};
  const SignalView repeated{flat, v3};
  const SignalView decreasing{back, v3};
  const SignalView with_nan{nan_t, v3};
  for (const SignalView& bad : {mismatched, single, repeated, decreasing, with_nan}) {
    EXPECT_THROW(Integral(bad, 0.0, 1.0), qtune::InvalidInput);
    EXPECT_THROW(IntegralAbs(bad, 0.0, 1.0), qtune::InvalidInput);
    EXPECT_THROW(IntegralSquare(bad, 0.0, 1.0), qtune::InvalidInput);
    EXPECT_THROW(IntegralTimeWeightedAbs(bad, 0.0, 0.0, 1.0), qtune::InvalidInput);
    EXPECT_THROW(MaxValue(bad, 0.0, 1.0), qtune::InvalidInput);
    EXPECT_THROW(MaxAbs(bad, 0.0, 1.0), qtune::InvalidInput);
    EXPECT_THROW(TimeAtOrAbove(bad, 0.5, 0.0, 1.0), qtune::InvalidInput);
    EXPECT_THROW(StepResponse(bad, StepSpec{}), qtune::InvalidInput);
    EXPECT_THROW(RegulationResponse(bad, 0.0), qtune::InvalidInput);
    EXPECT_THROW(Tracking(bad, TrackingSpec{}), qtune::InvalidInput);
  }
  // The message names the problem.
  try {
    Integral(mismatched, 0.0, 1.0);
    ADD_FAILURE() << "no exception";
  } catch (const qtune::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("different lengths"), std::string::npos) << e.what();
  }
  try {
    Integral(repeated, 0.0, 1.0);
    ADD_FAILURE() << "no exception";
  } catch (const qtune::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("strictly increasing"), std::string::npos) << e.what();
  }
}

// -----------------------------------------------------------------------------------------------------------
// Step responses (Sec. 2.7.4).

// Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), tau >= 0.
double SecondOrderStep(double tau, double zeta, double wn) {
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  return 1.0 - std::exp(-zeta * wn * tau) *
                   (std::cos(wd * tau) + zeta / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * tau));
}

struct SecondOrderTruth {
  double overshoot_pct;
  double rise_time;
  double settling_time;
};

// Independent truth: overshoot in closed form; rise and settling by bisection on the analytic response (the
// settling time from a dense backward scan for the last exit from the band).
SecondOrderTruth SecondOrderReference(double zeta, double wn, double band, double tau_end) {
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  const double tau_peak = kPi / wd;  // monotone increasing before the first peak
  const auto s = [&](double tau) { return SecondOrderStep(tau, zeta, wn); };
  SecondOrderTruth truth;
  truth.overshoot_pct = 100.0 * std::exp(-kPi * zeta / std::sqrt(1.0 - zeta * zeta));
  const double t10 = Bisect([&](double tau) { return s(tau) - 0.1; }, 0.0, tau_peak);
  const double t90 = Bisect([&](double tau) { return s(tau) - 0.9; }, 0.0, tau_peak);
  truth.rise_time = t90 - t10;
  const auto outside = [&](double tau) { return std::abs(s(tau) - 1.0) - band; };
  const double h = 1e-5;
  double tau = tau_end;
  while (outside(tau) <= 0.0) tau -= h;
  truth.settling_time = Bisect(outside, tau, tau + h);
  return truth;
}

TEST(MetricsStep, UnderdampedSecondOrderMatchesClosedForms) {
  const double zeta = 0.4;
  const double wn = 3.0;
  const double t0 = 0.25;
  const double t_end = 12.0;
  const double y0 = 1.0;
  const double y1 = 3.0;
  const Sampled y =
      Sample([&](double t) { return t < t0 ? y0 : y0 + (y1 - y0) * SecondOrderStep(t - t0, zeta, wn); }, 0.0,
             t_end, 12000);
  const SecondOrderTruth truth = SecondOrderReference(zeta, wn, 0.02, t_end - t0);
  const StepResponseMetrics m = StepResponse(y.View(), StepSpec{t0, y0, y1, 0.02});
  ASSERT_TRUE(m.overshoot_pct.has_value());
  ASSERT_TRUE(m.rise_time.has_value());
  ASSERT_TRUE(m.settling_time.has_value());
  EXPECT_NEAR(*m.overshoot_pct, truth.overshoot_pct, 1e-3);  // 25.38 %
  EXPECT_NEAR(*m.rise_time, truth.rise_time, 1e-5);
  EXPECT_NEAR(*m.settling_time, truth.settling_time, 1e-4);
  EXPECT_NEAR(m.sse, (y1 - y0) * (1.0 - SecondOrderStep(t_end - t0, zeta, wn)), 1e-12);
}

TEST(MetricsStep, DownwardStepIsTheMirrorImage) {
  const double zeta = 0.25;
  const double wn = 2.0;
  const double t0 = 0.1;
  const double t_end = 20.0;
  const Sampled y =
      Sample([&](double t) { return t < t0 ? 3.0 : 3.0 - 2.0 * SecondOrderStep(t - t0, zeta, wn); }, 0.0,
             t_end, 20000);
  const SecondOrderTruth truth = SecondOrderReference(zeta, wn, 0.02, t_end - t0);
  const StepResponseMetrics m = StepResponse(y.View(), StepSpec{t0, 3.0, 1.0, 0.02});
  ASSERT_TRUE(m.overshoot_pct && m.rise_time && m.settling_time);
  EXPECT_NEAR(*m.overshoot_pct, truth.overshoot_pct, 1e-3);  // 44.4 %
  EXPECT_NEAR(*m.rise_time, truth.rise_time, 1e-5);
  EXPECT_NEAR(*m.settling_time, truth.settling_time, 1e-4);
}

TEST(MetricsStep, FirstOrderStepWithOffGridStepTime) {
  // y = 1 - exp(-(t - t0)/tau) after t0 = 0.1234 s, which falls inside a piece of the 1 ms grid.
  const double t0 = 0.1234;
  const double tau = 0.5;
  const double t_end = 5.0;
  const double x = (t_end - t0) / tau;
  const Sampled y =
      Sample([&](double t) { return t < t0 ? 0.0 : 1.0 - std::exp(-(t - t0) / tau); }, 0.0, t_end, 5000);
  const StepResponseMetrics m = StepResponse(y.View(), StepSpec{t0, 0.0, 1.0, 0.02});
  EXPECT_NEAR(m.iae, tau * (1.0 - std::exp(-x)), 1e-5);
  EXPECT_NEAR(m.itae, tau * tau * (1.0 - std::exp(-x) * (1.0 + x)), 1e-5);
  EXPECT_NEAR(m.sse, std::exp(-x), 1e-12);
  ASSERT_TRUE(m.overshoot_pct && m.rise_time && m.settling_time);
  EXPECT_DOUBLE_EQ(*m.overshoot_pct, 0.0);
  EXPECT_NEAR(*m.rise_time, tau * std::log(9.0), 1e-5);       // 0.1 -> 0.9 of 1 - exp(-s/tau)
  EXPECT_NEAR(*m.settling_time, tau * std::log(50.0), 1e-5);  // exp(-s/tau) = 0.02
}

TEST(MetricsStep, UndampedOscillationNeverSettles) {
  // y = 1 - cos t about y_final = 1: 100 % overshoot, rise acos(0.1) - acos(0.9), outside the band at the
  // end.
  const Sampled y = Sample([](double t) { return 1.0 - std::cos(t); }, 0.0, 20.0, 20000);
  const StepResponseMetrics m = StepResponse(y.View(), StepSpec{0.0, 0.0, 1.0, 0.02});
  EXPECT_FALSE(m.settling_time.has_value());
  ASSERT_TRUE(m.rise_time && m.overshoot_pct);
  EXPECT_NEAR(*m.rise_time, std::acos(0.1) - std::acos(0.9), 1e-5);
  EXPECT_NEAR(*m.overshoot_pct, 100.0, 1e-4);
  EXPECT_NEAR(m.sse, std::cos(20.0), 1e-12);
}

TEST(MetricsStep, ResponseShortOfNinetyPercentHasNoRiseOrSettlingTime) {
  const Sampled y = Sample([](double t) { return 0.5 * (1.0 - std::exp(-t)); }, 0.0, 10.0, 1000);
  const StepResponseMetrics m = StepResponse(y.View(), StepSpec{0.0, 0.0, 1.0, 0.02});
  EXPECT_FALSE(m.rise_time.has_value());
  EXPECT_FALSE(m.settling_time.has_value());
  ASSERT_TRUE(m.overshoot_pct.has_value());
  EXPECT_DOUBLE_EQ(*m.overshoot_pct, 0.0);
}

TEST(MetricsStep, ResponseAlreadyAtTheTargetSettlesAtZero) {
  // y = 1 throughout, step 0 -> 1 at t0 = 1 (inside the piece [0.5, 1.5]): before t0, e = -1, so IAE = 1.
  const Sampled y{{0.0, 0.5, 1.5, 2.0}, {1.0, 1.0, 1.0, 1.0}};
  const StepResponseMetrics m = StepResponse(y.View(), StepSpec{1.0, 0.0, 1.0, 0.02});
  ASSERT_TRUE(m.settling_time && m.rise_time && m.overshoot_pct);
  EXPECT_DOUBLE_EQ(*m.settling_time, 0.0);
  EXPECT_DOUBLE_EQ(*m.rise_time, 0.0);
  EXPECT_DOUBLE_EQ(*m.overshoot_pct, 0.0);
  EXPECT_NEAR(m.iae, 1.0, 1e-15);
  EXPECT_DOUBLE_EQ(m.itae, 0.0);
}

TEST(MetricsStep, SettlingIsTheLastExitFromTheBand) {
  // e = 1 - y: leaves the 2 % band (0.02) at 2.0 and comes back at 2.5 + 0.5 * (0.05 - 0.02)/0.05 = 2.8.
  const Sampled y{{0.0, 1.0, 2.0, 2.5, 3.0, 4.0}, {0.0, 1.0, 1.0, 0.95, 1.0, 1.0}};
  const StepResponseMetrics m = StepResponse(y.View(), StepSpec{0.0, 0.0, 1.0, 0.02});
  ASSERT_TRUE(m.settling_time && m.rise_time);
  EXPECT_NEAR(*m.settling_time, 2.8, 1e-14);
  EXPECT_NEAR(*m.rise_time, 0.8, 1e-14);  // 0.1 at 0.1 s, 0.9 at 0.9 s
}

TEST(MetricsStep, BadStepSpecsThrow) {
  const Sampled y = Sample([](double t) { return t; }, 0.0, 1.0, 10);
  EXPECT_THROW(StepResponse(y.View(), StepSpec{0.0, 1.0, 1.0, 0.02}), qtune::InvalidInput);  // no step
  EXPECT_THROW(StepResponse(y.View(), StepSpec{2.0, 0.0, 1.0, 0.02}), qtune::InvalidInput);  // after the end
  EXPECT_THROW(StepResponse(y.View(), StepSpec{0.0, 0.0, 1.0, 0.0}), qtune::InvalidInput);   // no band
  EXPECT_THROW(StepResponse(y.View(), StepSpec{kNaN, 0.0, 1.0, 0.02}), qtune::InvalidInput);
}

TEST(MetricsRegulation, DecayingPulseMatchesClosedForms) {
  // y = A s exp(-s/tau), s = t - t0: peak A tau / e at s = tau; IAE = A tau^2 (1 - e^-x (1 + x)),
  // ITAE = A tau^3 (2 - e^-x (x^2 + 2x + 2)), x = (T - t0)/tau. Both signs of A give the same times.
  const double tau = 0.3;
  const double t0 = 0.1;
  const double t_end = 8.0;
  const double x = (t_end - t0) / tau;
  for (const double amp : {2.0, -2.0}) {
    SCOPED_TRACE(amp);
    const auto f = [&](double t) { return t < t0 ? 0.0 : amp * (t - t0) * std::exp(-(t - t0) / tau); };
    const Sampled y = Sample(f, 0.0, t_end, 8000);
    const double y_end = f(t_end);
    const double max_dev = std::abs(amp) * tau / std::exp(1.0) - std::abs(y_end);
    const double settling =
        Bisect([&](double s) { return std::abs(f(t0 + s) - y_end) - 0.02 * max_dev; }, tau, t_end - t0);
    const StepResponseMetrics m = RegulationResponse(y.View(), t0);
    EXPECT_FALSE(m.overshoot_pct.has_value());
    ASSERT_TRUE(m.rise_time && m.settling_time);
    EXPECT_DOUBLE_EQ(*m.rise_time, 0.0);
    EXPECT_NEAR(*m.settling_time, settling, 1e-5);  // about 1.66 s
    EXPECT_NEAR(m.iae, std::abs(amp) * tau * tau * (1.0 - std::exp(-x) * (1.0 + x)), 1e-6);
    EXPECT_NEAR(m.itae, std::abs(amp) * tau * tau * tau * (2.0 - std::exp(-x) * (x * x + 2.0 * x + 2.0)),
                1e-6);
    EXPECT_DOUBLE_EQ(m.sse, -y_end);
  }
}

TEST(MetricsRegulation, ZeroSignalSettlesAtOnce) {
  const Sampled y = Sample([](double) { return 0.0; }, 0.0, 5.0, 50);
  const StepResponseMetrics m = RegulationResponse(y.View(), 0.1);
  ASSERT_TRUE(m.settling_time.has_value());
  EXPECT_DOUBLE_EQ(*m.settling_time, 0.0);
  EXPECT_DOUBLE_EQ(m.iae, 0.0);
}

TEST(MetricsAggregate, WorstCaseTimesAndOvershootAndSummedIntegrals) {
  StepResponseMetrics x{0.5, 2.0, 3.0, 0.1, 1.0, 10.0};
  StepResponseMetrics y{0.7, 1.5, 5.0, 0.2, 2.0, 20.0};
  StepResponseMetrics z{0.6, 2.5, 1.0, 0.3, 3.0, 30.0};
  const std::vector<StepResponseMetrics> xyz = {x, y, z};
  StepResponseMetrics a = Aggregate(xyz);
  ASSERT_TRUE(a.rise_time && a.settling_time && a.overshoot_pct);
  EXPECT_DOUBLE_EQ(*a.rise_time, 0.7);
  EXPECT_DOUBLE_EQ(*a.settling_time, 2.5);
  EXPECT_DOUBLE_EQ(*a.overshoot_pct, 5.0);
  EXPECT_DOUBLE_EQ(a.iae, 6.0);
  EXPECT_DOUBLE_EQ(a.itae, 60.0);
  EXPECT_DOUBLE_EQ(a.sse, 0.0);

  // Regulated roll and pitch (overshoot nullopt) do not take part in the overshoot.
  const StepResponseMetrics roll{0.0, 4.0, std::nullopt, 0.0, 0.5, 0.5};
  const std::vector<StepResponseMetrics> att = {roll, roll, x};
  a = Aggregate(att);
  ASSERT_TRUE(a.overshoot_pct && a.settling_time);
  EXPECT_DOUBLE_EQ(*a.overshoot_pct, 3.0);
  EXPECT_DOUBLE_EQ(*a.settling_time, 4.0);
  EXPECT_DOUBLE_EQ(a.iae, 2.0);

  // Every overshoot nullopt: so is the aggregate.
  const std::vector<StepResponseMetrics> regulated = {roll, roll};
  EXPECT_FALSE(Aggregate(regulated).overshoot_pct.has_value());

  // One channel that never settles or never rises makes the aggregate undefined.
  y.settling_time = std::nullopt;
  z.rise_time = std::nullopt;
  const std::vector<StepResponseMetrics> bad = {x, y, z};
  a = Aggregate(bad);
  EXPECT_FALSE(a.settling_time.has_value());
  EXPECT_FALSE(a.rise_time.has_value());
  ASSERT_TRUE(a.overshoot_pct.has_value());
  EXPECT_DOUBLE_EQ(*a.overshoot_pct, 5.0);

  EXPECT_THROW(Aggregate(std::span<const StepResponseMetrics>()), qtune::InvalidInput);
}

// -----------------------------------------------------------------------------------------------------------
// D2 tracking (Sec. 3.4).

// gamma on 0.1 s samples plus breakpoints; the pre-window [16, 18] is the ramp 0.1 -> 0.2, whose
// time-weighted mean is 0.15 and population standard deviation 0.1 / sqrt(12).
Sampled GammaSignal(std::vector<std::pair<double, double>> after_pre_window) {
  std::vector<std::pair<double, double>> points = {{0.0, 0.1}, {16.0, 0.1}, {18.0, 0.2}};
  points.insert(points.end(), after_pre_window.begin(), after_pre_window.end());
  const Polyline line(points);
  Sampled s;
  s.t = GridWithBreakpoints({&line}, 0.0, 35.0, 0.1);
  s.v = Eval(line, s.t);
  return s;
}

const double kThreshold = 0.15 + 2.0 * 0.1 / std::sqrt(12.0);  // 0.2077 m

TEST(MetricsTracking, IntegralsWindowStatisticsAndRecovery) {
  const Sampled g = GammaSignal({{19.5, 1.0}, {21.0, 0.5}, {23.0, 0.1}, {35.0, 0.1}});
  const TrackingMetrics m = Tracking(g.View(), TrackingSpec{});
  // Piece by piece: int g = 0.1*16 + 0.15*2 + 0.6*1.5 + 0.75*1.5 + 0.3*2 + 0.1*12.
  const double iae = 1.6 + 0.3 + 0.9 + 1.125 + 0.6 + 1.2;
  // int g^2 = h (a^2 + ab + b^2) / 3 per ramp.
  const double wind_ise = 1.5 * (0.04 + 0.2 + 1.0) / 3.0 + 1.5 * (1.0 + 0.5 + 0.25) / 3.0;
  const double ise = 0.01 * 16.0 + 2.0 * (0.01 + 0.02 + 0.04) / 3.0 + wind_ise +
                     2.0 * (0.25 + 0.05 + 0.01) / 3.0 + 0.01 * 12.0;
  EXPECT_NEAR(m.iae, iae, 1e-12);
  EXPECT_NEAR(m.ise, ise, 1e-12);
  EXPECT_NEAR(m.mae, iae / 35.0, 1e-12);
  EXPECT_NEAR(m.rmse, std::sqrt(ise / 35.0), 1e-12);
  EXPECT_NEAR(m.wind_rmse, std::sqrt(wind_ise / 3.0), 1e-12);
  EXPECT_NEAR(m.wind_max_error, 1.0, 1e-15);
  EXPECT_NEAR(m.recovery_threshold, kThreshold, 1e-12);
  // g = 0.5 - 0.2 (t - 21) reaches the threshold at 21 + (0.5 - thr)/0.2 and stays under it.
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, (0.5 - kThreshold) / 0.2, 1e-12);
}

TEST(MetricsTracking, TemporaryExcursionShorterThanTheHoldRestartsTheClock) {
  // Under the threshold from 21 + (0.5 - thr)/0.4 to 22.5 + (thr - 0.1) (0.88 s < 1 s), then a bump to 0.3
  // that comes back under at 22.7 + (0.3 - thr) for good.
  const Sampled g = GammaSignal(
      {{19.5, 1.0}, {21.0, 0.5}, {22.0, 0.1}, {22.5, 0.1}, {22.7, 0.3}, {22.9, 0.1}, {35.0, 0.1}});
  TrackingMetrics m = Tracking(g.View(), TrackingSpec{});
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, 22.7 + (0.3 - kThreshold) - 21.0, 1e-12);
  // With a 0.5 s hold the first dip already counts.
  TrackingSpec short_hold;
  short_hold.hold = 0.5;
  m = Tracking(g.View(), short_hold);
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, (0.5 - kThreshold) / 0.4, 1e-12);
}

// The shipped D2 recovery rule (data/scenarios/d2.json: threshold = mean + 2 sigma of gamma over the 2 s
// before the wind, held for 1 s, wind window [18, 21] s from its disturbance), on the constructed gammas
// above with their hand-computed answers: the recovery of the first test, and the 0.88 s dip of the second
// that a 1 s hold must not count. Fails if the pre-window, the number of sigmas, the hold or the wind window
// of the shipped scenario changes.
TEST(MetricsTracking, TheShippedRecoveryRuleHoldsOneSecondUnderMeanPlusTwoSigmas) {
  const TrackingSpec spec = io::ShippedScenario("d2").tracking;
  TrackingMetrics m =
      Tracking(GammaSignal({{19.5, 1.0}, {21.0, 0.5}, {23.0, 0.1}, {35.0, 0.1}}).View(), spec);
  EXPECT_NEAR(m.recovery_threshold, kThreshold, 1e-12);
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, (0.5 - kThreshold) / 0.2, 1e-12);
  m = Tracking(
      GammaSignal({{19.5, 1.0}, {21.0, 0.5}, {22.0, 0.1}, {22.5, 0.1}, {22.7, 0.3}, {22.9, 0.1}, {35.0, 0.1}})
          .View(),
      spec);
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, 22.7 + (0.3 - kThreshold) - 21.0, 1e-12);
}

TEST(MetricsTracking, AlreadyRecoveredAtWindOff) {
  const Sampled g = GammaSignal({{19.0, 0.8}, {20.5, 0.1}, {35.0, 0.1}});
  const TrackingMetrics m = Tracking(g.View(), TrackingSpec{});
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_DOUBLE_EQ(*m.recovery_time, 0.0);
  EXPECT_NEAR(m.wind_max_error, 0.8, 1e-15);
}

TEST(MetricsTracking, NeverRecovered) {
  // Stays over the threshold after the wind.
  Sampled g = GammaSignal({{19.5, 1.0}, {21.0, 0.5}, {35.0, 0.5}});
  EXPECT_FALSE(Tracking(g.View(), TrackingSpec{}).recovery_time.has_value());
  // Comes under it only 0.5 s before the end: the 1 s hold cannot complete within the horizon.
  g = GammaSignal({{19.5, 1.0}, {21.0, 0.5}, {34.0, 0.5}, {34.5, 0.1}, {35.0, 0.1}});
  EXPECT_FALSE(Tracking(g.View(), TrackingSpec{}).recovery_time.has_value());
}

TEST(MetricsTracking, WindowsOutsideTheHorizonThrow) {
  const Sampled g = Sample([](double) { return 0.1; }, 0.0, 20.0, 200);
  EXPECT_THROW(Tracking(g.View(), TrackingSpec{}), qtune::InvalidInput);  // wind_off 21 > 20
  TrackingSpec early;
  early.wind_on = 1.0;
  early.wind_off = 2.0;
  EXPECT_THROW(Tracking(g.View(), early), qtune::InvalidInput);  // pre-window starts at -1
  TrackingSpec reversed;
  reversed.wind_on = 10.0;
  reversed.wind_off = 9.0;
  EXPECT_THROW(Tracking(g.View(), reversed), qtune::InvalidInput);
}

// -----------------------------------------------------------------------------------------------------------
// D3 (Secs. 2.8.2-2.8.5).

TEST(MetricsD3, ClassNamesFollowSpec) {
  EXPECT_EQ(D3ClassName(D3Class::kStable), "stable");
  EXPECT_EQ(D3ClassName(D3Class::kFlipped), "flipped");
  EXPECT_EQ(D3ClassName(D3Class::kExcursionExceeded), "excursion_exceeded");
  EXPECT_EQ(D3ClassName(D3Class::kRateExceeded), "rate_exceeded");
  EXPECT_EQ(D3ClassName(D3Class::kNotRecovered), "not_recovered");
  EXPECT_EQ(D3ClassName(D3Class::kSaturationExceeded), "saturation_exceeded");
  EXPECT_EQ(D3ClassName(D3Class::kInvalid), "invalid");
}

AzimuthMetrics StableMetrics() {
  AzimuthMetrics m;
  m.excursion_max_deg = 20.0;
  m.rate_rp_max = 5.0;
  m.recovery_time = 0.5;
  m.saturation_pct = 10.0;
  return m;
}

TEST(MetricsD3, ClassifyOneCasePerClass) {
  const D3Thresholds th;
  EXPECT_EQ(Classify(StableMetrics(), true, th), D3Class::kStable);
  EXPECT_EQ(Classify(StableMetrics(), false, th), D3Class::kInvalid);
  AzimuthMetrics m = StableMetrics();
  m.excursion_max_deg = 80.0;  // >= 80: flipped (also >= 45: the earlier class wins)
  EXPECT_EQ(Classify(m, true, th), D3Class::kFlipped);
  m = StableMetrics();
  m.excursion_max_deg = 45.0;
  EXPECT_EQ(Classify(m, true, th), D3Class::kExcursionExceeded);
  m.excursion_max_deg = 44.999;
  EXPECT_EQ(Classify(m, true, th), D3Class::kStable);
  m = StableMetrics();
  m.rate_rp_max = 30.0;
  EXPECT_EQ(Classify(m, true, th), D3Class::kRateExceeded);
  m = StableMetrics();
  m.recovery_time = std::nullopt;
  EXPECT_EQ(Classify(m, true, th), D3Class::kNotRecovered);
  m.recovery_time = 8.5;
  EXPECT_EQ(Classify(m, true, th), D3Class::kNotRecovered);
  m.recovery_time = 8.0;  // t_rec <= 8 s is recovered
  EXPECT_EQ(Classify(m, true, th), D3Class::kStable);
  m = StableMetrics();
  m.saturation_pct = 35.0;  // rho_sat > 35 % fails, 35 % does not
  EXPECT_EQ(Classify(m, true, th), D3Class::kStable);
  m.saturation_pct = 35.1;
  EXPECT_EQ(Classify(m, true, th), D3Class::kSaturationExceeded);
}

TEST(MetricsD3, ClassifyPicksTheEarlierOfTwoMatchingClasses) {
  const D3Thresholds th;
  AzimuthMetrics m = StableMetrics();
  m.rate_rp_max = 40.0;
  m.saturation_pct = 50.0;
  EXPECT_EQ(Classify(m, true, th), D3Class::kRateExceeded);
  m.excursion_max_deg = 50.0;
  EXPECT_EQ(Classify(m, true, th), D3Class::kExcursionExceeded);
  m = StableMetrics();
  m.recovery_time = std::nullopt;
  m.saturation_pct = 50.0;
  EXPECT_EQ(Classify(m, true, th), D3Class::kNotRecovered);
  m.excursion_max_deg = 90.0;
  EXPECT_EQ(Classify(m, false, th), D3Class::kInvalid);
  m = StableMetrics();
  m.excursion_max_deg = kNaN;  // a NaN metric means non-finite signals
  EXPECT_EQ(Classify(m, true, th), D3Class::kInvalid);
}

// Constructed D3 signals: polylines sampled on a 0.05 s grid that contains their breakpoints.
struct D3Case {
  Polyline excursion{{{0.0, 0.0}, {15.0, 0.0}, {16.5, 20.0}, {18.0, 12.0}, {20.0, 2.0}, {35.0, 0.5}}};
  Polyline tilt{{{0.0, 0.0}, {15.0, 0.0}, {16.5, 25.0}, {35.0, 0.0}}};
  Polyline rate_rp{{{0.0, 0.0}, {15.0, 0.0}, {15.5, 4.0}, {18.0, 3.0}, {19.0, 0.5}, {35.0, 0.1}}};
  Polyline p{{{0.0, 0.0}, {15.0, 0.0}, {15.5, -3.5}, {18.0, 1.0}, {35.0, 0.0}}};
  Polyline q{{{0.0, 0.0}, {16.0, 2.0}, {35.0, 0.0}}};
  Polyline r{{{0.0, 0.0}, {17.0, -6.0}, {35.0, 0.0}}};
  Polyline effort{{{0.0, 1.0}, {15.0, 1.0}, {16.0, 5.0}, {18.0, 5.0}, {19.0, 1.0}, {35.0, 1.0}}};
  Polyline saturation{{{0.0, 0.5}, {15.0, 0.5}, {15.2, 1.0}, {18.0, 1.0}, {18.2, 0.5}, {35.0, 0.5}}};
  double t_end = 35.0;

  struct Buffers {
    std::vector<double> t, exc, tilt, rate, p, q, r, effort, sat;
    D3Signals View() const { return {t, exc, tilt, rate, p, q, r, effort, sat}; }
  };
  Buffers Make() const {
    Buffers b;
    b.t = GridWithBreakpoints({&excursion, &tilt, &rate_rp, &p, &q, &r, &effort, &saturation}, 0.0, t_end,
                              0.05);
    b.exc = Eval(excursion, b.t);
    b.tilt = Eval(tilt, b.t);
    b.rate = Eval(rate_rp, b.t);
    b.p = Eval(p, b.t);
    b.q = Eval(q, b.t);
    b.r = Eval(r, b.t);
    b.effort = Eval(effort, b.t);
    b.sat = Eval(saturation, b.t);
    return b;
  }
};

TEST(MetricsD3, AzimuthMetricsOnConstructedSignals) {
  const D3Case c;
  const D3Case::Buffers b = c.Make();
  const AzimuthMetrics m = Azimuth(b.View(), 45.0, true, D3Spec{});
  EXPECT_DOUBLE_EQ(m.azimuth_deg, 45.0);
  EXPECT_NEAR(m.excursion_max_deg, 20.0, 1e-12);
  EXPECT_NEAR(m.tilt_max_deg, 25.0, 1e-12);
  EXPECT_NEAR(m.rate_rp_max, 4.0, 1e-12);
  EXPECT_NEAR(m.p_max, 3.5, 1e-12);
  EXPECT_NEAR(m.q_max, 2.0, 1e-12);
  EXPECT_NEAR(m.r_max, 6.0, 1e-12);
  // Max of ||omega|| by a dense scan of the polylines (the norm of linear rates peaks at a sample).
  double rate_max = 0.0;
  for (double t = 0.0; t <= 35.0; t += 1e-4) {
    rate_max = std::max(rate_max, std::hypot(c.p.At(t), c.q.At(t), c.r.At(t)));
  }
  EXPECT_NEAR(m.rate_max, rate_max, 1e-6);
  // int effort = 35 (base) + 2 + 8 + 2 (the bump over the base 1).
  EXPECT_NEAR(m.effort_diff, 47.0, 1e-10);
  // ratio >= 0.98 from 15 + 0.48/2.5 to 18 + 0.02/2.5: 2.816 s of the nominal 35 s.
  EXPECT_NEAR(m.saturation_pct, 100.0 * 2.816 / 35.0, 1e-10);
  // Excursion under 5 deg from 19.4 s (12 - 5 (t - 18) = 5), rate under 1 rad/s from 18.8 s: t_rec = 1.4 s.
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, 1.4, 1e-12);
  EXPECT_EQ(m.cls, D3Class::kStable);
}

// The shipped D3 thresholds (data/scenarios/d3.json, what every sweep and envelope classifies with) put the
// class boundaries where Sec. 2.8.3 does, shown on the constructed signals above rather than by reading the
// numbers back: excursion 45 deg (>=) and 80 deg, rate 30 rad/s, recovery within 8 s into the persistent band
// of 5 deg and 1 rad/s, saturation duty above 35 %. Each boundary is probed on both sides; the recovery
// band's two limits each decide one case (the excursion's at 19.4 s, the rate's at 20 s). Fails if any of
// these thresholds in the shipped scenario moves past the probe beside it.
TEST(MetricsD3, TheShippedThresholdsSeparateTheClassesWhereThePaperDoes) {
  const D3Spec spec = io::ShippedScenario("d3").d3;
  ASSERT_EQ(spec.t_off, 18.0);
  ASSERT_EQ(spec.horizon, 35.0);
  auto classify = [&](const D3Case& c) { return Azimuth(c.Make().View(), 0.0, true, spec); };
  const D3Case base;
  // Excursion back under 5 deg at 19.4 s (12 - 5 (t - 18) = 5), rate under 1 rad/s from 18.8 s: 1.4 s.
  AzimuthMetrics m = classify(base);
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, 1.4, 1e-12);
  EXPECT_EQ(m.cls, D3Class::kStable);
  // The rate decides: 3 - (t - 18) reaches 1 rad/s at 20 s, after the excursion's 19.4 s.
  D3Case slow_rate;
  slow_rate.rate_rp = Polyline({{0.0, 0.0}, {15.0, 0.0}, {15.5, 4.0}, {18.0, 3.0}, {21.0, 0.0}, {35.0, 0.0}});
  m = classify(slow_rate);
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, 2.0, 1e-12);
  // Excursion peaks.
  auto with_peak = [](double deg) {
    D3Case c;
    c.excursion = Polyline({{0.0, 0.0}, {15.0, 0.0}, {16.5, deg}, {18.0, 12.0}, {20.0, 2.0}, {35.0, 0.5}});
    return c;
  };
  EXPECT_EQ(classify(with_peak(44.9)).cls, D3Class::kStable);
  EXPECT_EQ(classify(with_peak(45.0)).cls, D3Class::kExcursionExceeded);
  EXPECT_EQ(classify(with_peak(79.9)).cls, D3Class::kExcursionExceeded);
  EXPECT_EQ(classify(with_peak(80.0)).cls, D3Class::kFlipped);
  // Rate peaks.
  auto with_rate = [](double rate) {
    D3Case c;
    c.rate_rp = Polyline({{0.0, 0.0}, {15.0, 0.0}, {15.5, rate}, {18.0, 3.0}, {19.0, 0.5}, {35.0, 0.1}});
    return c;
  };
  EXPECT_EQ(classify(with_rate(29.9)).cls, D3Class::kStable);
  EXPECT_EQ(classify(with_rate(30.0)).cls, D3Class::kRateExceeded);
  // The recovery window: under 5 deg 7.78 s after t_off (at 18 + 7/0.9 s) is recovered, 8.75 s is not.
  D3Case late;
  late.excursion = Polyline({{0.0, 0.0}, {15.0, 0.0}, {16.5, 20.0}, {18.0, 12.0}, {28.0, 3.0}, {35.0, 0.5}});
  EXPECT_EQ(classify(late).cls, D3Class::kStable);
  late.excursion = Polyline({{0.0, 0.0}, {15.0, 0.0}, {16.5, 20.0}, {18.0, 12.0}, {28.0, 4.0}, {35.0, 0.5}});
  EXPECT_EQ(classify(late).cls, D3Class::kNotRecovered);
  // Saturation: the ratio at 1 over [5.2, t2] with 0.2 s ramps from 0.5 is >= 0.98 from 5.192 s to
  // t2 + 0.008 s: t2 = 17.4 gives 12.216 s, 34.90 % of 35 s; t2 = 17.5 gives 12.316 s, 35.19 %.
  auto with_saturation = [](double t2) {
    D3Case c;
    c.saturation = Polyline({{0.0, 0.5}, {5.0, 0.5}, {5.2, 1.0}, {t2, 1.0}, {t2 + 0.2, 0.5}, {35.0, 0.5}});
    return c;
  };
  m = classify(with_saturation(17.4));
  EXPECT_NEAR(m.saturation_pct, 100.0 * 12.216 / 35.0, 1e-9);
  EXPECT_EQ(m.cls, D3Class::kStable);
  m = classify(with_saturation(17.5));
  EXPECT_NEAR(m.saturation_pct, 100.0 * 12.316 / 35.0, 1e-9);
  EXPECT_EQ(m.cls, D3Class::kSaturationExceeded);
}

TEST(MetricsD3, RecoveryNeedsPersistenceToTheEndOfTheRun) {
  D3Case c;
  // Back under 5 deg at 19.4 s, a bump to 6 deg at 22 s, under again at 22.5 s for good: t_rec = 4.5 s.
  c.excursion = Polyline({{0.0, 0.0},
                          {15.0, 0.0},
                          {16.5, 20.0},
                          {18.0, 12.0},
                          {20.0, 2.0},
                          {21.0, 2.0},
                          {22.0, 6.0},
                          {23.0, 4.0},
                          {35.0, 0.5}});
  const D3Case::Buffers b = c.Make();
  const AzimuthMetrics m = Azimuth(b.View(), 0.0, true, D3Spec{});
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, 22.5 - 18.0, 1e-12);
}

TEST(MetricsD3, RecoveredAlreadyAtTheEndOfTheDisturbance) {
  D3Case c;
  c.excursion = Polyline({{0.0, 0.0}, {15.0, 0.0}, {16.0, 20.0}, {17.5, 4.0}, {35.0, 0.0}});
  c.rate_rp = Polyline({{0.0, 0.0}, {15.5, 4.0}, {17.6, 0.5}, {35.0, 0.0}});
  const D3Case::Buffers b = c.Make();
  const AzimuthMetrics m = Azimuth(b.View(), 0.0, true, D3Spec{});
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_DOUBLE_EQ(*m.recovery_time, 0.0);
}

TEST(MetricsD3, RecoveryLaterThanTheWindowIsNotARecovery) {
  D3Case c;
  // Under 5 deg at 18 + 7/0.8 = 26.75 s: 8.75 s after t_off.
  c.excursion = Polyline({{0.0, 0.0}, {15.0, 0.0}, {16.5, 20.0}, {18.0, 12.0}, {28.0, 4.0}, {35.0, 0.5}});
  AzimuthMetrics m = Azimuth(c.Make().View(), 0.0, true, D3Spec{});
  EXPECT_FALSE(m.recovery_time.has_value());
  EXPECT_EQ(m.cls, D3Class::kNotRecovered);
  // Under 5 deg at 18 + 7/0.9 = 25.78 s: 7.78 s, within the window.
  c.excursion = Polyline({{0.0, 0.0}, {15.0, 0.0}, {16.5, 20.0}, {18.0, 12.0}, {28.0, 3.0}, {35.0, 0.5}});
  m = Azimuth(c.Make().View(), 0.0, true, D3Spec{});
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, 7.0 / 0.9, 1e-12);
  EXPECT_EQ(m.cls, D3Class::kStable);
}

TEST(MetricsD3, NoRecoveryWhenOutsideAtTheEndOrTheRunEndsBeforeTOff) {
  D3Case c;
  c.excursion = Polyline({{0.0, 0.0}, {15.0, 0.0}, {16.5, 20.0}, {18.0, 12.0}, {20.0, 8.0}, {35.0, 10.0}});
  AzimuthMetrics m = Azimuth(c.Make().View(), 0.0, true, D3Spec{});
  EXPECT_FALSE(m.recovery_time.has_value());
  EXPECT_EQ(m.cls, D3Class::kNotRecovered);
  // A run stopped at 17 s by a terminal event (here with a flip-level excursion).
  D3Case early;
  early.t_end = 17.0;
  early.excursion = Polyline({{0.0, 0.0}, {15.0, 0.0}, {17.0, 80.0}});
  m = Azimuth(early.Make().View(), 0.0, true, D3Spec{});
  EXPECT_FALSE(m.recovery_time.has_value());
  EXPECT_EQ(m.cls, D3Class::kFlipped);
  EXPECT_NEAR(m.excursion_max_deg, 80.0, 1e-12);
  // A run that ended early but not flipped still cannot have recovered.
  early.excursion = Polyline({{0.0, 0.0}, {17.0, 1.0}});
  early.rate_rp = Polyline({{0.0, 0.0}, {17.0, 0.1}});
  m = Azimuth(early.Make().View(), 0.0, true, D3Spec{});
  EXPECT_FALSE(m.recovery_time.has_value());
  EXPECT_EQ(m.cls, D3Class::kNotRecovered);
}

TEST(MetricsD3, NonFiniteRunsAreInvalid) {
  const D3Case c;
  const D3Case::Buffers b = c.Make();
  const AzimuthMetrics m = Azimuth(b.View(), 15.0, false, D3Spec{});
  EXPECT_EQ(m.cls, D3Class::kInvalid);
  EXPECT_NEAR(m.excursion_max_deg, 20.0, 1e-12);  // the finite prefix's metrics are still computed
  // A prefix of a single sample does not throw when the run is marked non-finite.
  D3Signals one = b.View();
  one.t = one.t.first(1);
  one.excursion_deg = one.excursion_deg.first(1);
  one.tilt_deg = one.tilt_deg.first(1);
  one.rate_rp = one.rate_rp.first(1);
  one.p = one.p.first(1);
  one.q = one.q.first(1);
  one.r = one.r.first(1);
  one.effort_diff_rate = one.effort_diff_rate.first(1);
  one.saturation_ratio = one.saturation_ratio.first(1);
  EXPECT_EQ(Azimuth(one, 15.0, false, D3Spec{}).cls, D3Class::kInvalid);
  EXPECT_THROW(Azimuth(one, 15.0, true, D3Spec{}), qtune::InvalidInput);
}

TEST(MetricsD3, AzimuthRejectsMismatchedSignals) {
  const D3Case::Buffers b = D3Case{}.Make();
  D3Signals s = b.View();
  s.q = s.q.first(s.q.size() - 1);
  EXPECT_THROW(Azimuth(s, 0.0, true, D3Spec{}), qtune::InvalidInput);
}

std::vector<D3Class> PidLikeClasses() {
  // Sec. 3.5: PID fails (saturation) for 105 <= a < 180 and 285 <= a < 360, 14 of 24 directions stable.
  std::vector<D3Class> classes(24, D3Class::kStable);
  for (int k = 7; k <= 11; ++k) classes[k] = D3Class::kSaturationExceeded;
  for (int k = 19; k <= 23; ++k) classes[k] = D3Class::kSaturationExceeded;
  return classes;
}

void ExpectSector(const Sector& s, D3Class cls, double from, double to, bool wraps) {
  EXPECT_EQ(s.cls, cls);
  EXPECT_DOUBLE_EQ(s.from_deg, from);
  EXPECT_DOUBLE_EQ(s.to_deg, to);
  EXPECT_EQ(s.wraps, wraps);
}

TEST(MetricsD3, SectorsWithoutWrapAround) {
  const std::vector<D3Class> classes = PidLikeClasses();
  const std::vector<Sector> s = Sectors(classes, 15.0);
  ASSERT_EQ(s.size(), 4u);
  ExpectSector(s[0], D3Class::kStable, 0.0, 105.0, false);
  ExpectSector(s[1], D3Class::kSaturationExceeded, 105.0, 180.0, false);
  ExpectSector(s[2], D3Class::kStable, 180.0, 285.0, false);
  ExpectSector(s[3], D3Class::kSaturationExceeded, 285.0, 360.0, false);
}

TEST(MetricsD3, SectorAcrossZeroIsOneWrapAroundSector) {
  std::vector<D3Class> classes(24, D3Class::kStable);
  for (int k : {22, 23, 0, 1}) classes[k] = D3Class::kFlipped;
  std::vector<Sector> s = Sectors(classes, 15.0);
  ASSERT_EQ(s.size(), 2u);
  ExpectSector(s[0], D3Class::kStable, 30.0, 330.0, false);
  ExpectSector(s[1], D3Class::kFlipped, 330.0, 30.0, true);
  EXPECT_LT(s[1].to_deg, s[1].from_deg);

  // Three runs, the first and last of the same class merged: [90, 30) wraps around through 0.
  classes.assign(24, D3Class::kStable);
  for (int k = 2; k <= 5; ++k) classes[k] = D3Class::kRateExceeded;
  s = Sectors(classes, 15.0);
  ASSERT_EQ(s.size(), 2u);
  ExpectSector(s[0], D3Class::kRateExceeded, 30.0, 90.0, false);
  ExpectSector(s[1], D3Class::kStable, 90.0, 30.0, true);
}

TEST(MetricsD3, SectorsOfAllEqualAndAlternatingClasses) {
  const std::vector<D3Class> all(24, D3Class::kStable);
  std::vector<Sector> s = Sectors(all, 15.0);
  ASSERT_EQ(s.size(), 1u);
  ExpectSector(s[0], D3Class::kStable, 0.0, 360.0, false);

  std::vector<D3Class> alternating(24);
  for (std::size_t k = 0; k < 24; ++k) alternating[k] = k % 2 == 0 ? D3Class::kStable : D3Class::kInvalid;
  s = Sectors(alternating, 15.0);
  ASSERT_EQ(s.size(), 24u);
  for (std::size_t k = 0; k < 24; ++k) {
    ExpectSector(s[k], alternating[k], 15.0 * static_cast<double>(k), 15.0 * static_cast<double>(k + 1),
                 false);
  }

  EXPECT_THROW(Sectors(all, 10.0), qtune::InvalidInput);  // 24 * 10 != 360
  EXPECT_THROW(Sectors(std::span<const D3Class>(), 15.0), qtune::InvalidInput);
}

std::vector<AzimuthMetrics> PidLikeSweep() {
  const std::vector<D3Class> classes = PidLikeClasses();
  std::vector<AzimuthMetrics> sweep(24);
  for (std::size_t k = 0; k < 24; ++k) {
    AzimuthMetrics& a = sweep[k];
    a.azimuth_deg = 15.0 * static_cast<double>(k);
    a.cls = classes[k];
    a.tilt_max_deg = 10.0 + static_cast<double>(k % 5);
    a.excursion_max_deg = 5.0 + static_cast<double>(k % 7);  // max 11 at k = 6 (90 deg) and k = 13 (195 deg)
    a.saturation_pct = classes[k] == D3Class::kStable ? 10.0 : 36.0 + static_cast<double>(k) * 0.1;
    a.recovery_time = 0.1 + 0.01 * static_cast<double>(k);
    a.effort_diff = static_cast<double>(k);
  }
  return sweep;
}

TEST(MetricsD3, SummarizeCoverageWorstValuesAndSectors) {
  const D3Thresholds th;
  std::vector<AzimuthMetrics> sweep = PidLikeSweep();
  D3Summary s = Summarize(sweep, 15.0, th);
  EXPECT_NEAR(s.coverage_pct, 100.0 * 14.0 / 24.0, 1e-12);  // 58.33 % (Sec. 3.5)
  EXPECT_NEAR(s.recovered_coverage_pct, 100.0, 1e-12);      // recovery independent of the class
  EXPECT_DOUBLE_EQ(s.worst_tilt_deg, 14.0);
  EXPECT_DOUBLE_EQ(s.worst_excursion_deg, 11.0);
  EXPECT_DOUBLE_EQ(s.worst_direction_deg, 90.0);  // first of the tie with 195 deg
  // The worst tilt (14 at k = 4, 9, 14, 19) is in another direction than the worst excursion: the first, 60 deg.
  EXPECT_DOUBLE_EQ(s.worst_tilt_direction_deg, 60.0);
  EXPECT_NEAR(s.max_saturation_pct, 36.0 + 2.3, 1e-12);
  ASSERT_TRUE(s.worst_recovery_time.has_value());
  EXPECT_NEAR(*s.worst_recovery_time, 0.1 + 0.23, 1e-12);
  EXPECT_NEAR(s.effort_diff_mean, 23.0 / 2.0, 1e-12);  // mean of 0..23
  ASSERT_EQ(s.sectors.size(), 4u);
  ExpectSector(s.sectors[1], D3Class::kSaturationExceeded, 105.0, 180.0, false);
  ExpectSector(s.sectors[3], D3Class::kSaturationExceeded, 285.0, 360.0, false);

  // One azimuth that never recovers: the worst recovery time is undefined, 23 of 24 recovered. One beyond the
  // window (not produced by Azimuth, but a valid input) counts as not recovered too.
  sweep[4].recovery_time = std::nullopt;
  sweep[5].recovery_time = 9.0;
  s = Summarize(sweep, 15.0, th);
  EXPECT_FALSE(s.worst_recovery_time.has_value());
  EXPECT_NEAR(s.recovered_coverage_pct, 100.0 * 22.0 / 24.0, 1e-12);
  EXPECT_NEAR(s.coverage_pct, 100.0 * 14.0 / 24.0, 1e-12);

  // Azimuths off the k * step grid are rejected.
  sweep[3].azimuth_deg = 50.0;
  EXPECT_THROW(Summarize(sweep, 15.0, th), qtune::InvalidInput);
}

}  // namespace
}  // namespace qtune::sim

namespace qtune::sim {
namespace {

TEST(TrackingRecoveryOnGrid, SampleStatisticsAndFirstGridTime) {
  // gamma = 1 + 0.1 * (-1)^k on the 0.01 s grid over the pre-window (sample mean 1, sample std from N - 1),
  // a bump after the wind that falls under the threshold at exactly t = 21.37 s and stays there.
  std::vector<double> t, v;
  for (int k = 0; k <= 3500; ++k) {
    const double tk = 0.01 * k;
    t.push_back(tk);
    double g = 1.0 + ((k % 2) ? 0.1 : -0.1);
    if (tk >= 18.0 && tk < 21.37 - 1e-9) g = 5.0;
    if (tk >= 21.37 - 1e-9) g = 0.5;
    v.push_back(g);
  }
  TrackingSpec spec;  // wind [18, 21], pre-window 2 s, hold 1 s, 2 sigma
  const SampledRecovery r = TrackingRecoveryOnGrid({t, v}, spec, 0.01);
  // 200 samples in [16, 18), alternating +-0.1 around 1: mean 1, std = 0.1 sqrt(200 / 199).
  EXPECT_NEAR(r.threshold, 1.0 + 2 * 0.1 * std::sqrt(200.0 / 199.0), 1e-12);
  ASSERT_TRUE(r.recovery_time.has_value());
  EXPECT_NEAR(*r.recovery_time, 0.37, 1e-9);
  // A single grid sample over the threshold inside the hold restarts it.
  v[2200] = 3.0;  // t = 22.00
  const SampledRecovery r2 = TrackingRecoveryOnGrid({t, v}, spec, 0.01);
  ASSERT_TRUE(r2.recovery_time.has_value());
  EXPECT_NEAR(*r2.recovery_time, 1.01, 1e-9);
  // Never under the threshold for 1 s: nullopt.
  for (std::size_t k = 2100; k < v.size(); k += 50) v[k] = 3.0;
  EXPECT_FALSE(TrackingRecoveryOnGrid({t, v}, spec, 0.01).recovery_time.has_value());
  EXPECT_THROW(TrackingRecoveryOnGrid({t, v}, spec, 0.0), qtune::InvalidInput);
}

}  // namespace
}  // namespace qtune::sim
