// A qtune plug-in, built against the installed package (CMakeLists.txt here) and loaded by the CLI:
//   qtune evaluate --plugin ./pd_plugin.so --params pd-example.json --scenario s1
// It adds one of each kind a plug-in can add:
//   - a controller "pd": the cascade's outer PID with a PD attitude law (no integral; the derivative on the
//   body
//     rates), u = -kp e_eta - kd w_B per axis, in the same units as the shipped PID's inner gains;
//   - an optimizer "random-search": uniform samples in the box from the run's seed, a baseline any optimizer
//     should beat;
//   - a reported metric "effort_rate" on step scenarios: the control effort E_u per second of horizon [N^2],
//   so an
//     objective file can weigh it ({"metric": "effort_rate", "weight": ...}).
#include <fmt/format.h>

#include <cstdint>
#include <memory>
#include <random>
#include <span>

#include "qtune/control/inner_laws.h"
#include "qtune/core/error.h"
#include "qtune/core/plugin.h"
#include "qtune/opt/solver.h"
#include "qtune/sim/controller_plugin.h"
#include "qtune/sim/metric_table.h"
#include "qtune/solvers/registry.h"

namespace {

// The attitude law: kStates and a const, allocation-free Control returning [U2, U3, U4] before saturation
// (docs/controllers.md, "Adding a controller").
struct PdLaw {
  static constexpr int kStates = 0;
  double kp, kd;
  Eigen::Vector3d Control(const Eigen::Vector3d& eta_ref, const Eigen::Vector3d& eta,
                          const Eigen::Vector3d& w_B, const Eigen::Vector3d& /*eta_dot*/,
                          const double* /*xc*/, double* /*dxc*/) const {
    return -kp * qtune::control::AttitudeError(eta, eta_ref) - kd * w_B;
  }
};

struct PdTraits {
  using Law = PdLaw;
  static qtune::sim::ControllerInfo Info() {
    qtune::sim::ControllerInfo info;
    info.name = "pd";
    info.family = "pid-pd";
    info.description = "PD attitude law (a plug-in example: examples/pd_plugin)";
    // The outer gains first, with Table 3's bounds; then the law's own.
    info.parameters = {{"kp_o", 2.0, 40.0, false, "1/s^2", "outer proportional gain"},
                       {"ki_o", 0.1, 20.0, true, "1/s^3", "outer integral gain"},
                       {"kd_o", 0.5, 20.0, true, "1/s", "outer derivative gain"},
                       {"kp", 0.5, 12.0, false, "N/rad", "attitude proportional gain"},
                       {"kd", 0.05, 6.0, false, "N s/rad", "body-rate damping gain"}};
    info.paper_budget = 600;
    return info;
  }
  // The outer loop's gains and its derivative filter (N_f = 100 1/s, as the LQR, H-infinity and SMC
  // configurations).
  static qtune::control::OuterLoopGains OuterGains(std::span<const double> v) {
    return {v[0], v[1], v[2], 100.0};
  }
  static std::optional<Law> MakeLaw(const qtune::model::QuadrotorParams&, std::span<const double> v,
                                    qtune::sim::SynthesisInfo*) {
    return Law{v[3], v[4]};
  }
};

class RandomSearch : public qtune::opt::Solver {
 public:
  std::string Name() const override { return "random-search"; }

 private:
  void DoSolve(qtune::opt::Evaluator& evaluator, const qtune::opt::SolveOptions& options,
               qtune::opt::SolveResult* result) const override {
    std::mt19937_64 rng(options.seed);
    const qtune::opt::Bounds& box = evaluator.bounds();
    std::vector<qtune::opt::Vector> batch;
    long iteration = 0;
    while (!evaluator.Exhausted()) {
      // One batch of `population` points per iteration, evaluated in parallel; drawn on this thread only, so
      // the results do not depend on the thread count.
      batch.assign(static_cast<std::size_t>(std::min<long>(options.population, evaluator.remaining())),
                   qtune::opt::Vector(box.size()));
      for (qtune::opt::Vector& x : batch)
        for (int i = 0; i < box.size(); ++i)
          x[i] = std::uniform_real_distribution<double>(box.lower[i], box.upper[i])(rng);
      evaluator.EvaluateBatch(batch);
      evaluator.ReportIteration(++iteration, "random-search batch");
    }
    result->iterations = iteration;
  }
};

void RegisterPdPlugin() {
  qtune::sim::RegisterController(std::make_unique<qtune::sim::CascadeController<PdTraits>>());
  qtune::solvers::OptimizerDescriptor random_search;
  random_search.name = "random-search";
  random_search.description =
      "uniform random samples in the box, population-sized batches (a plug-in example)";
  random_search.make = [] { return std::make_unique<RandomSearch>(); };
  qtune::solvers::RegisterOptimizer(std::move(random_search));
  qtune::sim::ReportedMetric effort_rate;
  effort_rate.path = "effort_rate";
  effort_rate.unit = "N^2";
  effort_rate.kind = qtune::sim::MetricsKind::kStep;
  effort_rate.step = [](const qtune::sim::StepEvaluation& e) -> std::optional<double> {
    if (!(e.sim.t_end > 0.0)) return std::nullopt;
    return e.effort / e.sim.t_end;
  };
  qtune::sim::RegisterReportedMetric(std::move(effort_rate));
}

}  // namespace

QTUNE_PLUGIN(RegisterPdPlugin)
