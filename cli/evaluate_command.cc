// qtune evaluate --controller pid|lqr|hinf|smc --params FILE|NAME --scenario s1|d1|d2 [--format table|json]
//                [--trajectory FILE.csv [--output-interval DT]]
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "common.h"
#include "qtune/io/published.h"
#include "qtune/io/trajectory_csv.h"
#include "qtune/sim/evaluate.h"
#include "report.h"

namespace qtune::cli {
namespace {

struct EvaluateOptions {
  std::string plant;
  IntegratorOverrides integrator;
  std::string controller;
  std::string params;
  std::string scenario;
  std::string format = "table";
  std::string trajectory;
  std::optional<double> output_interval;
};

int RunEvaluate(const EvaluateOptions& o) {
  const Format format = ParseFormat(o.format);
  if (o.output_interval && o.trajectory.empty())
    throw InvalidInput("--output-interval: needs --trajectory FILE (it sets that file's time grid)");
  if (o.output_interval && !(std::isfinite(*o.output_interval) && *o.output_interval > 0.0))
    throw OptionError(
        fmt::format("--output-interval: must be a positive number of seconds, got {}", *o.output_interval));
  const sim::ParameterSet set = ParamsFor(o.controller, o.params);
  sim::Scenario scenario =
      ScenarioOfKind(o.scenario, {sim::MetricsKind::kStep, sim::MetricsKind::kTracking},
                     "a step or tracking one (a sweep runs with qtune sweep)");
  o.integrator.Apply(&scenario);
  const model::QuadrotorParams plant = PlantFor(o.plant);
  if (scenario.metrics == sim::MetricsKind::kSweep) {
    throw InvalidInput(fmt::format("--scenario {}: a directional sweep; run 'qtune sweep' for it", o.scenario));
  }
  sim::Trajectory trajectory;
  json result;
  if (scenario.metrics == sim::MetricsKind::kStep) {
    result = ToJson(sim::EvaluateStep(plant, set, scenario, &trajectory));
  } else {
    result = ToJson(sim::EvaluateTracking(plant, set, scenario, &trajectory));
  }
  json doc = {{"scenario", scenario.name}, {"controller", std::string(set.controller_name())},
              {"parameters", set.name}};
  doc.update(result);
  // The paper's values apply to its own protocol only: the shipped scenario, the Table 2 plant, Table 4 settings.
  const bool paper_protocol = o.plant.empty() && !o.integrator.Any() && IsShippedScenarioName(o.scenario);
  const auto published = paper_protocol ? io::PublishedResults(scenario.name, set) : std::nullopt;
  // The CSV also carries the wind force of the run and the inputs as fractions of their bounds (for plots).
  if (!o.trajectory.empty())
    io::WriteTrajectoryCsv(trajectory, o.trajectory, o.output_interval, {scenario.wind, plant.InputBounds()});

  if (format == Format::kJson) {
    if (published) doc["published"] = *published;
    fmt::print("{}\n", doc.dump(2));
  } else {
    fmt::print("{} ({}), controller {}, parameters {}\n", scenario.name, scenario.description,
               doc["controller"].get<std::string>(), set.name);
    if (scenario.metrics == sim::MetricsKind::kStep) PrintStepTable(stdout, doc);
    else PrintTrackingTable(stdout, doc);
    if (published) PrintComparison(stdout, doc, *published);
  }
  // A failed simulation is reported in the output, in the exit code and in one line on stderr.
  if (result.contains("synthesis") && result["synthesis"]["status"] != "ok") {
    fmt::print(stderr, "qtune: the synthesis failed: {}\n", result["synthesis"]["status"].get<std::string>());
    return 1;
  }
  if (result["simulation"]["status"] != "reached_end") {
    fmt::print(stderr, "qtune: the simulation ended with status {}\n",
               result["simulation"]["status"].get<std::string>());
    return 1;
  }
  return 0;
}

}  // namespace

Run SetupEvaluate(CLI::App& app) {
  auto o = std::make_shared<EvaluateOptions>();
  CLI::App* sub = app.add_subcommand("evaluate", "Simulate one parameter set on S1, D1 or D2 and print its metrics");
  sub->add_option("--controller", o->controller,
                  "Inner controller: " + ControllerChoices() + " (default: the controller of --params; if given, it must match)")
      ->check(NonEmpty());
  sub->add_option("--params", o->params, "Parameter file, or a published set (qtune list)")->check(NonEmpty())->required();
  sub->add_option("--scenario", o->scenario, "s1, d1, d2, or a scenario file")->check(NonEmpty())->required();
  sub->add_option("--format", o->format, "table or json")->capture_default_str();
  sub->add_option("--trajectory", o->trajectory, "Write the sampled trajectory to this CSV file")->check(NonEmpty());
  sub->add_option("--output-interval", o->output_interval,
                  "Uniform time grid of --trajectory [s], e.g. 0.01 (default: every recorded sample)")
      ->check(RealNumber());
  sub->add_option("--plant", o->plant, "Plant parameter file (default: Table 2, data/plant/table2.json)")->check(NonEmpty());
  o->integrator.Register(sub);
  return [o] { return RunEvaluate(*o); };
}

}  // namespace qtune::cli
