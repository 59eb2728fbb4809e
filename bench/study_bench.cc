// The cost of keeping a study: writing one finished run and its trace to the study database (one SQLite
// transaction, WAL, synchronous=FULL), per evaluation, for a run of the paper's size (600 evaluations of the
// 10-parameter PID-SMC family). The target is well under 1 % of one objective evaluation
// (BM_ObjectiveEvaluation_*, milliseconds).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <random>

#include <fmt/format.h>

#include "qtune/study/store.h"

namespace {

using namespace qtune;
namespace fs = std::filesystem;

void BM_StudyStoreWriteRun(benchmark::State& state) {
  const long evaluations = state.range(0);
  const int dimension = 10;
  const fs::path dir = fs::temp_directory_path() / fmt::format("qtune-bench-study-{}", ::getpid());
  fs::remove_all(dir);
  // A plan of as many runs as the benchmark writes: one problem, one optimizer, seeds 0, 1, 2, ...
  study::StudyLayout layout;
  layout.name = "bench";
  layout.spec_text = "{}";
  layout.spec_sha256 = "bench";
  layout.problems.push_back({"smc", "smc", evaluations, dimension, {}, "", ""});
  for (int i = 0; i < dimension; ++i) layout.problems[0].parameter_names.push_back(fmt::format("p{}", i));
  layout.optimizers.push_back({"pso", "pso", 30});
  constexpr long kRuns = 100000;
  for (long i = 0; i < kRuns; ++i) layout.plan.push_back({i, 0, 0, static_cast<std::uint64_t>(i), evaluations, 30});
  auto store = study::StudyStore::OpenForWriting(dir, layout);

  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  study::RunRecord r;
  r.problem = "smc";
  r.optimizer = "pso";
  r.budget = evaluations;
  r.population = 30;
  r.status = "finished";
  r.evaluations = evaluations;
  r.termination = "budget_exhausted";
  r.best_status = "ok";
  r.parameter_names = layout.problems[0].parameter_names;
  double best = 1e9;
  for (long i = 0; i < evaluations; ++i) {
    study::EvaluationRecord e;
    e.cost = u(rng);
    best = std::min(best, e.cost);
    e.best_cost = best;
    e.status = "ok";
    for (int k = 0; k < dimension; ++k) e.x.push_back(u(rng));
    r.trace.push_back(e);
  }
  r.best_cost = best;
  r.best_x = r.trace.back().x;
  r.best_metrics = {{"tracking", 1.0}, {"overshoot_penalty", 0.5}};
  long id = 0;
  for (auto _ : state) {
    r.run_id = id;
    r.seed = static_cast<std::uint64_t>(id);
    store->WriteRun(r);
    if (++id == kRuns) state.SkipWithError("plan exhausted");
  }
  // Seconds of CPU per stored evaluation (Google Benchmark prints it with an SI prefix: 3.3u is 3.3 us).
  state.counters["per_evaluation"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(evaluations),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  store.reset();
  fs::remove_all(dir);
}
BENCHMARK(BM_StudyStoreWriteRun)->Arg(600)->Unit(benchmark::kMillisecond);

}  // namespace
