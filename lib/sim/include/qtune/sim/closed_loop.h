// Closed loops: the cascade of Fig. 3 on the 12-state plant (S1, D1, D2), and an inner law alone on the
// attitude-only plant of D3 (Sec. 2.8.1). Templates over the inner law (qtune/control/inner_laws.h), with
// fixed-size state, so the right-hand side inlines and allocates nothing.
//
// Cascade state y = [plant (12) | outer loop (6) | inner law (InnerLaw::kStates)];
// attitude state y = [eta (3), w_B (3) | inner law]. All controller states start at 0 (Table 4).
// The objects are immutable after construction and safe to share between threads.
#pragma once

#include <Eigen/Core>
#include <bit>
#include <cmath>
#include <cstdint>

#include "qtune/control/inner_laws.h"
#include "qtune/control/outer_loop.h"
#include "qtune/core/math.h"
#include "qtune/model/disturbance.h"
#include "qtune/model/quadrotor.h"
#include "qtune/model/reference.h"

namespace qtune::sim {

// What a sample records besides the state.
struct LoopOutputs {
  Eigen::Vector4d u_applied = Eigen::Vector4d::Zero();  // sat(U)
  Eigen::Vector3d eta_ref = Eigen::Vector3d::Zero();    // inner-loop attitude command [rad]
  model::ReferenceSample ref{Eigen::Vector3d::Zero(), 0.0};
};

template <class InnerLaw>
class CascadeLoop {
 public:
  static constexpr int kPlantStates = 12;
  static constexpr int kOuterOffset = 12;
  static constexpr int kInnerOffset = 12 + control::OuterLoop::kStates;
  static constexpr int kStates = kInnerOffset + InnerLaw::kStates;
  using State = Eigen::Matrix<double, kStates, 1>;

  CascadeLoop(const model::QuadrotorParams& plant, const control::OuterLoop& outer, const InnerLaw& inner,
              const model::Reference& reference, const model::WindWindow& wind)
      : plant_(plant), outer_(outer), inner_(inner), reference_(reference), wind_(wind),
        moment_bar_(wind.r_cp.cross(wind.force_B)) {
    // The reference yaw takes at most two values over a run (a step: 0, then yaw_final; the helix: helix_yaw),
    // so their cosines and sines are computed here rather than in every right-hand side.
    const bool step = reference.kind == model::Reference::Kind::kStep;
    yaw_[0] = YawTrig::Of(step ? 0.0 : reference.helix_yaw);
    yaw_[1] = YawTrig::Of(step ? reference.yaw_final : reference.helix_yaw);
  }

  void operator()(double t, const State& y, State& dy) const { Evaluate(t, y, dy, nullptr); }

  // flatten: everything this calls is inlined into it (outer loop, inner law, saturation, plant). GCC 12 had
  // stopped inlining the outer loop and the inner law once they took the loop's trigonometry, and the calls
  // cost a third of the right-hand side (bench/README.md "part 4"); inlining changes no result (no
  // contraction).
  [[gnu::flatten]] void Evaluate(double t, const State& y, State& dy, LoopOutputs* out) const {
    using model::PlantIndex;
    const model::ReferenceSample ref = reference_.At(t);
    const Eigen::Vector3d r = y.template segment<3>(model::kX);
    const Eigen::Vector3d v = y.template segment<3>(model::kVx);
    const Eigen::Vector3d eta = y.template segment<3>(model::kPhi);
    const Eigen::Vector3d w_B = y.template segment<3>(model::kP);
    const model::EulerTrig trig(eta[0], eta[1], eta[2]);
    const YawTrig yaw = YawTrigOf(ref.yaw);

    const control::AttitudeCommand cmd =
        outer_.Evaluate(ref, yaw.c, yaw.s, r, v, y.data() + kOuterOffset, dy.data() + kOuterOffset);
    const Eigen::Vector3d eta_dot = model::EulerRates(trig, w_B);
    const Eigen::Vector3d u_eta = control::ControlWith(inner_, control::LoopTrig{trig, yaw.c, yaw.s}, cmd.eta_ref,
                                                       eta, w_B, eta_dot, y.data() + kInnerOffset,
                                                       dy.data() + kInnerOffset);
    const Eigen::Vector4d u_sat =
        model::SaturateInputs(plant_, Eigen::Vector4d(cmd.thrust, u_eta[0], u_eta[1], u_eta[2]));

    Eigen::Vector3d force_B = Eigen::Vector3d::Zero(), moment_B = Eigen::Vector3d::Zero();
    if (wind_.Active()) {
      const double g = model::Gate(t, wind_.t_on, wind_.t_off, wind_.tau_g);
      force_B = g * wind_.force_B;
      moment_B = g * moment_bar_;
    }
    const model::PlantState x = y.template head<12>();
    model::PlantState dx;
    model::RigidBodyDerivative(plant_, x, trig, u_sat, force_B, moment_B, &dx);
    dy.template head<12>() = dx;
    if (out) {
      out->u_applied = u_sat;
      out->eta_ref = cmd.eta_ref;
      out->ref = ref;
    }
  }

  static State InitialState() { return State::Zero(); }

 private:
  struct YawTrig {
    double yaw, c, s;
    static YawTrig Of(double yaw) { return {yaw, std::cos(yaw), std::sin(yaw)}; }
  };
  // cos and sin of a reference yaw: the precomputed pair when the yaw is one of them to the bit (so -0.0 is not
  // taken for 0.0), else computed; the same doubles either way.
  YawTrig YawTrigOf(double yaw) const {
    for (const YawTrig& k : yaw_)
      if (std::bit_cast<std::uint64_t>(k.yaw) == std::bit_cast<std::uint64_t>(yaw)) return k;
    return YawTrig::Of(yaw);
  }

  model::QuadrotorParams plant_;
  control::OuterLoop outer_;
  InnerLaw inner_;
  model::Reference reference_;
  model::WindWindow wind_;
  Eigen::Vector3d moment_bar_;  // r_cp x F_bar
  YawTrig yaw_[2];
};

// D3: eta_ref = 0, U1 = m g, the disturbance acts only through its moment r_cp x F_B(t).
template <class InnerLaw>
class AttitudeLoop {
 public:
  static constexpr int kInnerOffset = 6;
  static constexpr int kStates = 6 + InnerLaw::kStates;
  using State = Eigen::Matrix<double, kStates, 1>;

  AttitudeLoop(const model::QuadrotorParams& plant, const InnerLaw& inner, const model::WindWindow& wind)
      : plant_(plant), inner_(inner), wind_(wind), moment_bar_(wind.r_cp.cross(wind.force_B)) {}

  void operator()(double t, const State& y, State& dy) const { Evaluate(t, y, dy, nullptr); }

  // flatten: as CascadeLoop::Evaluate.
  [[gnu::flatten]] void Evaluate(double t, const State& y, State& dy, LoopOutputs* out) const {
    const Eigen::Vector3d eta = y.template segment<3>(0);
    const Eigen::Vector3d w_B = y.template segment<3>(3);
    const model::EulerTrig trig(eta[0], eta[1], eta[2]);
    const Eigen::Vector3d eta_ref = Eigen::Vector3d::Zero();
    const Eigen::Vector3d eta_dot = model::EulerRates(trig, w_B);
    // eta_ref = 0: cos 0 = 1 and sin 0 = 0 exactly.
    const Eigen::Vector3d u_eta = control::ControlWith(inner_, control::LoopTrig{trig, 1.0, 0.0}, eta_ref, eta, w_B,
                                                       eta_dot, y.data() + kInnerOffset, dy.data() + kInnerOffset);
    const Eigen::Vector4d u_sat =
        model::SaturateInputs(plant_, Eigen::Vector4d(plant_.HoverThrust(), u_eta[0], u_eta[1], u_eta[2]));
    const Eigen::Vector3d moment_B = model::Gate(t, wind_.t_on, wind_.t_off, wind_.tau_g) * moment_bar_;
    dy.template segment<3>(0) = eta_dot;
    dy.template segment<3>(3) = model::AngularAcceleration(plant_, w_B, u_sat, moment_B);
    if (out) {
      out->u_applied = u_sat;
      out->eta_ref = eta_ref;
      out->ref = {Eigen::Vector3d::Zero(), 0.0};
    }
  }

  static State InitialState() { return State::Zero(); }

 private:
  model::QuadrotorParams plant_;
  InnerLaw inner_;
  model::WindWindow wind_;
  Eigen::Vector3d moment_bar_;
};

// Terminal events of D3 (Sec. 2.8.3): max(|phi|, |theta|) reaching the near-flip angle, or the roll-pitch rate
// magnitude sqrt(p^2 + q^2) reaching the numerical safety limit.
struct AttitudeSafetyEvents {
  static constexpr int kCount = 2;
  double excursion_limit = 80.0 * kDegToRad;  // [rad]
  double rate_limit = 60.0;                   // [rad/s]
  template <class Vec>
  void operator()(double, const Vec& y, double* g) const {
    g[0] = std::max(std::fabs(y[0]), std::fabs(y[1])) - excursion_limit;
    g[1] = std::sqrt(y[3] * y[3] + y[4] * y[4]) - rate_limit;
  }
};

}  // namespace qtune::sim
