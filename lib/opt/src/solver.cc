#include "qtune/opt/solver.h"

#include <atomic>
#include <exception>

#include <fmt/format.h>

#include "qtune/core/error.h"

namespace qtune::opt {

namespace {
double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
}  // namespace

Evaluator::Evaluator(const Problem& problem, long budget, int threads, TraceSink* sink, double time_limit_s,
                     WorkerPool* pool)
    : problem_(problem), bounds_(problem.GetBounds()), budget_(budget), threads_(pool ? pool->size() : threads),
      pool_(pool), sink_(sink), time_limit_s_(time_limit_s), start_(std::chrono::steady_clock::now()) {
  Require(budget >= 1, "Evaluator", "budget must be >= 1");
  Require(threads_ >= 1, "Evaluator", "threads must be >= 1");
  bounds_.Validate("problem " + problem.Name());
}

Evaluator::~Evaluator() = default;

Workspace* Evaluator::WorkspaceOf(int worker) {
  // Made on the calling thread before any worker runs (Evaluate, EvaluateBatch), so workers only read the vector.
  if (workspaces_.empty()) {
    workspaces_.resize(static_cast<std::size_t>(threads_));
    for (auto& w : workspaces_) w = problem_.MakeWorkspace();
  }
  return workspaces_[static_cast<std::size_t>(worker)].get();
}

bool Evaluator::TimeLimitReached() const {
  return time_limit_s_ > 0.0 && Seconds(start_, std::chrono::steady_clock::now()) >= time_limit_s_;
}

bool Evaluator::Exhausted() const { return remaining() <= 0 || TimeLimitReached(); }

void Evaluator::Record(const Vector& x, const Evaluation& e, double seconds) {
  if (e.status == EvalStatus::kPruned) ++pruned_;
  if (const auto rhs = e.metrics.Find("rhs_calls")) rhs_calls_ += *rhs;
  // A pruned cost is only a lower bound: never the best (it is above a cost already seen, so it could not be).
  if (e.status != EvalStatus::kPruned && (!has_best_ || e.cost < best_.cost)) {
    has_best_ = true;
    best_x_ = x;
    best_ = e;
  }
  if (sink_) {
    TraceRow row;
    row.index = used_;
    row.x = x;
    row.evaluation = e;
    row.best_cost = best_.cost;
    row.seconds = seconds;
    sink_->OnEvaluation(row);
  }
  ++used_;
}

std::optional<Evaluation> Evaluator::Evaluate(const Vector& x) {
  if (Exhausted()) return std::nullopt;
  const auto t0 = std::chrono::steady_clock::now();
  Evaluation e = problem_.Evaluate(x, WorkspaceOf(0));
  Record(x, e, Seconds(t0, std::chrono::steady_clock::now()));
  return e;
}

std::vector<Evaluation> Evaluator::EvaluateBatch(const std::vector<Vector>& xs, std::span<const double> prune_above) {
  if (!prune_above.empty() && prune_above.size() != xs.size())
    throw InvalidInput(fmt::format("EvaluateBatch: {} thresholds for {} points", prune_above.size(), xs.size()));
  if (Exhausted()) return {};
  const std::size_t n = std::min<std::size_t>(xs.size(), static_cast<std::size_t>(remaining()));
  for (std::size_t i = 0; i < n; ++i) {
    if (xs[i].size() != bounds_.size())
      throw InvalidInput(fmt::format("EvaluateBatch: point {} has {} entries, expected {}", i, xs[i].size(),
                                     bounds_.size()));
  }
  std::vector<Evaluation> out(n);
  batch_seconds_.assign(n, 0.0);
  WorkspaceOf(0);  // every worker's workspace exists before the workers start
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  auto work = [&](int worker) {
    Workspace* workspace = workspaces_[static_cast<std::size_t>(worker)].get();
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n || failed.load()) return;
      try {
        const auto t0 = std::chrono::steady_clock::now();
        out[i] = problem_.Evaluate(xs[i], workspace,
                                   prune_above.empty() ? std::numeric_limits<double>::infinity() : prune_above[i]);
        batch_seconds_[i] = Seconds(t0, std::chrono::steady_clock::now());
      } catch (...) {
        // A throwing problem is misuse or a bug; stop the batch and rethrow on the calling thread.
        if (!failed.exchange(true)) error = std::current_exception();
        return;
      }
    }
  };
  if (std::min<std::size_t>(static_cast<std::size_t>(threads_), n) <= 1) {
    work(0);
  } else {
    if (!pool_) {
      own_pool_ = std::make_unique<WorkerPool>(threads_);
      pool_ = own_pool_.get();
    }
    pool_->Run(work);
  }
  if (error) std::rethrow_exception(error);
  for (std::size_t i = 0; i < n; ++i) Record(xs[i], out[i], batch_seconds_[i]);  // index order: deterministic
  return out;
}

void Evaluator::ReportIteration(long iteration, std::string note) {
  if (!sink_) return;
  IterationRecord r;
  r.iteration = iteration;
  r.evaluations_used = used_;
  r.best_cost = has_best_ ? best_.cost : std::numeric_limits<double>::quiet_NaN();
  r.note = std::move(note);
  sink_->OnIteration(r);
}

void SolveOptions::Validate(int dimension) const {
  if (budget < 1) throw InvalidInput(fmt::format("budget: must be >= 1, got {}", budget));
  if (threads < 1) throw InvalidInput(fmt::format("threads: must be >= 1, got {}", threads));
  if (!(time_limit_s >= 0.0)) throw InvalidInput(fmt::format("time_limit_s: must be >= 0, got {}", time_limit_s));
  // Upper limits: a population or thread count past them is a typo, and would exhaust memory before the budget.
  if (population < 2 || population > 1'000'000)
    throw InvalidInput(fmt::format("population: must be in [2, 1000000], got {}", population));
  if (threads > 1024) throw InvalidInput(fmt::format("threads: must be <= 1024, got {}", threads));
  if (static_cast<double>(population) * dimension > 1e7)
    throw InvalidInput(fmt::format("population: {} x {} decision variables exceeds 1e7 numbers per generation",
                                   population, dimension));
  for (std::size_t i = 0; i < initial_points.size(); ++i) {
    if (initial_points[i].size() != dimension || !initial_points[i].allFinite())
      throw InvalidInput(fmt::format("initial point {}: needs {} finite entries", i, dimension));
  }
}

std::string_view TerminationName(Termination t) {
  switch (t) {
    case Termination::kBudgetExhausted: return "budget_exhausted";
    case Termination::kConverged: return "converged";
    case Termination::kTimeLimit: return "time_limit";
    case Termination::kStopped: return "stopped";
  }
  return "unknown";
}

SolveResult Solver::Solve(const Problem& problem, const SolveOptions& options, TraceSink* sink) const {
  options.Validate(static_cast<int>(problem.ParameterNames().size()));
  const auto t0 = std::chrono::steady_clock::now();
  Evaluator evaluator(problem, options.budget, options.threads, sink, options.time_limit_s, options.pool);
  SolveResult result;
  SolveOn(evaluator, options, &result);
  result.wall_time_s = Seconds(t0, std::chrono::steady_clock::now());
  if (sink) sink->OnFinish(result);
  return result;
}

void Solver::SolveOn(Evaluator& evaluator, const SolveOptions& options, SolveResult* result) const {
  result->solver = Name();
  result->termination = Termination::kBudgetExhausted;
  DoSolve(evaluator, options, result);
  if (evaluator.TimeLimitReached() && result->termination == Termination::kBudgetExhausted &&
      evaluator.used() < evaluator.budget())
    result->termination = Termination::kTimeLimit;
  result->evaluations = evaluator.used();
  result->evaluations_pruned = evaluator.pruned();
  result->rhs_calls = evaluator.rhs_calls();
  if (evaluator.has_best()) {
    result->best_x = evaluator.best_x();
    result->best = evaluator.best();
  }
}

}  // namespace qtune::opt
