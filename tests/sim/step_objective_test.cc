// J's terms on the fly (qtune/sim/step_objective.h) against the terms read off a full EvaluateStep: the same
// numbers, bit for bit, for every registered controller, on every shipped parameter set and on random points of
// the tuning box, on S1 and D1, failures included.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "qtune/core/error.h"
#include "qtune/io/data.h"
#include "qtune/sim/controller.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/step_objective.h"

namespace qtune::sim {
namespace {

// Equal values (NaN equals NaN): the on-the-fly path promises the full path's numbers exactly.
void ExpectSame(double full, double fly, const std::string& what) {
  if (std::isnan(full)) {
    EXPECT_TRUE(std::isnan(fly)) << what << ": full NaN, on the fly " << fly;
  } else {
    EXPECT_EQ(full, fly) << what << " (relative difference " << std::abs(fly - full) / std::abs(full) << ")";
  }
}

void ExpectSameTerms(const StepObjectiveTerms& full, const StepObjectiveTerms& fly, const std::string& where) {
  ASSERT_EQ(full.defined, fly.defined) << where;
  EXPECT_EQ(full.synthesis.ok, fly.synthesis.ok) << where;
  EXPECT_EQ(full.synthesis.status, fly.synthesis.status) << where;
  EXPECT_EQ(full.sim.ran, fly.sim.ran) << where;
  EXPECT_EQ(full.sim.status, fly.sim.status) << where;
  EXPECT_EQ(full.sim.stats.steps, fly.sim.stats.steps) << where;
  EXPECT_EQ(full.sim.stats.rhs_calls, fly.sim.stats.rhs_calls) << where;
  EXPECT_EQ(full.sim.t_end, fly.sim.t_end) << where;
  for (int c = 0; c < 6; ++c) {
    ExpectSame(full.iae[c], fly.iae[c], where + " iae " + kStepChannelNames[c]);
    ExpectSame(full.itae[c], fly.itae[c], where + " itae " + kStepChannelNames[c]);
  }
  for (int j = 0; j < 4; ++j) {
    const std::string ch = kStepChannelNames[kStepReferenceChannels[j]];
    ExpectSame(full.overshoot_pct[j], fly.overshoot_pct[j], where + " overshoot " + ch);
    ASSERT_EQ(full.settling_time[j].has_value(), fly.settling_time[j].has_value()) << where << " settling " << ch;
    if (full.settling_time[j]) ExpectSame(*full.settling_time[j], *fly.settling_time[j], where + " settling " + ch);
  }
  ExpectSame(full.omega_rms, fly.omega_rms, where + " omega_rms");
}

void CompareOn(const ParameterSet& set, const Scenario& scenario, const std::string& where) {
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const StepObjectiveTerms full = StepObjectiveTermsOf(EvaluateStep(plant, set, scenario));
  const StepObjectiveTerms fly = EvaluateStepObjective(plant, set.Of(), set.values, scenario);
  ExpectSameTerms(full, fly, where + " on " + scenario.name);
}

TEST(StepObjective, EqualsTheFullEvaluationOnEveryShippedSet) {
  for (const char* s : {"s1", "d1"}) {
    const Scenario scenario = io::ShippedScenario(s);
    for (const Controller* c : Controllers()) {
      for (const std::string& name : c->Info().shipped_sets) {
        CompareOn(io::ResolveParameterSet(name), scenario, name);
      }
    }
  }
}

// StepMetricsOf, the metric half of EvaluateStep, on the trajectory EvaluateStep recorded: the same metrics; on a
// trajectory that ends before the step, the undefined ones; on a scenario that is not a step, an error.
TEST(StepMetricsOf, IsTheMetricHalfOfEvaluateStep) {
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const Scenario d1 = io::ShippedScenario("d1");
  for (const char* name : {"pid-pso", "smc-baseline"}) {
    Trajectory tr;
    const StepEvaluation full = EvaluateStep(plant, io::ResolveParameterSet(name), d1, &tr);
    const StepEvaluation again = StepMetricsOf(tr, plant, d1);
    ExpectSameTerms(StepObjectiveTermsOf(full), [&] {
      StepEvaluation e = again;  // the terms' synthesis and sim parts come from the run, which StepMetricsOf has not
      e.synthesis = full.synthesis;
      e.sim = full.sim;
      return StepObjectiveTermsOf(e);
    }(), name);
    ExpectSame(full.saturation_pct, again.saturation_pct, std::string(name) + " saturation");
    ExpectSame(full.effort_normalized, again.effort_normalized, std::string(name) + " effort");
    ASSERT_TRUE(full.position.rise_time.has_value() && again.position.rise_time.has_value()) << name;
    ExpectSame(*full.position.rise_time, *again.position.rise_time, std::string(name) + " rise");
  }
  Trajectory early;
  EXPECT_TRUE(std::isnan(StepMetricsOf(early, plant, d1).omega_rms));
  EXPECT_THROW(StepMetricsOf(early, plant, io::ShippedScenario("d2")), InvalidInput);
}

TEST(StepObjective, EqualsTheFullEvaluationOnRandomPointsOfTheTuningBox) {
  const Scenario scenario = io::ShippedScenario("s1");
  std::mt19937_64 rng(20261217);
  int failed = 0, total = 0;
  for (const Controller* c : Controllers()) {
    for (int k = 0; k < 6; ++k) {
      ParameterSet set;
      set.controller = c;
      set.name = "random";
      for (const ParameterSpec& p : c->Info().parameters) {
        set.values.push_back(std::uniform_real_distribution<double>(p.lower, p.upper)(rng));
      }
      try {
        c->Validate(set.values, "random point");  // a plug-in registered by another test may restrict its box
      } catch (const InvalidInput&) {
        continue;
      }
      const model::QuadrotorParams plant = io::DefaultPlantParams();
      const StepObjectiveTerms full = StepObjectiveTermsOf(EvaluateStep(plant, set, scenario));
      const StepObjectiveTerms fly = EvaluateStepObjective(plant, *c, set.values, scenario);
      ExpectSameTerms(full, fly, c->Info().name + " random " + std::to_string(k));
      ++total;
      failed += !full.synthesis.ok || full.sim.status != ode::Status::kReachedEnd;
    }
  }
  // The box holds failing candidates too (SMC's and H-infinity's especially); both paths must agree on them.
  EXPECT_GT(total, failed);
}

// The shipped scenarios hold the vehicle at rest before the step (t0 = 0.1 s), so the part of J before the step
// is zero there. Here a gust moves it before a late step, so the pre-step IAE, the peak before the step and the
// split of the sample piece around t0 count.
TEST(StepObjective, EqualsTheFullEvaluationWithMotionBeforeTheStep) {
  Scenario scenario = io::ShippedScenario("d1");
  scenario.wind.t_on = 0.5;
  scenario.wind.t_off = 2.0;
  scenario.reference.t_step = 2.5004;  // inside a sample piece, not on a sample
  scenario.horizon = 12.0;
  for (const char* name : {"pid-pso", "smc-pso", "so3-baseline"}) {
    const ParameterSet set = io::ResolveParameterSet(name);
    CompareOn(set, scenario, name);
    const StepObjectiveTerms fly = EvaluateStepObjective(io::DefaultPlantParams(), set.Of(), set.values, scenario);
    EXPECT_GT(fly.iae[kChX], 0.0) << name;
  }
}

// A run that ends before the step (here: an RHS cap) leaves the terms undefined on both paths.
TEST(StepObjective, ARunThatEndsBeforeTheStepIsUndefinedOnBothPaths) {
  Scenario scenario = io::ShippedScenario("s1");
  scenario.integrator.max_rhs_calls = 50;
  const ParameterSet set = io::ResolveParameterSet("pid-pso");
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const StepObjectiveTerms fly = EvaluateStepObjective(plant, set.Of(), set.values, scenario);
  EXPECT_FALSE(fly.defined);
  EXPECT_EQ(fly.sim.status, ode::Status::kRhsCallCap);
  EXPECT_TRUE(std::isnan(fly.iae[0]));
  CompareOn(set, scenario, "pid-pso capped");
}

TEST(StepObjective, RejectsAScenarioThatIsNotAStep) {
  const ParameterSet set = io::ResolveParameterSet("pid-pso");
  EXPECT_THROW(EvaluateStepObjective(io::DefaultPlantParams(), set.Of(), set.values, io::ShippedScenario("d2")),
               InvalidInput);
}

// A plug-in that implements Controller directly, without SimulateCascadeSamples: the default replays a recorded
// trajectory and gives the same terms.
class Forwarding final : public Controller {
 public:
  explicit Forwarding(const Controller& inner) : inner_(inner) {}
  const ControllerInfo& Info() const override { return inner_.Info(); }
  std::optional<SimulationInfo> SimulateCascade(const model::QuadrotorParams& plant, std::span<const double> values,
                                                const Scenario& scenario, Trajectory* trajectory,
                                                SynthesisInfo* synthesis) const override {
    return inner_.SimulateCascade(plant, values, scenario, trajectory, synthesis);
  }
  std::unique_ptr<const PreparedAttitudeLaw> PrepareAttitude(const model::QuadrotorParams& plant,
                                                             std::span<const double> values,
                                                             SynthesisInfo* synthesis) const override {
    return inner_.PrepareAttitude(plant, values, synthesis);
  }

 private:
  const Controller& inner_;
};

TEST(StepObjective, TheDefaultSamplePathOfAPlugInReplaysItsTrajectory) {
  const ParameterSet set = io::ResolveParameterSet("lqr-pso");
  const Forwarding forwarding(set.Of());
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const Scenario scenario = io::ShippedScenario("d1");
  ExpectSameTerms(EvaluateStepObjective(plant, set.Of(), set.values, scenario),
                  EvaluateStepObjective(plant, forwarding, set.values, scenario), "lqr-pso through the default");
}

}  // namespace
}  // namespace qtune::sim
