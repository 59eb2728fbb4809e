// The Evaluator (the only road from a solver to a problem), the Solver interface (checked Solve, private
// DoSolve), options, results and trace sinks.
//
// Determinism. Solvers own their random engine, seeded from SolveOptions::seed, and draw on the calling thread
// only; the Evaluator returns batch results in index order and records trace rows in that order. The same seed
// therefore gives bit-identical traces whatever the thread count. (A wall-clock time limit, when set, is the one
// exception: where it stops depends on the machine.)
// Budget exactness. The Evaluator never runs more than `budget` evaluations: Evaluate returns nullopt and
// EvaluateBatch evaluates only the first `remaining()` points once the budget is reached. Every evaluation a
// solver asks for, finite-difference probes included, goes through it and is counted and traced.
// Thread safety. An Evaluator belongs to one solver run and is used from that run's thread; it runs the
// problem's Evaluate on its worker threads, which Problem::Evaluate allows.
// Workers and workspaces. The worker threads of a run are a WorkerPool (worker_pool.h): the caller's (shared
// across runs, SolveOptions::pool) or the Evaluator's own, started at its first parallel batch and kept until
// the Evaluator is destroyed. The Evaluator owns one Problem::MakeWorkspace per worker, made once; worker w
// always evaluates in workspace w (the calling thread, for Evaluate and serial batches, in workspace 0).
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "qtune/opt/problem.h"
#include "qtune/opt/worker_pool.h"

namespace qtune::opt {

// One evaluation, as recorded by the Evaluator.
struct TraceRow {
  long index = 0;          // 0-based, in the order of the solver's requests
  Vector x;
  Evaluation evaluation;
  double best_cost = 0.0;  // best cost so far, this row included
  double seconds = 0.0;    // wall time of this evaluation
};

// One solver iteration (a generation, a swarm update, a refiner step).
struct IterationRecord {
  long iteration = 0;
  long evaluations_used = 0;
  double best_cost = 0.0;
  std::string note;  // solver-specific, e.g. "rcga generation" or "bobyqa"
};

struct SolveResult;

// Receives the trace of a run; every method has an empty default (the shape of Google Benchmark's reporter).
class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void OnEvaluation(const TraceRow&) {}
  virtual void OnIteration(const IterationRecord&) {}
  virtual void OnFinish(const SolveResult&) {}
};

class Evaluator {
 public:
  // threads >= 1; budget >= 1; sink may be null. time_limit_s <= 0: none. pool: worker threads to use (not owned,
  // must outlive the Evaluator; its size is then the thread count, `threads` is ignored); null: the Evaluator
  // starts `threads` - 1 of its own when a batch first needs them.
  Evaluator(const Problem& problem, long budget, int threads, TraceSink* sink, double time_limit_s = 0.0,
            WorkerPool* pool = nullptr);
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  const Problem& problem() const { return problem_; }
  const Bounds& bounds() const { return bounds_; }
  long budget() const { return budget_; }
  long used() const { return used_; }
  // Evaluations left in the current stage (see SetStageLimit), never more than the budget allows.
  long remaining() const { return std::max(0L, std::min(budget_, stage_limit_) - used_); }
  // Pipelines: cap the evaluations a stage may use (total used count, not an increment), so a global solver
  // stops at its share and the refiner that follows gets the rest of the same budget. Default: the budget.
  void SetStageLimit(long used_limit) { stage_limit_ = used_limit; }
  // True once the budget is used up or the time limit has passed.
  bool Exhausted() const;
  bool TimeLimitReached() const;

  // Evaluates one point; nullopt when exhausted.
  std::optional<Evaluation> Evaluate(const Vector& x);
  // Evaluates the first min(xs.size(), remaining()) points on the worker threads (dynamic scheduling: each
  // thread takes the next unevaluated index) and returns their results in index order.
  // prune_above (empty, or one per point): point i's cost is needed only if <= prune_above[i]
  // (Problem::Evaluate); a pruned evaluation counts against the budget, is traced with its status, and never
  // becomes the best.
  std::vector<Evaluation> EvaluateBatch(const std::vector<Vector>& xs, std::span<const double> prune_above = {});
  long pruned() const { return pruned_; }        // evaluations with status kPruned so far
  double rhs_calls() const { return rhs_calls_; }  // sum of the evaluations' "rhs_calls" metric so far

  // Best evaluation so far (ties: the earliest). Empty before the first evaluation.
  bool has_best() const { return has_best_; }
  const Vector& best_x() const { return best_x_; }
  const Evaluation& best() const { return best_; }

  void ReportIteration(long iteration, std::string note);

 private:
  void Record(const Vector& x, const Evaluation& e, double seconds);
  Workspace* WorkspaceOf(int worker);

  const Problem& problem_;
  Bounds bounds_;
  long budget_;
  int threads_;
  WorkerPool* pool_;                        // the caller's, or own_pool_ once started
  std::unique_ptr<WorkerPool> own_pool_;
  std::vector<std::unique_ptr<Workspace>> workspaces_;  // one per worker, made on first use
  std::vector<double> batch_seconds_;       // kept between batches
  TraceSink* sink_;
  double time_limit_s_;
  std::chrono::steady_clock::time_point start_;
  long used_ = 0;
  long stage_limit_ = std::numeric_limits<long>::max();
  long pruned_ = 0;
  double rhs_calls_ = 0.0;
  bool has_best_ = false;
  Vector best_x_;
  Evaluation best_;
};

struct SolveOptions {
  long budget = 600;          // evaluations (Sec. 2.5.3: 600; 300 for H-infinity)
  std::uint64_t seed = 1;
  int threads = 1;
  double time_limit_s = 0.0;  // 0: none
  int population = 30;        // population-based solvers (Sec. 2.5.3)
  std::vector<Vector> initial_points;  // evaluated first (population solvers seed their population with them)
  // Worker threads shared across runs (a study keeps one for all its runs); not owned, must outlive the run.
  // Null: each run starts its own `threads` - 1 threads. With a pool, its size is the thread count.
  WorkerPool* pool = nullptr;
  // Solvers that can use an exact early stop (PSO: a candidate whose cost provably exceeds its particle's best
  // cannot change the swarm) pass a threshold per candidate; the problem may then stop such an evaluation
  // (status kPruned). Results are bit-identical either way; false evaluates every candidate to the end.
  bool prune = true;
  // Throws qtune::InvalidInput naming the field ("budget: ...", "population: ..."): a library message; the CLI
  // maps the field to its option (cli/common.h ValidateSolveOptions).
  void Validate(int dimension) const;
};

enum class Termination { kBudgetExhausted, kConverged, kTimeLimit, kStopped };
std::string_view TerminationName(Termination t);

struct SolveResult {
  std::string solver;
  Vector best_x;
  Evaluation best;
  Termination termination = Termination::kBudgetExhausted;
  std::string message;
  long evaluations = 0;
  long evaluations_pruned = 0;  // of those, stopped early (status kPruned)
  double rhs_calls = 0.0;       // right-hand-side calls over the run (the "rhs_calls" metric, where reported)
  long iterations = 0;
  double wall_time_s = 0.0;
};

class Solver {
 public:
  virtual ~Solver() = default;
  virtual std::string Name() const = 0;
  // Validates the options against the problem, creates the Evaluator, calls DoSolve, fills the common fields.
  SolveResult Solve(const Problem& problem, const SolveOptions& options, TraceSink* sink = nullptr) const;
  // Continues on an existing Evaluator (pipelines share one budget): used by global -> local pipelines.
  void SolveOn(Evaluator& evaluator, const SolveOptions& options, SolveResult* result) const;

 private:
  virtual void DoSolve(Evaluator& evaluator, const SolveOptions& options, SolveResult* result) const = 0;
};

}  // namespace qtune::opt
