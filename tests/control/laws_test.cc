// Known answers for the outer loop and the inner PID, SMC, state-feedback and SO(3) laws (Sec. 2.4; docs/model.md
// section 2; docs/controllers.md).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "qtune/control/inner_laws.h"
#include "qtune/control/outer_loop.h"
#include "qtune/control/geometric_law.h"
#include "qtune/core/error.h"
#include "qtune/model/quadrotor.h"

namespace qtune::control {
namespace {

using Eigen::Vector3d;

TEST(OuterLoop, MappingWithoutYawReducesToRinaldi) {
  // psi_d = 0: phi_ref = a_y / g, theta_ref = -a_x / g (Sec. 2.4.1), U1 = m (g - a_z).
  const OuterLoop outer({1.0, 0.0, 0.0, 100.0}, OuterLoopLimits{}, 0.6, 9.81);
  double xc[6] = {0}, dxc[6];
  const auto cmd = outer.Evaluate({Vector3d(0.5, -0.3, 0.2), 0.0}, Vector3d::Zero(), Vector3d::Zero(), xc, dxc);
  EXPECT_NEAR(cmd.eta_ref[0], -0.3 / 9.81, 1e-15);
  EXPECT_NEAR(cmd.eta_ref[1], -0.5 / 9.81, 1e-15);
  EXPECT_NEAR(cmd.thrust, 0.6 * (9.81 - 0.2), 1e-13);
  EXPECT_EQ(cmd.eta_ref[2], 0.0);
}

TEST(OuterLoop, YawCompensationRotatesTheCommand) {
  // The commanded tilt, rotated by psi_d, must produce the commanded horizontal acceleration to first order:
  // X'' = -g (theta cos psi + phi sin psi), Y'' = -g (theta sin psi - phi cos psi) (Sec. 2.6.2 with yaw).
  const double psi = 0.4;
  const OuterLoop outer({1.0, 0.0, 0.0, 100.0}, OuterLoopLimits{}, 0.6, 9.81);
  double xc[6] = {0}, dxc[6];
  const Vector3d a(0.7, -0.4, 0.0);
  const auto cmd = outer.Evaluate({a, psi}, Vector3d::Zero(), Vector3d::Zero(), xc, dxc);
  const double phi = cmd.eta_ref[0], theta = cmd.eta_ref[1];
  EXPECT_NEAR(-9.81 * (theta * std::cos(psi) + phi * std::sin(psi)), a[0], 1e-13);
  EXPECT_NEAR(-9.81 * (theta * std::sin(psi) - phi * std::cos(psi)), a[1], 1e-13);
  EXPECT_EQ(cmd.eta_ref[2], psi);
}

TEST(OuterLoop, LimitsAndStates) {
  const OuterLoop outer({100.0, 2.0, 3.0, 50.0}, OuterLoopLimits{}, 0.6, 9.81);
  double xc[6] = {0.1, 0.2, 0.3, -0.5, 0.4, 0.1}, dxc[6];
  const Vector3d v(1.0, -2.0, 0.5);
  const auto cmd = outer.Evaluate({Vector3d(10, 10, -10), 0.0}, Vector3d::Zero(), v, xc, dxc);
  // a_c clipped to [10, 10, 7]: x and y saturate at +10, z at -7 -> U1 = m (g + 7).
  EXPECT_NEAR(cmd.eta_ref[0], std::min(10.0 / 9.81, 25.0 * M_PI / 180), 1e-15);
  EXPECT_NEAR(cmd.eta_ref[1], -std::min(10.0 / 9.81, 25.0 * M_PI / 180), 1e-15);
  EXPECT_NEAR(cmd.thrust, 0.6 * (9.81 + 7.0), 1e-12);
  // I' = e, v_f' = N_f (-v - v_f).
  EXPECT_EQ(dxc[0], 10.0);
  EXPECT_EQ(dxc[2], -10.0);
  EXPECT_NEAR(dxc[3], 50.0 * (-1.0 + 0.5), 1e-12);
  EXPECT_NEAR(dxc[4], 50.0 * (2.0 - 0.4), 1e-12);
  // Thrust is clipped to [0, thrust_max] (large upward command -> a_z = +7 -> U1 = m (g - 7) > 0 stays).
  const auto down = outer.Evaluate({Vector3d(0, 0, 10), 0.0}, Vector3d::Zero(), Vector3d::Zero(), xc, dxc);
  EXPECT_NEAR(down.thrust, 0.6 * (9.81 - 7.0), 1e-12);
}

TEST(PidLaw, OutputAndStateDerivatives) {
  const PidAttitudeLaw law({2.0, 0.5, 0.3, 20.0});
  const double xc[6] = {0.1, -0.2, 0.05, 0.4, -0.1, 0.2};
  double dxc[6];
  const Vector3d eta(0.1, -0.05, 3.0), ref(0.05, 0.0, -3.0), eta_dot(0.2, 0.3, -0.4);
  const Vector3d u = law.Control(ref, eta, Vector3d::Zero(), eta_dot, xc, dxc);
  const double e_psi = 6.0 - 2 * M_PI;  // wrapped 3 - (-3) = 6 rad -> 6 - 2 pi
  EXPECT_NEAR(dxc[2], e_psi, 1e-15);
  EXPECT_NEAR(u[0], -2.0 * 0.05 - 0.5 * 0.1 - 0.3 * 0.4, 1e-15);
  EXPECT_NEAR(u[2], -2.0 * e_psi - 0.5 * 0.05 - 0.3 * 0.2, 1e-14);
  EXPECT_NEAR(dxc[3], 20.0 * (0.2 - 0.4), 1e-14);
}

TEST(SmcLaw, ReachingLawOfEq91) {
  // With the exact rotational dynamics (no gyro term, no saturation, no disturbance) and a constant reference,
  // s' = -K sat_eps(s) (Eq. 91) when eta_dot = w (near hover: W = I).
  model::QuadrotorParams p;
  p.rotor_inertia = 0.0;
  p.u23_max = p.u4_max = 1e9;
  const SmcGains g{30.0, 200.0, 0.05};
  const SmcAttitudeLaw law(g, p);
  const Vector3d eta(0.0, 0.0, 0.0), ref(0.02, -0.01, 0.03), w(0.3, -0.2, 0.1);
  const Vector3d u = law.Control(ref, eta, w, w, nullptr, nullptr);
  const Vector3d w_dot = model::AngularAcceleration(p, w, Eigen::Vector4d(p.HoverThrust(), u[0], u[1], u[2]),
                                                    Vector3d::Zero());
  const Vector3d s = g.beta * (ref - eta) - w;
  // s' = beta e_s' - w' with e_s' = -eta_dot = -w.
  const Vector3d s_dot = -g.beta * w - w_dot;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(s_dot[i], -g.k * s[i] / std::sqrt(s[i] * s[i] + g.eps), 1e-9);
}

TEST(StateFeedbackLaw, IsMinusKx) {
  Eigen::Matrix<double, 3, 6> K = Eigen::Matrix<double, 3, 6>::Zero();
  K(0, 0) = 2.0;
  K(1, 4) = -1.0;
  K(2, 2) = 3.0;
  const StateFeedbackAttitudeLaw law(K);
  const Vector3d u = law.Control(Vector3d(0.0, 0.0, 0.1), Vector3d(0.2, 0.0, 0.0), Vector3d(0.0, 0.5, 0.0),
                                 Vector3d::Zero(), nullptr, nullptr);
  EXPECT_NEAR(u[0], -0.4, 1e-15);
  EXPECT_NEAR(u[1], 0.5, 1e-15);
  EXPECT_NEAR(u[2], 0.3, 1e-15);
}

// Geometric SO(3) law (qtune/control/geometric_law.h), against closed forms.
TEST(GeometricLaw, ErrorOfARotationAboutOneAxisIsSinOfItsAngle) {
  // R_d = I, R = rotation by a about body z (yaw): R_d^T R - R^T R_d = 2 sin(a) [e3]x, so e_R = sin(a) e3.
  for (double a : {0.1, 1.0, 2.5, 3.0}) {
    const Vector3d e = So3AttitudeError(Vector3d(0.0, 0.0, a), Vector3d::Zero());
    EXPECT_NEAR(e[0], 0.0, 1e-15);
    EXPECT_NEAR(e[1], 0.0, 1e-15);
    EXPECT_NEAR(e[2], std::sin(a), 1e-15) << a;
    // Roll about x and pitch about y, from a zero reference, the same.
    EXPECT_NEAR(So3AttitudeError(Vector3d(a, 0.0, 0.0), Vector3d::Zero())[0], std::sin(a), 1e-15);
    EXPECT_NEAR(So3AttitudeError(Vector3d(0.0, a * 0.5, 0.0), Vector3d::Zero())[1], std::sin(a * 0.5), 1e-15);
  }
  // No wrap-around: a yaw error of 350 deg is one of -10 deg.
  const Vector3d e = So3AttitudeError(Vector3d(0.0, 0.0, 350.0 * kDegToRad), Vector3d::Zero());
  EXPECT_NEAR(e[2], std::sin(-10.0 * kDegToRad), 1e-14);
  // Equal attitudes: no error, whatever the reference's yaw.
  EXPECT_NEAR(So3AttitudeError(Vector3d(0.2, -0.1, 2.0), Vector3d(0.2, -0.1, 2.0)).norm(), 0.0, 1e-15);
}

TEST(GeometricLaw, SmallAnglesAreAJScaledPdWithGyroscopicCompensation) {
  const model::QuadrotorParams p;
  const GeometricGains g{400.0, 32.0, 64.0, 16.0};
  const GeometricAttitudeLaw law(g, p);
  // At hover with small errors e_R ~ eta - eta_ref: U2 = Ix (-kr e_phi - kw p) / l, and so on.
  const Vector3d eta(1e-6, -2e-6, 3e-6), w(0.0, 0.0, 0.0);
  const Vector3d u = law.Control(Vector3d::Zero(), eta, w, Vector3d::Zero(), nullptr, nullptr);
  // (second-order terms of e_R are products of two angles: relative 1e-5 here)
  EXPECT_NEAR(u[0], p.inertia[0] * (-400.0 * 1e-6) / p.arm_length, 1e-5 * 1.04e-5);
  EXPECT_NEAR(u[1], p.inertia[1] * (-400.0 * -2e-6) / p.arm_length, 1e-5 * 2.08e-5);
  EXPECT_NEAR(u[2], p.inertia[2] * (-64.0 * 3e-6), 1e-5 * 1.8e-6);
  // At the reference attitude the moment is the rate feedback plus w x J w.
  const Vector3d w2(0.3, -0.2, 0.5);
  const Vector3d u2 = law.Control(Vector3d(0.1, 0.0, 1.0), Vector3d(0.1, 0.0, 1.0), w2, Vector3d::Zero(), nullptr,
                                  nullptr);
  const Vector3d tau = p.inertia.cwiseProduct(-Vector3d(32.0, 32.0, 16.0).cwiseProduct(w2)) +
                       w2.cross(p.inertia.cwiseProduct(w2));
  EXPECT_NEAR(u2[0], tau[0] / p.arm_length, 1e-14);
  EXPECT_NEAR(u2[1], tau[1] / p.arm_length, 1e-14);
  EXPECT_NEAR(u2[2], tau[2], 1e-14);
  EXPECT_THROW((GeometricGains{0.0, 1.0, 1.0, 1.0}.Validate()), qtune::InvalidInput);
}

// The loops hand a law the trigonometry they have computed (inner_laws.h, LoopTrig); the result must be the plain
// form's to the bit, on random attitudes, references and rates, for the law that takes it and for one that does
// not (ControlWith falls back to the plain form); the outer loop's two forms likewise.
TEST(LoopTrig, TheLoopsFormsEqualThePlainFormsToTheBit) {
  const model::QuadrotorParams p;
  const GeometricAttitudeLaw so3(GeometricGains{400.0, 32.0, 64.0, 16.0}, p);
  const PidAttitudeLaw pid(PidGains{3.0, 0.5, 0.2, 100.0});
  const OuterLoop outer({1.2, 0.3, 0.8, 50.0}, OuterLoopLimits{}, 0.6, 9.81);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), small(-0.5, 0.5);
  for (int k = 0; k < 200; ++k) {
    const Vector3d eta(small(rng), small(rng), angle(rng)), eta_ref(small(rng), small(rng), angle(rng));
    const Vector3d w(angle(rng), angle(rng), angle(rng)), eta_dot(angle(rng), angle(rng), angle(rng));
    const model::EulerTrig trig(eta[0], eta[1], eta[2]);
    const LoopTrig loop{trig, std::cos(eta_ref[2]), std::sin(eta_ref[2])};
    const Vector3d a = so3.Control(eta_ref, eta, w, eta_dot, nullptr, nullptr);
    const Vector3d b = ControlWith(so3, loop, eta_ref, eta, w, eta_dot, nullptr, nullptr);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(b[i]));
    double xc[6] = {0.1, -0.2, 0.3, small(rng), small(rng), small(rng)}, d1[6], d2[6];
    const Vector3d c = pid.Control(eta_ref, eta, w, eta_dot, xc, d1);
    const Vector3d d = ControlWith(pid, loop, eta_ref, eta, w, eta_dot, xc, d2);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(std::bit_cast<std::uint64_t>(c[i]), std::bit_cast<std::uint64_t>(d[i]));
    const model::ReferenceSample ref{Vector3d(angle(rng), angle(rng), angle(rng)), eta_ref[2]};
    const auto e = outer.Evaluate(ref, eta, w, xc, d1);
    const auto f = outer.Evaluate(ref, loop.cos_yaw_ref, loop.sin_yaw_ref, eta, w, xc, d2);
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(std::bit_cast<std::uint64_t>(e.eta_ref[i]), std::bit_cast<std::uint64_t>(f.eta_ref[i]));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(e.thrust), std::bit_cast<std::uint64_t>(f.thrust));
  }
}

}  // namespace
}  // namespace qtune::control
