// The qtune executable, run as a user would: exit codes, stdout (tables, JSON, CSV) and stderr. Bad input must
// give a non-zero exit code, exactly one line on stderr starting with "qtune: error:" that names the input, and
// nothing on stdout.
#include <gtest/gtest.h>

#include "qtune/problems/objective.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kFixtures = QTUNE_TEST_DATA_DIR;  // tests/data/

struct Result {
  int code = -1;  // exit code, or 128 + signal
  std::string out;
  std::string err;
};

std::string ReadAll(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

// A fresh directory per test for the redirected output and written files (ctest may run tests in parallel).
class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("qtune_cli_test_") + info->test_suite_name() + "_" +
                                        info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  Result Run(const std::vector<std::string>& args) const {
    std::string cmd = Quote(QTUNE_EXE);
    for (const auto& a : args) {
      cmd += ' ';
      cmd += Quote(a);
    }
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    cmd += " </dev/null >";
    cmd += Quote(out.string());
    cmd += " 2>";
    cmd += Quote(err.string());
    const int status = std::system(cmd.c_str());
    Result r;
    if (status != -1 && WIFEXITED(status)) r.code = WEXITSTATUS(status);
    else if (status != -1 && WIFSIGNALED(status)) r.code = 128 + WTERMSIG(status);
    r.out = ReadAll(out);
    r.err = ReadAll(err);
    return r;
  }

  fs::path Write(const std::string& name, const std::string& text) const {
    const fs::path file = dir_ / name;
    std::ofstream(file) << text;
    return file;
  }

  fs::path dir_;
};

// The bad-input contract. `code` is the expected exit code (README: 1 bad input, 2 bad command line), or 0 for
// "any non-zero code".
void ExpectError(const Result& r, int code, std::initializer_list<std::string> parts) {
  if (code == 0) {
    EXPECT_NE(r.code, 0) << r.err;
  } else {
    EXPECT_EQ(r.code, code) << r.err;
  }
  EXPECT_GT(r.code, 0);
  EXPECT_LT(r.code, 128) << "killed by a signal";
  EXPECT_EQ(r.out, "") << "stdout must stay empty on error";
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.back(), '\n');
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line on stderr:\n" << r.err;
  EXPECT_EQ(r.err.rfind("qtune: error:", 0), 0u) << r.err;
  for (const auto& part : parts)
    EXPECT_NE(r.err.find(part), std::string::npos) << "'" << part << "' not in: " << r.err;
}

json ParseJson(const Result& r) {
  json j = json::parse(r.out, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(j.is_discarded()) << "stdout is not JSON:\n" << r.out;
  return j;
}

std::vector<std::string> Split(const std::string& line, char sep) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) fields.push_back(field);
  return fields;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// ---------------------------------------------------------------------------------------------------------------
// Success

TEST_F(Cli, ListShowsControllersScenariosAndPublishedSets) {
  const Result r = Run({"list"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const char* s : {"controllers", "objectives", "scenarios", "published parameter sets", "pid-pid", "pid-lqr",
                        "pid-hinf", "pid-smc", "pid-so3", "s1", "d1", "d2", "d3", "pid-baseline", "pid-ga", "pid-pso",
                        "smc-baseline", "smc-ga", "smc-pso", "lqr-pso", "hinf-pso", "so3-baseline", "Table A4",
                        "d2-rmse", "d3-worst-tilt"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << "'" << s << "' not listed";
  }
  // Every parameter of every controller, with its Table 3 box and unit.
  for (const char* s : {"k_smc     [100, 900] 1/s^2", "nf_a      [10, 300] 1/s", "wa_phi    [1, 400]",
                        "r_4       [0.01, 2]", "kr_rp     [1, 900] 1/s^2", "ki_o      [0.1, 20] 1/s^3 (may be 0)"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << "'" << s << "' not listed";
  }
  // The metric table: path, unit, the scenario kinds reporting it, and why an objective may not use a row.
  for (const char* s :
       {"  rmse                               m        tracking\n",
        "  effort                             N^2 s    step, tracking\n",
        "  channels.theta.iae                 rad s    step\n",
        "  summary.worst_direction_deg        deg      sweep (not for objectives: a direction",
        "  channels.phi.overshoot_pct         %        step (not for objectives: roll and pitch"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << "'" << s << "' not listed";
  }
  // The optimizer table: name, role, description.
  EXPECT_NE(r.out.find("  nlopt:bobyqa       refiner NLopt BOBYQA"), std::string::npos);
}

TEST_F(Cli, HelpAndVersionExitZero) {
  const Result help = Run({"--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("evaluate"), std::string::npos);
  EXPECT_NE(help.out.find("sweep"), std::string::npos);
  const Result sub_help = Run({"evaluate", "--help"});
  EXPECT_EQ(sub_help.code, 0);
  EXPECT_NE(sub_help.out.find("--controller"), std::string::npos);
  const Result version = Run({"--version"});
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.out.find("qtune"), std::string::npos);
}

TEST_F(Cli, EvaluateS1Table) {
  const Result r = Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const char* s : {"s1", "controller pid", "pid-pso", "reached_end", "rise_time", "settling_time",
                        "overshoot_pct", "iae", "itae", "position", "attitude", "phi", "theta", "psi",
                        // the published set is compared with the paper's Table 7
                        "published value", "paper", "deviation", "position.settling_time"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << "'" << s << "' not in the table:\n" << r.out;
  }
}

TEST_F(Cli, EvaluateS1Json) {
  const Result r =
      Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const json j = ParseJson(r);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.value("scenario", ""), "s1");
  EXPECT_EQ(j.value("controller", ""), "pid");
  EXPECT_EQ(j.value("parameters", ""), "pid-pso");
  ASSERT_TRUE(j.contains("simulation"));
  EXPECT_EQ(j["simulation"]["status"], "reached_end");
  EXPECT_EQ(j["simulation"]["t_end"], 10.0);
  EXPECT_GT(j["simulation"]["steps"].get<long>(), 0);
  // docs/model.md section 4 names.
  for (const char* ch : {"x", "y", "z", "phi", "theta", "psi"}) {
    SCOPED_TRACE(ch);
    ASSERT_TRUE(j["channels"].contains(ch));
    for (const char* k : {"rise_time", "settling_time", "overshoot_pct", "sse", "iae", "itae"}) {
      EXPECT_TRUE(j["channels"][ch].contains(k)) << k;
    }
  }
  ASSERT_TRUE(j["channels"]["x"]["rise_time"].is_number());
  EXPECT_GT(j["channels"]["x"]["rise_time"].get<double>(), 0.0);
  EXPECT_LT(j["channels"]["x"]["rise_time"].get<double>(), 10.0);
  EXPECT_TRUE(j["channels"]["phi"]["overshoot_pct"].is_null());  // docs/model.md: roll/pitch overshoot is null
  for (const char* agg : {"position", "attitude"}) {
    SCOPED_TRACE(agg);
    for (const char* k : {"rise_time", "settling_time", "overshoot_pct", "iae", "itae"}) {
      EXPECT_TRUE(j[agg].contains(k)) << k;
    }
  }
  ASSERT_TRUE(j["position"]["settling_time"].is_number());
  const double ts = j["position"]["settling_time"].get<double>();
  EXPECT_GT(ts, 0.0);
  EXPECT_LT(ts, 10.0);
  // Aggregate = max over x, y, z (docs/model.md section 4).
  double max_ts = 0.0;
  for (const char* ch : {"x", "y", "z"}) max_ts = std::max(max_ts, j["channels"][ch]["settling_time"].get<double>());
  EXPECT_EQ(ts, max_ts);
  // The published Table 7 row is attached for a published set.
  ASSERT_TRUE(j.contains("published"));
  EXPECT_TRUE(j["published"]["position"]["settling_time"].is_number());
}

TEST_F(Cli, EvaluateComparesTable9sRecoveryTimeOnThePapersOutputGrid) {
  // The paper samples D2's recovery on its 0.01 s output grid: its value is compared with qtune's on that
  // grid.
  const Result r = Run({"evaluate", "--params", "smc-pso", "--scenario", "d2", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ParseJson(r);
  ASSERT_TRUE(j.contains("published"));
  EXPECT_FALSE(j["published"].contains("recovery_time"));
  double paper = 0.0;
  const json table9 = json::parse(ReadAll(fs::path(QTUNE_SOURCE_DATA_DIR) / "published" / "table9_d2.json"));
  for (const auto& row : table9["rows"])
    if (row["controller"] == "smc" && row["set"] == "pso") paper = row["recovery_time"].get<double>();
  ASSERT_GT(paper, 0.0);
  EXPECT_EQ(j["published"]["recovery_time_output_grid"].get<double>(), paper);
  const Result t = Run({"evaluate", "--params", "smc-pso", "--scenario", "d2"});
  ASSERT_EQ(t.code, 0) << t.err;
  bool row = false;
  for (const std::string& line : Lines(t.out))
    if (line.rfind("recovery_time_output_grid ", 0) == 0 && line.find('%') != std::string::npos) row = true;
  EXPECT_TRUE(row) << "no comparison row for the output-grid recovery time:\n" << t.out;
}

TEST_F(Cli, EvaluateWithAParameterFileAndAScenarioFile) {
  const Result r = Run({"evaluate", "--controller", "smc", "--params",
                        (kFixtures / "params" / "smc-custom.json").string(), "--scenario",
                        (kFixtures / "scenarios" / "s1-short.json").string(), "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ParseJson(r);
  EXPECT_EQ(j.value("scenario", ""), "s1-short");
  EXPECT_EQ(j.value("controller", ""), "smc");
  EXPECT_EQ(j.value("parameters", ""), "smc-custom");
  EXPECT_EQ(j["simulation"]["status"], "reached_end");
  EXPECT_EQ(j["simulation"]["t_end"], 4.0);
  EXPECT_FALSE(j.contains("published"));  // not a published set (its values differ from smc-pso)
}

TEST_F(Cli, EvaluateD2Json) {
  const Result r =
      Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "d2", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ParseJson(r);
  EXPECT_EQ(j["simulation"]["status"], "reached_end");
  for (const char* k : {"rmse", "mae", "iae", "ise", "wind_rmse", "wind_max_error", "recovery_time", "tilt_max_deg",
                        "tilt_max_wind_deg", "effort", "effort_normalized"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  ASSERT_TRUE(j["rmse"].is_number());
  // Table 9, PID-PSO: RMSE 1.079 m (reproduced to 4-5 digits).
  EXPECT_NEAR(j["rmse"].get<double>(), 1.079, 0.005);
}

TEST_F(Cli, EvaluateWritesTheTrajectoryCsv) {
  const fs::path csv = dir_ / "s1.csv";
  const Result r = Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1", "--trajectory",
                        csv.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("reached_end"), std::string::npos);  // the table still goes to stdout
  ASSERT_TRUE(fs::exists(csv));
  const auto lines = Lines(ReadAll(csv));
  ASSERT_GT(lines.size(), 100u);
  // Every column names its unit (the 31 of a D1-style run with wind and normalized inputs).
  EXPECT_EQ(lines[0].rfind("t [s],X [m],Y [m],Z [m],Vx [m/s],", 0), 0u) << lines[0];
  for (const std::string& h : Split(lines[0], ','))
    EXPECT_EQ(h.back(), ']') << "no unit in column '" << h << "'";
  EXPECT_NE(lines[0].find(",U4 [N m],"), std::string::npos) << lines[0];
  const std::size_t columns = Split(lines[0], ',').size();
  EXPECT_EQ(columns, 31u);  // the 24 standard columns, the wind force (3) and the normalized inputs (4)
  double previous = -1.0;
  std::size_t bad_rows = 0, not_increasing = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto fields = Split(lines[i], ',');
    if (fields.size() != columns) {
      ++bad_rows;
      continue;
    }
    const double t = std::stod(fields[0]);
    if (!(t > previous)) ++not_increasing;
    previous = t;
  }
  EXPECT_EQ(bad_rows, 0u);
  EXPECT_EQ(not_increasing, 0u);
  EXPECT_EQ(std::stod(Split(lines[1], ',')[0]), 0.0);
  EXPECT_DOUBLE_EQ(previous, 10.0);  // the horizon
}

TEST_F(Cli, SweepJsonFourAzimuths) {
  const Result r = Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--azimuth-step", "90", "--format",
                        "json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "") << "--quiet must silence the progress";
  const json j = ParseJson(r);
  EXPECT_EQ(j.value("scenario", ""), "d3");
  EXPECT_EQ(j["azimuth_step_deg"], 90.0);
  EXPECT_EQ(j["disturbance_scale"], 1.0);
  ASSERT_TRUE(j["azimuths"].is_array());
  ASSERT_EQ(j["azimuths"].size(), 4u);
  const std::set<std::string> classes = {"stable",        "flipped",         "excursion_exceeded", "rate_exceeded",
                                         "not_recovered", "saturation_exceeded", "invalid"};
  for (std::size_t k = 0; k < 4; ++k) {
    SCOPED_TRACE(k);
    const json& a = j["azimuths"][k];
    EXPECT_EQ(a["azimuth_deg"], 90.0 * double(k));
    ASSERT_TRUE(a.contains("class"));
    EXPECT_TRUE(classes.count(a["class"].get<std::string>())) << a["class"];
    for (const char* key : {"tilt_max_deg", "excursion_max_deg", "rate_rp_max", "p_max", "q_max", "r_max",
                            "rate_max", "effort_diff", "saturation_pct", "recovery_time"}) {
      EXPECT_TRUE(a.contains(key)) << key;
    }
  }
  const json& s = j["summary"];
  ASSERT_TRUE(s["coverage_pct"].is_number());
  EXPECT_GE(s["coverage_pct"].get<double>(), 0.0);
  EXPECT_LE(s["coverage_pct"].get<double>(), 100.0);
  ASSERT_TRUE(s["sectors"].is_array());
  for (const auto& sec : s["sectors"]) {
    EXPECT_TRUE(sec.contains("class"));
    EXPECT_TRUE(sec.contains("from_deg"));
    EXPECT_TRUE(sec.contains("to_deg"));
  }
  for (const char* key : {"recovered_coverage_pct", "worst_tilt_deg", "worst_excursion_deg", "worst_direction_deg",
                          "max_saturation_pct", "worst_recovery_time", "effort_diff_mean"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  // Not the paper's 15 degree protocol: no published row.
  EXPECT_FALSE(j.contains("published"));
}

TEST_F(Cli, TablesForPeopleCarryUnits) {
  const Result s1 = Run({"evaluate", "--params", "pid-pso", "--scenario", "s1"});
  ASSERT_EQ(s1.code, 0) << s1.err;
  for (const char* h : {"rise_time [s]", "settling_time [s]", "overshoot_pct [%]", "iae [m s|rad s]", "rad/s"})
    EXPECT_NE(s1.out.find(h), std::string::npos) << h;
  const Result d2 = Run({"evaluate", "--params", "pid-pso", "--scenario", "d2"});
  ASSERT_EQ(d2.code, 0) << d2.err;
  EXPECT_NE(d2.out.find(" m\n"), std::string::npos);      // rmse, mae, ... [m]
  EXPECT_NE(d2.out.find(" m^2 s\n"), std::string::npos);  // ise
  const Result d3 = Run({"sweep", "--params", "pid-pso", "--azimuth-step", "180", "--quiet"});
  ASSERT_EQ(d3.code, 0) << d3.err;
  for (const char* h : {"azimuth [deg]", "rate_rp_max [rad/s]", "recovery_time [s]"})
    EXPECT_NE(d3.out.find(h), std::string::npos) << h;
}

TEST_F(Cli, SweepTableWithProgressOnStderr) {
  const Result r = Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--azimuth-step", "180"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("d3"), std::string::npos);
  EXPECT_EQ(r.out.find("azimuths, "), std::string::npos) << "progress must not go to stdout";
  // At most one line a second, and always the last azimuth's: a sweep under a second prints one line.
  const auto progress = Lines(r.err);
  ASSERT_GE(progress.size(), 1u) << r.err;
  ASSERT_LE(progress.size(), 2u) << r.err;
  EXPECT_EQ(progress.back().rfind("sweep: 2/2 azimuths, ", 0), 0u) << progress.back();
}

// ---------------------------------------------------------------------------------------------------------------
// Bad input

TEST_F(Cli, NoSubcommand) { ExpectError(Run({}), 2, {"subcommand"}); }

TEST_F(Cli, UnknownSubcommand) { ExpectError(Run({"frobnicate"}), 2, {"unknown subcommand 'frobnicate'"}); }

TEST_F(Cli, ParamsIsADirectory) {
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", dir_.string(), "--scenario", "s1"}), 1,
              {dir_.string(), "directory"});
}

TEST_F(Cli, UnknownController) {
  ExpectError(Run({"evaluate", "--controller", "mpc", "--params", "pid-pso", "--scenario", "s1"}), 1,
              {"'mpc'", "pid", "smc"});
  ExpectError(Run({"sweep", "--controller", "mpc", "--params", "smc-pso"}), 1, {"'mpc'"});
}

TEST_F(Cli, LqrAndHinfEvaluateWithTheirSynthesis) {
  Result r = Run({"evaluate", "--controller", "lqr", "--params", "lqr-pso", "--scenario", "s1", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_EQ(j["synthesis"]["status"], "ok");
  EXPECT_EQ(j["simulation"]["status"], "reached_end");
  r = Run({"evaluate", "--controller", "hinf", "--params", "hinf-pso", "--scenario", "s1", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["synthesis"]["status"], "ok");
  ASSERT_TRUE(j["synthesis"]["gamma"].is_number());
  EXPECT_NEAR(j["synthesis"]["gamma"].get<double>(), 1.01 * j["synthesis"]["gamma_opt"].get<double>(), 1e-9);
  EXPECT_LT(j["synthesis"]["closed_loop_norm"].get<double>(), j["synthesis"]["gamma"].get<double>());
  ExpectError(Run({"evaluate", "--controller", "lqr", "--params", "hinf-pso", "--scenario", "s1"}), 1,
              {"--controller lqr", "hinf"});
}

TEST_F(Cli, UnknownScenario) {
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s9"}), 1,
              {"'s9'", "s1", "d2"});
}

TEST_F(Cli, NonExistentScenarioFile) {
  const fs::path file = dir_ / "missing.json";
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", file.string()}), 1,
              {file.string()});
}

TEST_F(Cli, ScenarioFileWithAnUnknownKey) {
  const fs::path file = kFixtures / "scenarios" / "unknown-key.json";
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", file.string()}), 1,
              {file.string(), "'horizn'"});
}

TEST_F(Cli, WrongScenarioKindForTheSubcommand) {
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "d3"}), 1,
              {"d3", "qtune sweep"});
  ExpectError(Run({"sweep", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1"}), 1,
              {"s1", "qtune evaluate"});
}

TEST_F(Cli, UnknownPublishedSet) {
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-nope", "--scenario", "s1"}), 1,
              {"--params", "'pid-nope'", "pid-pso"});
}

TEST_F(Cli, NonExistentParameterFile) {
  const fs::path file = dir_ / "gains.json";
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", file.string(), "--scenario", "s1"}), 1,
              {file.string()});
}

TEST_F(Cli, MalformedParameterFile) {
  const fs::path file = kFixtures / "params" / "malformed.json";
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", file.string(), "--scenario", "s1"}), 1,
              {file.string(), "malformed JSON"});
}

TEST_F(Cli, IncompleteParameterFile) {
  const fs::path file = kFixtures / "params" / "incomplete.json";
  ExpectError(Run({"evaluate", "--controller", "smc", "--params", file.string(), "--scenario", "s1"}), 1,
              {file.string(), "missing parameter 'eps'"});
}

TEST_F(Cli, UnknownParameterInFile) {
  const fs::path file = kFixtures / "params" / "unknown-parameter.json";
  ExpectError(Run({"evaluate", "--controller", "smc", "--params", file.string(), "--scenario", "s1"}), 1,
              {file.string(), "'gamma'"});
}

TEST_F(Cli, NaNGainInParameterFile) {
  // JSON has no NaN: the literal token makes the file malformed.
  const fs::path file = kFixtures / "params" / "nan-gain.json";
  ExpectError(Run({"evaluate", "--controller", "smc", "--params", file.string(), "--scenario", "s1"}), 1,
              {file.string(), "malformed JSON"});
}

TEST_F(Cli, OverflowingGainInParameterFile) {
  const fs::path file = Write("huge.json", R"({"controller": "smc", "parameters": {"kp_o": 1e999, "ki_o": 0.1,
      "kd_o": 15.0, "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})");
  const Result r = Run({"evaluate", "--controller", "smc", "--params", file.string(), "--scenario", "s1"});
  ExpectError(r, 1, {file.string(), "1e999"});
}

TEST_F(Cli, NegativeGainInParameterFile) {
  const fs::path file = kFixtures / "params" / "negative-gain.json";
  ExpectError(Run({"evaluate", "--controller", "smc", "--params", file.string(), "--scenario", "s1"}), 1,
              {file.string(), "'k_smc'", "-730.898"});
  ExpectError(Run({"sweep", "--controller", "smc", "--params", file.string()}), 1, {file.string(), "'k_smc'"});
}

TEST_F(Cli, ParameterFileWithoutController) {
  const fs::path file = Write("no-controller.json", R"({"parameters": {"kp_o": 1.0}})");
  const Result r = Run({"evaluate", "--controller", "smc", "--params", file.string(), "--scenario", "s1"});
  ExpectError(r, 1, {file.string(), "'controller'"});
  // The file is named once, not "file: file: ...".
  EXPECT_EQ(r.err.find(file.string()), r.err.rfind(file.string())) << r.err;
}

TEST_F(Cli, ControllerDoesNotMatchTheParameterSet) {
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "smc-pso", "--scenario", "s1"}), 1,
              {"--controller pid", "smc-pso", "smc"});
  const fs::path file = kFixtures / "params" / "smc-custom.json";
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", file.string(), "--scenario", "s1"}), 1,
              {"--controller pid", file.string()});
}

TEST_F(Cli, UnknownOption) {
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1", "--frobnicate"}), 2,
              {"--frobnicate"});
}

TEST_F(Cli, MissingRequiredOption) {
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso"}), 2, {"--scenario"});
  ExpectError(Run({"sweep", "--controller", "smc"}), 2, {"--params"});
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario"}), 2, {"--scenario"});
}

TEST_F(Cli, AzimuthStepMustDivide360) {
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--azimuth-step", "7"}), 0,
              {"--azimuth-step", "7", "360"});
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--azimuth-step", "0"}), 0,
              {"--azimuth-step"});
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--azimuth-step", "-90"}), 0,
              {"--azimuth-step", "-90"});
}

TEST_F(Cli, AzimuthStepNaN) {
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--azimuth-step", "nan"}), 0,
              {"--azimuth-step", "nan"});
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--azimuth-step", "abc"}), 2,
              {"--azimuth-step", "abc"});
}

TEST_F(Cli, NegativeDisturbanceScale) {
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--disturbance-scale", "-1"}), 0,
              {"--disturbance-scale", "-1"});
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--disturbance-scale", "inf"}), 0,
              {"--disturbance-scale", "inf"});
}

TEST_F(Cli, UnknownFormat) {
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1", "--format", "xml"}),
              0, {"--format", "'xml'"});
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--format", "xml"}), 0, {"'xml'"});
}

TEST_F(Cli, TrajectoryInANonExistentDirectory) {
  const fs::path csv = dir_ / "no" / "such" / "dir" / "s1.csv";
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1", "--trajectory",
                   csv.string()}),
              1, {csv.string()});
  EXPECT_FALSE(fs::exists(csv));
}

TEST_F(Cli, DataDirectoryMissing) {
  // QTUNE_DATA_DIR pointing nowhere is bad input too, named in the message.
  const fs::path out = dir_ / "o.txt", err = dir_ / "e.txt";
  std::string cmd = "QTUNE_DATA_DIR=";
  cmd += Quote((dir_ / "nodata").string());
  cmd += ' ';
  cmd += Quote(QTUNE_EXE);
  cmd += " evaluate --controller pid --params pid-pso --scenario s1 >";
  cmd += Quote(out.string());
  cmd += " 2>";
  cmd += Quote(err.string());
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  r.out = ReadAll(out);
  r.err = ReadAll(err);
  ExpectError(r, 1, {(dir_ / "nodata").string(), "QTUNE_DATA_DIR"});
}



TEST_F(Cli, SynthLqrDoubleIntegrator) {
  // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: K = [1, sqrt 3] (closed form).
  const auto in = Write("di.json", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  const Result r = Run({"synth", "lqr", "--input", in.string(), "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_NEAR(j["K"][0][0].get<double>(), 1.0, 1e-10);
  EXPECT_NEAR(j["K"][0][1].get<double>(), std::sqrt(3.0), 1e-10);
  EXPECT_LT(j["residual"].get<double>(), 1e-10);
  ASSERT_EQ(j["closed_loop_poles"].size(), 2u);
  for (const auto& p : j["closed_loop_poles"]) EXPECT_LT(p[0].get<double>(), 0.0);
}

TEST_F(Cli, SynthCareReportsUnstabilizable) {
  // An unstable mode that B cannot reach: a status, exit 1, no crash.
  const auto in = Write("unstab.json", R"({"A": [[1, 0], [0, -1]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  const Result r = Run({"synth", "care", "--input", in.string(), "--format", "json"});
  EXPECT_EQ(r.code, 1);
  const json j = json::parse(r.out);
  EXPECT_NE(j["status"], "ok");
}

TEST_F(Cli, SynthForParameterSets) {
  Result r = Run({"synth", "hinf", "--params", "hinf-pso", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["controllability_rank"], 6);
  EXPECT_LT(j["closed_loop_norm"].get<double>(), j["gamma"].get<double>());
  r = Run({"synth", "lqr", "--params", "lqr-pso", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["K"].size(), 3u);
  EXPECT_EQ(j["K"][0].size(), 6u);
  r = Run({"synth", "pid", "--params", "pid-pso", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  j = json::parse(r.out);
  for (const char* ch : {"phi", "theta", "psi"}) EXPECT_TRUE(j["routh_hurwitz"][ch]["stable"].get<bool>()) << ch;
  r = Run({"synth", "hinf", "--params", "hinf-pso"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("gamma_opt"), std::string::npos);
}

TEST_F(Cli, SynthBadMatrices) {
  const auto ragged = Write("ragged.json", R"({"A": [[0, 1], [0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  ExpectError(Run({"synth", "lqr", "--input", ragged.string()}), 1, {ragged.string(), "'A'", "row 1"});
  const auto text = Write("text.json", R"({"A": [[0, "x"], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  ExpectError(Run({"synth", "lqr", "--input", text.string()}), 1, {text.string(), "'A'", "not a number"});
  const auto sizes = Write("sizes.json", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1], [2]], "Q": [[1, 0], [0, 1]], "R": [[1]]})");
  ExpectError(Run({"synth", "lqr", "--input", sizes.string()}), 1, {"B"});
  const auto indefinite = Write("r.json", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[-1]]})");
  ExpectError(Run({"synth", "lqr", "--input", indefinite.string()}), 1, {"R"});
  const auto missing = Write("missing.json", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "R": [[1]]})");
  ExpectError(Run({"synth", "care", "--input", missing.string()}), 1, {missing.string(), "'Q'"});
  ExpectError(Run({"synth", "lqr", "--input", missing.string(), "--params", "lqr-pso"}), 1, {"exactly one"});
  ExpectError(Run({"synth", "lqr", "--params", "smc-pso"}), 1, {"smc"});
  ExpectError(Run({"synth", "riccati", "--input", missing.string()}), 2, {"riccati"});
  // Laws without a linear analysis say so; --input is for the matrix problems only.
  ExpectError(Run({"synth", "smc", "--params", "smc-pso"}), 1,
              {"smc-pso", "'smc' set has no synthesis step"});
  ExpectError(Run({"synth", "so3", "--input", missing.string()}), 1, {"synth so3", "takes --params"});
}

}  // namespace

namespace {

TEST_F(Cli, SynthHinfOutputFeedbackFromMatrices) {
  // A first-order plant x' = -x + w + u, z = [x; u], y = x + w: gamma_opt found by bisection; the controller at
  // 1.01 gamma_opt has a closed-loop norm below gamma.
  const auto in = Write("of.json", R"({"A": [[-1]], "B1": [[1, 0]], "B2": [[1]], "C1": [[1], [0]], "C2": [[1]],
    "D11": [[0, 0], [0, 0]], "D12": [[0], [1]], "D21": [[0, 1]], "D22": [[0]], "mode": "output-feedback"})");
  const Result r = Run({"synth", "hinf", "--input", in.string(), "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_NEAR(j["gamma"].get<double>(), 1.01 * j["gamma_opt"].get<double>(), 1e-9);
  EXPECT_LT(j["closed_loop_norm"].get<double>(), j["gamma"].get<double>());
  for (const char* k : {"Ak", "Bk", "Ck", "Dk", "X", "Y"}) EXPECT_TRUE(j[k].is_array()) << k;
  // An explicit gamma below gamma_opt: a status, exit 1.
  const auto low = Write("low.json", R"({"A": [[-1]], "B1": [[1, 0]], "B2": [[1]], "C1": [[1], [0]], "C2": [[1]],
    "D11": [[0, 0], [0, 0]], "D12": [[0], [1]], "D21": [[0, 1]], "D22": [[0]], "mode": "output-feedback",
    "gamma": 0.01})");
  const Result bad = Run({"synth", "hinf", "--input", low.string(), "--format", "json"});
  EXPECT_EQ(bad.code, 1);
  EXPECT_EQ(json::parse(bad.out)["status"], "gamma_too_small");
  const auto mode = Write("mode.json", R"({"A": [[-1]], "B1": [[1, 0]], "B2": [[1]], "C1": [[1], [0]], "C2": [[1]],
    "D11": [[0, 0], [0, 0]], "D12": [[0], [1]], "D21": [[0, 1]], "D22": [[0]], "mode": "observer"})");
  ExpectError(Run({"synth", "hinf", "--input", mode.string()}), 1, {mode.string(), "'observer'"});
  // A misspelt key is an error, not a silent default; so is a tolerance outside (0, 1).
  const auto typo = Write("typo.json", R"({"A": [[-1]], "B1": [[1, 0]], "B2": [[1]], "C1": [[1], [0]], "C2": [[1]],
    "D11": [[0, 0], [0, 0]], "D12": [[0], [1]], "D21": [[0, 1]], "D22": [[0]], "gama": 3})");
  ExpectError(Run({"synth", "hinf", "--input", typo.string()}), 1, {typo.string(), "unknown key 'gama'"});
  const auto tol = Write("tol.json", R"({"A": [[-1]], "B1": [[1, 0]], "B2": [[1]], "C1": [[1], [0]], "C2": [[1]],
    "D11": [[0, 0], [0, 0]], "D12": [[0], [1]], "D21": [[0, 1]], "D22": [[0]], "gamma_rel_tol": 0})");
  ExpectError(Run({"synth", "hinf", "--input", tol.string()}), 1, {tol.string(), "'gamma_rel_tol'", "(0, 1)"});
  const auto lqr = Write("lqr.json", R"({"A": [[0]], "B": [[1]], "Q": [[1]], "R": [[1]], "gamma": 2})");
  ExpectError(Run({"synth", "lqr", "--input", lqr.string()}), 1, {lqr.string(), "unknown key 'gamma'"});
}

TEST_F(Cli, BadInputFoundByFuzzing) {
  // Each was a hang, an unbounded allocation, a leaked exception or a silently ignored input (black-box review,
  // 2026-12-12); each is now a one-line error naming the input.
  const fs::path data(QTUNE_SOURCE_DATA_DIR);
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1", "--sample-spacing",
                   "1e-7"}),
              1, {"sample_spacing", "1e+07 samples"});
  ExpectError(Run({"sweep", "--controller", "smc", "--params", "smc-pso", "--quiet", "--azimuth-step", "0.001"}), 1,
              {"azimuth step", "0.001"});
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "/dev/zero", "--scenario", "s1"}), 1,
              {"/dev/zero", "larger than 64 MiB"});
  json params = json::parse(ReadAll(data / "params" / "pid-pso.json"));
  params["bogus"] = 1;
  const auto extra = Write("extra.json", params.dump());
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", extra.string(), "--scenario", "s1"}), 1,
              {extra.string(), "'bogus'"});
  json d1 = json::parse(ReadAll(data / "scenarios" / "d1.json"));
  d1["disturbance"].erase("force");
  const auto windless = Write("windless.json", d1.dump());
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", windless.string()}), 1,
              {windless.string(), "'force'"});
  d1 = json::parse(ReadAll(data / "scenarios" / "d1.json"));
  d1["disturbance"]["t_on"] = 100.0;
  const auto late = Write("late.json", d1.dump());
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", late.string()}), 1,
              {late.string(), "t_on", "never act"});
  d1 = json::parse(ReadAll(data / "scenarios" / "d1.json"));
  d1["notes"] = 5;
  const auto notes = Write("notes.json", d1.dump());
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", notes.string()}), 1,
              {notes.string(), "'notes' must be a string"});
  json d2 = json::parse(ReadAll(data / "scenarios" / "d2.json"));
  d2["integrator"]["output_interval"] = 1e-9;  // used to loop for days in the recovery-grid check
  const auto grid = Write("grid.json", d2.dump());
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", grid.string()}), 1,
              {grid.string(), "output_interval"});
  json pid = json::parse(ReadAll(data / "params" / "pid-pso.json"));
  pid["name"] = "evil\nname\x1b[2J";
  const auto evil = Write("evil.json", pid.dump());
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", evil.string(), "--scenario", "s1"}), 1,
              {evil.string(), "control characters"});
  json plant = json::parse(ReadAll(data / "plant" / "table2.json"));
  plant["tau_rp_max"] = 99.0;
  const auto tau = Write("tau.json", plant.dump());
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1", "--plant",
                   tau.string()}),
              1, {tau.string(), "tau_rp_max"});
  ExpectError(Run({"optimize", "--problem", "sphere-999", "--optimizer", "pso", "--population", "1000000"}),
              2, {"--population", "1e7"});
  ExpectError(Run({"objective", "--controller", "pid", "--params", "pid-pso", "--scenario", ""}), 2, {"--scenario"});
  fs::create_directories(dir_ / "blocked" / "summary.json");  // a directory where a file will go: found before the run
  ExpectError(Run({"optimize", "--problem", "sphere-2", "--optimizer", "pso", "--out", (dir_ / "blocked").string()}), 1,
              {"summary.json", "not a file"});
  ExpectError(Run({"objective", "--controller", "pid", "--params", "pid-pso", "--scenario",
                   (data / "scenarios" / "d3.json").string()}),
              1, {"d3.json", "J is defined on step scenarios", "not on d3 (sweep)"});
  // A run that finished no evaluation has no best point: exit 1 with a line on stderr, no best-params.json.
  const Result none = Run({"optimize", "--controller", "pid", "--optimizer", "rcga", "--budget", "60",
                           "--time-limit", "1e-9", "--quiet", "--out", (dir_ / "none").string()});
  EXPECT_EQ(none.code, 1) << none.err;
  EXPECT_NE(none.err.find("no evaluation finished"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(dir_ / "none" / "best-params.json"));
  json s1 = json::parse(ReadAll(data / "scenarios" / "s1.json"));
  s1["sweep"] = json::object();
  const auto mixed = Write("mixed.json", s1.dump());
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", mixed.string()}), 1,
              {mixed.string(), "'sweep' applies only to sweep scenarios"});
  const auto mode = Write("mode3.json", R"({"A": [[-1]], "B1": [[1, 0]], "B2": [[1]], "C1": [[1], [0]], "C2": [[1]],
    "D11": [[0, 0], [0, 0]], "D12": [[0], [1]], "D21": [[0, 1]], "D22": [[0]], "mode": 3})");
  ExpectError(Run({"synth", "hinf", "--input", mode.string()}), 1, {mode.string(), "'mode' must be a string"});
  ExpectError(Run({"synth", "hinf", "--input", mode.string(), "--plant", "x.json"}), 1, {"--plant applies to --params"});
  ExpectError(Run({"synth", "lqr", "--input", dir_.string()}), 1, {dir_.string(), "is a directory"});
  const auto sizes = Write("sizes.json", R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0, 0], [0, 1, 0]], "R": [[1]]})");
  ExpectError(Run({"synth", "lqr", "--input", sizes.string()}), 1, {sizes.string(), "Q"});
  ExpectError(Run({"optimize", "--problem", "rosenbrock-1", "--optimizer", "pso"}), 1, {"rosenbrock-1", "dimension"});
  ExpectError(Run({"optimize", "--problem", "sphere-100000", "--optimizer", "pso"}), 1, {"sphere-100000", "[1, 999]"});
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", std::string(300, 'x'), "--scenario", "s1"}),
              1, {"--params", "unknown parameter set 'xxxx", "or a file path"});
  ExpectError(Run({"evaluate", "--controller", "smc\nINJECTED", "--params", "smc-pso", "--scenario", "s1"}), 0,
              {"smc\\nINJECTED"});
}

TEST_F(Cli, SynthHinfPublishedExamplesInData) {
  // data/synth/: the published gamma_opt of Benner, Byers, Mehrmann & Xu (2007), Sec. 6, through the CLI at a
  // bracket of relative width 1e-10 (the library test, tests/control/hinf_test.cc, has the same examples).
  const std::vector<std::pair<std::string, double>> published = {
      {"6.1", 7.853923684022}, {"6.2", 0.5}, {"6.3", 0.8062257748299}, {"6.4", 3.0}};
  for (const auto& [example, gamma_opt] : published) {
    const fs::path src = fs::path(QTUNE_SOURCE_DATA_DIR) / "synth" / ("bbmx07-example-" + example + ".json");
    json in = json::parse(ReadAll(src));
    in["gamma_rel_tol"] = 1e-10;
    const auto file = Write("example.json", in.dump());
    const Result r = Run({"synth", "hinf", "--input", file.string(), "--format", "json"});
    ASSERT_EQ(r.code, 0) << example << ": " << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["status"], "ok") << example;
    EXPECT_NEAR(j["gamma_opt"].get<double>(), gamma_opt, 2e-10 * gamma_opt) << example;
    EXPECT_LE(j["gamma_lower"].get<double>(), gamma_opt * (1.0 + 1e-12)) << example;
    EXPECT_LT(j["closed_loop_norm"].get<double>(), j["gamma"].get<double>()) << example;
    EXPECT_EQ(j["gamma_tests_inconclusive"], 0) << example;
  }
  // The SB10FD example at its own gamma = 15.
  const Result r = Run({"synth", "hinf", "--input",
                        (fs::path(QTUNE_SOURCE_DATA_DIR) / "synth" / "slicot-sb10fd-example.json").string(),
                        "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["gamma"], 15.0);
  EXPECT_NEAR(j["Dk"][0][0].get<double>(), 0.0554, 6e-5);
  EXPECT_NEAR(j["Dk"][1][0].get<double>(), -0.3195, 6e-5);
}

}  // namespace

namespace {

TEST_F(Cli, FailedSynthesisReportsStatusNotNumbers) {
  // Valid (positive, finite) but extreme weights whose synthesis cannot succeed: a status, exit 1, nothing
  // simulated, and null metrics (never made-up numbers, docs/model.md section 4).
  const auto hinf = Write("hinf-tiny.json", R"({"controller": "hinf", "parameters": {"kp_o": 40, "ki_o": 0.1,
    "kd_o": 16.084, "wa_phi": 400, "wa_theta": 319.36, "wa_psi": 211.04, "wr_p": 0.1, "wr_q": 20, "wr_r": 10.37,
    "wu_2": 1e-160, "wu_3": 1.935, "wu_4": 1.825}})");
  Result r = Run({"evaluate", "--controller", "hinf", "--params", hinf.string(), "--scenario", "d2", "--format", "json"});
  EXPECT_EQ(r.code, 1);
  json j = json::parse(r.out);
  EXPECT_NE(j["synthesis"]["status"], "ok");
  EXPECT_TRUE(j["synthesis"]["gamma"].is_null());
  EXPECT_EQ(j["simulation"]["status"], "not_run");
  EXPECT_TRUE(j["rmse"].is_null());
  r = Run({"sweep", "--controller", "hinf", "--params", hinf.string(), "--format", "json", "--quiet"});
  EXPECT_EQ(r.code, 1);
  j = json::parse(r.out);
  EXPECT_TRUE(j["summary"].is_null());
  EXPECT_TRUE(j["azimuths"].empty());
  const auto lqr = Write("lqr-tiny.json", R"({"controller": "lqr", "parameters": {"kp_o": 30, "ki_o": 0.1,
    "kd_o": 12.85, "q_phi": 191.46, "q_theta": 199.91, "q_psi": 52.1, "q_p": 0.16, "q_q": 0.1, "q_r": 1.98,
    "r_2": 1e-300, "r_3": 0.58, "r_4": 0.35}})");
  r = Run({"evaluate", "--controller", "lqr", "--params", lqr.string(), "--scenario", "s1", "--format", "json"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(json::parse(r.out)["synthesis"]["status"], "numerical_failure");
}

TEST_F(Cli, DuplicateKeysAreRejected) {
  const auto dup = Write("dup.json", R"({"controller": "pid", "parameters": {"kp_o": 5, "kp_o": 1e9}})");
  ExpectError(Run({"evaluate", "--controller", "pid", "--params", dup.string(), "--scenario", "s1"}), 1,
              {dup.string(), "'kp_o'", "twice"});
  const auto m = Write("m.json", R"({"A": [[0]], "A": [[1]], "B": [[1]], "Q": [[1]], "R": [[1]]})");
  ExpectError(Run({"synth", "care", "--input", m.string()}), 1, {m.string(), "'A'", "twice"});
}

TEST_F(Cli, SweepWithNumericallyFailedAzimuthsExitsNonZero) {
  // A sweep scenario whose RHS cap is far too small: every azimuth is invalid, and the exit code says so.
  std::ifstream in(std::string(QTUNE_SOURCE_DATA_DIR) + "/scenarios/d3.json");
  json d3 = json::parse(in);
  d3["integrator"]["max_rhs_calls"] = 50;
  const auto file = Write("d3-capped.json", d3.dump());
  const Result r = Run({"sweep", "--controller", "pid", "--params", "pid-pso", "--scenario", file.string(),
                        "--azimuth-step", "180", "--format", "json", "--quiet"});
  EXPECT_EQ(r.code, 1);
  const json j = json::parse(r.out);
  for (const auto& a : j["azimuths"]) {
    EXPECT_EQ(a["class"], "invalid");
    EXPECT_EQ(a["simulation"]["status"], "rhs_call_cap");
  }
}

TEST_F(Cli, NoPaperComparisonOutsideThePaperProtocol) {
  const Result r = Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "d2", "--rtol",
                        "1e-6", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(json::parse(r.out).contains("published"));
}

TEST_F(Cli, ObjectiveOfPublishedSets) {
  Result r = Run({"objective", "--controller", "smc", "--params", "smc-pso", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  const auto& o = j["objective"];
  EXPECT_NEAR(o["total"].get<double>(),
              o["tracking"].get<double>() + o["overshoot_penalty"].get<double>() +
                  o["settling_penalty"].get<double>() + o["rate_penalty"].get<double>(),
              1e-9);
  r = Run({"objective", "--controller", "pid", "--params", "pid-baseline"});  // partly outside Table 3: still scored
  EXPECT_EQ(r.code, 0) << r.err;
  ExpectError(Run({"objective", "--controller", "pid", "--params", "smc-pso"}), 1, {"--controller pid"});
}

}  // namespace

namespace {

std::vector<std::string> TraceRowsWithoutTime(const fs::path& csv) {
  // index,cost,status,best_cost,seconds,...: drop the wall-time column, keep the rest verbatim.
  std::ifstream in(csv);
  std::vector<std::string> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() > 4) cells.erase(cells.begin() + 4);
    std::string joined;
    for (const auto& c : cells) joined += c + ",";
    rows.push_back(joined);
  }
  return rows;
}

TEST_F(Cli, OptimizeWritesTraceSummaryAndParameters) {
  const fs::path out = dir_ / "run";
  const Result r = Run({"optimize", "--controller", "smc", "--optimizer", "pso", "--budget", "37", "--seed", "3",
                        "--threads", "2", "--out", out.string(), "--format", "json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["evaluations"], 37);
  EXPECT_EQ(TraceRowsWithoutTime(out / "trace.csv").size(), 38u);  // header + one row per evaluation
  std::ifstream s(out / "summary.json");
  EXPECT_EQ(json::parse(s)["best_cost"], j["best_cost"]);
  // The best parameters are a parameter file that evaluate accepts.
  const Result e = Run({"evaluate", "--controller", "smc", "--params", (out / "best-params.json").string(),
                        "--scenario", "s1"});
  EXPECT_EQ(e.code, 0) << e.err;
}

// The first real user's task: tune PID-PID for the D2 helix RMSE from the command line, compare optimizers on
// it, and score the result with the same objective.
TEST_F(Cli, OptimizeAndCompareOnAnyScenarioWithAnObjective) {
  const fs::path out = dir_ / "d2";
  const Result r = Run({"optimize", "--controller", "pid", "--objective", "d2-rmse", "--optimizer", "pso",
                        "--budget", "12", "--population", "6", "--threads", "2", "--out", out.string(), "--format",
                        "json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["problem"], "pid-pid:d2-rmse");
  EXPECT_EQ(j["evaluations"], 12);
  ASSERT_TRUE(j["best_metrics"].contains("rmse"));
  EXPECT_EQ(j["best_cost"], j["best_metrics"]["rmse"]);
  // The best set scored by `objective` with the same objective gives the same value, as `total`.
  const Result o = Run({"objective", "--params", (out / "best-params.json").string(), "--objective", "d2-rmse",
                        "--format", "json"});
  ASSERT_EQ(o.code, 0) << o.err;
  const json oj = json::parse(o.out);
  EXPECT_EQ(oj["objective"]["total"], j["best_cost"]);
  EXPECT_EQ(oj["scenario"], "d2");
  // ... and `evaluate` on D2 reports that RMSE.
  const Result e = Run({"evaluate", "--params", (out / "best-params.json").string(), "--scenario", "d2", "--format",
                        "json"});
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_EQ(json::parse(e.out)["rmse"], j["best_cost"]);
  // compare on a different scenario than the objective's own: J on D1.
  const Result c = Run({"compare", "--controller", "so3", "--scenario", "d1", "--optimizers", "pso,rcga", "--budget",
                        "6", "--population", "3", "--format", "json", "--quiet"});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_NE(c.out.find("pid-so3:j@d1"), std::string::npos) << c.out;
  // Misuse: J on a tracking scenario, a metric of another kind, --objective with a test function.
  ExpectError(Run({"optimize", "--controller", "pid", "--scenario", "d2", "--optimizer", "pso"}), 1,
              {"--objective/--scenario", "J is defined on step scenarios"});
  ExpectError(Run({"optimize", "--controller", "pid", "--objective", "d2-rmse", "--scenario", "d3", "--optimizer",
                   "pso"}), 1, {"reports no metric 'rmse'"});
  ExpectError(Run({"optimize", "--problem", "sphere-2", "--objective", "j", "--optimizer", "pso"}), 1,
              {"apply to --controller"});
  ExpectError(Run({"objective", "--params", "pid-pso", "--objective", "nope"}), 1, {"--objective", "'nope'"});
}

// An objective's metric names are the paths of evaluate's and sweep's JSON output: every one of them is there.
TEST_F(Cli, EveryObjectiveMetricIsAPathOfTheReportedJson) {
  for (const auto& [kind, command, scenario] :
       {std::tuple{qtune::sim::MetricsKind::kStep, "evaluate", "s1"},
        std::tuple{qtune::sim::MetricsKind::kTracking, "evaluate", "d2"},
        std::tuple{qtune::sim::MetricsKind::kSweep, "sweep", "d3"}}) {
    const Result r = Run({command, "--params", "lqr-pso", "--scenario", scenario, "--format", "json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const json doc = json::parse(r.out);
    for (const std::string& name : qtune::problems::MetricNames(kind)) {
      std::string pointer = "/" + name;
      for (char& c : pointer) if (c == '.') c = '/';
      EXPECT_TRUE(doc.contains(json::json_pointer(pointer))) << scenario << ": " << name;
    }
  }
}

TEST_F(Cli, ObjectiveReportsWeightedSumsAsTotal) {
  const Result r = Run({"objective", "--params", "so3-baseline", "--objective", "d3-worst-tilt", "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  const Result s = Run({"sweep", "--params", "so3-baseline", "--scenario", "d3", "--format", "json"});
  ASSERT_EQ(s.code, 0) << s.err;
  const json sj = json::parse(s.out);
  EXPECT_EQ(j["objective"]["total"], sj["summary"]["worst_tilt_deg"]);  // full coverage: no penalty
  EXPECT_EQ(sj["summary"]["coverage_pct"], 100.0);
  EXPECT_EQ(j["objective"]["summary.worst_tilt_deg"], sj["summary"]["worst_tilt_deg"]);
}

TEST_F(Cli, OptimizeIsIndependentOfTheThreadCount) {
  const fs::path a = dir_ / "a", b = dir_ / "b";
  for (const auto& [dir, threads] : {std::pair{a, "1"}, std::pair{b, "2"}}) {
    const Result r = Run({"optimize", "--problem", "rastrigin-3", "--optimizer", "rcga", "--budget", "200",
                          "--seed", "11", "--threads", threads, "--out", dir.string(), "--quiet"});
    ASSERT_EQ(r.code, 0) << r.err;
  }
  EXPECT_EQ(TraceRowsWithoutTime(a / "trace.csv"), TraceRowsWithoutTime(b / "trace.csv"));
}

TEST_F(Cli, OptimizeBadInput) {
  ExpectError(Run({"optimize", "--controller", "pid", "--optimizer", "simplex"}), 1, {"'simplex'"});
  ExpectError(Run({"optimize", "--controller", "mpc", "--optimizer", "pso"}), 1, {"'mpc'"});
  // Out-of-range integers are command-line errors (exit 2), checked on the text: no silent saturation.
  ExpectError(Run({"optimize", "--controller", "pid", "--optimizer", "pso", "--budget", "0"}), 2, {"--budget"});
  ExpectError(Run({"optimize", "--problem", "sphere-2", "--optimizer", "pso", "--threads", "0"}), 2, {"--threads"});
  ExpectError(Run({"optimize", "--problem", "sphere-2", "--optimizer", "pso", "--budget", "99999999999999999999"}), 2,
              {"--budget", "99999999999999999999"});
  ExpectError(Run({"optimize", "--problem", "sphere-2", "--optimizer", "pso", "--seed", "18446744073709551616"}), 2,
              {"--seed"});
  ExpectError(Run({"optimize", "--problem", "sphere-2", "--optimizer", "pso", "--population", "100000000"}), 2,
              {"--population"});
  ExpectError(Run({"optimize", "--problem", "sphere-2", "--optimizer", "pso", "--out", ""}), 2, {"--out"});
  ExpectError(Run({"optimize", "--optimizer", "pso"}), 1, {"exactly one"});
  ExpectError(Run({"optimize", "--problem", "sphere-2", "--optimizer", "pso", "--out", "/proc/qtune-no"}), 1,
              {"--out", "/proc/qtune-no"});
}

}  // namespace

namespace {

TEST_F(Cli, CompareSideBySideWithConvergenceCsv) {
  const fs::path out = dir_ / "cmp";
  const Result r = Run({"compare", "--problem", "sphere-3", "--optimizers", "rcga,pso,nlopt:crs2,pso+bobyqa",
                        "--budget", "120", "--seed", "4", "--out", out.string(), "--format", "json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["runs"].size(), 4u);
  for (const auto& run : j["runs"]) EXPECT_LE(run["evaluations"].get<long>(), 120) << run["optimizer"];
  std::ifstream csv(out / "convergence.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header, "evaluations,rcga,pso,nlopt:crs2,pso+bobyqa");
  long rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 120);
  EXPECT_TRUE(fs::exists(out / "pso_bobyqa.csv"));
  ExpectError(Run({"compare", "--problem", "sphere", "--optimizers", "pso,foo"}), 1, {"'foo'"});
  ExpectError(Run({"compare", "--problem", "sphere", "--optimizers", "pso,"}), 1, {"empty name"});
  ExpectError(Run({"compare", "--problem", "sphere", "--optimizers", "pso,pso"}), 1, {"'pso' appears twice"});
  ExpectError(Run({"compare", "--problem", "sphere", "--optimizers", "pso,,rcga"}), 1, {"--optimizers", "empty"});
  ExpectError(Run({"compare", "--controller", "pid", "--optimizers", "bobyqa+pso"}), 1, {"bobyqa+pso", "global"});
}

}  // namespace

namespace {

TEST_F(Cli, ReproduceRunsTheWholeStudy) {
  // The 8 budget-matched tuning runs and the evaluations of the selected sets (about 30 s on 2 cores).
  const fs::path out = dir_ / "repro";
  const Result r = Run({"reproduce", "--out", out.string(), "--threads", "2", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* table : {"Table 6", "Table 7", "Table 8", "Table 9", "Table 10"})
    EXPECT_NE(r.out.find(table), std::string::npos) << table;
  std::ifstream in(out / "reproduce.json");
  const json j = json::parse(in);
  for (const char* c : {"pid", "lqr", "hinf", "smc"}) {
    const json& f = j["families"][c];
    const double rcga = f["rcga"]["best_j"].get<double>(), pso = f["pso"]["best_j"].get<double>();
    EXPECT_EQ(f["selected"], rcga <= pso ? "rcga" : "pso") << c;
    EXPECT_LT(std::min(rcga, pso), f["baseline_j"].get<double>()) << c;  // tuning beats the baseline
    EXPECT_EQ(f["rcga"]["evaluations"], std::string(c) == "hinf" ? 300 : 600) << c;  // Sec. 2.5.3 budgets
    EXPECT_EQ(f["pso"]["evaluations"], f["rcga"]["evaluations"]) << c;
    EXPECT_EQ(f["d2"]["simulation"]["status"], "reached_end") << c;
  }
  EXPECT_TRUE(fs::exists(out / "trace-smc-pso.csv"));
}

TEST_F(Cli, ReproduceOnAShortBudgetPrintsAndWritesWhatTheLibraryReturns) {
  // The short form of ReproduceRunsTheWholeStudy (which the sanitized pass leaves out): 30 evaluations per
  // run.
  const fs::path out = dir_ / "repro-short";
  const Result r = Run({"reproduce", "--out", out.string(), "--budget", "30", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");  // --quiet
  EXPECT_NE(r.out.find("seed 1, 30 evaluations per run instead of the paper's budgets"), std::string::npos)
      << r.out;
  std::ifstream in(out / "reproduce.json");
  const json j = json::parse(in);
  EXPECT_EQ(j["budget"], 30);
  ASSERT_EQ(j["tables"].size(), 5u);
  for (const auto& t : j["tables"])
    for (const auto& row : t["rows"])
      for (const auto& v : row["values"])
        if (!v["deviation"].is_null()) {
          EXPECT_EQ(v["deviation"].get<double>(), v["qtune"].get<double>() - v["paper"].get<double>());
        }
  for (const char* c : {"pid", "lqr", "hinf", "smc"}) {
    const json& f = j["families"][c];
    EXPECT_EQ(f["rcga"]["evaluations"], 30) << c;
    const std::string set = fmt::format("{}-{}-seed1.json", c, f["selected"].get<std::string>());
    EXPECT_TRUE(fs::exists(out / set)) << set;
    EXPECT_TRUE(fs::exists(out / fmt::format("trace-{}-pso.csv", c))) << c;
  }
  ExpectError(Run({"reproduce", "--budget", "0"}), 2, {"--budget"});
}

// The example plug-in (examples/pd_plugin, built by qtune_add_plugin against no qtune library) adds a
// controller, an optimizer and a metric; each is then usable wherever the shipped ones are.
TEST_F(Cli, APluginAddsAControllerAnOptimizerAndAMetricToEveryCommand) {
  const std::string plugin = QTUNE_EXAMPLE_PLUGIN;
  const std::string params = std::string(QTUNE_EXAMPLE_PLUGIN_DIR) + "/pd-example.json";
  // Without it, the set's controller is unknown.
  ExpectError(Run({"evaluate", "--params", params, "--scenario", "s1"}), 1, {"unknown controller 'pd'"});

  const Result e =
      Run({"evaluate", "--plugin", plugin, "--params", params, "--scenario", "s1", "--format", "json"});
  ASSERT_EQ(e.code, 0) << e.err;
  const json j = ParseJson(e);
  EXPECT_EQ(j["controller"], "pd");
  EXPECT_EQ(j["simulation"]["status"], "reached_end");
  // The plug-in's metric, against the two reported values it is defined from.
  EXPECT_DOUBLE_EQ(j["effort_rate"].get<double>(),
                   j["effort"].get<double>() / j["simulation"]["t_end"].get<double>());

  // An objective on the plug-in's metric (after the subcommand, --plugin=PATH form).
  const fs::path objective =
      Write("effort.json", R"({"kind": "weighted_sum", "name": "effort-rate", "scenario": "s1",
    "terms": [{"metric": "effort_rate", "weight": 2.0}], "failure_penalty": 1e6})");
  const Result o = Run({"objective", "--params", params, "--objective", objective.string(), "--format",
                        "json", "--plugin=" + plugin});
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_DOUBLE_EQ(ParseJson(o)["cost"].get<double>(), 2.0 * j["effort_rate"].get<double>());

  // Listed, and in --help's list of controllers (the plug-in is loaded before the parser is built).
  const Result list = Run({"--plugin", plugin, "list"});
  ASSERT_EQ(list.code, 0) << list.err;
  for (const char* name : {"pid-pd", "random-search", "effort_rate"})
    EXPECT_NE(list.out.find(name), std::string::npos) << name;
  const Result help = Run({"--plugin", plugin, "evaluate", "--help"});
  EXPECT_NE(help.out.find("so3 or pd"), std::string::npos) << help.out;

  // Tuned by the plug-in's optimizer: deterministic whatever the thread count.
  std::string best[2];
  for (int threads : {1, 2}) {
    const Result t =
        Run({"optimize", "--plugin", plugin, "--controller", "pd", "--optimizer", "random-search", "--budget",
             "40", "--seed", "5", "--threads", std::to_string(threads), "--quiet", "--format", "json"});
    ASSERT_EQ(t.code, 0) << t.err;
    const json r = ParseJson(t);
    EXPECT_EQ(r["optimizer"], "random-search");
    EXPECT_EQ(r["evaluations"], 40);
    ASSERT_TRUE(r["best_cost"].is_number());
    best[threads - 1] = r["best_cost"].dump();
  }
  EXPECT_EQ(best[0], best[1]);

  // The envelope, and a small study, through QTUNE_PLUGINS this time.
  ::setenv("QTUNE_PLUGINS", (":" + plugin + ":").c_str(), 1);  // empty entries are skipped
  const Result env = Run({"envelope", "--params", params, "--azimuth-step", "90", "--format", "json"});
  const fs::path spec = Write("pd-study.json", R"({"name": "pd-study", "problems": ["pd"],
    "optimizers": ["random-search", "pso"], "seeds": [1, 2], "budget": 60})");
  const Result study = Run({"study", "run", spec.string(), "--out", (dir_ / "study").string(), "--quiet"});
  ::unsetenv("QTUNE_PLUGINS");
  ASSERT_EQ(env.code, 0) << env.err;
  EXPECT_EQ(ParseJson(env)["azimuths"].size(), 4u);
  ASSERT_EQ(study.code, 0) << study.err;
  const Result report = Run({"study", "report", (dir_ / "study").string()});  // reading needs no plug-in
  ASSERT_EQ(report.code, 0) << report.err;
  EXPECT_NE(report.out.find("4/4 runs finished"), std::string::npos) << report.out;
  EXPECT_NE(report.out.find("random-search"), std::string::npos) << report.out;

  // Bad plug-ins: one line each, naming the path.
  ExpectError(Run({"--plugin", (dir_ / "none.so").string(), "list"}), 1, {"none.so: no such plug-in file"});
  ExpectError(Run({"--plugin", spec.string(), "list"}), 1, {"pd-study.json: cannot load the plug-in"});
  ExpectError(Run({"--plugin", plugin, "--plugin", plugin, "list"}), 1, {"already loaded"});
  // The same plug-in under another path registers 'pd' twice: its registration fails, and says why.
  const fs::path copy = dir_ / "copy.so";
  fs::copy_file(plugin, copy);
  ExpectError(Run({"--plugin", plugin, "--plugin", copy.string(), "list"}), 1,
              {"copy.so: the plug-in's registration failed:", "pd"});
}

TEST_F(Cli, ControllerDefaultsToTheParameterSetsAndCrs2NeedsNoPrefix) {
  // --controller was required even where --params names a set of a known controller.
  const Result e = Run({"evaluate", "--params", "pid-pso", "--scenario", "s1", "--format", "json"});
  ASSERT_EQ(e.code, 0) << e.err;
  const Result given = Run({"evaluate", "--controller", "pid", "--params", "pid-pso", "--scenario", "s1", "--format", "json"});
  ASSERT_EQ(given.code, 0) << given.err;
  EXPECT_EQ(e.out, given.out);
  ExpectError(Run({"evaluate", "--controller", "smc", "--params", "pid-pso", "--scenario", "s1"}), 1, {"does not match"});
  // Library messages name the set; the command line adds the option.
  ExpectError(Run({"objective", "--params", "pid-nothing"}), 1, {"--params", "'pid-nothing'"});
  // crs2 without the nlopt: prefix, as bobyqa already was.
  const Result c = Run({"optimize", "--problem", "sphere-2", "--optimizer", "crs2", "--budget", "50", "--quiet"});
  EXPECT_EQ(c.code, 0) << c.err;
  // A command-line error names the subcommand's help.
  const Result h = Run({"optimize", "--problem", "sphere-2"});
  EXPECT_NE(h.err.find("qtune optimize --help"), std::string::npos) << h.err;
}

TEST_F(Cli, CompareShowsBestParametersAndTakesAPopulation) {
  const Result r = Run({"compare", "--problem", "sphere-3", "--optimizers", "rcga,pso", "--budget", "120",
                        "--population", "8", "--format", "json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ParseJson(r);
  EXPECT_EQ(j["population"], 8);
  for (const auto& run : j["runs"]) {
    ASSERT_TRUE(run.contains("best_parameters"));
    EXPECT_EQ(run["best_parameters"].size(), 3u);
  }
  // Another population gives another run (it used to be fixed at 30).
  const Result other = Run({"compare", "--problem", "sphere-3", "--optimizers", "rcga,pso", "--budget", "120",
                            "--population", "12", "--format", "json", "--quiet"});
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_NE(ParseJson(other)["runs"][1]["best_cost"], j["runs"][1]["best_cost"]);
  const Result table = Run({"compare", "--problem", "sphere-3", "--optimizers", "rcga,pso", "--budget", "60", "--quiet"});
  ASSERT_EQ(table.code, 0) << table.err;
  EXPECT_NE(table.out.find("best parameters"), std::string::npos) << table.out;
}

TEST_F(Cli, CompareShowsTheCostsPartsTheShippedSetsAndTheBox) {
  const Result r = Run({"compare", "--controller", "smc", "--optimizers", "rcga,pso", "--budget", "60",
                        "--format", "json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ParseJson(r);
  // The shipped sets' J on the same problem, against qtune objective's J of the same sets.
  ASSERT_EQ(j["reference_sets"].size(), 3u);
  for (const auto& ref : j["reference_sets"]) {
    const Result o = Run({"objective", "--params", ref["set"].get<std::string>(), "--format", "json"});
    ASSERT_EQ(o.code, 0) << o.err;
    EXPECT_EQ(ref["cost"], ParseJson(o)["cost"]) << ref["set"];
  }
  for (const auto& run : j["runs"]) {
    // J's parts add up to the best J (Sec. 2.5.2: tracking plus the three penalties).
    const json& m = run["best_metrics"];
    EXPECT_NEAR(m["tracking"].get<double>() + m["overshoot_penalty"].get<double>() +
                    m["settling_penalty"].get<double>() + m["rate_penalty"].get<double>(),
                run["best_cost"].get<double>(), 1e-9 * run["best_cost"].get<double>());
    // A coordinate is flagged exactly when it lies on its bound (smc's box: docs/controllers.md).
    for (const auto& [name, side] : run["best_parameters_on_bounds"].items())
      EXPECT_TRUE(side == "lower" || side == "upper") << name;
  }
  const Result t =
      Run({"compare", "--controller", "smc", "--optimizers", "rcga,pso", "--budget", "60", "--quiet"});
  ASSERT_EQ(t.code, 0) << t.err;
  for (const char* part : {"for reference, the shipped sets on the same problem:", "smc-pso 5.01",
                           "parts of the best cost", "kp_o [1/s^2]", "eps [rad^2/s^2]"})
    EXPECT_NE(t.out.find(part), std::string::npos) << part << " in\n" << t.out;
  // optimize: decision-vector order with units (it printed them alphabetically), and the run's population.
  const Result o =
      Run({"optimize", "--controller", "smc", "--optimizer", "pso", "--budget", "60", "--quiet"});
  ASSERT_EQ(o.code, 0) << o.err;
  const std::vector<std::string> lines = Lines(o.out);
  ASSERT_GE(lines.size(), 7u);
  const char* order[] = {"kp_o", "ki_o", "kd_o", "beta", "k_smc", "eps"};
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(lines[1 + i].rfind(std::string("  ") + order[i] + " ", 0), 0u) << lines[1 + i];
  EXPECT_NE(lines[5].find("[1/s^2]"), std::string::npos) << lines[5];
  const Result oj = Run({"optimize", "--controller", "smc", "--optimizer", "pso", "--budget", "60",
                         "--population", "12", "--quiet", "--format", "json"});
  ASSERT_EQ(oj.code, 0) << oj.err;
  EXPECT_EQ(ParseJson(oj)["population"], 12);
}

TEST_F(Cli, TrajectoryOnAnOutputGridAndEmptyNumbersRejected) {
  const fs::path file = dir_ / "d2.csv";
  const Result r = Run({"evaluate", "--params", "smc-pso", "--scenario", "d2", "--trajectory", file.string(),
                        "--output-interval", "0.01"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = Lines(ReadAll(file));
  ASSERT_EQ(lines.size(), 1u + 3501u);  // the header, then t = 0, 0.01, ..., 35 s
  EXPECT_EQ(lines[0].rfind("t [s],X [m],Y [m],Z [m],", 0), 0u);
  for (std::size_t k = 1; k < lines.size(); k += 700)
    EXPECT_NEAR(std::stod(Split(lines[k], ',')[0]), 0.01 * static_cast<double>(k - 1), 1e-9) << lines[k];
  EXPECT_LT(fs::file_size(file), 3u << 20) << "every recorded sample of the SMC D2 run is about 106 MB";
  ExpectError(Run({"evaluate", "--params", "smc-pso", "--scenario", "s1", "--trajectory", file.string(),
                   "--output-interval", "0"}),
              2, {"--output-interval"});
  ExpectError(Run({"evaluate", "--params", "smc-pso", "--scenario", "s1", "--output-interval", "0.1"}), 1,
              {"--output-interval", "--trajectory"});
  // An empty value for a floating-point option is an error, not "not given" (it was taken as the default).
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"evaluate", "--params", "pid-pso", "--scenario", "s1", "--rtol", ""},
        std::vector<std::string>{"sweep", "--params", "pid-pso", "--disturbance-scale", ""},
        std::vector<std::string>{"optimize", "--problem", "sphere", "--optimizer", "pso", "--time-limit", ""},
        std::vector<std::string>{"evaluate", "--params", "pid-pso", "--scenario", "s1", "--trajectory", file.string(),
                                 "--output-interval", ""}})
    ExpectError(Run(args), 2, {"empty value"});
}

// The CSV's plot channels against the run's own metrics: the wind force is the D2 force mid-window and 0 far
// outside it, and the trapezoid of sum (U_i/Ubar_i)^2 on the 10 ms grid is the JSON's J_u to 0.5 %.
TEST_F(Cli, TrajectoryCarriesTheWindForceAndTheNormalizedInputs) {
  const fs::path file = dir_ / "d2-lqr.csv";
  const Result r = Run({"evaluate", "--params", "lqr-pso", "--scenario", "d2", "--format", "json", "--trajectory",
                        file.string(), "--output-interval", "0.01"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ParseJson(r);
  const auto lines = Lines(ReadAll(file));
  ASSERT_EQ(lines.size(), 1u + 3501u);
  const auto header = Split(lines[0], ',');
  ASSERT_EQ(header.size(), 31u);
  EXPECT_EQ(header[24], "Fw_x [N]");
  EXPECT_EQ(header[27], "U1_n [1]");
  EXPECT_EQ(header[30], "U4_n [1]");
  const double bounds[4] = {17.658, 8.829, 8.829, 1.177};  // Table 2
  double ju = 0.0, t_prev = 0.0, rate_prev = 0.0;
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const auto f = Split(lines[k], ',');
    ASSERT_EQ(f.size(), 31u) << lines[k];
    const double t = std::stod(f[0]);
    const double fw[3] = {std::stod(f[24]), std::stod(f[25]), std::stod(f[26])};
    if (t < 12.9 || t > 26.1) {  // the gate is exactly 0 more than 20 tau_g = 5 s outside the window
      for (double v : fw) EXPECT_EQ(v, 0.0) << t;
    }
    if (t > 19.2 && t < 19.8) {  // the gate is within 2e-4 of 1
      EXPECT_NEAR(fw[0], 2.5, 1e-3) << t;
      EXPECT_NEAR(fw[1], -1.0, 1e-3) << t;
      EXPECT_NEAR(fw[2], -2.6, 1e-3) << t;
    }
    double rate = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double un = std::stod(f[27 + i]);
      EXPECT_NEAR(un, std::stod(f[13 + i]) / bounds[i], 1e-9);
      rate += un * un;
    }
    if (k > 1) ju += 0.5 * (t - t_prev) * (rate + rate_prev);
    t_prev = t;
    rate_prev = rate;
  }
  EXPECT_NEAR(ju, j["effort_normalized"].get<double>(), 5e-3 * j["effort_normalized"].get<double>());
}

TEST_F(Cli, EnvelopeJsonAndBadInput) {
  const Result r = Run({"envelope", "--params", "pid-pso", "--azimuth-step", "90", "--rel-tol", "0.01", "--at-scale", "5",
                        "--format", "json", "--quiet", "--threads", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ParseJson(r);
  ASSERT_EQ(j["azimuths"].size(), 4u);
  for (const auto& a : j["azimuths"])
    for (const char* k : {"azimuth_deg", "critical_scale", "class_above", "tilt_below_deg"}) EXPECT_TRUE(a.contains(k)) << k;
  for (const char* k : {"margin", "margin_azimuth_deg", "mean_critical_scale"}) EXPECT_TRUE(j["summary"].contains(k)) << k;
  ASSERT_FALSE(j["coverage_vs_scale"].empty());
  EXPECT_TRUE(j["coverage_vs_scale"][0].contains("coverage_pct"));
  ASSERT_FALSE(j["sectors"].empty());
  for (const char* k : {"class", "from_deg", "to_deg"}) EXPECT_TRUE(j["sectors"][0].contains(k)) << k;
  for (const auto& [flag, value] : {std::pair<const char*, const char*>{"--scale-max", "0.5"}, {"--scale-max", "inf"},
                                    {"--rel-tol", "0.5"}, {"--rel-tol", "0"}, {"--at-scale", "-1"},
                                    {"--azimuth-step", "7"}}) {
    SCOPED_TRACE(std::string(flag) + " " + value);
    ExpectError(Run({"envelope", "--params", "pid-pso", flag, value}), 2,
                {flag});  // out of range: a bad command line, as integers
  }
  ExpectError(Run({"envelope", "--params", "pid-pso", "--scale-max", ""}), 2, {"empty value"});
}

TEST_F(Cli, EnvelopeStatesItsDisturbanceBothMeansAndSectorsWithinTheCircle) {
  // A low cap (2) so that some azimuths are stable to it; 30 degree steps and sectors at scale 5.
  const Result r = Run({"envelope", "--params", "smc-pso", "--azimuth-step", "30", "--rel-tol", "0.01",
                        "--scale-max", "6", "--at-scale", "5", "--format", "json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ParseJson(r);
  // The disturbance at s = 1: |r_cp x F(a)| with F(a) = [F_h cos a, F_h sin a, F_z], here in closed form from
  // D3's numbers (docs/model.md section 3: F_h = 8 N, F_z = -1 N, r_cp = [0.08, 0.08, 0.05] m).
  const json& d = j["disturbance_at_unit_scale"];
  EXPECT_EQ(d["horizontal_force_N"], 8.0);
  EXPECT_EQ(d["vertical_force_N"], -1.0);
  double lo = 1e9, hi = 0.0;
  for (int k = 0; k < 12; ++k) {
    const double a = k * 30.0 * M_PI / 180.0, fx = 8.0 * std::cos(a), fy = 8.0 * std::sin(a), fz = -1.0;
    const double mx = 0.08 * fz - 0.05 * fy, my = 0.05 * fx - 0.08 * fz, mz = 0.08 * fy - 0.08 * fx;
    lo = std::min(lo, std::sqrt(mx * mx + my * my + mz * mz));
    hi = std::max(hi, std::sqrt(mx * mx + my * my + mz * mz));
  }
  EXPECT_NEAR(d["moment_min_N_m"].get<double>(), lo, 1e-12);
  EXPECT_NEAR(d["moment_max_N_m"].get<double>(), hi, 1e-12);
  // Both means from the azimuths themselves: over those with an s*, and over all with the stable ones at the
  // cap.
  double sum = 0.0;
  int with = 0, stable = 0;
  for (const auto& a : j["azimuths"]) {
    if (a["critical_scale"].is_null()) {
      ++stable;
    } else {
      sum += a["critical_scale"].get<double>();
      ++with;
    }
  }
  ASSERT_GT(stable, 0);
  ASSERT_GT(with, 0);
  EXPECT_EQ(j["summary"]["azimuths_stable_to_scale_max"], stable);
  EXPECT_DOUBLE_EQ(j["summary"]["mean_critical_scale"].get<double>(), sum / with);
  EXPECT_DOUBLE_EQ(j["summary"]["mean_critical_scale_capped"].get<double>(), (sum + 6.0 * stable) / 12.0);
  bool wrapped = false;
  for (const auto& sec : j["sectors"]) {
    EXPECT_EQ(sec["wraps_through_zero"].get<bool>(), sec["to_deg"].get<double>() > 360.0);
    wrapped = wrapped || sec["wraps_through_zero"].get<bool>();
  }
  // The table: the disturbance line, the means, and every sector edge within [0, 360].
  const Result t = Run({"envelope", "--params", "smc-pso", "--azimuth-step", "30", "--rel-tol", "0.01",
                        "--scale-max", "6", "--at-scale", "5", "--quiet"});
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("disturbance at s = 1: F = [8 cos a, 8 sin a, -1] N at r_cp = [0.08, 0.08, 0.05] m"),
            std::string::npos)
      << t.out;
  EXPECT_NE(t.out.find(fmt::format("counting the {} azimuths stable up to 6 at 6", stable)),
            std::string::npos)
      << t.out;
  const auto sectors_at = t.out.find("sectors at scale 5:");
  ASSERT_NE(sectors_at, std::string::npos);
  for (const std::string& line : Lines(t.out.substr(sectors_at))) {
    const auto dots = line.find(" .. ");
    if (dots == std::string::npos) continue;
    const double to = std::stod(line.substr(dots + 4));
    EXPECT_GE(to, 0.0) << line;
    EXPECT_LE(to, 360.0) << line;
    if (line.find("(through 0)") != std::string::npos) {
      EXPECT_TRUE(wrapped) << line;
    }
  }
}

}  // namespace
