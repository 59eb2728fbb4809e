#include "qtune/control/geometric_law.h"
#include "qtune/control/inner_laws.h"
#include "qtune/control/outer_loop.h"
#include "qtune/core/error.h"

namespace qtune::control {

void OuterLoopGains::Validate() const {
  RequirePositive(kp, "outer-loop gain kp_o");
  RequireNonNegative(ki, "outer-loop gain ki_o");
  RequireNonNegative(kd, "outer-loop gain kd_o");
  RequirePositive(nf, "outer-loop filter bandwidth nf_o");
}

void PidGains::Validate() const {
  RequirePositive(kp, "attitude PID gain kp_a");
  RequireNonNegative(ki, "attitude PID gain ki_a");
  RequireNonNegative(kd, "attitude PID gain kd_a");
  RequirePositive(nf, "attitude PID filter bandwidth nf_a");
}

void SmcGains::Validate() const {
  RequirePositive(beta, "SMC parameter beta");
  RequirePositive(k, "SMC parameter k_smc");
  RequirePositive(eps, "SMC parameter eps");
}

void GeometricGains::Validate() const {
  RequirePositive(kr_rp, "SO(3) gain kr_rp");
  RequirePositive(kw_rp, "SO(3) gain kw_rp");
  RequirePositive(kr_y, "SO(3) gain kr_y");
  RequirePositive(kw_y, "SO(3) gain kw_y");
}

}  // namespace qtune::control
