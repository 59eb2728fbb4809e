// The trajectory CSV writer's optional channels (qtune/io/trajectory_csv.h): without extras the file is the 24
// standard columns; with them, the wind force equals the gate formula at each row's own time and the normalized
// inputs equal U_i / Ubar_i, on the recorded samples and on a uniform output grid; bad bounds are rejected.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "qtune/core/error.h"
#include "qtune/io/trajectory_csv.h"
#include "qtune/model/disturbance.h"

namespace qtune::io {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string field;
  while (std::getline(ss, field, ',')) out.push_back(field);
  return out;
}

// The rows of a CSV file, each split at commas (the header first).
std::vector<std::vector<std::string>> ReadCsv(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) rows.push_back(Split(line));
  return rows;
}

// A straight-line trajectory on [0, 4] s with 41 samples whose inputs ramp linearly.
sim::Trajectory Ramp() {
  sim::Trajectory tr;
  for (int i = 0; i <= 40; ++i) {
    const double t = 0.1 * i;
    tr.t.push_back(t);
    for (auto& v : tr.x) v.push_back(t);
    tr.u[0].push_back(5.0 + t);
    tr.u[1].push_back(-2.0 * t);
    tr.u[2].push_back(0.5 * t);
    tr.u[3].push_back(0.1 - 0.05 * t);
    for (auto& v : tr.ref) v.push_back(0.0);
    for (auto& v : tr.eta_ref) v.push_back(0.0);
  }
  return tr;
}

class TrajectoryCsv : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("qtune_trajectory_csv_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

model::WindWindow Wind() {
  model::WindWindow w;
  w.force_B = {2.5, -1.0, -2.6};
  w.t_on = 1.0;
  w.t_off = 3.0;
  w.tau_g = 0.25;
  return w;
}

TEST_F(TrajectoryCsv, WithoutExtrasTheStandardColumnsOnly) {
  const fs::path file = dir_ / "plain.csv";
  WriteTrajectoryCsv(Ramp(), file);
  const auto rows = ReadCsv(file);
  ASSERT_EQ(rows.size(), 42u);
  EXPECT_EQ(rows[0].size(), 24u);
  EXPECT_EQ(rows[0].back(), "psi_ref [rad]");
  for (const auto& row : rows) EXPECT_EQ(row.size(), 24u);
}

TEST_F(TrajectoryCsv, WindAndNormalizedInputsOnTheSamplesAndOnAGrid) {
  const model::WindWindow wind = Wind();
  const Eigen::Vector4d bounds(17.658, 8.829, 8.829, 1.177);
  const sim::Trajectory tr = Ramp();
  for (const bool grid : {false, true}) {
    const fs::path file = dir_ / (grid ? "grid.csv" : "samples.csv");
    // A grid of 0.025 s puts three rows between samples: the wind is evaluated there, not interpolated.
    WriteTrajectoryCsv(tr, file, grid ? std::optional<double>(0.025) : std::nullopt, {wind, bounds});
    const auto rows = ReadCsv(file);
    ASSERT_EQ(rows.size(), grid ? 162u : 42u);
    ASSERT_EQ(rows[0].size(), 31u);
    const std::vector<std::string> tail(rows[0].begin() + 24, rows[0].end());
    EXPECT_EQ(tail, (std::vector<std::string>{"Fw_x [N]", "Fw_y [N]", "Fw_z [N]", "U1_n [1]", "U2_n [1]",
                                              "U3_n [1]", "U4_n [1]"}));
    double peak = 0.0;
    for (std::size_t k = 1; k < rows.size(); ++k) {
      ASSERT_EQ(rows[k].size(), 31u);
      const double t = std::stod(rows[k][0]);
      const double g = model::Gate(t, 1.0, 3.0, 0.25);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(std::stod(rows[k][24 + c]), g * wind.force_B[c], 1e-14) << t;
      peak = std::max(peak, std::abs(std::stod(rows[k][24])));
      // The inputs are linear in t, so their interpolation is exact on any grid.
      const double u[4] = {5.0 + t, -2.0 * t, 0.5 * t, 0.1 - 0.05 * t};
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(std::stod(rows[k][27 + c]), u[c] / bounds[c], 1e-12) << t;
      EXPECT_NEAR(std::stod(rows[k][14]), u[1], 1e-12);  // U2 itself unchanged
    }
    // The peak sits mid-window (t = 2 s, a row of both grids), where the gate is (1 + tanh 4)^2 / 4 = 0.99933.
    EXPECT_NEAR(peak, 2.5 * 0.25 * std::pow(1.0 + std::tanh(4.0), 2), 1e-14);
    EXPECT_GT(peak, 2.49);
    EXPECT_LT(std::abs(std::stod(rows[1][24])), 1e-3);  // t = 0: before the window
  }
}

TEST_F(TrajectoryCsv, OnlyTheRequestedGroup) {
  const fs::path file = dir_ / "wind.csv";
  WriteTrajectoryCsv(Ramp(), file, std::nullopt, {Wind(), std::nullopt});
  const auto rows = ReadCsv(file);
  ASSERT_EQ(rows[0].size(), 27u);
  EXPECT_EQ(rows[0].back(), "Fw_z [N]");
}

TEST_F(TrajectoryCsv, NonPositiveBoundsRejected) {
  const fs::path file = dir_ / "bad.csv";
  for (const double bad : {0.0, -1.0, std::nan("")}) {
    try {
      WriteTrajectoryCsv(Ramp(), file, std::nullopt, {std::nullopt, Eigen::Vector4d(1.0, 1.0, bad, 1.0)});
      ADD_FAILURE() << "bound " << bad << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("input bounds"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(file)) << "nothing is written before the bounds are checked";
}

}  // namespace
}  // namespace qtune::io
