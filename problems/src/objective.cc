#include "qtune/problems/objective.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>

#include "qtune/core/error.h"
#include "qtune/core/text.h"
#include "qtune/io/data.h"
#include "qtune/json/reader.h"
#include "qtune/sim/envelope.h"

namespace qtune::problems {

void ObjectiveWeights::Validate() const {
  for (int i = 0; i < 3; ++i) {
    RequireNonNegative(w_position[i], "objective weight w_position");
    RequireNonNegative(w_attitude[i], "objective weight w_attitude");
  }
  RequireNonNegative(lambda_iae, "objective weight lambda_iae");
  RequireNonNegative(lambda_overshoot, "objective weight lambda_overshoot");
  RequireNonNegative(lambda_settling, "objective weight lambda_settling");
  RequireNonNegative(lambda_rate, "objective weight lambda_rate");
  RequireNonNegative(overshoot_bar, "objective overshoot_bar_pct");
  RequireNonNegative(settling_bar, "objective settling_bar_s");
}

ObjectiveParts Objective(const sim::StepObjectiveTerms& e, const ObjectiveWeights& w, double horizon) {
  ObjectiveParts j;
  for (int i = 0; i < 3; ++i) {
    j.tracking += w.w_position[i] * (e.itae[i] + w.lambda_iae * e.iae[i]);
    j.tracking += w.w_attitude[i] * (e.itae[3 + i] + w.lambda_iae * e.iae[3 + i]);
  }
  // R(p) over x, y, z and psi: roll and pitch have no overshoot (docs/model.md section 5); non-settling: 2 T_f.
  for (int k = 0; k < 4; ++k) {
    j.overshoot_penalty += std::max(0.0, e.overshoot_pct[k] - w.overshoot_bar);
    j.settling_penalty += std::max(0.0, e.settling_time[k].value_or(2.0 * horizon) - w.settling_bar);
  }
  j.overshoot_penalty *= w.lambda_overshoot;
  j.settling_penalty *= w.lambda_settling;
  j.rate_penalty = w.lambda_rate * e.omega_rms;
  j.total = j.tracking + j.overshoot_penalty + j.settling_penalty + j.rate_penalty;
  return j;
}

ObjectiveParts Objective(const sim::StepEvaluation& e, const ObjectiveWeights& w, double horizon) {
  return Objective(sim::StepObjectiveTermsOf(e), w, horizon);
}

// ---- The metrics an objective reads: the rows of the reported-metric table (qtune/sim/metric_table.h).
namespace {

std::string_view KindName(sim::MetricsKind kind) {
  switch (kind) {
    case sim::MetricsKind::kStep: return "step";
    case sim::MetricsKind::kTracking: return "tracking";
    case sim::MetricsKind::kSweep: return "sweep";
  }
  return "unknown";
}

const sim::ReportedMetric* FindMetric(const std::string& name, const sim::Scenario& scenario,
                                      std::string_view objective) {
  if (const sim::ReportedMetric* m = sim::FindReportedMetric(name, scenario.metrics)) {
    if (m->not_for_objectives)
      throw InvalidInput(fmt::format("objective {}: metric '{}' is not for objectives on {} scenarios: {}",
                                     objective, name, KindName(scenario.metrics), m->not_for_objectives));
    return m;
  }
  throw InvalidInput(fmt::format("objective {}: scenario {} ({}) reports no metric '{}' (it reports {})", objective,
                                 scenario.name, KindName(scenario.metrics), Printable(name),
                                 fmt::join(MetricNames(scenario.metrics), ", ")));
}

}  // namespace

std::vector<std::string> MetricNames(sim::MetricsKind kind) {
  std::vector<std::string> names;
  for (const sim::ReportedMetric& m : sim::ReportedMetrics()) {
    if (m.kind == kind && !m.not_for_objectives) names.push_back(m.path);
  }
  return names;
}

namespace {
sim::CappedMarginOptions MarginOptions(const FlipMarginPenalty& f) {
  sim::CappedMarginOptions o;
  o.azimuth_step_deg = f.azimuth_step_deg;
  o.cap = f.s_target;
  o.rel_tol = f.rel_tol;
  return o;
}
}  // namespace

void ObjectiveSpec::Validate() const {
  Require(!name.empty(), "objective", "needs a name");
  RequirePositive(failure_penalty, fmt::format("objective {}: failure_penalty", name));
  if (flip_margin) {
    const FlipMarginPenalty& f = *flip_margin;
    const std::string what = fmt::format("objective {}: flip_margin", name);
    RequirePositive(f.s_target, what + ".s_target");
    RequireNonNegative(f.lambda, what + ".lambda_margin");
    try {
      MarginOptions(f).Validate();
    } catch (const InvalidInput& e) {
      throw InvalidInput(fmt::format("{}: {}", what, e.what()));
    }
  }
  if (kind == Kind::kJ) {
    try {
      weights.Validate();
    } catch (const InvalidInput& e) {
      throw InvalidInput(fmt::format("objective {}: {}", name, e.what()));
    }
    Require(terms.empty() && penalties.empty(), fmt::format("objective {}", name),
            "kind j takes no terms or penalties");
    return;
  }
  Require(!terms.empty() || !penalties.empty(), fmt::format("objective {}", name), "needs a term or a penalty");
  // Each term's and penalty's metric, the simulation's steps and rhs_calls, H-infinity's gamma and a flip
  // margin's three values must fit in one evaluation's opt::Metrics (kCapacity 16).
  const std::size_t max_parts = flip_margin ? 10 : 12;
  RequireFormat(terms.size() + penalties.size() <= max_parts, fmt::format("objective {}", name),
                "at most {} terms and penalties in all{}, got {}", max_parts,
                flip_margin ? " with a flip_margin (12 without)" : "", terms.size() + penalties.size());
  for (const auto& t : terms) {
    RequireNonNegative(t.weight, fmt::format("objective {}: weight of term '{}'", name, t.metric));
    if (t.undefined) RequireFinite(*t.undefined, fmt::format("objective {}: 'undefined' of term '{}'", name, t.metric));
  }
  for (const auto& p : penalties) {
    RequireNonNegative(p.weight, fmt::format("objective {}: weight of penalty '{}'", name, p.metric));
    RequireFinite(p.threshold, fmt::format("objective {}: threshold of penalty '{}'", name, p.metric));
    if (p.undefined)
      RequireFinite(*p.undefined, fmt::format("objective {}: 'undefined' of penalty '{}'", name, p.metric));
  }
}

// ---- Files.

std::string ObjectiveDefinition(const ObjectiveSpec& s) {
  using nlohmann::json;
  json j;
  j["kind"] = s.kind == ObjectiveSpec::Kind::kJ ? "j" : "weighted_sum";
  j["name"] = s.name;
  if (!s.description.empty()) j["description"] = s.description;
  j["scenario"] = s.scenario;
  j["failure_penalty"] = s.failure_penalty;
  if (s.kind == ObjectiveSpec::Kind::kJ) {
    const ObjectiveWeights& w = s.weights;
    j["w_position"] = {w.w_position[0], w.w_position[1], w.w_position[2]};
    j["w_attitude"] = {w.w_attitude[0], w.w_attitude[1], w.w_attitude[2]};
    j["lambda_iae"] = w.lambda_iae;
    j["lambda_overshoot"] = w.lambda_overshoot;
    j["lambda_settling"] = w.lambda_settling;
    j["lambda_rate"] = w.lambda_rate;
    j["overshoot_bar_pct"] = w.overshoot_bar;
    j["settling_bar_s"] = w.settling_bar;
  } else {
    json terms = json::array(), penalties = json::array();
    for (const MetricTerm& t : s.terms) {
      json e = {{"metric", t.metric}, {"weight", t.weight}};
      if (t.undefined) e["undefined"] = *t.undefined;
      terms.push_back(e);
    }
    for (const MetricPenalty& p : s.penalties) {
      json e = {{"metric", p.metric},
                {"weight", p.weight},
                {p.side == MetricPenalty::Side::kAbove ? "above" : "below", p.threshold}};
      if (p.undefined) e["undefined"] = *p.undefined;
      penalties.push_back(e);
    }
    if (!terms.empty()) j["terms"] = terms;
    if (!penalties.empty()) j["penalties"] = penalties;
  }
  if (s.flip_margin) {
    const FlipMarginPenalty& f = *s.flip_margin;
    j["flip_margin"] = {{"s_target", f.s_target},
                        {"lambda_margin", f.lambda},
                        {"scenario", f.scenario},
                        {"azimuth_step_deg", f.azimuth_step_deg},
                        {"rel_tol", f.rel_tol}};
  }
  return j.dump();  // keys sorted, numbers to the last bit (nlohmann's shortest round-trip form)
}

std::string ObjectiveUnit(const ObjectiveSpec& s, sim::MetricsKind kind) {
  if (s.kind == ObjectiveSpec::Kind::kJ || s.flip_margin)
    return "";  // J and the margin penalty are dimensionless
  std::set<std::string> units;
  auto unit_of = [&](const std::string& metric) {
    const sim::ReportedMetric* m = sim::FindReportedMetric(metric, kind);
    units.insert(m ? m->unit : std::string());
  };
  for (const MetricTerm& t : s.terms) unit_of(t.metric);
  for (const MetricPenalty& p : s.penalties) unit_of(p.metric);
  return units.size() == 1 ? *units.begin() : std::string();  // mixed: the weights carry the units
}

ObjectiveSpec LoadObjective(const std::string& file) {
  // The one strict reader (qtune/json/reader.h): a duplicated key is an error, messages name the JSON path.
  const json::Json doc = json::ReadFile(file);
  const json::Value j(doc, file);
  j.RequireObject();
  ObjectiveSpec s;
  const std::string kind = j.String("kind");
  if (kind == "j") {
    j.OnlyKeys({"kind", "name", "description", "source", "notes", "scenario", "w_position", "w_attitude",
                "lambda_iae", "lambda_overshoot", "lambda_settling", "lambda_rate", "overshoot_bar_pct",
                "settling_bar_s", "failure_penalty", "flip_margin"});
    s.kind = ObjectiveSpec::Kind::kJ;
    s.weights.w_position = j.Vector3("w_position");
    s.weights.w_attitude = j.Vector3("w_attitude");
    s.weights.lambda_iae = j.Number("lambda_iae");
    s.weights.lambda_overshoot = j.Number("lambda_overshoot");
    s.weights.lambda_settling = j.Number("lambda_settling");
    s.weights.lambda_rate = j.Number("lambda_rate");
    s.weights.overshoot_bar = j.Number("overshoot_bar_pct");
    s.weights.settling_bar = j.Number("settling_bar_s");
  } else if (kind == "weighted_sum") {
    j.OnlyKeys({"kind", "name", "description", "source", "notes", "scenario", "terms", "penalties",
                "failure_penalty", "flip_margin"});
    s.kind = ObjectiveSpec::Kind::kWeightedSum;
    for (const char* list_key : {"terms", "penalties"}) {
      if (!j.Contains(list_key)) continue;
      const json::Value list = j.At(list_key);
      if (!list.IsArray()) list.Fail("must be an array of objects");
      for (std::size_t i = 0; i < list.raw().size(); ++i) {
        const json::Value e = list.Element(i);
        if (!e.IsObject()) e.Fail("must be an object");
        if (std::string_view(list_key) == "terms") {
          e.OnlyKeys({"metric", "weight", "undefined"});
          s.terms.push_back({e.String("metric"), e.Number("weight"),
                             e.Contains("undefined") ? std::optional(e.Number("undefined")) : std::nullopt});
        } else {
          e.OnlyKeys({"metric", "above", "below", "weight", "undefined"});
          MetricPenalty p;
          p.metric = e.String("metric");
          if (e.Contains("above") == e.Contains("below")) e.Fail("give exactly one of 'above' or 'below'");
          p.side = e.Contains("above") ? MetricPenalty::Side::kAbove : MetricPenalty::Side::kBelow;
          p.threshold = e.Number(e.Contains("above") ? "above" : "below");
          p.weight = e.Number("weight");
          if (e.Contains("undefined")) p.undefined = e.Number("undefined");
          s.penalties.push_back(std::move(p));
        }
      }
    }
  } else {
    j.At("kind").Fail(fmt::format("must be \"j\" or \"weighted_sum\", got '{}'", Printable(kind)));
  }
  if (j.Contains("flip_margin")) {
    const json::Value f = j.At("flip_margin");
    if (!f.IsObject()) f.Fail("must be an object");
    f.OnlyKeys({"s_target", "lambda_margin", "scenario", "azimuth_step_deg", "rel_tol"});
    FlipMarginPenalty p;
    p.s_target = f.Number("s_target");
    p.lambda = f.Number("lambda_margin");
    p.scenario = f.String("scenario");
    p.azimuth_step_deg = f.Number("azimuth_step_deg");
    p.rel_tol = f.Number("rel_tol");
    s.flip_margin = p;
  }
  s.name = j.Contains("name") ? j.String("name") : std::filesystem::path(file).stem().string();
  if (j.Contains("description")) s.description = j.String("description");
  s.failure_penalty = j.Number("failure_penalty");
  s.scenario = j.String("scenario");
  const auto shipped = io::ShippedScenarioNames();
  if (std::find(shipped.begin(), shipped.end(), s.scenario) == shipped.end())
    j.At("scenario").Fail(fmt::format("names no shipped scenario: '{}' (expected {})", Printable(s.scenario),
                                      fmt::join(shipped, ", ")));
  try {
    s.Validate();
    // The metrics exist for the scenario the file names (a tuning run may bind it to another of the same kind).
    BoundObjective(s, io::ShippedScenario(s.scenario));
  } catch (const InvalidInput& e) {
    throw InvalidInput(fmt::format("{}: {}", file, e.what()));
  }
  return s;
}

std::vector<std::string> ShippedObjectiveNames() { return io::ShippedNames("objective"); }

ObjectiveSpec ResolveObjective(std::string_view name_or_file) {
  return LoadObjective(io::ResolveDataFile(name_or_file, "objective", "objective").path.string());
}

ObjectiveSpec DefaultObjective() { return ResolveObjective("j"); }

// ---- Evaluation.
BoundObjective::BoundObjective(ObjectiveSpec spec, sim::Scenario scenario)
    : spec_(std::move(spec)), scenario_(std::move(scenario)) {
  spec_.Validate();
  scenario_.Validate();
  if (spec_.flip_margin) {
    sim::Scenario margin = io::ResolveScenario(spec_.flip_margin->scenario);
    RequireFormat(margin.metrics == sim::MetricsKind::kSweep, fmt::format("objective {}: flip_margin.scenario", spec_.name),
                  "must be a sweep scenario (d3), got {} ({})", margin.name, KindName(margin.metrics));
    margin_scenario_ = std::move(margin);
  }
  if (spec_.kind == ObjectiveSpec::Kind::kJ) {
    RequireFormat(scenario_.metrics == sim::MetricsKind::kStep, fmt::format("objective {}", spec_.name),
                  "J is defined on step scenarios (s1-tuning, s1, d1), not on {} ({})", scenario_.name,
                  KindName(scenario_.metrics));
    return;
  }
  for (const auto& t : spec_.terms) term_metrics_.push_back(FindMetric(t.metric, scenario_, spec_.name));
  for (const auto& p : spec_.penalties) penalty_metrics_.push_back(FindMetric(p.metric, scenario_, spec_.name));
}

namespace {

// The simulation's diagnostics and status, common to every objective. nullopt: the candidate is fine so far.
std::optional<opt::EvalStatus> FailureOf(const sim::SynthesisInfo& synthesis, const sim::SimulationInfo& sim,
                                         opt::Evaluation* out) {
  if (synthesis.performed && !synthesis.ok) return opt::EvalStatus::kSynthesisFailed;
  if (synthesis.performed && std::isfinite(synthesis.gamma)) out->metrics.Set("gamma", synthesis.gamma);
  out->metrics.Set("steps", double(sim.stats.steps));
  out->metrics.Set("rhs_calls", double(sim.stats.rhs_calls));
  // `ran` first: SimulationInfo's status is meaningful only for a run that happened.
  if (!sim.ran || sim.status != ode::Status::kReachedEnd) return opt::EvalStatus::kSimulationFailed;
  return std::nullopt;
}

}  // namespace

opt::Evaluation BoundObjective::Evaluate(const model::QuadrotorParams& plant, const sim::ParameterSet& set,
                                         sim::Trajectory* scratch, double prune_above) const {
  // A pruned J is below J + the margin penalty too (the penalty is >= 0): the envelope is skipped with it.
  opt::Evaluation out = EvaluateBase(plant, set, scratch, prune_above);
  if (!spec_.flip_margin || out.status != opt::EvalStatus::kOk) return out;
  // The margin capped at s_target, on this thread (the Evaluator parallelizes over candidates): the penalty
  // depends on nothing else, and the capped search simulates once per azimuth that cannot lower it.
  const FlipMarginPenalty& f = *spec_.flip_margin;
  const sim::AzimuthSimulator simulator(plant, set, *margin_scenario_);
  if (!simulator.ok()) {  // cannot happen after J's own synthesis succeeded; a status all the same
    out.status = opt::EvalStatus::kSynthesisFailed;
    out.cost = spec_.failure_penalty;
    return out;
  }
  const double j = out.cost;
  auto penalty_at = [&](double margin) { return f.lambda * std::max(0.0, f.s_target - margin); };
  auto cost_with = [&](double margin) { return j + penalty_at(margin); };
  sim::Trajectory own;  // only without the caller's scratch (J itself records nothing into it)
  // Exact pruning: the margin found so far is an upper bound of the final one, so cost_with(it) is a lower bound
  // of the final cost; no failure can follow (the synthesis succeeded, a failed D3 run is a class, not a failure).
  const sim::CappedMargin margin = sim::CappedFlipMargin(
      simulator, MarginOptions(f), scratch ? scratch : &own, [&](double m) { return cost_with(m) > prune_above; });
  out.cost = cost_with(margin.margin);
  out.metrics.Set("flip_margin", margin.margin);
  out.metrics.Set("margin_penalty", penalty_at(margin.margin));
  out.metrics.Set("margin_simulations", double(margin.simulations));
  // The evaluation's RHS calls are J's and the margin search's (opt::SolveResult::rhs_calls sums them).
  out.metrics.Set("rhs_calls", out.metrics.Find("rhs_calls").value_or(0.0) + margin.rhs_calls);
  if (margin.stopped) out.status = opt::EvalStatus::kPruned;
  return out;
}

namespace {
// Stops a J run once J of the lower bounds of its terms exceeds the threshold (step_objective.h): J is
// non-decreasing in every term, its weights being non-negative (ObjectiveWeights::Validate).
class JAbove final : public sim::StepObjectiveStop {
 public:
  JAbove(const ObjectiveWeights& weights, double horizon, double threshold)
      : weights_(weights), horizon_(horizon), threshold_(threshold) {}
  bool ShouldStop(const sim::StepObjectiveTerms& bounds) const override {
    return Objective(bounds, weights_, horizon_).total > threshold_;
  }

 private:
  const ObjectiveWeights& weights_;
  double horizon_, threshold_;
};
}  // namespace

opt::Evaluation BoundObjective::EvaluateBase(const model::QuadrotorParams& plant, const sim::ParameterSet& set,
                                             sim::Trajectory* scratch, double prune_above) const {
  opt::Evaluation out;
  out.cost = spec_.failure_penalty;
  auto fail = [&](opt::EvalStatus status) {
    out.status = status;
    out.cost = spec_.failure_penalty;
    return out;
  };
  if (spec_.kind == ObjectiveSpec::Kind::kJ) {
    // On the fly: no trajectory, no controller outputs at the samples (qtune/sim/step_objective.h).
    const JAbove stop(spec_.weights, scenario_.horizon, prune_above);
    // A run that would fail costs the failure penalty whatever its J so far: pruning is exact only while that
    // penalty cannot be below the threshold either.
    const bool prune = std::isfinite(prune_above) && prune_above <= spec_.failure_penalty;
    const sim::StepObjectiveTerms e =
        sim::EvaluateStepObjective(plant, set.Of(), set.values, scenario_, prune ? &stop : nullptr);
    if (e.stopped) {
      FailureOf(e.synthesis, e.sim, &out);  // steps, rhs_calls, gamma
      const ObjectiveParts bound = Objective(e, spec_.weights, scenario_.horizon);
      out.status = opt::EvalStatus::kPruned;
      out.cost = bound.total;  // a lower bound of J, > prune_above
      return out;
    }
    if (const auto failed = FailureOf(e.synthesis, e.sim, &out)) return fail(*failed);
    const ObjectiveParts j = Objective(e, spec_.weights, scenario_.horizon);
    if (!std::isfinite(j.total)) return fail(opt::EvalStatus::kSimulationFailed);
    out.cost = j.total;
    out.metrics.Set("tracking", j.tracking);
    out.metrics.Set("overshoot_penalty", j.overshoot_penalty);
    out.metrics.Set("settling_penalty", j.settling_penalty);
    out.metrics.Set("rate_penalty", j.rate_penalty);
    return out;
  }

  // Weighted sum: run the scenario, then read each metric through its accessor.
  std::optional<sim::StepEvaluation> step;
  std::optional<sim::TrackingEvaluation> tracking;
  std::optional<sim::SweepEvaluation> sweep;
  switch (scenario_.metrics) {
    case sim::MetricsKind::kStep: {
      step = sim::EvaluateStep(plant, set, scenario_, scratch);
      if (const auto failed = FailureOf(step->synthesis, step->sim, &out)) return fail(*failed);
      break;
    }
    case sim::MetricsKind::kTracking: {
      tracking = sim::EvaluateTracking(plant, set, scenario_, scratch);
      if (const auto failed = FailureOf(tracking->synthesis, tracking->sim, &out)) return fail(*failed);
      break;
    }
    case sim::MetricsKind::kSweep: {
      sim::SweepOptions options;
      options.workspace = scratch;
      sweep = sim::EvaluateSweep(plant, set, scenario_, options);
      if (sweep->synthesis.performed && !sweep->synthesis.ok) return fail(opt::EvalStatus::kSynthesisFailed);
      double steps = 0.0, rhs = 0.0;
      for (const auto& s : sweep->sims) {
        steps += double(s.stats.steps);
        rhs += double(s.stats.rhs_calls);
      }
      out.metrics.Set("steps", steps);
      out.metrics.Set("rhs_calls", rhs);
      // A terminal event (flip, rate limit) is a legitimate D3 outcome; a numerical failure is not.
      for (const auto& a : sweep->azimuths) {
        if (a.cls == sim::D3Class::kInvalid) return fail(opt::EvalStatus::kSimulationFailed);
      }
      break;
    }
  }
  auto read = [&](const sim::ReportedMetric* a) -> std::optional<double> {
    if (step) return a->step(*step);
    if (tracking) return a->tracking(*tracking);
    return a->sweep(*sweep);
  };
  double total = 0.0;
  for (std::size_t i = 0; i < spec_.terms.size(); ++i) {
    const auto v = read(term_metrics_[i]);
    const auto value = v ? v : spec_.terms[i].undefined;
    if (!value) return fail(opt::EvalStatus::kMetricUndefined);
    total += spec_.terms[i].weight * *value;
    if (out.metrics.size() < opt::Metrics::kCapacity - 2 && spec_.terms[i].metric.size() <= opt::Metrics::kMaxNameLength)
      out.metrics.Set(spec_.terms[i].metric, *value);
  }
  for (std::size_t i = 0; i < spec_.penalties.size(); ++i) {
    const MetricPenalty& p = spec_.penalties[i];
    const auto v = read(penalty_metrics_[i]);
    const auto value = v ? v : p.undefined;
    if (!value) return fail(opt::EvalStatus::kMetricUndefined);
    const double excess = p.side == MetricPenalty::Side::kAbove ? *value - p.threshold : p.threshold - *value;
    total += p.weight * std::max(0.0, excess);
    if (out.metrics.size() < opt::Metrics::kCapacity - 2 && p.metric.size() <= opt::Metrics::kMaxNameLength)
      out.metrics.Set(p.metric, *value);
  }
  if (!std::isfinite(total)) return fail(opt::EvalStatus::kSimulationFailed);
  out.cost = total;
  return out;
}

opt::Evaluation EvaluateObjective(const model::QuadrotorParams& plant, const sim::ParameterSet& set,
                                  const sim::Scenario& scenario, const ObjectiveWeights& weights,
                                  double failure_penalty) {
  ObjectiveSpec spec;
  spec.weights = weights;
  spec.failure_penalty = failure_penalty;
  spec.scenario = scenario.name;
  return BoundObjective(std::move(spec), scenario).Evaluate(plant, set);
}

}  // namespace qtune::problems
