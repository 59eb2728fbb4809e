// The controller registry and plug-in interface (qtune/sim/controller.h, controller_plugin.h), the parameter
// sets built on it, and the fifth shipped controller, PID-SO3.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "qtune/core/error.h"
#include "../support/message_of.h"
#include "qtune/io/data.h"
#include "qtune/sim/controller_plugin.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/shipped_controllers.h"

namespace qtune::sim {
namespace {

using Values = std::vector<std::pair<std::string, double>>;

using qtune::testing::MessageOf;

TEST(ControllerRegistry, ShipsThePapersFourThenSo3) {
  const auto names = ControllerNames();
  ASSERT_GE(names.size(), 5u);
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 5),
            (std::vector<std::string>{"pid", "lqr", "hinf", "smc", "so3"}));
  EXPECT_EQ(FindController("pid").Info().parameters.size(), 8u);
  EXPECT_EQ(FindController("lqr").Info().parameters.size(), 12u);
  EXPECT_EQ(FindController("hinf").Info().parameters.size(), 12u);
  EXPECT_EQ(FindController("smc").Info().parameters.size(), 6u);
  EXPECT_EQ(FindController("so3").Info().parameters.size(), 7u);
  EXPECT_EQ(FindController("smc").Info().parameters[4].name, "k_smc");
  EXPECT_EQ(FindController("hinf").Info().paper_budget, 300);
  EXPECT_EQ(FindController("pid").Info().paper_budget, 600);
  for (const char* c : {"pid", "lqr", "hinf", "smc"}) EXPECT_TRUE(FindController(c).Info().in_paper) << c;
  EXPECT_FALSE(FindController("so3").Info().in_paper);
  EXPECT_EQ(LookupController("mpc"), nullptr);
  const std::string m = MessageOf([] { FindController("mpc"); });
  EXPECT_NE(m.find("unknown controller 'mpc' (expected pid, lqr, hinf, smc"), std::string::npos) << m;
  // A long or binary name is cut in the message.
  const std::string long_name(100000, 'x');
  EXPECT_LT(MessageOf([&] { FindController(long_name); }).size(), 300u);
}

TEST(ControllerRegistry, TheTable3BoundsAndZeroRulesLiveInTheDescriptors) {
  const auto& smc = FindController("smc").Info().parameters;
  EXPECT_EQ(smc[3].lower, 5.0);
  EXPECT_EQ(smc[4].upper, 900.0);
  EXPECT_EQ(smc[5].lower, 0.02);
  EXPECT_EQ(FindController("hinf").Info().parameters[3].upper, 400.0);
  // Integral and derivative gains may be zero; nothing else may (whatever its name).
  for (const Controller* c : Controllers()) {
    for (const auto& p : c->Info().parameters) {
      const bool integral_or_derivative = p.name.starts_with("ki_") || p.name.starts_with("kd_");
      EXPECT_EQ(p.may_be_zero, integral_or_derivative) << c->Info().name << " " << p.name;
      EXPECT_LT(p.lower, p.upper);
    }
  }
}

std::vector<std::pair<std::string, double>> SmcValues() {
  return {{"kp_o", 40}, {"ki_o", 0.1}, {"kd_o", 15.0651}, {"beta", 58.4464}, {"k_smc", 730.898}, {"eps", 0.02}};
}

TEST(ParameterSet, BuildsAndConverts) {
  const auto set = MakeParameterSet(FindController("smc"), SmcValues(), "test");
  const auto cfg = ToPidSmc(set);
  EXPECT_EQ(cfg.outer.kp, 40.0);
  EXPECT_EQ(cfg.outer.nf, kFixedOuterFilterBandwidth);
  EXPECT_EQ(cfg.smc.k, 730.898);
  EXPECT_EQ(set.Get("eps"), 0.02);
  EXPECT_EQ(set.controller_name(), "smc");
  EXPECT_THROW(ToPidPid(set), InvalidInput);
  EXPECT_THROW(ParameterSet{}.Of(), InvalidInput);
}

TEST(ParameterSet, RejectsMissingUnknownDuplicateNanNegative) {
  const Controller& smc = FindController("smc");
  auto v = SmcValues();
  v.pop_back();
  EXPECT_THROW(MakeParameterSet(smc, v, "f"), InvalidInput);
  v = SmcValues();
  v.emplace_back("gamma", 1.0);
  EXPECT_THROW(MakeParameterSet(smc, v, "f"), InvalidInput);
  v = SmcValues();
  v.emplace_back("beta", 1.0);
  EXPECT_THROW(MakeParameterSet(smc, v, "f"), InvalidInput);
  v = SmcValues();
  v[3].second = std::nan("");
  EXPECT_THROW(MakeParameterSet(smc, v, "f"), InvalidInput);
  v = SmcValues();
  v[0].second = -1.0;
  const std::string m = MessageOf([&] { MakeParameterSet(smc, v, "f.json"); });
  EXPECT_NE(m.find("kp_o"), std::string::npos);
  EXPECT_NE(m.find("f.json"), std::string::npos);
  v = SmcValues();
  v[1].second = 0.0;  // an integral gain may be zero
  EXPECT_NO_THROW(MakeParameterSet(smc, v, "f"));
}

// A plug-in written as a user would, outside the library: a PD attitude law (no integral, derivative on the body
// rates), registered at run time, evaluated on S1 and D3 like the shipped ones.
struct PdLaw {
  static constexpr int kStates = 0;
  double kp, kd;
  Eigen::Vector3d Control(const Eigen::Vector3d& eta_ref, const Eigen::Vector3d& eta, const Eigen::Vector3d& w_B,
                          const Eigen::Vector3d&, const double*, double*) const {
    return -kp * control::AttitudeError(eta, eta_ref) - kd * w_B;
  }
};
struct PdTraits {
  using Law = PdLaw;
  static ControllerInfo Info() {
    ControllerInfo info;
    info.name = "test-pd";
    info.family = "pid-test-pd";
    info.description = "PD attitude law of a test";
    info.parameters = {{"kp_o", 2, 40, false, "", ""}, {"ki_o", 0.1, 20, true, "", ""}, {"kd_o", 0.5, 20, true, "", ""},
                       {"kp", 0.5, 12, false, "", ""}, {"kd", 0.1, 6, false, "", ""}};
    return info;
  }
  static control::OuterLoopGains OuterGains(std::span<const double> v) { return {v[0], v[1], v[2], 100.0}; }
  static std::optional<Law> MakeLaw(const model::QuadrotorParams&, std::span<const double> v, SynthesisInfo*) {
    return Law{v[3], v[4]};
  }
  static void ValidateMore(std::span<const double> v, std::string_view origin) {
    if (v[4] > v[3]) throw InvalidInput(fmt::format("{}: kd must not exceed kp in this test", origin));
  }
};

const Controller& TestPd() {
  static const Controller& c = RegisterController(std::make_unique<CascadeController<PdTraits>>());
  return c;
}

TEST(ControllerPlugin, AUserControllerIsEvaluatedLikeTheShippedOnes) {
  const Controller& pd = TestPd();
  EXPECT_EQ(&FindController("test-pd"), &pd);
  const ParameterSet set = MakeParameterSet(pd, Values{{"kp_o", 20}, {"ki_o", 1.2}, {"kd_o", 11}, {"kp", 3.0},
                                                 {"kd", 0.6}}, "test");
  const StepEvaluation s1 = EvaluateStep(io::DefaultPlantParams(), set, io::ShippedScenario("s1"));
  EXPECT_TRUE(s1.sim.ran);
  EXPECT_EQ(s1.sim.status, ode::Status::kReachedEnd);
  EXPECT_FALSE(s1.synthesis.performed);
  EXPECT_LT(std::fabs(s1.channels[kChZ].sse), 0.1);
  const SweepEvaluation d3 =
      EvaluateSweep(io::DefaultPlantParams(), set, io::ShippedScenario("d3"), {.azimuth_step_deg = 90.0});
  EXPECT_EQ(d3.azimuths.size(), 4u);
  // The plug-in's own validation runs wherever a set is built or simulated.
  const std::string m = MessageOf([&] {
    MakeParameterSet(pd, Values{{"kp_o", 20}, {"ki_o", 1.2}, {"kd_o", 11}, {"kp", 1.0}, {"kd", 2.0}}, "bad.json");
  });
  EXPECT_NE(m.find("bad.json: kd must not exceed kp"), std::string::npos) << m;
}

TEST(ControllerPlugin, RegistrationRefusesTakenNamesAndBadDescriptors) {
  (void)TestPd();
  EXPECT_NE(MessageOf([] { RegisterController(std::make_unique<CascadeController<PdTraits>>()); })
                .find("already registered"),
            std::string::npos);
  struct BadBounds : PdTraits {
    static ControllerInfo Info() {
      ControllerInfo info = PdTraits::Info();
      info.name = "test-bad";
      info.family = "pid-test-bad";
      info.parameters[3].lower = 20.0;  // lower > upper
      return info;
    }
  };
  EXPECT_NE(MessageOf([] { RegisterController(std::make_unique<CascadeController<BadBounds>>()); }).find("kp"),
            std::string::npos);
  struct ZeroLower : PdTraits {
    static ControllerInfo Info() {
      ControllerInfo info = PdTraits::Info();
      info.name = "test-zero";
      info.family = "pid-test-zero";
      info.parameters[4].lower = 0.0;  // kd may not be zero, so its box may not reach 0
      return info;
    }
  };
  EXPECT_NE(MessageOf([] { RegisterController(std::make_unique<CascadeController<ZeroLower>>()); }).find("'kd'"),
            std::string::npos);
  EXPECT_EQ(LookupController("test-bad"), nullptr);
  EXPECT_EQ(LookupController("test-zero"), nullptr);
  EXPECT_THROW(RegisterController(nullptr), InvalidInput);
}

// qtune synth asks the law what it offers (Controller::AnalyzeAtHover), not its name: the shipped laws'
// analyses are the synthesis and stability functions of lib/control on the same values, and a law without a
// synthesis step or a linear check (SMC, SO3, a plug-in that declares none) offers nothing.
TEST(ControllerAnalysis, EachLawOffersItsOwnLinearAnalysisAtHover) {
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const ParameterSet pid = io::ResolveParameterSet("pid-pso");
  const HoverAnalysis a_pid = pid.Of().AnalyzeAtHover(plant, pid.values);
  ASSERT_TRUE(a_pid.routh_hurwitz && !a_pid.gain);
  const auto rh = control::PidRouthHurwitz(plant, ToPidPid(pid).inner);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ((*a_pid.routh_hurwitz)[i].a0, rh[i].a0) << i;
  const ParameterSet lqr = io::ResolveParameterSet("lqr-pso");
  const HoverAnalysis a_lqr = lqr.Of().AnalyzeAtHover(plant, lqr.values);
  ASSERT_TRUE(a_lqr.gain && !a_lqr.routh_hurwitz);
  EXPECT_FALSE(a_lqr.gain_has_gamma);
  EXPECT_EQ(a_lqr.gain->K, control::SynthesizeLqrGain(plant, ToPidLqr(lqr).q, ToPidLqr(lqr).r).K);
  const ParameterSet hinf = io::ResolveParameterSet("hinf-pso");
  const HoverAnalysis a_hinf = hinf.Of().AnalyzeAtHover(plant, hinf.values);
  ASSERT_TRUE(a_hinf.gain);
  EXPECT_TRUE(a_hinf.gain_has_gamma);
  EXPECT_TRUE(a_hinf.gain->ok);
  EXPECT_NEAR(a_hinf.gain->gamma / a_hinf.gain->gamma_opt, 1.01, 1e-12);
  for (const char* name : {"smc-pso", "so3-baseline"}) {
    const ParameterSet set = io::ResolveParameterSet(name);
    EXPECT_TRUE(set.Of().AnalyzeAtHover(plant, set.values).empty()) << name;
  }
  EXPECT_TRUE(TestPd().AnalyzeAtHover(plant, std::vector<double>{20, 1.2, 11, 3.0, 0.6}).empty());
  // The values are validated first, as for a simulation.
  EXPECT_THROW(lqr.Of().AnalyzeAtHover(plant, std::vector<double>(12, -1.0)), InvalidInput);
}

TEST(So3Controller, ShippedBaselineIsStableOnEveryScenario) {
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const ParameterSet set = io::ResolveParameterSet("so3-baseline");
  const PidSo3Config cfg = ToPidSo3(set);
  EXPECT_EQ(cfg.inner.kr_rp, 400.0);
  EXPECT_EQ(cfg.outer.nf, kFixedOuterFilterBandwidth);
  const StepEvaluation d1 = EvaluateStep(plant, set, io::ShippedScenario("d1"));
  ASSERT_EQ(d1.sim.status, ode::Status::kReachedEnd);
  for (int c = 0; c < 6; ++c) EXPECT_TRUE(d1.channels[c].settling_time.has_value()) << kStepChannelNames[c];
  const TrackingEvaluation d2 = EvaluateTracking(plant, set, io::ShippedScenario("d2"));
  ASSERT_EQ(d2.sim.status, ode::Status::kReachedEnd);
  EXPECT_LT(d2.tracking.rmse, 2.0);
  const SweepEvaluation d3 = EvaluateSweep(plant, set, io::ShippedScenario("d3"));
  EXPECT_EQ(d3.summary.coverage_pct, 100.0);
}

TEST(So3Controller, NearHoverItMatchesThePdLawItLinearizesTo) {
  // Small commands (a 1 cm step): the SO(3) law and a PD law with gains J kr / l, J kw / l (per axis) on the same
  // cascade give the same response to first order in the step, so their position errors agree closely.
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  Scenario s = io::ShippedScenario("s1");
  s.reference.position_final = Eigen::Vector3d(0.01, 0.005, 0.005);  // every channel steps (the metrics need it)
  s.reference.yaw_final = 1e-3;  // a step must change the value (the psi channel's metrics); 0.06 deg
  const ParameterSet so3 = MakeParameterSet(FindController("so3"), Values{{"kp_o", 4}, {"ki_o", 0.2}, {"kd_o", 3},
                                                                    {"kr_rp", 400}, {"kw_rp", 32},
                                                                    {"kr_y", 400}, {"kw_y", 32}}, "so3");
  // The test PD law takes one gain pair for all axes, so kr and kw are equal on every axis, and Ix = Iy:
  // U2 = Ix (-kr e - kw p) / l.
  const double scale = plant.inertia[0] / plant.arm_length;
  const ParameterSet pd = MakeParameterSet(TestPd(), Values{{"kp_o", 4}, {"ki_o", 0.2}, {"kd_o", 3},
                                                      {"kp", 400 * scale}, {"kd", 32 * scale}}, "pd");
  Trajectory a, b;
  EvaluateStep(plant, so3, s, &a);
  EvaluateStep(plant, pd, s, &b);
  // Compare x at common times (the step sequences differ slightly): interpolate b at a's sample times.
  double worst = 0.0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    while (j + 1 < b.size() && b.t[j + 1] < a.t[i]) ++j;
    if (j + 1 >= b.size()) break;
    const double w = (a.t[i] - b.t[j]) / (b.t[j + 1] - b.t[j]);
    const double xb = b.x[model::kX][j] + w * (b.x[model::kX][j + 1] - b.x[model::kX][j]);
    worst = std::max(worst, std::fabs(a.x[model::kX][i] - xb));
  }
  // The yaw axis differs (PD scales U4 by Ix/l, SO(3) by Iz) but yaw stays at 0; the gyroscopic term is second
  // order. 1 % of the step.
  EXPECT_LT(worst, 1e-4);
}

}  // namespace
}  // namespace qtune::sim
