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
// SolveOptions' defaults are the paper's setup (Sec. 2.5.3: 600 evaluations, 300 for H-infinity, population
// 30); the solvers on this interface are RCGA (Sec. 2.5.4), PSO (Sec. 2.5.5) and qtune's additions (NLopt,
// Ceres, Ipopt, pipelines: solvers/include/qtune/solvers/).
//
// Errors. Options are checked once, by Solver::Solve (SolveOptions::Validate): qtune::InvalidInput naming the
// field. An exception thrown by the problem or a sink during a run is not caught here: it leaves the Evaluator
// call, the solver and Solve (a study turns it into a failed run, qtune/study/study.h ExecuteRun). A solver's
// normal ends (budget, convergence, time limit, a library's failure code) are a Termination, not an exception.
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
  Vector x;                // the point as the solver passed it, Dimension() entries
  Evaluation evaluation;   // as Problem::Evaluate returned it (finite cost; a lower bound if kPruned)
  // Over the non-pruned evaluations; NaN while there is none (only if the first rows were all pruned).
  double best_cost = 0.0;  // best cost so far, this row included
  // [s], of this point's Problem::Evaluate call on the worker that ran it; the one field that varies run to run.
  double seconds = 0.0;    // wall time of this evaluation
};

// One solver iteration (a generation, a swarm update, a refiner step).
// evaluations_used is Evaluator::used() at the report: over the whole Evaluator (all stages of a pipeline).
struct IterationRecord {
  long iteration = 0;  // the solver's own counter (RCGA, PSO: 0 is the initial population)
  long evaluations_used = 0;
  double best_cost = 0.0;  // the Evaluator's best so far; NaN before the first evaluation
  std::string note;  // solver-specific, e.g. "rcga generation" or "bobyqa"
};

struct SolveResult;

// Receives the trace of a run; every method has an empty default (the shape of Google Benchmark's reporter).
// Calls come from the thread that drives the Evaluator (the solver's), one at a time and in order: OnEvaluation
// once per recorded evaluation in index order, OnIteration once per Evaluator::ReportIteration, OnFinish once from
// Solver::Solve after the run (never from SolveOn). A sink used by one run needs no lock. The arguments are valid
// only during the call. Not owned by the Evaluator or Solve: the caller keeps it alive for the run. A sink should
// not throw: an exception propagates out of the run and may leave a batch's rows partly recorded.
class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void OnEvaluation(const TraceRow&) {}
  virtual void OnIteration(const IterationRecord&) {}
  virtual void OnFinish(const SolveResult&) {}
};

// Counts, checks, parallelizes and records the evaluations of one run. Not copyable or movable; not
// thread-safe: every member is called from one thread (the solver's), which is also worker 0 of its batches.
class Evaluator {
 public:
  // threads >= 1; budget >= 1; sink may be null. time_limit_s <= 0: none. pool: worker threads to use (not owned,
  // must outlive the Evaluator; its size is then the thread count, `threads` is ignored); null: the Evaluator
  // starts `threads` - 1 of its own when a batch first needs them.
  // problem: not owned, kept by reference: it must outlive the Evaluator, and its const members run on the
  // worker threads. budget: evaluations. threads: workers including the calling thread (more than 1024 throws
  // qtune::InvalidInput from WorkerPool at the first parallel batch). sink: not owned, must outlive the
  // Evaluator. time_limit_s: wall-clock seconds from this constructor. Reads problem.GetBounds() once and
  // keeps a copy. Throws qtune::InvalidInput "Evaluator: budget must be >= 1", "Evaluator: threads must be >= 1"
  // or the box's message ("problem <name>: bound 2 must satisfy finite lower < upper, got [3, 1]").
  Evaluator(const Problem& problem, long budget, int threads, TraceSink* sink, double time_limit_s = 0.0,
            WorkerPool* pool = nullptr);
  // Joins the Evaluator's own pool, if it started one; a caller's pool is left running.
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  const Problem& problem() const { return problem_; }
  const Bounds& bounds() const { return bounds_; }  // the copy made at construction
  long budget() const { return budget_; }
  long used() const { return used_; }  // evaluations recorded so far, over every stage; <= budget()
  // Evaluations left in the current stage (see SetStageLimit), never more than the budget allows.
  long remaining() const { return std::max(0L, std::min(budget_, stage_limit_) - used_); }
  // Pipelines: cap the evaluations a stage may use (total used count, not an increment), so a global solver
  // stops at its share and the refiner that follows gets the rest of the same budget. Default: the budget.
  // Not checked: a limit at or below used() makes remaining() 0; std::numeric_limits<long>::max() lifts it.
  void SetStageLimit(long used_limit) { stage_limit_ = used_limit; }
  // True once the budget is used up or the time limit has passed.
  // "The budget" is remaining() == 0, so a stage limit reached counts as exhausted too.
  bool Exhausted() const;
  // time_limit_s > 0 and at least that many seconds since construction (the clock is read at each call).
  bool TimeLimitReached() const;

  // Evaluates one point; nullopt when exhausted.
  // On the calling thread, in workspace 0, without a pruning threshold; the result is recorded (trace row,
  // best, counters) before it is returned. x must have the problem's Dimension() entries (else
  // Problem::Evaluate's qtune::InvalidInput). An exception of the problem propagates and nothing is recorded.
  std::optional<Evaluation> Evaluate(const Vector& x);
  // Evaluates the first min(xs.size(), remaining()) points on the worker threads (dynamic scheduling: each
  // thread takes the next unevaluated index) and returns their results in index order.
  // prune_above (empty, or one per point): point i's cost is needed only if <= prune_above[i]
  // (Problem::Evaluate); a pruned evaluation counts against the budget, is traced with its status, and never
  // becomes the best.
  // The returned vector is shorter than xs only when the budget (or stage limit) cut the batch, and empty once
  // Exhausted() (the time limit included); points past the cut are neither checked nor evaluated. The clock
  // is read only here, at the start: a batch is never cut by the clock. Checked first, throwing InvalidInput: a
  // prune_above of another size than xs ("EvaluateBatch: 3 thresholds for 30 points", even when exhausted) and
  // each point to be evaluated having bounds().size() entries ("EvaluateBatch: point 4 has 7 entries, expected
  // 8"). Serial on the calling thread when min(threads, points) <= 1, else on the pool (every worker is woken).
  // If an evaluation throws (a NaN threshold included), the unstarted points are skipped, the first exception
  // is rethrown here once every worker has stopped, and nothing of the batch is recorded or counted.
  std::vector<Evaluation> EvaluateBatch(const std::vector<Vector>& xs, std::span<const double> prune_above = {});
  long pruned() const { return pruned_; }        // evaluations with status kPruned so far
  double rhs_calls() const { return rhs_calls_; }  // sum of the evaluations' "rhs_calls" metric so far

  // Best evaluation so far (ties: the earliest). Empty before the first evaluation.
  // "Best" is the lowest cost among the non-pruned evaluations. Until there is one, best_x() is an empty vector
  // and best() a default Evaluation (NaN cost). The references stay valid for the Evaluator's life and change
  // with each new best.
  bool has_best() const { return has_best_; }
  const Vector& best_x() const { return best_x_; }
  const Evaluation& best() const { return best_; }

  // Hands the sink an IterationRecord of (iteration, used(), best cost so far, note); does nothing without a
  // sink. Solvers call it once per generation, swarm update or refiner step (each solver's header says when);
  // it costs no evaluation.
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

// The options of one run. Plain data; Validate is the one check (Solver::Solve calls it).
struct SolveOptions {
  long budget = 600;          // evaluations (Sec. 2.5.3: 600; 300 for H-infinity)
  // Any 64-bit value; seeds the solver's own engine. Same seed, problem and options: a bit-identical trace.
  std::uint64_t seed = 1;
  // Workers including the calling thread, in [1, 1024]; ignored with a pool. Never changes a result.
  int threads = 1;
  // Wall-clock seconds, >= 0. Checked before each evaluation request, so a run may overrun it by one batch; a
  // run it stops ends with Termination::kTimeLimit, and its results depend on the machine.
  double time_limit_s = 0.0;  // 0: none
  // In [2, 10^6] and population x dimension <= 10^7; validated for every solver, used by the population-based
  // ones (RCGA, PSO, NLopt's CRS2, ISRES and ESCH).
  int population = 30;        // population-based solvers (Sec. 2.5.3)
  // Each of Dimension() finite entries, inside the box or not (solvers project). How they are used is each
  // solver's (its header): RCGA and PSO put them first in generation 0; NLopt and the refiners start from the
  // first; a pipeline passes them to its global stage only.
  std::vector<Vector> initial_points;
  // Worker threads shared across runs (a caller that runs many solves in turn can keep one for all of them);
  // not owned, must outlive the run. Null: each run starts its own `threads` - 1 threads. With a pool, its size
  // is the thread count. Runs that share a pool concurrently take turns batch by batch (WorkerPool::Run
  // serializes its callers).
  WorkerPool* pool = nullptr;
  // Solvers that can use an exact early stop (PSO: a candidate whose cost provably exceeds its particle's best
  // cannot change the swarm) pass a threshold per candidate; the problem may then stop such an evaluation
  // (status kPruned). Results are bit-identical either way; false evaluates every candidate to the end.
  // "Results": the swarm, the best point and its cost (docs/objectives.md "The exact early stop"); the trace
  // differs in the pruned rows (status kPruned, a lower bound as cost). Only PSO uses it.
  bool prune = true;
  // Throws qtune::InvalidInput naming the field ("budget: ...", "population: ..."): a library message; the CLI
  // maps the field to its option (cli/common.h ValidateSolveOptions).
  // The messages: "budget: must be >= 1, got 0", "threads: must be >= 1, got 0", "threads: must be <= 1024, got
  // 2000", "time_limit_s: must be >= 0, got -1" (NaN too), "population: must be in [2, 1000000], got 1",
  // "population: 30 x 400000 decision variables exceeds 1e7 numbers per generation", "initial point 2: needs 8
  // finite entries". `dimension` is the problem's Dimension().
  void Validate(int dimension) const;
};

// How a run ended:
//   kBudgetExhausted  the budget (or the pipeline stage's share) was used, or the solver ended without another
//                     reason; the default that Solver::SolveOn starts from
//   kConverged        the solver's own convergence test (RCGA's and PSO's stop_on_convergence, NLopt's
//                     tolerances, a refiner's)
//   kTimeLimit        the time limit passed: SolveOn turns kBudgetExhausted into it when the clock, not the
//                     budget, stopped the run (used() < budget()); solvers may also set it themselves
//   kStopped          the solver ended otherwise, neither converged nor out of budget (an NLopt failure code,
//                     a Ceres or Ipopt failure); SolveResult::message says why
enum class Termination { kBudgetExhausted, kConverged, kTimeLimit, kStopped };
// "budget_exhausted", "converged", "time_limit", "stopped" ("unknown" for a value outside the enumeration).
std::string_view TerminationName(Termination t);

// What a run found. Filled by Solver::SolveOn (and Solve) from the Evaluator, except message and iterations,
// which are the solver's.
struct SolveResult {
  std::string solver;  // Solver::Name()
  Vector best_x;       // the Evaluator's best_x(): Dimension() entries, or empty if nothing was evaluated
  Evaluation best;     // the Evaluator's best(): never pruned; default (NaN cost) if nothing was evaluated
  Termination termination = Termination::kBudgetExhausted;
  std::string message;  // solver-specific, possibly empty
  // Evaluator::used(): over the whole Evaluator, so a stage of a pipeline counts the earlier stages too.
  long evaluations = 0;
  long evaluations_pruned = 0;  // of those, stopped early (status kPruned)
  double rhs_calls = 0.0;       // right-hand-side calls over the run (the "rhs_calls" metric, where reported)
  long iterations = 0;          // the solver's count (generations, swarm updates, refiner steps)
  double wall_time_s = 0.0;     // [s] of Solve, Evaluator construction included; left unset by SolveOn
};

// An optimizer (the CLI, study specifications and `qtune list` say "optimizer"; docs/architecture.md says why
// the C++ name is Solver). Implementations are immutable (their options, a pipeline's stages), so Solve may
// run concurrently on several threads, each run with its own Evaluator and random engine (NloptSolver
// serializes its runs process-wide, solvers/include/qtune/solvers/nlopt_solver.h).
class Solver {
 public:
  virtual ~Solver() = default;
  // The registry name, e.g. "rcga", "pso", "bobyqa", "pso+bobyqa".
  virtual std::string Name() const = 0;
  // Validates the options against the problem, creates the Evaluator, calls DoSolve, fills the common fields.
  // Then sets wall_time_s and calls sink->OnFinish. Throws qtune::InvalidInput from SolveOptions::Validate (with
  // ParameterNames().size() as the dimension) or from the Evaluator's constructor, before any evaluation;
  // exceptions of the problem, the sink or the solver propagate. `problem` and `sink` (may be null) are used
  // only during the call.
  SolveResult Solve(const Problem& problem, const SolveOptions& options, TraceSink* sink = nullptr) const;
  // Continues on an existing Evaluator (pipelines share one budget): used by global -> local pipelines.
  // Does not validate `options` (the Solve that made the Evaluator did), call OnFinish or set wall_time_s. Sets
  // result->solver and termination (kBudgetExhausted) before DoSolve, then the time-limit rule of kTimeLimit,
  // evaluations, evaluations_pruned, rhs_calls and, if there is one, the best. `result`: not null.
  void SolveOn(Evaluator& evaluator, const SolveOptions& options, SolveResult* result) const;

 private:
  // The implementer's contract: evaluate only through `evaluator`; draw randomness from an engine seeded with
  // options.seed, on the calling thread only; stop once the Evaluator is Exhausted() (Evaluate returns nullopt,
  // EvaluateBatch fewer results than points), or earlier with another termination; set result->termination,
  // message and iterations, and leave the rest to SolveOn. Throw only for misuse.
  virtual void DoSolve(Evaluator& evaluator, const SolveOptions& options, SolveResult* result) const = 0;
};

}  // namespace qtune::opt
