// Machine-readable (JSON, docs/model.md section 4 names) and human-readable (tables) forms of evaluation results.
#pragma once

#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "qtune/opt/problem.h"
#include "qtune/opt/solver.h"
#include "qtune/sim/evaluate.h"

namespace qtune::cli {

using nlohmann::json;

// A number, or null if it is not finite (docs/model.md section 4: infinite or undefined values are null).
json Number(double v);
json Number(const std::optional<double>& v);

json ToJson(const sim::SimulationInfo& info);
json ToJson(const sim::SynthesisInfo& info);
json ToJson(const sim::StepEvaluation& e);
json ToJson(const sim::TrackingEvaluation& e);
json ToJson(const sim::AzimuthMetrics& m);
json ToJson(const sim::SweepEvaluation& e);

// "%.4g"-style cell for a JSON number or null ("-").
std::string Cell(const json& v, int precision = 5);

// Where a best point's coordinate sits in its box: "lower" or "upper" when it is on that bound (to 1e-9 of
// the box's width: an optimizer that clamps lands there exactly), "" inside. A best set on the box says the
// box, not the optimizer, may be what limits it.
std::string_view BoundHit(double x, double lower, double upper);
// The unit of a tuning problem's parameter i in brackets ("[1/s^2]"), "" without one (a test function).
std::string ParameterUnit(const opt::Problem& problem, std::size_t i);

// A run's best point as optimize and compare print it: the parameters by name, those on a bound of the box
// ("lower"/"upper", BoundHit) and the best evaluation's metrics (J's parts, or each term's metric).
struct BestPointJson {
  json parameters = json::object(), on_bounds = json::object(), metrics = json::object();
};
BestPointJson BestPointOf(const opt::Problem& problem, const opt::SolveResult& result);

// Prints "key  qtune  paper  deviation" rows for every numeric leaf of `paper` that `ours` also has (by key
// path), to `out`.
void PrintComparison(std::FILE* out, const json& ours, const json& paper);

void PrintSynthesis(std::FILE* out, const json& ours);
void PrintStepTable(std::FILE* out, const json& ours);
void PrintTrackingTable(std::FILE* out, const json& ours);
void PrintSweepTable(std::FILE* out, const json& ours);

}  // namespace qtune::cli
