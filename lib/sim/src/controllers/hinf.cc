// PID-Hinf (Sec. 2.4.2): the state-feedback limit of the H-infinity design on the hover attitude model
// (qtune/control/attitude_synthesis.h); gamma = 1.01 gamma_opt.
#include "builtin.h"
#include "qtune/control/attitude_synthesis.h"
#include "qtune/sim/controller_plugin.h"
#include "qtune/sim/shipped_controllers.h"

namespace qtune::sim {
namespace {

PidHinfConfig HinfConfig(std::span<const double> v) {
  PidHinfConfig c;
  c.outer = detail::FixedFilterOuterGains(v);
  c.wa << v[3], v[4], v[5];
  c.wr << v[6], v[7], v[8];
  c.wu << v[9], v[10], v[11];
  return c;
}

struct HinfTraits {
  using Law = control::StateFeedbackAttitudeLaw;
  static ControllerInfo Info() {
    ControllerInfo info;
    info.name = "hinf";
    info.family = "pid-hinf";
    info.description = "H-infinity state feedback (gamma = 1.01 gamma_opt) on the hover attitude model (Sec. 2.4.2)";
    info.parameters = detail::OuterParameterSpecs();
    for (const char* n : {"wa_phi", "wa_theta", "wa_psi"})
      info.parameters.push_back({n, 1.0, 400.0, false, "", "performance weight W_a on an attitude error"});
    for (const char* n : {"wr_p", "wr_q", "wr_r"})
      info.parameters.push_back({n, 0.1, 20.0, false, "", "performance weight W_r on a body rate"});
    for (const char* n : {"wu_2", "wu_3", "wu_4"})
      info.parameters.push_back({n, 0.01, 3.0, false, "", "control weight W_u on U2, U3, U4"});
    info.paper_budget = 300;  // Sec. 2.5.3: each evaluation bisects gamma
    info.in_paper = true;
    info.shipped_sets = {"hinf-baseline", "hinf-ga", "hinf-pso"};
    return info;
  }
  static control::OuterLoopGains OuterGains(std::span<const double> v) { return detail::FixedFilterOuterGains(v); }
  static HoverAnalysis AnalyzeAtHover(const model::QuadrotorParams& plant, std::span<const double> v) {
    const PidHinfConfig c = HinfConfig(v);
    return {control::SynthesizeHinfGain(plant, c.wa, c.wr, c.wu), true, std::nullopt};
  }
  static std::optional<Law> MakeLaw(const model::QuadrotorParams& plant, std::span<const double> v,
                                    SynthesisInfo* info) {
    const PidHinfConfig c = HinfConfig(v);
    const control::AttitudeGain gain = control::SynthesizeHinfGain(plant, c.wa, c.wr, c.wu);
    info->performed = true;
    info->ok = gain.ok;
    info->status = gain.status;
    info->gamma_opt = gain.gamma_opt;
    info->gamma = gain.gamma;
    info->closed_loop_norm = gain.closed_loop_norm;
    if (!gain.ok) return std::nullopt;
    return Law(gain.K);
  }
};

}  // namespace

std::unique_ptr<Controller> MakeHinfController() { return std::make_unique<CascadeController<HinfTraits>>(); }

PidHinfConfig ToPidHinf(const ParameterSet& set) {
  detail::RequireController(set, "hinf");
  return HinfConfig(set.values);
}

}  // namespace qtune::sim
