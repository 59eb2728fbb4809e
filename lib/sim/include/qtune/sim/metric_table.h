// The one table of the metrics qtune reports: every scalar that `qtune evaluate` (step and tracking
// scenarios) and `qtune sweep` (the D3 summary) print, by the JSON path they print it under, with its unit,
// the kind of scenario that reports it, whether an objective may use it, and how to read it from an
// evaluation. The JSON of those commands, the objective catalogue (qtune/problems/objective.h) and `qtune
// list` are generated from it, so a new metric is one row (metric_table.cc), or one RegisterReportedMetric
// call from a user's or a plug-in's code. Definitions of the metrics: docs/model.md section 4.
//
// Per-azimuth values of a sweep (`azimuths[k].*`) are not rows: the table holds what describes one response.
// Values are std::nullopt where a metric is undefined for a response (it never settles, never recovers, a
// non-finite value); the JSON prints them as null.
//
// Thread safety: the table is built on first use; reading it is safe from any thread. RegisterReportedMetric
// takes a lock and must not race with a reader (register at start-up, as controllers and optimizers are).
// Rows are never removed or moved, so pointers to them stay valid.
#pragma once

#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "qtune/sim/evaluate.h"
#include "qtune/sim/scenario.h"

namespace qtune::sim {

struct ReportedMetric {
  std::string path;  // as the JSON prints it: "channels.z.overshoot_pct", "rmse", "summary.worst_tilt_deg"
  std::string unit;  // SI, "" for a dimensionless value: "s", "m", "m s", "rad/s", "%", "deg", "N^2 s"
  MetricsKind kind;  // the scenarios that report it (a name reported by two kinds is two rows)
  // Why an objective may not use it (nullptr: it may): a metric that is reported but never defined (roll and
  // pitch overshoot), or that is no cost (a direction).
  const char* not_for_objectives = nullptr;
  // Exactly one is set, the one of `kind`.
  std::function<std::optional<double>(const StepEvaluation&)> step;
  std::function<std::optional<double>(const TrackingEvaluation&)> tracking;
  std::function<std::optional<double>(const SweepEvaluation&)> sweep;
};

// Every row: the shipped ones in the order the reports list them (by kind: step, tracking, sweep), then the
// registered ones.
const std::deque<ReportedMetric>& ReportedMetrics();
// The row of `path` for `kind`; nullptr if that kind reports no such metric.
const ReportedMetric* FindReportedMetric(std::string_view path, MetricsKind kind);
// Adds a row. Throws qtune::InvalidInput for a path that is not dotted snake_case keys, for accessors other
// than exactly the one of its kind, and for a path its kind already reports (or that is a prefix of one, or
// has one as a prefix: the JSON could not hold both).
const ReportedMetric& RegisterReportedMetric(ReportedMetric metric);

}  // namespace qtune::sim
