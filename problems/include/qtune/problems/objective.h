// Tuning objectives as data (docs/objectives.md). An objective turns one parameter set on one scenario into a
// cost: either the unified J of Sec. 2.5.2 (kind "j", data/objective/j.json, the default; step scenarios only),
// or a weighted sum of the metrics that `qtune evaluate` / `qtune sweep` report, plus one-sided penalties
// (kind "weighted_sum": data/objective/d2-rmse.json, d3-worst-tilt.json, ...). Metric names are the dotted paths
// of those commands' JSON output ("rmse", "channels.z.overshoot_pct", "summary.worst_tilt_deg"); MetricNames
// lists them per scenario kind.
//
// Outcomes: a candidate whose synthesis fails, whose simulation fails numerically (or, on D3, any of whose
// azimuth runs does), or for which a metric the objective uses is undefined (a response that never settles or
// never recovers, with no "undefined" substitute in the term) costs the objective's failure penalty with the
// matching opt::EvalStatus, never NaN and never an exception. Misuse (an unknown metric, J on a tracking
// scenario, a negative weight) throws qtune::InvalidInput when the BoundObjective is built, naming the input.
// Thread safety: a BoundObjective is immutable; Evaluate may run concurrently, each call with its own scratch
// trajectory or none. The free functions are reentrant (the loaders read data files).
// Units: costs are the objective's (J dimensionless, docs/model.md section 5.1; a weighted sum in its terms'
// units, e.g. "rmse" [m]); times in seconds, overshoots in percent, angles in degrees where a name says _deg.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/model/params.h"
#include "qtune/opt/problem.h"
#include "qtune/sim/controller.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/metric_table.h"
#include "qtune/sim/scenario.h"
#include "qtune/sim/step_objective.h"

namespace qtune::problems {

// The weights of J (Sec. 2.5.2; docs/model.md section 5):
//   J = sum_{i in x,y,z} wP_i (ITAE_i + lambda_A IAE_i) + sum_{j in phi,theta,psi} wA_j (ITAE_j + lambda_A IAE_j)
//       + lambda_os sum_k (Mp_k - Mp_bar)+ + lambda_ts sum_k (ts_k - ts_bar)+ + lambda_omega omega_RMS,
// k over x, y, z and psi, ITAE from the step, attitude errors against (0, 0, psi_d), non-settling t_s = 2 T_f.
// The defaults are the paper's printed weights (docs/model.md section 5.2), those of data/objective/j.json.
struct ObjectiveWeights {
  Eigen::Vector3d w_position{1.0, 1.0, 1.2};  // wP
  Eigen::Vector3d w_attitude{0.6, 0.6, 1.0};  // wA
  double lambda_iae = 0.5;                    // lambda_A
  double lambda_overshoot = 0.8;              // lambda_os
  double lambda_settling = 0.6;               // lambda_ts
  double lambda_rate = 0.05;                  // lambda_omega
  double overshoot_bar = 5.0;                 // Mp_bar [%]
  double settling_bar = 2.0;                  // ts_bar [s]
  // Every weight finite and >= 0 (J must be non-decreasing in each term for the exact early stop); the
  // message names it as the file does, e.g. "objective weight lambda_iae: must be non-negative, got -1" or
  // "objective overshoot_bar_pct: must be a finite number, got nan".
  void Validate() const;                      // throws qtune::InvalidInput naming the weight
};

// J and its parts (names: total, tracking, overshoot_penalty, settling_penalty, rate_penalty).
// total = tracking + overshoot_penalty + settling_penalty + rate_penalty, each already weighted (the lambdas
// applied); all dimensionless.
struct ObjectiveParts {
  double total = 0.0;
  double tracking = 0.0;
  double overshoot_penalty = 0.0;
  double settling_penalty = 0.0;
  double rate_penalty = 0.0;
};
// J of a successful step run over `horizon` T_f (Sec. 2.5.2), from its on-the-fly terms.
// horizon: T_f [s] (Scenario::horizon, 20 s on s1-tuning); a settling time that is undefined counts as
// 2 T_f. Pure arithmetic: no check of `w` (call ObjectiveWeights::Validate), never throws; NaN terms (a run
// that ended before the step) give a NaN total, which callers treat as a failed simulation. On the lower
// bounds of a stopped run (StepObjectiveTerms::stopped) it is a lower bound of the full run's J.
ObjectiveParts Objective(const sim::StepObjectiveTerms& terms, const ObjectiveWeights& w, double horizon);
// The same from a full evaluation (what `evaluate` reports); equal to the above for the same run.
// (To the last bit: the same functions in the same order, docs/architecture.md "J on the fly".)
ObjectiveParts Objective(const sim::StepEvaluation& e, const ObjectiveWeights& w, double horizon);

// weight * metric. `undefined`: the value used when the metric is undefined for a candidate (e.g. 2 T_f for a
// settling time, as J does); without it such a candidate fails with kMetricUndefined.
// The metric is a name of MetricNames(kind) for the bound scenario's kind (checked by BoundObjective); weight
// and `undefined` are finite (ObjectiveSpec::Validate).
struct MetricTerm {
  std::string metric;   // a dotted path, e.g. "channels.z.overshoot_pct"; in that metric's unit
  double weight = 1.0;  // >= 0
  std::optional<double> undefined;
};
// weight * max(0, metric - threshold) (kAbove) or weight * max(0, threshold - metric) (kBelow).
// A one-sided penalty; the file's "above" / "below" key gives side and threshold (in the metric's unit, finite).
// The metric and `undefined` as for MetricTerm.
struct MetricPenalty {
  enum class Side { kAbove, kBelow };
  std::string metric;
  Side side = Side::kAbove;
  double threshold = 0.0;
  double weight = 1.0;  // >= 0
  std::optional<double> undefined;
};

// A penalty on a too small flip margin (docs/objectives.md "Robust objectives"), added to either kind:
//   lambda * max(0, s_target - s_min),
// s_min the margin of a flip-robustness envelope (qtune/sim/envelope.h) of the candidate on `scenario` (a sweep
// scenario, whose disturbance is the unit of scale): azimuths every azimuth_step_deg, bisection to rel_tol, no
// monotonicity check. Only min(s_min, s_target) matters, so it is computed capped (sim::CappedFlipMargin) and
// reported so: a candidate with at least the target margin reports flip_margin = s_target.
// The grid is the one the margin is judged on: an optimizer raises the margin at the sampled azimuths and not
// between them (docs/objectives.md), hence the default of 15 degrees, the envelope's.
// A qtune addition (the paper has no robust objective). Margins are multiples of the scenario's D3 disturbance
// (dimensionless); the checks are ObjectiveSpec::Validate's, the sweep kind BoundObjective's.
struct FlipMarginPenalty {
  double s_target = 4.0;          // > 0, the margin wanted
  double lambda = 1.0;            // >= 0, cost per unit of margin missing
  std::string scenario = "d3";    // a sweep scenario: shipped name or file (io::ResolveScenario)
  double azimuth_step_deg = 15.0; // divides 360
  double rel_tol = 1e-2;          // in (0, 0.5)
};

// An objective as data: what an objective file holds (docs/objectives.md "Files"), unbound to a scenario.
// Plain data; BoundObjective takes a copy.
struct ObjectiveSpec {
  enum class Kind { kJ, kWeightedSum };
  std::string name = "j";  // e.g. "j", "d2-rmse": part of the tuning problem's name
  std::string description;
  std::string scenario = "s1-tuning";  // the shipped scenario it is meant for (the default of --scenario)
  Kind kind = Kind::kJ;
  ObjectiveWeights weights;              // kJ
  std::vector<MetricTerm>
      terms;  // kWeightedSum: at least one term or penalty, at most 12 in all (10 with a flip margin)
  std::vector<MetricPenalty> penalties;  // kWeightedSum
  double failure_penalty = 1e6;          // cost of a failed candidate, > 0
  std::optional<FlipMarginPenalty> flip_margin;  // either kind
  // Checks names, weights, counts and the failure penalty (not the metrics, which depend on the scenario).
  // Throws qtune::InvalidInput with "objective <name>" and the field: an empty name ("objective: needs a
  // name"), failure_penalty not finite and > 0, a flip-margin field out of range ("objective x:
  // flip_margin.s_target: must be positive, got 0"), invalid J weights, terms or penalties on kind j ("kind j
  // takes no terms or penalties"), a weighted sum without any or with more than 12, a negative or non-finite
  // weight, a non-finite threshold or `undefined`. Neither the scenario names nor the metric names are checked.
  void Validate() const;
};

// Objective files (docs/objectives.md). Strict: unknown or duplicated keys, a wrong type, a value out of range
// throw qtune::InvalidInput naming the file and the key.
// Also: a "scenario" that is not a shipped scenario name, an invalid spec (Validate) and a metric that the
// named scenario does not report (the file's spec is bound to that scenario once, to check); those messages
// are prefixed with the file. The name defaults to the file's stem.
ObjectiveSpec LoadObjective(const std::string& file);
// A shipped objective by name (data/objective/<name>.json) or a file (io::ResolveDataFile's rule, folder
// "objective"). Throws qtune::InvalidInput naming the shipped objectives for an unknown name.
ObjectiveSpec ResolveObjective(std::string_view name_or_file);
// The stems of the data directory's objective/*.json, sorted (e.g. "d2-rmse", "d3-worst-tilt", "j", "j-robust").
std::vector<std::string> ShippedObjectiveNames();
// Throws as ResolveObjective if the data directory has no valid j.json.
ObjectiveSpec DefaultObjective();  // data/objective/j.json

// An objective as one line of JSON in its file's form (docs/objectives.md; LoadObjective reads it back to the
// same spec), keys sorted and numbers exact: what a study stores as part of a problem's definition and
// `qtune optimize` writes into summary.json. "source" and "notes" of a file are not part of it.
std::string ObjectiveDefinition(const ObjectiveSpec& spec);
// The unit of the objective's cost on scenarios of `kind`: "" for J, for anything with a flip-margin penalty
// (dimensionless) and for a weighted sum of metrics of different units (the weights carry the units); else
// the one unit its terms and penalties share (the metric table's: d2-rmse is in "m").
std::string ObjectiveUnit(const ObjectiveSpec& spec, sim::MetricsKind kind);

// The metric names an objective may use on scenarios of `kind` (the rows of sim::ReportedMetrics() without a
// not_for_objectives reason), in the order evaluate/sweep report them.
std::vector<std::string> MetricNames(sim::MetricsKind kind);

// An objective bound to a scenario, its metric names resolved.
// It owns copies of the spec and the scenario (and of the flip-margin scenario, read once here), and holds
// pointers into the reported-metric table (sim::ReportedMetrics()), whose rows live as long as the program.
// Immutable after construction: Evaluate may run concurrently; copies are independent.
class BoundObjective {
 public:
  // Throws qtune::InvalidInput if the spec is not valid, J is asked of a non-step scenario, or a metric does not
  // exist for the scenario's kind (naming the known ones).
  // Also for an invalid scenario (Scenario::Validate), a metric that exists but is not for objectives (it says
  // why), and a flip-margin scenario that cannot be resolved or is not a sweep scenario. Reads that scenario's
  // file (io::ResolveScenario) when the spec has a flip margin.
  BoundObjective(ObjectiveSpec spec, sim::Scenario scenario);
  // The cost of one parameter set (any controller), as a tuning problem's Evaluate reports it: cost, status
  // and metrics (J's parts, or each term's metric value, and the simulation's "steps" and "rhs_calls"; with a
  // flip margin penalty also "flip_margin" (capped at s_target), "margin_penalty" and "margin_simulations").
  // `scratch` (optional, not owned): a trajectory the evaluation may record into, reused by the caller so
  // that repeated evaluations stop allocating. J records none; a weighted sum records its step or tracking
  // run, or each D3 azimuth, into it; a flip-margin search records each of its azimuth runs into it. It is
  // cleared before each run, and what it holds afterwards is scratch, not a result. Without one, each of
  // those runs records into a trajectory of the call's own, allocated and freed per evaluation: nothing is
  // kept per thread. One scratch serves one evaluation at a time (a worker's workspace:
  // qtune/problems/tuning.h). prune_above: see opt::Problem::Evaluate. Objectives of kind j (with or without
  // a flip-margin penalty) stop a run once a lower bound of J exceeds it (status kPruned, the bound as cost);
  // weighted sums ignore it. A flip margin penalty, of either kind, stops its search once J (or the sum) plus
  // the penalty of the margin found so far (an upper bound of the final margin) exceeds it: kPruned with that
  // lower bound of the cost. J prunes only when prune_above <= failure_penalty: a run that would have failed
  // costs that penalty, and the stop is exact only if the penalty cannot beat the threshold either. A pruned
  // J skips the margin search and reports the simulation's metrics only ("steps", "rhs_calls", H-infinity's
  // "gamma"). After a margin search, "rhs_calls" is J's (or the sum's) plus the search's. Outcomes are
  // statuses with failure_penalty as cost (see the top of this file; a D3 run that flips is a class, not a
  // failure, but a numerically invalid azimuth fails the candidate). Throws qtune::InvalidInput only for
  // misuse, e.g. a set without a controller or values its controller's Validate rejects. The box is not
  // checked here: it is the tuning problem's (TuningProblem); this evaluates any parameter set. A weighted
  // sum reports each term's or penalty's metric under its own name while fewer than 14 metrics are held
  // (names longer than opt::Metrics::kMaxNameLength are left out); the cost counts every term regardless. A
  // flip margin adds three metrics; ObjectiveSpec::Validate keeps the count within opt::Metrics's 16 (at most
  // 10 terms and penalties with a flip margin, 12 without).
  opt::Evaluation Evaluate(const model::QuadrotorParams& plant, const sim::ParameterSet& set,
                           sim::Trajectory* scratch = nullptr,
                           double prune_above = std::numeric_limits<double>::infinity()) const;
  const ObjectiveSpec& spec() const { return spec_; }
  const sim::Scenario& scenario() const { return scenario_; }

 private:
  opt::Evaluation EvaluateBase(const model::QuadrotorParams& plant, const sim::ParameterSet& set,
                               sim::Trajectory* scratch, double prune_above) const;
  ObjectiveSpec spec_;
  sim::Scenario scenario_;
  std::optional<sim::Scenario> margin_scenario_;
  std::vector<const sim::ReportedMetric*> term_metrics_, penalty_metrics_;  // rows of sim::ReportedMetrics()
};

// J of one parameter set on a step scenario, exactly as the default tuning problem computes it but without the
// box check (published baselines lie partly outside Table 3's bounds).
// Builds a BoundObjective per call (a one-off: `qtune objective`, tests), so it throws as that constructor
// does (a non-step scenario, invalid weights, failure_penalty not > 0) and as Evaluate does; no pruning, no
// scratch.
opt::Evaluation EvaluateObjective(const model::QuadrotorParams& plant, const sim::ParameterSet& set,
                                  const sim::Scenario& scenario, const ObjectiveWeights& weights = {},
                                  double failure_penalty = 1e6);

}  // namespace qtune::problems
