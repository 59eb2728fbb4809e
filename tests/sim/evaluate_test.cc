// What a user reads off an evaluation, against independent truth: the saturation duty on inputs constructed
// on either side of the 98 % level and the step metrics in the 2 % band (computed by hand), and the direction
// each D3 azimuth pushes the vehicle (the moment r_cp x F_B of docs/model.md sections 1.10 and 3.4, F_B =
// [F_h cos a, F_h sin a, F_v]).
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

// The step metrics of S1 and D1 with the shipped scenarios' settings (s1.json, d1.json: the 2 % band), on a
// constructed response: x steps to 2 m at t0 = 0.1 s, y(t) linear through (0.1, 0), (1.1, 2.1) and
// (3.1, 1.97), flat after. By hand: overshoot 5 %; rise from 0.2 m (at 0.1 + 0.2/2.1 s) to 1.8 m (at
// 0.1 + 1.8/2.1 s), 1.6/2.1 s; |e| enters the band 0.04 m for the last time when y falls through 2.04 m at
// 1.1 + 0.06/0.065 s, so the settling time is 1 + 0.06/0.065 s (a 3 % band would give 1 + 0.04/0.065 s, a 1 %
// band none: y ends 1.5 % off). Roll, a regulated channel, rises to 0.1 rad at 1.1 s, falls to 0.001 rad at
// 3.1 s, then to 0: its band is 2 % of its peak deviation from the final value, 0.002 rad, entered for good
// at 1.1 + 0.098 / (0.099 / 2) s. Fails if the band (in the shipped files or the code) or the 10-90 % rise
// levels change.
TEST(Evaluate, StepMetricsSettleInTheShippedTwoPercentBand) {
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  for (const char* name : {"s1", "d1"}) {
    SCOPED_TRACE(name);
    const Scenario scenario = io::ShippedScenario(name);
    ASSERT_EQ(scenario.reference.t_step, 0.1);
    ASSERT_EQ(scenario.reference.position_final.x(), 2.0);
    Trajectory tr =
        WithThrustRatio(plant, {{0.0, 0.0}, {0.1, 0.0}, {1.1, 0.0}, {3.1, 0.0}, {scenario.horizon, 0.0}});
    tr.x[model::kX] = {0.0, 0.0, 2.1, 1.97, 1.97};
    tr.x[model::kPhi] = {0.0, 0.0, 0.1, 0.001, 0.0};
    const StepEvaluation e = StepMetricsOf(tr, plant, scenario);
    const StepResponseMetrics& x = e.channels[kChX];
    ASSERT_TRUE(x.overshoot_pct && x.rise_time && x.settling_time);
    EXPECT_NEAR(*x.overshoot_pct, 5.0, 1e-9);
    EXPECT_NEAR(*x.rise_time, 1.6 / 2.1, 1e-12);
    EXPECT_NEAR(*x.settling_time, 1.0 + 0.06 / 0.065, 1e-12);
    const StepResponseMetrics& phi = e.channels[kChPhi];
    ASSERT_TRUE(phi.settling_time.has_value());
    EXPECT_NEAR(*phi.settling_time, 1.0 + 0.098 / (0.099 / 2.0), 1e-12);
  }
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
