#include "report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "qtune/problems/catalog.h"
#include "qtune/sim/metric_table.h"

namespace qtune::cli {

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json Number(const std::optional<double>& v) { return v ? Number(*v) : json(nullptr); }

json ToJson(const sim::SimulationInfo& info) {
  return {{"status", info.ran ? std::string(ode::StatusName(info.status)) : std::string("not_run")},
          {"t_end", Number(info.t_end)},
          {"steps", info.stats.steps},
          {"rejected", info.stats.rejected},
          {"rhs_calls", info.stats.rhs_calls}};
}

json ToJson(const sim::SynthesisInfo& info) {
  return {{"status", info.status},
          {"gamma_opt", Number(info.gamma_opt)},
          {"gamma", Number(info.gamma)},
          {"closed_loop_norm", Number(info.closed_loop_norm)}};
}

namespace {

// The reported metrics of `kind` (sim::ReportedMetrics(), the one table), each at its JSON path.
template <class Evaluation, class Read>
json Metrics(sim::MetricsKind kind, const Evaluation& e, Read read) {
  json out = json::object();
  for (const sim::ReportedMetric& m : sim::ReportedMetrics()) {
    if (m.kind != kind) continue;
    std::string pointer = "/" + m.path;
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    out[json::json_pointer(pointer)] = Number(read(m)(e));  // creates the enclosing objects
  }
  return out;
}

}  // namespace

json ToJson(const sim::StepEvaluation& e) {
  json out = Metrics(
      sim::MetricsKind::kStep, e, [](const sim::ReportedMetric& m) -> const auto& { return m.step; });
  out["simulation"] = ToJson(e.sim);
  if (e.synthesis.performed) out["synthesis"] = ToJson(e.synthesis);
  return out;
}

json ToJson(const sim::TrackingEvaluation& e) {
  json out = Metrics(
      sim::MetricsKind::kTracking, e, [](const sim::ReportedMetric& m) -> const auto& { return m.tracking; });
  out["simulation"] = ToJson(e.sim);
  if (e.synthesis.performed) out["synthesis"] = ToJson(e.synthesis);
  return out;
}

json ToJson(const sim::AzimuthMetrics& m) {
  return {{"azimuth_deg", Number(m.azimuth_deg)},   {"tilt_max_deg", Number(m.tilt_max_deg)},
          {"excursion_max_deg", Number(m.excursion_max_deg)}, {"rate_rp_max", Number(m.rate_rp_max)},
          {"p_max", Number(m.p_max)},               {"q_max", Number(m.q_max)},
          {"r_max", Number(m.r_max)},               {"rate_max", Number(m.rate_max)},
          {"effort_diff", Number(m.effort_diff)},   {"saturation_pct", Number(m.saturation_pct)},
          {"recovery_time", Number(m.recovery_time)}, {"class", std::string(sim::D3ClassName(m.cls))}};
}

json ToJson(const sim::SweepEvaluation& e) {
  json azimuths = json::array();
  for (std::size_t k = 0; k < e.azimuths.size(); ++k) {
    json a = ToJson(e.azimuths[k]);
    a["simulation"] = ToJson(e.sims.at(k));
    azimuths.push_back(a);
  }
  json sectors = json::array();
  for (const auto& sec : e.summary.sectors) {
    sectors.push_back({{"class", std::string(sim::D3ClassName(sec.cls))},
                       {"from_deg", sec.from_deg},
                       {"to_deg", sec.to_deg},
                       {"wraps", sec.wraps}});
  }
  json out = Metrics(
      sim::MetricsKind::kSweep, e, [](const sim::ReportedMetric& m) -> const auto& { return m.sweep; });
  out["summary"]["sectors"] = sectors;
  // Nothing simulated (failed synthesis): no summary rather than a made-up one (docs/model.md section 4).
  if (e.azimuths.empty()) out["summary"] = nullptr;
  out["azimuths"] = azimuths;
  if (e.synthesis.performed) out["synthesis"] = ToJson(e.synthesis);
  return out;
}

std::string_view BoundHit(double x, double lower, double upper) {
  const double tol = 1e-9 * (upper - lower);
  if (x <= lower + tol) return "lower";
  if (x >= upper - tol) return "upper";
  return "";
}

std::string ParameterUnit(const opt::Problem& problem, std::size_t i) {
  const sim::Controller* controller = problems::TunedController(problem);
  if (controller == nullptr || i >= controller->Info().parameters.size()) return "";
  const std::string& unit = controller->Info().parameters[i].unit;
  return unit.empty() ? "" : "[" + unit + "]";
}

BestPointJson BestPointOf(const opt::Problem& problem, const opt::SolveResult& result) {
  BestPointJson out;
  const std::vector<std::string> names = problem.ParameterNames();
  const opt::Bounds box = problem.GetBounds();
  for (std::size_t i = 0; i < names.size() && i < std::size_t(result.best_x.size()); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    out.parameters[names[i]] = Number(result.best_x[k]);
    if (const std::string_view hit = BoundHit(result.best_x[k], box.lower[k], box.upper[k]); !hit.empty())
      out.on_bounds[names[i]] = std::string(hit);
  }
  for (const auto& [k, v] : result.best.metrics) out.metrics[std::string(k)] = Number(v);
  return out;
}

std::string Cell(const json& v, int precision) {
  if (v.is_number()) return fmt::format("{:.{}g}", v.get<double>(), precision);
  if (v.is_null()) return "-";
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

namespace {

void Flatten(const json& j, const std::string& prefix, std::vector<std::pair<std::string, json>>* out) {
  for (const auto& [key, value] : j.items()) {
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (value.is_object()) Flatten(value, path, out);
    else if (value.is_number() || value.is_null()) out->emplace_back(path, value);
  }
}

const json* Lookup(const json& j, const std::string& path) {
  const json* node = &j;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &node->at(key);
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return node;
}

}  // namespace

void PrintComparison(std::FILE* out, const json& ours, const json& paper) {
  std::vector<std::pair<std::string, json>> leaves;
  Flatten(paper, "", &leaves);
  fmt::print(out, "\n{:<34} {:>12} {:>12} {:>10}\n", "published value", "qtune", "paper", "deviation");
  for (const auto& [path, value] : leaves) {
    const json* mine = Lookup(ours, path);
    if (!mine) continue;
    std::string dev = "-";
    if (value.is_number() && mine->is_number() && value.get<double>() != 0.0) {
      dev = fmt::format("{:+.2f} %", 100.0 * (mine->get<double>() - value.get<double>()) /
                                          std::fabs(value.get<double>()));
    }
    fmt::print(out, "{:<34} {:>12} {:>12} {:>10}\n", path, Cell(*mine, 6), Cell(value, 6), dev);
  }
}

namespace {

// The unit of a reported metric (sim::ReportedMetrics()); "" for none.
std::string_view UnitOf(sim::MetricsKind kind, std::string_view path) {
  const sim::ReportedMetric* m = sim::FindReportedMetric(path, kind);
  return m ? std::string_view(m->unit) : std::string_view();
}

// "key [unit]" for column headers.
std::string WithUnit(std::string_view key, std::string_view unit) {
  return unit.empty() ? std::string(key) : fmt::format("{} [{}]", key, unit);
}

void PrintSimulation(std::FILE* out, const json& sim) {
  if (sim["status"] == "not_run") {
    fmt::print(out, "simulation: not run\n");
    return;
  }
  fmt::print(out, "simulation: {} at t = {} s, {} steps ({} rejected), {} RHS calls\n",
             sim["status"].get<std::string>(), Cell(sim["t_end"], 6), sim["steps"].get<long>(),
             sim["rejected"].get<long>(), sim["rhs_calls"].get<long>());
}
}  // namespace

void PrintSynthesis(std::FILE* out, const json& ours) {
  if (!ours.contains("synthesis")) return;
  const json& s = ours["synthesis"];
  fmt::print(out, "synthesis: {}", s["status"].get<std::string>());
  if (s["gamma"].is_number())
    fmt::print(out, ", gamma_opt {}, gamma {}, closed-loop norm {}", Cell(s["gamma_opt"], 8), Cell(s["gamma"], 8),
               Cell(s["closed_loop_norm"], 8));
  fmt::print(out, "\n");
}

void PrintStepTable(std::FILE* out, const json& ours) {
  PrintSynthesis(out, ours);
  PrintSimulation(out, ours["simulation"]);
  const char* keys[] = {"rise_time", "settling_time", "overshoot_pct", "sse", "iae", "itae"};
  // Positions in m, angles in rad: the error integrals take the channel's unit.
  const char* units[] = {"s", "s", "%", "m|rad", "m s|rad s", "m s^2|rad s^2"};
  fmt::print(out, "\n{:<10}", "channel");
  for (int i = 0; i < 6; ++i) fmt::print(out, " {:>18}", WithUnit(keys[i], units[i]));
  fmt::print(out, "\n");
  auto row = [&](const std::string& name, const json& m) {
    fmt::print(out, "{:<10}", name);
    for (const char* k : keys) fmt::print(out, " {:>18}", m.contains(k) ? Cell(m[k]) : "");
    fmt::print(out, "\n");
  };
  for (const auto& [name, m] : ours["channels"].items()) row(name, m);
  row("position", ours["position"]);
  row("attitude", ours["attitude"]);
  fmt::print(out, "\nomega_rms {} rad/s, saturation {} %, effort {} N^2 s, normalized effort {} s\n",
             Cell(ours["omega_rms"]), Cell(ours["saturation_pct"]), Cell(ours["effort"]),
             Cell(ours["effort_normalized"]));
}

void PrintTrackingTable(std::FILE* out, const json& ours) {
  PrintSynthesis(out, ours);
  PrintSimulation(out, ours["simulation"]);
  fmt::print(out, "\n");
  for (const auto& [key, value] : ours.items()) {
    if (!value.is_number() && !value.is_null()) continue;  // names and nested objects are printed elsewhere
    fmt::print(out, "{:<32} {:>12} {}\n", key, Cell(value, 6), UnitOf(sim::MetricsKind::kTracking, key));
  }
}

void PrintSweepTable(std::FILE* out, const json& ours) {
  PrintSynthesis(out, ours);
  if (ours["azimuths"].empty()) return;  // nothing was simulated (failed synthesis)
  // The per-azimuth columns (docs/model.md section 4.4) and their units.
  const char* keys[] = {"tilt_max_deg", "excursion_max_deg", "rate_rp_max", "r_max", "effort_diff",
                        "saturation_pct", "recovery_time"};
  const char* units[] = {"deg", "deg", "rad/s", "rad/s", "N^2 s", "%", "s"};
  fmt::print(out, "{:>13}", "azimuth [deg]");
  for (int i = 0; i < 7; ++i) fmt::print(out, " {:>25}", WithUnit(keys[i], units[i]));
  fmt::print(out, "  {:<20} {}\n", "class", "simulation");
  for (const auto& a : ours["azimuths"]) {
    fmt::print(out, "{:>13}", Cell(a["azimuth_deg"]));
    for (const char* k : keys) fmt::print(out, " {:>25}", Cell(a[k]));
    fmt::print(out, "  {:<20} {}\n", a["class"].get<std::string>(), a["simulation"]["status"].get<std::string>());
  }
  fmt::print(out, "\n");
  const json& s = ours["summary"];
  for (const auto& [key, value] : s.items()) {
    if (key == "sectors") continue;
    fmt::print(out, "{:<26} {:>12} {}\n", key, Cell(value, 6),
               UnitOf(sim::MetricsKind::kSweep, "summary." + key));
  }
  fmt::print(out, "sectors:");
  for (const auto& sec : s["sectors"]) {
    fmt::print(out, " {} [{}, {}){}", sec["class"].get<std::string>(), Cell(sec["from_deg"]), Cell(sec["to_deg"]),
               sec["wraps"].get<bool>() ? " (wraps)" : "");
  }
  fmt::print(out, "\n");
}

}  // namespace qtune::cli
