// Scenario definitions (Sec. 2.7, Tables 4 and 5; docs/model.md section 3). The shipped scenarios are data files,
// data/scenarios/{s1,d1,d2,d3}.json, read by qtune/io; this struct is their in-memory form.
#pragma once

#include <string>

#include "qtune/model/disturbance.h"
#include "qtune/model/reference.h"
#include "qtune/ode/dormand_prince.h"
#include "qtune/sim/metrics.h"

namespace qtune::sim {

enum class PlantKind { kFull, kAttitudeOnly };
enum class MetricsKind { kStep, kTracking, kSweep };

// Limits Validate enforces beyond the physics: a sampled run keeps at most kMaxSamples samples, and a sweep's
// azimuth grid is at least kMinAzimuthStepDeg (3600 azimuths).
inline constexpr double kMaxSamples = 1e7;
inline constexpr double kMinAzimuthStepDeg = 0.1;

struct Scenario {
  std::string name;         // "s1", "d1", "d2", "d3"
  std::string description;  // one line
  PlantKind plant = PlantKind::kFull;
  MetricsKind metrics = MetricsKind::kStep;
  double horizon = 10.0;    // T_f [s]; the simulation runs over [0, T_f] from x(0) = 0
  model::Reference reference;  // full plant only (D3 regulates eta_ref = 0)
  model::WindWindow wind;      // D1/D2: force with r_cp = 0; D3: timing, r_cp and tau_g (force set per azimuth)
  ode::Options integrator;     // the ODE integrator's settings (Table 4): the file's "integrator" block
  double sample_spacing = 1e-3;  // [s] max spacing of metric samples (trajectory.h)

  // Step metrics (S1, D1): band of the settling time as a fraction of |dy|.
  double band_fraction = 0.02;
  // Tracking metrics (D2).
  TrackingSpec tracking;
  // Sweep (D3): force [F_h cos a, F_h sin a, F_z], the azimuth grid, terminal events and classification.
  double sweep_horizontal_force = 8.0;  // F_h [N]
  double sweep_vertical_force = -1.0;   // F_z [N]
  double azimuth_step_deg = 15.0;
  double event_excursion_deg = 80.0;    // terminal event on max(|phi|, |theta|)
  double event_rate_rp = 60.0;          // [rad/s] terminal event on sqrt(p^2 + q^2)
  D3Spec d3;                            // t_off, horizon, thresholds (kept consistent by the loader)

  // Throws qtune::InvalidInput naming the scenario and the offending field.
  void Validate() const;
};

}  // namespace qtune::sim
