// Throughput of the simulation hot path: the closed-loop right-hand side, one integrator step, one S1 20 s
// simulation per controller (rtol 1e-8, the objective's setting), and one D3 sweep.
#include <benchmark/benchmark.h>

#include "qtune/control/attitude_synthesis.h"
#include "qtune/control/geometric_law.h"
#include "qtune/io/data.h"
#include "qtune/ode/dormand_prince.h"
#include "qtune/sim/closed_loop.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/plant_samples.h"
#include "qtune/sim/shipped_controllers.h"
#include "qtune/sim/trajectory.h"

namespace {

using namespace qtune;

model::Reference StepReference() {
  model::Reference r;
  r.kind = model::Reference::Kind::kStep;
  r.position_final = Eigen::Vector3d(2, 1, 1);
  r.yaw_final = 15 * kDegToRad;
  r.t_step = 0.1;
  return r;
}

struct Fixture {
  model::QuadrotorParams plant = io::DefaultPlantParams();
  sim::PidPidConfig pid = sim::ToPidPid(io::ResolveParameterSet("pid-pso"));
  sim::PidSmcConfig smc = sim::ToPidSmc(io::ResolveParameterSet("smc-pso"));
  sim::PidLqrConfig lqr = sim::ToPidLqr(io::ResolveParameterSet("lqr-pso"));
  sim::PidHinfConfig hinf = sim::ToPidHinf(io::ResolveParameterSet("hinf-pso"));
  sim::PidSo3Config so3 = sim::ToPidSo3(io::ResolveParameterSet("so3-baseline"));
  Eigen::Matrix<double, 3, 6> lqr_gain = control::SynthesizeLqrGain(plant, lqr.q, lqr.r).K;
  Eigen::Matrix<double, 3, 6> hinf_gain = control::SynthesizeHinfGain(plant, hinf.wa, hinf.wr, hinf.wu).K;
  control::OuterLoopLimits limits;
  Fixture() { limits.thrust_max = plant.u1_max; }

  sim::CascadeLoop<control::PidAttitudeLaw> PidLoop(const model::WindWindow& wind = {}) const {
    return {plant, control::OuterLoop(pid.outer, limits, plant.mass, plant.gravity),
            control::PidAttitudeLaw(pid.inner), StepReference(), wind};
  }
  sim::CascadeLoop<control::SmcAttitudeLaw> SmcLoop(const model::WindWindow& wind = {}) const {
    return {plant, control::OuterLoop(smc.outer, limits, plant.mass, plant.gravity),
            control::SmcAttitudeLaw(smc.smc, plant), StepReference(), wind};
  }
  // LQR and H-infinity share the state-feedback law (only K differs): one benchmark covers both.
  sim::CascadeLoop<control::StateFeedbackAttitudeLaw> StateFeedbackLoop() const {
    return {plant, control::OuterLoop(lqr.outer, limits, plant.mass, plant.gravity),
            control::StateFeedbackAttitudeLaw(lqr_gain), StepReference(), {}};
  }
  sim::CascadeLoop<control::StateFeedbackAttitudeLaw> LqrLoop() const { return StateFeedbackLoop(); }
  sim::CascadeLoop<control::StateFeedbackAttitudeLaw> HinfLoop() const {
    return {plant,
            control::OuterLoop(hinf.outer, limits, plant.mass, plant.gravity),
            control::StateFeedbackAttitudeLaw(hinf_gain),
            StepReference(),
            {}};
  }
  sim::CascadeLoop<control::GeometricAttitudeLaw> So3Loop() const {
    return {plant, control::OuterLoop(so3.outer, limits, plant.mass, plant.gravity),
            control::GeometricAttitudeLaw(so3.inner, plant), StepReference(), {}};
  }
  // D1's gust (force, r_cp, tau_g), its window moved to [0.5, 3.5] s so that TypicalState's t = 1 lies in it.
  static model::WindWindow Gust() {
    model::WindWindow w;
    w.force_B = Eigen::Vector3d(1.5, -1.0, 0.6);
    w.t_on = 0.5;
    w.t_off = 3.5;
    w.tau_g = 0.25;
    return w;
  }
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

template <class Loop>
typename Loop::State TypicalState() {
  typename Loop::State y = Loop::State::Zero();
  y.template head<12>() << 0.5, 0.2, 0.3, 1.0, 0.4, 0.2, 0.1, -0.15, 0.2, 0.3, -0.2, 0.5;
  for (int i = 12; i < Loop::kStates; ++i) y[i] = 0.01 * i;
  return y;
}

template <class Loop>
void RunRightHandSide(benchmark::State& state, const Loop& loop) {
  auto y = TypicalState<Loop>();
  decltype(y) dy;
  double t = 1.0;
  for (auto _ : state) {
    loop(t, y, dy);
    benchmark::DoNotOptimize(dy);
    t += 1e-9;
  }
}
void BM_RightHandSide_PidCascade(benchmark::State& state) { RunRightHandSide(state, F().PidLoop()); }
void BM_RightHandSide_SmcCascade(benchmark::State& state) { RunRightHandSide(state, F().SmcLoop()); }
void BM_RightHandSide_StateFeedbackCascade(benchmark::State& state) {
  RunRightHandSide(state, F().StateFeedbackLoop());
}
void BM_RightHandSide_So3Cascade(benchmark::State& state) { RunRightHandSide(state, F().So3Loop()); }
void BM_RightHandSide_PidCascadeGust(benchmark::State& state) { RunRightHandSide(state, F().PidLoop(Fixture::Gust())); }
BENCHMARK(BM_RightHandSide_PidCascade);
BENCHMARK(BM_RightHandSide_SmcCascade);
BENCHMARK(BM_RightHandSide_StateFeedbackCascade);
BENCHMARK(BM_RightHandSide_So3Cascade);
BENCHMARK(BM_RightHandSide_PidCascadeGust);

// One accepted Dormand-Prince step (plus the initial right-hand side: 7 calls in all).
template <class Loop>
void RunIntegratorStep(benchmark::State& state, const Loop& loop) {
  ode::Options o;
  o.rtol = 0.5;
  o.atol = 1e3;
  o.initial_step = 1e-3;
  o.max_step = 1e-3;
  const auto y0 = TypicalState<Loop>();
  for (auto _ : state) {
    auto y = y0;
    const auto r = ode::Integrate<Loop::kStates>(loop, 1.0, 1.001, y, o);
    benchmark::DoNotOptimize(y);
    benchmark::DoNotOptimize(r);
  }
}
void BM_IntegratorStep_PidCascade(benchmark::State& state) { RunIntegratorStep(state, F().PidLoop()); }
void BM_IntegratorStep_SmcCascade(benchmark::State& state) { RunIntegratorStep(state, F().SmcLoop()); }
void BM_IntegratorStep_StateFeedbackCascade(benchmark::State& state) {
  RunIntegratorStep(state, F().StateFeedbackLoop());
}
void BM_IntegratorStep_So3Cascade(benchmark::State& state) { RunIntegratorStep(state, F().So3Loop()); }
BENCHMARK(BM_IntegratorStep_PidCascade);
BENCHMARK(BM_IntegratorStep_SmcCascade);
BENCHMARK(BM_IntegratorStep_StateFeedbackCascade);
BENCHMARK(BM_IntegratorStep_So3Cascade);

template <class Loop>
void RunS1(benchmark::State& state, const Loop& loop, bool sampled) {
  ode::Options o;
  o.rtol = 1e-8;
  o.atol = 1e-9;
  sim::Trajectory trajectory;
  sim::SimulationInfo info;
  for (auto _ : state) {
    info = sim::Simulate(loop, 20.0, o, 1e-3, sampled ? &trajectory : nullptr);
    benchmark::DoNotOptimize(info);
  }
  state.counters["steps"] = double(info.stats.steps);
  state.counters["rejected"] = double(info.stats.rejected);
  state.counters["rhs_calls"] = double(info.stats.rhs_calls);
  state.counters["ns_per_rhs"] = benchmark::Counter(double(info.stats.rhs_calls) * double(state.iterations()),
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// S1 over the objective's 20 s horizon at rtol 1e-8 / atol 1e-9: integration only (LQR and H-infinity: the
// gain synthesized once, outside the timing), at each family's published PSO set (SO3: its baseline set).
void BM_S1Simulation20s_Pid(benchmark::State& state) { RunS1(state, F().PidLoop(), false); }
void BM_S1Simulation20s_Smc(benchmark::State& state) { RunS1(state, F().SmcLoop(), false); }
void BM_S1Simulation20s_Lqr(benchmark::State& state) { RunS1(state, F().LqrLoop(), false); }
void BM_S1Simulation20s_Hinf(benchmark::State& state) { RunS1(state, F().HinfLoop(), false); }
void BM_S1Simulation20s_So3(benchmark::State& state) { RunS1(state, F().So3Loop(), false); }
BENCHMARK(BM_S1Simulation20s_Lqr)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_S1Simulation20s_Hinf)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_S1Simulation20s_So3)->Unit(benchmark::kMillisecond);

// The same integration with J's plant states interpolated at the 1 ms samples and handed, a step's batch at a
// time, to an observer that does nothing with them: the cost of the sampling alone, between
// BM_S1Simulation20s_Pid and the objective. With no state read (BM_S1Simulation20sPlantSampleTimes_Pid) the
// sample times are formed and handed over and nothing is interpolated: its difference to
// BM_S1Simulation20s_Pid is the sampling's bookkeeping, to BM_S1Simulation20sPlantSamples_Pid the
// interpolation of J's nine states.
class NullObserver final : public sim::PlantSampleObserver {
 public:
  explicit NullObserver(sim::PlantStateMask read) : read_(read) {}
  sim::PlantStateMask StatesRead() const override { return read_; }
  void OnSample(double t, const double* x) override { sum_ += t + x[0]; }
  void OnSamples(const double* t, const double* x, int count) override { sum_ += t[count - 1] + x[0]; }
  double sum_ = 0.0;

 private:
  sim::PlantStateMask read_;
};
void RunPlantSamples(benchmark::State& state, sim::PlantStateMask read) {
  ode::Options o;
  o.rtol = 1e-8;
  o.atol = 1e-9;
  NullObserver observer(read);
  const auto loop = F().PidLoop();
  for (auto _ : state) {
    auto info = sim::SimulatePlantSamples(loop, 20.0, o, 1e-3, observer);
    benchmark::DoNotOptimize(info);
  }
  benchmark::DoNotOptimize(observer.sum_);
}
void BM_S1Simulation20sPlantSamples_Pid(benchmark::State& state) {
  RunPlantSamples(state, sim::kAllPlantStates & ~sim::PlantStateMask((1u << model::kVx) | (1u << model::kVy) |
                                                                     (1u << model::kVz)));
}
void BM_S1Simulation20sPlantSampleTimes_Pid(benchmark::State& state) { RunPlantSamples(state, 0); }
BENCHMARK(BM_S1Simulation20sPlantSamples_Pid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_S1Simulation20sPlantSampleTimes_Pid)->Unit(benchmark::kMillisecond);
// The same with the metric samples recorded (1 ms spacing), into a reused trajectory.
void BM_S1Simulation20sSampled_Pid(benchmark::State& state) { RunS1(state, F().PidLoop(), true); }
void BM_S1Simulation20sSampled_Smc(benchmark::State& state) { RunS1(state, F().SmcLoop(), true); }
BENCHMARK(BM_S1Simulation20s_Pid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_S1Simulation20s_Smc)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_S1Simulation20sSampled_Pid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_S1Simulation20sSampled_Smc)->Unit(benchmark::kMillisecond);

// The whole D3 protocol (24 azimuths, 35 s each, events, metrics, classification).
void RunSweep(benchmark::State& state, const char* set_name) {
  const auto set = io::ResolveParameterSet(set_name);
  const auto scenario = io::ShippedScenario("d3");
  for (auto _ : state) {
    const auto e = sim::EvaluateSweep(F().plant, set, scenario, {.azimuth_step_deg = 15.0});
    benchmark::DoNotOptimize(e.summary.coverage_pct);
  }
}
void BM_D3Sweep_Pid(benchmark::State& state) { RunSweep(state, "pid-pso"); }
void BM_D3Sweep_Smc(benchmark::State& state) { RunSweep(state, "smc-pso"); }
BENCHMARK(BM_D3Sweep_Pid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_D3Sweep_Smc)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
