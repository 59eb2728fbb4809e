// Closed-loop invariants: hover is an equilibrium, runs are deterministic, sampling never changes the step
// sequence, the hot path allocates nothing, and the D3 terminal events classify a flip.
#include "qtune/sim/closed_loop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "../support/allocation_counter.h"
#include "qtune/control/attitude_synthesis.h"
#include "qtune/io/data.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/plant_samples.h"
#include "qtune/sim/shipped_controllers.h"
#include "qtune/sim/trajectory.h"

namespace qtune::sim {
namespace {

struct Loops {
  model::QuadrotorParams plant = io::DefaultPlantParams();
  sim::PidPidConfig pid = sim::ToPidPid(io::ResolveParameterSet("pid-pso"));
  sim::PidSmcConfig smc = sim::ToPidSmc(io::ResolveParameterSet("smc-pso"));
  control::OuterLoopLimits limits;
  Loops() { limits.thrust_max = plant.u1_max; }
  CascadeLoop<control::PidAttitudeLaw> Pid(const model::Reference& ref, const model::WindWindow& wind = {}) const {
    return {plant, control::OuterLoop(pid.outer, limits, plant.mass, plant.gravity), control::PidAttitudeLaw(pid.inner),
            ref, wind};
  }
  CascadeLoop<control::SmcAttitudeLaw> Smc(const model::Reference& ref, const model::WindWindow& wind = {}) const {
    return {plant, control::OuterLoop(smc.outer, limits, plant.mass, plant.gravity),
            control::SmcAttitudeLaw(smc.smc, plant), ref, wind};
  }
  // The LQR cascade of the lqr-pso set (a synthesized state-feedback gain; the synthesis is not timed here).
  CascadeLoop<control::StateFeedbackAttitudeLaw> Lqr(const model::Reference& ref) const {
    const sim::PidLqrConfig c = sim::ToPidLqr(io::ResolveParameterSet("lqr-pso"));
    const control::AttitudeGain gain = control::SynthesizeLqrGain(plant, c.q, c.r);
    EXPECT_TRUE(gain.ok);
    return {plant, control::OuterLoop(c.outer, limits, plant.mass, plant.gravity),
            control::StateFeedbackAttitudeLaw(gain.K), ref, {}};
  }
};

model::Reference Step() {
  model::Reference r;
  r.kind = model::Reference::Kind::kStep;
  r.position_final = Eigen::Vector3d(2, 1, 1);
  r.yaw_final = 0.26;
  r.t_step = 0.1;
  return r;
}

ode::Options Tight() {
  ode::Options o;
  o.rtol = 1e-8;
  o.atol = 1e-9;
  return o;
}

TEST(ClosedLoop, HoverIsAnEquilibrium) {
  // Zero reference, no wind, zero initial state: thrust m g, no tilt, nothing moves.
  const Loops l;
  model::Reference hold;  // step to 0 (all zero)
  hold.kind = model::Reference::Kind::kStep;
  const auto loop = l.Pid(hold);
  auto y = decltype(loop)::State::Zero().eval();
  decltype(y) dy;
  LoopOutputs out;
  loop.Evaluate(1.0, y, dy, &out);
  EXPECT_LT(dy.norm(), 1e-12);
  EXPECT_NEAR(out.u_applied[0], l.plant.HoverThrust(), 1e-12);
  Trajectory tr;
  const auto info = Simulate(loop, 5.0, Tight(), 1e-2, &tr);
  EXPECT_EQ(info.status, ode::Status::kReachedEnd);
  for (int i = 0; i < 12; ++i) EXPECT_LT(std::fabs(tr.x[i].back()), 1e-12);
}

TEST(ClosedLoop, DeterministicAndSamplingIndependent) {
  const Loops l;
  const auto loop = l.Pid(Step());
  Trajectory a, b;
  const auto ia = Simulate(loop, 10.0, Tight(), 1e-3, &a);
  const auto ib = Simulate(loop, 10.0, Tight(), 1e-3, &b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.x[0][i], b.x[0][i]);  // bit-identical
  const auto unsampled = Simulate(loop, 10.0, Tight(), 0.0, nullptr);
  EXPECT_EQ(unsampled.stats.steps, ia.stats.steps);
  EXPECT_EQ(unsampled.stats.rhs_calls, ia.stats.rhs_calls);
  EXPECT_EQ(ib.stats.steps, ia.stats.steps);
  // Samples are no further apart than the requested spacing and include every step end.
  for (std::size_t i = 1; i < a.size(); ++i) ASSERT_LE(a.t[i] - a.t[i - 1], 1e-3 * (1 + 1e-9));
  EXPECT_GE(static_cast<long>(a.size()), ia.stats.steps + 1);
}

// Records what a PlantSampleObserver is handed, through OnSample (the default OnSamples) or through its own
// OnSamples, reading all states or only some.
class RecordingObserver final : public PlantSampleObserver {
 public:
  RecordingObserver(PlantStateMask read, bool batches) : read_(read), batches_(batches) {}
  PlantStateMask StatesRead() const override { return read_; }
  void OnSample(double t, const double* x) override {
    times.push_back(t);
    values.emplace_back(x, x + 12);
  }
  void OnSamples(const double* t, const double* x, int count) override {
    ASSERT_GT(count, 0);
    ++batch_calls;
    max_batch = std::max(max_batch, count);
    if (!batches_) return PlantSampleObserver::OnSamples(t, x, count);
    for (int m = 0; m < count; ++m) OnSample(t[m], x + 12 * m);
  }
  std::vector<double> times;
  std::vector<std::vector<double>> values;
  long batch_calls = 0;
  int max_batch = 0;

 private:
  PlantStateMask read_;
  bool batches_;
};

// The samples handed to an observer are those a Trajectory records, bit for bit, times and every state it
// reads; the step's samples come in batches, the step end with the last.
TEST(ClosedLoop, PlantSamplesAreTheTrajectorysSamplesToTheBit) {
  const Loops l;
  const auto loop = l.Pid(Step());
  Trajectory tr;
  const auto info = Simulate(loop, 10.0, Tight(), 1e-3, &tr);
  const PlantStateMask no_velocities =
      kAllPlantStates & ~PlantStateMask((1u << model::kVx) | (1u << model::kVy) | (1u << model::kVz));
  for (const PlantStateMask read : {kAllPlantStates, no_velocities, PlantStateMask(1u << model::kPsi)}) {
    for (const bool batches : {false, true}) {
      RecordingObserver observer(read, batches);
      const auto si = SimulatePlantSamples(loop, 10.0, Tight(), 1e-3, observer);
      EXPECT_EQ(si.stats.steps, info.stats.steps);
      EXPECT_EQ(si.stats.rhs_calls, info.stats.rhs_calls);
      // At least one batch per step (the end rides with the last), at most kBatch interior points and the end
      // each.
      EXPECT_GE(observer.batch_calls, info.stats.steps);
      EXPECT_LE(observer.max_batch, ode::DenseStep<decltype(loop)::kStates>::kBatch + 1);
      ASSERT_EQ(observer.times.size(), tr.size());
      for (std::size_t i = 0; i < tr.size(); ++i) {
        ASSERT_EQ(observer.times[i], tr.t[i]) << "sample " << i;
        for (int k = 0; k < 12; ++k) {
          if (read >> k & 1u) {
            ASSERT_EQ(observer.values[i][k], tr.x[k][i]) << "sample " << i << " state " << k;
          }
        }
      }
    }
  }
}

TEST(ClosedLoop, HotPathAllocatesNothing) {
  const Loops l;
  const auto pid = l.Pid(Step());
  const auto smc = l.Smc(Step());
  Trajectory tr;
  Simulate(pid, 5.0, Tight(), 1e-3, &tr);  // warm-up: the trajectory reaches its capacity
  long before = g_allocations.load();
  Simulate(pid, 5.0, Tight(), 1e-3, &tr);
  EXPECT_EQ(g_allocations.load() - before, 0) << "sampled PID run";
  before = g_allocations.load();
  Simulate(smc, 5.0, Tight(), 0.0, nullptr);
  EXPECT_EQ(g_allocations.load() - before, 0) << "unsampled SMC run";
  const auto lqr = l.Lqr(Step());
  Simulate(lqr, 5.0, Tight(), 1e-3, &tr);
  before = g_allocations.load();
  Simulate(lqr, 5.0, Tight(), 1e-3, &tr);
  EXPECT_EQ(g_allocations.load() - before, 0) << "sampled LQR (state-feedback) run";
}

TEST(ClosedLoop, StepResponseReachesTheTarget) {
  const Loops l;
  for (int which = 0; which < 2; ++which) {
    Trajectory tr;
    const auto info = which == 0 ? Simulate(l.Pid(Step()), 20.0, Tight(), 1e-2, &tr)
                                 : Simulate(l.Smc(Step()), 20.0, Tight(), 1e-2, &tr);
    ASSERT_EQ(info.status, ode::Status::kReachedEnd);
    EXPECT_NEAR(tr.x[model::kX].back(), 2.0, 0.02);
    EXPECT_NEAR(tr.x[model::kY].back(), 1.0, 0.02);
    EXPECT_NEAR(tr.x[model::kZ].back(), 1.0, 0.02);
    EXPECT_NEAR(tr.x[model::kPsi].back(), 0.26, 0.005);
  }
}

TEST(Sweep, HugeMomentTriggersTerminalEventAndClassifies) {
  // A pure roll/pitch moment (r_cp on the z axis only: no yaw moment, so no gyroscopic stiffening by a fast yaw
  // spin) of 20 x 8 N x 0.05 m = 8 N m, far beyond the 1.766 N m authority: every run must stop at the near-flip
  // or the rate event and be classified as flipped or rate_exceeded, without exceptions.
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet("pid-pso");
  auto scenario = io::ShippedScenario("d3");
  scenario.wind.r_cp = Eigen::Vector3d(0.0, 0.0, 0.05);
  const auto e = EvaluateSweep(plant, set, scenario, {.azimuth_step_deg = 90.0, .disturbance_scale = 20.0});
  ASSERT_EQ(e.azimuths.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(e.sims[k].status, ode::Status::kEvent) << k;
    EXPECT_LT(e.sims[k].t_end, 35.0);
    EXPECT_TRUE(e.azimuths[k].cls == D3Class::kFlipped || e.azimuths[k].cls == D3Class::kRateExceeded)
        << D3ClassName(e.azimuths[k].cls);
  }
  EXPECT_EQ(e.summary.coverage_pct, 0.0);
}

TEST(Sweep, WithoutAStepTheScenarioStepIsUsed) {
  // EvaluateSweep used to take its step only from the argument, ignoring Scenario::azimuth_step_deg.
  const auto plant = io::DefaultPlantParams();
  auto scenario = io::ShippedScenario("d3");
  scenario.azimuth_step_deg = 120.0;
  const auto set = io::ResolveParameterSet("pid-pso");
  const auto own = EvaluateSweep(plant, set, scenario);
  ASSERT_EQ(own.azimuths.size(), 3u);
  EXPECT_DOUBLE_EQ(own.azimuths[2].azimuth_deg, 240.0);
  const auto given = EvaluateSweep(plant, set, scenario, {.azimuth_step_deg = 180.0});
  EXPECT_EQ(given.azimuths.size(), 2u);
}

TEST(Sweep, StatedD3IsStableForThePublishedSets) {
  // docs/model.md section 6: the stated D3 moment stays within every authority bound; both PSO sets hold every
  // direction (the paper's Table 10 PID coverage of 58.33 % is not reproducible from the stated model).
  const auto plant = io::DefaultPlantParams();
  const auto scenario = io::ShippedScenario("d3");
  for (const char* name : {"pid-pso", "smc-pso"}) {
    const auto e = EvaluateSweep(plant, io::ResolveParameterSet(name), scenario, {.azimuth_step_deg = 15.0});
    EXPECT_EQ(e.summary.coverage_pct, 100.0) << name;
    EXPECT_EQ(e.summary.recovered_coverage_pct, 100.0) << name;
    EXPECT_LT(e.summary.worst_excursion_deg, 45.0) << name;
  }
}

}  // namespace
}  // namespace qtune::sim
