#include "qtune/solvers/ceres_refiner.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <ceres/cost_function.h>
#include <ceres/iteration_callback.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <ceres/types.h>
#pragma GCC diagnostic pop

#include "qtune/core/error.h"
#include "refiner_support.h"

namespace qtune::solvers {

void CeresRefinerOptions::Validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0)
      throw InvalidInput(fmt::format("ceres refiner {}: must be finite and > 0, got {}", name, v));
  };
  positive(function_tolerance, "function_tolerance");
  positive(gradient_tolerance, "gradient_tolerance");
  positive(parameter_tolerance, "parameter_tolerance");
  positive(fd_relative_step, "fd_relative_step");
  positive(fd_range_fraction, "fd_range_fraction");
  if (!std::isfinite(cost_floor))
    throw InvalidInput(fmt::format("ceres refiner cost_floor: must be finite, got {}", cost_floor));
}

CeresRefiner::CeresRefiner(CeresRefinerOptions options) : options_(options) { options_.Validate(); }

std::string CeresRefiner::Name() const {
  return options_.strategy == CeresRefinerOptions::Strategy::kDogleg ? "ceres-dogleg" : "ceres-lm";
}

namespace {

// What the Ceres callbacks share with DoSolve. Ceres calls them on the thread that called ceres::Solve
// (num_threads = 1), the Evaluator's owning thread.
struct RunState {
  opt::Evaluator* evaluator = nullptr;
  // Ceres works in the unit box, u = (x - lb) / (ub - lb) (see the header); x(u) below, exact at the start point
  // and on the bounds.
  opt::Vector lower, width, start_x, start_u;
  internal::FiniteDifferenceOptions fd;
  double cost_floor = 0.0;
  internal::CostCache cache;
  std::exception_ptr error;   // first exception caught in a callback; rethrown after ceres::Solve
  bool refused = false;       // a request was refused: budget or time limit
  bool budget_stop = false;   // the iteration callback ended the run for the budget or the time limit
  bool clamped = false;       // a cost below cost_floor was seen (r clamped to 0)
  long iterations = 0;

  opt::Vector ToX(const double* u) const {
    const int n = static_cast<int>(lower.size());
    const Eigen::Map<const opt::Vector> uu(u, n);
    if (uu == start_u) return start_x;  // bitwise: a pipeline's cached best stays a cache hit
    opt::Vector x(n);
    for (int j = 0; j < n; ++j) {
      if (uu[j] <= 0.0) {
        x[j] = lower[j];
      } else if (uu[j] >= 1.0) {
        x[j] = evaluator->bounds().upper[j];
      } else {
        x[j] = std::min(lower[j] + uu[j] * width[j], evaluator->bounds().upper[j]);
      }
    }
    return x;
  }

  // r = sqrt(max(f - floor, 0)); the negated comparison also maps a NaN (never produced by a Problem) to 0.
  double Residual(double f) {
    const double d = f - cost_floor;
    if (!(d >= 0.0)) {
      clamped = true;
      return 0.0;
    }
    return std::sqrt(d);
  }
};

class BlackBoxCost final : public ceres::CostFunction {
 public:
  BlackBoxCost(RunState* state, int n) : state_(state), n_(n) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(n);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (state_->error) return false;  // an earlier callback threw: fail everything until Ceres stops
    try {
      return Compute(parameters[0], residuals, jacobians != nullptr ? jacobians[0] : nullptr);
    } catch (...) {
      // Never let an exception cross into Ceres (docs/architecture.md "Errors"): store it, fail, rethrow after Solve.
      state_->error = std::current_exception();
      return false;
    }
  }

 private:
  bool Compute(const double* parameters, double* residual, double* jacobian) const {
    opt::Evaluator& evaluator = *state_->evaluator;
    const opt::Vector x = state_->ToX(parameters);
    if (jacobian == nullptr) {
      // A candidate's cost. Granted only if an accepted step could still get its Jacobian (n more evaluations).
      // A failed evaluation (its cost is the failure penalty) is reported to Ceres as one: the step is rejected
      // and the trust region shrinks, rather than the penalty being read as a cost.
      if (const std::optional<internal::KnownCost> cached = state_->cache.Find(x)) {
        if (!cached->ok) return false;
        residual[0] = state_->Residual(cached->cost);
        return true;
      }
      if (evaluator.remaining() < n_ + 1L) {
        state_->refused = true;
        return false;
      }
      const std::optional<opt::Evaluation> e = evaluator.Evaluate(x);
      if (!e) {
        state_->refused = true;  // the time limit
        return false;
      }
      state_->cache.Insert(x, *e);
      if (e->status != opt::EvalStatus::kOk) return false;
      residual[0] = state_->Residual(e->cost);
      return true;
    }
    internal::Probes probes;
    switch (internal::EvaluateProbes(evaluator, x, state_->fd, state_->cache, &probes)) {
      case internal::ProbeResult::kOk: break;
      case internal::ProbeResult::kRefused: state_->refused = true; return false;
      case internal::ProbeResult::kFailed: return false;  // no derivative of a failed point
    }
    const double r0 = state_->Residual(probes.base_cost);
    residual[0] = r0;
    // dr/du_j = (ub_j - lb_j) dr/dx_j.
    for (int j = 0; j < n_; ++j)
      jacobian[j] = state_->width[j] * ((state_->Residual(probes.cost[j]) - r0) / probes.step[j]);
    return true;
  }

  RunState* state_;
  int n_;
};

class BudgetCallback final : public ceres::IterationCallback {
 public:
  BudgetCallback(RunState* state, int n, std::string name) : state_(state), n_(n), name_(std::move(name)) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (state_->error) return ceres::SOLVER_ABORT;
    opt::Evaluator& evaluator = *state_->evaluator;
    try {
      // summary.cost = 1/2 r^2 = (f - floor) / 2 at the current point (the candidate's, for a rejected step).
      const std::string note =
          summary.step_is_successful
              ? fmt::format("{} iteration; f {}; {}", name_, 2.0 * summary.cost + state_->cost_floor,
                            summary.iteration == 0 ? "start" : "accepted")
              : fmt::format("{} iteration; rejected", name_);
      evaluator.ReportIteration(summary.iteration, note);
      ++state_->iterations;
    } catch (...) {
      state_->error = std::current_exception();
      return ceres::SOLVER_ABORT;
    }
    if (evaluator.remaining() < n_ + 1L || evaluator.TimeLimitReached()) {
      state_->budget_stop = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  RunState* state_;
  int n_;
  std::string name_;
};

}  // namespace

void CeresRefiner::DoSolve(opt::Evaluator& evaluator, const opt::SolveOptions& options,
                           opt::SolveResult* result) const {
  const opt::Bounds& box = evaluator.bounds();
  const int n = box.size();
  RunState state;
  state.evaluator = &evaluator;
  state.fd.relative_step = options_.fd_relative_step;
  state.fd.range_fraction = options_.fd_range_fraction;
  state.cost_floor = options_.cost_floor;
  // A pipeline's best point has a known cost: starting there costs n evaluations, not n + 1.
  if (evaluator.has_best()) state.cache.Insert(evaluator.best_x(), evaluator.best());

  const opt::Vector start = internal::StartPoint(evaluator, options);
  result->iterations = 0;
  if (evaluator.remaining() < internal::ProbeEvaluationsNeeded(start, state.cache) ||
      evaluator.TimeLimitReached()) {
    // Not even one gradient: spend nothing, except to give a run that has no point at all its start point.
    if (!evaluator.has_best()) evaluator.Evaluate(start);
    result->termination = opt::Termination::kBudgetExhausted;
    result->message = fmt::format(
        "the budget left ({}) cannot cover one forward-difference gradient ({}), or the time limit has passed",
        evaluator.remaining(), n + 1);
    return;
  }

  state.lower = box.lower;
  state.width = box.upper - box.lower;
  state.start_x = start;
  state.start_u = ((start - box.lower).array() / state.width.array()).cwiseMax(0.0).cwiseMin(1.0).matrix();

  // Declaration order matters: Ceres keeps pointers to u and the cost function, so both outlive the problem.
  std::vector<double> u(state.start_u.data(), state.start_u.data() + n);
  BlackBoxCost cost(&state, n);
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(&cost, nullptr, u.data());
  for (int j = 0; j < n; ++j) {
    problem.SetParameterLowerBound(u.data(), j, 0.0);
    problem.SetParameterUpperBound(u.data(), j, 1.0);
  }

  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = options_.strategy == CeresRefinerOptions::Strategy::kDogleg
                                                  ? ceres::DOGLEG
                                                  : ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type = ceres::DENSE_QR;  // one residual, n columns: tiny and dense
  solver_options.max_num_iterations = std::numeric_limits<int>::max();  // the budget callback stops the run
  solver_options.num_threads = 1;  // the Evaluator parallelizes the probes; its owner is this thread
  solver_options.function_tolerance = options_.function_tolerance;
  solver_options.gradient_tolerance = options_.gradient_tolerance;
  solver_options.parameter_tolerance = options_.parameter_tolerance;
  // One residual: J^T J is rank one, and Ceres' default regularizer diag(J^T J) (LM; the Gauss-Newton step of
  // dogleg) then sizes each coordinate's step by 1 / |J_j| instead of following the gradient; Jacobi scaling
  // (columns by 1 / (1 + |J_j|) at iteration 0) has the same flaw. A fixed identity regularizer in the unit box
  // keeps every step along the (box-scaled) gradient, of Polyak length when the trust region is large.
  solver_options.min_lm_diagonal = 1.0;
  solver_options.max_lm_diagonal = 1.0;
  solver_options.jacobi_scaling = false;
  // With bounds Ceres runs a projected Armijo line search along each trust-region step. Its default cubic
  // interpolation asks for the gradient at every trial point (n + 1 evaluations each); quadratic needs the
  // cost only, and the first trial is the candidate Ceres evaluates anyway (cached).
  solver_options.line_search_interpolation_type = ceres::QUADRATIC;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  BudgetCallback callback(&state, n, Name());
  solver_options.callbacks.push_back(&callback);
  std::string invalid;
  if (!solver_options.IsValid(&invalid)) throw std::logic_error("CeresRefiner: invalid Ceres options: " + invalid);

  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (state.error) std::rethrow_exception(state.error);

  result->iterations = state.iterations;
  result->message = summary.message;
  switch (summary.termination_type) {
    case ceres::CONVERGENCE: result->termination = opt::Termination::kConverged; break;
    case ceres::USER_SUCCESS:
      result->termination = opt::Termination::kBudgetExhausted;
      result->message =
          fmt::format("stopped for the budget or the time limit: {} evaluations left, an iteration needs up to {}",
                      evaluator.remaining(), n + 1);
      break;
    case ceres::NO_CONVERGENCE:
    case ceres::FAILURE:
    case ceres::USER_FAILURE:
    default:
      // A Jacobian the budget (or the time limit) could not cover also ends in FAILURE: that is the budget.
      result->termination = state.refused && (state.budget_stop || evaluator.remaining() < n + 1L ||
                                              evaluator.TimeLimitReached())
                                ? opt::Termination::kBudgetExhausted
                                : opt::Termination::kStopped;
      break;
  }
  if (state.clamped) {
    result->message += fmt::format(" (a cost below cost_floor {} was seen; its residual was clamped to 0)",
                                   options_.cost_floor);
  }
}

}  // namespace qtune::solvers
