// Writing a controller plug-in (docs/controllers.md "Adding a controller"). CascadeController<Traits> implements
// the Controller interface of qtune/sim/controller.h from a traits class, so a new law is its law class, a traits
// class and a registration line; the closed loops stay templates over the law, so its right-hand side inlines
// exactly as the shipped laws' do.
//
// Traits must provide:
//   using Law = ...;   // the inner law, with the shape of qtune/control/inner_laws.h:
//                      //   static constexpr int kStates; Eigen::Vector3d Control(eta_ref, eta, w_B, eta_dot, xc, dxc) const;
//   static ControllerInfo Info();
//   // The outer-loop gains of a valid parameter vector (the cascade's PID position loop, Sec. 2.4.1).
//   static control::OuterLoopGains OuterGains(std::span<const double> values);
//   // The law for a valid parameter vector; std::nullopt, with the status in *synthesis, if a synthesis step
//   // fails. Must not allocate unless it has a synthesis step.
//   static std::optional<Law> MakeLaw(const model::QuadrotorParams& plant, std::span<const double> values,
//                                     SynthesisInfo* synthesis);
// and may provide
//   static void ValidateMore(std::span<const double> values, std::string_view origin);  // throws InvalidInput
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string_view>

#include "qtune/control/outer_loop.h"
#include "qtune/sim/controller.h"
#include "qtune/sim/plant_samples.h"

namespace qtune::sim {

// The outer-loop limits of the cascade for a plant: Sec. 2.1.8's acceleration and tilt limits, U1 up to u1_max.
inline control::OuterLoopLimits CascadeOuterLimits(const model::QuadrotorParams& plant) {
  control::OuterLoopLimits limits;
  limits.thrust_max = plant.u1_max;
  return limits;
}

template <class Traits>
class CascadeController final : public Controller {
 public:
  using Law = typename Traits::Law;
  CascadeController() : info_(Traits::Info()) {}
  const ControllerInfo& Info() const override { return info_; }

  std::optional<SimulationInfo> SimulateCascade(const model::QuadrotorParams& plant, std::span<const double> values,
                                                const Scenario& scenario, Trajectory* trajectory,
                                                SynthesisInfo* synthesis) const override {
    return OnCascade(plant, values, scenario, synthesis, [&](const auto& loop) {
      return Simulate(loop, scenario.horizon, scenario.integrator, scenario.sample_spacing, trajectory);
    });
  }

  std::optional<SimulationInfo> SimulateCascadeSamples(const model::QuadrotorParams& plant,
                                                       std::span<const double> values, const Scenario& scenario,
                                                       PlantSampleObserver& observer,
                                                       SynthesisInfo* synthesis) const override {
    return OnCascade(plant, values, scenario, synthesis, [&](const auto& loop) {
      return SimulatePlantSamples(loop, scenario.horizon, scenario.integrator, scenario.sample_spacing,
                                  observer);
    });
  }

  std::unique_ptr<const PreparedAttitudeLaw> PrepareAttitude(const model::QuadrotorParams& plant,
                                                             std::span<const double> values,
                                                             SynthesisInfo* synthesis) const override {
    Validate(values, "parameter set");
    std::optional<Law> law = Traits::MakeLaw(plant, values, synthesis);
    if (!law) return nullptr;
    return std::make_unique<const Prepared>(std::move(*law));
  }

  // Traits::AnalyzeAtHover(plant, values) when the traits define it (a law with a synthesis step or a linear
  // check), else empty.
  HoverAnalysis AnalyzeAtHover(const model::QuadrotorParams& plant,
                               std::span<const double> values) const override {
    Validate(values, "parameter set");
    if constexpr (requires { Traits::AnalyzeAtHover(plant, values); })
      return Traits::AnalyzeAtHover(plant, values);
    return {};
  }

 protected:
  void ValidateMore(std::span<const double> values, std::string_view origin) const override {
    if constexpr (requires { Traits::ValidateMore(values, origin); }) Traits::ValidateMore(values, origin);
  }

 private:
  // Validates the values, builds the law (its synthesis into *synthesis) and the cascade, and runs `run` on it;
  // nullopt if the synthesis failed.
  template <class Run>
  std::optional<SimulationInfo> OnCascade(const model::QuadrotorParams& plant, std::span<const double> values,
                                          const Scenario& scenario, SynthesisInfo* synthesis, Run&& run) const {
    Validate(values, "parameter set");
    const std::optional<Law> law = Traits::MakeLaw(plant, values, synthesis);
    if (!law) return std::nullopt;
    const control::OuterLoop outer(Traits::OuterGains(values), CascadeOuterLimits(plant), plant.mass, plant.gravity);
    const CascadeLoop<Law> loop(plant, outer, *law, scenario.reference, scenario.wind);
    return run(loop);
  }

  class Prepared final : public PreparedAttitudeLaw {
   public:
    explicit Prepared(Law law) : law_(std::move(law)) {}
    SimulationInfo Simulate(const model::QuadrotorParams& plant, const model::WindWindow& wind, double horizon,
                            const ode::Options& solver, double sample_spacing, Trajectory* trajectory,
                            const AttitudeSafetyEvents& events) const override {
      const AttitudeLoop<Law> loop(plant, law_, wind);
      return sim::Simulate(loop, horizon, solver, sample_spacing, trajectory, events);
    }

   private:
    Law law_;
  };
  ControllerInfo info_;
};

}  // namespace qtune::sim
