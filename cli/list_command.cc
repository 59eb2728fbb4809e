// qtune list: controllers (with their parameters, bounds and units), objectives, the reported metrics,
// optimizers, scenarios and published parameter sets.
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "commands.h"
#include "common.h"
#include "qtune/sim/metric_table.h"
#include "qtune/solvers/registry.h"

namespace qtune::cli {
namespace {

int RunList(bool data_dir_only) {
  if (data_dir_only) {
    fmt::print("{}\n", io::DataDir().string());
    return 0;
  }
  fmt::print("data directory: {}\n", io::DataDir().string());
  fmt::print("controllers (--controller; the inner law of the cascade, under the common filtered PID outer loop):\n");
  for (const sim::Controller* c : sim::Controllers()) {
    const sim::ControllerInfo& info = c->Info();
    fmt::print("  {:<6} {} ({}{}): {}\n", info.name, info.family, info.in_paper ? "in the paper, " : "",
               fmt::format("budget {}", info.paper_budget), info.description);
    for (const auto& p : info.parameters) {
      fmt::print("         {:<9} [{:g}, {:g}]{} {}{}\n", p.name, p.lower, p.upper,
                 p.unit.empty() ? "" : " " + p.unit, p.may_be_zero ? "(may be 0) " : "", p.meaning);
    }
  }
  fmt::print("objectives (--objective; qtune objective):\n");
  for (const auto& name : problems::ShippedObjectiveNames()) {
    const problems::ObjectiveSpec spec = problems::ResolveObjective(name);
    fmt::print("  {:<14} on {:<10} {}\n", name, spec.scenario, spec.description);
  }
  // The reported metrics (sim::ReportedMetrics()), one line per JSON path with the scenario kinds reporting
  // it.
  fmt::print("metrics (the JSON paths of evaluate and sweep; objective terms and penalties):\n");
  std::vector<std::string> paths;
  std::map<std::string, std::vector<std::string>> kinds;
  std::map<std::string, const sim::ReportedMetric*> first;
  for (const sim::ReportedMetric& m : sim::ReportedMetrics()) {
    if (!first.count(m.path)) {
      paths.push_back(m.path);
      first[m.path] = &m;
    }
    kinds[m.path].emplace_back(MetricsKindName(m.kind));
  }
  for (const std::string& path : paths) {
    const sim::ReportedMetric& m = *first[path];
    fmt::print("  {:<34} {:<8} {}{}\n", path, m.unit.empty() ? "-" : m.unit, fmt::join(kinds[path], ", "),
               m.not_for_objectives ? fmt::format(" (not for objectives: {})", m.not_for_objectives) : "");
  }
  fmt::print("optimizers (--optimizer; pipelines GLOBAL+REFINER, e.g. pso+bobyqa):\n");
  for (const solvers::OptimizerDescriptor* d : solvers::Optimizers()) {
    const bool refiner = d->role == solvers::OptimizerDescriptor::Role::kRefiner;
    const std::string aliases = d->aliases.empty() ? "" : fmt::format(" (or {})", fmt::join(d->aliases, ", "));
    fmt::print("  {:<18} {:<7} {}{}\n", d->name, refiner ? "refiner" : "global", d->description, aliases);
  }
  fmt::print("scenarios (--scenario):\n");
  for (const auto& name : io::ShippedScenarioNames()) {
    const sim::Scenario s = io::ShippedScenario(name);
    fmt::print("  {:<10} {}\n", name, s.description);
  }
  fmt::print("published parameter sets (--params NAME):\n");
  for (const auto& name : io::PublishedSetNames()) {
    const sim::ParameterSet set = io::ResolveParameterSet(name);
    fmt::print("  {:<14} {}\n", name, set.source);
  }
  return 0;
}

}  // namespace

Run SetupList(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "list", "List controllers, objectives, metrics, optimizers, scenarios and published parameter sets");
  auto data_dir_only = std::make_shared<bool>(false);
  sub->add_flag("--data-dir", *data_dir_only, "Print only the data directory in use (QTUNE_DATA_DIR or the installed one)");
  return [data_dir_only] { return RunList(*data_dir_only); };
}

}  // namespace qtune::cli
