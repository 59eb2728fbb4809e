#include "refiner_support.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace qtune::solvers::internal {

opt::Vector StartPoint(const opt::Evaluator& evaluator, const opt::SolveOptions& options) {
  const opt::Bounds& box = evaluator.bounds();
  if (!options.initial_points.empty()) return box.Project(options.initial_points.front());
  if (evaluator.has_best()) return box.Project(evaluator.best_x());
  return 0.5 * (box.lower + box.upper);
}

double ProbeStep(const opt::Vector& x, const opt::Bounds& box, int j, const FiniteDifferenceOptions& options) {
  const double width = box.upper[j] - box.lower[j];
  const double h = options.relative_step * std::max(std::abs(x[j]), options.range_fraction * width);
  const double room_up = box.upper[j] - x[j];
  const double room_down = x[j] - box.lower[j];
  double step = 0.0;
  if (h <= room_up) {
    step = h;
  } else if (h <= room_down) {
    step = -h;
  } else {
    step = room_up >= room_down ? room_up : -room_down;  // a box narrower than 2h: the larger side, shortened
  }
  // The perturbation actually represented in floating point.
  const double probe = x[j] + step;
  return probe - x[j];
}

std::optional<KnownCost> CostCache::Find(const opt::Vector& x) const {
  for (const auto& [point, known] : entries_) {
    if (point.size() == x.size() && point == x) return known;
  }
  return std::nullopt;
}

void CostCache::Insert(const opt::Vector& x, KnownCost known) {
  if (capacity_ == 0 || Find(x)) return;
  entries_.emplace_front(x, known);
  if (entries_.size() > capacity_) entries_.pop_back();
}

long ProbeEvaluationsNeeded(const opt::Vector& x, const CostCache& cache) {
  return static_cast<long>(x.size()) + (cache.Find(x) ? 0L : 1L);
}

ProbeResult EvaluateProbes(opt::Evaluator& evaluator, const opt::Vector& x, const FiniteDifferenceOptions& options,
                           CostCache& cache, Probes* out) {
  const int n = static_cast<int>(x.size());
  const std::optional<KnownCost> cached = cache.Find(x);
  if (cached && !cached->ok) return ProbeResult::kFailed;
  const long needed = n + (cached ? 0 : 1);
  if (evaluator.remaining() < needed || evaluator.TimeLimitReached()) return ProbeResult::kRefused;

  std::vector<opt::Vector> batch;
  batch.reserve(static_cast<std::size_t>(needed));
  if (!cached) batch.push_back(x);
  out->step.resize(n);
  for (int j = 0; j < n; ++j) {
    opt::Vector probe = x;
    out->step[j] = ProbeStep(x, evaluator.bounds(), j, options);
    probe[j] = x[j] + out->step[j];
    batch.push_back(std::move(probe));
  }
  const std::vector<opt::Evaluation> results = evaluator.EvaluateBatch(batch);
  if (!cached && !results.empty()) cache.Insert(x, results[0]);
  if (static_cast<long>(results.size()) < needed) return ProbeResult::kRefused;
  if (!cached && results[0].status != opt::EvalStatus::kOk) return ProbeResult::kFailed;

  const std::size_t first_probe = cached ? 0 : 1;
  out->base_cost = cached ? cached->cost : results[0].cost;
  out->base_was_cached = cached.has_value();
  out->cost.resize(n);
  std::vector<int> failed;
  for (int j = 0; j < n; ++j) {
    const opt::Evaluation& e = results[first_probe + static_cast<std::size_t>(j)];
    out->cost[j] = e.cost;
    if (e.status != opt::EvalStatus::kOk) failed.push_back(j);
  }
  if (failed.empty()) return ProbeResult::kOk;

  // The other side for each failed probe: a backward (or forward) difference of the same length.
  const opt::Bounds& box = evaluator.bounds();
  std::vector<opt::Vector> mirrors;
  for (const int j : failed) {
    const double mirrored = x[j] - out->step[j];
    if (mirrored < box.lower[j] || mirrored > box.upper[j] || mirrored == x[j]) return ProbeResult::kFailed;
    opt::Vector probe = x;
    probe[j] = mirrored;
    mirrors.push_back(std::move(probe));
  }
  if (evaluator.remaining() < static_cast<long>(mirrors.size()) || evaluator.TimeLimitReached())
    return ProbeResult::kFailed;
  const std::vector<opt::Evaluation> again = evaluator.EvaluateBatch(mirrors);
  if (again.size() < mirrors.size()) return ProbeResult::kRefused;
  for (std::size_t k = 0; k < failed.size(); ++k) {
    if (again[k].status != opt::EvalStatus::kOk) return ProbeResult::kFailed;
    const int j = failed[k];
    out->step[j] = mirrors[k][j] - x[j];
    out->cost[j] = again[k].cost;
  }
  return ProbeResult::kOk;
}

}  // namespace qtune::solvers::internal
