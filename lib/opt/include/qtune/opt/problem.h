// Black-box optimization contracts (docs/architecture.md "Contracts"): a Problem is bounds plus a checked, thread-safe
// Evaluate; a Solver reaches it only through an Evaluator, which counts every evaluation, enforces the budget
// exactly and evaluates batches in parallel with index-ordered, thread-count-independent results.
//
// Costs in qtune's tuning problems are closed-loop simulations (milliseconds each, 10-100x apart between
// candidates), so the Evaluator schedules batches dynamically; everything else here is negligible next to them.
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

using Vector = Eigen::VectorXd;

// Box bounds lower <= x <= upper, both finite, lower < upper componentwise.
struct Bounds {
  Vector lower, upper;
  int size() const { return static_cast<int>(lower.size()); }
  bool Contains(const Vector& x) const;
  Vector Project(const Vector& x) const;  // componentwise clamp (the box projection of Secs. 2.5.4-2.5.5)
  void Validate(std::string_view what) const;  // throws qtune::InvalidInput
};

// Expected outcomes of one evaluation. Anything but kOk carries a finite penalty cost (never an exception, never
// infinity), so every solver can rank it.
enum class EvalStatus {
  kOk,
  kSimulationFailed,  // non-finite state, step-size underflow, RHS-call cap
  kSynthesisFailed,   // no stabilizing Riccati solution etc.
  kInvalidPoint,      // x outside the problem's domain (e.g. a non-finite component)
  kMetricUndefined,   // a metric the objective needs does not exist for this response (it never settles, ...)
  kPruned,            // stopped early, provably above the caller's prune_above: the cost is a lower bound > it
};
std::string_view EvalStatusName(EvalStatus s);
// The inverse of EvalStatusName; throws qtune::InvalidInput for another name.
EvalStatus ParseEvalStatus(std::string_view name);

// Named numbers of one evaluation: the parts of the cost and diagnostics (docs/model.md section 4 names). Stored inline,
// so an evaluation allocates nothing for them (the objective is a hot path, docs/architecture.md): at most kCapacity
// entries, names of at most kMaxNameLength characters, copied in (any string may be passed). Exceeding either is
// misuse and throws qtune::InvalidInput naming the metric. Iteration is in insertion order:
//   for (const auto& [name, value] : evaluation.metrics) ...
class Metrics {
 public:
  static constexpr int kCapacity = 16;
  static constexpr std::size_t kMaxNameLength = 31;
  struct Item {
    std::string_view name;
    double value;
  };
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

  void Set(std::string_view name, double value);  // inserts, or overwrites an entry of the same name
  std::optional<double> Find(std::string_view name) const;
  bool Contains(std::string_view name) const { return Find(name).has_value(); }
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

struct Evaluation {
  double cost = std::numeric_limits<double>::quiet_NaN();  // finite for every status
  EvalStatus status = EvalStatus::kOk;
  Metrics metrics;
};

// Scratch state of one worker for one problem (the Model/Data split of Pinocchio: the Problem is immutable and
// shared by every thread; a Workspace belongs to one thread at a time and is passed to each evaluation it runs,
// so buffers keep their capacity and the hot path allocates nothing). Problems derive their own.
class Workspace {
 public:
  virtual ~Workspace() = default;
};

class Problem {
 public:
  virtual ~Problem() = default;
  virtual std::string Name() const = 0;
  virtual Bounds GetBounds() const = 0;
  virtual std::vector<std::string> ParameterNames() const = 0;
  // Number of decision variables; override to avoid building ParameterNames() on every Evaluate.
  virtual int Dimension() const { return static_cast<int>(ParameterNames().size()); }
  // Checks x (size, finiteness) and calls DoEvaluate. Safe to call concurrently from several threads: a Problem
  // is immutable after construction. Throws qtune::InvalidInput for a wrong size; a non-finite x gives
  // kInvalidPoint with the problem's failure penalty.
  Evaluation Evaluate(const Vector& x) const;
  // The same with the caller's workspace, made by this problem's MakeWorkspace (or null: as Evaluate(x)). The
  // workspace must not be in use by another thread during the call. The Evaluator keeps one per worker.
  // prune_above: the caller only needs the cost if it is <= prune_above (PSO: the particle's best). A problem
  // that can prove early that the cost will exceed it may stop and return kPruned with a finite cost that is a
  // lower bound of the true one and > prune_above; any other evaluation is exact. +infinity: never prune; NaN
  // throws qtune::InvalidInput. Only with a workspace (the Evaluator's path).
  Evaluation Evaluate(const Vector& x, Workspace* workspace,
                      double prune_above = std::numeric_limits<double>::infinity()) const;
  // A fresh workspace for one worker; nullptr (the default) for problems that need none. Results never depend on
  // the workspace or on what it held before: a workspace is scratch space, not state.
  virtual std::unique_ptr<Workspace> MakeWorkspace() const;
  // The finite cost given to failed evaluations.
  virtual double FailurePenalty() const { return 1e6; }

 private:
  // Evaluates a checked point (right size, finite). DoEvaluateIn gets the workspace and prune_above of
  // Evaluate(x, workspace, prune_above); its default ignores both. A problem with a workspace overrides both
  // (DoEvaluate with a temporary workspace).
  virtual Evaluation DoEvaluate(const Vector& x) const = 0;
  virtual Evaluation DoEvaluateIn(const Vector& x, Workspace& workspace, double prune_above) const;
};

}  // namespace qtune::opt
