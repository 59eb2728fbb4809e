// Evaluation of a controller configuration on a scenario: build the closed loop for the parameter set, simulate
// it, compute the scenario's metrics. Type erasure happens here, once per simulation (a call costs
// milliseconds); below this the closed loop is a template over the inner law.
//
// The controller is the parameter set's plug-in (qtune/sim/controller.h), so every registered controller is
// evaluated the same way.
// Errors: a bad parameter set or scenario throws qtune::InvalidInput. A failed synthesis (LQR, H-infinity) is a
// status (SynthesisInfo), with nothing simulated (SimulationInfo::ran = false) and NaN metrics. A simulation that
// fails numerically (non-finite state, step-size underflow, RHS cap) is not an exception: SimulationInfo::status
// says so, and the metrics cover the part that was integrated.
// Thread safety: the functions are reentrant; concurrent calls share nothing.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "qtune/sim/controller.h"
#include "qtune/model/params.h"
#include "qtune/sim/metrics.h"
#include "qtune/sim/scenario.h"
#include "qtune/sim/trajectory.h"

namespace qtune::sim {

// Channel order of step reports.
enum StepChannel : int { kChX = 0, kChY, kChZ, kChPhi, kChTheta, kChPsi };
inline constexpr std::array<const char*, 6> kStepChannelNames = {"x", "y", "z", "phi", "theta", "psi"};

struct StepEvaluation {
  SynthesisInfo synthesis;
  SimulationInfo sim;
  // Position channels and psi: step responses against r_d and psi_d; phi and theta: regulation against 0
  // (docs/model.md section 4: attitude errors against (0, 0, psi_d), not against the inner commands).
  std::array<StepResponseMetrics, 6> channels;
  StepResponseMetrics position;  // aggregate of x, y, z (Tables 7, 8)
  StepResponseMetrics attitude;  // aggregate of phi, theta, psi
  double omega_rms = 0.0;        // [rad/s] sqrt(1/T int (p^2 + q^2 + r^2) dt), used by J (Sec. 2.5.2)
  double saturation_pct = 0.0;   // rho_sat over the horizon
  double effort = 0.0;           // E_u = int sum U_i^2 dt
  double effort_normalized = 0.0;  // J_u = int sum (U_i / Ubar_i)^2 dt [s]
};

struct TrackingEvaluation {
  SynthesisInfo synthesis;
  SimulationInfo sim;
  TrackingMetrics tracking;
  // The same recovery rule on the scenario's output grid (solver.first_output_interval, 0.01 s for D2), the
  // paper's sampled protocol (metrics.h, TrackingRecoveryOnGrid); absent when the scenario has no output grid.
  std::optional<SampledRecovery> recovery_on_output_grid;
  double tilt_max_deg = 0.0;       // max acos(cos phi cos theta) over the horizon
  double tilt_max_wind_deg = 0.0;  // same over the wind window
  double effort = 0.0;             // E_u
  double effort_normalized = 0.0;  // J_u
  double saturation_pct = 0.0;     // rho_sat
};

struct SweepEvaluation {
  SynthesisInfo synthesis;
  std::vector<AzimuthMetrics> azimuths;  // azimuth k * step, k = 0 .. 360/step - 1
  std::vector<SimulationInfo> sims;      // one per azimuth
  D3Summary summary;
};

// Saturation duty rho_sat of Sec. 2.7.4 on the applied inputs of a trajectory, in percent of `horizon`: the
// time in which some input is at or above `level` of its bound.
inline constexpr double kSaturationLevel = 0.98;
double SaturationPercent(const Trajectory& trajectory, const model::QuadrotorParams& plant, double horizon,
                         double level = kSaturationLevel);

// S1 / D1 (scenario.metrics == kStep). If `trajectory` is not null the samples are kept there.
StepEvaluation EvaluateStep(const model::QuadrotorParams& plant, const ParameterSet& params,
                            const Scenario& scenario, Trajectory* trajectory = nullptr);
// The step metrics of a recorded trajectory, as EvaluateStep computes them after its simulation (its synthesis
// and sim fields stay default): for trajectories from another integrator or another simulator, sampled from t = 0
// as densely as scenario.max_spacing asks. Fewer than two samples, or none after the step: NaN metrics.
StepEvaluation StepMetricsOf(const Trajectory& trajectory, const model::QuadrotorParams& plant,
                             const Scenario& scenario);
// D2 (scenario.metrics == kTracking).
TrackingEvaluation EvaluateTracking(const model::QuadrotorParams& plant, const ParameterSet& params,
                                    const Scenario& scenario, Trajectory* trajectory = nullptr);
// One azimuth of the D3 protocol (Secs. 2.7.3, 2.8) at a disturbance scale: the building block of EvaluateSweep
// and of the flip-robustness envelope (envelope.h). The constructor runs the inner-loop synthesis once (LQR,
// H-infinity); ok() is false when it failed (synthesis() says why) and Run must not be called then.
// Run simulates the attitude-only plant with the D3 force scaled by `disturbance_scale` (>= 0; the moment
// r_cp x F scales with it) from direction `azimuth_deg`, recording into `workspace` (reused: no allocation
// after the first run), and returns the azimuth's metrics and class; `info` (optional) gets the simulation's
// status. Thread safety: Run is const and may be called concurrently with distinct workspaces.
class AzimuthSimulator {
 public:
  AzimuthSimulator(const model::QuadrotorParams& plant, const ParameterSet& params, const Scenario& scenario);
  bool ok() const { return ok_; }
  const SynthesisInfo& synthesis() const { return synthesis_; }
  AzimuthMetrics Run(double azimuth_deg, double disturbance_scale, Trajectory* workspace,
                     SimulationInfo* info = nullptr) const;

 private:
  model::QuadrotorParams plant_;
  Scenario scenario_;
  SynthesisInfo synthesis_;
  std::shared_ptr<const PreparedAttitudeLaw> law_;  // null if the synthesis failed
  bool ok_ = true;
};

// How EvaluateSweep runs the D3 protocol. The defaults are the paper's: the scenario's own azimuth step and
// the stated force.
struct SweepOptions {
  // The azimuth grid is k * azimuth_step_deg [deg]; nullopt takes the scenario's own step
  // (Scenario::azimuth_step_deg, 15 deg in data/scenarios/d3.json). It must divide 360 (and be >= 0.1 deg).
  std::optional<double> azimuth_step_deg = std::nullopt;
  // Multiplies the force (and so the moment r_cp x F; docs/model.md section 6); >= 0.
  double disturbance_scale = 1.0;
  // Called after each azimuth, on the calling thread (progress); may be empty.
  std::function<void(const AzimuthMetrics&)> on_azimuth = nullptr;
  // The trajectory each azimuth is recorded into, reused (its capacity kept, so a caller that evaluates many
  // sweeps, as an objective does, does not grow a new one each time); null: the sweep records into its own.
  // Not owned.
  Trajectory* workspace = nullptr;
};

// D3 (scenario.metrics == kSweep): every azimuth of the grid simulated in order, classified and summarized.
// Throws qtune::InvalidInput for a scenario of another kind, an azimuth step that does not divide 360 and a
// negative or non-finite scale; a failed synthesis is a status (SweepEvaluation::synthesis, no azimuths).
SweepEvaluation EvaluateSweep(const model::QuadrotorParams& plant, const ParameterSet& params,
                              const Scenario& scenario, const SweepOptions& options = {});

}  // namespace qtune::sim
