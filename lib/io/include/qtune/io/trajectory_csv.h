// Writes a sampled trajectory as CSV (header line, one row per sample) for plotting and other tools. Each
// header names its column and unit, "t [s]", "X [m]", ... ("[1]": a ratio). Columns and units: t [s]; X, Y, Z
// [m] (NED: Z down); Vx, Vy, Vz [m/s]; phi, theta, psi [rad]; p, q, r [rad/s]; U1, U2, U3 [N], U4 [N m] (the
// applied, saturated inputs); Xd, Yd, Zd [m], psi_d [rad] (the reference); phi_ref, theta_ref, psi_ref [rad]
// (the inner loop's command). Optional channels after those, each group written only when `extras` has it (so
// the columns above keep their positions): Fw_x, Fw_y, Fw_z [N] (extras.wind: the body-frame disturbance
// force g(t) F_bar of the run, computed at each row's own time, 0 outside the gate); U1_n, U2_n, U3_n, U4_n
// [1] (extras.input_bounds: U_i / Ubar_i, the inputs as fractions of their bounds; the sum of their squares
// is the integrand of J_u, the normalized effort). output_interval: without one, every recorded sample (at
// most the scenario's sample spacing apart, 1 ms, plus the integrator's steps: an SMC run on D2 is tens of
// MB); with one (> 0 s), rows at t = 0, dt, 2 dt, ... up to the last sample, each channel interpolated
// linearly between the two recorded samples around it (exact at the samples; for plots, not for metrics).
// Throws qtune::InvalidInput if the file cannot be written, or for an output interval that is not a positive
// finite number or would give more than 1e7 rows.
#pragma once

#include <filesystem>
#include <optional>

#include <Eigen/Core>

#include "qtune/model/disturbance.h"
#include "qtune/sim/trajectory.h"

namespace qtune::io {

struct TrajectoryExtras {
  std::optional<model::WindWindow> wind;        // adds Fw_x, Fw_y, Fw_z
  std::optional<Eigen::Vector4d> input_bounds;  // Ubar (all > 0); adds U1_n, U2_n, U3_n, U4_n
};

void WriteTrajectoryCsv(const sim::Trajectory& trajectory, const std::filesystem::path& file,
                        std::optional<double> output_interval = std::nullopt, const TrajectoryExtras& extras = {});

}  // namespace qtune::io
