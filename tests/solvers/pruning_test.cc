// PSO's exact early stop (SolveOptions::prune, Problem::Evaluate's prune_above): with and without it, the same
// swarm, the same best parameters and cost, on every shipped controller family; a pruned evaluation's cost is a
// lower bound of the true one, above its particle's best, and never the run's best.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "qtune/core/error.h"

#include "qtune/io/data.h"
#include "qtune/opt/solver.h"
#include "qtune/problems/tuning.h"
#include "qtune/solvers/registry.h"

namespace qtune::solvers {
namespace {

struct Record : opt::TraceSink {
  std::vector<opt::TraceRow> rows;
  std::vector<opt::IterationRecord> iterations;
  void OnEvaluation(const opt::TraceRow& r) override { rows.push_back(r); }
  void OnIteration(const opt::IterationRecord& r) override { iterations.push_back(r); }
};

struct PsoRun {
  opt::SolveResult result;
  Record trace;
};

PsoRun Solve(const opt::Problem& problem, bool prune, int threads) {
  opt::SolveOptions o;
  o.budget = 80;
  o.population = 10;
  o.seed = 5;
  o.threads = threads;
  o.prune = prune;
  PsoRun run;
  run.result = MakeSolver("pso")->Solve(problem, o, &run.trace);
  return run;
}

TEST(Pruning, PsoGivesTheSameSwarmWithAndWithoutIt) {
  long pruned_total = 0;
  const auto scenario = io::ShippedScenario("s1-tuning");
  for (const char* name : {"pid", "lqr", "hinf", "smc", "so3"}) {
    SCOPED_TRACE(name);
    const problems::TuningProblem problem(sim::FindController(name), io::DefaultPlantParams(), scenario);
    const PsoRun exact = Solve(problem, false, 1);
    const PsoRun pruned = Solve(problem, true, 2);
    EXPECT_EQ(exact.result.evaluations_pruned, 0);
    pruned_total += pruned.result.evaluations_pruned;
    // The swarm: every position evaluated (the trace's x, in order), every iteration's best, the result.
    ASSERT_EQ(exact.trace.rows.size(), pruned.trace.rows.size());
    long pruned_rows = 0;
    for (std::size_t i = 0; i < exact.trace.rows.size(); ++i) {
      const opt::TraceRow& a = exact.trace.rows[i];
      const opt::TraceRow& b = pruned.trace.rows[i];
      ASSERT_EQ(a.x, b.x) << "row " << i;
      EXPECT_EQ(a.best_cost, b.best_cost) << "row " << i;
      if (b.evaluation.status == opt::EvalStatus::kPruned) {
        ++pruned_rows;
        if (a.evaluation.status == opt::EvalStatus::kOk) {
          EXPECT_LE(b.evaluation.cost, a.evaluation.cost) << "row " << i << ": a pruned cost is a lower bound";
        } else {  // the run would have failed: the penalty, which is not below the threshold either
          EXPECT_EQ(a.evaluation.cost, problem.FailurePenalty()) << "row " << i;
        }
        EXPECT_GT(b.evaluation.cost, b.best_cost) << "row " << i << ": above a cost already seen";
        EXPECT_LT(b.evaluation.metrics.At("rhs_calls"), a.evaluation.metrics.At("rhs_calls")) << "row " << i;
      } else {
        EXPECT_EQ(a.evaluation.cost, b.evaluation.cost) << "row " << i;
        EXPECT_EQ(a.evaluation.status, b.evaluation.status) << "row " << i;
      }
    }
    EXPECT_EQ(pruned_rows, pruned.result.evaluations_pruned);
    ASSERT_EQ(exact.trace.iterations.size(), pruned.trace.iterations.size());
    for (std::size_t k = 0; k < exact.trace.iterations.size(); ++k)
      EXPECT_EQ(exact.trace.iterations[k].best_cost, pruned.trace.iterations[k].best_cost) << "iteration " << k;
    EXPECT_EQ(exact.result.best_x, pruned.result.best_x);
    EXPECT_EQ(exact.result.best.cost, pruned.result.best.cost);
    EXPECT_NE(pruned.result.best.status, opt::EvalStatus::kPruned);
    EXPECT_EQ(exact.result.evaluations, pruned.result.evaluations);
    EXPECT_LE(pruned.result.rhs_calls, exact.result.rhs_calls);
  }
  EXPECT_GT(pruned_total, 0) << "no evaluation was pruned: the test would not see a wrong bound";
}

TEST(Pruning, AThresholdBelowTheCostPrunesAndOneAboveDoesNot) {
  const auto set = io::ResolveParameterSet("pid-pso");
  const problems::TuningProblem problem(set.Of(), io::DefaultPlantParams(), io::ShippedScenario("s1-tuning"));
  const opt::Vector x = problem.GetBounds().Project(
      Eigen::Map<const opt::Vector>(set.values.data(), static_cast<Eigen::Index>(set.values.size())));
  const auto workspace = problem.MakeWorkspace();
  const opt::Evaluation full = problem.Evaluate(x, workspace.get());
  ASSERT_EQ(full.status, opt::EvalStatus::kOk);
  const opt::Evaluation above = problem.Evaluate(x, workspace.get(), full.cost);  // J <= threshold: exact
  EXPECT_EQ(above.status, opt::EvalStatus::kOk);
  EXPECT_EQ(above.cost, full.cost);
  const opt::Evaluation below = problem.Evaluate(x, workspace.get(), 0.5 * full.cost);
  EXPECT_EQ(below.status, opt::EvalStatus::kPruned);
  EXPECT_GT(below.cost, 0.5 * full.cost);
  EXPECT_LE(below.cost, full.cost);
  EXPECT_LT(below.metrics.At("rhs_calls"), full.metrics.At("rhs_calls"));
  EXPECT_THROW(problem.Evaluate(x, workspace.get(), std::nan("")), InvalidInput);
}

}  // namespace
}  // namespace qtune::solvers
