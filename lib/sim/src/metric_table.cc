// The rows of qtune/sim/metric_table.h. A new metric: one row here (its path, unit, kind and accessor).
#include "qtune/sim/metric_table.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <mutex>

#include "qtune/core/error.h"
#include "qtune/core/text.h"

namespace qtune::sim {
namespace {

std::optional<double> Defined(double v) { return std::isfinite(v) ? std::optional<double>(v) : std::nullopt; }

std::deque<ReportedMetric> BuildTable() {
  std::deque<ReportedMetric> c;
  auto step = [&](std::string path, std::string unit,
                  std::function<std::optional<double>(const StepEvaluation&)> f,
                  const char* not_for_objectives = nullptr) {
    c.push_back(
        {std::move(path), std::move(unit), MetricsKind::kStep, not_for_objectives, std::move(f), {}, {}});
  };
  // A step response's six metrics; `length` is the channel's unit (m for positions, rad for angles). The
  // aggregates report no steady-state error (it is per channel).
  auto response = [&](const std::string& prefix, const std::string& length, bool with_sse,
                      const char* no_overshoot, auto get) {
    step(prefix + ".rise_time", "s", [get](const StepEvaluation& e) { return get(e).rise_time; });
    step(prefix + ".settling_time", "s", [get](const StepEvaluation& e) { return get(e).settling_time; });
    step(
        prefix + ".overshoot_pct", "%", [get](const StepEvaluation& e) { return get(e).overshoot_pct; },
        no_overshoot);
    if (with_sse)
      step(prefix + ".sse", length, [get](const StepEvaluation& e) { return Defined(get(e).sse); });
    step(prefix + ".iae", length + " s", [get](const StepEvaluation& e) { return Defined(get(e).iae); });
    step(prefix + ".itae", length + " s^2", [get](const StepEvaluation& e) { return Defined(get(e).itae); });
  };
  for (int i = 0; i < 6; ++i) {
    // Roll and pitch are regulated to zero: their reference does not step, so they have no overshoot.
    const char* no_overshoot = i == kChPhi || i == kChTheta
                                   ? "roll and pitch have no overshoot: their reference does not step "
                                     "(docs/model.md section 4.2)"
                                   : nullptr;
    response(std::string("channels.") + kStepChannelNames[i], i < 3 ? "m" : "rad", true, no_overshoot,
             [i](const StepEvaluation& e) -> const StepResponseMetrics& { return e.channels[i]; });
  }
  response("position", "m", false, nullptr,
           [](const StepEvaluation& e) -> const StepResponseMetrics& { return e.position; });
  response("attitude", "rad", false, nullptr,
           [](const StepEvaluation& e) -> const StepResponseMetrics& { return e.attitude; });
  step("omega_rms", "rad/s", [](const StepEvaluation& e) { return Defined(e.omega_rms); });
  step("saturation_pct", "%", [](const StepEvaluation& e) { return Defined(e.saturation_pct); });
  step("effort", "N^2 s", [](const StepEvaluation& e) { return Defined(e.effort); });
  step("effort_normalized", "s", [](const StepEvaluation& e) { return Defined(e.effort_normalized); });

  auto track = [&](std::string path, std::string unit,
                   std::function<std::optional<double>(const TrackingEvaluation&)> f) {
    c.push_back({std::move(path), std::move(unit), MetricsKind::kTracking, nullptr, {}, std::move(f), {}});
  };
  track("rmse", "m", [](const TrackingEvaluation& e) { return Defined(e.tracking.rmse); });
  track("mae", "m", [](const TrackingEvaluation& e) { return Defined(e.tracking.mae); });
  track("iae", "m s", [](const TrackingEvaluation& e) { return Defined(e.tracking.iae); });
  track("ise", "m^2 s", [](const TrackingEvaluation& e) { return Defined(e.tracking.ise); });
  track("wind_rmse", "m", [](const TrackingEvaluation& e) { return Defined(e.tracking.wind_rmse); });
  track("wind_max_error", "m",
        [](const TrackingEvaluation& e) { return Defined(e.tracking.wind_max_error); });
  track("recovery_threshold", "m",
        [](const TrackingEvaluation& e) { return Defined(e.tracking.recovery_threshold); });
  track("recovery_time", "s", [](const TrackingEvaluation& e) { return e.tracking.recovery_time; });
  track("recovery_threshold_output_grid", "m", [](const TrackingEvaluation& e) {
    return e.recovery_on_output_grid ? Defined(e.recovery_on_output_grid->threshold) : std::nullopt;
  });
  track("recovery_time_output_grid", "s", [](const TrackingEvaluation& e) {
    return e.recovery_on_output_grid ? e.recovery_on_output_grid->recovery_time : std::nullopt;
  });
  track("tilt_max_deg", "deg", [](const TrackingEvaluation& e) { return Defined(e.tilt_max_deg); });
  track("tilt_max_wind_deg", "deg", [](const TrackingEvaluation& e) { return Defined(e.tilt_max_wind_deg); });
  track("effort", "N^2 s", [](const TrackingEvaluation& e) { return Defined(e.effort); });
  track("effort_normalized", "s", [](const TrackingEvaluation& e) { return Defined(e.effort_normalized); });
  track("saturation_pct", "%", [](const TrackingEvaluation& e) { return Defined(e.saturation_pct); });

  auto sweep = [&](std::string name, std::string unit,
                   std::function<std::optional<double>(const SweepEvaluation&)> f,
                   const char* not_for_objectives = nullptr) {
    c.push_back({"summary." + std::move(name),
                 std::move(unit),
                 MetricsKind::kSweep,
                 not_for_objectives,
                 {},
                 {},
                 std::move(f)});
  };
  const char* direction = "a direction, not a cost";
  sweep("coverage_pct", "%", [](const SweepEvaluation& e) { return Defined(e.summary.coverage_pct); });
  sweep("recovered_coverage_pct", "%",
        [](const SweepEvaluation& e) { return Defined(e.summary.recovered_coverage_pct); });
  sweep("worst_tilt_deg", "deg", [](const SweepEvaluation& e) { return Defined(e.summary.worst_tilt_deg); });
  sweep("worst_excursion_deg", "deg",
        [](const SweepEvaluation& e) { return Defined(e.summary.worst_excursion_deg); });
  sweep(
      "worst_direction_deg", "deg",
      [](const SweepEvaluation& e) { return Defined(e.summary.worst_direction_deg); }, direction);
  sweep(
      "worst_tilt_direction_deg", "deg",
      [](const SweepEvaluation& e) { return Defined(e.summary.worst_tilt_direction_deg); }, direction);
  sweep("max_saturation_pct", "%",
        [](const SweepEvaluation& e) { return Defined(e.summary.max_saturation_pct); });
  sweep("worst_recovery_time", "s", [](const SweepEvaluation& e) { return e.summary.worst_recovery_time; });
  sweep("effort_diff_mean", "N^2 s",
        [](const SweepEvaluation& e) { return Defined(e.summary.effort_diff_mean); });
  // The largest rates over the azimuths (0 without an azimuth).
  auto max_over = [](double AzimuthMetrics::*field) {
    return [field](const SweepEvaluation& e) -> std::optional<double> {
      double m = 0.0;
      for (const auto& a : e.azimuths) m = std::max(m, a.*field);
      return Defined(m);
    };
  };
  sweep("p_max", "rad/s", max_over(&AzimuthMetrics::p_max));
  sweep("q_max", "rad/s", max_over(&AzimuthMetrics::q_max));
  sweep("r_max", "rad/s", max_over(&AzimuthMetrics::r_max));
  sweep("rate_rp_max", "rad/s", max_over(&AzimuthMetrics::rate_rp_max));
  return c;
}

// The table: the shipped rows, then the registered ones. A deque, so that registering a row leaves pointers
// to the others valid (bound objectives hold them).
std::deque<ReportedMetric>& Table() {
  static std::deque<ReportedMetric> table = BuildTable();
  return table;
}

}  // namespace

const std::deque<ReportedMetric>& ReportedMetrics() { return Table(); }

const ReportedMetric* FindReportedMetric(std::string_view path, MetricsKind kind) {
  for (const ReportedMetric& m : ReportedMetrics())
    if (m.kind == kind && m.path == path) return &m;
  return nullptr;
}

const ReportedMetric& RegisterReportedMetric(ReportedMetric metric) {
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  const bool path_ok = !metric.path.empty() && metric.path.front() != '.' && metric.path.back() != '.' &&
                       metric.path.find("..") == std::string::npos &&
                       std::all_of(metric.path.begin(), metric.path.end(), [](char c) {
                         return std::islower(static_cast<unsigned char>(c)) ||
                                std::isdigit(static_cast<unsigned char>(c)) || c == '_' || c == '.';
                       });
  if (!path_ok)
    throw InvalidInput(fmt::format("RegisterReportedMetric: path '{}' must be dotted snake_case keys",
                                   Printable(metric.path)));
  const bool reads = metric.kind == MetricsKind::kStep       ? static_cast<bool>(metric.step)
                     : metric.kind == MetricsKind::kTracking ? static_cast<bool>(metric.tracking)
                                                             : static_cast<bool>(metric.sweep);
  if (!reads || (metric.step ? 1 : 0) + (metric.tracking ? 1 : 0) + (metric.sweep ? 1 : 0) != 1)
    throw InvalidInput(
        fmt::format("RegisterReportedMetric: '{}' needs exactly the accessor of its kind", metric.path));
  for (const ReportedMetric& m : Table()) {
    // A path may not be a prefix of another of the same kind: the JSON would need it as a number and an
    // object.
    const bool clash =
        m.kind == metric.kind && (m.path == metric.path || m.path.starts_with(metric.path + ".") ||
                                  metric.path.starts_with(m.path + "."));
    if (clash)
      throw InvalidInput(fmt::format(
          "RegisterReportedMetric: '{}' is already reported (or clashes with '{}')", metric.path, m.path));
  }
  Table().push_back(std::move(metric));
  return Table().back();
}

}  // namespace qtune::sim
