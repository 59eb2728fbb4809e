#include "qtune/sim/controller.h"

#include "qtune/sim/plant_samples.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "controllers/builtin.h"
#include "qtune/core/error.h"
#include "qtune/core/text.h"

namespace qtune::sim {

void Controller::Validate(std::span<const double> values, std::string_view origin) const {
  const auto& params = Info().parameters;
  if (values.size() != params.size())
    throw InvalidInput(fmt::format("{}: {} parameters needed for controller '{}', got {}", origin, params.size(),
                                   Info().name, values.size()));
  for (std::size_t i = 0; i < params.size(); ++i) {
    const double v = values[i];
    const ParameterSpec& p = params[i];
    if (!std::isfinite(v))
      throw InvalidInput(fmt::format("{}: parameter '{}' must be a finite number, got {}", origin, p.name, v));
    if (p.may_be_zero ? v < 0.0 : !(v > 0.0))
      throw InvalidInput(fmt::format("{}: parameter '{}' must be {}, got {}", origin, p.name,
                                     p.may_be_zero ? "non-negative" : "positive", v));
  }
  ValidateMore(values, origin);
}

void Controller::ValidateMore(std::span<const double>, std::string_view) const {}

HoverAnalysis Controller::AnalyzeAtHover(const model::QuadrotorParams&,
                                         std::span<const double> values) const {
  Validate(values, "parameter set");
  return {};
}

std::optional<SimulationInfo> Controller::SimulateCascadeSamples(const model::QuadrotorParams& plant,
                                                                 std::span<const double> values,
                                                                 const Scenario& scenario,
                                                                 PlantSampleObserver& observer,
                                                                 SynthesisInfo* synthesis) const {
  Trajectory trajectory;
  const auto sim = SimulateCascade(plant, values, scenario, &trajectory, synthesis);
  double plant12[12];
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    for (int k = 0; k < 12; ++k) plant12[k] = trajectory.x[k][i];
    observer.OnSample(trajectory.t[i], plant12);
  }
  return sim;
}

namespace {

// The registry: built with the shipped controllers on first use (thread-safe static initialisation), extended
// under the lock by RegisterController. Entries are never removed, so pointers to them stay valid.
struct Registry {
  std::mutex mutex;
  std::vector<std::unique_ptr<Controller>> entries;
};

void CheckInfo(const ControllerInfo& info, const std::vector<std::unique_ptr<Controller>>& existing) {
  const std::string who = info.name.empty() ? std::string("a controller") : fmt::format("controller '{}'", info.name);
  if (info.name.empty() || info.family.empty())
    throw InvalidInput(fmt::format("RegisterController: {} needs a name and a family", who));
  if (info.parameters.empty()) throw InvalidInput(fmt::format("RegisterController: {} has no parameters", who));
  if (info.paper_budget < 1) throw InvalidInput(fmt::format("RegisterController: {}: paper_budget must be >= 1", who));
  for (std::size_t i = 0; i < info.parameters.size(); ++i) {
    const ParameterSpec& p = info.parameters[i];
    if (p.name.empty()) throw InvalidInput(fmt::format("RegisterController: {}: parameter {} has no name", who, i));
    for (std::size_t k = 0; k < i; ++k) {
      if (info.parameters[k].name == p.name)
        throw InvalidInput(fmt::format("RegisterController: {}: parameter '{}' listed twice", who, p.name));
    }
    const double floor = p.may_be_zero ? 0.0 : std::nextafter(0.0, 1.0);
    if (!std::isfinite(p.lower) || !std::isfinite(p.upper) || !(p.lower < p.upper) || p.lower < floor)
      throw InvalidInput(fmt::format("RegisterController: {}: parameter '{}' needs finite bounds {} <= lower < upper, "
                                     "got [{}, {}]", who, p.name, p.may_be_zero ? "0" : "0 <", p.lower, p.upper));
  }
  for (const auto& c : existing) {
    if (c->Info().name == info.name || c->Info().family == info.family)
      throw InvalidInput(fmt::format("RegisterController: {} (family '{}') is already registered", who, info.family));
  }
}

Registry& TheRegistry() {
  static Registry* registry = [] {
    auto* r = new Registry;  // never destroyed: ParameterSets may outlive static destruction order
    for (auto& c : BuiltinControllers()) {
      CheckInfo(c->Info(), r->entries);
      r->entries.push_back(std::move(c));
    }
    return r;
  }();
  return *registry;
}

}  // namespace

const Controller* LookupController(std::string_view name) {
  Registry& r = TheRegistry();
  std::lock_guard lock(r.mutex);
  for (const auto& c : r.entries) {
    if (c->Info().name == name) return c.get();
  }
  return nullptr;
}

std::vector<const Controller*> Controllers() {
  Registry& r = TheRegistry();
  std::lock_guard lock(r.mutex);
  std::vector<const Controller*> out;
  for (const auto& c : r.entries) out.push_back(c.get());
  return out;
}

std::vector<std::string> ControllerNames() {
  std::vector<std::string> names;
  for (const Controller* c : Controllers()) names.push_back(c->Info().name);
  return names;
}

const Controller& FindController(std::string_view name) {
  if (const Controller* c = LookupController(name)) return *c;
  const auto names = ControllerNames();
  std::string expected;
  for (std::size_t i = 0; i < names.size(); ++i) {
    expected += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  }
  throw InvalidInput(fmt::format("unknown controller '{}' (expected {})", Printable(name), expected));
}

const Controller& RegisterController(std::unique_ptr<Controller> controller) {
  if (!controller) throw InvalidInput("RegisterController: null controller");
  Registry& r = TheRegistry();
  std::lock_guard lock(r.mutex);
  CheckInfo(controller->Info(), r.entries);
  r.entries.push_back(std::move(controller));
  return *r.entries.back();
}

std::vector<std::string> ParameterNames(const Controller& controller) {
  std::vector<std::string> names;
  for (const auto& p : controller.Info().parameters) names.push_back(p.name);
  return names;
}

const Controller& ParameterSet::Of() const {
  if (!controller) throw InvalidInput(fmt::format("parameter set '{}': has no controller", name));
  return *controller;
}

double ParameterSet::Get(std::string_view parameter) const {
  const auto& params = Of().Info().parameters;
  const auto it = std::find_if(params.begin(), params.end(), [&](const ParameterSpec& p) { return p.name == parameter; });
  if (it == params.end() || values.size() != params.size())
    throw InvalidInput(fmt::format("parameter set '{}': no parameter '{}'", name, Printable(parameter)));
  return values[static_cast<std::size_t>(it - params.begin())];
}

ParameterSet MakeParameterSet(const Controller& controller, std::span<const std::pair<std::string, double>> values,
                              std::string_view origin) {
  const auto& params = controller.Info().parameters;
  std::vector<double> ordered(params.size(), std::nan(""));
  std::vector<bool> seen(params.size(), false);
  for (const auto& entry : values) {  // not a structured binding: clang 14 (the fuzz build) cannot capture one
    const std::string& name = entry.first;
    const auto it = std::find_if(params.begin(), params.end(), [&](const ParameterSpec& p) { return p.name == name; });
    if (it == params.end())
      throw InvalidInput(fmt::format("{}: unknown parameter '{}' for controller '{}' (expected {})", origin,
                                     Printable(name), controller.Info().name,
                                     fmt::join(ParameterNames(controller), ", ")));
    const auto i = static_cast<std::size_t>(it - params.begin());
    if (seen[i]) throw InvalidInput(fmt::format("{}: parameter '{}' given twice", origin, Printable(name)));
    seen[i] = true;
    ordered[i] = entry.second;
  }
  for (std::size_t i = 0; i < params.size(); ++i) {
    if (!seen[i])
      throw InvalidInput(fmt::format("{}: missing parameter '{}' for controller '{}'", origin, params[i].name,
                                     controller.Info().name));
  }
  controller.Validate(ordered, origin);
  ParameterSet set;
  set.controller = &controller;
  set.values = std::move(ordered);
  set.name = std::string(origin);
  return set;
}

}  // namespace qtune::sim
