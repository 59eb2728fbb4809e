// The plant states at the metric sample times, handed to an observer as the integration goes, instead of
// recorded into a Trajectory: for objectives that need a few integrals and maxima of the states, not the
// response itself (qtune/sim/step_objective.h). No storage, no controller outputs: the cost per sample is one
// evaluation of the interpolant on the plant states the observer reads (docs/architecture.md "The hot path").
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "qtune/sim/trajectory.h"

namespace qtune::sim {

// A set of plant states: bit i is model::PlantIndex i.
using PlantStateMask = std::uint16_t;
inline constexpr PlantStateMask kAllPlantStates = 0x0FFF;

// Receives the samples of one simulation, in increasing time. Called on the simulating thread only.
class PlantSampleObserver {
 public:
  virtual ~PlantSampleObserver() = default;
  // The states OnSample reads, asked once before the first sample. At interior sample times only these are
  // interpolated (the interpolant is the sampling's main cost); the others hold unspecified values there.
  virtual PlantStateMask StatesRead() const { return kAllPlantStates; }
  // t [s]; plant12: the 12 plant states (model::PlantIndex order; attitude-only runs: position and velocity 0),
  // valid during the call. The first call is at t = 0 with the initial state. The times and values are those a
  // Trajectory recorded by Simulate holds, bit for bit: every accepted step end, and inside a step longer than the
  // sample spacing the same equally spaced interior points.
  virtual void OnSample(double t, const double* plant12) = 0;
  // Several consecutive samples at once: t[m] and the 12 states plant12[12 m .. 12 m + 12), m < count. The
  // simulation hands over the samples of a step this way (the interior points in batches, the step end with
  // the last), so that an observer can work through them without a virtual call each. The default calls
  // OnSample.
  virtual void OnSamples(const double* t, const double* plant12, int count) {
    for (int m = 0; m < count; ++m) OnSample(t[m], plant12 + 12 * m);
  }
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
  constexpr int kBatch = ode::DenseStep<Loop::kStates>::kBatch;
  double times[kBatch + 1];
  // A batch of samples; the states the observer does not read stay 0 or hold stale values.
  double values[kBatch + 1][12] = {};
  // The maximal runs of read states inside the loop's plant block, interpolated at interior sample times.
  struct Run {
    int source, destination, count;
  };
  Run runs[12];
  int run_count = 0;
  const PlantStateMask read = observer.StatesRead();
  for (int i = 0; i < Block::kCount; ++i) {
    if (!(read >> (Block::kDestination + i) & 1u)) continue;
    if (run_count > 0 && runs[run_count - 1].source + runs[run_count - 1].count == Block::kSource + i) {
      ++runs[run_count - 1].count;
    } else {
      runs[run_count++] = {Block::kSource + i, Block::kDestination + i, 1};
    }
  }
  for (int i = 0; i < Block::kCount; ++i) plant12[Block::kDestination + i] = y[Block::kSource + i];
  observer.OnSample(0.0, plant12);
  auto step_observer = [&](const ode::DenseStep<Loop::kStates>& step) {
    const double t0 = step.t_begin(), t1 = step.t_end();
    const int pieces = SamplePieces(t0, t1, max_spacing);
    // The interior points j = 1 .. pieces - 1 in batches of at most kBatch, the step end with the last batch.
    int j0 = 1;
    do {
      const int n = std::min(kBatch, pieces - j0);
      if (n > 0) {
        for (int m = 0; m < n; ++m) times[m] = SampleTime(t0, t1, j0 + m, pieces);
        const auto at = step.At(times, n);
        for (int r = 0; r < run_count; ++r)
          step.EvaluateRange(at, runs[r].source, runs[r].count, &values[0][runs[r].destination], 12);
        j0 += n;
      }
      int count = n;
      if (j0 >= pieces) {
        times[count] = t1;
        for (int i = 0; i < Block::kCount; ++i)
          values[count][Block::kDestination + i] = step.y_end()[Block::kSource + i];
        ++count;
      }
      observer.OnSamples(times, &values[0][0], count);
    } while (j0 < pieces);
    return observer.Continue(t1);
  };
  const ode::Result r = ode::Integrate<Loop::kStates>(loop, 0.0, horizon, y, options, step_observer, events);
  return {true, r.status, r.stats, r.t};
}

}  // namespace qtune::sim
