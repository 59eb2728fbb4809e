// The nonlinear 6-DOF Newton-Euler quadrotor of Sec. 2.1 (NED inertial frame, body frame forward-starboard-down,
// ZYX Euler angles, plus configuration) and the attitude-only model of the D3 sweep (Sec. 2.8.1).
//
// State x = [r_I (X, Y, Z) [m], v_I [m/s], eta = (phi, theta, psi) [rad], w_B = (p, q, r) [rad/s]] (12).
// Input U = [U1 collective thrust [N], U2, U3 roll/pitch differential thrust [N], U4 yaw moment [N m]]; the plant
// always receives sat(U) (docs/model.md section 1). Rotor speeds enter only the gyroscopic term:
// Omega_i = sqrt(max(0, [Gamma^-1 sat(U)]_i)), Omega_r = Omega1 - Omega2 + Omega3 - Omega4, h_r = J_r Omega_r e3.
// Everything here is inline, allocation-free and thread-safe (pure functions of their arguments).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "qtune/core/math.h"
#include "qtune/model/params.h"

namespace qtune::model {

using Vector3 = Eigen::Vector3d;
using Vector4 = Eigen::Vector4d;
using Matrix3 = Eigen::Matrix3d;
using PlantState = Eigen::Matrix<double, 12, 1>;
using AttitudeState = Eigen::Matrix<double, 6, 1>;  // [eta, w_B]

// Index of each plant state in PlantState.
enum PlantIndex : int { kX = 0, kY, kZ, kVx, kVy, kVz, kPhi, kTheta, kPsi, kP, kQ, kR };

// Sines and cosines of the Euler angles, computed once per right-hand side and shared by the plant and the
// controllers.
struct EulerTrig {
  double cphi, sphi, cth, sth, cpsi, spsi;
  EulerTrig(double phi, double theta, double psi)
      : cphi(std::cos(phi)), sphi(std::sin(phi)), cth(std::cos(theta)), sth(std::sin(theta)),
        cpsi(std::cos(psi)), spsi(std::sin(psi)) {}
  // The yaw's cosine and sine already known (a reference yaw that is constant over a run).
  EulerTrig(double phi, double theta, double cos_psi, double sin_psi)
      : cphi(std::cos(phi)), sphi(std::sin(phi)), cth(std::cos(theta)), sth(std::sin(theta)), cpsi(cos_psi),
        spsi(sin_psi) {}
};

// R_BI, body -> inertial (Sec. 2.1.2), ZYX.
inline Matrix3 RotationBodyToInertial(const EulerTrig& c) {
  Matrix3 R;
  R << c.cpsi * c.cth, c.cpsi * c.sth * c.sphi - c.spsi * c.cphi, c.cpsi * c.sth * c.cphi + c.spsi * c.sphi,
      c.spsi * c.cth, c.spsi * c.sth * c.sphi + c.cpsi * c.cphi, c.spsi * c.sth * c.cphi - c.cpsi * c.sphi,
      -c.sth, c.cth * c.sphi, c.cth * c.cphi;
  return R;
}

// W(eta) of eta_dot = W(eta) w_B (Sec. 2.1.2); singular at theta = +-pi/2, W(0) = I.
inline Matrix3 EulerRateMatrix(const EulerTrig& c) {
  const double tth = c.sth / c.cth;
  Matrix3 W;
  W << 1.0, c.sphi * tth, c.cphi * tth,
       0.0, c.cphi, -c.sphi,
       0.0, c.sphi / c.cth, c.cphi / c.cth;
  return W;
}

// eta_dot = W(eta) w_B without forming W.
inline Vector3 EulerRates(const EulerTrig& c, const Vector3& w_B) {
  const double tth = c.sth / c.cth;
  const double a = c.sphi * w_B.y() + c.cphi * w_B.z();
  return {w_B.x() + tth * a, c.cphi * w_B.y() - c.sphi * w_B.z(), a / c.cth};
}

// sat(U) of Sec. 2.1.8.
inline Vector4 SaturateInputs(const QuadrotorParams& p, const Vector4& u) {
  return {Clamp(u[0], 0.0, p.u1_max), Clamp(u[1], -p.u23_max, p.u23_max), Clamp(u[2], -p.u23_max, p.u23_max),
          Clamp(u[3], -p.u4_max, p.u4_max)};
}

// Gamma^-1 U: squared rotor speeds [rad^2/s^2] of the allocation of Sec. 2.1.5 (may be negative for
// infeasible U; the plant clips at 0 before the square root).
inline Vector4 RotorSpeedsSquared(const QuadrotorParams& p, const Vector4& u) {
  const double a = 0.5 * (u[0] / p.thrust_coefficient + u[3] / p.drag_coefficient);  // w1 + w3
  const double b = 0.5 * (u[0] / p.thrust_coefficient - u[3] / p.drag_coefficient);  // w2 + w4
  return {0.5 * (a + u[2] / p.thrust_coefficient), 0.5 * (b + u[1] / p.thrust_coefficient),
          0.5 * (a - u[2] / p.thrust_coefficient), 0.5 * (b - u[1] / p.thrust_coefficient)};
}

// Gamma U-map: virtual inputs from squared rotor speeds (the forward allocation, for tests and users).
inline Vector4 InputsFromRotorSpeedsSquared(const QuadrotorParams& p, const Vector4& w) {
  const double b = p.thrust_coefficient, d = p.drag_coefficient;
  return {b * (w[0] + w[1] + w[2] + w[3]), b * (w[1] - w[3]), b * (w[0] - w[2]), d * (w[0] - w[1] + w[2] - w[3])};
}

// Omega_r = Omega1 - Omega2 + Omega3 - Omega4 [rad/s] for applied inputs u_sat.
inline double ResidualRotorSpeed(const QuadrotorParams& p, const Vector4& u_sat) {
  const Vector4 w = RotorSpeedsSquared(p, u_sat);
  return std::sqrt(std::max(0.0, w[0])) - std::sqrt(std::max(0.0, w[1])) + std::sqrt(std::max(0.0, w[2])) -
         std::sqrt(std::max(0.0, w[3]));
}

// Body angular acceleration from Euler's equation (Sec. 2.1.4):
// J w_dot + w x (J w + h_r) = tau_c - K_r w + tau_B, tau_c = [l U2, l U3, U4].
inline Vector3 AngularAcceleration(const QuadrotorParams& p, const Vector3& w_B, const Vector4& u_sat,
                                   const Vector3& tau_B) {
  const double omega_r = ResidualRotorSpeed(p, u_sat);
  const Vector3 h = p.inertia.cwiseProduct(w_B) + Vector3(0.0, 0.0, p.rotor_inertia * omega_r);
  const Vector3 tau_c(p.arm_length * u_sat[1], p.arm_length * u_sat[2], u_sat[3]);
  return (tau_c - p.rotational_damping.cwiseProduct(w_B) + tau_B - w_B.cross(h)).cwiseQuotient(p.inertia);
}

// Full 12-state derivative (Secs. 2.1.3-2.1.6). u_sat: applied inputs (already saturated); F_B [N]: disturbance
// force in the body frame (enters as R_BI F_B); tau_B [N m]: disturbance moment in the body frame.
inline void RigidBodyDerivative(const QuadrotorParams& p, const PlantState& x, const EulerTrig& c,
                                const Vector4& u_sat, const Vector3& F_B, const Vector3& tau_B, PlantState* dx) {
  const Matrix3 R = RotationBodyToInertial(c);
  const Vector3 v = x.segment<3>(kVx);
  const Vector3 w_B = x.segment<3>(kP);
  // m r_ddot = m g e3 - U1 R e3 - K_t r_dot + R F_B.
  const Vector3 accel = Vector3(0.0, 0.0, p.gravity) +
                        (R * F_B - u_sat[0] * R.col(2) - p.translational_damping.cwiseProduct(v)) / p.mass;
  dx->segment<3>(kX) = v;
  dx->segment<3>(kVx) = accel;
  dx->segment<3>(kPhi) = EulerRates(c, w_B);
  dx->segment<3>(kP) = AngularAcceleration(p, w_B, u_sat, tau_B);
}

// Attitude-only derivative of D3 (Sec. 2.8.1): x_A = [eta, w_B], U1 fixed by the caller (u_sat[0] = m g).
inline void AttitudeDerivative(const QuadrotorParams& p, const AttitudeState& x, const EulerTrig& c,
                               const Vector4& u_sat, const Vector3& tau_B, AttitudeState* dx) {
  const Vector3 w_B = x.segment<3>(3);
  dx->segment<3>(0) = EulerRates(c, w_B);
  dx->segment<3>(3) = AngularAcceleration(p, w_B, u_sat, tau_B);
}

}  // namespace qtune::model
