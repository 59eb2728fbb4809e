#include "qtune/io/trajectory_csv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <system_error>

#include <fmt/format.h>

#include "qtune/core/error.h"

namespace qtune::io {

void WriteTrajectoryCsv(const sim::Trajectory& tr, const std::filesystem::path& file,
                        std::optional<double> output_interval, const TrajectoryExtras& extras) {
  if (extras.input_bounds) {
    for (int i = 0; i < 4; ++i) {
      const double b = (*extras.input_bounds)[i];
      RequireFormat(std::isfinite(b) && b > 0.0, "input bounds", "must be positive finite numbers, got {}", b);
    }
  }
  if (output_interval) {
    const double dt = *output_interval;
    RequireFormat(std::isfinite(dt) && dt > 0.0, "output interval", "must be a positive number of seconds, got {}", dt);
    const double span = tr.size() ? tr.t.back() - tr.t.front() : 0.0;
    RequireFormat(span / dt <= 1e7, "output interval", "{} s gives more than 1e7 rows over {} s", dt, span);
  }
  std::FILE* raw = std::fopen(file.string().c_str(), "w");
  if (!raw) throw InvalidInput(fmt::format("{}: cannot write file", file.string()));
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> out(raw, &std::fclose);
  try {
    // Each column's unit in its name, "name [unit]" as the tables print them ([1]: a dimensionless ratio).
    fmt::print(
        out.get(),
        "t [s],X [m],Y [m],Z [m],Vx [m/s],Vy [m/s],Vz [m/s],phi [rad],theta [rad],psi [rad],p [rad/s],"
        "q [rad/s],r [rad/s],U1 [N],U2 [N],U3 [N],U4 [N m],Xd [m],Yd [m],Zd [m],psi_d [rad],phi_ref [rad],"
        "theta_ref [rad],psi_ref [rad]{}{}\n",
        extras.wind ? ",Fw_x [N],Fw_y [N],Fw_z [N]" : "",
        extras.input_bounds ? ",U1_n [1],U2_n [1],U3_n [1],U4_n [1]" : "");
    // The optional channels of a row at time t whose inputs are u[0..3].
    auto print_extras = [&](double t, const double* u) {
      if (extras.wind) {
        const Eigen::Vector3d f = extras.wind->ForceAt(t);
        fmt::print(out.get(), ",{:.17g},{:.17g},{:.17g}", f[0], f[1], f[2]);
      }
      if (extras.input_bounds)
        for (int k = 0; k < 4; ++k) fmt::print(out.get(), ",{:.17g}", u[k] / (*extras.input_bounds)[k]);
    };
    if (!output_interval) {
      for (std::size_t i = 0; i < tr.size(); ++i) {
        fmt::print(out.get(), "{:.17g}", tr.t[i]);
        for (const auto& v : tr.x) fmt::print(out.get(), ",{:.17g}", v[i]);
        for (const auto& v : tr.u) fmt::print(out.get(), ",{:.17g}", v[i]);
        for (const auto& v : tr.ref) fmt::print(out.get(), ",{:.17g}", v[i]);
        for (const auto& v : tr.eta_ref) fmt::print(out.get(), ",{:.17g}", v[i]);
        const double u[4] = {tr.u[0][i], tr.u[1][i], tr.u[2][i], tr.u[3][i]};
        print_extras(tr.t[i], u);
        fmt::print(out.get(), "\n");
      }
  } else if (tr.size() > 0) {
    // Rows on the uniform grid t0 + k dt; i is the recorded sample at or before the row's time.
    const double t0 = tr.t.front(), t1 = tr.t.back(), dt = *output_interval;
    std::size_t i = 0;
    for (long k = 0;; ++k) {
      const double t = t0 + static_cast<double>(k) * dt;
      if (t > t1 * (1.0 + 1e-12) + 1e-12) break;
      while (i + 1 < tr.size() && tr.t[i + 1] <= t) ++i;
      const std::size_t j = std::min(i + 1, tr.size() - 1);
      const double w = (j == i || tr.t[j] == tr.t[i]) ? 0.0 : std::clamp((t - tr.t[i]) / (tr.t[j] - tr.t[i]), 0.0, 1.0);
      auto at = [&](const std::vector<double>& v) { return v[i] + w * (v[j] - v[i]); };
      const double t_row = std::min(t, t1);
      fmt::print(out.get(), "{:.17g}", t_row);
      for (const auto& v : tr.x) fmt::print(out.get(), ",{:.17g}", at(v));
      for (const auto& v : tr.u) fmt::print(out.get(), ",{:.17g}", at(v));
      for (const auto& v : tr.ref) fmt::print(out.get(), ",{:.17g}", at(v));
      for (const auto& v : tr.eta_ref) fmt::print(out.get(), ",{:.17g}", at(v));
      const double u[4] = {at(tr.u[0]), at(tr.u[1]), at(tr.u[2]), at(tr.u[3])};
      print_extras(t_row, u);
      fmt::print(out.get(), "\n");
    }
  }
  } catch (const std::system_error&) {  // fmt reports a failed write (e.g. a full disk) this way
    throw InvalidInput(fmt::format("{}: write failed", file.string()));
  }
  const bool write_error = std::ferror(out.get()) != 0;
  if (std::fclose(out.release()) != 0 || write_error)
    throw InvalidInput(fmt::format("{}: write failed", file.string()));
}

}  // namespace qtune::io
