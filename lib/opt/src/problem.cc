#include "qtune/opt/problem.h"

#include <cmath>

#include <fmt/format.h>

#include "qtune/core/error.h"
#include "qtune/core/text.h"

namespace qtune::opt {

bool Bounds::Contains(const Vector& x) const {
  if (x.size() != lower.size()) return false;
  return (x.array() >= lower.array()).all() && (x.array() <= upper.array()).all();
}

Vector Bounds::Project(const Vector& x) const { return x.cwiseMax(lower).cwiseMin(upper); }

void Bounds::Validate(std::string_view what) const {
  if (lower.size() == 0 || lower.size() != upper.size())
    throw InvalidInput(fmt::format("{}: bounds need equal, non-zero sizes (got {} and {})", what, lower.size(),
                                   upper.size()));
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] < upper[i]))
      throw InvalidInput(fmt::format("{}: bound {} must satisfy finite lower < upper, got [{}, {}]", what, i, lower[i],
                                     upper[i]));
  }
}

int Metrics::IndexOf(std::string_view name) const {
  for (int i = 0; i < size_; ++i) {
    if (Name(i) == name) return i;
  }
  return -1;
}

void Metrics::Set(std::string_view name, double value) {
  if (const int i = IndexOf(name); i >= 0) {
    values_[static_cast<std::size_t>(i)] = value;
    return;
  }
  if (name.empty() || name.size() > kMaxNameLength)
    throw InvalidInput(fmt::format("metric '{}': a name needs 1 to {} characters", name, kMaxNameLength));
  if (size_ == kCapacity)
    throw InvalidInput(fmt::format("metric '{}': an evaluation holds at most {} metrics", name, kCapacity));
  const auto k = static_cast<std::size_t>(size_++);
  name.copy(names_[k].data(), name.size());
  lengths_[k] = static_cast<std::uint8_t>(name.size());
  values_[k] = value;
}

std::optional<double> Metrics::Find(std::string_view name) const {
  const int i = IndexOf(name);
  if (i < 0) return std::nullopt;
  return values_[static_cast<std::size_t>(i)];
}

double Metrics::At(std::string_view name) const {
  const int i = IndexOf(name);
  if (i < 0) throw InvalidInput(fmt::format("no metric '{}' in this evaluation", name));
  return values_[static_cast<std::size_t>(i)];
}

std::string_view EvalStatusName(EvalStatus s) {
  switch (s) {
    case EvalStatus::kOk: return "ok";
    case EvalStatus::kSimulationFailed: return "simulation_failed";
    case EvalStatus::kSynthesisFailed: return "synthesis_failed";
    case EvalStatus::kInvalidPoint: return "invalid_point";
    case EvalStatus::kMetricUndefined: return "metric_undefined";
    case EvalStatus::kPruned: return "pruned";
  }
  return "unknown";
}

EvalStatus ParseEvalStatus(std::string_view name) {
  for (const EvalStatus s : {EvalStatus::kOk, EvalStatus::kSimulationFailed, EvalStatus::kSynthesisFailed,
                             EvalStatus::kInvalidPoint, EvalStatus::kMetricUndefined, EvalStatus::kPruned})
    if (name == EvalStatusName(s)) return s;
  throw InvalidInput(fmt::format("unknown evaluation status '{}'", Printable(name)));
}

Evaluation Problem::Evaluate(const Vector& x) const { return Evaluate(x, nullptr); }

Evaluation Problem::Evaluate(const Vector& x, Workspace* workspace, double prune_above) const {
  const int n = Dimension();
  if (x.size() != n)
    throw InvalidInput(fmt::format("problem {}: decision vector has {} entries, expected {}", Name(), x.size(), n));
  if (!x.allFinite()) {
    Evaluation e;
    e.cost = FailurePenalty();
    e.status = EvalStatus::kInvalidPoint;
    return e;
  }
  Require(!std::isnan(prune_above), "Problem::Evaluate: prune_above", "is NaN");
  Evaluation e = workspace ? DoEvaluateIn(x, *workspace, prune_above) : DoEvaluate(x);
  // A problem must never hand a solver a non-finite cost (docs/model.md section 5): that is a bug in the problem.
  if (!std::isfinite(e.cost)) {
    e.cost = FailurePenalty();
    if (e.status == EvalStatus::kOk) e.status = EvalStatus::kSimulationFailed;
  }
  return e;
}

std::unique_ptr<Workspace> Problem::MakeWorkspace() const { return nullptr; }

std::string Problem::Definition() const {
  // {"name": Name()} with the name as a JSON string (lib/opt sees no JSON library: the few escapes by hand).
  std::string out = "{\"name\": \"";
  for (const char c : Name()) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<unsigned>(static_cast<unsigned char>(c)));
    } else {
      out += c;
    }
  }
  return out + "\"}";
}

Evaluation Problem::DoEvaluateIn(const Vector& x, Workspace&, double) const { return DoEvaluate(x); }

}  // namespace qtune::opt
