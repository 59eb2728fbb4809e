#include "qtune/solvers/pso.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>
#include <vector>

#include "population.h"
#include "qtune/core/error.h"
#include "random.h"

namespace qtune::solvers {

using internal::Population;
using internal::Rng;

void PsoOptions::Validate() const {
  if (!std::isfinite(inertia) || inertia < 0.0)
    throw InvalidInput(fmt::format("pso inertia: must be finite and >= 0, got {}", inertia));
  if (!std::isfinite(cognitive) || cognitive < 0.0)
    throw InvalidInput(fmt::format("pso cognitive: must be finite and >= 0, got {}", cognitive));
  if (!std::isfinite(social) || social < 0.0)
    throw InvalidInput(fmt::format("pso social: must be finite and >= 0, got {}", social));
  if (!std::isfinite(initial_velocity_scale) || initial_velocity_scale < 0.0)
    throw InvalidInput(
        fmt::format("pso initial_velocity_scale: must be finite and >= 0, got {}", initial_velocity_scale));
  if (!std::isfinite(convergence_tolerance) || convergence_tolerance <= 0.0)
    throw InvalidInput(
        fmt::format("pso convergence_tolerance: must be finite and > 0, got {}", convergence_tolerance));
  if (patience < 1) throw InvalidInput(fmt::format("pso patience: must be >= 1, got {}", patience));
}

Pso::Pso(PsoOptions options) : options_(std::move(options)) { options_.Validate(); }

namespace {

// b_g = argmin_i J(b_i) (Sec. 2.5.5); ties go to the lowest index.
int GlobalBest(const std::vector<double>& best_cost) {
  int g = 0;
  for (int i = 1; i < static_cast<int>(best_cost.size()); ++i) {
    if (best_cost[i] < best_cost[g]) g = i;
  }
  return g;
}

}  // namespace

void Pso::DoSolve(opt::Evaluator& evaluator, const opt::SolveOptions& options,
                  opt::SolveResult* result) const {
  const opt::Bounds& box = evaluator.bounds();
  const int n = box.size();
  const double w = options_.inertia, c1 = options_.cognitive, c2 = options_.social;
  Rng rng(options.seed);
  internal::ConvergenceMonitor monitor(options_.convergence_tolerance, options_.patience);

  // Positions p_i and their costs, personal bests b_i with J(b_i), velocities v_i.
  Population swarm = internal::InitializePopulation(evaluator, options, options.population, rng);
  result->iterations = 0;
  if (swarm.size() == 0) return;  // the Evaluator was already exhausted (a shared budget)
  const int particles = swarm.size();
  std::vector<opt::Vector> position = std::move(swarm.x);
  std::vector<opt::Vector> best = position;
  std::vector<double> best_cost = std::move(swarm.cost);
  int g = GlobalBest(best_cost);
  long iteration = 0;
  auto report = [&] {
    evaluator.ReportIteration(iteration, "pso iteration");  // the swarm best is the run's best: the record has it
    result->iterations = iteration + 1;
  };
  report();

  const opt::Vector range = box.upper - box.lower;
  std::vector<opt::Vector> velocity(static_cast<std::size_t>(particles), opt::Vector(n));
  for (opt::Vector& v : velocity) {
    for (int j = 0; j < n; ++j) {
      const double vmax = options_.initial_velocity_scale * range[j];
      v[j] = rng.Uniform(-vmax, vmax);
    }
  }

  while (!evaluator.Exhausted()) {
    // Synchronous update: every particle moves with the b_g of the previous iteration, so the whole swarm is
    // one batch (Sec. 2.5.5 updates b_g after the personal bests).
    const opt::Vector gbest = best[g];
    for (int i = 0; i < particles; ++i) {
      opt::Vector& p = position[i];
      opt::Vector& v = velocity[i];
      for (int j = 0; j < n; ++j) {
        const double r1 = rng.Uniform01();  // r1, r2 ~ U(0, 1) per component (Sec. 2.5.5)
        const double r2 = rng.Uniform01();
        v[j] = w * v[j] + c1 * r1 * (best[i][j] - p[j]) + c2 * r2 * (gbest[j] - p[j]);
        // Box projection of the new position; a component that lands on a bound loses its velocity, so the
        // particle does not keep pushing against the face (Sec. 2.5.5).
        p[j] = std::min(box.upper[j], std::max(box.lower[j], p[j] + v[j]));
        if (p[j] == box.lower[j] || p[j] == box.upper[j]) v[j] = 0.0;
      }
    }

    // The exact early stop: a particle only compares its new cost with its own best (strictly), so a cost that
    // provably exceeds best_cost[i] cannot change the swarm; the problem may stop such an evaluation (kPruned).
    const std::vector<opt::Evaluation> evals =
        options.prune ? evaluator.EvaluateBatch(position, best_cost) : evaluator.EvaluateBatch(position);
    if (evals.empty()) break;  // time limit reached between the check above and the batch
    const double previous_best = best_cost[g];
    for (std::size_t i = 0; i < evals.size(); ++i) {
      if (evals[i].cost < best_cost[i]) {  // strict improvement (Sec. 2.5.5); a pruned cost is > best_cost[i]
        assert(evals[i].status != opt::EvalStatus::kPruned);
        best[i] = position[i];
        best_cost[i] = evals[i].cost;
      }
    }
    g = GlobalBest(best_cost);
    ++iteration;
    report();

    if (evals.size() < position.size()) break;  // the budget truncated this iteration: the run is over
    if (options_.stop_on_convergence && monitor.Update(previous_best, best_cost[g])) {
      result->termination = opt::Termination::kConverged;
      result->message = fmt::format(
          "converged at iteration {}: relative change of J(b_g) below {} for {} consecutive iteration(s)",
          iteration, options_.convergence_tolerance, options_.patience);
      return;
    }
  }
  result->message = fmt::format("{} iterations, {} evaluations", iteration + 1, evaluator.used());
}

}  // namespace qtune::solvers
