// Inner attitude controllers as plug-ins (docs/controllers.md). Every configuration shares the cascade of
// Fig. 3 (the filtered PID position loop and the tilt/thrust mapping of Sec. 2.4.1) and differs only in its inner
// law; a Controller describes one such law completely: its name, its parameters with their tuning bounds and
// validity, its synthesis step if it has one, the law itself, and the parameter sets shipped for it. Everything
// else in qtune (evaluation, tuning families, parameter files, `list`, `reproduce`, studies) iterates over the
// registry below, so adding a controller touches only its own files, its data and one registration line
// (lib/sim/src/controllers/registry.cc), or, from outside the library, one RegisterController call.
//
// Thread safety: a Controller is immutable and its methods are const and reentrant. The registry may be read
// from any thread; RegisterController takes a lock and must not race with a running evaluation that looks a
// name up (register at start-up). Registered controllers live until the program exits, so the pointers in
// ParameterSet stay valid.
#pragma once

#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "qtune/control/attitude_synthesis.h"
#include "qtune/control/stability.h"
#include "qtune/model/disturbance.h"
#include "qtune/model/params.h"
#include "qtune/ode/dormand_prince.h"
#include "qtune/sim/closed_loop.h"
#include "qtune/sim/scenario.h"
#include "qtune/sim/trajectory.h"

namespace qtune::sim {

class PlantSampleObserver;  // qtune/sim/plant_samples.h

// One tunable parameter of a configuration.
struct ParameterSpec {
  std::string name;          // key in parameter files and decision-vector label, e.g. "kp_o"
  double lower = 0.0;        // tuning box (Table 3 for the paper's configurations)
  double upper = 0.0;
  bool may_be_zero = false;  // valid values are >= 0 if true (an integral or derivative gain), > 0 otherwise
  std::string unit;          // e.g. "1/s^2"; empty for a dimensionless weight
  std::string meaning;       // one line, for `qtune list`
};

struct ControllerInfo {
  std::string name;         // "pid": parameter files, --controller, study specs
  std::string family;       // "pid-pid": the tuning problem's name (outer law - inner law)
  std::string description;  // one line
  std::vector<ParameterSpec> parameters;  // in decision-vector order; the outer PID gains come first
  long paper_budget = 600;  // evaluations per tuning run (Sec. 2.5.3: 600, 300 for H-infinity)
  bool in_paper = false;    // one of the paper's four configurations (the families `qtune reproduce` tunes)
  std::vector<std::string> shipped_sets;  // parameter-set names under data/params, e.g. "pid-baseline"
};

// The synthesis step of a law that has one (LQR and H-infinity, qtune/control/attitude_synthesis.h). A failed
// synthesis is a status: the evaluation then simulates nothing.
struct SynthesisInfo {
  bool performed = false;  // false for laws without a synthesis step
  bool ok = true;
  std::string status = "ok";        // CareStatus / HinfStatus name, or the plug-in's own
  double gamma_opt = std::nan("");  // H-infinity only
  double gamma = std::nan("");
  double closed_loop_norm = std::nan("");
};

// What a law offers to the linear analysis of its inner loop on the hover attitude model (Sec. 2.6; `qtune
// synth NAME --params SET`): the state-feedback gain its synthesis step computes (LQR, H-infinity: status, K,
// residual, closed-loop poles, and gamma for H-infinity), and/or the Routh-Hurwitz check of its three
// channels (PID, Sec. 2.6.4). Empty: the law has neither (SMC, SO3).
struct HoverAnalysis {
  std::optional<control::AttitudeGain> gain;
  bool gain_has_gamma =
      false;  // the gain comes from a gamma iteration: gamma_opt, gamma, ||T_zw|| are reported
  std::optional<std::array<control::PidChannelStability, 3>> routh_hurwitz;
  bool empty() const { return !gain && !routh_hurwitz; }
};

// A law ready for the attitude-only plant of D3 (Sec. 2.8.1): synthesis done once, many simulations.
class PreparedAttitudeLaw {
 public:
  virtual ~PreparedAttitudeLaw() = default;
  // Simulates the law alone under `wind` (its force enters only through the moment r_cp x F), from the zero
  // state, with the D3 terminal events. Const: may be called concurrently with distinct trajectories.
  virtual SimulationInfo Simulate(const model::QuadrotorParams& plant, const model::WindWindow& wind,
                                  double horizon, const ode::Options& solver, double sample_spacing,
                                  Trajectory* trajectory, const AttitudeSafetyEvents& events) const = 0;
};

// The plug-in interface. Implement it directly, or (simpler, and the way the shipped laws are written) through
// the CascadeController template of qtune/sim/controller_plugin.h, which needs only the law and its data.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual const ControllerInfo& Info() const = 0;
  // Checks the parameter values: the count, finiteness, and each value's sign (ParameterSpec::may_be_zero), then
  // any relation the law needs between them (ValidateMore). Throws qtune::InvalidInput naming `origin` and the
  // parameter. Values outside the tuning box are valid (published baselines lie partly outside it).
  void Validate(std::span<const double> values, std::string_view origin) const;
  // The full cascade on `scenario` (S1, D1, D2: the 12-state plant): builds the law for `values` (validated
  // first; throws InvalidInput if they are not valid), runs its synthesis into *synthesis, and simulates into
  // `trajectory` (cleared first; not null). Returns nullopt, with nothing simulated, if the synthesis failed.
  // Allocates nothing beyond the trajectory's growth and the synthesis step's own work.
  virtual std::optional<SimulationInfo> SimulateCascade(const model::QuadrotorParams& plant,
                                                        std::span<const double> values, const Scenario& scenario,
                                                        Trajectory* trajectory, SynthesisInfo* synthesis) const = 0;
  // The same run with the plant states handed to `observer` at the sample times instead of recorded
  // (qtune/sim/plant_samples.h): the objective's path, which needs no trajectory and no controller outputs. The
  // default records a Trajectory with SimulateCascade and replays it (correct, not fast); CascadeController
  // overrides it with a run that stores nothing. Allocates nothing beyond the synthesis step's own work there.
  virtual std::optional<SimulationInfo> SimulateCascadeSamples(const model::QuadrotorParams& plant,
                                                               std::span<const double> values,
                                                               const Scenario& scenario,
                                                               PlantSampleObserver& observer,
                                                               SynthesisInfo* synthesis) const;
  // The law for the attitude-only plant (D3), synthesis included; nullptr (status in *synthesis) if the
  // synthesis failed. Validates `values` as SimulateCascade does.
  virtual std::unique_ptr<const PreparedAttitudeLaw> PrepareAttitude(const model::QuadrotorParams& plant,
                                                                     std::span<const double> values,
                                                                     SynthesisInfo* synthesis) const = 0;
  // The law's linear analysis at hover for `values` (validated first, as SimulateCascade does): what
  // `qtune synth` reports, so that it asks the law instead of comparing names. The default is empty.
  virtual HoverAnalysis AnalyzeAtHover(const model::QuadrotorParams& plant,
                                       std::span<const double> values) const;

 protected:
  // Relations between parameters beyond each one's sign; the default has none.
  virtual void ValidateMore(std::span<const double> values, std::string_view origin) const;
};

// The registry. Names are unique; order is registration order (the paper's four first, in the paper's order).
// Throws qtune::InvalidInput("unknown controller 'x' (expected pid, lqr, hinf, smc or so3)").
const Controller& FindController(std::string_view name);
const Controller* LookupController(std::string_view name);  // nullptr if unknown
std::vector<const Controller*> Controllers();
std::vector<std::string> ControllerNames();
// Adds a controller (the C++ API's plug-in point). Throws qtune::InvalidInput if the name or family is taken or
// the info is incomplete (empty name, no parameters, an empty or inverted bound).
const Controller& RegisterController(std::unique_ptr<Controller> controller);

// A named parameter vector of one controller (docs/model.md "Parameter files"): the values in
// Info().parameters order, which is also the order of the tuning problem's decision vector.
struct ParameterSet {
  const Controller* controller = nullptr;  // a registered controller; never null in a set made by the functions below
  std::vector<double> values;
  std::string name;    // e.g. "pid-pso" or the file it came from
  std::string source;  // provenance note, free text

  // Throws qtune::InvalidInput for a set without a controller.
  const Controller& Of() const;
  std::string_view controller_name() const { return Of().Info().name; }
  double Get(std::string_view parameter) const;  // throws qtune::InvalidInput for an unknown name
};

// Builds a set from (name, value) pairs: every parameter of the controller exactly once, no unknown name, every
// value valid (Controller::Validate). Throws qtune::InvalidInput naming the offending parameter and `origin`.
ParameterSet MakeParameterSet(const Controller& controller, std::span<const std::pair<std::string, double>> values,
                              std::string_view origin);
// The parameter names of a controller, in order.
std::vector<std::string> ParameterNames(const Controller& controller);

}  // namespace qtune::sim
