// PID-LQR (Sec. 2.4.2): static state feedback from the LQR synthesis on the hover attitude model
// (qtune/control/attitude_synthesis.h).
#include "builtin.h"
#include "qtune/control/attitude_synthesis.h"
#include "qtune/sim/controller_plugin.h"
#include "qtune/sim/shipped_controllers.h"

namespace qtune::sim {
namespace {

PidLqrConfig LqrConfig(std::span<const double> v) {
  PidLqrConfig c;
  c.outer = detail::FixedFilterOuterGains(v);
  c.q << v[3], v[4], v[5], v[6], v[7], v[8];
  c.r << v[9], v[10], v[11];
  return c;
}

struct LqrTraits {
  using Law = control::StateFeedbackAttitudeLaw;
  static ControllerInfo Info() {
    ControllerInfo info;
    info.name = "lqr";
    info.family = "pid-lqr";
    info.description = "LQR state feedback on the hover attitude model (Sec. 2.4.2)";
    info.parameters = detail::OuterParameterSpecs();
    for (const char* n : {"q_phi", "q_theta", "q_psi"})
      info.parameters.push_back({n, 1.0, 200.0, false, "1/rad^2", "state weight on an attitude error"});
    for (const char* n : {"q_p", "q_q", "q_r"})
      info.parameters.push_back({n, 0.1, 20.0, false, "s^2/rad^2", "state weight on a body rate"});
    for (const char* n : {"r_2", "r_3", "r_4"})
      info.parameters.push_back({n, 0.01, 2.0, false, "", "input weight on U2, U3 (1/N^2), U4 (1/(N m)^2)"});
    info.paper_budget = 600;
    info.in_paper = true;
    info.shipped_sets = {"lqr-baseline", "lqr-ga", "lqr-pso"};
    return info;
  }
  static control::OuterLoopGains OuterGains(std::span<const double> v) { return detail::FixedFilterOuterGains(v); }
  static HoverAnalysis AnalyzeAtHover(const model::QuadrotorParams& plant, std::span<const double> v) {
    const PidLqrConfig c = LqrConfig(v);
    return {control::SynthesizeLqrGain(plant, c.q, c.r), false, std::nullopt};
  }
  static std::optional<Law> MakeLaw(const model::QuadrotorParams& plant, std::span<const double> v,
                                    SynthesisInfo* info) {
    const PidLqrConfig c = LqrConfig(v);
    const control::AttitudeGain gain = control::SynthesizeLqrGain(plant, c.q, c.r);
    info->performed = true;
    info->ok = gain.ok;
    info->status = gain.status;
    if (!gain.ok) return std::nullopt;
    return Law(gain.K);
  }
};

}  // namespace

std::unique_ptr<Controller> MakeLqrController() { return std::make_unique<CascadeController<LqrTraits>>(); }

PidLqrConfig ToPidLqr(const ParameterSet& set) {
  detail::RequireController(set, "lqr");
  return LqrConfig(set.values);
}

}  // namespace qtune::sim
