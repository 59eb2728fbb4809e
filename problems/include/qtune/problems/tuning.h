// The controller-tuning problems (Secs. 2.5.1-2.5.3): a problem is (controller family, objective, scenario) on a
// plant. Its decision vector is the controller's parameter vector (sim::ControllerInfo::parameters order), its
// box the controller's tuning bounds (Table 3 for the paper's four), its cost the objective's
// (qtune/problems/objective.h): by default J of Sec. 2.5.2 over S1 on the 20 s tuning horizon
// (data/scenarios/s1-tuning.json), as docs/model.md section 5 fixes it.
// A candidate whose simulation fails (non-finite state, step-size underflow, RHS-call cap), whose synthesis fails
// or whose needed metric is undefined costs FailurePenalty() (finite) with the matching status: never an
// exception, never infinity.
// Thread safety: a TuningProblem is immutable; Evaluate may run concurrently.
// (Concurrent calls need distinct workspaces, or none: the Evaluator gives each worker its own.)
// Allocation. The scratch is the workspace (MakeWorkspace: the candidate's parameter set and a trajectory;
// metrics are inline in opt::Metrics), not per-thread state. J on a step scenario: after one evaluation in a
// workspace (its buffers reach their capacity), Evaluate(x, workspace) allocates nothing for PID, SMC and SO3
// candidates, on whichever thread runs it; LQR and H-infinity candidates allocate only in the gain synthesis
// (Eigen dynamic matrices, LAPACKE workspaces: about 110 and 2,100 allocations, under 1 % of the evaluation's
// time), never in the simulation (tests/problems/tuning_test.cc). Weighted sums that record a step or tracking
// run record into the workspace's trajectory (d2-rmse, PID: no allocation once warm, on any thread, tested
// there). Weighted-sum objectives on D3 allocate per evaluation (the sweep's per-azimuth results: a handful of
// small blocks, their samples going into the workspace's trajectory).
// Evaluate(x) without a workspace makes a fresh one per call, so it allocates every time.
//
// Ownership: a TuningProblem owns its plant and objective (copies) and points to its controller, a registered
// sim::Controller, which lives until the program exits (qtune/sim/controller.h).
// Errors: construction throws qtune::InvalidInput for an invalid plant or tuning box; Evaluate's outcomes are
// statuses (above), its misuse opt::Problem's.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/sim/shipped_controllers.h"
#include "qtune/model/params.h"
#include "qtune/opt/problem.h"
#include "qtune/problems/objective.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/scenario.h"

namespace qtune::problems {

// The tuning box of a controller (ParameterSpec lower/upper: Table 3 for the paper's configurations), in
// parameter order.
// Each bound in its parameter's unit (docs/model.md section 5.2); not validated here (TuningProblem does).
opt::Bounds TuningBounds(const sim::Controller& controller);

// min over the controller's tuning box of the objective (Sec. 2.5.1): Dimension() = the controller's parameter
// count (8 for the paper's PID-PID, docs/model.md section 5.2), the decision vector in its parameter order.
class TuningProblem : public opt::Problem {
 public:
  // The family of `controller` tuned for `objective` (bound to its scenario) on `plant`.
  // `controller` must be registered (or otherwise outlive the problem): it is kept by pointer. Throws
  // qtune::InvalidInput for an invalid plant (QuadrotorParams::Validate) or box (named by the family).
  TuningProblem(const sim::Controller& controller, const model::QuadrotorParams& plant, BoundObjective objective);
  // J of Sec. 2.5.2 with these weights on a step scenario (the paper's problem on s1-tuning).
  // Also throws as BoundObjective's constructor: a non-step scenario, invalid weights, failure_penalty not > 0.
  TuningProblem(const sim::Controller& controller, const model::QuadrotorParams& plant, const sim::Scenario& scenario,
                const ObjectiveWeights& weights = {}, double failure_penalty = 1e6);
  // The family ("pid-pid") for J on its own scenario; "pid-pid:d2-rmse" for another objective on its own
  // scenario; "pid-pid:d2-rmse@d1" for an objective on another scenario than the one its file names.
  std::string Name() const override;
  opt::Bounds GetBounds() const override { return bounds_; }
  std::vector<std::string> ParameterNames() const override;
  int Dimension() const override { return bounds_.size(); }
  double FailurePenalty() const override { return objective_.spec().failure_penalty; }
  // The objective's unit on its scenario (ObjectiveUnit): "" for J, "m" for d2-rmse.
  std::string CostUnit() const override;
  // {"controller": ..., "objective": ObjectiveDefinition(...), "scenario": ...}, keys sorted. The plant is
  // not part of it (every problem MakeProblem builds is on Table 2's).
  std::string Definition() const override;
  const sim::Controller& controller() const { return *controller_; }
  const BoundObjective& objective() const { return objective_; }
  const model::QuadrotorParams& plant() const { return plant_; }
  // The parameter set of a decision vector (validated; throws qtune::InvalidInput naming `name`).
  // Controller::Validate: the count, finiteness and signs (any point of the box passes; outside it may too).
  // For turning a solver's point into a set of its own (a file, a re-evaluation); Evaluate does not call it.
  sim::ParameterSet ToParameterSet(const opt::Vector& x, std::string name) const;
  // One worker's scratch: the candidate's parameter set and a trajectory for objectives that record one (weighted
  // sums; J accumulates on the fly and records nothing). Both keep their capacity between evaluations.
  // Owned by the caller; only for this problem's Evaluate (it is downcast unchecked).
  std::unique_ptr<opt::Workspace> MakeWorkspace() const override;

 private:
  // A point outside the box is kInvalidPoint at FailurePenalty(), not simulated (solvers project onto the box);
  // otherwise the objective's Evaluate with the workspace's set and trajectory. DoEvaluate: a temporary one.
  opt::Evaluation DoEvaluate(const opt::Vector& x) const override;
  opt::Evaluation DoEvaluateIn(const opt::Vector& x, opt::Workspace& workspace, double prune_above) const override;
  const sim::Controller* controller_;
  model::QuadrotorParams plant_;
  BoundObjective objective_;
  opt::Bounds bounds_;
};

// The objective's settings of the paper's problem (data/objective/j.json): J's weights, the scenario, the
// failure penalty. Kept for callers of the J-only API; LoadObjective reads every kind.
struct ObjectiveSettings {
  ObjectiveWeights weights;
  std::string scenario = "s1-tuning";
  double failure_penalty = 1e6;
};
// Throws qtune::InvalidInput "<data dir>/objective/j.json: the default objective must be of kind "j"", or as
// DefaultObjective.
ObjectiveSettings DefaultObjectiveSettings();  // throws if j.json is not of kind "j"

// A tuning problem from its parts' names: a registered controller, an objective (shipped name or file; default
// "j") and a scenario (shipped name or file; default the objective's own), on the shipped plant.
// Empty `objective` or `scenario`: the default. Throws qtune::InvalidInput for an unknown controller ("unknown
// controller 'x' (expected pid, ...)"), objective or scenario, a file that does not read, or a pairing that does
// not bind (J on a tracking scenario, a metric the scenario does not report). Reads data files.
std::unique_ptr<TuningProblem> MakeTuningProblem(std::string_view controller, std::string_view objective = "j",
                                                 std::string_view scenario = "");

// A problem by name: a registered controller (pid, lqr, hinf, smc, so3: its tuning family on the shipped plant
// for J, as MakeTuningProblem(name)), "CONTROLLER:OBJECTIVE[@SCENARIO]" (MakeTuningProblem of the three; e.g.
// "pid:d2-rmse", "so3:j@d1"), or a test function "<sphere|rosenbrock|rastrigin|ackley>[-N]" (N = dimension,
// default 2). Throws qtune::InvalidInput naming the known problems.
// The messages: "unknown problem 'x' (expected pid, lqr, ..., or sphere|rosenbrock|rastrigin|ackley[-N])";
// "problem 'x': expected CONTROLLER:OBJECTIVE[@SCENARIO] with a controller of ..." (an unknown controller, an
// empty objective, an empty scenario after '@'); "problem 'x': <MakeTuningProblem's or TestFunction's
// message>"; "problem 'x': the dimension N must be in [1, 999]". A study's Catalog::make_problem
// (StudyCatalog, qtune/problems/catalog.h). Reads data files.
std::unique_ptr<opt::Problem> MakeProblem(std::string_view name);


}  // namespace qtune::problems
