// What a user reads off an evaluation, against independent truth: the saturation duty on inputs constructed
// on either side of the 98 % level (computed by hand), and the direction each D3 azimuth pushes the vehicle
// (the moment r_cp x F_B of docs/model.md sections 1.10 and 3.4, F_B = [F_h cos a, F_h sin a, F_v]).
#include "qtune/sim/evaluate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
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

// Each D3 azimuth a pushes with the moment tau_B(a) = r_cp x F_B(a), F_B = [8 cos a, 8 sin a, -1] N at
// r_cp = [0.08, 0.08, 0.05] m, which docs/model.md (section 1.10, decision 5) expands to
// [-0.08 - 0.40 sin a, 0.08 + 0.40 cos a, 0.64 (sin a - cos a)] N m, a in radians. At a small scale of the
// disturbance the closed loop is linear and, under the PID law (one gain set per axis, decoupled), each
// attitude angle answers its own moment component only: the integral of phi over the window [15, 18] s is
// c_x tau_x(a) with one c_x > 0 for every azimuth (a positive moment about x_B rolls the vehicle positive),
// and likewise for theta and psi. Fails if the azimuth reaches the force in degrees or shifted by one 15 deg
// grid step (both seeded), as under any mapping of the azimuth that breaks the proportionality: the
// per-direction results would belong to other directions while the aggregates barely move.
TEST(Evaluate, EachD3AzimuthPushesAlongItsMomentRcpCrossF) {
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const Scenario d3 = io::ShippedScenario("d3");
  const AzimuthSimulator simulator(plant, io::ResolveParameterSet("pid-pso"), d3);
  ASSERT_TRUE(simulator.ok());
  constexpr double kScale = 0.01;  // small: the fit below holds to 2e-4 of its largest term
  constexpr int kCount = 24;
  std::array<Eigen::Vector3d, kCount> response, moment;
  Trajectory tr;
  for (int k = 0; k < kCount; ++k) {
    const double deg = 15.0 * k, a = deg * std::numbers::pi / 180.0;
    moment[k] = Eigen::Vector3d(-0.08 - 0.40 * std::sin(a), 0.08 + 0.40 * std::cos(a),
                                0.64 * (std::sin(a) - std::cos(a)));
    simulator.Run(deg, kScale, &tr);
    for (int j = 0; j < 3; ++j) response[k][j] = Integral({tr.t, tr.x[model::kPhi + j]}, 15.0, 18.0);
  }
  const char* kAngle[3] = {"phi", "theta", "psi"};
  for (int j = 0; j < 3; ++j) {
    SCOPED_TRACE(kAngle[j]);
    // Least squares for c_j over the 24 azimuths, then every azimuth against c_j tau_j(a).
    double num = 0.0, den = 0.0, biggest = 0.0;
    for (int k = 0; k < kCount; ++k) {
      num += response[k][j] * moment[k][j];
      den += moment[k][j] * moment[k][j];
      biggest = std::max(biggest, std::fabs(moment[k][j]));
    }
    const double c = num / den;
    EXPECT_GT(c, 0.0);
    for (int k = 0; k < kCount; ++k)
      EXPECT_NEAR(response[k][j], c * moment[k][j], 1e-3 * c * biggest) << "azimuth " << 15 * k << " deg";
  }
}

}  // namespace
}  // namespace qtune::sim
