// The plant states at the metric sample times, handed to an observer as the integration goes, instead of
// recorded into a Trajectory: for objectives that need a few integrals and maxima of the states, not the
// response itself (qtune/sim/step_objective.h). No storage, no controller outputs: the cost per sample is one
// evaluation of the interpolant on the 12 plant states (docs/architecture.md "The hot path").
#pragma once

#include "qtune/sim/trajectory.h"

namespace qtune::sim {

// Receives the samples of one simulation, in increasing time. Called on the simulating thread only.
class PlantSampleObserver {
 public:
  virtual ~PlantSampleObserver() = default;
  // t [s]; plant12: the 12 plant states (model::PlantIndex order; attitude-only runs: position and velocity 0),
  // valid during the call. The first call is at t = 0 with the initial state. The times and values are those a
  // Trajectory recorded by Simulate holds, bit for bit: every accepted step end, and inside a step longer than the
  // sample spacing the same equally spaced interior points.
  virtual void OnSample(double t, const double* plant12) = 0;
  // Called after the samples of each accepted step, t its end: false stops the run there (SimulationInfo's status
  // is then ode::Status::kStopped). The default never stops.
  virtual bool Continue(double /*t*/) { return true; }
};

// Where the 12 plant states sit in a loop's state vector: plant12[dst + i] = y[src + i], i < count; the rest 0.
template <class Loop>
struct PlantBlock;
template <class Inner>
struct PlantBlock<CascadeLoop<Inner>> {
  static constexpr int kSource = 0, kDestination = 0, kCount = 12;
};
template <class Inner>
struct PlantBlock<AttitudeLoop<Inner>> {
  static constexpr int kSource = 0, kDestination = 6, kCount = 6;
};

// Simulate (trajectory.h) with the samples handed to `observer`: the same integration, the same sample times,
// the same values. Only the plant block of the interpolant is evaluated at interior sample times.
template <class Loop, class Events = ode::NoEvents>
SimulationInfo SimulatePlantSamples(const Loop& loop, double horizon, const ode::Options& options,
                                    double max_spacing, PlantSampleObserver& observer, const Events& events = {}) {
  using State = typename Loop::State;
  using Block = PlantBlock<Loop>;
  Require(!(max_spacing > 0.0) || horizon / max_spacing <= 1e9, "Simulate: max_spacing",
          "gives more than 1e9 samples over the horizon");
  State y = Loop::InitialState();
  double plant12[12] = {};
  auto from_state = [&](double time, const State& state) {
    for (int i = 0; i < Block::kCount; ++i) plant12[Block::kDestination + i] = state[Block::kSource + i];
    observer.OnSample(time, plant12);
  };
  from_state(0.0, y);
  auto step_observer = [&](const ode::DenseStep<Loop::kStates>& step) {
    const double t0 = step.t_begin(), t1 = step.t_end();
    if (max_spacing > 0.0 && t1 - t0 > max_spacing) {
      const int pieces = static_cast<int>(std::ceil((t1 - t0) / max_spacing));
      for (int j = 1; j < pieces; ++j) {
        const double ti = t0 + (t1 - t0) * j / pieces;
        step.EvaluateRange(ti, Block::kSource, Block::kCount, plant12 + Block::kDestination);
        observer.OnSample(ti, plant12);
      }
    }
    from_state(t1, step.y_end());
    return observer.Continue(t1);
  };
  const ode::Result r = ode::Integrate<Loop::kStates>(loop, 0.0, horizon, y, options, step_observer, events);
  return {true, r.status, r.stats, r.t};
}

}  // namespace qtune::sim
