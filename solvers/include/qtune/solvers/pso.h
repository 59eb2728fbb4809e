// Particle swarm optimization as in Sec. 2.5.5: the inertia-weight global-best PSO (Kennedy & Eberhart 1995;
// Shi & Eberhart 1998) with box projection and zeroed velocity on the bounds.
//
// One run. The swarm is SolveOptions::initial_points (projected onto the box) followed by uniform draws in
// the box, N = SolveOptions::population particles, evaluated as one batch (more initial points than N: all
// are evaluated, the best N form the swarm); b_i = p_i(0), b_g = argmin J(b_i). Each iteration k updates
// every particle synchronously with the b_g of iteration k - 1,
//   v_i(k+1) = w v_i(k) + c1 r1 .* (b_i - p_i(k)) + c2 r2 .* (b_g - p_i(k)),  r1, r2 ~ U(0, 1) per component,
//   p_i(k+1) = Proj_box(p_i(k) + v_i(k+1)),  v_ij(k+1) = 0 where p_ij(k+1) is on a bound,
// evaluates the N new positions as one Evaluator::EvaluateBatch, then sets b_i <- p_i(k+1) where
// J(p_i(k+1)) < J(b_i) (strict: ties keep the older point) and b_g = argmin_i J(b_i) (ties: lowest i).
// Iterations continue until the budget is used; the Evaluator truncates the last one, so a run uses exactly
// the budget (unless it converges or reaches the time limit). The paper's N = 30, budget 600 is 20 batches
// of 30.
//
// Every batch (the initial swarm is iteration 0) is reported through Evaluator::ReportIteration with the note
// "pso iteration" (the record carries the swarm best, which is the run's best); SolveResult::iterations counts them.
// Determinism: one engine seeded from SolveOptions::seed, all draws on the calling thread, in a fixed order
// (initial positions, initial velocities, then per iteration, particle and component: r1, r2).
#pragma once

#include <string>

#include "qtune/opt/solver.h"

namespace qtune::solvers {

struct PsoOptions {
  // Sec. 2.5.5: w = 0.7, c1 = c2 = 1.5. They satisfy the order-1 stability condition of a particle's
  // trajectory, (c1 + c2)/2 - 1 < w < 1 (van den Bergh & Engelbrecht 2006; the paper cites Clerc & Kennedy
  // 2002 for the analysis), so no velocity clamp is needed and none is applied (the paper has none). All
  // finite; w >= 0, c1, c2 >= 0 (other values are accepted, not judged).
  double inertia = 0.7;    // w
  double cognitive = 1.5;  // c1, pull towards the personal best b_i
  double social = 1.5;     // c2, pull towards the global best b_g
  // Initial velocities v_ij(0) ~ U(-s (ub_j - lb_j), s (ub_j - lb_j)), s >= 0 (0: the swarm starts at rest).
  // The paper leaves v(0) open. Small random velocities: large ones (s ~ 1) send many particles out of the
  // box in the first iterations (Helwig & Wanka 2008), here onto its faces, wasting evaluations; zero leaves
  // the first global best at rest until another particle beats it. Engelbrecht 2012 ("Particle swarm
  // optimization: Velocity initialization", IEEE CEC) recommends zero or small random initial velocities.
  double initial_velocity_scale = 0.1;
  // Sec. 2.5.5: PSO uses "the same stopping conditions as RCGA", so the criterion printed in Sec. 2.5.4 is
  // available here too, on J(b_g): |J(g) - J(g-1)| / max(1, |J(g-1)|) < convergence_tolerance for `patience`
  // consecutive iterations ends the run with Termination::kConverged. Off by default, as for RCGA: the
  // paper's runs use the full budget, and J(b_g) is often unchanged for an iteration, which meets the
  // criterion at once.
  bool stop_on_convergence = false;
  double convergence_tolerance = 1e-3;  // > 0
  int patience = 1;                     // >= 1

  // Throws qtune::InvalidInput naming the offending field and value.
  void Validate() const;
};

class Pso : public opt::Solver {
 public:
  // Throws qtune::InvalidInput for invalid options.
  explicit Pso(PsoOptions options = {});
  std::string Name() const override { return "pso"; }
  const PsoOptions& options() const { return options_; }

 private:
  void DoSolve(opt::Evaluator& evaluator, const opt::SolveOptions& options,
               opt::SolveResult* result) const override;

  PsoOptions options_;
};

}  // namespace qtune::solvers
