// The controllers qtune ships, one file each; registry.cc lists them. Private to lib/sim.
#pragma once

#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "qtune/control/outer_loop.h"
#include "qtune/core/error.h"
#include "qtune/sim/controller.h"

namespace qtune::sim {

std::vector<std::unique_ptr<Controller>> BuiltinControllers();  // registry.cc

std::unique_ptr<Controller> MakePidController();
std::unique_ptr<Controller> MakeLqrController();
std::unique_ptr<Controller> MakeHinfController();
std::unique_ptr<Controller> MakeSmcController();
std::unique_ptr<Controller> MakeSo3Controller();

namespace detail {

// The outer PID gains every configuration tunes first (Table 3: Kp,o in [2, 40], Ki,o in [0.1, 20], Kd,o in
// [0.5, 20]).
inline std::vector<ParameterSpec> OuterParameterSpecs() {
  return {{"kp_o", 2.0, 40.0, false, "1/s^2", "outer PID proportional gain (position)"},
          {"ki_o", 0.1, 20.0, true, "1/s^3", "outer PID integral gain"},
          {"kd_o", 0.5, 20.0, true, "1/s", "outer PID derivative gain (on filtered velocity)"}};
}

// Outer gains of the configurations with a fixed N_f (docs/model.md section 2).
inline control::OuterLoopGains FixedFilterOuterGains(std::span<const double> v) { return {v[0], v[1], v[2], 100.0}; }

// The set is for `name` and valid; formats only on failure (typed views are called per candidate).
inline void RequireController(const ParameterSet& set, std::string_view name) {
  if (set.Of().Info().name != name)
    throw InvalidInput(fmt::format("parameter set {}: is for controller '{}', not '{}'", set.name,
                                   set.Of().Info().name, name));
  set.Of().Validate(set.values, set.name);
}

}  // namespace detail
}  // namespace qtune::sim
