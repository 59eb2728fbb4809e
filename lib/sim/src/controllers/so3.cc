// PID-SO3: qtune's fifth configuration, not in the paper: the geometric attitude law of
// qtune/control/geometric_law.h under the common outer loop (docs/controllers.md).
#include "builtin.h"
#include "qtune/sim/controller_plugin.h"
#include "qtune/sim/shipped_controllers.h"

namespace qtune::sim {
namespace {

struct So3Traits {
  using Law = control::GeometricAttitudeLaw;
  static ControllerInfo Info() {
    ControllerInfo info;
    info.name = "so3";
    info.family = "pid-so3";
    info.description = "geometric attitude control on SO(3) (Lee, Leok and McClamroch 2010), J-scaled gains";
    info.parameters = detail::OuterParameterSpecs();
    info.parameters.insert(info.parameters.end(),
                           {{"kr_rp", 1.0, 900.0, false, "1/s^2", "attitude-error gain K_R, roll and pitch"},
                            {"kw_rp", 0.5, 60.0, false, "1/s", "rate gain K_W, roll and pitch"},
                            {"kr_y", 0.5, 400.0, false, "1/s^2", "attitude-error gain K_R, yaw"},
                            {"kw_y", 0.5, 40.0, false, "1/s", "rate gain K_W, yaw"}});
    info.paper_budget = 600;  // not in the paper: the budget of its other one-simulation-per-candidate families
    info.in_paper = false;
    info.shipped_sets = {"so3-baseline"};
    return info;
  }
  static control::OuterLoopGains OuterGains(std::span<const double> v) { return detail::FixedFilterOuterGains(v); }
  static std::optional<Law> MakeLaw(const model::QuadrotorParams& plant, std::span<const double> v, SynthesisInfo*) {
    return Law(control::GeometricGains{v[3], v[4], v[5], v[6]}, plant);
  }
};

}  // namespace

std::unique_ptr<Controller> MakeSo3Controller() { return std::make_unique<CascadeController<So3Traits>>(); }

PidSo3Config ToPidSo3(const ParameterSet& set) {
  detail::RequireController(set, "so3");
  const auto& v = set.values;
  return {So3Traits::OuterGains(v), {v[3], v[4], v[5], v[6]}};
}

}  // namespace qtune::sim
