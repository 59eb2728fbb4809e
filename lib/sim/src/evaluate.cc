#include "qtune/sim/evaluate.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include <optional>

#include "qtune/core/error.h"
#include "qtune/core/math.h"
#include "qtune/sim/closed_loop.h"

namespace qtune::sim {
namespace {

void RequireMetrics(const Scenario& scenario, MetricsKind kind, const char* what) {
  if (scenario.metrics != kind)
    throw InvalidInput(fmt::format("scenario {}: is not a {} scenario", scenario.name, what));
}

SignalView View(const Trajectory& tr, const std::vector<double>& v) { return {tr.t, v}; }

// Per-sample derived signals, written into buffers that keep their capacity: the trajectory's own scratch
// (Trajectory::derived) where the evaluation records into a trajectory, so that repeated evaluations (an
// optimizer's hot path, a worker's workspace) do not allocate; a buffer set of the call for the functions that
// read a caller's const trajectory. Each caller uses its own slot; a slot's contents are valid until the next
// call with the same slot on the same buffers.
enum DerivedSlot : int { kEffortRaw, kEffortNormalized, kSatRatio, kRateSq, kGamma, kTilt, kExcursion, kRateRp,
                         kEffortDiff, kSlotCount };
class DerivedSignals {
 public:
  explicit DerivedSignals(std::vector<std::vector<double>>& buffers) : buffers_(buffers) {
    if (buffers_.size() < kSlotCount) buffers_.resize(kSlotCount);
  }
  const std::vector<double>& operator()(DerivedSlot slot, const Trajectory& tr, auto&& f) {
    std::vector<double>& out = buffers_[slot];
    out.resize(tr.size());
    for (std::size_t i = 0; i < tr.size(); ++i) out[i] = f(i);
    return out;
  }

 private:
  std::vector<std::vector<double>>& buffers_;
};

double TiltDeg(const Trajectory& tr, std::size_t i) {
  const double c = std::cos(tr.x[model::kPhi][i]) * std::cos(tr.x[model::kTheta][i]);
  return std::acos(std::clamp(c, -1.0, 1.0)) * kRadToDeg;
}

struct Effort {
  double raw = 0.0, normalized = 0.0;
};
Effort Efforts(DerivedSignals& derive, const Trajectory& tr, const model::QuadrotorParams& plant, double a,
               double b) {
  const Eigen::Vector4d bounds = plant.InputBounds();
  const auto& raw = derive(kEffortRaw, tr, [&](std::size_t i) {
    double s = 0.0;
    for (int k = 0; k < 4; ++k) s += tr.u[k][i] * tr.u[k][i];
    return s;
  });
  const auto& normalized = derive(kEffortNormalized, tr, [&](std::size_t i) {
    double s = 0.0;
    for (int k = 0; k < 4; ++k) s += (tr.u[k][i] / bounds[k]) * (tr.u[k][i] / bounds[k]);
    return s;
  });
  return {Integral(View(tr, raw), a, b), Integral(View(tr, normalized), a, b)};
}

const std::vector<double>& SaturationRatio(DerivedSignals& derive, const Trajectory& tr,
                                           const model::QuadrotorParams& plant) {
  const Eigen::Vector4d bounds = plant.InputBounds();
  return derive(kSatRatio, tr, [&](std::size_t i) {
    // U1 is tested against its upper bound only (docs/model.md section 4).
    double r = tr.u[0][i] / bounds[0];
    for (int k = 1; k < 4; ++k) r = std::max(r, std::fabs(tr.u[k][i]) / bounds[k]);
    return r;
  });
}

double SaturationPercentWith(DerivedSignals& derive, const Trajectory& tr, const model::QuadrotorParams& plant,
                             double horizon, double level = kSaturationLevel) {
  if (tr.size() < 2) return 0.0;
  const auto& ratio = SaturationRatio(derive, tr, plant);
  return 100.0 / horizon * TimeAtOrAbove(View(tr, ratio), level, tr.t.front(), tr.t.back());
}

StepEvaluation StepMetricsWith(DerivedSignals& derive, const Trajectory& tr, const model::QuadrotorParams& plant,
                               const Scenario& scenario);

}  // namespace

double SaturationPercent(const Trajectory& tr, const model::QuadrotorParams& plant, double horizon, double level) {
  std::vector<std::vector<double>> buffers;
  DerivedSignals derive(buffers);
  return SaturationPercentWith(derive, tr, plant, horizon, level);
}

StepEvaluation EvaluateStep(const model::QuadrotorParams& plant, const ParameterSet& params,
                            const Scenario& scenario, Trajectory* trajectory) {
  RequireMetrics(scenario, MetricsKind::kStep, "step");
  // Without a caller's trajectory (a one-off evaluation) one of the call's own is recorded and dropped; an
  // optimizer's hot path passes its worker's (problems/tuning.h), which keeps its capacity and its derived
  // signals' buffers, so repeated evaluations do not allocate.
  Trajectory own;
  Trajectory& tr = trajectory ? *trajectory : own;
  tr.Clear();
  SynthesisInfo synthesis;
  const auto sim = params.Of().SimulateCascade(plant, params.values, scenario, &tr, &synthesis);
  DerivedSignals derive(tr.derived);
  StepEvaluation out = StepMetricsWith(derive, tr, plant, scenario);
  out.synthesis = synthesis;
  if (sim) out.sim = *sim;
  return out;
}

StepEvaluation StepMetricsOf(const Trajectory& tr, const model::QuadrotorParams& plant, const Scenario& scenario) {
  std::vector<std::vector<double>> buffers;
  DerivedSignals derive(buffers);
  return StepMetricsWith(derive, tr, plant, scenario);
}

namespace {
StepEvaluation StepMetricsWith(DerivedSignals& derive, const Trajectory& tr, const model::QuadrotorParams& plant,
                               const Scenario& scenario) {
  RequireMetrics(scenario, MetricsKind::kStep, "step");
  StepEvaluation out;
  const model::Reference& ref = scenario.reference;
  const double t0 = ref.t_step;
  // A run that failed before the step has no step response: the status says so, the metrics stay empty.
  if (tr.size() < 2 || tr.t.back() <= t0) {
    const double nan = std::nan("");
    StepResponseMetrics undefined;
    undefined.sse = undefined.iae = undefined.itae = nan;
    out.channels.fill(undefined);
    out.position = out.attitude = undefined;
    out.omega_rms = out.saturation_pct = out.effort = out.effort_normalized = nan;
    return out;
  }

  for (int i = 0; i < 3; ++i) {
    out.channels[i] = StepResponse(View(tr, tr.x[model::kX + i]),
                                   {t0, 0.0, ref.position_final[i], scenario.band_fraction});
  }
  out.channels[kChPhi] = RegulationResponse(View(tr, tr.x[model::kPhi]), t0, scenario.band_fraction);
  out.channels[kChTheta] = RegulationResponse(View(tr, tr.x[model::kTheta]), t0, scenario.band_fraction);
  out.channels[kChPsi] = StepResponse(View(tr, tr.x[model::kPsi]), {t0, 0.0, ref.yaw_final, scenario.band_fraction});
  out.position = Aggregate(std::span(out.channels).subspan(0, 3));
  out.attitude = Aggregate(std::span(out.channels).subspan(3, 3));

  const double a = tr.t.front(), b = tr.t.back();
  const auto& rate_sq = derive(kRateSq, tr, [&](std::size_t i) {
    return tr.x[model::kP][i] * tr.x[model::kP][i] + tr.x[model::kQ][i] * tr.x[model::kQ][i] +
           tr.x[model::kR][i] * tr.x[model::kR][i];
  });
  out.omega_rms = std::sqrt(Integral(View(tr, rate_sq), a, b) / scenario.horizon);
  out.saturation_pct = SaturationPercentWith(derive, tr, plant, scenario.horizon);
  const Effort e = Efforts(derive, tr, plant, a, b);
  out.effort = e.raw;
  out.effort_normalized = e.normalized;
  return out;
}
}  // namespace

TrackingEvaluation EvaluateTracking(const model::QuadrotorParams& plant, const ParameterSet& params,
                                    const Scenario& scenario, Trajectory* trajectory) {
  RequireMetrics(scenario, MetricsKind::kTracking, "tracking");
  // Without a caller's trajectory (a one-off evaluation) one of the call's own is recorded and dropped; an
  // optimizer's hot path passes its worker's (problems/tuning.h), which keeps its capacity and its derived
  // signals' buffers, so repeated evaluations do not allocate.
  Trajectory own;
  Trajectory& tr = trajectory ? *trajectory : own;
  TrackingEvaluation out;
  tr.Clear();
  const auto sim = params.Of().SimulateCascade(plant, params.values, scenario, &tr, &out.synthesis);
  DerivedSignals derive(tr.derived);
  if (sim) out.sim = *sim;
  // The D2 metrics need the run to cover the wind window; a run that failed earlier reports its status only.
  if (tr.size() < 2 || tr.t.back() < scenario.tracking.wind_off) {
    const double nan = std::nan("");
    out.tracking.rmse = out.tracking.mae = out.tracking.iae = out.tracking.ise = nan;
    out.tracking.wind_rmse = out.tracking.wind_max_error = out.tracking.recovery_threshold = nan;
    out.tilt_max_deg = out.tilt_max_wind_deg = out.effort = out.effort_normalized = out.saturation_pct = nan;
    return out;
  }

  const auto& gamma = derive(kGamma, tr, [&](std::size_t i) {
    double s = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double e = tr.ref[k][i] - tr.x[model::kX + k][i];
      s += e * e;
    }
    return std::sqrt(s);
  });
  out.tracking = Tracking(View(tr, gamma), scenario.tracking);
  if (scenario.integrator.first_output_interval > 0.0) {
    out.recovery_on_output_grid =
        TrackingRecoveryOnGrid(View(tr, gamma), scenario.tracking, scenario.integrator.first_output_interval);
  }
  const auto& tilt = derive(kTilt, tr, [&](std::size_t i) { return TiltDeg(tr, i); });
  const double a = tr.t.front(), b = tr.t.back();
  out.tilt_max_deg = MaxValue(View(tr, tilt), a, b);
  out.tilt_max_wind_deg = MaxValue(View(tr, tilt), scenario.tracking.wind_on, scenario.tracking.wind_off);
  const Effort e = Efforts(derive, tr, plant, a, b);
  out.effort = e.raw;
  out.effort_normalized = e.normalized;
  out.saturation_pct = SaturationPercentWith(derive, tr, plant, scenario.horizon);
  return out;
}

AzimuthSimulator::AzimuthSimulator(const model::QuadrotorParams& plant, const ParameterSet& params,
                                   const Scenario& scenario)
    : plant_(plant), scenario_(scenario) {
  RequireMetrics(scenario, MetricsKind::kSweep, "sweep");
  law_ = params.Of().PrepareAttitude(plant, params.values, &synthesis_);
  ok_ = law_ != nullptr;
}

AzimuthMetrics AzimuthSimulator::Run(double azimuth_deg, double disturbance_scale, Trajectory* tr,
                                     SimulationInfo* info_out) const {
  Require(ok_, "AzimuthSimulator::Run", "the synthesis failed: no azimuth can be simulated");
  AttitudeSafetyEvents events;
  events.excursion_limit = scenario_.event_excursion_deg * kDegToRad;
  events.rate_limit = scenario_.event_rate_rp;
  model::WindWindow wind = scenario_.wind;
  wind.force_B = disturbance_scale * model::AzimuthForce(azimuth_deg * kDegToRad, scenario_.sweep_horizontal_force,
                                                         scenario_.sweep_vertical_force);
  const SimulationInfo info = law_->Simulate(plant_, wind, scenario_.horizon, scenario_.integrator,
                                             scenario_.sample_spacing, tr, events);
  if (info_out) *info_out = info;
  // A numerical failure of the integrator (non-finite values, step-size underflow, RHS cap) is "invalid":
  // the protocol's metrics are not defined on a run that did not produce a trustworthy response.
  const bool finite = info.status == ode::Status::kReachedEnd || info.status == ode::Status::kEvent;
  AzimuthMetrics m;
  if (tr->size() >= 2) {
    DerivedSignals derive(tr->derived);
    const auto& excursion = derive(kExcursion, *tr, [&](std::size_t i) {
      return std::max(std::fabs(tr->x[model::kPhi][i]), std::fabs(tr->x[model::kTheta][i])) * kRadToDeg;
    });
    const auto& tilt = derive(kTilt, *tr, [&](std::size_t i) { return TiltDeg(*tr, i); });
    const auto& rate_rp =
        derive(kRateRp, *tr, [&](std::size_t i) { return std::hypot(tr->x[model::kP][i], tr->x[model::kQ][i]); });
    const auto& effort = derive(kEffortDiff, *tr, [&](std::size_t i) {
      return tr->u[1][i] * tr->u[1][i] + tr->u[2][i] * tr->u[2][i] + tr->u[3][i] * tr->u[3][i];
    });
    const auto& ratio = SaturationRatio(derive, *tr, plant_);
    D3Signals sig{tr->t, excursion, tilt, rate_rp, tr->x[model::kP], tr->x[model::kQ], tr->x[model::kR], effort, ratio};
    m = Azimuth(sig, azimuth_deg, finite, scenario_.d3);
  } else {
    m.azimuth_deg = azimuth_deg;
    m.cls = D3Class::kInvalid;
  }
  return m;
}

SweepEvaluation EvaluateSweep(const model::QuadrotorParams& plant, const ParameterSet& params,
                              const Scenario& scenario, const SweepOptions& options) {
  RequireMetrics(scenario, MetricsKind::kSweep, "sweep");
  const double azimuth_step_deg = options.azimuth_step_deg.value_or(scenario.azimuth_step_deg);
  const double disturbance_scale = options.disturbance_scale;
  RequireFinite(azimuth_step_deg, "azimuth step");
  const double count_real = 360.0 / azimuth_step_deg;
  const long count = std::lround(count_real);
  RequireFormat(azimuth_step_deg > 0.0 && azimuth_step_deg <= 180.0 && std::fabs(count_real - double(count)) < 1e-9,
                "azimuth step", "must divide 360 degrees, got {}", azimuth_step_deg);
  RequireFormat(azimuth_step_deg >= kMinAzimuthStepDeg, "azimuth step", "must be >= {} deg (at most 3600 azimuths), got {}",
                kMinAzimuthStepDeg, azimuth_step_deg);
  RequireFinite(disturbance_scale, "disturbance scale");
  RequireFormat(disturbance_scale >= 0.0, "disturbance scale", "must be >= 0, got {}", disturbance_scale);

  SweepEvaluation out;
  const AzimuthSimulator simulator(plant, params, scenario);
  out.synthesis = simulator.synthesis();
  if (!simulator.ok()) return out;  // no azimuth can be simulated; the synthesis status says why
  Trajectory own;
  Trajectory* tr = options.workspace ? options.workspace : &own;
  out.sims.reserve(static_cast<std::size_t>(count));
  out.azimuths.reserve(static_cast<std::size_t>(count));
  for (long k = 0; k < count; ++k) {
    SimulationInfo info;
    const AzimuthMetrics m = simulator.Run(azimuth_step_deg * double(k), disturbance_scale, tr, &info);
    out.sims.push_back(info);
    out.azimuths.push_back(m);
    if (options.on_azimuth) options.on_azimuth(m);
  }
  out.summary = Summarize(out.azimuths, azimuth_step_deg, scenario.d3.thresholds);
  return out;
}

}  // namespace qtune::sim
