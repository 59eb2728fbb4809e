// The data loaders of lib/io: every shipped plant file, scenario and published parameter set loads, validates and
// carries the paper's numbers; parameter files round-trip; bad input throws qtune::InvalidInput with a one-line
// message that names the file and the offending key or value.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include <unistd.h>

#include "qtune/sim/shipped_controllers.h"
#include "qtune/core/error.h"
#include "qtune/core/math.h"
#include "qtune/io/data.h"
#include "qtune/json/reader.h"

namespace qtune::io {
namespace {

namespace fs = std::filesystem;

const fs::path kShipped = QTUNE_SOURCE_DATA_DIR;   // data/
const fs::path kFixtures = QTUNE_TEST_DATA_DIR;    // tests/data/

// Runs `f`, which must throw qtune::InvalidInput with a one-line message containing every one of `parts`.
void ExpectInvalid(const std::function<void()>& f, std::initializer_list<std::string> parts) {
  try {
    f();
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << "multi-line message: " << what;
    EXPECT_FALSE(what.empty());
    for (const auto& part : parts)
      EXPECT_NE(what.find(part), std::string::npos) << "'" << part << "' not in: " << what;
    return;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected qtune::InvalidInput, got another exception: " << e.what();
    return;
  }
  ADD_FAILURE() << "expected qtune::InvalidInput, nothing was thrown";
}

std::size_t Count(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (auto pos = text.find(part); pos != std::string::npos; pos = text.find(part, pos + part.size())) ++n;
  return n;
}

// A fresh directory per test (tests may run in parallel under ctest), removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("qtune_io_test_") + info->test_suite_name() + "_" + info->name() + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path Write(const std::string& name, const std::string& text) const {
    const fs::path file = dir_ / name;
    std::ofstream(file) << text;
    return file;
  }
  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------------------------
// Shipped data

TEST(DataDir, FollowsTheEnvironment) {
  const char* old = std::getenv("QTUNE_DATA_DIR");
  const std::string saved = old ? old : "";
  ::setenv("QTUNE_DATA_DIR", kShipped.c_str(), 1);
  EXPECT_TRUE(fs::equivalent(DataDir(), kShipped));
  ::setenv("QTUNE_DATA_DIR", "/nonexistent/qtune-data", 1);
  ExpectInvalid([] { DataDir(); }, {"/nonexistent/qtune-data", "QTUNE_DATA_DIR"});
  ::setenv("QTUNE_DATA_DIR", "", 1);  // set but empty: an error, not a silent fallback to the default
  ExpectInvalid([] { DataDir(); }, {"QTUNE_DATA_DIR", "empty"});
  const std::string file = (kShipped / "plant" / "table2.json").string();
  ::setenv("QTUNE_DATA_DIR", file.c_str(), 1);
  ExpectInvalid([] { DataDir(); }, {"table2.json", "is not a directory"});
  if (old) ::setenv("QTUNE_DATA_DIR", saved.c_str(), 1);
  else ::unsetenv("QTUNE_DATA_DIR");
}

// One rule for "a shipped name or a file" (ResolveDataFile): a shipped name (no '/', no .json ending) is the
// shipped file even where a file of that name exists; anything else is a path; a bare word that is neither is
// an error listing the shipped names. Every resolver of a shipped name follows it.
class DataFileRule : public TempDirTest {};

TEST_F(DataFileRule, ShippedNamesWinPathsAreFilesAndUnknownNamesListTheShippedOnes) {
  const DataFileArgument shipped = ResolveDataFile("d2", "scenarios", "scenario");
  EXPECT_TRUE(shipped.shipped);
  EXPECT_EQ(shipped.path, DataDir() / "scenarios" / "d2.json");
  EXPECT_EQ(ShippedNames("scenarios"), ShippedScenarioNames());
  EXPECT_EQ(ShippedNames("params"), PublishedSetNames());
  EXPECT_TRUE(ShippedNames("no-such-folder").empty());
  // A file called like a shipped set, in the working directory: the name still means the shipped set, ./name
  // the file.
  struct InDirectory {  // the working directory back, whatever the checks below do
    fs::path before = fs::current_path();
    explicit InDirectory(const fs::path& d) { fs::current_path(d); }
    ~InDirectory() { fs::current_path(before); }
  };
  {
    const InDirectory in(dir_);
    std::ofstream("pid-pso") << "{}";
    std::ofstream("my-gains") << "{}";
    EXPECT_TRUE(ResolveDataFile("pid-pso", "params", "parameter set").shipped);
    EXPECT_EQ(ResolveParameterSet("pid-pso").name, "pid-pso");
    EXPECT_FALSE(ResolveDataFile("./pid-pso", "params", "parameter set").shipped);
    // A bare word that is an existing file, and not a shipped name, is that file.
    const DataFileArgument file = ResolveDataFile("my-gains", "params", "parameter set");
    EXPECT_FALSE(file.shipped);
    EXPECT_EQ(file.path, fs::path("my-gains"));
  }
  // Paths are never looked up among the shipped names.
  EXPECT_FALSE(ResolveDataFile("d2.json", "scenarios", "scenario").shipped);
  EXPECT_FALSE(ResolveDataFile("x/d2", "scenarios", "scenario").shipped);
  ExpectInvalid([] { (void)ResolveDataFile("d9", "scenarios", "scenario"); },
                {"unknown scenario 'd9' (shipped: d1, d2", "or a file path"});
  ExpectInvalid([] { (void)ResolveParameterSet("pid-psoo"); },
                {"unknown parameter set 'pid-psoo'", "so3-baseline"});
  ExpectInvalid([] { (void)ResolveDataFile("", "plant", "plant"); }, {"plant: empty name"});
  ExpectInvalid([] { (void)ResolveScenario("d2.json"); }, {"d2.json", "cannot open"});
  EXPECT_EQ(LoadPlantParams(ResolveDataFile("table2", "plant", "plant").path).mass,
            DefaultPlantParams().mass);
}

TEST(PlantParams, Table2LoadsWithThePrintedValues) {
  const model::QuadrotorParams p = LoadPlantParams(kShipped / "plant" / "table2.json");
  EXPECT_EQ(p.mass, 0.600);
  EXPECT_EQ(p.gravity, 9.81);
  EXPECT_EQ(p.inertia[0], 5.20e-3);
  EXPECT_EQ(p.inertia[1], 5.20e-3);
  EXPECT_EQ(p.inertia[2], 9.40e-3);
  EXPECT_EQ(p.rotor_inertia, 4.20e-5);
  EXPECT_EQ(p.arm_length, 0.200);
  EXPECT_EQ(p.thrust_coefficient, 3.60e-6);
  EXPECT_EQ(p.drag_coefficient, 1.60e-7);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(p.translational_damping[i], 0.150);
    EXPECT_EQ(p.rotational_damping[i], 0.150);
  }
  EXPECT_EQ(p.u1_max, 17.658);
  EXPECT_EQ(p.u23_max, 8.829);
  EXPECT_EQ(p.u4_max, 1.177);
  EXPECT_NO_THROW(p.Validate());
  // Sec. 2.1.7: hover rotor speed 639 rad/s.
  EXPECT_NEAR(p.HoverRotorSpeed(), 639.0, 0.5);
}

TEST(PlantParams, DefaultIsTable2) {
  const model::QuadrotorParams p = DefaultPlantParams();
  EXPECT_EQ(p.mass, 0.600);
  EXPECT_EQ(p.u4_max, 1.177);
}

TEST(Scenarios, ShippedNames) {
  EXPECT_EQ(ShippedScenarioNames(), (std::vector<std::string>{"d1", "d2", "d3", "s1", "s1-tuning"}));
}

TEST(Scenarios, EveryShippedScenarioLoadsAndValidates) {
  for (const auto& name : ShippedScenarioNames()) {
    SCOPED_TRACE(name);
    const sim::Scenario by_name = ShippedScenario(name);
    const sim::Scenario by_file = LoadScenario(kShipped / "scenarios" / (name + ".json"));
    EXPECT_EQ(by_name.name, name);
    EXPECT_EQ(by_file.name, name);
    EXPECT_FALSE(by_name.description.empty());
    EXPECT_NO_THROW(by_name.Validate());
    EXPECT_NO_THROW(by_name.integrator.Validate());
    EXPECT_EQ(by_name.horizon, by_file.horizon);
    EXPECT_EQ(by_name.integrator.rtol, by_file.integrator.rtol);
    EXPECT_EQ(by_name.sample_spacing, 0.001);
  }
}

TEST(Scenarios, S1Values) {
  const sim::Scenario s = ShippedScenario("s1");
  EXPECT_EQ(s.plant, sim::PlantKind::kFull);
  EXPECT_EQ(s.metrics, sim::MetricsKind::kStep);
  EXPECT_EQ(s.horizon, 10.0);
  EXPECT_EQ(s.reference.kind, model::Reference::Kind::kStep);
  EXPECT_EQ(s.reference.t_step, 0.1);
  EXPECT_EQ(s.reference.position_final, Eigen::Vector3d(2.0, 1.0, 1.0));
  EXPECT_DOUBLE_EQ(s.reference.yaw_final, 15.0 * kDegToRad);
  EXPECT_EQ(s.integrator.rtol, 1e-8);
  EXPECT_EQ(s.integrator.atol, 1e-9);
  EXPECT_EQ(s.integrator.max_step, 0.0);  // null: ode45's default
  EXPECT_EQ(s.band_fraction, 0.02);
  EXPECT_EQ(s.wind.force_B, Eigen::Vector3d::Zero());  // no disturbance
}

TEST(Scenarios, D1Values) {
  const sim::Scenario s = ShippedScenario("d1");
  EXPECT_EQ(s.metrics, sim::MetricsKind::kStep);
  EXPECT_EQ(s.horizon, 35.0);
  EXPECT_EQ(s.wind.force_B, Eigen::Vector3d(1.5, -1.0, 0.6));
  EXPECT_EQ(s.wind.r_cp, Eigen::Vector3d::Zero());
  EXPECT_EQ(s.wind.t_on, 15.0);
  EXPECT_EQ(s.wind.t_off, 18.0);
  EXPECT_EQ(s.wind.tau_g, 0.25);
}

TEST(Scenarios, D2Values) {
  const sim::Scenario s = ShippedScenario("d2");
  EXPECT_EQ(s.plant, sim::PlantKind::kFull);
  EXPECT_EQ(s.metrics, sim::MetricsKind::kTracking);
  EXPECT_EQ(s.reference.kind, model::Reference::Kind::kHelix);
  EXPECT_EQ(s.reference.radius, 3.0);
  EXPECT_EQ(s.reference.angular_rate, 0.6);
  EXPECT_EQ(s.reference.climb_rate, 0.25);
  EXPECT_EQ(s.reference.z0, 0.3);
  EXPECT_EQ(s.integrator.rtol, 1e-7);
  EXPECT_EQ(s.integrator.atol, 1e-8);
  EXPECT_EQ(s.integrator.max_step, 0.01);
  EXPECT_EQ(s.integrator.first_output_interval, 0.01);
  EXPECT_EQ(s.wind.force_B, Eigen::Vector3d(2.5, -1.0, -2.6));
  EXPECT_EQ(s.tracking.wind_on, 18.0);
  EXPECT_EQ(s.tracking.wind_off, 21.0);
  EXPECT_EQ(s.tracking.pre_window, 2.0);
  EXPECT_EQ(s.tracking.hold, 1.0);
  EXPECT_EQ(s.tracking.threshold_sigmas, 2.0);
}

TEST(Scenarios, D3Values) {
  const sim::Scenario s = ShippedScenario("d3");
  EXPECT_EQ(s.plant, sim::PlantKind::kAttitudeOnly);
  EXPECT_EQ(s.metrics, sim::MetricsKind::kSweep);
  EXPECT_EQ(s.horizon, 35.0);
  EXPECT_EQ(s.integrator.rtol, 1e-6);
  EXPECT_EQ(s.wind.r_cp, Eigen::Vector3d(0.08, 0.08, 0.05));
  EXPECT_EQ(s.sweep_horizontal_force, 8.0);
  EXPECT_EQ(s.sweep_vertical_force, -1.0);
  EXPECT_EQ(s.azimuth_step_deg, 15.0);
  EXPECT_EQ(s.event_excursion_deg, 80.0);
  EXPECT_EQ(s.event_rate_rp, 60.0);
  EXPECT_EQ(s.d3.thresholds.safe_excursion_deg, 45.0);
  EXPECT_EQ(s.d3.thresholds.flip_excursion_deg, 80.0);
  EXPECT_EQ(s.d3.thresholds.rate_limit, 30.0);
  EXPECT_EQ(s.d3.thresholds.saturation_pct, 35.0);
  EXPECT_EQ(s.d3.thresholds.recovery_window, 8.0);
  EXPECT_EQ(s.d3.saturation_level, 0.98);
  EXPECT_EQ(s.d3.t_off, 18.0);
  EXPECT_EQ(s.d3.horizon, 35.0);
}

TEST(ParameterSets, PublishedNames) {
  const std::vector<std::string> expected = {"hinf-baseline", "hinf-ga",      "hinf-pso", "lqr-baseline",
                                             "lqr-ga",        "lqr-pso",      "pid-baseline", "pid-ga",
                                             "pid-pso",       "smc-baseline", "smc-ga",   "smc-pso",
                                             "so3-baseline"};
  EXPECT_EQ(PublishedSetNames(), expected);
  // Every shipped set is listed by its controller's descriptor, and every descriptor's sets are shipped.
  std::vector<std::string> listed;
  for (const sim::Controller* c : sim::Controllers()) {
    for (const auto& name : c->Info().shipped_sets) {
      listed.push_back(name);
      EXPECT_EQ(ResolveParameterSet(name).controller, c) << name;
    }
  }
  std::sort(listed.begin(), listed.end());
  EXPECT_EQ(listed, expected);
}

TEST(ParameterSets, EveryPublishedSetLoadsAndValidates) {
  for (const auto& name : PublishedSetNames()) {
    SCOPED_TRACE(name);
    const sim::ParameterSet set = ResolveParameterSet(name);
    EXPECT_EQ(set.name, name);
    EXPECT_EQ(std::string(set.controller_name()), name.substr(0, name.find('-')));
    EXPECT_EQ(set.values.size(), sim::ParameterNames(set.Of()).size());
    EXPECT_FALSE(set.source.empty());
    EXPECT_NO_THROW(set.Of().Validate(set.values, name));
    // The same file through its path.
    const sim::ParameterSet by_path = LoadParameterSet(kShipped / "params" / (name + ".json"));
    EXPECT_EQ(by_path.values, set.values);
    EXPECT_EQ(by_path.controller, set.controller);
  }
}

TEST(ParameterSets, PublishedValues) {
  const auto smc = ResolveParameterSet("smc-pso");
  EXPECT_EQ(smc.controller_name(), "smc");
  EXPECT_EQ(smc.Get("kp_o"), 40.0);
  EXPECT_EQ(smc.Get("k_smc"), 730.898);
  EXPECT_EQ(smc.Get("eps"), 0.02);
  EXPECT_EQ(smc.values, (std::vector<double>{40.0, 0.1, 15.0651, 58.4464, 730.898, 0.02}));

  const auto pid = ResolveParameterSet("pid-pso");
  EXPECT_EQ(pid.controller_name(), "pid");
  EXPECT_EQ(pid.values, (std::vector<double>{25.998, 0.100, 16.371, 300.0, 9.765, 0.123, 1.399, 10.701}));

  // The pidtune baseline lies outside the Table 3 box; it must be loaded as printed, not clipped.
  const auto base = ResolveParameterSet("pid-baseline");
  EXPECT_EQ(base.Get("kd_a"), 0.059);
  EXPECT_EQ(base.Get("nf_a"), 7.985);

  const auto lqr = ResolveParameterSet("lqr-pso");
  EXPECT_EQ(lqr.controller_name(), "lqr");
  EXPECT_EQ(lqr.Get("r_4"), 0.350);
  const auto hinf = ResolveParameterSet("hinf-pso");
  EXPECT_EQ(hinf.controller_name(), "hinf");
  EXPECT_EQ(hinf.Get("wa_phi"), 400.0);
}

TEST(ParameterSets, ResolveTakesAPath) {
  const auto set = ResolveParameterSet((kFixtures / "params" / "smc-custom.json").string());
  EXPECT_EQ(set.controller_name(), "smc");
  EXPECT_EQ(set.name, "smc-custom");
  EXPECT_EQ(set.Get("k_smc"), 700.0);
}

// ---------------------------------------------------------------------------------------------------------------
// Round trip

using SaveLoad = TempDirTest;

TEST_F(SaveLoad, PublishedSetsRoundTrip) {
  for (const auto& name : PublishedSetNames()) {
    SCOPED_TRACE(name);
    const sim::ParameterSet set = ResolveParameterSet(name);
    const fs::path file = dir_ / (name + ".json");
    SaveParameterSet(set, file);
    const sim::ParameterSet back = LoadParameterSet(file);
    EXPECT_EQ(back.controller, set.controller);
    EXPECT_EQ(back.values, set.values);  // bit for bit
    EXPECT_EQ(back.name, set.name);
    EXPECT_EQ(back.source, set.source);
  }
}

TEST_F(SaveLoad, ArbitraryDoublesRoundTripExactly) {
  sim::ParameterSet set;
  set.controller = &sim::FindController("pid");
  set.values = {1.0 / 3.0, 0.0, std::nextafter(2.0, 3.0), 123456.789e3, 1e-300, 0.1 + 0.2, 0.0, 7.0 / 11.0};
  set.name = "thirds";
  set.source = "unit test";
  const fs::path file = dir_ / "thirds.json";
  SaveParameterSet(set, file);
  const sim::ParameterSet back = LoadParameterSet(file);
  EXPECT_EQ(back.controller_name(), "pid");
  EXPECT_EQ(back.values, set.values);
  EXPECT_EQ(back.name, "thirds");
  EXPECT_EQ(back.source, "unit test");
  // Saved again, the file is the same.
  const fs::path again = dir_ / "again.json";
  SaveParameterSet(back, again);
  std::ifstream a(file), b(again);
  const std::string ta((std::istreambuf_iterator<char>(a)), {}), tb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(ta, tb);
}

TEST_F(SaveLoad, MissingNameAndSourceDefaultToTheFile) {
  const fs::path file = dir_ / "bare.json";
  std::ofstream(file) << R"({"controller": "smc", "parameters": {"kp_o": 40, "ki_o": 0.1, "kd_o": 15.0,
      "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})";
  const sim::ParameterSet set = LoadParameterSet(file);
  EXPECT_EQ(set.name, "bare");
  EXPECT_EQ(set.source, file.string());
}

TEST_F(SaveLoad, SaveToAnUnwritablePathThrows) {
  const auto set = ResolveParameterSet("smc-pso");
  const fs::path file = dir_ / "no" / "such" / "dir" / "set.json";
  ExpectInvalid([&] { SaveParameterSet(set, file); }, {file.string(), "cannot write"});
}

// ---------------------------------------------------------------------------------------------------------------
// Bad parameter files (fixtures in tests/data/params/)

TEST(ParameterFileErrors, MalformedJson) {
  const fs::path file = kFixtures / "params" / "malformed.json";
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "malformed JSON"});
}

TEST(ParameterFileErrors, NaNLiteralIsMalformedJson) {
  const fs::path file = kFixtures / "params" / "nan-gain.json";
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "malformed JSON", "kp_o"});
}

TEST(ParameterFileErrors, MissingParameter) {
  const fs::path file = kFixtures / "params" / "incomplete.json";
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "missing parameter 'eps'"});
}

TEST(ParameterFileErrors, UnknownParameter) {
  const fs::path file = kFixtures / "params" / "unknown-parameter.json";
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "unknown parameter 'gamma'"});
}

TEST(ParameterFileErrors, NonNumericParameter) {
  const fs::path file = kFixtures / "params" / "non-numeric.json";
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "'kd_o'", "must be a number"});
}

TEST(ParameterFileErrors, NegativeGain) {
  const fs::path file = kFixtures / "params" / "negative-gain.json";
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "'k_smc'", "positive", "-730.898"});
}

TEST(ParameterFileErrors, UnknownController) {
  const fs::path file = kFixtures / "params" / "unknown-controller.json";
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "unknown controller 'mpc'"});
}

using ParameterFileVariants = TempDirTest;

TEST_F(ParameterFileVariants, MissingControllerNamesTheFileOnce) {
  const fs::path file = Write("no-controller.json", R"({"parameters": {"kp_o": 1.0}})");
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "missing key 'controller'"});
  try {
    LoadParameterSet(file);
  } catch (const InvalidInput& e) {
    EXPECT_EQ(Count(e.what(), file.string()), 1u) << e.what();
  }
}

TEST_F(ParameterFileVariants, NonStringControllerNamesTheFileOnce) {
  const fs::path file = Write("int-controller.json", R"({"controller": 7, "parameters": {"kp_o": 1.0}})");
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "'controller' must be a string"});
  try {
    LoadParameterSet(file);
  } catch (const InvalidInput& e) {
    EXPECT_EQ(Count(e.what(), file.string()), 1u) << e.what();
  }
}

TEST_F(ParameterFileVariants, MissingParametersObject) {
  const fs::path file = Write("no-parameters.json", R"({"controller": "smc"})");
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "missing key 'parameters'"});
}

TEST_F(ParameterFileVariants, NotAnObject) {
  const fs::path top = Write("array.json", "[1, 2, 3]");
  ExpectInvalid([&] { LoadParameterSet(top); }, {top.string(), "expected a JSON object"});
  const fs::path inner = Write("inner-array.json", R"({"controller": "smc", "parameters": [40, 0.1]})");
  ExpectInvalid([&] { LoadParameterSet(inner); }, {inner.string(), "parameters", "expected a JSON object"});
}

TEST_F(ParameterFileVariants, BooleanAndNullParametersAreNotNumbers) {
  const fs::path b = Write("bool.json", R"({"controller": "smc", "parameters": {"kp_o": true, "ki_o": 0.1,
      "kd_o": 15.0, "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})");
  ExpectInvalid([&] { LoadParameterSet(b); }, {b.string(), "'kp_o'", "must be a number"});
  const fs::path n = Write("null.json", R"({"controller": "smc", "parameters": {"kp_o": 40, "ki_o": null,
      "kd_o": 15.0, "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})");
  ExpectInvalid([&] { LoadParameterSet(n); }, {n.string(), "'ki_o'", "must be a number"});
}

TEST_F(ParameterFileVariants, OverflowingNumberIsNotFinite) {
  // JSON cannot write NaN or infinity, and 1e999 does not fit a double: rejected, naming the number.
  const fs::path file = Write("huge.json", R"({"controller": "smc", "parameters": {"kp_o": 1e999, "ki_o": 0.1,
      "kd_o": 15.0, "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})");
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "1e999"});
}

TEST_F(ParameterFileVariants, ZeroIntegralGainIsAllowedZeroProportionalIsNot) {
  const fs::path ok = Write("zero-ki.json", R"({"controller": "smc", "parameters": {"kp_o": 40, "ki_o": 0,
      "kd_o": 15.0, "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})");
  EXPECT_EQ(LoadParameterSet(ok).Get("ki_o"), 0.0);
  const fs::path bad = Write("zero-kp.json", R"({"controller": "smc", "parameters": {"kp_o": 0, "ki_o": 0.1,
      "kd_o": 15.0, "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})");
  ExpectInvalid([&] { LoadParameterSet(bad); }, {bad.string(), "'kp_o'", "positive"});
  const fs::path neg = Write("neg-ki.json", R"({"controller": "smc", "parameters": {"kp_o": 40, "ki_o": -0.1,
      "kd_o": 15.0, "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})");
  ExpectInvalid([&] { LoadParameterSet(neg); }, {neg.string(), "'ki_o'", "non-negative"});
}

TEST_F(ParameterFileVariants, ParametersOfAnotherController) {
  // pid names under an smc controller: the first foreign name is reported.
  const fs::path file = Write("mixed.json", R"({"controller": "smc", "parameters": {"kp_o": 40, "ki_o": 0.1,
      "kd_o": 15.0, "nf_o": 100.0, "beta": 58.0, "k_smc": 730.0, "eps": 0.02}})");
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "unknown parameter 'nf_o'", "smc"});
}

TEST_F(ParameterFileVariants, NonExistentFile) {
  const fs::path file = dir_ / "does-not-exist.json";
  ExpectInvalid([&] { LoadParameterSet(file); }, {file.string(), "cannot open"});
  ExpectInvalid([&] { ResolveParameterSet(file.string()); }, {file.string()});
}

TEST_F(ParameterFileVariants, DirectoryIsNotAParameterFile) {
  ExpectInvalid([&] { LoadParameterSet(dir_); }, {dir_.string(), "is a directory"});
  ExpectInvalid([&] { LoadScenario(dir_); }, {dir_.string(), "is a directory"});
}

TEST(ParameterFileErrors, UnknownPublishedSetName) {
  ExpectInvalid([] { ResolveParameterSet("pid-nope"); }, {"'pid-nope'", "pid-pso", "smc-pso"});
  ExpectInvalid([] { ResolveParameterSet("nope.json"); }, {"nope.json"});
}

// ---------------------------------------------------------------------------------------------------------------
// Bad scenario files

// A complete valid S1 scenario; the tests below break one thing in it.
constexpr std::string_view kS1 = R"({
  "name": "s1-test",
  "description": "S1 copy",
  "plant": "full",
  "metrics": "step",
  "horizon": 10.0,
  "reference": {"kind": "step", "t_step": 0.1, "position": [2.0, 1.0, 1.0], "yaw_deg": 15.0},
  "disturbance": null,
  "integrator": {"method": "dopri5", "rtol": 1e-8, "atol": 1e-9, "max_step": null, "output_interval": null},
  "sampling": {"max_spacing": 0.001},
  "step_metrics": {"band_fraction": 0.02}
})";

std::string Replace(std::string_view text, std::string_view from, std::string_view to) {
  std::string s(text);
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << "test bug: '" << from << "' not in the base scenario";
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

using ScenarioFileErrors = TempDirTest;

TEST_F(ScenarioFileErrors, TheBaseScenarioIsValid) {
  const sim::Scenario s = LoadScenario(Write("s1.json", std::string(kS1)));
  EXPECT_EQ(s.name, "s1-test");
  EXPECT_EQ(s.horizon, 10.0);
  const sim::Scenario fixture = LoadScenario(kFixtures / "scenarios" / "s1-short.json");
  EXPECT_EQ(fixture.horizon, 4.0);
}

TEST_F(ScenarioFileErrors, NoByteAfterANulIsIgnored) {
  // nlohmann's lexer reads a NUL as the end of the input: a valid file followed by "\0garbage" was accepted
  // whole, by every reader. Now the NUL is an error naming its offset.
  const std::string text = json::ReadInputFile(kFixtures / "params" / "smc-custom.json", "fixture");
  const fs::path nul = Write("nul.json", text + std::string(1, '\0') + "garbage");
  ExpectInvalid([&] { LoadParameterSet(nul); }, {nul.string(), "a NUL byte at offset " + std::to_string(text.size())});
  ExpectInvalid([&] { LoadScenario(Write("nul2.json", std::string(kS1) + std::string(1, '\0'))); }, {"NUL byte"});
}

TEST_F(ScenarioFileErrors, DeepNestingIsRejectedAtTheDepthLimit) {
  // 4 MiB of '[' (the issue's corpus had 60 MiB: 30 s and 4.6 GB before a rejection, and a stack overflow when
  // a message serialized such a value): every reader stops at 64 levels, in one line naming the file.
  const fs::path deep = Write("deep.json", "{\"name\": " + std::string(4u << 20, '['));
  ExpectInvalid([&] { LoadScenario(deep); }, {deep.string(), "nested deeper than 64"});
  ExpectInvalid([&] { LoadParameterSet(deep); }, {deep.string(), "nested deeper than 64"});
  ExpectInvalid([&] { LoadPlantParams(deep); }, {deep.string(), "nested deeper than 64"});
  // 64 levels are fine as far as nesting goes (the file is then wrong for other reasons).
  const fs::path ok = Write("ok.json", std::string(63, '[') + std::string(63, ']'));
  try {
    LoadScenario(ok);
  } catch (const InvalidInput& e) {
    EXPECT_EQ(std::string(e.what()).find("nested"), std::string::npos) << e.what();
  }
}

TEST_F(ScenarioFileErrors, MalformedJson) {
  const fs::path file = Write("bad.json", Replace(kS1, "\"horizon\": 10.0,", "\"horizon\": 10.0,,"));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "malformed JSON"});
}

TEST_F(ScenarioFileErrors, UnknownTopLevelKey) {
  const fs::path file = kFixtures / "scenarios" / "unknown-key.json";
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "unknown key 'horizn'"});
}

TEST_F(ScenarioFileErrors, UnknownNestedKey) {
  const fs::path solver = Write("solver.json", Replace(kS1, "\"rtol\"", "\"rtoll\""));
  ExpectInvalid([&] { LoadScenario(solver); }, {solver.string(), "integrator", "'rtoll'"});
  const fs::path ref = Write("ref.json", Replace(kS1, "\"t_step\"", "\"t_stop\""));
  ExpectInvalid([&] { LoadScenario(ref); }, {ref.string(), "reference", "'t_stop'"});
}

TEST_F(ScenarioFileErrors, MissingIntegrator) {
  const std::string block =
      R"("integrator": {"method": "dopri5", "rtol": 1e-8, "atol": 1e-9, "max_step": null, "output_interval": null},)";
  const fs::path file = Write("no-integrator.json", Replace(kS1, block, ""));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "missing key 'integrator'"});
}

TEST_F(ScenarioFileErrors, MissingIntegratorKey) {
  const fs::path file = Write("no-atol.json", Replace(kS1, R"("atol": 1e-9, )", ""));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "integrator", "missing key 'atol'"});
  const fs::path rtol = Write("no-rtol.json", Replace(kS1, R"("rtol": 1e-8, )", ""));
  ExpectInvalid([&] { LoadScenario(rtol); }, {rtol.string(), "integrator", "missing key 'rtol'"});
}

// The block's old name, "solver", is still read, as the same settings; both at once is an error.
TEST_F(ScenarioFileErrors, TheOldSolverBlockIsReadAsTheIntegrator) {
  const fs::path old = Write("old.json", Replace(kS1, R"("integrator":)", R"("solver":)"));
  const fs::path now = Write("now.json", std::string(kS1));
  EXPECT_EQ(LoadScenario(old).integrator.rtol, LoadScenario(now).integrator.rtol);
  EXPECT_EQ(LoadScenario(old).integrator.atol, 1e-9);
  const fs::path both =
      Write("both.json",
            Replace(kS1, R"("integrator":)", R"("solver": {"rtol": 1e-8, "atol": 1e-9}, "integrator":)"));
  ExpectInvalid([&] { LoadScenario(both); }, {both.string(), "once, as 'integrator'"});
}

TEST_F(ScenarioFileErrors, NonPositiveRtol) {
  const fs::path zero = kFixtures / "scenarios" / "bad-rtol.json";
  ExpectInvalid([&] { LoadScenario(zero); }, {zero.string(), "rtol", "got 0"});
  const fs::path neg = Write("neg-rtol.json", Replace(kS1, R"("rtol": 1e-8)", R"("rtol": -1e-6)"));
  ExpectInvalid([&] { LoadScenario(neg); }, {neg.string(), "rtol", "-1e-06"});
  const fs::path tiny = Write("tiny-rtol.json", Replace(kS1, R"("rtol": 1e-8)", R"("rtol": 1e-20)"));
  ExpectInvalid([&] { LoadScenario(tiny); }, {tiny.string(), "rtol"});
}

TEST_F(ScenarioFileErrors, NonPositiveAtol) {
  const fs::path file = Write("atol.json", Replace(kS1, R"("atol": 1e-9)", R"("atol": 0)"));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "atol"});
}

TEST_F(ScenarioFileErrors, MaxRhsCallsMustBeAWholeNumber) {
  const fs::path ok = Write("ok.json", Replace(kS1, R"("atol": 1e-9)", R"("atol": 1e-9, "max_rhs_calls": 100000)"));
  EXPECT_EQ(LoadScenario(ok).integrator.max_rhs_calls, 100000);
  for (const char* bad : {"2.5", "-1", "1e300"}) {
    SCOPED_TRACE(bad);
    const fs::path file =
        Write("calls.json", Replace(kS1, R"("atol": 1e-9)", std::string(R"("atol": 1e-9, "max_rhs_calls": )") + bad));
    ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "max_rhs_calls"});
  }
}

TEST_F(ScenarioFileErrors, NonNumericHorizon) {
  const fs::path file = Write("horizon.json", Replace(kS1, R"("horizon": 10.0)", R"("horizon": "10 s")"));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "'horizon'", "must be a number"});
}

TEST_F(ScenarioFileErrors, NegativeHorizon) {
  const fs::path file = Write("neg-horizon.json", Replace(kS1, R"("horizon": 10.0)", R"("horizon": -10.0)"));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "horizon"});
}

TEST_F(ScenarioFileErrors, UnknownEnumValues) {
  const fs::path plant = Write("plant.json", Replace(kS1, R"("plant": "full")", R"("plant": "hexacopter")"));
  ExpectInvalid([&] { LoadScenario(plant); }, {plant.string(), "'hexacopter'"});
  const fs::path metrics = Write("metrics.json", Replace(kS1, R"("metrics": "step")", R"("metrics": "vibes")"));
  ExpectInvalid([&] { LoadScenario(metrics); }, {metrics.string(), "'vibes'"});
  const fs::path kind = Write("kind.json", Replace(kS1, R"("kind": "step")", R"("kind": "ramp")"));
  ExpectInvalid([&] { LoadScenario(kind); }, {kind.string(), "'ramp'"});
  const fs::path method = Write("method.json", Replace(kS1, R"("method": "dopri5")", R"("method": "rk4")"));
  ExpectInvalid([&] { LoadScenario(method); }, {method.string(), "'rk4'"});
}

TEST_F(ScenarioFileErrors, MissingReferenceForTheFullPlant) {
  const fs::path file = Write(
      "no-ref.json",
      Replace(kS1, R"("reference": {"kind": "step", "t_step": 0.1, "position": [2.0, 1.0, 1.0], "yaw_deg": 15.0},)",
              R"("reference": null,)"));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "missing key 'reference'"});
}

TEST_F(ScenarioFileErrors, BadVector) {
  const fs::path file = Write("vec.json", Replace(kS1, "[2.0, 1.0, 1.0]", "[2.0, 1.0]"));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "reference.position", "3 numbers"});
}

TEST_F(ScenarioFileErrors, NonExistentFile) {
  const fs::path file = dir_ / "none.json";
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "cannot open"});
}

TEST(ScenarioNameErrors, UnknownShippedScenario) {
  ExpectInvalid([] { ShippedScenario("s9"); }, {"'s9'", "d1", "d2", "d3", "s1"});
}

// ---------------------------------------------------------------------------------------------------------------
// Bad plant files

// Table 2 with `from` replaced by `to`.
std::string Table2With(std::string_view from, std::string_view to) {
  std::ifstream in(kShipped / "plant" / "table2.json");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  return Replace(text, from, to);
}

using PlantFileErrors = TempDirTest;

TEST_F(PlantFileErrors, NegativeMass) {
  const fs::path file = Write("mass.json", Table2With(R"("mass": 0.600)", R"("mass": -0.6)"));
  ExpectInvalid([&] { LoadPlantParams(file); }, {file.string(), "mass", "-0.6"});
}

TEST_F(PlantFileErrors, MissingKey) {
  const fs::path file = Write("no-arm.json", Table2With(R"("arm_length": 0.200,)", ""));
  ExpectInvalid([&] { LoadPlantParams(file); }, {file.string(), "missing key 'arm_length'"});
}

TEST_F(PlantFileErrors, UnknownKey) {
  const fs::path file = Write("typo.json", Table2With(R"("mass": 0.600)", R"("mas": 0.600)"));
  ExpectInvalid([&] { LoadPlantParams(file); }, {file.string(), "'mas'"});
}

TEST_F(PlantFileErrors, InertiaThatNoRigidBodyHas) {
  // I_x + I_y < I_z: accepted before, although no rigid body has such principal moments.
  const fs::path file = Write("impossible.json", Table2With("[5.20e-3, 5.20e-3, 9.40e-3]", "[2.0e-3, 2.0e-3, 9.40e-3]"));
  ExpectInvalid([&] { LoadPlantParams(file); }, {file.string(), "inertia", "triangle inequality"});
  // A flat body (equality) is physical.
  const fs::path flat = Write("flat.json", Table2With("[5.20e-3, 5.20e-3, 9.40e-3]", "[4.70e-3, 4.70e-3, 9.40e-3]"));
  EXPECT_NO_THROW(LoadPlantParams(flat));
}

TEST_F(ScenarioFileErrors, ARelativeToleranceAboveOnePercentIsRejected) {
  // rtol 0.5 was accepted: the integrator allows it, but no metric computed at it means anything.
  const fs::path file = Write("loose.json", Replace(kS1, "\"rtol\": 1e-8", "\"rtol\": 0.5"));
  ExpectInvalid([&] { LoadScenario(file); }, {file.string(), "rtol", "1e-2"});
}

TEST_F(PlantFileErrors, ShortInertia) {
  const fs::path file = Write("inertia.json", Table2With("[5.20e-3, 5.20e-3, 9.40e-3]", "[5.20e-3, 5.20e-3]"));
  ExpectInvalid([&] { LoadPlantParams(file); }, {file.string(), "'inertia'"});
}

// ---------------------------------------------------------------------------------------------------------------
// Text of the file echoed in messages (found by tests/fuzz): a key or value with a newline or an escape sequence
// split the message over lines (and reached the terminal raw); it is escaped now, the message stays one line.

using EchoedText = TempDirTest;

TEST_F(EchoedText, ControlCharactersInKeysAndValuesAreEscaped) {
  const fs::path key = Write("key.json", Replace(kS1, "\"description\"", "\"descr\\niption\""));
  ExpectInvalid([&] { LoadScenario(key); }, {key.string(), "unknown key 'descr\\niption'"});
  const fs::path plant = Write("plant.json", Replace(kS1, "\"plant\": \"full\"", "\"plant\": \"fu\\u001b[2Jll\""));
  ExpectInvalid([&] { LoadScenario(plant); }, {"unknown plant 'fu\\x1b[2Jll'"});
  const fs::path metrics = Write("metrics.json", Replace(kS1, "\"metrics\": \"step\"", "\"metrics\": \"st\\rep\""));
  ExpectInvalid([&] { LoadScenario(metrics); }, {"unknown metrics 'st\\rep'"});
  const fs::path kind = Write("kind.json", Replace(kS1, "\"kind\": \"step\"", "\"kind\": \"st\\nep\""));
  ExpectInvalid([&] { LoadScenario(kind); }, {"unknown reference kind 'st\\nep'"});
  const fs::path method = Write("method.json", Replace(kS1, "\"dopri5\"", "\"dopri\\t5\""));
  ExpectInvalid([&] { LoadScenario(method); }, {"unknown method 'dopri\\t5'"});
}

TEST_F(EchoedText, ParameterFileNamesAreEscapedBeforeLibControlEchoesThem) {
  const fs::path controller = Write("c.json", R"({"controller": "p\nid", "parameters": {}})");
  ExpectInvalid([&] { LoadParameterSet(controller); }, {controller.string(), "unknown controller 'p\\nid'"});
  const fs::path unknown = Write("u.json", R"({"controller": "smc", "parameters": {"k\nsmc": 1}})");
  ExpectInvalid([&] { LoadParameterSet(unknown); }, {unknown.string(), "unknown parameter 'k\\nsmc'"});
  const fs::path non_number = Write("n.json", R"({"controller": "smc", "parameters": {"k\nsmc": "x"}})");
  ExpectInvalid([&] { LoadParameterSet(non_number); }, {"parameter 'k\\nsmc' must be a number"});
  const fs::path top = Write("t.json", R"({"contr\noller": "smc"})");
  ExpectInvalid([&] { LoadParameterSet(top); }, {"unknown key 'contr\\noller'"});
}

TEST_F(EchoedText, PlantUnitsAndDuplicateKeysAreEscaped) {
  const fs::path units = Write("units.json", Table2With(R"("units": {)", R"("units": {"ma\nss": 1, )"));
  ExpectInvalid([&] { LoadPlantParams(units); }, {units.string(), "units.ma\\nss: must be a string"});
  const fs::path twice = Write("twice.json", R"({"a\nb": 1, "a\nb": 2})");
  ExpectInvalid([&] { LoadPlantParams(twice); }, {twice.string(), "key 'a\\nb' appears twice"});
}

}  // namespace
}  // namespace qtune::io
