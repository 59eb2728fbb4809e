// Performance metrics (Secs. 2.5.2, 2.7.4, 2.8, 3.4; docs/model.md section 4) on piecewise-linear sampled signals.
//
// Every metric is built from one walk over the linear pieces of a window: each piece [ta, tb] with end values
// (va, vb) is integrated exactly, so the only error is that of the linear model of the signal between
// samples, O(dt^2) for smooth signals. Nothing here allocates except the vectors that Sectors and Summarize
// return: these functions run after every simulation, also inside the optimization loops of Sec. 2.5.
#include "qtune/sim/metrics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>

#include "qtune/core/error.h"
#include "piecewise.h"

namespace qtune::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// -----------------------------------------------------------------------------------------------------------
// Validation.

void CheckSignal(std::span<const double> t, std::span<const double> v, const char* what) {
  if (t.size() != v.size()) {
    throw InvalidInput(
        fmt::format("{}: t and v have different lengths ({} and {})", what, t.size(), v.size()));
  }
  if (t.size() < 2) throw InvalidInput(fmt::format("{}: needs at least two samples, got {}", what, t.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i])) throw InvalidInput(fmt::format("{}: t[{}] = {} is not finite", what, i, t[i]));
    if (i > 0 && !(t[i] > t[i - 1])) {
      throw InvalidInput(
          fmt::format("{}: times must be strictly increasing, but t[{}] = {} follows t[{}] = {}", what, i,
                      t[i], i - 1, t[i - 1]));
    }
  }
}

void CheckSignal(SignalView s, const char* what) { CheckSignal(s.t, s.v, what); }

// Window ends may be infinite (a window open on one side) but not NaN.
void CheckWindow(double a, double b, const char* what) {
  if (std::isnan(a) || std::isnan(b))
    throw InvalidInput(fmt::format("{}: window [{}, {}] has a NaN end", what, a, b));
}

// -----------------------------------------------------------------------------------------------------------
// Piecewise-linear signal access.

// The piece [t[i], t[i+1]] that contains x (the first or last piece for x outside the samples).
std::size_t PieceIndex(std::span<const double> t, double x) {
  const auto it = std::upper_bound(t.begin(), t.end(), x);
  const std::size_t i = it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin()) - 1;
  return std::min(i, t.size() - 2);
}

// v at x on piece i, exact at the samples so that consecutive pieces share their end values.
double ValueOnPiece(SignalView s, std::size_t i, double x) {
  if (x <= s.t[i]) return s.v[i];
  if (x >= s.t[i + 1]) return s.v[i + 1];
  const double w = (x - s.t[i]) / (s.t[i + 1] - s.t[i]);
  return s.v[i] + w * (s.v[i + 1] - s.v[i]);
}

double ValueAt(SignalView s, double x) { return ValueOnPiece(s, PieceIndex(s.t, x), x); }

// Calls f(ta, va, tb, vb) for every piece of s restricted to [lo, hi] (t.front() <= lo < hi <= t.back()), the
// window ends interpolated. If f returns bool, false stops the walk (searches that end early).
template <typename F>
void ForEachPiece(SignalView s, double lo, double hi, F&& f) {
  const std::size_t n = s.t.size();
  for (std::size_t i = PieceIndex(s.t, lo); i + 1 < n && s.t[i] < hi; ++i) {
    const double ta = std::max(s.t[i], lo);
    const double tb = std::min(s.t[i + 1], hi);
    if (!(tb > ta)) continue;
    const double va = ValueOnPiece(s, i, ta);
    const double vb = ValueOnPiece(s, i, tb);
    if constexpr (std::is_same_v<std::invoke_result_t<F&, double, double, double, double>, bool>) {
      if (!f(ta, va, tb, vb)) return;
    } else {
      f(ta, va, tb, vb);
    }
  }
}

// The window [a, b] intersected with the sample range; empty unless lo < hi.
struct Window {
  double lo;
  double hi;
  bool Empty() const { return !(hi > lo); }
};
Window Clip(SignalView s, double a, double b) { return {std::max(a, s.t.front()), std::min(b, s.t.back())}; }

using namespace piecewise;  // the piece primitives (piecewise.h)

void RequireGrid(std::size_t n, double step_deg, const char* what) {
  Require(n > 0, what, "needs at least one azimuth");
  if (!(step_deg > 0.0) || !std::isfinite(step_deg))
    throw InvalidInput(fmt::format("{}: step_deg must be positive and finite, got {}", what, step_deg));
  const double span = static_cast<double>(n) * step_deg;
  RequireFormat(std::abs(span - 360.0) <= 1e-9 * 360.0, what,
                "{} azimuths with a step of {} deg cover {} deg, not 360", n, step_deg, span);
}

// Maximal circular runs of equal classes (Sec. 2.8.5); cls_of(k) is the class of azimuth k * step_deg.
template <typename ClassOf>
std::vector<Sector> BuildSectors(std::size_t n, ClassOf cls_of, double step_deg) {
  std::size_t runs = 1;
  for (std::size_t k = 1; k < n; ++k) runs += cls_of(k) != cls_of(k - 1) ? 1 : 0;
  std::vector<Sector> sectors;
  if (runs == 1) {  // one class everywhere: the full circle, which is not a wrap-around sector
    sectors.push_back({cls_of(0), 0.0, 360.0, false});
    return sectors;
  }
  sectors.reserve(runs);
  std::size_t first = 0;
  for (std::size_t k = 1; k <= n; ++k) {
    if (k == n || cls_of(k) != cls_of(first)) {
      sectors.push_back(
          {cls_of(first), static_cast<double>(first) * step_deg, static_cast<double>(k) * step_deg, false});
      first = k;
    }
  }
  // A run through 360/0 is one sector [from of the last run, to of the first run); it is listed last so that
  // the list stays ordered by from_deg.
  if (cls_of(0) == cls_of(n - 1)) {
    sectors.front().from_deg = sectors.back().from_deg;
    sectors.front().wraps = true;
    sectors.pop_back();
    std::rotate(sectors.begin(), sectors.begin() + 1, sectors.end());
  }
  return sectors;
}

}  // namespace

// -----------------------------------------------------------------------------------------------------------
// Primitives.

double Integral(SignalView s, double a, double b) {
  CheckSignal(s, "Integral");
  CheckWindow(a, b, "Integral");
  const Window w = Clip(s, a, b);
  if (w.Empty()) return 0.0;
  double sum = 0.0;
  ForEachPiece(s, w.lo, w.hi,
               [&](double ta, double va, double tb, double vb) { sum += PieceIntegral(tb - ta, va, vb); });
  return sum;
}

double IntegralAbs(SignalView s, double a, double b) {
  CheckSignal(s, "IntegralAbs");
  CheckWindow(a, b, "IntegralAbs");
  const Window w = Clip(s, a, b);
  if (w.Empty()) return 0.0;
  double sum = 0.0;
  ForEachPiece(s, w.lo, w.hi,
               [&](double ta, double va, double tb, double vb) { sum += PieceAbs(tb - ta, va, vb); });
  return sum;
}

double IntegralSquare(SignalView s, double a, double b) {
  CheckSignal(s, "IntegralSquare");
  CheckWindow(a, b, "IntegralSquare");
  const Window w = Clip(s, a, b);
  if (w.Empty()) return 0.0;
  double sum = 0.0;
  ForEachPiece(s, w.lo, w.hi,
               [&](double ta, double va, double tb, double vb) { sum += PieceSquare(tb - ta, va, vb); });
  return sum;
}

double IntegralTimeWeightedAbs(SignalView s, double t_ref, double a, double b) {
  CheckSignal(s, "IntegralTimeWeightedAbs");
  CheckWindow(a, b, "IntegralTimeWeightedAbs");
  RequireFinite(t_ref, "IntegralTimeWeightedAbs: t_ref");
  const Window w = Clip(s, a, b);
  if (w.Empty()) return 0.0;
  double sum = 0.0;
  ForEachPiece(s, w.lo, w.hi, [&](double ta, double va, double tb, double vb) {
    sum += PieceTimeAbs(ta, va, tb, vb, t_ref);
  });
  return sum;
}

namespace {

// The maximum of g(v) over a window. g is monotone in v or |v|, so on a linear piece the maximum is at an
// end: the interpolated window ends and the samples strictly inside the window are all that need looking at.
template <typename G>
double WindowMax(SignalView s, double a, double b, G g, const char* what) {
  CheckSignal(s, what);
  CheckWindow(a, b, what);
  const Window w = Clip(s, a, b);
  if (!(w.hi >= w.lo)) {
    throw InvalidInput(fmt::format("{}: the window [{}, {}] does not overlap the samples [{}, {}]", what, a,
                                   b, s.t.front(), s.t.back()));
  }
  const std::size_t i = PieceIndex(s.t, w.lo);
  double m = g(ValueOnPiece(s, i, w.lo));
  for (std::size_t k = i + 1; k < s.t.size() && s.t[k] < w.hi; ++k) UpdateMax(m, g(s.v[k]));
  UpdateMax(m, g(ValueAt(s, w.hi)));
  return m;
}

}  // namespace

double MaxValue(SignalView s, double a, double b) {
  return WindowMax(
      s, a, b, [](double v) { return v; }, "MaxValue");
}

double MaxAbs(SignalView s, double a, double b) {
  return WindowMax(
      s, a, b, [](double v) { return std::abs(v); }, "MaxAbs");
}

double TimeAtOrAbove(SignalView s, double level, double a, double b) {
  CheckSignal(s, "TimeAtOrAbove");
  CheckWindow(a, b, "TimeAtOrAbove");
  Require(!std::isnan(level), "TimeAtOrAbove: level", "is NaN");
  const Window w = Clip(s, a, b);
  if (w.Empty()) return 0.0;
  double measure = 0.0;
  ForEachPiece(s, w.lo, w.hi, [&](double ta, double va, double tb, double vb) {
    measure += PieceAtOrAbove(ta, va, tb, vb, level);
  });
  return measure;
}

// -----------------------------------------------------------------------------------------------------------
// Step responses (Sec. 2.7.4; docs/model.md section 4).

StepResponseMetrics StepResponse(SignalView y, const StepSpec& spec) {
  CheckSignal(y, "StepResponse: y");
  RequireFinite(spec.t0, "StepResponse: t0");
  RequireFinite(spec.y_initial, "StepResponse: y_initial");
  RequireFinite(spec.y_final, "StepResponse: y_final");
  Require(spec.y_final != spec.y_initial, "StepResponse: y_final", "must differ from y_initial");
  RequirePositive(spec.band_fraction, "StepResponse: band_fraction");
  RequireFormat(spec.t0 < y.t.back(), "StepResponse: t0",
                "the step at {} s is not before the end of the horizon at {} s", spec.t0, y.t.back());

  const double dy = spec.y_final - spec.y_initial;
  const double mag = std::abs(dy);
  const double sgn = dy > 0.0 ? 1.0 : -1.0;
  const double front = y.t.front();
  const double back = y.t.back();
  const double start = std::max(spec.t0, front);  // the reference is y_final from here on

  StepResponseMetrics m;
  double iae = 0.0;
  double itae = 0.0;
  // Mp of Sec. 2.7.4 over the whole horizon; a linear signal peaks at a sample, so the samples suffice.
  double peak = sgn * (y.v.front() - spec.y_final);

  // Before the step the reference is y_initial; e jumps at t0, so the piece containing t0 is split there.
  if (spec.t0 > front) {
    ForEachPiece(y, front, spec.t0, [&](double ta, double va, double tb, double vb) {
      iae += PieceAbs(tb - ta, spec.y_initial - va, spec.y_initial - vb);
      UpdateMax(peak, sgn * (vb - spec.y_final));
    });
  }

  // From the step on: IAE, from-step ITAE (docs/model.md section 4), the 2 % band of |dy| (settling) and the first
  // 10 % and 90 % crossings of sign(dy)(y - y_initial) (rise), all in the same walk.
  BandTracker band{-spec.band_fraction * mag, spec.band_fraction * mag};
  const double level10 = 0.1 * mag;
  const double level90 = 0.9 * mag;
  const double z_start = sgn * (ValueAt(y, start) - spec.y_initial);
  band.Start(spec.y_final - ValueAt(y, start));
  std::optional<double> t10;
  std::optional<double> t90;
  if (z_start >= level10) t10 = start;
  if (z_start >= level90) t90 = start;
  ForEachPiece(y, start, back, [&](double ta, double va, double tb, double vb) {
    const double ea = spec.y_final - va;
    const double eb = spec.y_final - vb;
    iae += PieceAbs(tb - ta, ea, eb);
    itae += PieceTimeAbs(ta, ea, tb, eb, spec.t0);
    UpdateMax(peak, sgn * (vb - spec.y_final));
    band.Piece(ta, ea, tb, eb);
    const double za = sgn * (va - spec.y_initial);
    const double zb = sgn * (vb - spec.y_initial);
    if (!t10 && zb >= level10) t10 = CrossTime(ta, za, tb, zb, level10);
    if (!t90 && zb >= level90) t90 = CrossTime(ta, za, tb, zb, level90);
  });

  if (t10 && t90) m.rise_time = *t90 - *t10;
  if (!band.outside) m.settling_time = band.ever_outside ? band.last_entry - spec.t0 : 0.0;
  m.overshoot_pct = 100.0 * std::max(0.0, peak) / mag;
  m.sse = spec.y_final - y.v.back();
  m.iae = iae;
  m.itae = itae;
  return m;
}

StepResponseMetrics RegulationResponse(SignalView y, double t0, double band_fraction) {
  CheckSignal(y, "RegulationResponse: y");
  RequireFinite(t0, "RegulationResponse: t0");
  RequirePositive(band_fraction, "RegulationResponse: band_fraction");
  RequireFormat(t0 < y.t.back(), "RegulationResponse: t0",
                "the step at {} s is not before the end of the horizon at {} s", t0, y.t.back());

  const double front = y.t.front();
  const double back = y.t.back();
  const double start = std::max(t0, front);
  const double y_end = y.v.back();

  // e = 0 - y: IAE over the horizon, ITAE from t0, and the stepinfo band scale max |y - y_end| (from t0 on:
  // the times of docs/model.md section 4 are measured from the step).
  double iae = 0.0;
  double itae = 0.0;
  if (t0 > front) {
    ForEachPiece(y, front, t0,
                 [&](double ta, double va, double tb, double vb) { iae += PieceAbs(tb - ta, va, vb); });
  }
  double max_dev = std::abs(ValueAt(y, start) - y_end);
  ForEachPiece(y, start, back, [&](double ta, double va, double tb, double vb) {
    iae += PieceAbs(tb - ta, va, vb);
    itae += PieceTimeAbs(ta, va, tb, vb, t0);
    UpdateMax(max_dev, std::abs(vb - y_end));
  });

  StepResponseMetrics m;
  m.rise_time = 0.0;
  m.overshoot_pct = std::nullopt;
  m.sse = -y_end;
  m.iae = iae;
  m.itae = itae;
  if (!(max_dev > 0.0)) {
    m.settling_time = std::isnan(max_dev) ? std::nullopt : std::optional<double>(0.0);
    return m;
  }
  // The band is a fraction of the largest deviation, known only now: a second walk (MATLAB stepinfo).
  BandTracker band{-band_fraction * max_dev, band_fraction * max_dev};
  band.Start(ValueAt(y, start) - y_end);
  ForEachPiece(y, start, back, [&](double ta, double va, double tb, double vb) {
    band.Piece(ta, va - y_end, tb, vb - y_end);
  });
  if (!band.outside) m.settling_time = band.ever_outside ? band.last_entry - t0 : 0.0;
  return m;
}

StepResponseMetrics Aggregate(std::span<const StepResponseMetrics> channels) {
  Require(!channels.empty(), "Aggregate", "needs at least one channel");
  StepResponseMetrics agg;
  agg.rise_time = -kInf;
  agg.settling_time = -kInf;
  agg.overshoot_pct = std::nullopt;
  for (const StepResponseMetrics& c : channels) {
    // Tables 7 and 8: worst case over the axes. An undefined time makes the worst case undefined; an
    // undefined overshoot (a regulated channel) just has no say.
    if (!c.rise_time) agg.rise_time = std::nullopt;
    if (agg.rise_time) agg.rise_time = std::max(*agg.rise_time, *c.rise_time);
    if (!c.settling_time) agg.settling_time = std::nullopt;
    if (agg.settling_time) agg.settling_time = std::max(*agg.settling_time, *c.settling_time);
    if (c.overshoot_pct) {
      agg.overshoot_pct =
          agg.overshoot_pct ? std::max(*agg.overshoot_pct, *c.overshoot_pct) : *c.overshoot_pct;
    }
    agg.iae += c.iae;
    agg.itae += c.itae;
  }
  agg.sse = 0.0;
  return agg;
}

// -----------------------------------------------------------------------------------------------------------
// D2 tracking under wind (Sec. 3.4).

TrackingMetrics Tracking(SignalView gamma, const TrackingSpec& spec) {
  CheckSignal(gamma, "Tracking: gamma");
  RequireFinite(spec.wind_on, "Tracking: wind_on");
  RequireFinite(spec.wind_off, "Tracking: wind_off");
  RequireFormat(spec.wind_on < spec.wind_off, "Tracking: wind_off", "{} s is not after wind_on = {} s",
                spec.wind_off, spec.wind_on);
  RequirePositive(spec.pre_window, "Tracking: pre_window");
  RequireNonNegative(spec.hold, "Tracking: hold");
  RequireFinite(spec.threshold_sigmas, "Tracking: threshold_sigmas");
  const double front = gamma.t.front();
  const double back = gamma.t.back();
  const double pre_on = spec.wind_on - spec.pre_window;
  RequireFormat(pre_on >= front, "Tracking: pre_window",
                "the pre-wind window starts at {} s, before the first sample at {} s", pre_on, front);
  RequireFormat(spec.wind_off <= back, "Tracking: wind_off", "{} s is after the last sample at {} s",
                spec.wind_off, back);

  TrackingMetrics m;
  // Whole horizon. gamma is a norm; |gamma| only guards against a caller passing a signed error.
  ForEachPiece(gamma, front, back, [&](double ta, double va, double tb, double vb) {
    m.iae += PieceAbs(tb - ta, va, vb);
    m.ise += PieceSquare(tb - ta, va, vb);
  });
  const double horizon = back - front;
  m.rmse = std::sqrt(m.ise / horizon);
  m.mae = m.iae / horizon;

  // Wind window [wind_on, wind_off].
  double wind_ise = 0.0;
  m.wind_max_error = std::abs(ValueAt(gamma, spec.wind_on));
  ForEachPiece(gamma, spec.wind_on, spec.wind_off, [&](double ta, double va, double tb, double vb) {
    wind_ise += PieceSquare(tb - ta, va, vb);
    UpdateMax(m.wind_max_error, std::abs(vb));
  });
  m.wind_rmse = std::sqrt(wind_ise / (spec.wind_off - spec.wind_on));

  // Recovery threshold: time-weighted mean and population standard deviation over the pre-window. The
  // variance is integrated about the mean (a second, short walk) to avoid the cancellation of E[g^2] -
  // E[g]^2.
  double pre_sum = 0.0;
  ForEachPiece(gamma, pre_on, spec.wind_on, [&](double ta, double va, double tb, double vb) {
    pre_sum += PieceIntegral(tb - ta, va, vb);
  });
  const double mean = pre_sum / spec.pre_window;
  double pre_var = 0.0;
  ForEachPiece(gamma, pre_on, spec.wind_on, [&](double ta, double va, double tb, double vb) {
    pre_var += PieceSquare(tb - ta, va - mean, vb - mean);
  });
  const double threshold = mean + spec.threshold_sigmas * std::sqrt(std::max(0.0, pre_var / spec.pre_window));
  m.recovery_threshold = threshold;

  // Recovery: the first run of gamma <= threshold that starts at or after wind_off and lasts `hold` seconds
  // within the horizon. `run_start` is the start of the current run; a piece whose start is at or under the
  // threshold is always inside a run.
  const double g_off = ValueAt(gamma, spec.wind_off);
  double run_start = spec.wind_off;
  if (g_off <= threshold && spec.hold <= 0.0) {
    m.recovery_time = 0.0;
  } else if (spec.wind_off < back) {
    ForEachPiece(gamma, spec.wind_off, back, [&](double ta, double ga, double tb, double gb) {
      const bool a_ok = ga <= threshold;
      const bool b_ok = gb <= threshold;
      double run_end = -kInf;
      if (a_ok && b_ok) {
        run_end = tb;
      } else if (a_ok) {
        run_end = CrossTime(ta, ga, tb, gb, threshold);
      } else if (b_ok) {
        run_start = CrossTime(ta, ga, tb, gb, threshold);
        run_end = tb;
      }
      if ((a_ok || b_ok) && run_end - run_start >= spec.hold) {
        m.recovery_time = run_start - spec.wind_off;
        return false;
      }
      return true;
    });
  }
  return m;
}

// -----------------------------------------------------------------------------------------------------------
// D3 directional sweep (Secs. 2.8.2-2.8.5).

SampledRecovery TrackingRecoveryOnGrid(SignalView gamma, const TrackingSpec& spec, double grid) {
  CheckSignal(gamma, "TrackingRecoveryOnGrid: gamma");
  RequirePositive(grid, "TrackingRecoveryOnGrid: grid");
  RequirePositive(spec.pre_window, "TrackingRecoveryOnGrid: pre_window");
  RequireNonNegative(spec.hold, "TrackingRecoveryOnGrid: hold");
  const double front = gamma.t.front(), back = gamma.t.back();
  Require(spec.wind_on - spec.pre_window >= front && spec.wind_off <= back, "TrackingRecoveryOnGrid",
          "the pre-wind and wind windows must lie inside the samples");
  // Grid indices are rounded so that 18.0 / 0.01 lands on 1800 exactly, as a MATLAB tspan 0:0.01:35 does.
  auto index = [&](double t) { return static_cast<long>(std::llround(t / grid)); };
  auto at = [&](long k) { return ValueAt(gamma, std::clamp(double(k) * grid, front, back)); };
  const long pre_begin = index(spec.wind_on - spec.pre_window),
             pre_end = index(spec.wind_on);  // [begin, end)
  double mean = 0.0, m2 = 0.0;
  long n = 0;
  for (long k = pre_begin; k < pre_end; ++k) {  // Welford: one pass, no storage
    const double x = at(k);
    ++n;
    const double delta = x - mean;
    mean += delta / double(n);
    m2 += delta * (x - mean);
  }
  SampledRecovery out;
  const double sd = n > 1 ? std::sqrt(m2 / double(n - 1)) : 0.0;
  out.threshold = mean + spec.threshold_sigmas * sd;
  const long first = index(spec.wind_off), last = static_cast<long>(std::floor(back / grid + 1e-9));
  const long hold = index(spec.hold);
  // Scan backwards once: run[k] = number of consecutive grid samples <= threshold from k on.
  long run = 0;
  std::optional<long> best;
  for (long k = last; k >= first; --k) {
    run = at(k) <= out.threshold ? run + 1 : 0;
    if (run >= hold + 1) best = k;  // samples k .. k + hold all under the threshold
  }
  if (best) out.recovery_time = double(*best) * grid - spec.wind_off;
  return out;
}

std::string_view D3ClassName(D3Class c) {
  switch (c) {
    case D3Class::kStable:
      return "stable";
    case D3Class::kFlipped:
      return "flipped";
    case D3Class::kExcursionExceeded:
      return "excursion_exceeded";
    case D3Class::kRateExceeded:
      return "rate_exceeded";
    case D3Class::kNotRecovered:
      return "not_recovered";
    case D3Class::kSaturationExceeded:
      return "saturation_exceeded";
    case D3Class::kInvalid:
      return "invalid";
  }
  return "invalid";
}

AzimuthMetrics Azimuth(const D3Signals& s, double azimuth_deg, bool finite, const D3Spec& spec) {
  const std::size_t n = s.t.size();
  const auto check_length = [n](std::span<const double> v, const char* name) {
    if (v.size() != n) {
      throw InvalidInput(fmt::format("Azimuth: {} has {} samples, t has {}", name, v.size(), n));
    }
  };
  check_length(s.excursion_deg, "excursion_deg");
  check_length(s.tilt_deg, "tilt_deg");
  check_length(s.rate_rp, "rate_rp");
  check_length(s.p, "p");
  check_length(s.q, "q");
  check_length(s.r, "r");
  check_length(s.effort_diff_rate, "effort_diff_rate");
  check_length(s.saturation_ratio, "saturation_ratio");
  RequireFinite(azimuth_deg, "Azimuth: azimuth_deg");
  RequireFinite(spec.t_off, "Azimuth: t_off");
  RequirePositive(spec.horizon, "Azimuth: horizon");
  RequireFinite(spec.saturation_level, "Azimuth: saturation_level");

  AzimuthMetrics m;
  m.azimuth_deg = azimuth_deg;
  // A run that failed at once may leave a finite prefix of fewer than two samples: it is invalid anyway, and
  // its maxima are those of the samples there are.
  if (n < 2 && !finite) {
    if (n == 1) {
      m.tilt_max_deg = s.tilt_deg[0];
      m.excursion_max_deg = s.excursion_deg[0];
      m.rate_rp_max = s.rate_rp[0];
      m.p_max = std::abs(s.p[0]);
      m.q_max = std::abs(s.q[0]);
      m.r_max = std::abs(s.r[0]);
      m.rate_max = std::sqrt(s.p[0] * s.p[0] + s.q[0] * s.q[0] + s.r[0] * s.r[0]);
    }
    m.cls = D3Class::kInvalid;
    return m;
  }
  CheckSignal(s.t, s.excursion_deg, "Azimuth: t");

  // Maxima over the run (Sec. 2.8.2). On a linear piece each of these (|v| and the norm of linear rates are
  // convex) peaks at a sample, so one pass over the samples is exact for the piecewise-linear signals.
  m.tilt_max_deg = -kInf;
  m.excursion_max_deg = -kInf;
  m.rate_rp_max = -kInf;
  m.p_max = m.q_max = m.r_max = m.rate_max = -kInf;
  for (std::size_t i = 0; i < n; ++i) {
    UpdateMax(m.tilt_max_deg, s.tilt_deg[i]);
    UpdateMax(m.excursion_max_deg, s.excursion_deg[i]);
    UpdateMax(m.rate_rp_max, s.rate_rp[i]);
    UpdateMax(m.p_max, std::abs(s.p[i]));
    UpdateMax(m.q_max, std::abs(s.q[i]));
    UpdateMax(m.r_max, std::abs(s.r[i]));
    UpdateMax(m.rate_max, std::sqrt(s.p[i] * s.p[i] + s.q[i] * s.q[i] + s.r[i] * s.r[i]));
  }

  const double front = s.t.front();
  const double back = s.t.back();
  // E_diff of Sec. 2.7.4 over the run.
  ForEachPiece({s.t, s.effort_diff_rate}, front, back, [&](double ta, double va, double tb, double vb) {
    m.effort_diff += PieceIntegral(tb - ta, va, vb);
  });
  // rho_sat of Eq. (175): the duty is normalized by the nominal T_f even if a terminal event ended the run
  // early.
  double saturated = 0.0;
  ForEachPiece({s.t, s.saturation_ratio}, front, back, [&](double ta, double va, double tb, double vb) {
    saturated += PieceAtOrAbove(ta, va, tb, vb, spec.saturation_level);
  });
  m.saturation_pct = 100.0 * saturated / spec.horizon;

  // Recovery (Sec. 2.8.4): the persistent bands must hold from t to the end of the run, so the earliest such
  // t is the later of the two signals' last entries into their bands after t_off.
  const D3Thresholds& th = spec.thresholds;
  if (back >= spec.t_off) {
    const double start = std::max(spec.t_off, front);
    const SignalView exc{s.t, s.excursion_deg};
    const SignalView rate{s.t, s.rate_rp};
    BandTracker exc_band{-kInf, th.recovery_excursion_deg};
    BandTracker rate_band{-kInf, th.recovery_rate};
    exc_band.Start(ValueAt(exc, start));
    rate_band.Start(ValueAt(rate, start));
    if (back > start) {
      ForEachPiece(exc, start, back,
                   [&](double ta, double va, double tb, double vb) { exc_band.Piece(ta, va, tb, vb); });
      ForEachPiece(rate, start, back,
                   [&](double ta, double va, double tb, double vb) { rate_band.Piece(ta, va, tb, vb); });
    }
    if (!exc_band.outside && !rate_band.outside) {
      const double t_exc = exc_band.ever_outside ? exc_band.last_entry : start;
      const double t_rate = rate_band.ever_outside ? rate_band.last_entry : start;
      const double t_rec = std::max(t_exc, t_rate) - spec.t_off;
      // t must lie in [t_off, t_off + window]; otherwise t_rec = infinity in the paper, nullopt here.
      if (t_rec <= th.recovery_window) m.recovery_time = t_rec;
    }
  }

  m.cls = Classify(m, finite, th);
  return m;
}

D3Class Classify(const AzimuthMetrics& m, bool finite, const D3Thresholds& th) {
  // Sec. 2.8.3, first match wins. A NaN metric can only come from non-finite signals, so it is invalid too
  // (and would otherwise fail every comparison and fall through to stable).
  if (!finite || std::isnan(m.excursion_max_deg) || std::isnan(m.rate_rp_max) ||
      std::isnan(m.saturation_pct) || (m.recovery_time && std::isnan(*m.recovery_time))) {
    return D3Class::kInvalid;
  }
  if (m.excursion_max_deg >= th.flip_excursion_deg) return D3Class::kFlipped;
  if (m.excursion_max_deg >= th.safe_excursion_deg) return D3Class::kExcursionExceeded;
  if (m.rate_rp_max >= th.rate_limit) return D3Class::kRateExceeded;
  if (!m.recovery_time || *m.recovery_time > th.recovery_window) return D3Class::kNotRecovered;
  if (m.saturation_pct > th.saturation_pct) return D3Class::kSaturationExceeded;
  return D3Class::kStable;
}

std::vector<Sector> Sectors(std::span<const D3Class> classes, double step_deg) {
  RequireGrid(classes.size(), step_deg, "Sectors");
  return BuildSectors(
      classes.size(), [&](std::size_t k) { return classes[k]; }, step_deg);
}

D3Summary Summarize(std::span<const AzimuthMetrics> azimuths, double step_deg, const D3Thresholds& th) {
  const std::size_t n = azimuths.size();
  RequireGrid(n, step_deg, "Summarize");
  D3Summary sum;
  std::size_t stable = 0;
  std::size_t recovered = 0;
  bool all_recovered = true;
  double worst_recovery = -kInf;
  double effort = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const AzimuthMetrics& a = azimuths[k];
    const double expected = static_cast<double>(k) * step_deg;
    RequireFormat(std::abs(a.azimuth_deg - expected) <= 1e-6, "Summarize",
                  "azimuth {} is at {} deg, expected {} deg (k * step_deg)", k, a.azimuth_deg, expected);
    if (a.cls == D3Class::kStable) ++stable;
    // R_c of Sec. 2.8.5 is independent of the class.
    if (a.recovery_time && *a.recovery_time <= th.recovery_window) ++recovered;
    if (a.recovery_time) {
      worst_recovery = std::max(worst_recovery, *a.recovery_time);
    } else {
      all_recovered = false;
    }
    if (k == 0 || a.tilt_max_deg > sum.worst_tilt_deg) {  // strict: the first azimuth wins ties
      sum.worst_tilt_deg = a.tilt_max_deg;
      sum.worst_tilt_direction_deg = a.azimuth_deg;
    }
    if (k == 0 || a.excursion_max_deg > sum.worst_excursion_deg) {  // strict: the first azimuth wins ties
      sum.worst_excursion_deg = a.excursion_max_deg;
      sum.worst_direction_deg = a.azimuth_deg;
    }
    if (k == 0 || a.saturation_pct > sum.max_saturation_pct) sum.max_saturation_pct = a.saturation_pct;
    effort += a.effort_diff;
  }
  // Gamma_c = step |S_c|, C_c = 100 Gamma_c / 360 (Sec. 2.8.2).
  sum.coverage_pct = 100.0 * step_deg * static_cast<double>(stable) / 360.0;
  sum.recovered_coverage_pct = 100.0 * step_deg * static_cast<double>(recovered) / 360.0;
  if (all_recovered) sum.worst_recovery_time = worst_recovery;
  sum.effort_diff_mean = effort / static_cast<double>(n);
  sum.sectors = BuildSectors(
      n, [&](std::size_t k) { return azimuths[k].cls; }, step_deg);
  return sum;
}

}  // namespace qtune::sim
