// Inner attitude laws of Sec. 2.4.2, as docs/model.md section 2 fixes them. Each law has the same shape, so the closed
// loop (qtune/sim/closed_loop.h) is a template over it and inlines it:
//   static constexpr int kStates;                      // controller states it owns
//   Eigen::Vector3d Control(const Eigen::Vector3d& eta_ref, const Eigen::Vector3d& eta, const Eigen::Vector3d& w_B,
//                           const Eigen::Vector3d& eta_dot, const double* xc, double* dxc) const;
// returning u_eta = [U2 [N], U3 [N], U4 [N m]] before saturation. eta [rad], w_B [rad/s] (body), eta_dot = W w_B.
// A law that needs trigonometry of eta or eta_ref may also define
//   Eigen::Vector3d Control(const LoopTrig& trig, eta_ref, eta, w_B, eta_dot, xc, dxc) const;
// which the loops then call instead, handing it what they have computed already (no sine or cosine twice per
// right-hand side); it must return exactly what the plain form returns.
// All laws are const, allocation-free and thread-safe.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "qtune/core/math.h"
#include "qtune/model/params.h"
#include "qtune/model/quadrotor.h"

namespace qtune::control {

// The trigonometry a closed loop has computed in its right-hand side (see the law shape above).
struct LoopTrig {
  const model::EulerTrig& eta;  // of the plant's attitude eta
  double cos_yaw_ref, sin_yaw_ref;  // std::cos and std::sin of eta_ref[2]
};

// Calls law.Control with the loop's trigonometry where the law takes it, else the plain form.
template <class Law>
Eigen::Vector3d ControlWith(const Law& law, const LoopTrig& trig, const Eigen::Vector3d& eta_ref,
                            const Eigen::Vector3d& eta, const Eigen::Vector3d& w_B, const Eigen::Vector3d& eta_dot,
                            const double* xc, double* dxc) {
  if constexpr (requires { law.Control(trig, eta_ref, eta, w_B, eta_dot, xc, dxc); })
    return law.Control(trig, eta_ref, eta, w_B, eta_dot, xc, dxc);
  else
    return law.Control(eta_ref, eta, w_B, eta_dot, xc, dxc);
}

// e = eta - eta_ref with the yaw error wrapped to (-pi, pi] (Sec. 2.4.2).
inline Eigen::Vector3d AttitudeError(const Eigen::Vector3d& eta, const Eigen::Vector3d& eta_ref) {
  return {eta[0] - eta_ref[0], eta[1] - eta_ref[1], WrapToPi(eta[2] - eta_ref[2])};
}

// Filtered PID, one gain set for the three channels; no anti-windup.
// States xc = [I (3), v (3)]: I' = e, v' = N_fa (eta_dot - v); u = -Kp e - Ki I - Kd v.
struct PidGains {
  double kp = 0.0;  // Kp,a
  double ki = 0.0;  // Ki,a
  double kd = 0.0;  // Kd,a
  double nf = 0.0;  // N_fa [1/s]
  void Validate() const;
};

class PidAttitudeLaw {
 public:
  static constexpr int kStates = 6;
  explicit PidAttitudeLaw(const PidGains& gains) : g_(gains) {}

  Eigen::Vector3d Control(const Eigen::Vector3d& eta_ref, const Eigen::Vector3d& eta, const Eigen::Vector3d&,
                          const Eigen::Vector3d& eta_dot, const double* xc, double* dxc) const {
    const Eigen::Vector3d e = AttitudeError(eta, eta_ref);
    Eigen::Vector3d u;
    for (int i = 0; i < 3; ++i) {
      dxc[i] = e[i];
      dxc[3 + i] = g_.nf * (eta_dot[i] - xc[3 + i]);
      u[i] = -g_.kp * e[i] - g_.ki * xc[i] - g_.kd * xc[3 + i];
    }
    return u;
  }
  const PidGains& gains() const { return g_; }

 private:
  PidGains g_;
};

// Boundary-layer sliding-mode control: e_s = eta_ref - eta (yaw wrapped), s = beta e_s - w_B,
// u = M_u^-1 (-f_w(w) - beta w + K sat_eps(s)), sat_eps(s) = s / sqrt(s^2 + eps),
// f_w(w) = -J^-1 (w x J w + K_r w), M_u = diag(l/Ix, l/Iy, 1/Iz). Then s' = -K sat_eps(s) + d (Eq. 91).
// The rotor gyroscopic term is left out of f_w: it would need u itself (docs/model.md section 2).
struct SmcGains {
  double beta = 0.0;  // [1/s], T_s = 1/beta
  double k = 0.0;     // K_smc [1/s^2] ("K_d,smc" of Table A4)
  double eps = 0.0;   // boundary layer [rad^2/s^2] ("a" of Table A4), > 0
  void Validate() const;
};

class SmcAttitudeLaw {
 public:
  static constexpr int kStates = 0;
  SmcAttitudeLaw(const SmcGains& gains, const model::QuadrotorParams& plant)
      : g_(gains), inertia_(plant.inertia), damping_(plant.rotational_damping),
        mu_inverse_(plant.inertia[0] / plant.arm_length, plant.inertia[1] / plant.arm_length, plant.inertia[2]) {}

  Eigen::Vector3d Control(const Eigen::Vector3d& eta_ref, const Eigen::Vector3d& eta, const Eigen::Vector3d& w_B,
                          const Eigen::Vector3d&, const double*, double*) const {
    const Eigen::Vector3d e_s = -AttitudeError(eta, eta_ref);
    const Eigen::Vector3d s = g_.beta * e_s - w_B;
    const Eigen::Vector3d f_w =
        -(w_B.cross(inertia_.cwiseProduct(w_B)) + damping_.cwiseProduct(w_B)).cwiseQuotient(inertia_);
    Eigen::Vector3d sat;
    for (int i = 0; i < 3; ++i) sat[i] = s[i] / std::sqrt(s[i] * s[i] + g_.eps);
    return mu_inverse_.cwiseProduct(-f_w - g_.beta * w_B + g_.k * sat);
  }
  const SmcGains& gains() const { return g_; }

 private:
  SmcGains g_;
  Eigen::Vector3d inertia_, damping_, mu_inverse_;
};

// Static state feedback u = -K [e_eta; w_B] (e_eta with wrapped yaw): the shape of the LQR and H-infinity
// state-feedback inner loops (docs/model.md section 2), whose gains K come from the Riccati synthesis components.
class StateFeedbackAttitudeLaw {
 public:
  static constexpr int kStates = 0;
  explicit StateFeedbackAttitudeLaw(const Eigen::Matrix<double, 3, 6>& gain) : k_(gain) {}

  Eigen::Vector3d Control(const Eigen::Vector3d& eta_ref, const Eigen::Vector3d& eta, const Eigen::Vector3d& w_B,
                          const Eigen::Vector3d&, const double*, double*) const {
    Eigen::Matrix<double, 6, 1> x;
    x << AttitudeError(eta, eta_ref), w_B;
    return -k_ * x;
  }
  const Eigen::Matrix<double, 3, 6>& gain() const { return k_; }

 private:
  Eigen::Matrix<double, 3, 6> k_;
};

}  // namespace qtune::control
