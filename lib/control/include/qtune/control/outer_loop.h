// The outer position loop common to every configuration (Sec. 2.4.1; docs/model.md section 2): a PID on the position
// error with the derivative taken on the measured velocity through a first-order filter, acceleration limits,
// the yaw-compensated tilt/thrust mapping, and the tilt and thrust command limits. No anti-windup (as the paper).
//
// Controller states xc = [I_p (3) [m s], v_f (3) [m/s]]:  I_p' = e_p,  v_f' = N_f (-v - v_f),
// a_c = Kp e_p + Ki I_p + Kd v_f,  e_p = r_d - r (NED).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "qtune/core/math.h"
#include "qtune/model/reference.h"

namespace qtune::control {

struct OuterLoopGains {
  double kp = 0.0;  // Kp,o [1/s^2]
  double ki = 0.0;  // Ki,o [1/s^3]
  double kd = 0.0;  // Kd,o [1/s]
  double nf = 100.0;  // N_f [1/s]; fixed at 100 for the LQR/Hinf/SMC configurations (docs/model.md section 2)
  void Validate() const;  // throws qtune::InvalidInput
};

struct OuterLoopLimits {
  Eigen::Vector3d accel_max{10.0, 10.0, 7.0};  // a_bar [m/s^2], Sec. 2.1.8
  double tilt_max = 25.0 * kDegToRad;           // |phi_ref|, |theta_ref| bound [rad]
  double thrust_max = 17.658;                   // U1 bound [N] (the plant's u1_max)
};

// What the outer loop hands to the inner loop.
struct AttitudeCommand {
  Eigen::Vector3d eta_ref;  // [phi_ref, theta_ref, psi_ref] [rad]
  double thrust;            // U1 [N], in [0, thrust_max]
};

class OuterLoop {
 public:
  static constexpr int kStates = 6;

  OuterLoop(const OuterLoopGains& gains, const OuterLoopLimits& limits, double mass, double gravity)
      : g_(gains), lim_(limits), mass_(mass), gravity_(gravity) {}

  // r, v: position [m] and velocity [m/s] (NED); xc: the 6 controller states; writes their derivatives to dxc.
  AttitudeCommand Evaluate(const model::ReferenceSample& ref, const Eigen::Vector3d& r, const Eigen::Vector3d& v,
                           const double* xc, double* dxc) const {
    return Evaluate(ref, std::cos(ref.yaw), std::sin(ref.yaw), r, v, xc, dxc);
  }
  // The same with cos(ref.yaw) and sin(ref.yaw) from the caller, who has them already (a loop whose reference
  // yaw is piecewise constant: closed_loop.h); the result is the same to the bit when they are std::cos and
  // std::sin of ref.yaw.
  AttitudeCommand Evaluate(const model::ReferenceSample& ref, double cos_yaw, double sin_yaw, const Eigen::Vector3d& r,
                           const Eigen::Vector3d& v, const double* xc, double* dxc) const {
    const Eigen::Vector3d e = ref.position - r;
    Eigen::Vector3d a;
    for (int i = 0; i < 3; ++i) {
      dxc[i] = e[i];
      dxc[3 + i] = g_.nf * (-v[i] - xc[3 + i]);
      a[i] = Clamp(g_.kp * e[i] + g_.ki * xc[i] + g_.kd * xc[3 + i], -lim_.accel_max[i], lim_.accel_max[i]);
    }
    // Yaw-compensated mapping (Sec. 2.4.1), linear in a_c / g as printed, then the 25 deg limits.
    const double c = cos_yaw, s = sin_yaw;
    AttitudeCommand cmd;
    cmd.eta_ref[0] = Clamp((a[1] * c - a[0] * s) / gravity_, -lim_.tilt_max, lim_.tilt_max);
    cmd.eta_ref[1] = Clamp(-(a[0] * c + a[1] * s) / gravity_, -lim_.tilt_max, lim_.tilt_max);
    cmd.eta_ref[2] = ref.yaw;
    cmd.thrust = Clamp(mass_ * (gravity_ - a[2]), 0.0, lim_.thrust_max);
    return cmd;
  }

  const OuterLoopGains& gains() const { return g_; }

 private:
  OuterLoopGains g_;
  OuterLoopLimits lim_;
  double mass_, gravity_;
};

}  // namespace qtune::control
