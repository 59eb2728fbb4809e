// Support for the gradient-based refiners (Ceres, Ipopt): the start point, forward-difference probes evaluated
// through the Evaluator (so that every probe is counted, traced and paid for out of the budget), and a small
// cache of costs already known.
//
// Start point: SolveOptions::initial_points[0] if given, else Evaluator::best_x() when the evaluator already has
// a best (a pipeline continuing a global solver's run), else the box centre; projected onto the box.
//
// Step (Nocedal & Wright, Numerical Optimization, 2nd ed., Sec. 8.1): coordinate j is perturbed by
//   h_j = relative_step * max(|x_j|, range_fraction * (ub_j - lb_j)),
// relative_step = sqrt(machine epsilon) ~ 1.5e-8 by default: for a forward difference the truncation error
// (~h f''/2) and the rounding error (~eps |f| / h) balance near h ~ sqrt(eps) times the variable's scale. The
// scale is |x_j|, floored at 1 % of the box width so that a coordinate at (or near) 0 still gets a step of the
// order of its natural range (the box is the only scale information a black-box problem has).
// Bounds: the probe is x + h_j e_j when that is inside the box, else x - h_j e_j (a backward difference), else
// the side with more room, the step shortened to that room; probes therefore never leave the box. The step
// actually used is (x_j + h_j) - x_j after rounding, so that the difference quotient divides by the exact
// perturbation.
// One batch: the base point (unless its cost is cached) and the n probes are a single Evaluator::EvaluateBatch,
// in the order [base, probe_0, ..., probe_{n-1}], evaluated in parallel and recorded in that order, so traces
// do not depend on the thread count.
#pragma once

#include <cstddef>
#include <deque>
#include <limits>
#include <optional>
#include <utility>

#include "qtune/opt/solver.h"

namespace qtune::solvers::internal {

struct FiniteDifferenceOptions {
  double relative_step = 1.4901161193847656e-8;  // sqrt(2^-52)
  double range_fraction = 1e-2;
};

opt::Vector StartPoint(const opt::Evaluator& evaluator, const opt::SolveOptions& options);

// Signed step for coordinate j at x (see the header comment); never zero for lower < upper.
double ProbeStep(const opt::Vector& x, const opt::Bounds& box, int j, const FiniteDifferenceOptions& options);

// Costs of recently evaluated points, keyed by exact (bitwise) equality of x: the libraries ask for the cost and
// then the derivatives at the same point (Ceres: candidate cost, then the Jacobian after acceptance; Ipopt:
// eval_f, then eval_grad_f), and a Problem is immutable, so a repeated x has the same cost and need not be paid
// for twice. Holds the last `capacity` points (the libraries' repeats are close together), with whether the
// evaluation succeeded (a failed one carries the failure penalty, which is not a cost to differentiate).
struct KnownCost {
  double cost = 0.0;
  bool ok = true;  // EvalStatus::kOk
};
class CostCache {
 public:
  explicit CostCache(std::size_t capacity = 64) : capacity_(capacity) {}
  std::optional<KnownCost> Find(const opt::Vector& x) const;
  void Insert(const opt::Vector& x, const opt::Evaluation& e) { Insert(x, {e.cost, e.status == opt::EvalStatus::kOk}); }
  void Insert(const opt::Vector& x, KnownCost known);

 private:
  std::size_t capacity_;
  std::deque<std::pair<opt::Vector, KnownCost>> entries_;  // newest first
};

// Result of one forward-difference evaluation at x.
struct Probes {
  double base_cost = std::numeric_limits<double>::quiet_NaN();
  opt::Vector step;   // h_j (signed), size n
  opt::Vector cost;   // f(x + h_j e_j), size n
  bool base_was_cached = false;
};

// Evaluations needed for the probes at x: n, plus 1 unless the cost of x is cached.
long ProbeEvaluationsNeeded(const opt::Vector& x, const CostCache& cache);

// Evaluates the probes at x (and x itself unless cached) as one batch.
//  - kRefused: the evaluator cannot cover the whole batch (remaining budget or time limit), nothing evaluated; or
//    the batch came back short (what was evaluated is counted, and the base cost, if evaluated, is cached).
//  - kFailed: the evaluation at x failed (its status is not ok): there is no derivative to take of a penalty.
//  - A probe whose evaluation failed is replaced by the mirrored probe x - h_j e_j (a second batch, when inside
//    the box and within the budget); kFailed if that is impossible or fails too (the gradient is undefined here).
// Exceptions from the problem or the trace sink propagate.
enum class ProbeResult { kOk, kRefused, kFailed };
ProbeResult EvaluateProbes(opt::Evaluator& evaluator, const opt::Vector& x, const FiniteDifferenceOptions& options,
                           CostCache& cache, Probes* out);

}  // namespace qtune::solvers::internal
