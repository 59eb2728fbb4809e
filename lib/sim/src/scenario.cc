#include "qtune/sim/scenario.h"

#include <cmath>

#include <fmt/format.h>

#include "qtune/core/error.h"

namespace qtune::sim {

void Scenario::Validate() const {
  const std::string where = "scenario " + name;
  RequirePositive(horizon, where + ": horizon");
  integrator.Validate();
  RequireNonNegative(sample_spacing, where + ": sample_spacing");
  // The output interval sets ode45's first step and the D2 recovery grid: the same bound (a tiny one loops for days).
  if (integrator.first_output_interval > 0.0 && !(horizon / integrator.first_output_interval <= kMaxSamples))
    throw InvalidInput(
        fmt::format("{}: output_interval {} s gives more than {:g} grid points over the {} s horizon", where,
                    integrator.first_output_interval, kMaxSamples, horizon));
  // The metrics resolve differences far below 1 %; a relative tolerance above 1e-2 (the integrator accepts up
  // to 1) would give numbers that look like results but are not (the paper's Table 4 uses 1e-6 to 1e-8).
  RequireFormat(integrator.rtol <= 1e-2, where + ": integrator rtol",
                "must be at most 1e-2 for the metrics to mean anything (Table 4: 1e-6 to 1e-8), got {}",
                integrator.rtol);
  // A bound on the samples: 1e7 per run is 1 us over 10 s; past it a typo would exhaust memory.
  if (sample_spacing > 0.0 && !(horizon / sample_spacing <= kMaxSamples))
    throw InvalidInput(fmt::format("{}: sample_spacing {} s gives more than {:g} samples over the {} s horizon", where,
                                   sample_spacing, kMaxSamples, horizon));
  RequirePositive(wind.tau_g, where + ": disturbance tau_g");
  RequireFinite(wind.t_on, where + ": disturbance t_on");
  RequireFinite(wind.t_off, where + ": disturbance t_off");
  Require(wind.t_off >= wind.t_on, where, "disturbance t_off must not precede t_on");
  Require(wind.t_off <= horizon || (wind.force_B.isZero() && metrics != MetricsKind::kSweep), where,
          "disturbance t_off must lie inside the horizon");
  for (int i = 0; i < 3; ++i) {
    RequireFinite(wind.force_B[i], where + ": disturbance force");
    RequireFinite(wind.r_cp[i], where + ": disturbance r_cp");
  }
  switch (metrics) {
    case MetricsKind::kStep:
      Require(plant == PlantKind::kFull && reference.kind == model::Reference::Kind::kStep, where,
              "step metrics need the full plant and a step reference");
      RequireNonNegative(reference.t_step, where + ": reference t_step");
      Require(reference.t_step < horizon, where, "the step must happen inside the horizon");
      for (int i = 0; i < 3; ++i) {
        RequireFinite(reference.position_final[i], where + ": reference position");
        Require(reference.position_final[i] != 0.0, where,
                "step metrics need a non-zero step on every position channel");
      }
      Require(std::isfinite(reference.yaw_final) && reference.yaw_final != 0.0, where,
              "step metrics need a finite non-zero yaw step");
      Require(band_fraction > 0.0 && band_fraction < 1.0, where, "band_fraction must be in (0, 1)");
      break;
    case MetricsKind::kTracking:
      Require(plant == PlantKind::kFull, where, "tracking metrics need the full plant");
      if (reference.kind == model::Reference::Kind::kHelix)
        Require(reference.radius > 0.0 && std::isfinite(reference.radius), where, "the helix radius must be > 0");
      Require(tracking.wind_on - tracking.pre_window >= 0.0 && tracking.wind_off <= horizon, where,
              "the wind window and the pre-window must lie inside the horizon");
      RequirePositive(tracking.hold, where + ": recovery hold");
      RequirePositive(tracking.pre_window, where + ": pre_window");
      RequirePositive(tracking.threshold_sigmas, where + ": threshold_sigmas");
      if (reference.kind == model::Reference::Kind::kHelix)
        Require(reference.angular_rate > 0.0 && std::isfinite(reference.angular_rate), where,
                "the helix angular_rate must be > 0");
      break;
    case MetricsKind::kSweep:
      Require(plant == PlantKind::kAttitudeOnly, where, "the sweep needs the attitude-only plant");
      RequireFinite(sweep_horizontal_force, where + ": horizontal_force");
      RequireFinite(sweep_vertical_force, where + ": vertical_force");
      RequirePositive(azimuth_step_deg, where + ": azimuth_step_deg");
      Require(azimuth_step_deg >= kMinAzimuthStepDeg, where, "azimuth_step_deg must be >= 0.1 (at most 3600 azimuths)");
      Require(std::abs(360.0 / azimuth_step_deg - std::round(360.0 / azimuth_step_deg)) < 1e-9 &&
                  azimuth_step_deg <= 180.0,
              where, "azimuth_step_deg must divide 360 (and be <= 180)");
      RequirePositive(event_excursion_deg, where + ": event excursion");
      RequirePositive(event_rate_rp, where + ": event rate");
      RequirePositive(d3.horizon, where + ": d3 horizon");
      Require(d3.saturation_level > 0.0 && d3.saturation_level <= 1.0, where,
              "saturation_level must be in (0, 1] (a fraction of the input bound)");
      RequirePositive(d3.thresholds.recovery_window, where + ": recovery_window");
      RequirePositive(d3.thresholds.safe_excursion_deg, where + ": safe excursion");
      RequirePositive(d3.thresholds.flip_excursion_deg, where + ": flip excursion");
      RequirePositive(d3.thresholds.rate_limit, where + ": rate limit");
      RequirePositive(d3.thresholds.recovery_excursion_deg, where + ": recovery excursion");
      RequirePositive(d3.thresholds.recovery_rate, where + ": recovery rate");
      Require(d3.thresholds.saturation_pct >= 0.0 && d3.thresholds.saturation_pct <= 100.0, where,
              "saturation_pct must be in [0, 100]");
      Require(d3.thresholds.flip_excursion_deg > d3.thresholds.safe_excursion_deg, where,
              "the flip excursion must exceed the safe excursion");
      Require(d3.t_off < d3.horizon, where, "the disturbance must end (t_off) before the sweep horizon");
      break;
  }
}

}  // namespace qtune::sim
