// Checks of the physics against the paper's published tables (data/published/, transcribed from the paper):
// Table 9 (D2) for PID, LQR, H-infinity and SMC at the PSO gains within 0.5 %, Table A5 (D1) position settling times within 0.05 s.
// These are not targets the code was tuned toward: docs/reproduction.md records every comparison.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "qtune/io/data.h"
#include "qtune/sim/evaluate.h"

namespace qtune {
namespace {

using nlohmann::json;

json Published(const std::string& file) {
  std::ifstream in(io::DataDir() / "published" / file);
  return json::parse(in);
}

json Row(const json& table, const std::string& controller, const std::string& set) {
  for (const auto& r : table["rows"]) {
    if (r["controller"] == controller && r["set"] == set) return r;
  }
  ADD_FAILURE() << "no published row " << controller << "-" << set;
  return json();
}

class D2Table9 : public ::testing::TestWithParam<const char*> {};

TEST_P(D2Table9, TrackingErrorsWithinHalfPercent) {
  const std::string controller = GetParam();
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet(controller + "-pso");
  const auto e = sim::EvaluateTracking(plant, set, io::ShippedScenario("d2"));
  ASSERT_EQ(e.sim.status, ode::Status::kReachedEnd);
  const json paper = Row(Published("table9_d2.json"), controller, "pso");
  EXPECT_NEAR(e.tracking.rmse, paper["rmse"].get<double>(), 0.005 * paper["rmse"].get<double>());
  EXPECT_NEAR(e.tracking.mae, paper["mae"].get<double>(), 0.005 * paper["mae"].get<double>());
  EXPECT_NEAR(e.tracking.iae, paper["iae"].get<double>(), 0.005 * paper["iae"].get<double>());
  EXPECT_NEAR(e.tracking.ise, paper["ise"].get<double>(), 0.005 * paper["ise"].get<double>());
  // The recovery time in the paper's sampled protocol (0.01 s output grid) agrees to the printed two decimals.
  ASSERT_TRUE(e.recovery_on_output_grid && e.recovery_on_output_grid->recovery_time);
  EXPECT_NEAR(*e.recovery_on_output_grid->recovery_time, paper["recovery_time"].get<double>(), 0.005);
}

INSTANTIATE_TEST_SUITE_P(Published, D2Table9, ::testing::Values("pid", "lqr", "hinf", "smc"));

class D1TableA5 : public ::testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(D1TableA5, PositionSettlingWithin50ms) {
  const auto [controller, which] = GetParam();
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet(std::string(controller) + "-" + which);
  const auto e = sim::EvaluateStep(plant, set, io::ShippedScenario("d1"));
  ASSERT_EQ(e.sim.status, ode::Status::kReachedEnd);
  const json paper = Row(Published("tableA5_d1_position.json"), controller, which);
  const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(e.channels[i].settling_time.has_value()) << axes[i];
    EXPECT_NEAR(*e.channels[i].settling_time, paper["channels"][axes[i]]["settling_time"].get<double>(), 0.05)
        << controller << "-" << which << " " << axes[i];
  }
}

INSTANTIATE_TEST_SUITE_P(Published, D1TableA5,
                         ::testing::Values(std::pair{"pid", "baseline"}, std::pair{"pid", "pso"},
                                           std::pair{"smc", "pso"}));

TEST(Convergence, D2MetricsDoNotDependOnTheSampleSpacing) {
  // The metric integrals converge as O(dt^2): 1 ms and 0.25 ms spacing agree to far below the printed digits.
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet("pid-pso");
  auto scenario = io::ShippedScenario("d2");
  const auto coarse = sim::EvaluateTracking(plant, set, scenario);
  scenario.sample_spacing = 2.5e-4;
  const auto fine = sim::EvaluateTracking(plant, set, scenario);
  EXPECT_EQ(coarse.sim.stats.steps, fine.sim.stats.steps);  // sampling never changes the step sequence
  EXPECT_NEAR(coarse.tracking.rmse, fine.tracking.rmse, 1e-6 * fine.tracking.rmse);
  EXPECT_NEAR(coarse.tracking.ise, fine.tracking.ise, 1e-6 * fine.tracking.ise);
  EXPECT_NEAR(coarse.effort_normalized, fine.effort_normalized, 1e-6 * fine.effort_normalized);
}

TEST(Convergence, D2MetricsConvergeWithTheTolerance) {
  // Tightening the integration tolerance 10x moves the D2 errors by far less than the printed digits.
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet("smc-pso");
  auto scenario = io::ShippedScenario("d2");
  const auto nominal = sim::EvaluateTracking(plant, set, scenario);
  scenario.integrator.rtol = 1e-8;
  scenario.integrator.atol = 1e-9;
  const auto tight = sim::EvaluateTracking(plant, set, scenario);
  EXPECT_NEAR(nominal.tracking.rmse, tight.tracking.rmse, 1e-5 * tight.tracking.rmse);
  EXPECT_NEAR(nominal.tracking.iae, tight.tracking.iae, 1e-5 * tight.tracking.iae);
}

}  // namespace
}  // namespace qtune
