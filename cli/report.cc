#include "report.h"

#include <cmath>
#include <vector>

#include <fmt/format.h>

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

json ToJson(const sim::StepResponseMetrics& m) {
  return {{"rise_time", Number(m.rise_time)}, {"settling_time", Number(m.settling_time)},
          {"overshoot_pct", Number(m.overshoot_pct)}, {"sse", Number(m.sse)},
          {"iae", Number(m.iae)}, {"itae", Number(m.itae)}};
}

json ToJson(const sim::StepEvaluation& e) {
  json channels = json::object();
  for (int i = 0; i < 6; ++i) channels[sim::kStepChannelNames[i]] = ToJson(e.channels[i]);
  json position = ToJson(e.position), attitude = ToJson(e.attitude);
  position.erase("sse");
  attitude.erase("sse");
  json out = {{"simulation", ToJson(e.sim)},
          {"channels", channels},
          {"position", position},
          {"attitude", attitude},
          {"omega_rms", Number(e.omega_rms)},
          {"saturation_pct", Number(e.saturation_pct)},
          {"effort", Number(e.effort)},
          {"effort_normalized", Number(e.effort_normalized)}};
  if (e.synthesis.performed) out["synthesis"] = ToJson(e.synthesis);
  return out;
}

json ToJson(const sim::TrackingEvaluation& e) {
  const auto& t = e.tracking;
  json out = {{"simulation", ToJson(e.sim)},
          {"rmse", Number(t.rmse)},
          {"mae", Number(t.mae)},
          {"iae", Number(t.iae)},
          {"ise", Number(t.ise)},
          {"wind_rmse", Number(t.wind_rmse)},
          {"wind_max_error", Number(t.wind_max_error)},
          {"recovery_threshold", Number(t.recovery_threshold)},
          {"recovery_time", Number(t.recovery_time)},
          {"recovery_threshold_output_grid",
           e.recovery_on_output_grid ? Number(e.recovery_on_output_grid->threshold) : json(nullptr)},
          {"recovery_time_output_grid",
           e.recovery_on_output_grid ? Number(e.recovery_on_output_grid->recovery_time) : json(nullptr)},
          {"tilt_max_deg", Number(e.tilt_max_deg)},
          {"tilt_max_wind_deg", Number(e.tilt_max_wind_deg)},
          {"effort", Number(e.effort)},
          {"effort_normalized", Number(e.effort_normalized)},
          {"saturation_pct", Number(e.saturation_pct)}};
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
  double p_max = 0.0, q_max = 0.0, r_max = 0.0, rate_rp_max = 0.0;
  for (std::size_t k = 0; k < e.azimuths.size(); ++k) {
    json a = ToJson(e.azimuths[k]);
    a["simulation"] = ToJson(e.sims.at(k));
    azimuths.push_back(a);
    p_max = std::max(p_max, e.azimuths[k].p_max);
    q_max = std::max(q_max, e.azimuths[k].q_max);
    r_max = std::max(r_max, e.azimuths[k].r_max);
    rate_rp_max = std::max(rate_rp_max, e.azimuths[k].rate_rp_max);
  }
  const auto& s = e.summary;
  json sectors = json::array();
  for (const auto& sec : s.sectors) {
    sectors.push_back({{"class", std::string(sim::D3ClassName(sec.cls))},
                       {"from_deg", sec.from_deg},
                       {"to_deg", sec.to_deg},
                       {"wraps", sec.wraps}});
  }
  json summary = {{"coverage_pct", Number(s.coverage_pct)},
                  {"recovered_coverage_pct", Number(s.recovered_coverage_pct)},
                  {"worst_tilt_deg", Number(s.worst_tilt_deg)},
                  {"worst_excursion_deg", Number(s.worst_excursion_deg)},
                  {"worst_direction_deg", Number(s.worst_direction_deg)},
                  {"worst_tilt_direction_deg", Number(s.worst_tilt_direction_deg)},
                  {"max_saturation_pct", Number(s.max_saturation_pct)},
                  {"worst_recovery_time", Number(s.worst_recovery_time)},
                  {"effort_diff_mean", Number(s.effort_diff_mean)},
                  {"p_max", Number(p_max)},
                  {"q_max", Number(q_max)},
                  {"r_max", Number(r_max)},
                  {"rate_rp_max", Number(rate_rp_max)},
                  {"sectors", sectors}};
  // Nothing simulated (failed synthesis): no summary rather than a made-up one (docs/model.md section 4).
  json out = {{"azimuths", azimuths}, {"summary", e.azimuths.empty() ? json(nullptr) : summary}};
  if (e.synthesis.performed) out["synthesis"] = ToJson(e.synthesis);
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

// The unit of a reported metric, by its name (docs/model.md section 4); "" for none.
std::string_view UnitOf(std::string_view key) {
  if (key.ends_with("_pct")) return "%";
  if (key.ends_with("_deg")) return "deg";
  if (key.ends_with("_time") || key.ends_with("_time_output_grid") || key == "t_end") return "s";
  if (key == "rmse" || key == "mae" || key == "wind_rmse" || key == "wind_max_error" ||
      key.starts_with("recovery_threshold"))
    return "m";
  if (key == "iae") return "m s";
  if (key == "ise") return "m^2 s";
  if (key == "effort" || key.starts_with("effort_diff")) return "N^2 s";
  if (key == "effort_normalized") return "s";
  if (key.ends_with("_max") || key == "omega_rms") return "rad/s";
  return "";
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
    fmt::print(out, "{:<32} {:>12} {}\n", key, Cell(value, 6), UnitOf(key));
  }
}

void PrintSweepTable(std::FILE* out, const json& ours) {
  PrintSynthesis(out, ours);
  if (ours["azimuths"].empty()) return;  // nothing was simulated (failed synthesis)
  const char* keys[] = {"tilt_max_deg", "excursion_max_deg", "rate_rp_max", "r_max", "effort_diff",
                        "saturation_pct", "recovery_time"};
  fmt::print(out, "{:>13}", "azimuth [deg]");
  for (const char* k : keys) fmt::print(out, " {:>25}", WithUnit(k, UnitOf(k)));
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
    fmt::print(out, "{:<26} {:>12} {}\n", key, Cell(value, 6), UnitOf(key));
  }
  fmt::print(out, "sectors:");
  for (const auto& sec : s["sectors"]) {
    fmt::print(out, " {} [{}, {}){}", sec["class"].get<std::string>(), Cell(sec["from_deg"]), Cell(sec["to_deg"]),
               sec["wraps"].get<bool>() ? " (wraps)" : "");
  }
  fmt::print(out, "\n");
}

}  // namespace qtune::cli
