// Cost of the optimization layer: one tuning-objective evaluation per controller family at its published PSO
// set, the solvers' own per-generation cost on a trivially cheap problem, and one PSO generation of PID-SMC
// candidates through the Evaluator on 1 and 2 worker threads.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "qtune/io/data.h"
#include "qtune/opt/problem.h"
#include "qtune/opt/solver.h"
#include "qtune/problems/test_functions.h"
#include "qtune/problems/tuning.h"
#include "qtune/solvers/registry.h"

namespace {

using namespace qtune;

// The published PSO set of a family as a decision vector. All four (Tables A1-A4) lie inside the Table 3 box
// (checked: several components sit exactly on a bound, which Bounds::Contains accepts), so none is projected;
// the projection below is a guard should the data change, and is reported through the "projected" counter.
opt::Vector PublishedPsoPoint(const opt::Problem& problem, const char* set_name, bool* projected) {
  const auto set = io::ResolveParameterSet(set_name);
  const opt::Vector x = Eigen::Map<const opt::Vector>(set.values.data(), static_cast<Eigen::Index>(set.values.size()));
  const opt::Bounds box = problem.GetBounds();
  *projected = !box.Contains(x);
  return *projected ? box.Project(x) : x;
}

// 1. One TuningProblem::Evaluate (S1 over the 20 s horizon at rtol 1e-8, plus the inner-loop synthesis for LQR
// and H-infinity, plus the metrics and J) at the published PSO set.
void RunObjective(benchmark::State& state, const char* family, const char* set_name) {
  const auto problem = problems::MakeProblem(family);
  bool projected = false;
  const opt::Vector x = PublishedPsoPoint(*problem, set_name, &projected);
  opt::Evaluation e;
  for (auto _ : state) {
    e = problem->Evaluate(x);
    // The address, not e.cost: GCC 12 with benchmark 1.7's read-write "+m,r" constraint on a double member
    // garbled the value read back afterwards (J showed 7e-310; google/benchmark issue #903).
    benchmark::DoNotOptimize(&e);
  }
  if (e.status != opt::EvalStatus::kOk) {
    state.SkipWithError(("evaluation status " + std::string(opt::EvalStatusName(e.status))).c_str());
    return;
  }
  state.counters["J"] = e.cost;
  if (projected) state.counters["projected"] = 1;
  for (const char* name : {"steps", "rhs_calls"}) {
    if (const auto v = e.metrics.Find(name)) state.counters[name] = *v;
  }
}
void BM_ObjectiveEvaluation_Pid(benchmark::State& state) { RunObjective(state, "pid", "pid-pso"); }
void BM_ObjectiveEvaluation_Lqr(benchmark::State& state) { RunObjective(state, "lqr", "lqr-pso"); }
void BM_ObjectiveEvaluation_Hinf(benchmark::State& state) { RunObjective(state, "hinf", "hinf-pso"); }
void BM_ObjectiveEvaluation_Smc(benchmark::State& state) { RunObjective(state, "smc", "smc-pso"); }
void BM_ObjectiveEvaluation_So3(benchmark::State& state) { RunObjective(state, "so3", "so3-baseline"); }
BENCHMARK(BM_ObjectiveEvaluation_Pid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ObjectiveEvaluation_Lqr)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ObjectiveEvaluation_Hinf)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ObjectiveEvaluation_Smc)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ObjectiveEvaluation_So3)->Unit(benchmark::kMillisecond);

// 2. The solver's own cost: a whole run on sphere-12 (a few ns per evaluation), population 30, budget 30 * 50,
// one thread. Time per run includes the 1,500 sphere evaluations and the Evaluator's bookkeeping (an upper
// bound on the overhead); "per_generation" is the time per generation (SolveResult::iterations, the initial
// population included), "per_evaluation" the time per evaluation.
void RunOverhead(benchmark::State& state, const char* solver_name) {
  const problems::TestFunction sphere(problems::TestFunction::Kind::kSphere, 12);
  const auto solver = solvers::MakeSolver(solver_name);
  opt::SolveOptions options;
  options.population = 30;
  options.budget = 30 * 50;
  options.threads = 1;
  options.seed = 1;
  opt::SolveResult r;
  for (auto _ : state) {
    r = solver->Solve(sphere, options);
    benchmark::DoNotOptimize(&r);  // the address: see RunObjective
  }
  state.counters["generations"] = double(r.iterations);
  state.counters["evaluations"] = double(r.evaluations);
  state.counters["per_generation"] = benchmark::Counter(
      double(r.iterations), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["per_evaluation"] = benchmark::Counter(
      double(r.evaluations), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
void BM_OptimizerOverheadPerGeneration_Pso(benchmark::State& state) { RunOverhead(state, "pso"); }
void BM_OptimizerOverheadPerGeneration_Rcga(benchmark::State& state) { RunOverhead(state, "rcga"); }
BENCHMARK(BM_OptimizerOverheadPerGeneration_Pso)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OptimizerOverheadPerGeneration_Rcga)->Unit(benchmark::kMicrosecond);

// 3. One PSO generation: an EvaluateBatch of 30 PID-SMC candidates, uniform in the Table 3 box from
// std::mt19937_64 seed 1 (fixed across runs), on state.range(0) worker threads (dynamic scheduling). A fresh
// Evaluator per generation (budget 30). Counters: the summed and the largest single evaluation time (the
// 2-thread bound is max(sum / 2, largest)), the candidates whose evaluation failed, and the summed RHS calls.
struct EvalTimes : opt::TraceSink {
  double sum = 0.0, max = 0.0, rhs_calls = 0.0;
  int failed = 0;
  void OnEvaluation(const opt::TraceRow& row) override {
    sum += row.seconds;
    max = std::max(max, row.seconds);
    if (row.evaluation.status != opt::EvalStatus::kOk) ++failed;
    if (const auto v = row.evaluation.metrics.Find("rhs_calls")) rhs_calls += *v;
  }
};

const std::vector<opt::Vector>& SmcGeneration() {
  static const std::vector<opt::Vector> points = [] {
    const opt::Bounds box = problems::TuningBounds(sim::FindController("smc"));
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<opt::Vector> xs(30, opt::Vector(box.size()));
    for (auto& x : xs)
      for (Eigen::Index j = 0; j < x.size(); ++j) x[j] = box.lower[j] + u(rng) * (box.upper[j] - box.lower[j]);
    return xs;
  }();
  return points;
}

void BM_PsoGeneration_Smc(benchmark::State& state) {
  const auto problem = problems::MakeProblem("smc");
  const auto& xs = SmcGeneration();
  const int threads = static_cast<int>(state.range(0));
  EvalTimes times;
  for (auto _ : state) {
    times = EvalTimes{};
    opt::Evaluator evaluator(*problem, static_cast<long>(xs.size()), threads, &times);
    const auto out = evaluator.EvaluateBatch(xs);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["sum_eval_ms"] = 1e3 * times.sum;
  state.counters["max_eval_ms"] = 1e3 * times.max;
  state.counters["failed"] = times.failed;
  state.counters["rhs_calls"] = times.rhs_calls;
}
BENCHMARK(BM_PsoGeneration_Smc)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);

}  // namespace
