// An example study on top of qtune's installed library: the PID-SMC tuning family re-targeted at a different
// scenario (the D1 gust, so disturbance rejection counts in J), and for an objective built here from typed parts
// (tracking against control effort), each minimized by two solvers under the same budget and seed; then a small
// multi-seed study of our own problem beside a test function and a shipped objective ("so3:d2-rmse", the fifth
// controller tuned for D2 tracking), stored, resumable and reported by qtune::study.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "qtune/io/data.h"
#include "qtune/opt/solver.h"
#include "qtune/problems/tuning.h"
#include "qtune/sim/controller.h"
#include "qtune/solvers/registry.h"
#include "qtune/study/report.h"
#include "qtune/study/runner.h"
#include "qtune/study/store.h"

namespace {

// An objective of our own, built from typed parts (no file, no library internals): the position ITAE, the
// attitude ITAE at 0.6, the normalized control effort at 0.5, and a penalty on a z overshoot above 5 %. A failed
// candidate costs the failure penalty with its status, as every tuning problem's does.
qtune::problems::ObjectiveSpec EffortAware() {
  qtune::problems::ObjectiveSpec spec;
  spec.name = "effort-aware";
  spec.kind = qtune::problems::ObjectiveSpec::Kind::kWeightedSum;
  spec.scenario = "s1-tuning";
  spec.terms = {{"position.itae", 1.0, std::nullopt}, {"attitude.itae", 0.6, std::nullopt},
                {"effort_normalized", 0.5, std::nullopt}};
  qtune::problems::MetricPenalty overshoot;
  overshoot.metric = "channels.z.overshoot_pct";
  overshoot.side = qtune::problems::MetricPenalty::Side::kAbove;
  overshoot.threshold = 5.0;
  overshoot.weight = 1.0;
  spec.penalties = {overshoot};
  return spec;
}

}  // namespace

int main() {
  try {
    std::printf("data directory: %s\n", qtune::io::DataDir().string().c_str());
    auto d1 = qtune::io::ShippedScenario("d1");
    d1.horizon = 25.0;  // the gust over [15, 18] s and 7 s of recovery
    const qtune::sim::Controller& smc = qtune::sim::FindController("smc");
    const qtune::problems::TuningProblem gust(smc, qtune::io::DefaultPlantParams(), d1);
    const qtune::problems::TuningProblem effort(
        smc, qtune::io::DefaultPlantParams(),
        qtune::problems::BoundObjective(EffortAware(), qtune::io::ShippedScenario("s1-tuning")));
    qtune::opt::SolveOptions options;
    options.budget = 60;
    options.seed = 3;
    options.threads = 2;
    for (const qtune::opt::Problem* problem : {static_cast<const qtune::opt::Problem*>(&gust),
                                               static_cast<const qtune::opt::Problem*>(&effort)}) {
      for (const char* name : {"pso", "rcga+bobyqa"}) {
        const auto result = qtune::solvers::MakeSolver(name)->Solve(*problem, options);
        std::printf("%-18s %-12s best cost %.6g after %ld evaluations (%s)\n", problem->Name().c_str(), name,
                    result.best.cost, result.evaluations, std::string(qtune::opt::TerminationName(result.termination)).c_str());
        if (result.evaluations > options.budget) return 1;
      }
    }

    // A multi-seed study: the catalog says what the names mean (here our own problem beside qtune's).
    qtune::study::Catalog catalog;
    catalog.make_problem = [](std::string_view name) -> std::unique_ptr<qtune::opt::Problem> {
      if (name == "effort-aware-smc")
        return std::make_unique<qtune::problems::TuningProblem>(
            qtune::sim::FindController("smc"), qtune::io::DefaultPlantParams(),
            qtune::problems::BoundObjective(EffortAware(), qtune::io::ShippedScenario("s1-tuning")));
      return qtune::problems::MakeProblem(name);
    };
    catalog.make_solver = [](std::string_view name) { return qtune::solvers::MakeSolver(name); };
    const qtune::study::PreparedStudy study(
        qtune::study::ParseStudySpec(R"({"name": "example", "problems": ["rosenbrock-3",
            {"problem": "effort-aware-smc", "budget": 16}, {"problem": "so3:d2-rmse", "budget": 8}],
            "optimizers": ["pso", "rcga"], "seeds": [1, 2, 3],
            "budget": 300, "population": 8})",
                                     "the example's specification"),
        catalog);
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("qtune-example-study-" + std::to_string(::getpid()));
    {
      auto store = qtune::study::StudyStore::OpenForWriting(dir, qtune::study::LayoutOf(study));
      qtune::study::RunStudyOptions run;
      run.threads = 2;
      const auto r = qtune::study::RunStudy(study, *store, run);
      std::printf("study: %ld runs, %ld failed\n", r.ran, r.failed);
      std::printf("%s", qtune::study::ReportText(qtune::study::BuildReport(*store, 0.05)).c_str());
      if (r.ran != 18 || r.failed != 0) return 1;
    }
    std::filesystem::remove_all(dir);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "custom_study: %s\n", e.what());
    return 1;
  }
}
