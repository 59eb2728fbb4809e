#include "qtune/problems/tuning.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <system_error>

#include <nlohmann/json.hpp>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "qtune/core/error.h"
#include "qtune/core/text.h"
#include "qtune/io/data.h"
#include "qtune/json/reader.h"
#include "qtune/problems/test_functions.h"

namespace qtune::problems {

opt::Bounds TuningBounds(const sim::Controller& controller) {
  const auto& params = controller.Info().parameters;
  opt::Bounds out;
  out.lower.resize(static_cast<Eigen::Index>(params.size()));
  out.upper.resize(static_cast<Eigen::Index>(params.size()));
  for (std::size_t i = 0; i < params.size(); ++i) {
    out.lower[static_cast<Eigen::Index>(i)] = params[i].lower;
    out.upper[static_cast<Eigen::Index>(i)] = params[i].upper;
  }
  return out;
}

TuningProblem::TuningProblem(const sim::Controller& controller, const model::QuadrotorParams& plant,
                             BoundObjective objective)
    : controller_(&controller), plant_(plant), objective_(std::move(objective)), bounds_(TuningBounds(controller)) {
  plant_.Validate();
  bounds_.Validate(controller.Info().family);
}

namespace {
BoundObjective JObjective(const sim::Scenario& scenario, const ObjectiveWeights& weights, double failure_penalty) {
  ObjectiveSpec spec;
  spec.weights = weights;
  spec.failure_penalty = failure_penalty;
  spec.scenario = scenario.name;
  return BoundObjective(std::move(spec), scenario);
}
}  // namespace

TuningProblem::TuningProblem(const sim::Controller& controller, const model::QuadrotorParams& plant,
                             const sim::Scenario& scenario, const ObjectiveWeights& weights, double failure_penalty)
    : TuningProblem(controller, plant, JObjective(scenario, weights, failure_penalty)) {}

std::string TuningProblem::Name() const {
  const ObjectiveSpec& spec = objective_.spec();
  const std::string& family = controller_->Info().family;
  const bool own_scenario = objective_.scenario().name == spec.scenario;
  if (spec.name == "j" && own_scenario) return family;
  return own_scenario ? fmt::format("{}:{}", family, spec.name)
                      : fmt::format("{}:{}@{}", family, spec.name, objective_.scenario().name);
}

std::vector<std::string> TuningProblem::ParameterNames() const { return sim::ParameterNames(*controller_); }

std::string TuningProblem::CostUnit() const {
  return ObjectiveUnit(objective_.spec(), objective_.scenario().metrics);
}

std::string TuningProblem::Definition() const {
  const nlohmann::json j = {{"controller", controller_->Info().name},
                            {"objective", nlohmann::json::parse(ObjectiveDefinition(objective_.spec()))},
                            {"scenario", objective_.scenario().name}};
  return j.dump();
}

sim::ParameterSet TuningProblem::ToParameterSet(const opt::Vector& x, std::string name) const {
  sim::ParameterSet set;
  set.controller = controller_;
  set.values.assign(x.data(), x.data() + x.size());
  set.name = std::move(name);
  controller_->Validate(set.values, set.name);
  return set;
}

namespace {
struct TuningWorkspace final : opt::Workspace {
  sim::ParameterSet set;
  sim::Trajectory trajectory;
};
}  // namespace

std::unique_ptr<opt::Workspace> TuningProblem::MakeWorkspace() const {
  auto w = std::make_unique<TuningWorkspace>();
  w->set.controller = controller_;
  w->set.name = "candidate";
  w->set.values.reserve(static_cast<std::size_t>(bounds_.size()));
  return w;
}

opt::Evaluation TuningProblem::DoEvaluate(const opt::Vector& x) const {
  const auto workspace = MakeWorkspace();
  return DoEvaluateIn(x, *workspace, std::numeric_limits<double>::infinity());
}

opt::Evaluation TuningProblem::DoEvaluateIn(const opt::Vector& x, opt::Workspace& workspace,
                                            double prune_above) const {
  if (!bounds_.Contains(x)) {
    // Solvers project onto the box; a point outside it is not part of the problem.
    opt::Evaluation out;
    out.cost = FailurePenalty();
    out.status = opt::EvalStatus::kInvalidPoint;
    return out;
  }
  // The values are validated where the cascade is built (Controller::SimulateCascade), once.
  auto& w = static_cast<TuningWorkspace&>(workspace);
  w.set.values.assign(x.data(), x.data() + x.size());
  return objective_.Evaluate(plant_, w.set, &w.trajectory, prune_above);
}

ObjectiveSettings DefaultObjectiveSettings() {
  const ObjectiveSpec spec = DefaultObjective();
  if (spec.kind != ObjectiveSpec::Kind::kJ)
    throw InvalidInput(fmt::format("{}: the default objective must be of kind \"j\"",
                                   (io::DataDir() / "objective" / "j.json").string()));
  return {spec.weights, spec.scenario, spec.failure_penalty};
}

std::unique_ptr<TuningProblem> MakeTuningProblem(std::string_view controller, std::string_view objective,
                                                 std::string_view scenario) {
  const sim::Controller& c = sim::FindController(controller);
  ObjectiveSpec spec = ResolveObjective(objective.empty() ? "j" : objective);
  sim::Scenario s = io::ResolveScenario(scenario.empty() ? std::string_view(spec.scenario) : scenario);
  return std::make_unique<TuningProblem>(c, io::DefaultPlantParams(), BoundObjective(std::move(spec), std::move(s)));
}

std::unique_ptr<opt::Problem> MakeProblem(std::string_view name) {
  // "C" or "C:OBJECTIVE[@SCENARIO]": a tuning family (the names a study spec uses).
  if (const auto colon = name.find(':'); colon != std::string_view::npos) {
    const std::string_view controller = name.substr(0, colon), rest = name.substr(colon + 1);
    const auto at = rest.rfind('@');
    const std::string_view objective = rest.substr(0, at), scenario = at == rest.npos ? "" : rest.substr(at + 1);
    if (!sim::LookupController(controller) || objective.empty() || (at != rest.npos && scenario.empty()))
      throw InvalidInput(fmt::format("problem '{}': expected CONTROLLER:OBJECTIVE[@SCENARIO] with a controller "
                                     "of {}", Printable(name), fmt::join(sim::ControllerNames(), ", ")));
    try {
      return MakeTuningProblem(controller, objective, scenario);
    } catch (const InvalidInput& e) {
      throw InvalidInput(fmt::format("problem '{}': {}", Printable(name), e.what()));
    }
  }
  if (sim::LookupController(name)) return MakeTuningProblem(name);
  const std::string s(name);
  const auto dash = s.rfind('-');
  std::string base = s;
  int dim = 2;
  if (dash != std::string::npos) {
    base = s.substr(0, dash);
    const std::string digits = s.substr(dash + 1);
    const bool numeric = !digits.empty() && std::all_of(digits.begin(), digits.end(),
                                                        [](char c) { return c >= '0' && c <= '9'; });
    if (!numeric) throw InvalidInput(fmt::format("unknown problem '{}' (expected {}, or "
                                                 "sphere|rosenbrock|rastrigin|ackley[-N])", Printable(name),
                                                 fmt::join(sim::ControllerNames(), ", ")));
    if (digits.size() > 3 || std::stoi(digits) < 1)
      throw InvalidInput(fmt::format("problem '{}': the dimension N must be in [1, 999]", Printable(name)));
    dim = std::stoi(digits);
  }
  TestFunction::Kind kind;
  try {
    kind = ParseTestFunction(base);
  } catch (const InvalidInput&) {
    throw InvalidInput(fmt::format("unknown problem '{}' (expected {}, or "
                                   "sphere|rosenbrock|rastrigin|ackley[-N])", Printable(name),
                                   fmt::join(sim::ControllerNames(), ", ")));
  }
  try {
    return std::make_unique<TestFunction>(kind, dim);  // e.g. rosenbrock needs N >= 2
  } catch (const InvalidInput& e) {
    throw InvalidInput(fmt::format("problem '{}': {}", name, e.what()));
  }
}

}  // namespace qtune::problems
