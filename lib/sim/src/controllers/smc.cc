// PID-SMC (Sec. 2.4.2): boundary-layer sliding-mode attitude control, qtune/control/inner_laws.h.
#include "builtin.h"
#include "qtune/sim/controller_plugin.h"
#include "qtune/sim/shipped_controllers.h"

namespace qtune::sim {
namespace {

struct SmcTraits {
  using Law = control::SmcAttitudeLaw;
  static ControllerInfo Info() {
    ControllerInfo info;
    info.name = "smc";
    info.family = "pid-smc";
    info.description = "boundary-layer sliding-mode attitude control (Sec. 2.4.2)";
    info.parameters = detail::OuterParameterSpecs();
    info.parameters.insert(info.parameters.end(),
                           {{"beta", 5.0, 60.0, false, "1/s", "sliding-surface slope (T_s = 1/beta)"},
                            {"k_smc", 100.0, 900.0, false, "1/s^2", "switching gain K_smc"},
                            {"eps", 0.02, 0.30, false, "rad^2/s^2", "boundary layer of sat_eps(s) = s/sqrt(s^2+eps)"}});
    info.paper_budget = 600;
    info.in_paper = true;
    info.shipped_sets = {"smc-baseline", "smc-ga", "smc-pso"};
    return info;
  }
  static control::OuterLoopGains OuterGains(std::span<const double> v) { return detail::FixedFilterOuterGains(v); }
  static std::optional<Law> MakeLaw(const model::QuadrotorParams& plant, std::span<const double> v, SynthesisInfo*) {
    return Law(control::SmcGains{v[3], v[4], v[5]}, plant);
  }
};

}  // namespace

std::unique_ptr<Controller> MakeSmcController() { return std::make_unique<CascadeController<SmcTraits>>(); }

PidSmcConfig ToPidSmc(const ParameterSet& set) {
  detail::RequireController(set, "smc");
  const auto& v = set.values;
  return {SmcTraits::OuterGains(v), {v[3], v[4], v[5]}};
}

}  // namespace qtune::sim
