// qtune list: controllers (with their parameters, bounds and units), objectives, optimizers, scenarios and
// published parameter sets.
#include <cstdio>

#include "commands.h"
#include "common.h"
#include "qtune/solvers/registry.h"

namespace qtune::cli {
namespace {

int RunList() {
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
  fmt::print("optimizers (--optimizer; pipelines GLOBAL+REFINER, e.g. pso+bobyqa):\n  {}\n",
             fmt::join(solvers::SolverNames(), " "));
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
  app.add_subcommand("list", "List controllers, objectives, optimizers, scenarios and published parameter sets");
  return [] { return RunList(); };
}

}  // namespace qtune::cli
