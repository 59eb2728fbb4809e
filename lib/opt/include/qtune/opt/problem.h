// Black-box optimization contracts (docs/architecture.md "Contracts"): a Problem is box bounds plus a checked,
// thread-safe Evaluate; a Solver (solver.h) reaches it only through an Evaluator, which counts every evaluation,
// enforces the budget exactly and evaluates batches in parallel with index-ordered, thread-count-independent
// results.
//
// What is minimized is the box-constrained problem of Secs. 2.5.1-2.5.3: x, a vector of Dimension() decision
// variables (for a tuning problem the controller's parameters in sim::ControllerInfo::parameters order, each in
// its own unit), lies in the box (Table 3 for the paper's families) and costs f(x) (J of Sec. 2.5.2 by default,
// dimensionless). This layer sees numbers only: units, and what a component means, are the problem's.
//
// Costs in qtune's tuning problems are closed-loop simulations (milliseconds each, 10-100x apart between
// candidates), so the Evaluator schedules batches dynamically; everything else here is negligible next to them.
//
// Errors (docs/architecture.md "Errors"). An expected bad outcome of one candidate (a failed simulation or
// synthesis, a point outside the domain, an undefined metric) is a status with a finite penalty cost, never an
// exception and never infinity. Misuse (a decision vector of the wrong size, a NaN pruning threshold, a metric
// name or count past Metrics' capacity, an invalid box) throws qtune::InvalidInput with one line naming it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace qtune::opt {

// A decision vector, a bound vector: Dimension() doubles.
using Vector = Eigen::VectorXd;

// Box bounds lower <= x <= upper, componentwise; lower and upper have size() entries each. A valid box
// (Validate) is non-empty, finite and strictly ordered (lower[i] < upper[i] for every i). Plain data: copies are
// independent, and the const members may run concurrently.
struct Bounds {
  Vector lower, upper;
  int size() const { return static_cast<int>(lower.size()); }  // the dimension n
  // True if x has size() entries, each in [lower[i], upper[i]] (a NaN component is outside). Never throws.
  bool Contains(const Vector& x) const;
  // Componentwise clamp into the box: the box projection of Secs. 2.5.4-2.5.5, which RCGA and PSO apply to
  // every candidate. x must have size() entries (otherwise a bug: Eigen asserts in debug builds) and should be
  // finite (a NaN component's result is unspecified).
  Vector Project(const Vector& x) const;
  // Throws qtune::InvalidInput "<what>: bounds need equal, non-zero sizes (got 3 and 2)" or "<what>: bound 1
  // must satisfy finite lower < upper, got [5, 5]"; `what` names the box's owner (e.g. "problem pid-pid").
  void Validate(std::string_view what) const;
};

// Expected outcomes of one evaluation. Anything but kOk carries a finite penalty cost (never an exception, never
// infinity), so every solver can rank it. kOk and kPruned costs are the objective's; the failures cost the
// problem's FailurePenalty() (docs/model.md section 5.3, docs/objectives.md "Outcomes").
// Problem::Evaluate itself sets kInvalidPoint for a non-finite component, and kSimulationFailed when a problem
// returned a non-finite cost with kOk (a problem's bug, repaired rather than handed to a solver); a tuning
// problem also answers kInvalidPoint outside its box. kPruned only answers a finite prune_above, and the
// Evaluator never makes such an evaluation the best.
enum class EvalStatus {
  kOk,
  kSimulationFailed,  // non-finite state, step-size underflow, RHS-call cap
  kSynthesisFailed,   // no stabilizing Riccati solution etc.
  kInvalidPoint,      // x outside the problem's domain (e.g. a non-finite component)
  kMetricUndefined,   // a metric the objective needs does not exist for this response (it never settles, ...)
  kPruned,            // stopped early, provably above the caller's prune_above: the cost is a lower bound > it
};
// The names used in traces, study databases and JSON: "ok", "simulation_failed", "synthesis_failed",
// "invalid_point", "metric_undefined", "pruned" ("unknown" for a value outside the enumeration).
std::string_view EvalStatusName(EvalStatus s);
// The inverse of EvalStatusName; throws qtune::InvalidInput for another name.
// The message is "unknown evaluation status '<name>'" (the name made printable and cut to 60 bytes).
EvalStatus ParseEvalStatus(std::string_view name);

// Named numbers of one evaluation: the parts of the cost and diagnostics (docs/model.md section 4 names). Stored inline,
// so an evaluation allocates nothing for them (the objective is a hot path, docs/architecture.md): at most kCapacity
// entries, names of at most kMaxNameLength characters, copied in (any string may be passed). Exceeding either is
// misuse and throws qtune::InvalidInput naming the metric. Iteration is in insertion order:
//   for (const auto& [name, value] : evaluation.metrics) ...
// Units are each metric's own ("rhs_calls" and "steps" are counts; J's parts are dimensionless).
// A value type: copying copies the arrays (no allocation). Const members may run concurrently; Set may not run
// concurrently with anything on the same object. The names an Item or Iterator yields are views into this
// object's storage: valid while it lives and is not assigned to.
class Metrics {
 public:
  static constexpr int kCapacity = 16;
  static constexpr std::size_t kMaxNameLength = 31;
  struct Item {
    std::string_view name;
    double value;
  };
  // A forward iterator over the entries; it points at the Metrics object, so it is valid while that lives.
  class Iterator {
   public:
    Iterator(const Metrics* m, int i) : m_(m), i_(i) {}
    Item operator*() const { return {m_->Name(i_), m_->values_[static_cast<std::size_t>(i_)]}; }
    Iterator& operator++() {
      ++i_;
      return *this;
    }
    bool operator==(const Iterator& o) const { return i_ == o.i_; }

   private:
    const Metrics* m_;
    int i_;
  };

  // An existing name keeps its position and gets the new value. A new name must have 1 to kMaxNameLength
  // characters and fit: otherwise qtune::InvalidInput "metric '<name>': a name needs 1 to 31 characters" or
  // "metric '<name>': an evaluation holds at most 16 metrics". Any value is stored, NaN included.
  void Set(std::string_view name, double value);  // inserts, or overwrites an entry of the same name
  // The value of `name`, nullopt if absent. Linear search over at most kCapacity entries.
  std::optional<double> Find(std::string_view name) const;
  bool Contains(std::string_view name) const { return Find(name).has_value(); }
  // The message is "no metric '<name>' in this evaluation".
  double At(std::string_view name) const;  // throws qtune::InvalidInput if there is no such metric
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  Iterator begin() const { return {this, 0}; }
  Iterator end() const { return {this, size_}; }

 private:
  std::string_view Name(int i) const {
    const auto k = static_cast<std::size_t>(i);
    return {names_[k].data(), lengths_[k]};
  }
  int IndexOf(std::string_view name) const;  // -1 if absent
  std::array<std::array<char, kMaxNameLength>, kCapacity> names_{};
  std::array<std::uint8_t, kCapacity> lengths_{};
  std::array<double, kCapacity> values_{};
  int size_ = 0;
};

// The result of one evaluation, by value. A default-constructed one (NaN cost) means "not evaluated"; every
// Evaluation that Problem::Evaluate returns has a finite cost.
struct Evaluation {
  // In the objective's units (J: dimensionless); for kPruned a lower bound of the true cost; for the failure
  // statuses the problem's FailurePenalty().
  double cost = std::numeric_limits<double>::quiet_NaN();  // finite for every status
  EvalStatus status = EvalStatus::kOk;
  Metrics metrics;
};

// Scratch state of one worker for one problem (the Model/Data split of Pinocchio: the Problem is immutable and
// shared by every thread; a Workspace belongs to one thread at a time and is passed to each evaluation it runs,
// so buffers keep their capacity and the hot path allocates nothing). Problems derive their own.
// Ownership: whoever calls MakeWorkspace owns the result (the Evaluator keeps one per worker for its lifetime).
// A workspace may only be passed to the problem that made it (problems downcast it unchecked: another problem's
// workspace is a bug, not a checked error). It holds no thread-local state, so it may move between threads, but
// two evaluations must never use one workspace at the same time.
class Workspace {
 public:
  virtual ~Workspace() = default;
};

// A minimization problem over a box. Implementations are immutable after construction: every const member may
// run concurrently from several threads, and a Solver may evaluate one Problem in several runs at once (a study
// shares each problem across its concurrent runs).
class Problem {
 public:
  virtual ~Problem() = default;
  // The problem's identity in traces, study databases and messages, e.g. "pid-pid", "pid-pid:d2-rmse",
  // "rosenbrock-2".
  virtual std::string Name() const = 0;
  // The box, Dimension() entries per bound; it must pass Bounds::Validate (the Evaluator checks it once, at its
  // construction, and keeps a copy: this is not called per evaluation).
  virtual Bounds GetBounds() const = 0;
  // Dimension() names, in decision-vector order: the columns of CSV traces and the keys of stored parameters.
  virtual std::vector<std::string> ParameterNames() const = 0;
  // Number of decision variables; override to avoid building ParameterNames() on every Evaluate.
  // Must equal GetBounds().size() and ParameterNames().size().
  virtual int Dimension() const { return static_cast<int>(ParameterNames().size()); }
  // Checks x (size, finiteness) and calls DoEvaluate. Safe to call concurrently from several threads: a Problem
  // is immutable after construction. Throws qtune::InvalidInput for a wrong size; a non-finite x gives
  // kInvalidPoint with the problem's failure penalty.
  // The same as Evaluate(x, nullptr): no workspace and no pruning, so a problem that uses workspaces makes a
  // temporary one per call (it allocates). For one-off evaluations; solvers go through the Evaluator.
  Evaluation Evaluate(const Vector& x) const;
  // The same with the caller's workspace, made by this problem's MakeWorkspace (or null: as Evaluate(x)). The
  // workspace must not be in use by another thread during the call. The Evaluator keeps one per worker.
  // prune_above: the caller only needs the cost if it is <= prune_above (PSO: the particle's best). A problem
  // that can prove early that the cost will exceed it may stop and return kPruned with a finite cost that is a
  // lower bound of the true one and > prune_above; any other evaluation is exact. +infinity: never prune; NaN
  // throws qtune::InvalidInput. Only with a workspace (the Evaluator's path).
  // The steps, in order: a size other than Dimension() throws qtune::InvalidInput "problem <name>: decision
  // vector has 3 entries, expected 8"; a non-finite component returns kInvalidPoint at FailurePenalty() without
  // calling the problem (and before prune_above is looked at); a NaN prune_above throws qtune::InvalidInput
  // "Problem::Evaluate: prune_above: is NaN" (with or without a workspace); then DoEvaluateIn (workspace) or
  // DoEvaluate (null). A non-finite cost coming back is replaced by FailurePenalty() (docs/model.md section 5),
  // with kSimulationFailed if its status was kOk. The box is not checked here: that is the problem's decision
  // (a tuning problem answers kInvalidPoint outside it). Exceptions of the problem itself propagate.
  Evaluation Evaluate(const Vector& x, Workspace* workspace,
                      double prune_above = std::numeric_limits<double>::infinity()) const;
  // A fresh workspace for one worker; nullptr (the default) for problems that need none. Results never depend on
  // the workspace or on what it held before: a workspace is scratch space, not state.
  // Owned by the caller.
  virtual std::unique_ptr<Workspace> MakeWorkspace() const;
  // The finite cost given to failed evaluations.
  // Default 1e6, J's (docs/model.md section 5.3); it must be finite (not checked) and should exceed any cost
  // of a successful candidate, so that failures rank last.
  virtual double FailurePenalty() const { return 1e6; }
  // The unit of the cost, written as the metric table writes units ("m", "s", "deg";
  // qtune/sim/metric_table.h), for reports, exports and figure axes; "" for a dimensionless cost (J of
  // Sec. 2.5.2, the test functions) and for a weighted sum of metrics of different units (its weights carry
  // the units). Default "".
  virtual std::string CostUnit() const { return std::string(); }
  // What the problem is, as one line of JSON that a study stores beside its label (runs are comparable only
  // when their problems' definitions are equal): a tuning problem's controller, objective (in its file's
  // form) and scenario, a test function's kind and dimension. Deterministic: the same problem gives the same
  // text on every machine. Default: {"name": Name()}.
  virtual std::string Definition() const;

 private:
  // Evaluates a checked point (right size, finite). DoEvaluateIn gets the workspace and prune_above of
  // Evaluate(x, workspace, prune_above); its default ignores both. A problem with a workspace overrides both
  // (DoEvaluate with a temporary workspace).
  // The implementer's contract: const and safe to run concurrently (state only in the workspace); return a
  // finite cost and a status for every expected outcome and throw only for misuse. prune_above is never NaN
  // here, possibly +infinity; returning kPruned is allowed only with a proven lower bound > prune_above.
  virtual Evaluation DoEvaluate(const Vector& x) const = 0;
  virtual Evaluation DoEvaluateIn(const Vector& x, Workspace& workspace, double prune_above) const;
};

}  // namespace qtune::opt
