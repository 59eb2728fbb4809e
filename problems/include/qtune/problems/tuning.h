// The controller-tuning problems (Secs. 2.5.1-2.5.3): a problem is (controller family, objective, scenario) on a
// plant. Its decision vector is the controller's parameter vector (sim::ControllerInfo::parameters order), its
// box the controller's tuning bounds (Table 3 for the paper's four), its cost the objective's
// (qtune/problems/objective.h): by default J of Sec. 2.5.2 over S1 on the 20 s tuning horizon
// (data/scenarios/s1-tuning.json), as docs/model.md section 5 fixes it.
// A candidate whose simulation fails (non-finite state, step-size underflow, RHS-call cap), whose synthesis fails
// or whose needed metric is undefined costs FailurePenalty() (finite) with the matching status: never an
// exception, never infinity.
// Thread safety: a TuningProblem is immutable; Evaluate may run concurrently.
// Allocation (J on a step scenario): after one evaluation per thread (per-thread trajectory, metric and parameter
// buffers reach their capacity), Evaluate allocates nothing for PID, SMC and SO3 candidates; LQR and H-infinity
// candidates allocate only in the gain synthesis (Eigen dynamic matrices, LAPACKE workspaces: about 110 and 2,100
// allocations, under 1 % of the evaluation's time), never in the simulation (tests/problems/tuning_test.cc).
// Weighted-sum objectives on D3 allocate per evaluation (the sweep's per-azimuth results).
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
opt::Bounds TuningBounds(const sim::Controller& controller);

class TuningProblem : public opt::Problem {
 public:
  // The family of `controller` tuned for `objective` (bound to its scenario) on `plant`.
  TuningProblem(const sim::Controller& controller, const model::QuadrotorParams& plant, BoundObjective objective);
  // J of Sec. 2.5.2 with these weights on a step scenario (the paper's problem on s1-tuning).
  TuningProblem(const sim::Controller& controller, const model::QuadrotorParams& plant, const sim::Scenario& scenario,
                const ObjectiveWeights& weights = {}, double failure_penalty = 1e6);
  // The family ("pid-pid") for J on its own scenario; "pid-pid:d2-rmse" for another objective on its own
  // scenario; "pid-pid:d2-rmse@d1" for an objective on another scenario than the one its file names.
  std::string Name() const override;
  opt::Bounds GetBounds() const override { return bounds_; }
  std::vector<std::string> ParameterNames() const override;
  int Dimension() const override { return bounds_.size(); }
  double FailurePenalty() const override { return objective_.spec().failure_penalty; }
  const sim::Controller& controller() const { return *controller_; }
  const BoundObjective& objective() const { return objective_; }
  const model::QuadrotorParams& plant() const { return plant_; }
  // The parameter set of a decision vector (validated; throws qtune::InvalidInput naming `name`).
  sim::ParameterSet ToParameterSet(const opt::Vector& x, std::string name) const;
  // One worker's scratch: the candidate's parameter set and a trajectory for objectives that record one (weighted
  // sums; J accumulates on the fly and records nothing). Both keep their capacity between evaluations.
  std::unique_ptr<opt::Workspace> MakeWorkspace() const override;

 private:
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
ObjectiveSettings DefaultObjectiveSettings();  // throws if j.json is not of kind "j"

// A tuning problem from its parts' names: a registered controller, an objective (shipped name or file; default
// "j") and a scenario (shipped name or file; default the objective's own), on the shipped plant.
std::unique_ptr<TuningProblem> MakeTuningProblem(std::string_view controller, std::string_view objective = "j",
                                                 std::string_view scenario = "");

// A problem by name: a registered controller (pid, lqr, hinf, smc, so3: its tuning family on the shipped plant
// for J, as MakeTuningProblem(name)), "CONTROLLER:OBJECTIVE[@SCENARIO]" (MakeTuningProblem of the three; e.g.
// "pid:d2-rmse", "so3:j@d1"), or a test function "<sphere|rosenbrock|rastrigin|ackley>[-N]" (N = dimension,
// default 2). Throws qtune::InvalidInput naming the known problems.
std::unique_ptr<opt::Problem> MakeProblem(std::string_view name);


}  // namespace qtune::problems
