// Typed views of the parameter sets of the controllers qtune ships (qtune/sim/controller.h): the paper's four
// configurations (Table 3; docs/model.md section 2) and PID-SO3 (docs/controllers.md). Each throws
// qtune::InvalidInput if the set is for another controller or its values are not valid.
#pragma once

#include <Eigen/Core>

#include "qtune/control/geometric_law.h"
#include "qtune/control/inner_laws.h"
#include "qtune/control/outer_loop.h"
#include "qtune/sim/controller.h"

namespace qtune::sim {

// N_f of the configurations that do not tune it (docs/model.md section 2).
inline constexpr double kFixedOuterFilterBandwidth = 100.0;

// pid: kp_o ki_o kd_o nf_o kp_a ki_a kd_a nf_a
struct PidPidConfig {
  control::OuterLoopGains outer;
  control::PidGains inner;
};
// smc: kp_o ki_o kd_o beta k_smc eps
struct PidSmcConfig {
  control::OuterLoopGains outer;  // nf = 100
  control::SmcGains smc;
};
// lqr: kp_o ki_o kd_o q_phi q_theta q_psi q_p q_q q_r r_2 r_3 r_4
struct PidLqrConfig {
  control::OuterLoopGains outer;   // nf = 100
  Eigen::Matrix<double, 6, 1> q;   // diag(Q)
  Eigen::Vector3d r;               // diag(R)
};
// hinf: kp_o ki_o kd_o wa_phi wa_theta wa_psi wr_p wr_q wr_r wu_2 wu_3 wu_4
struct PidHinfConfig {
  control::OuterLoopGains outer;  // nf = 100
  Eigen::Vector3d wa;             // W_a
  Eigen::Vector3d wr;             // W_r
  Eigen::Vector3d wu;             // W_u
};
// so3: kp_o ki_o kd_o kr_rp kw_rp kr_y kw_y
struct PidSo3Config {
  control::OuterLoopGains outer;  // nf = 100
  control::GeometricGains inner;
};

PidPidConfig ToPidPid(const ParameterSet& set);
PidSmcConfig ToPidSmc(const ParameterSet& set);
PidLqrConfig ToPidLqr(const ParameterSet& set);
PidHinfConfig ToPidHinf(const ParameterSet& set);
PidSo3Config ToPidSo3(const ParameterSet& set);

}  // namespace qtune::sim
