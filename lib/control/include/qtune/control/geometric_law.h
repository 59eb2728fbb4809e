// Geometric attitude control on SO(3) (Lee, Leok and McClamroch, "Geometric tracking control of a quadrotor UAV
// on SE(3)", CDC 2010, attitude part), the inner law of qtune's fifth configuration, PID-SO3 (docs/controllers.md).
// Not in the paper: it is the law a control engineer reaches for beside the paper's four, because its error is
// defined on the rotation group itself, not on Euler angles, so it has no wrap-around and no Euler singularity in
// the error, and it is almost globally exponentially stable (every attitude but the antipodal set converges).
//
//   R = R_BI(eta), R_d = R_BI(eta_ref)                          (ZYX, body -> NED, as the plant, Sec. 2.1.2)
//   e_R = 1/2 vee(R_d^T R - R^T R_d),  e_W = w_B                (the outer loop commands no attitude rate: W_d = 0)
//   tau = J (-K_R e_R - K_W e_W) + w_B x J w_B,  K_R = diag(kr_rp, kr_rp, kr_y), K_W = diag(kw_rp, kw_rp, kw_y)
//   u = [tau_x / l, tau_y / l, tau_z]                           (U2, U3 [N], U4 [N m]; tau_c = [l U2, l U3, U4])
// The gains are scaled by J, so each axis's linearization about hover is e'' + (kw + K_r/J) e' + kr e = 0 (rate
// damping K_r adds to kw): kr = w_n^2 [1/s^2], kw [1/s]. For a rotation error of angle a about one axis n,
// e_R = sin(a) n, so the law pushes back along the geodesic and vanishes only at a = 0 and a = pi. The rotor
// gyroscopic term is not compensated (it needs the rotor speeds, hence u itself), as in the SMC law.
// Const, allocation-free and thread-safe; no controller states.
#pragma once

#include <Eigen/Core>

#include "qtune/control/inner_laws.h"
#include "qtune/model/params.h"
#include "qtune/model/quadrotor.h"

namespace qtune::control {

struct GeometricGains {
  double kr_rp = 0.0;  // K_R roll/pitch [1/s^2]
  double kw_rp = 0.0;  // K_W roll/pitch [1/s]
  double kr_y = 0.0;   // K_R yaw [1/s^2]
  double kw_y = 0.0;   // K_W yaw [1/s]
  void Validate() const;  // all four positive and finite; throws qtune::InvalidInput
};

// e_R = 1/2 vee(R_d^T R - R^T R_d) of two ZYX attitudes [rad], from their trigonometry.
inline Eigen::Vector3d So3AttitudeError(const model::EulerTrig& eta, const model::EulerTrig& eta_ref) {
  const model::Matrix3 R = model::RotationBodyToInertial(eta);
  const model::Matrix3 Rd = model::RotationBodyToInertial(eta_ref);
  const model::Matrix3 E = Rd.transpose() * R - R.transpose() * Rd;
  return 0.5 * Eigen::Vector3d(E(2, 1), E(0, 2), E(1, 0));
}
inline Eigen::Vector3d So3AttitudeError(const Eigen::Vector3d& eta, const Eigen::Vector3d& eta_ref) {
  return So3AttitudeError(model::EulerTrig(eta[0], eta[1], eta[2]),
                          model::EulerTrig(eta_ref[0], eta_ref[1], eta_ref[2]));
}

class GeometricAttitudeLaw {
 public:
  static constexpr int kStates = 0;
  GeometricAttitudeLaw(const GeometricGains& gains, const model::QuadrotorParams& plant)
      : kr_(gains.kr_rp, gains.kr_rp, gains.kr_y), kw_(gains.kw_rp, gains.kw_rp, gains.kw_y),
        inertia_(plant.inertia), arm_(plant.arm_length) {}

  Eigen::Vector3d Control(const Eigen::Vector3d& eta_ref, const Eigen::Vector3d& eta, const Eigen::Vector3d& w_B,
                          const Eigen::Vector3d&, const double*, double*) const {
    return Torque(So3AttitudeError(eta, eta_ref), w_B);
  }
  // The loop's form (inner_laws.h): the plant's trigonometry and the reference yaw's, five sines and cosines
  // fewer per right-hand side; the same result to the bit.
  Eigen::Vector3d Control(const LoopTrig& trig, const Eigen::Vector3d& eta_ref, const Eigen::Vector3d&,
                          const Eigen::Vector3d& w_B, const Eigen::Vector3d&, const double*, double*) const {
    return Torque(So3AttitudeError(trig.eta, model::EulerTrig(eta_ref[0], eta_ref[1], trig.cos_yaw_ref,
                                                             trig.sin_yaw_ref)),
                  w_B);
  }

 private:
  Eigen::Vector3d Torque(const Eigen::Vector3d& e_r, const Eigen::Vector3d& w_B) const {
    const Eigen::Vector3d jw = inertia_.cwiseProduct(w_B);
    const Eigen::Vector3d tau = inertia_.cwiseProduct(-kr_.cwiseProduct(e_r) - kw_.cwiseProduct(w_B)) + w_B.cross(jw);
    return {tau[0] / arm_, tau[1] / arm_, tau[2]};
  }
  Eigen::Vector3d kr_, kw_, inertia_;
  double arm_;
};

}  // namespace qtune::control
