// The quantities of a step response that the tuning objective J of Sec. 2.5.2 needs (the IAE and ITAE of the six
// channels, the overshoot and settling time of x, y, z and psi, the RMS body rate), computed while S1 or D1 is
// integrated: no trajectory is stored and no controller output is evaluated at the samples. The objective's hot
// path (docs/architecture.md "The hot path").
//
// Exactness: the values are those EvaluateStep reports (evaluate.h), bit for bit on the same machine and build:
// the samples are the same (plant_samples.h), and each piece of each metric is computed by the same function
// (lib/sim/src/piecewise.h) in the same order as the metric walks of metrics.cc. A test compares both paths for
// every controller on published and random parameter sets.
// Errors: as EvaluateStep (a bad parameter set or a scenario that is not a step one throws qtune::InvalidInput; a
// failed synthesis or simulation is a status in `synthesis` / `sim`).
// Thread safety: reentrant; allocates nothing beyond the synthesis step's own work (LQR, H-infinity).
#pragma once

#include <array>
#include <optional>
#include <span>

#include "qtune/model/params.h"
#include "qtune/sim/controller.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/scenario.h"

namespace qtune::sim {

// The channels with a step reference, in the order of StepObjectiveTerms' overshoot and settling arrays.
inline constexpr std::array<int, 4> kStepReferenceChannels = {kChX, kChY, kChZ, kChPsi};

struct StepObjectiveTerms {
  SynthesisInfo synthesis;
  SimulationInfo sim;
  // False when the run ended before the step (or was not run): then every number below is NaN or nullopt, as
  // in an EvaluateStep of such a run.
  bool defined = false;
  std::array<double, 6> iae{};   // StepChannel order; = StepEvaluation::channels[k].iae
  std::array<double, 6> itae{};  // = channels[k].itae
  // kStepReferenceChannels order (x, y, z, psi): = channels[kStepReferenceChannels[i]].overshoot_pct, .settling_time
  std::array<double, 4> overshoot_pct{};
  std::array<std::optional<double>, 4> settling_time;
  double omega_rms = 0.0;  // [rad/s] = StepEvaluation::omega_rms
  bool stopped = false;    // ended early by a StepObjectiveStop: the terms are lower bounds of the full run's
};

// An exact early stop. After each accepted step from the step on, the run's terms so far are lower bounds of its
// final terms: the IAE, ITAE and rate integrals only grow (each piece adds a non-negative amount, and rounding
// is monotone), the largest overshoot only grows, and a channel's settling time is at least t - t0 while it is
// outside its band at t (it must come back later, or never settles: 2 T_f in J), at least its last entry so far
// otherwise. A J that is non-decreasing in every term (non-negative weights, as J of Sec. 2.5.2) of those bounds
// is therefore a lower bound of the final J. ShouldStop sees them and may end the run.
class StepObjectiveStop {
 public:
  virtual ~StepObjectiveStop() = default;
  // `bounds`: defined, each term a lower bound of the finished run's. Called on the simulating thread.
  virtual bool ShouldStop(const StepObjectiveTerms& bounds) const = 0;
};

// Simulates `values` of `controller` on the step scenario and accumulates the terms on the fly. With `stop`, a
// run it ends has sim.status ode::Status::kStopped, `stopped` true and the bounds at that point as its terms.
// (A plug-in without its own SimulateCascadeSamples replays a whole run: it is never stopped early.)
StepObjectiveTerms EvaluateStepObjective(const model::QuadrotorParams& plant, const Controller& controller,
                                         std::span<const double> values, const Scenario& scenario,
                                         const StepObjectiveStop* stop = nullptr);
// The same terms read off a full evaluation (what `evaluate` reports).
StepObjectiveTerms StepObjectiveTermsOf(const StepEvaluation& evaluation);

}  // namespace qtune::sim
