// PID-PID (Sec. 2.4.2): the filtered attitude PID of qtune/control/inner_laws.h; the only configuration that
// tunes the outer filter bandwidth N_f.
#include "builtin.h"
#include "qtune/control/stability.h"
#include "qtune/sim/controller_plugin.h"
#include "qtune/sim/shipped_controllers.h"

namespace qtune::sim {
namespace {

struct PidTraits {
  using Law = control::PidAttitudeLaw;
  static ControllerInfo Info() {
    ControllerInfo info;
    info.name = "pid";
    info.family = "pid-pid";
    info.description = "filtered attitude PID, one gain set for roll, pitch and yaw (Sec. 2.4.2)";
    info.parameters = detail::OuterParameterSpecs();
    info.parameters.insert(info.parameters.end(),
                           {{"nf_o", 10.0, 300.0, false, "1/s", "outer derivative filter bandwidth N_f"},
                            {"kp_a", 0.5, 12.0, false, "N/rad", "attitude proportional gain (N m/rad for yaw)"},
                            {"ki_a", 0.1, 10.0, true, "N/(rad s)", "attitude integral gain"},
                            {"kd_a", 0.1, 6.0, true, "N s/rad", "attitude derivative gain (on filtered Euler rates)"},
                            {"nf_a", 10.0, 300.0, false, "1/s", "attitude derivative filter bandwidth N_fa"}});
    info.paper_budget = 600;
    info.in_paper = true;
    info.shipped_sets = {"pid-baseline", "pid-ga", "pid-pso"};
    return info;
  }
  static control::OuterLoopGains OuterGains(std::span<const double> v) { return {v[0], v[1], v[2], v[3]}; }
  static HoverAnalysis AnalyzeAtHover(const model::QuadrotorParams& plant, std::span<const double> v) {
    return {std::nullopt, false, control::PidRouthHurwitz(plant, control::PidGains{v[4], v[5], v[6], v[7]})};
  }
  static std::optional<Law> MakeLaw(const model::QuadrotorParams&, std::span<const double> v, SynthesisInfo*) {
    return Law(control::PidGains{v[4], v[5], v[6], v[7]});
  }
};

}  // namespace

std::unique_ptr<Controller> MakePidController() { return std::make_unique<CascadeController<PidTraits>>(); }

PidPidConfig ToPidPid(const ParameterSet& set) {
  detail::RequireController(set, "pid");
  const auto& v = set.values;
  return {PidTraits::OuterGains(v), {v[4], v[5], v[6], v[7]}};
}

}  // namespace qtune::sim
