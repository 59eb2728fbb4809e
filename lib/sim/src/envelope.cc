#include "qtune/sim/envelope.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "qtune/core/error.h"

namespace qtune::sim {
namespace {

constexpr double kMinScale = 1.0 / 1048576.0;  // 2^-20: below it a response "unstable at every scale" is noted

// Runs f(i) for i in [0, n) on `threads` threads (dynamic scheduling); results go by index, so the thread count
// cannot change them. The first exception is rethrown on the calling thread.
template <class F>
void ParallelFor(int n, int threads, const std::function<void(int, int)>& progress, F&& f) {
  std::atomic<int> next{0}, done{0};
  std::exception_ptr error;
  std::mutex mutex;
  auto work = [&] {
    Trajectory workspace;
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= n) return;
      try {
        f(i, &workspace);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next.store(n);
        return;
      }
      ++done;
    }
  };
  const int workers = std::max(1, std::min(threads, n));
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  if (progress && workers > 1) {
    // The calling thread reports while the others work, then joins in.
    int reported = -1;
    while (done.load() < n && !error) {
      const int d = done.load();
      if (d != reported) progress(d, n);
      reported = d;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (next.load() >= n) break;
    }
  }
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  if (progress) progress(n, n);
}

}  // namespace

void EnvelopeOptions::Validate() const {
  RequireFormat(std::isfinite(azimuth_step_deg) && azimuth_step_deg >= kMinAzimuthStepDeg && azimuth_step_deg <= 180.0 &&
                    std::fabs(360.0 / azimuth_step_deg - std::round(360.0 / azimuth_step_deg)) < 1e-9,
                "azimuth step", "must divide 360 degrees and be in [{}, 180], got {}", kMinAzimuthStepDeg,
                azimuth_step_deg);
  RequireFormat(std::isfinite(scale_max) && scale_max >= 1.0 && scale_max <= 1e6, "scale max",
                "must be a number in [1, 1e6], got {}", scale_max);
  RequireFormat(std::isfinite(rel_tol) && rel_tol > 0.0 && rel_tol < 0.5, "relative tolerance",
                "must be in (0, 0.5), got {}", rel_tol);
  RequireFormat(check_points >= 0 && check_points <= 100, "check points", "must be in [0, 100], got {}", check_points);
  RequireFormat(threads >= 1 && threads <= 1024, "threads", "must be in [1, 1024], got {}", threads);
  if (at_scale)
    RequireFormat(std::isfinite(*at_scale) && *at_scale >= 0.0 && *at_scale <= 1e6, "at scale",
                  "must be a number in [0, 1e6], got {}", *at_scale);
  RequireFormat(std::isfinite(edge_tol_deg) && edge_tol_deg >= 1e-6 && edge_tol_deg <= azimuth_step_deg,
                "edge tolerance", "must be in [1e-6 deg, the azimuth step], got {}", edge_tol_deg);
}

AzimuthEnvelope CriticalScale(const AzimuthSimulator& simulator, double azimuth_deg, const EnvelopeOptions& o,
                              Trajectory* workspace) {
  AzimuthEnvelope e;
  e.azimuth_deg = azimuth_deg;
  struct Probe {
    double scale;
    AzimuthMetrics m;
  };
  auto run = [&](double scale) {
    ++e.simulations;
    return Probe{scale, simulator.Run(azimuth_deg, scale, workspace)};
  };
  std::optional<Probe> lo, hi;  // lo: stable, hi: not stable
  Probe p = run(1.0);
  if (p.m.cls == D3Class::kStable) {
    lo = p;
    for (double s = 2.0; !hi; s *= 2.0) {
      const double scale = std::min(s, o.scale_max);
      p = run(scale);
      (p.m.cls == D3Class::kStable ? lo : hi) = p;
      if (!hi && scale >= o.scale_max) break;
    }
  } else {
    hi = p;
    for (double s = 0.5; !lo && s >= kMinScale; s *= 0.5) {
      p = run(s);
      (p.m.cls == D3Class::kStable ? lo : hi) = p;
    }
  }
  if (!hi) {
    e.stable_scale = lo->scale;
    e.tilt_below_deg = lo->m.tilt_max_deg;
    e.note = fmt::format("stable up to the scale limit {}", o.scale_max);
    return e;
  }
  if (!lo) {
    e.critical_scale = hi->scale;
    e.class_above = hi->m.cls;
    e.note = fmt::format("not stable even at scale {}", hi->scale);
    return e;
  }
  while (hi->scale - lo->scale > o.rel_tol * hi->scale) {
    p = run(0.5 * (lo->scale + hi->scale));
    (p.m.cls == D3Class::kStable ? lo : hi) = p;
  }
  e.critical_scale = hi->scale;
  e.stable_scale = lo->scale;
  e.class_above = hi->m.cls;
  e.tilt_below_deg = lo->m.tilt_max_deg;
  // The bisection assumes monotonicity in the scale: check it below s_lo.
  for (int k = 1; k <= o.check_points; ++k) {
    const double scale = lo->scale * static_cast<double>(k) / static_cast<double>(o.check_points + 1);
    if (run(scale).m.cls != D3Class::kStable) e.monotonicity_violations.push_back(scale);
  }
  if (!e.monotonicity_violations.empty())
    e.note = fmt::format("not monotone: not stable at {} scale(s) below the stable scale {}",
                         e.monotonicity_violations.size(), lo->scale);
  return e;
}

void CappedMarginOptions::Validate() const {
  EnvelopeOptions o;  // the same ranges as the envelope's
  o.azimuth_step_deg = azimuth_step_deg;
  o.rel_tol = rel_tol;
  o.edge_tol_deg = std::min(o.edge_tol_deg, azimuth_step_deg);
  o.Validate();
  RequireFormat(std::isfinite(cap) && cap > 0.0 && cap <= 1e6, "margin cap", "must be a number in (0, 1e6], got {}",
                cap);
}

CappedMargin CappedFlipMargin(const AzimuthSimulator& simulator, const CappedMarginOptions& o, Trajectory* workspace,
                              const std::function<bool(double)>& stop) {
  o.Validate();
  CappedMargin out;
  out.margin = o.cap;
  const int n = static_cast<int>(std::lround(360.0 / o.azimuth_step_deg));
  for (int k = 0; k < n; ++k) {
    const double azimuth = o.azimuth_step_deg * k;
    auto stable_at = [&](double scale) {
      ++out.simulations;
      SimulationInfo info;
      const bool stable = simulator.Run(azimuth, scale, workspace, &info).cls == D3Class::kStable;
      out.rhs_calls += double(info.stats.rhs_calls);
      return stable;
    };
    if (stable_at(out.margin)) continue;  // s*(azimuth) > m: the minimum stays
    double hi = out.margin;               // not stable
    double lo = std::min(1.0, 0.5 * hi);
    while (!stable_at(lo)) {
      hi = lo;
      lo *= 0.5;
      if (lo < kMinScale) break;  // not stable at any scale tried: hi is the smallest seen
    }
    if (lo >= kMinScale) {
      while (hi - lo > o.rel_tol * hi) {
        const double mid = 0.5 * (lo + hi);
        (stable_at(mid) ? lo : hi) = mid;
      }
    }
    if (out.azimuth_deg && hi >= out.margin) continue;  // a tie: the first azimuth keeps the margin
    out.margin = hi;
    out.azimuth_deg = azimuth;
    if (stop && stop(out.margin)) {
      out.stopped = true;
      return out;
    }
  }
  return out;
}

EnvelopeResult EvaluateEnvelope(const model::QuadrotorParams& plant, const sim::ParameterSet& params,
                                const Scenario& scenario, const EnvelopeOptions& options) {
  options.Validate();
  EnvelopeResult out;
  const AzimuthSimulator simulator(plant, params, scenario);
  out.synthesis = simulator.synthesis();
  if (!simulator.ok()) return out;
  const int n = static_cast<int>(std::lround(360.0 / options.azimuth_step_deg));
  out.azimuths.resize(static_cast<std::size_t>(n));
  ParallelFor(n, options.threads, options.on_progress, [&](int k, Trajectory* ws) {
    out.azimuths[static_cast<std::size_t>(k)] = CriticalScale(simulator, options.azimuth_step_deg * k, options, ws);
  });

  double sum = 0.0;
  int with = 0;
  for (const AzimuthEnvelope& a : out.azimuths) {
    if (!a.critical_scale) {
      ++out.stable_to_max;
      continue;
    }
    sum += *a.critical_scale;
    ++with;
    if (!out.margin || *a.critical_scale < *out.margin) {  // strict: the first azimuth wins ties
      out.margin = a.critical_scale;
      out.margin_azimuth_deg = a.azimuth_deg;
    }
  }
  if (with) out.mean_critical_scale = sum / with;
  // Every azimuth, those stable to the cap counted at the cap: a lower bound of the mean over the circle.
  if (n > 0) out.mean_critical_scale_capped = (sum + out.stable_to_max * options.scale_max) / n;
  std::vector<double> grid;
  for (double decade = 1.0; decade <= options.scale_max; decade *= 10.0)
    for (const double m : {1.0, 2.0, 5.0})
      if (m * decade <= options.scale_max) grid.push_back(m * decade);
  if (out.margin && *out.margin <= options.scale_max) grid.push_back(*out.margin);
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  for (const double s : grid) {
    int stable = 0;
    for (const AzimuthEnvelope& a : out.azimuths) stable += (!a.critical_scale || *a.critical_scale > s) ? 1 : 0;
    out.coverage_vs_scale.push_back({s, 100.0 * stable / n});
  }

  if (options.at_scale) {
    const double scale = *options.at_scale;
    out.at_scale_azimuths.resize(static_cast<std::size_t>(n));
    ParallelFor(n, options.threads, nullptr, [&](int k, Trajectory* ws) {
      out.at_scale_azimuths[static_cast<std::size_t>(k)] = simulator.Run(options.azimuth_step_deg * k, scale, ws);
    });
    // Between two neighbours of different classes, the edge by bisection on the azimuth (one change between
    // neighbours is assumed; the sampled classes are reported beside the sectors).
    std::vector<double> edges(static_cast<std::size_t>(n), -1.0);
    ParallelFor(n, options.threads, nullptr, [&](int k, Trajectory* ws) {
      const D3Class left = out.at_scale_azimuths[static_cast<std::size_t>(k)].cls;
      const D3Class right = out.at_scale_azimuths[static_cast<std::size_t>((k + 1) % n)].cls;
      if (left == right) return;
      double a = options.azimuth_step_deg * k, b = a + options.azimuth_step_deg;
      while (b - a > options.edge_tol_deg) {
        const double mid = 0.5 * (a + b);
        (simulator.Run(std::fmod(mid, 360.0), scale, ws).cls == left ? a : b) = mid;
      }
      edges[static_cast<std::size_t>(k)] = 0.5 * (a + b);
    });
    std::vector<std::pair<double, D3Class>> starts;  // an edge and the class after it
    for (int k = 0; k < n; ++k)
      if (edges[static_cast<std::size_t>(k)] >= 0.0)
        starts.emplace_back(edges[static_cast<std::size_t>(k)], out.at_scale_azimuths[static_cast<std::size_t>((k + 1) % n)].cls);
    if (starts.empty()) {
      out.sectors.push_back({out.at_scale_azimuths.front().cls, 0.0, 360.0});
    } else {
      for (std::size_t i = 0; i < starts.size(); ++i) {
        const double from = starts[i].first;
        const double to = i + 1 < starts.size() ? starts[i + 1].first : starts.front().first + 360.0;
        out.sectors.push_back({starts[i].second, from, to});
      }
    }
  }
  return out;
}

}  // namespace qtune::sim
