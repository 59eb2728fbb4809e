// The paper's reproduction as a library call (qtune/problems/reproduction.h), on a short budget: what it
// selects, what its tables hold, against the evaluations it is made of, recomputed here independently.
#include "qtune/problems/reproduction.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "../support/message_of.h"
#include "qtune/core/error.h"
#include "qtune/io/data.h"
#include "qtune/io/published.h"
#include "qtune/problems/tuning.h"
#include "qtune/solvers/registry.h"

namespace qtune::problems {
namespace {

namespace fs = std::filesystem;

ReproductionOptions Short(int threads) {
  ReproductionOptions o;
  o.seed = 3;
  o.threads = threads;
  o.budget = 60;  // two generations of 30: seconds, not the paper's minutes
  o.make_solver = [](std::string_view name) { return solvers::MakeSolver(name); };
  return o;
}

// Everything but the wall times (which a resumed or re-run study measures anew).
void ExpectSameResults(const Reproduction& a, const Reproduction& b) {
  ASSERT_EQ(a.families.size(), b.families.size());
  for (std::size_t i = 0; i < a.families.size(); ++i) {
    const ReproducedFamily &x = a.families[i], &y = b.families[i];
    EXPECT_EQ(x.selected, y.selected);
    EXPECT_EQ(x.selected_set.values, y.selected_set.values);
    for (std::size_t k = 0; k < x.runs.size(); ++k) EXPECT_EQ(x.runs[k].best_j, y.runs[k].best_j);
  }
  ASSERT_EQ(a.tables.size(), b.tables.size());
  for (std::size_t t = 0; t < a.tables.size(); ++t)
    for (std::size_t r = 0; r < a.tables[t].rows.size(); ++r)
      for (std::size_t v = 0; v < a.tables[t].rows[r].values.size(); ++v)
        EXPECT_EQ(a.tables[t].rows[r].values[v].qtune, b.tables[t].rows[r].values[v].qtune) << a.tables[t].id;
}

// One reproduction for the checks of what it holds (the sanitized pass runs this one; the thread and resume
// test below, three more reproductions, is labelled long in tests/ctest_properties.cmake).
const Reproduction& R() {
  static const Reproduction r = ReproducePaper(Short(2));
  return r;
}

TEST(Reproduce, TunesThePapersFamiliesSelectsTheLowerJAndTablesHoldTheEvaluations) {
  const Reproduction& r = R();
  ASSERT_EQ(r.families.size(), 4u);
  const char* order[] = {"pid", "lqr", "hinf", "smc"};
  const ObjectiveSettings settings = DefaultObjectiveSettings();
  for (std::size_t i = 0; i < 4; ++i) {
    const ReproducedFamily& f = r.families[i];
    EXPECT_EQ(f.controller, order[i]);
    ASSERT_EQ(f.runs.size(), 2u);
    EXPECT_EQ(f.runs[0].optimizer, "rcga");
    EXPECT_EQ(f.runs[1].optimizer, "pso");
    for (const ReproducedRun& run : f.runs)
      EXPECT_EQ(run.evaluations, 60) << f.controller;                      // the budget given
    const std::size_t best = f.runs[1].best_j < f.runs[0].best_j ? 1 : 0;  // RCGA on a tie
    EXPECT_EQ(f.selected, f.runs[best].optimizer);
    EXPECT_EQ(f.selected_set.values, f.runs[best].best_x);
    EXPECT_EQ(f.selected_set.name, f.controller + "-" + f.selected + "-seed3");
    // The reported best J is the selected set's J, evaluated here anew.
    const auto e =
        EvaluateObjective(io::DefaultPlantParams(), f.selected_set, io::ShippedScenario(settings.scenario),
                          settings.weights, settings.failure_penalty);
    EXPECT_EQ(e.cost, f.runs[best].best_j) << f.controller;
    EXPECT_EQ(
        f.published_pso_j,
        EvaluateObjective(io::DefaultPlantParams(), io::ResolveParameterSet(f.controller + "-pso"),
                          io::ShippedScenario(settings.scenario), settings.weights, settings.failure_penalty)
            .cost);
  }
  ASSERT_EQ(r.runs.size(), 8u);  // every run, with its trace
  for (const auto& run : r.runs) EXPECT_EQ(run.trace.size(), 60u) << run.problem << " " << run.optimizer;

  // The tables.
  ASSERT_EQ(r.tables.size(), 5u);
  const char* ids[] = {"table6", "table7", "table8", "table9", "table10"};
  for (std::size_t t = 0; t < 5; ++t) EXPECT_EQ(r.tables[t].id, ids[t]);
  for (const ComparedTable& t : r.tables) {
    EXPECT_EQ(t.rows.size(), t.id == "table6" ? 4u : 8u) << t.id;
    for (const ComparedRow& row : t.rows)
      for (const ComparedValue& v : row.values) {
        ASSERT_EQ(v.deviation.has_value(), v.qtune && v.paper) << t.id << " " << v.column;
        if (!v.deviation) continue;
        EXPECT_EQ(*v.deviation, *v.qtune - *v.paper);
        if (*v.paper != 0.0) {
          EXPECT_EQ(*v.relative_deviation, *v.deviation / std::abs(*v.paper));
        }
      }
  }
  // Table 7's published PSO row of SMC: qtune's value is S1 of the published set, evaluated here; the paper's
  // is data/published/table7_s1.json's.
  const sim::StepEvaluation s1 = sim::EvaluateStep(
      io::DefaultPlantParams(), io::ResolveParameterSet("smc-pso"), io::ShippedScenario("s1"));
  const ComparedRow& smc_pub = r.tables[1].rows[7];
  ASSERT_EQ(smc_pub.controller, "smc");
  ASSERT_EQ(smc_pub.set, "published");
  ASSERT_EQ(smc_pub.values[0].column, "position.rise_time");
  EXPECT_EQ(smc_pub.values[0].unit, "s");
  EXPECT_EQ(smc_pub.values[0].qtune, s1.position.rise_time);
  const auto paper = io::ReadPublishedTable("table7_s1.json");
  for (const auto& row : paper["rows"]) {
    if (row["controller"] == "smc" && row["set"] == "pso") {
      EXPECT_EQ(smc_pub.values[0].paper, row["position"]["rise_time"].get<double>());
    }
  }
  // Table 9 compares the recovery time on the paper's output grid with the paper's recovery time.
  EXPECT_EQ(r.tables[3].rows[0].values[4].column, "recovery_time_output_grid");
  EXPECT_TRUE(r.tables[3].rows[0].values[4].paper.has_value());
}

TEST(Reproduce, ThreadsDoNotChangeTheResultsAndAStudyDirectoryResumes) {
  const fs::path dir = fs::temp_directory_path() / ("qtune-reproduction-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ReproductionOptions o = Short(1);
  o.study_dir = dir;
  const Reproduction first = ReproducePaper(o);
  ExpectSameResults(R(), first);  // 1 thread as 2
  ASSERT_TRUE(fs::exists(dir / "study.db"));
  const Reproduction again = ReproducePaper(o);  // every run is stored: nothing runs again
  ExpectSameResults(first, again);
  for (std::size_t i = 0; i < first.runs.size(); ++i)
    EXPECT_EQ(first.runs[i].wall_time_s, again.runs[i].wall_time_s);
  o.seed = 4;  // another configuration in the same directory is refused, not mixed in
  EXPECT_THROW(ReproducePaper(o), InvalidInput);
  fs::remove_all(dir);
}

TEST(ReproduceOptions, OutOfRangeNamesTheField) {
  ReproductionOptions o = Short(2);
  o.seed = -1;
  EXPECT_NE(qtune::testing::MessageOf([&] { ReproducePaper(o); }).find("seed: must be >= 0"),
            std::string::npos);
  o = Short(0);
  EXPECT_NE(qtune::testing::MessageOf([&] { ReproducePaper(o); }).find("threads: must be >= 1"),
            std::string::npos);
  o = Short(2);
  o.budget = 0;
  EXPECT_NE(qtune::testing::MessageOf([&] { ReproducePaper(o); }).find("budget: must be in [1, 1000000000]"),
            std::string::npos);
  o = Short(2);
  o.make_solver = nullptr;
  EXPECT_THROW(ReproducePaper(o), std::invalid_argument);
}

}  // namespace
}  // namespace qtune::problems
