#include "qtune/solvers/ipopt_refiner.h"

#include <cmath>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>
#pragma GCC diagnostic pop

#include "qtune/core/error.h"
#include "refiner_support.h"

namespace qtune::solvers {

void IpoptRefinerOptions::Validate() const {
  if (!std::isfinite(tol) || tol <= 0.0)
    throw InvalidInput(fmt::format("ipopt refiner tol: must be finite and > 0, got {}", tol));
  if (!std::isfinite(acceptable_tol) || acceptable_tol < tol)
    throw InvalidInput(fmt::format("ipopt refiner acceptable_tol: must be finite and >= tol ({}), got {}", tol,
                                   acceptable_tol));
  if (acceptable_iter < 0)
    throw InvalidInput(fmt::format("ipopt refiner acceptable_iter: must be >= 0, got {}", acceptable_iter));
  if (max_iter < 0) throw InvalidInput(fmt::format("ipopt refiner max_iter: must be >= 0, got {}", max_iter));
  if (limited_memory_max_history < 1)
    throw InvalidInput(fmt::format("ipopt refiner limited_memory_max_history: must be >= 1, got {}",
                                   limited_memory_max_history));
  if (!std::isfinite(fd_relative_step) || fd_relative_step <= 0.0)
    throw InvalidInput(
        fmt::format("ipopt refiner fd_relative_step: must be finite and > 0, got {}", fd_relative_step));
  if (!std::isfinite(fd_range_fraction) || fd_range_fraction <= 0.0)
    throw InvalidInput(
        fmt::format("ipopt refiner fd_range_fraction: must be finite and > 0, got {}", fd_range_fraction));
}

IpoptRefiner::IpoptRefiner(IpoptRefinerOptions options) : options_(options) { options_.Validate(); }

namespace {

using Ipopt::Index;
using Ipopt::Number;

std::string_view StatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "unknown Ipopt status";
}

// The box-constrained NLP over the Evaluator. Ipopt calls these methods on the thread that called OptimizeTNLP,
// the Evaluator's owning thread.
class BoxNlp final : public Ipopt::TNLP {
 public:
  BoxNlp(opt::Evaluator* evaluator, opt::Vector start, internal::FiniteDifferenceOptions fd)
      : evaluator_(evaluator), n_(static_cast<int>(start.size())), start_(std::move(start)), fd_(fd) {
    // A pipeline's best point has a known cost: starting there costs n evaluations, not n + 1.
    if (evaluator_->has_best()) cache_.Insert(evaluator_->best_x(), evaluator_->best());
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = n_;
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = 0;  // hessian_approximation limited-memory
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index /*m*/, Number* /*g_l*/,
                       Number* /*g_u*/) override {
    const opt::Bounds& box = evaluator_->bounds();
    for (Index j = 0; j < n; ++j) {
      x_l[j] = box.lower[j];
      x_u[j] = box.upper[j];
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* /*z_L*/, Number* /*z_U*/,
                          Index /*m*/, bool init_lambda, Number* /*lambda*/) override {
    if (init_z || init_lambda) return false;  // only asked for with warm_start_init_point, which is off
    if (init_x) {
      for (Index j = 0; j < n; ++j) x[j] = start_[j];
    }
    return true;
  }

  bool eval_f(Index n, const Number* x, bool /*new_x*/, Number& obj_value) override {
    return Guard([&] {
      const opt::Vector point = Eigen::Map<const opt::Vector>(x, n);
      // A failed evaluation is an evaluation error to Ipopt (it backtracks the line search), not a cost.
      if (const std::optional<internal::KnownCost> cached = cache_.Find(point)) {
        obj_value = cached->cost;
        return cached->ok;
      }
      // A new trial point is granted only if an accepted one could still get its gradient (n more).
      if (evaluator_->remaining() < n_ + 1L) return Refuse();
      const std::optional<opt::Evaluation> e = evaluator_->Evaluate(point);
      if (!e) return Refuse();  // the time limit
      cache_.Insert(point, *e);
      obj_value = e->cost;
      return e->status == opt::EvalStatus::kOk;
    });
  }

  bool eval_grad_f(Index n, const Number* x, bool /*new_x*/, Number* grad_f) override {
    return Guard([&] {
      const opt::Vector point = Eigen::Map<const opt::Vector>(x, n);
      internal::Probes probes;
      switch (internal::EvaluateProbes(*evaluator_, point, fd_, cache_, &probes)) {
        case internal::ProbeResult::kOk: break;
        case internal::ProbeResult::kRefused: return Refuse();
        case internal::ProbeResult::kFailed: return false;  // no derivative of a failed point
      }
      for (Index j = 0; j < n; ++j) grad_f[j] = (probes.cost[j] - probes.base_cost) / probes.step[j];
      return true;
    });
  }

  bool eval_g(Index /*n*/, const Number* /*x*/, bool /*new_x*/, Index /*m*/, Number* /*g*/) override {
    return true;  // m = 0
  }

  bool eval_jac_g(Index /*n*/, const Number* /*x*/, bool /*new_x*/, Index /*m*/, Index /*nele_jac*/,
                  Index* /*iRow*/, Index* /*jCol*/, Number* /*values*/) override {
    return true;  // no nonzeros
  }

  void finalize_solution(Ipopt::SolverReturn status, Index /*n*/, const Number* /*x*/, const Number* /*z_L*/,
                         const Number* /*z_U*/, Index /*m*/, const Number* /*g*/, const Number* /*lambda*/,
                         Number /*obj_value*/, const Ipopt::IpoptData* /*ip_data*/,
                         Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    // The result is the Evaluator's best (every point Ipopt saw was evaluated through it); keep the status.
    final_status_ = status;
    finalized_ = true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number /*inf_pr*/,
                             Number inf_du, Number /*mu*/, Number /*d_norm*/, Number /*regularization_size*/,
                             Number /*alpha_du*/, Number /*alpha_pr*/, Index /*ls_trials*/,
                             const Ipopt::IpoptData* /*ip_data*/,
                             Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    return Guard([&] {
      evaluator_->ReportIteration(
          iter, fmt::format("ipopt {}iteration; f {}; inf_du {}",
                            mode == Ipopt::RestorationPhaseMode ? "restoration " : "", obj_value, inf_du));
      ++iterations_;
      if (refused_ || evaluator_->remaining() < n_ + 1L || evaluator_->TimeLimitReached()) {
        budget_stop_ = true;
        return false;  // User_Requested_Stop
      }
      return true;
    });
  }

  std::exception_ptr error() const { return error_; }
  bool refused() const { return refused_; }
  bool budget_stop() const { return budget_stop_; }
  long iterations() const { return iterations_; }

 private:
  // Runs f, converting any exception into a stored error and a failed call (docs/architecture.md "Errors": never let an
  // exception cross into the library); after an error every call fails at once.
  template <class F>
  bool Guard(F&& f) {
    if (error_) return false;
    try {
      return f();
    } catch (...) {
      error_ = std::current_exception();
      return false;
    }
  }
  bool Refuse() {
    refused_ = true;
    return false;
  }

  opt::Evaluator* evaluator_;
  int n_;
  opt::Vector start_;
  internal::FiniteDifferenceOptions fd_;
  internal::CostCache cache_;
  std::exception_ptr error_;
  bool refused_ = false;      // a call was refused: budget or time limit
  bool budget_stop_ = false;  // intermediate_callback requested the stop for the budget or the time limit
  bool finalized_ = false;
  Ipopt::SolverReturn final_status_ = Ipopt::UNASSIGNED;
  long iterations_ = 0;
};

}  // namespace

void IpoptRefiner::DoSolve(opt::Evaluator& evaluator, const opt::SolveOptions& options,
                           opt::SolveResult* result) const {
  const int n = evaluator.bounds().size();
  internal::FiniteDifferenceOptions fd;
  fd.relative_step = options_.fd_relative_step;
  fd.range_fraction = options_.fd_range_fraction;
  const opt::Vector start = internal::StartPoint(evaluator, options);
  Ipopt::SmartPtr<BoxNlp> nlp = new BoxNlp(&evaluator, start, fd);
  result->iterations = 0;

  // Not even one gradient: spend nothing, except to give a run that has no point at all its start point. (Ipopt
  // moves the start inside the box, so the gradient it asks for first is at a point of unknown cost: n + 1.)
  if (evaluator.remaining() < n + 1L || evaluator.TimeLimitReached()) {
    if (!evaluator.has_best()) evaluator.Evaluate(start);
    result->termination = opt::Termination::kBudgetExhausted;
    result->message = fmt::format(
        "the budget left ({}) cannot cover one forward-difference gradient ({}), or the time limit has passed",
        evaluator.remaining(), n + 1);
    return;
  }

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication();
  Ipopt::OptionsList& ipopt_options = *app->Options();
  bool ok = true;
  ok &= ipopt_options.SetIntegerValue("print_level", 0);
  ok &= ipopt_options.SetStringValue("sb", "yes");
  ok &= ipopt_options.SetStringValue("hessian_approximation", "limited-memory");
  ok &= ipopt_options.SetIntegerValue("limited_memory_max_history", options_.limited_memory_max_history);
  ok &= ipopt_options.SetNumericValue("tol", options_.tol);
  ok &= ipopt_options.SetNumericValue("acceptable_tol", options_.acceptable_tol);
  ok &= ipopt_options.SetIntegerValue("acceptable_iter", options_.acceptable_iter);
  ok &= ipopt_options.SetIntegerValue("max_iter", options_.max_iter);
  ok &= ipopt_options.SetNumericValue("bound_relax_factor", 0.0);
  ok &= ipopt_options.SetStringValue(
      "mu_strategy", options_.mu_strategy == IpoptRefinerOptions::MuStrategy::kAdaptive ? "adaptive" : "monotone");
  if (!ok) throw std::logic_error("IpoptRefiner: Ipopt rejected an option");
  // "": no options file (Ipopt would otherwise read ./ipopt.opt, letting a stray file change the run).
  if (app->Initialize("") != Ipopt::Solve_Succeeded)
    throw std::logic_error("IpoptRefiner: Ipopt initialization failed");

  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(nlp));
  if (nlp->error()) std::rethrow_exception(nlp->error());

  result->iterations = nlp->iterations();
  result->message = fmt::format("Ipopt: {}", StatusName(status));
  if (status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level) {
    result->termination = opt::Termination::kConverged;
  } else if (nlp->budget_stop() || nlp->refused()) {
    result->termination = opt::Termination::kBudgetExhausted;
    result->message += "; stopped for the evaluation budget or the time limit";
  } else {
    result->termination = opt::Termination::kStopped;
  }
}

}  // namespace qtune::solvers
