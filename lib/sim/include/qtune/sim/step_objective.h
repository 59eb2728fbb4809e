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
};

// Simulates `values` of `controller` on the step scenario and accumulates the terms on the fly.
StepObjectiveTerms EvaluateStepObjective(const model::QuadrotorParams& plant, const Controller& controller,
                                         std::span<const double> values, const Scenario& scenario);
// The same terms read off a full evaluation (what `evaluate` reports).
StepObjectiveTerms StepObjectiveTermsOf(const StepEvaluation& evaluation);

}  // namespace qtune::sim
