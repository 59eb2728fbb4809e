// The one metric table (qtune/sim/metric_table.h): a test-only metric added by one RegisterReportedMetric
// call is found by its path, used by an objective file like a shipped one, and listed among the names
// objectives may use; malformed or clashing rows are refused. And the shipped rows: every one has a unit or
// is dimensionless by definition, and the rows an objective may not use say why.
#include "qtune/sim/metric_table.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include "qtune/core/error.h"
#include "qtune/io/data.h"
#include "qtune/problems/objective.h"

namespace qtune::problems {
namespace {

using sim::MetricsKind;
using sim::ReportedMetric;

// The final altitude error |z(T) - z_ref| as a test metric: the z channel's steady-state error, by another
// name.
const ReportedMetric& TestMetric() {
  static const ReportedMetric& m =
      sim::RegisterReportedMetric({"test.final_z_error",
                                   "m",
                                   MetricsKind::kStep,
                                   nullptr,
                                   [](const sim::StepEvaluation& e) -> std::optional<double> {
                                     return std::fabs(e.channels[sim::kChZ].sse);
                                   },
                                   {},
                                   {}});
  return m;
}

TEST(MetricTable, ARegisteredMetricIsReadByObjectivesLikeAShippedOne) {
  const ReportedMetric& m = TestMetric();
  EXPECT_EQ(sim::FindReportedMetric("test.final_z_error", MetricsKind::kStep), &m);
  EXPECT_EQ(sim::FindReportedMetric("test.final_z_error", MetricsKind::kTracking), nullptr);
  const auto names = MetricNames(MetricsKind::kStep);
  EXPECT_NE(std::find(names.begin(), names.end(), "test.final_z_error"), names.end());

  const std::string file = ::testing::TempDir() + "qtune_test_metric_objective.json";
  std::ofstream(file) << R"({"kind": "weighted_sum", "scenario": "s1", "failure_penalty": 1e6,
      "terms": [{"metric": "test.final_z_error", "weight": 2}, {"metric": "channels.z.sse", "weight": 0}]})";
  const BoundObjective objective(LoadObjective(file), io::ShippedScenario("s1"));
  const opt::Evaluation e = objective.Evaluate(io::DefaultPlantParams(), io::ResolveParameterSet("pid-pso"));
  ASSERT_EQ(e.status, opt::EvalStatus::kOk);
  // The shipped row of the same quantity, read from the same evaluation: the objective is twice its
  // magnitude.
  const sim::StepEvaluation step = sim::EvaluateStep(
      io::DefaultPlantParams(), io::ResolveParameterSet("pid-pso"), io::ShippedScenario("s1"));
  EXPECT_EQ(e.cost, 2.0 * std::fabs(step.channels[sim::kChZ].sse));
}

TEST(MetricTable, MalformedAndClashingRowsAreRefused) {
  TestMetric();
  auto row = [](std::string path) {
    return ReportedMetric{std::move(path),
                          "",
                          MetricsKind::kStep,
                          nullptr,
                          [](const sim::StepEvaluation&) { return std::optional<double>(1.0); },
                          {},
                          {}};
  };
  EXPECT_THROW(sim::RegisterReportedMetric(row("")), InvalidInput);
  EXPECT_THROW(sim::RegisterReportedMetric(row("Upper")), InvalidInput);
  EXPECT_THROW(sim::RegisterReportedMetric(row("a..b")), InvalidInput);
  EXPECT_THROW(sim::RegisterReportedMetric(row("rmse.")), InvalidInput);
  EXPECT_THROW(sim::RegisterReportedMetric(row("omega_rms")), InvalidInput) << "a shipped path";
  EXPECT_THROW(sim::RegisterReportedMetric(row("channels.x")), InvalidInput) << "a prefix of shipped paths";
  EXPECT_THROW(sim::RegisterReportedMetric(row("omega_rms.part")), InvalidInput) << "below a shipped number";
  EXPECT_THROW(sim::RegisterReportedMetric(row("test.final_z_error")), InvalidInput) << "registered already";
  ReportedMetric wrong = row("test.wrong_kind");
  wrong.kind = MetricsKind::kTracking;  // a step accessor on a tracking row
  EXPECT_THROW(sim::RegisterReportedMetric(wrong), InvalidInput);
  EXPECT_EQ(sim::FindReportedMetric("test.wrong_kind", MetricsKind::kTracking), nullptr);
  // The same path on another kind is another row (effort is reported by step and tracking scenarios alike).
  EXPECT_TRUE(sim::FindReportedMetric("effort", MetricsKind::kStep) &&
              sim::FindReportedMetric("effort", MetricsKind::kTracking));
}

TEST(MetricTable, ShippedRowsHaveUnitsAndReasons) {
  for (const ReportedMetric& m : sim::ReportedMetrics()) {
    if (m.path.starts_with("test.")) continue;
    // Dimensionless by definition: none of the shipped ones (percentages are "%").
    EXPECT_FALSE(m.unit.empty()) << m.path;
    const int accessors = (m.step ? 1 : 0) + (m.tracking ? 1 : 0) + (m.sweep ? 1 : 0);
    EXPECT_EQ(accessors, 1) << m.path;
  }
  const ReportedMetric* phi = sim::FindReportedMetric("channels.phi.overshoot_pct", MetricsKind::kStep);
  ASSERT_TRUE(phi && phi->not_for_objectives);
  EXPECT_NE(std::string(phi->not_for_objectives).find("no overshoot"), std::string::npos);
  EXPECT_EQ(sim::FindReportedMetric("channels.psi.overshoot_pct", MetricsKind::kStep)->not_for_objectives,
            nullptr);
  EXPECT_EQ(sim::FindReportedMetric("channels.z.iae", MetricsKind::kStep)->unit, "m s");
  EXPECT_EQ(sim::FindReportedMetric("attitude.itae", MetricsKind::kStep)->unit, "rad s^2");
  EXPECT_EQ(sim::FindReportedMetric("position.sse", MetricsKind::kStep), nullptr) << "no aggregate sse";
}

}  // namespace
}  // namespace qtune::problems
