// Objectives as data (qtune/problems/objective.h): weighted sums of reported metrics checked against the
// evaluations they read, penalties, undefined metrics, failures as statuses, strict files, and tuning problems
// on any scenario.
#include "qtune/problems/objective.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>

#include "qtune/core/error.h"
#include "../support/message_of.h"
#include "qtune/io/data.h"
#include "qtune/problems/tuning.h"
#include "qtune/sim/envelope.h"

namespace qtune::problems {
namespace {

using qtune::testing::MessageOf;

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string file = ::testing::TempDir() + "/" + name;
  std::ofstream(file) << text;
  return file;
}

TEST(Objective, ShippedD2RmseIsTheTrackingRmse) {
  const auto plant = io::DefaultPlantParams();
  const ObjectiveSpec spec = ResolveObjective("d2-rmse");
  EXPECT_EQ(spec.scenario, "d2");
  const BoundObjective objective(spec, io::ShippedScenario("d2"));
  for (const char* name : {"pid-pso", "so3-baseline"}) {
    const auto set = io::ResolveParameterSet(name);
    const opt::Evaluation e = objective.Evaluate(plant, set);
    const sim::TrackingEvaluation d2 = sim::EvaluateTracking(plant, set, io::ShippedScenario("d2"));
    ASSERT_EQ(e.status, opt::EvalStatus::kOk) << name;
    EXPECT_EQ(e.cost, d2.tracking.rmse) << name;
    EXPECT_EQ(e.metrics.At("rmse"), d2.tracking.rmse);
    EXPECT_EQ(e.metrics.At("rhs_calls"), double(d2.sim.stats.rhs_calls));
  }
}

TEST(Objective, ShippedD3WorstTiltIsTheSweepsWorstTiltPlusTheUncoveredPercent) {
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet("smc-pso");
  const BoundObjective objective(ResolveObjective("d3-worst-tilt"), io::ShippedScenario("d3"));
  const opt::Evaluation e = objective.Evaluate(plant, set);
  const sim::SweepEvaluation d3 = sim::EvaluateSweep(plant, set, io::ShippedScenario("d3"));
  ASSERT_EQ(e.status, opt::EvalStatus::kOk);
  EXPECT_EQ(e.cost, d3.summary.worst_tilt_deg + std::max(0.0, 100.0 - d3.summary.coverage_pct));
  // Under a disturbance 40 times the paper's, some directions flip: the coverage penalty counts.
  sim::Scenario strong = io::ShippedScenario("d3");
  strong.sweep_horizontal_force *= 40.0;
  strong.sweep_vertical_force *= 40.0;
  const opt::Evaluation f = BoundObjective(ResolveObjective("d3-worst-tilt"), strong).Evaluate(plant, set);
  const sim::SweepEvaluation d3s = sim::EvaluateSweep(plant, set, strong);
  ASSERT_EQ(f.status, opt::EvalStatus::kOk);
  ASSERT_LT(d3s.summary.coverage_pct, 100.0);
  EXPECT_EQ(f.cost, d3s.summary.worst_tilt_deg + (100.0 - d3s.summary.coverage_pct));
}

TEST(Objective, WeightedSumsAndOneSidedPenaltiesAreExact) {
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet("lqr-pso");
  const sim::Scenario s1 = io::ShippedScenario("s1");
  const sim::StepEvaluation step = sim::EvaluateStep(plant, set, s1);
  ObjectiveSpec spec;
  spec.name = "mix";
  spec.kind = ObjectiveSpec::Kind::kWeightedSum;
  spec.terms = {{"position.itae", 2.0, std::nullopt}, {"effort_normalized", 0.25, std::nullopt}};
  MetricPenalty above{"channels.x.overshoot_pct", MetricPenalty::Side::kAbove, 0.1, 3.0, std::nullopt};
  MetricPenalty below{"omega_rms", MetricPenalty::Side::kBelow, 10.0, 0.5, std::nullopt};
  MetricPenalty inactive{"saturation_pct", MetricPenalty::Side::kAbove, 1e9, 7.0, std::nullopt};
  spec.penalties = {above, below, inactive};
  const opt::Evaluation e = BoundObjective(spec, s1).Evaluate(plant, set);
  ASSERT_EQ(e.status, opt::EvalStatus::kOk);
  const double expected = 2.0 * step.position.itae + 0.25 * step.effort_normalized +
                          3.0 * std::max(0.0, *step.channels[sim::kChX].overshoot_pct - 0.1) +
                          0.5 * std::max(0.0, 10.0 - step.omega_rms);
  EXPECT_NEAR(e.cost, expected, 1e-14 * expected);
  ASSERT_GT(*step.channels[sim::kChX].overshoot_pct, 0.1);  // the above-penalty is active
  ASSERT_LT(step.omega_rms, 10.0);                          // and the below-penalty too
  EXPECT_EQ(e.metrics.At("channels.x.overshoot_pct"), *step.channels[sim::kChX].overshoot_pct);
}

TEST(Objective, AnUndefinedMetricIsAStatusUnlessTheTermSaysWhatToUse) {
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet("pid-baseline");
  sim::Scenario short_s1 = io::ShippedScenario("s1");
  short_s1.horizon = 1.0;  // nothing settles within 1 s
  ObjectiveSpec spec;
  spec.name = "settle";
  spec.kind = ObjectiveSpec::Kind::kWeightedSum;
  spec.terms = {{"channels.x.settling_time", 1.0, std::nullopt}};
  const opt::Evaluation e = BoundObjective(spec, short_s1).Evaluate(plant, set);
  EXPECT_EQ(e.status, opt::EvalStatus::kMetricUndefined);
  EXPECT_EQ(e.cost, spec.failure_penalty);
  EXPECT_EQ(opt::EvalStatusName(e.status), "metric_undefined");
  spec.terms[0].undefined = 2.0;  // 2 T_f, as J does
  const opt::Evaluation f = BoundObjective(spec, short_s1).Evaluate(plant, set);
  EXPECT_EQ(f.status, opt::EvalStatus::kOk);
  EXPECT_EQ(f.cost, 2.0);
}

TEST(Objective, FailedSimulationsAreStatusesWithTheFailurePenaltyNeverNan) {
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet("smc-pso");
  for (const char* name : {"d2-rmse", "d3-worst-tilt", "j"}) {
    const ObjectiveSpec spec = ResolveObjective(name);
    sim::Scenario s = io::ShippedScenario(spec.scenario);
    s.integrator.max_rhs_calls = 100;  // every run hits the cap
    const opt::Evaluation e = BoundObjective(spec, s).Evaluate(plant, set);
    EXPECT_EQ(e.status, opt::EvalStatus::kSimulationFailed) << name;
    EXPECT_EQ(e.cost, spec.failure_penalty) << name;
  }
}

TEST(Objective, MisuseIsRejectedWhenTheObjectiveIsBound) {
  const ObjectiveSpec j = DefaultObjective();
  std::string m = MessageOf([&] { BoundObjective(j, io::ShippedScenario("d2")); });
  EXPECT_NE(m.find("J is defined on step scenarios"), std::string::npos) << m;
  ObjectiveSpec spec = ResolveObjective("d2-rmse");
  m = MessageOf([&] { BoundObjective(spec, io::ShippedScenario("s1")); });
  EXPECT_NE(m.find("reports no metric 'rmse'"), std::string::npos) << m;
  EXPECT_NE(m.find("position.itae"), std::string::npos) << m;  // the known ones are listed
  spec.terms[0].weight = -1.0;
  EXPECT_THROW(BoundObjective(spec, io::ShippedScenario("d2")), InvalidInput);
  spec.terms.clear();
  EXPECT_THROW(BoundObjective(spec, io::ShippedScenario("d2")), InvalidInput);  // nothing to minimize
  EXPECT_NE(MessageOf([] { ResolveObjective("nope"); }).find("shipped: d2-rmse, d3-worst-tilt, j, j-robust"),
            std::string::npos);
  // Every metric name of every kind is read from its evaluation (the catalogue has no dangling entry).
  for (const auto kind : {sim::MetricsKind::kStep, sim::MetricsKind::kTracking, sim::MetricsKind::kSweep})
    EXPECT_FALSE(MetricNames(kind).empty());
}

TEST(Objective, FilesAreStrict) {
  const std::string good = R"({"kind": "weighted_sum", "scenario": "d2", "terms": [{"metric": "rmse", "weight": 1}],
    "penalties": [{"metric": "tilt_max_deg", "above": 30, "weight": 0.5}], "failure_penalty": 1e6})";
  const ObjectiveSpec s = LoadObjective(WriteFile("qtune_obj_good.json", good));
  EXPECT_EQ(s.name, "qtune_obj_good");  // the file's stem without a "name"
  ASSERT_EQ(s.penalties.size(), 1u);
  EXPECT_EQ(s.penalties[0].threshold, 30.0);
  struct Case {
    const char* text;
    const char* message;
  };
  for (
      const Case& c : std::initializer_list<Case>{
          {R"({"scenario": "d2", "terms": [], "failure_penalty": 1})", "missing key 'kind'"},
          {R"({"kind": "magic", "scenario": "d2", "failure_penalty": 1})",
           "'kind' must be \"j\" or \"weighted_sum\""},
          {R"({"kind": "weighted_sum", "scenario": "d2", "terms": [{"metric": "rmse", "weight": 1, "wieght": 2}],
                "failure_penalty": 1})",
           "unknown key 'wieght'"},
          {R"({"kind": "weighted_sum", "scenario": "d2", "penalties": [{"metric": "rmse", "above": 1, "below": 2,
                "weight": 1}], "failure_penalty": 1})",
           "exactly one of 'above' or 'below'"},
          {R"({"kind": "weighted_sum", "scenario": "d2", "terms": [{"metric": "rmse", "weight": 1}],
                "failure_penalty": 1, "failure_penalty": 2})",
           "appears twice"},
          {R"({"kind": "weighted_sum", "scenario": "d9", "terms": [{"metric": "rmse", "weight": 1}],
                "failure_penalty": 1})",
           "names no shipped scenario"},
          {R"({"kind": "weighted_sum", "scenario": "d2", "terms": [{"metric": "rmse", "weight": 1}],
                "failure_penalty": 0})",
           "failure_penalty"},
          {R"({"kind": "weighted_sum", "scenario": "d2", "terms": [{"metric": "summary.worst_tilt_deg",
                "weight": 1}], "failure_penalty": 1})",
           "reports no metric 'summary.worst_tilt_deg'"},
          {R"({"kind": "j", "scenario": "s1-tuning", "terms": []})", "unknown key 'terms'"},
          // Reported, but always null on a step scenario: an objective on it would score a constant.
          {R"({"kind": "weighted_sum", "scenario": "s1", "terms": [{"metric": "channels.phi.overshoot_pct",
                "weight": 1}], "failure_penalty": 1})",
           "'channels.phi.overshoot_pct' is not for objectives on step"},
          {R"({"kind": "weighted_sum", "scenario": "d1", "penalties": [{"metric": "channels.theta.overshoot_pct",
                "above": 1, "weight": 1}], "failure_penalty": 1})",
           "roll and pitch have no overshoot"},
      }) {
    const std::string m = MessageOf([&] { LoadObjective(WriteFile("qtune_obj_bad.json", c.text)); });
    EXPECT_NE(m.find(c.message), std::string::npos) << c.text << "\n -> " << m;
    EXPECT_NE(m.find("qtune_obj_bad.json"), std::string::npos) << m;
  }
}

// The fuzzer's finding in the objective reader (docs/fuzzing.md): a key with a newline and a long scenario name
// were echoed raw, so the one-line message became several lines or megabytes long.
TEST(Objective, EchoesOfTheInputAreOneLineAndCut) {
  const std::string key_with_newline = R"({"kind": "j", "scenario": "s1-tuning", "settli\nng": 1})";
  std::string m = MessageOf([&] { LoadObjective(WriteFile("qtune_obj_echo.json", key_with_newline)); });
  EXPECT_NE(m.find("unknown key"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  const std::string long_name = R"({"kind": "weighted_sum", "terms": [{"metric": "rmse", "weight": 1}],)"
                                 R"( "failure_penalty": 1, "scenario": ")" + std::string(100000, 'x') + R"("})";
  m = MessageOf([&] { LoadObjective(WriteFile("qtune_obj_echo.json", long_name)); });
  EXPECT_NE(m.find("names no shipped scenario"), std::string::npos) << m.substr(0, 300);
  EXPECT_LT(m.size(), 1000u);
  EXPECT_EQ(m.find('\n'), std::string::npos);
}

TEST(Objective, AFlipMarginLeavesRoomForEveryMetricItReports) {
  // Each term's metric, steps, rhs_calls, H-infinity's gamma and the margin's three values share one
  // evaluation's 16 metric slots: 10 distinct terms with a flip margin evaluate, 11 are refused when the
  // objective is checked (they used to pass the check and throw at the first evaluation).
  const std::vector<std::string> names = MetricNames(sim::MetricsKind::kStep);
  ASSERT_GE(names.size(), 11u);
  ObjectiveSpec spec;
  spec.name = "many";
  spec.kind = ObjectiveSpec::Kind::kWeightedSum;
  spec.scenario = "s1";
  spec.flip_margin = FlipMarginPenalty{};
  spec.flip_margin->azimuth_step_deg = 120.0;
  spec.flip_margin->s_target = 1.0;  // below the margin: one simulation per azimuth
  for (std::size_t i = 0; i < 10; ++i) spec.terms.push_back({names[i], 1e-3, 0.0});
  const opt::Evaluation e = BoundObjective(spec, io::ShippedScenario("s1"))
                                .Evaluate(io::DefaultPlantParams(), io::ResolveParameterSet("hinf-pso"));
  EXPECT_EQ(e.status, opt::EvalStatus::kOk);
  EXPECT_TRUE(e.metrics.Contains("gamma"));
  EXPECT_TRUE(e.metrics.Contains("margin_simulations"));
  spec.terms.push_back({names[10], 1e-3, 0.0});
  EXPECT_NE(
      MessageOf([&] { spec.Validate(); }).find("at most 10 terms and penalties in all with a flip_margin"),
      std::string::npos);
  spec.flip_margin.reset();
  EXPECT_NO_THROW(spec.Validate());  // 11 without one
}

TEST(Objective, ADefinitionReadsBackToTheSameObjectiveAndNamesItsUnit) {
  // Every shipped objective, and one with penalties and an 'undefined', through its definition and back.
  std::vector<ObjectiveSpec> specs;
  for (const std::string& name : ShippedObjectiveNames()) specs.push_back(ResolveObjective(name));
  ObjectiveSpec mixed = ResolveObjective("d2-rmse");
  mixed.name = "mixed";
  mixed.terms.push_back({"effort_normalized", 0.1, 0.0});
  MetricPenalty p;
  p.metric = "rmse";
  p.side = MetricPenalty::Side::kAbove;
  p.threshold = 0.5;
  p.weight = 3.0;
  p.undefined = 2.0;
  mixed.penalties.push_back(p);
  specs.push_back(mixed);
  for (const ObjectiveSpec& spec : specs) {
    const std::string text = ObjectiveDefinition(spec);
    EXPECT_EQ(text.find('\n'), std::string::npos) << spec.name;  // one line
    const std::string file = WriteFile(spec.name + "-definition.json", text);
    EXPECT_EQ(ObjectiveDefinition(LoadObjective(file)), text) << spec.name;
  }
  // Units from the metric table: the RMSE is in m; J, a flip margin and a mix of units are dimensionless.
  EXPECT_EQ(ObjectiveUnit(ResolveObjective("d2-rmse"), sim::MetricsKind::kTracking), "m");
  EXPECT_EQ(ObjectiveUnit(ResolveObjective("j"), sim::MetricsKind::kStep), "");
  EXPECT_EQ(ObjectiveUnit(ResolveObjective("j-robust"), sim::MetricsKind::kStep), "");
  EXPECT_EQ(ObjectiveUnit(mixed, sim::MetricsKind::kTracking), "");  // m and s
  EXPECT_EQ(MakeTuningProblem("so3", "d2-rmse")->CostUnit(), "m");
  EXPECT_EQ(MakeTuningProblem("pid")->CostUnit(), "");
}

TEST(Objective, TheFlipMarginPenaltyIsTheEnvelopesShortfall) {
  const auto plant = io::DefaultPlantParams();
  ObjectiveSpec robust = ResolveObjective("j-robust");
  ASSERT_TRUE(robust.flip_margin.has_value());
  EXPECT_EQ(robust.flip_margin->azimuth_step_deg, 15.0);  // the envelope's grid (docs/objectives.md)
  robust.flip_margin->azimuth_step_deg = 45.0;            // 8 azimuths keep the test short
  const BoundObjective objective(robust, io::ShippedScenario("s1-tuning"));
  const auto set = io::ResolveParameterSet("pid-pso");
  const opt::Evaluation e = objective.Evaluate(plant, set);
  ASSERT_EQ(e.status, opt::EvalStatus::kOk);
  // The same margin computed independently through the envelope API, and J through the J-only objective.
  sim::EnvelopeOptions o;
  o.azimuth_step_deg = 45.0;
  o.rel_tol = 1e-2;
  o.check_points = 0;
  const sim::EnvelopeResult envelope = sim::EvaluateEnvelope(plant, set, io::ShippedScenario("d3"), o);
  ASSERT_TRUE(envelope.margin.has_value());
  ASSERT_LT(*envelope.margin, 5.0);  // PID-PSO's margin is about 3.2-3.5: the penalty is active
  const double j = EvaluateObjective(plant, set, io::ShippedScenario("s1-tuning")).cost;
  const double margin = e.metrics.At("flip_margin");
  EXPECT_NEAR(margin, *envelope.margin, 2e-2 * *envelope.margin);
  EXPECT_EQ(e.metrics.At("margin_penalty"), 2.0 * (5.0 - margin));
  EXPECT_EQ(e.cost, j + 2.0 * (5.0 - margin));
  EXPECT_GE(e.metrics.At("margin_simulations"), 8.0);
  // Its RHS calls are J's and the margin search's.
  const opt::Evaluation j_only = EvaluateObjective(plant, set, io::ShippedScenario("s1-tuning"));
  EXPECT_GT(e.metrics.At("rhs_calls"), j_only.metrics.At("rhs_calls") + 8 * 1000);
  // Pruning: a threshold between J and the cost stops the search with a lower bound above it; one above the cost
  // changes nothing.
  const double threshold = j + 0.5 * (e.cost - j);
  const opt::Evaluation pruned = objective.Evaluate(plant, set, nullptr, threshold);
  EXPECT_EQ(pruned.status, opt::EvalStatus::kPruned);
  EXPECT_GT(pruned.cost, threshold);
  EXPECT_LE(pruned.cost, e.cost);
  const opt::Evaluation kept = objective.Evaluate(plant, set, nullptr, e.cost + 1e-9);
  EXPECT_EQ(kept.status, opt::EvalStatus::kOk);
  EXPECT_EQ(kept.cost, e.cost);
  // A target below the margin costs nothing extra and one simulation per azimuth; the margin reads as the cap.
  ObjectiveSpec lenient = robust;
  lenient.flip_margin->s_target = 1.0;
  const opt::Evaluation l = BoundObjective(lenient, io::ShippedScenario("s1-tuning")).Evaluate(plant, set);
  EXPECT_EQ(l.cost, j);
  EXPECT_EQ(l.metrics.At("flip_margin"), 1.0);
  EXPECT_EQ(l.metrics.At("margin_simulations"), 8.0);
  // Misuse: a step scenario for the envelope, a bad target, a bad azimuth step, the retired scale_max key.
  ObjectiveSpec bad = robust;
  bad.flip_margin->scenario = "s1";
  EXPECT_NE(MessageOf([&] { BoundObjective(bad, io::ShippedScenario("s1-tuning")); }).find("must be a sweep scenario"),
            std::string::npos);
  bad = robust;
  bad.flip_margin->s_target = 0.0;
  EXPECT_THROW(bad.Validate(), InvalidInput);
  bad = robust;
  bad.flip_margin->azimuth_step_deg = 7.0;
  EXPECT_NE(MessageOf([&] { bad.Validate(); }).find("flip_margin: azimuth step"), std::string::npos);
  std::ifstream shipped(io::DataDir() / "objective" / "j-robust.json");
  std::string with_scale_max((std::istreambuf_iterator<char>(shipped)), std::istreambuf_iterator<char>());
  const auto at = with_scale_max.find("\"rel_tol\"");
  ASSERT_NE(at, std::string::npos);
  with_scale_max.insert(at, "\"scale_max\": 50.0, ");
  const std::string m = MessageOf([&] { LoadObjective(WriteFile("qtune_obj_scale_max.json", with_scale_max)); });
  EXPECT_NE(m.find("scale_max"), std::string::npos) << m;
}

TEST(TuningProblemOnAnyScenario, NamesAndCostsFollowTheObjective) {
  const auto d2 = MakeTuningProblem("pid", "d2-rmse");
  EXPECT_EQ(d2->Name(), "pid-pid:d2-rmse");
  EXPECT_EQ(d2->objective().scenario().name, "d2");
  const auto so3_d1 = MakeTuningProblem("so3", "j", "d1");
  EXPECT_EQ(so3_d1->Name(), "pid-so3:j@d1");
  EXPECT_EQ(MakeTuningProblem("pid")->Name(), "pid-pid");
  // The same names through the registry a study uses.
  EXPECT_EQ(MakeProblem("pid:d2-rmse")->Name(), "pid-pid:d2-rmse");
  EXPECT_EQ(MakeProblem("so3:j@d1")->Name(), "pid-so3:j@d1");
  for (const char* bad : {"pid:", "mpc:j", "pid:j@", "pid:nope", "pid:d2-rmse@s1"})
    EXPECT_THROW(MakeProblem(bad), InvalidInput) << bad;
  // The problem's cost of a set is the objective's.
  const auto set = io::ResolveParameterSet("pid-pso");
  const opt::Vector x = Eigen::Map<const opt::Vector>(set.values.data(), long(set.values.size()));
  EXPECT_EQ(d2->Evaluate(x).cost,
            sim::EvaluateTracking(io::DefaultPlantParams(), set, io::ShippedScenario("d2")).tracking.rmse);
}

}  // namespace
}  // namespace qtune::problems
