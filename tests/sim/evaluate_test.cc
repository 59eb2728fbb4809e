// What a user reads off an evaluation, against independent truth: the saturation duty on inputs constructed
// on either side of the 98 % level (computed by hand).
#include "qtune/sim/evaluate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "qtune/io/data.h"

namespace qtune::sim {
namespace {

// A trajectory at rest whose inputs are zero except U1 = ratio(t) * u1_max, linear between the given samples.
Trajectory WithThrustRatio(const model::QuadrotorParams& plant,
                           const std::vector<std::pair<double, double>>& ratio) {
  Trajectory tr;
  for (const auto& [t, r] : ratio) {
    tr.t.push_back(t);
    for (auto& x : tr.x) x.push_back(0.0);
    for (auto& u : tr.u) u.push_back(0.0);
    tr.u[0].back() = r * plant.u1_max;
    for (auto& v : tr.ref) v.push_back(0.0);
    for (auto& v : tr.eta_ref) v.push_back(0.0);
  }
  return tr;
}

// rho_sat counts the time an input is at or above 98 % of its bound (Sec. 2.7.4, docs/model.md section 4). U1
// sits at 97.5 % of u1_max over [0, 4] s, rises linearly to 98.5 % at 6 s and stays there to 10 s: it crosses
// 98 % at 5 s, so by hand the duty is 5 s of S1's 10 s horizon, 50 %; at a 97 % level it would be 100 %, at
// 99 % zero. The same level in D3 (the shipped d3.json's saturation_level): 5 s of its nominal 35 s. Fails if
// the level (sim::kSaturationLevel, the d3 scenario's saturation_level) moves by as little as 0.005.
TEST(Evaluate, SaturationDutyCountsTheTimeAtOrAboveNinetyEightPercentOfTheBound) {
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const Trajectory tr = WithThrustRatio(plant, {{0.0, 0.975}, {4.0, 0.975}, {6.0, 0.985}, {10.0, 0.985}});
  const Scenario s1 = io::ShippedScenario("s1");
  ASSERT_EQ(s1.horizon, 10.0);
  // S1 / D1 (and D2, which uses the same function on its own trajectory).
  EXPECT_NEAR(StepMetricsOf(tr, plant, s1).saturation_pct, 50.0, 1e-9);
  EXPECT_NEAR(SaturationPercent(tr, plant, s1.horizon), 50.0, 1e-9);
  // D3: the shipped sweep's level on the same ratio.
  const Scenario d3 = io::ShippedScenario("d3");
  const std::vector<double> zero(tr.size(), 0.0), ratio = {0.975, 0.975, 0.985, 0.985};
  const D3Signals signals{tr.t, zero, zero, zero, zero, zero, zero, zero, ratio};
  EXPECT_NEAR(Azimuth(signals, 0.0, true, d3.d3).saturation_pct, 100.0 * 5.0 / 35.0, 1e-9);
}

}  // namespace
}  // namespace qtune::sim
