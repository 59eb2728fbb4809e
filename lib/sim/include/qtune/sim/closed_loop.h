// Closed loops: the right-hand sides qtune integrates. A closed loop is the plant, its controllers and the
// scenario's exogenous signals (reference, wind) in one ODE y' = f(t, y), handed to ode::Integrate by
// sim::Simulate (qtune/sim/trajectory.h). Two kinds, as in the paper ("Quadrotor controller tuning as
// black-box optimization"):
//   - CascadeLoop: the cascade of Fig. 3 on the 12-state Newton-Euler plant (Sec. 2.1; S1, D1, D2): the
//   filtered
//     PID position loop (Sec. 2.3, control::OuterLoop) turns the reference into an attitude command and the
//     collective thrust, the inner law (Sec. 2.4) turns the attitude command into the three moments, and the
//     plant receives the saturated inputs sat(U) (Sec. 2.1.5);
//   - AttitudeLoop: an inner law alone on the attitude-only plant of the D3 sweep (Sec. 2.8.1): attitude
//   command
//     0, U1 = m g, the disturbance acting only through its moment.
//
// State layout (all controller states start at 0, Table 4; InitialState() is the zero vector):
//   CascadeLoop   y = [plant (12): r_I [m], v_I [m/s], eta = (phi, theta, psi) [rad], w_B [rad/s]
//                      | outer loop (control::OuterLoop::kStates = 6): the position PID's integrals and
//                      filter
//                        states, x, y, z
//                      | inner law (InnerLaw::kStates, 0 to 6)]
//   AttitudeLoop  y = [eta (3) [rad], w_B (3) [rad/s] | inner law (InnerLaw::kStates)]
// Frames: inertial North-East-Down, body forward-starboard-down, ZYX Euler angles (qtune/model/quadrotor.h).
// Time t is in seconds from the start of the scenario.
//
// The wind (model::WindWindow) is a constant body-frame force F_bar [N] applied at r_cp [m] from the centre
// of mass, switched on and off by the smooth gate of Sec. 2.2.1; its moment is r_cp x F_bar (docs/model.md
// section 3). A CascadeLoop with an inactive window (S1, D2) skips it, to the bit the same as a zero force.
//
// Templates over the inner law (the concepts of qtune/control/inner_laws.h) with fixed-size Eigen state: the
// right-hand side inlines into one function and allocates nothing. The objects are immutable after
// construction (they copy what they are given) and safe to share between threads; Evaluate is a pure function
// of (t, y). Evaluate's LoopOutputs, when given, receives the signals a sample records besides the state (the
// applied inputs, the attitude command, the reference), for the metrics. Nothing here throws or checks its
// inputs: the parameter set and the scenario were validated when built (sim::ParameterSet,
// sim::Scenario::Validate); a non-finite state propagates into dy, and the integrator reports it
// (ode::Status::kNonFinite).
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

// What a sample records besides the state (Evaluate's optional output).
struct LoopOutputs {
  Eigen::Vector4d u_applied = Eigen::Vector4d::Zero();  // sat(U)
  Eigen::Vector3d eta_ref = Eigen::Vector3d::Zero();    // inner-loop attitude command [rad]
  model::ReferenceSample ref{Eigen::Vector3d::Zero(), 0.0};
};

// The cascade of Fig. 3 on the full plant. `plant` (Table 2), `outer` (its gains, Table 3), `inner` (the law
// with its gains, or synthesized gains for LQR and H-infinity), `reference` (the step of S1/D1 or the helix
// of D2, Sec. 2.2) and `wind` (D1's gust; inactive for S1 and D2) are copied.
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

  // dy = f(t, y): the form ode::Integrate calls. `dy` must not alias `y`.
  void operator()(double t, const State& y, State& dy) const { Evaluate(t, y, dy, nullptr); }

  // dy = f(t, y), and the recorded signals into *out when out is not null.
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

// D3 (Sec. 2.8.1): eta_ref = 0, U1 = m g (sat(U) still applies to the moments), the disturbance acts only
// through its moment r_cp x F_B(t). `plant`, `inner` and `wind` are copied; the LoopOutputs reference is 0.
template <class InnerLaw>
class AttitudeLoop {
 public:
  static constexpr int kInnerOffset = 6;
  static constexpr int kStates = 6 + InnerLaw::kStates;
  using State = Eigen::Matrix<double, kStates, 1>;

  AttitudeLoop(const model::QuadrotorParams& plant, const InnerLaw& inner, const model::WindWindow& wind)
      : plant_(plant), inner_(inner), wind_(wind), moment_bar_(wind.r_cp.cross(wind.force_B)) {}

  // dy = f(t, y); `dy` must not alias `y`.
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

// Terminal events of D3 (Sec. 2.8.3): max(|phi|, |theta|) reaching the near-flip angle, or the roll-pitch
// rate magnitude sqrt(p^2 + q^2) reaching the numerical safety limit. The event functions of ode::Integrate's
// contract (qtune/ode/dormand_prince.h): g[k] < 0 while safe, a zero crossing upward ends the run. y is an
// AttitudeLoop state (eta at 0..2, w_B at 3..5). The limits are the scenario's "events" block
// (Scenario::event_excursion_deg, event_rate_rp; data/scenarios/d3.json: 80 deg and 60 rad/s, Table 5).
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
