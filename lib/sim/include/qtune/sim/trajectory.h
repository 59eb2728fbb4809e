// A sampled closed-loop response, struct of arrays, and the sampler that fills it from the integrator's dense
// output. Samples sit at every accepted step end and, inside a step longer than `max_spacing`, at equally spaced
// interior points from ode45's interpolant, so metrics see the response at a resolution set by the caller, not by
// the step sizes (docs/model.md section 4: integrals accurate well below the printed digits).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "qtune/core/error.h"
#include "qtune/ode/dormand_prince.h"
#include "qtune/sim/closed_loop.h"

namespace qtune::sim {

struct Trajectory {
  std::vector<double> t;                   // [s]
  std::array<std::vector<double>, 12> x;   // plant states (model::PlantIndex); attitude-only runs: position and
                                           // velocity rows are 0
  std::array<std::vector<double>, 4> u;    // applied inputs sat(U)
  std::array<std::vector<double>, 4> ref;  // r_d (3) [m], psi_d [rad]
  std::array<std::vector<double>, 3> eta_ref;  // inner-loop command [rad]
  // Scratch of the metric walks, not part of the response: the per-sample signals they derive from it (tilt,
  // effort, body-rate norms, ...). The evaluate functions that record into a trajectory derive into its own
  // scratch, which keeps its capacity like the arrays above, so that a reused trajectory (a worker's workspace)
  // gets its metrics without allocating after the first run. Clear() leaves it alone.
  std::vector<std::vector<double>> derived;

  std::size_t size() const { return t.size(); }
  // Empties the arrays but keeps their capacity, so a reused trajectory stops allocating.
  void Clear() {
    t.clear();
    for (auto& v : x) v.clear();
    for (auto& v : u) v.clear();
    for (auto& v : ref) v.clear();
    for (auto& v : eta_ref) v.clear();
  }
  void Append(double time, const double* plant12, const LoopOutputs& o) {
    t.push_back(time);
    for (int i = 0; i < 12; ++i) x[i].push_back(plant12[i]);
    for (int i = 0; i < 4; ++i) u[i].push_back(o.u_applied[i]);
    for (int i = 0; i < 3; ++i) ref[i].push_back(o.ref.position[i]);
    ref[3].push_back(o.ref.yaw);
    for (int i = 0; i < 3; ++i) eta_ref[i].push_back(o.eta_ref[i]);
  }
};

// How a closed-loop state maps to the 12 plant states of a sample.
template <class Loop>
struct PlantView;

template <class Inner>
struct PlantView<CascadeLoop<Inner>> {
  template <class State>
  static void Fill(const State& y, double* plant12) {
    for (int i = 0; i < 12; ++i) plant12[i] = y[i];
  }
};

template <class Inner>
struct PlantView<AttitudeLoop<Inner>> {
  template <class State>
  static void Fill(const State& y, double* plant12) {
    for (int i = 0; i < 6; ++i) plant12[i] = 0.0;
    for (int i = 0; i < 6; ++i) plant12[6 + i] = y[i];
  }
};

struct SimulationInfo {
  bool ran = false;  // false when nothing was integrated (e.g. the controller synthesis failed)
  ode::Status status = ode::Status::kReachedEnd;  // meaningful only when ran
  ode::Stats stats;
  double t_end = 0.0;  // time reached
};

// The metric samples of an accepted step [t0, t1]: the step is cut into SamplePieces equal pieces of at most
// max_spacing (1, the end alone, when it is no longer or max_spacing <= 0), and the interior sample j of them
// (0 < j < pieces) is at SampleTime. Simulate and SimulatePlantSamples (plant_samples.h) both sample with
// these, so their samples are at the same times, bit for bit.
inline int SamplePieces(double t0, double t1, double max_spacing) {
  if (!(max_spacing > 0.0 && t1 - t0 > max_spacing)) return 1;
  return static_cast<int>(std::ceil((t1 - t0) / max_spacing));
}
inline double SampleTime(double t0, double t1, int j, int pieces) { return t0 + (t1 - t0) * j / pieces; }

// Integrates the loop from its zero initial state over [0, horizon] and, if `trajectory` is not null, records
// samples into it (cleared first). The system is integrated exactly as without sampling: samples are read from
// the dense output and never change the step sequence.
template <class Loop, class Events = ode::NoEvents>
SimulationInfo Simulate(const Loop& loop, double horizon, const ode::Options& options, double max_spacing,
                        Trajectory* trajectory, const Events& events = {}) {
  using State = typename Loop::State;
  // Scenario::Validate bounds the samples (kMaxSamples); this keeps the per-step piece count an int for any caller.
  Require(!(max_spacing > 0.0) || horizon / max_spacing <= 1e9, "Simulate: max_spacing",
          "gives more than 1e9 samples over the horizon");
  State y = Loop::InitialState();
  State scratch;
  LoopOutputs outputs;
  double plant12[12];
  auto record = [&](double time, const State& state) {
    loop.Evaluate(time, state, scratch, &outputs);
    PlantView<Loop>::Fill(state, plant12);
    trajectory->Append(time, plant12, outputs);
  };
  if (trajectory) {
    trajectory->Clear();
    record(0.0, y);
  }
  auto observer = [&](const ode::DenseStep<Loop::kStates>& step) {
    if (!trajectory) return;
    const double t0 = step.t_begin(), t1 = step.t_end();
    // The interior points in batches (the interpolant's polynomials formed once per batch): the values are
    // Evaluate's, bit for bit.
    const int pieces = SamplePieces(t0, t1, max_spacing);
    constexpr int kBatch = ode::DenseStep<Loop::kStates>::kBatch;
    double times[kBatch];
    double values[kBatch][Loop::kStates];
    for (int j0 = 1; j0 < pieces; j0 += kBatch) {
      const int n = std::min(kBatch, pieces - j0);
      for (int m = 0; m < n; ++m) times[m] = SampleTime(t0, t1, j0 + m, pieces);
      step.EvaluateRange(step.At(times, n), 0, Loop::kStates, &values[0][0], Loop::kStates);
      for (int m = 0; m < n; ++m) record(times[m], Eigen::Map<const State>(values[m]));
    }
    record(t1, step.y_end());
  };
  const ode::Result r = ode::Integrate<Loop::kStates>(loop, 0.0, horizon, y, options, observer, events);
  return {true, r.status, r.stats, r.t};
}

}  // namespace qtune::sim
