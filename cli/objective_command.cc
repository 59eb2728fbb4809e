// qtune objective [--controller C] --params FILE|NAME [--objective NAME|FILE] [--scenario S] [--format table|json]
// An objective and its parts for one parameter set: by default J of Sec. 2.5.2 (docs/model.md section 5) on
// s1-tuning (20 s); the exact value an optimizer sees, computed without the tuning-box check so that published
// baselines can be scored (docs/objectives.md).
#include <cstdio>

#include "commands.h"
#include "common.h"
#include "qtune/problems/tuning.h"
#include "report.h"

namespace qtune::cli {
namespace {

struct ObjectiveOptions {
  std::string controller;
  std::string params;
  std::string objective = "j";
  std::string format = "table";
  std::string plant;
  std::string scenario;  // default: the objective's own (data/objective/j.json: s1-tuning)
};

int RunObjective(const ObjectiveOptions& o) {
  const Format format = ParseFormat(o.format);
  const sim::ParameterSet set = ParamsFor(o.controller, o.params);
  const problems::ObjectiveSpec spec = [&] {
    try {
      return problems::ResolveObjective(o.objective);
    } catch (const InvalidInput& e) {
      throw InvalidInput(fmt::format("--objective: {}", e.what()));
    }
  }();
  const sim::Scenario scenario = ScenarioFor(o.scenario.empty() ? spec.scenario : o.scenario);
  const problems::BoundObjective objective = [&] {
    try {
      return problems::BoundObjective(spec, scenario);
    } catch (const InvalidInput& e) {
      throw InvalidInput(fmt::format("--objective {} --scenario {}: {}", o.objective,
                                     o.scenario.empty() ? spec.scenario : o.scenario, e.what()));
    }
  }();
  const model::QuadrotorParams plant = PlantFor(o.plant);
  const opt::Evaluation e = objective.Evaluate(plant, set);
  const bool ok = e.status == opt::EvalStatus::kOk;
  auto part = [&](const std::string& key) {
    const auto v = key.size() <= opt::Metrics::kMaxNameLength ? e.metrics.Find(key) : std::nullopt;
    return v ? Number(*v) : json(nullptr);
  };
  // The value as `total` and its parts: J's four, or the value of each metric of a weighted sum.
  json parts = {{"total", ok ? Number(e.cost) : json(nullptr)}};
  if (spec.kind == problems::ObjectiveSpec::Kind::kJ) {
    for (const char* k : {"tracking", "overshoot_penalty", "settling_penalty", "rate_penalty"}) parts[k] = part(k);
  } else {
    for (const auto& t : spec.terms) parts[t.metric] = part(t.metric);
    for (const auto& p : spec.penalties) parts[p.metric] = part(p.metric);
  }
  if (spec.flip_margin) {
    parts["flip_margin"] = part("flip_margin");
    parts["margin_penalty"] = part("margin_penalty");
  }
  json doc = {{"controller", std::string(set.controller_name())},
              {"parameters", set.name},
              {"objective_name", spec.name},
              {"scenario", scenario.name},
              {"status", std::string(opt::EvalStatusName(e.status))},
              {"objective", parts},
              {"cost", Number(e.cost)}};
  if (format == Format::kJson) {
    fmt::print("{}\n", doc.dump(2));
  } else {
    fmt::print("objective {} ({}) of {} ({}) on {}: status {}\n", spec.name,
               spec.description.empty() ? "no description" : spec.description, set.name,
               doc["controller"].get<std::string>(), scenario.name, doc["status"].get<std::string>());
    for (const auto& [k, v] : doc["objective"].items()) fmt::print("  {:<28} {:>12}\n", k, Cell(v, 8));
    if (!ok) fmt::print("  cost seen by an optimizer (failure penalty): {}\n", Cell(doc["cost"], 8));
  }
  if (!ok) fmt::print(stderr, "qtune: the evaluation ended with status {}\n", doc["status"].get<std::string>());
  return ok ? 0 : 1;
}

}  // namespace

Run SetupObjective(CLI::App& app) {
  auto o = std::make_shared<ObjectiveOptions>();
  CLI::App* sub = app.add_subcommand("objective", "A tuning objective (J by default) and its parts for one parameter set");
  sub->add_option("--controller", o->controller,
                  "Inner controller (qtune list; default: the controller of --params; if given, it must match)")
      ->check(NonEmpty());
  sub->add_option("--objective", o->objective, "A shipped objective (qtune list) or an objective file")
      ->capture_default_str()
      ->check(NonEmpty());
  sub->add_option("--params", o->params, "Parameter file, or a published set (qtune list)")->check(NonEmpty())->required();
  sub->add_option("--scenario", o->scenario, "Scenario (default: the objective's own, s1-tuning for j)")->check(NonEmpty());
  sub->add_option("--plant", o->plant, "Plant parameter file (default: Table 2)")->check(NonEmpty());
  sub->add_option("--format", o->format, "table or json")->capture_default_str();
  return [o] { return RunObjective(*o); };
}

}  // namespace qtune::cli
