#include "qtune/study/runner.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "keeper.h"
#include "qtune/core/error.h"

namespace qtune::study {

Shard ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  auto number = [&](std::string_view s, int* out) {
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
    return ec == std::errc() && p == s.data() + s.size() && !s.empty();
  };
  Shard s;
  if (slash == std::string::npos || !number(std::string_view(text).substr(0, slash), &s.index) ||
      !number(std::string_view(text).substr(slash + 1), &s.count))
    throw InvalidInput(fmt::format("shard '{}': expected I/N with whole numbers, e.g. 0/4", text));
  if (s.count < 1 || s.count > 100000 || s.index < 0 || s.index >= s.count)
    throw InvalidInput(fmt::format("shard '{}': needs 0 <= I < N <= 100000", text));
  return s;
}

std::vector<RunKey> PendingRuns(const PreparedStudy& study, const StudyStore& store, Shard shard) {
  const std::vector<long> done = store.FinishedRunIds();
  const std::set<long> finished(done.begin(), done.end());
  std::vector<RunKey> pending;
  for (const RunKey& k : study.runs()) {
    if (shard.Contains(k.run_id) && !finished.count(k.run_id)) pending.push_back(k);
  }
  return pending;
}

std::optional<double> EstimateRemaining(double elapsed_s, long evaluations_done, long evaluations_left) {
  if (evaluations_done <= 0 || elapsed_s <= 0.0) return std::nullopt;
  return elapsed_s * static_cast<double>(evaluations_left) / static_cast<double>(evaluations_done);
}

RunStudyResult RunStudy(const PreparedStudy& study, StudyStore& store, const RunStudyOptions& options) {
  Require(options.threads >= 1, "threads", "must be >= 1");
  Require(options.shard.count >= 1 && options.shard.index >= 0 && options.shard.index < options.shard.count,
          "shard", "needs 0 <= index < count");
  const std::vector<RunKey> pending = PendingRuns(study, store, options.shard);
  internal::RecordKeeper keeper(store, options, pending, study);
  if (pending.empty()) return keeper.Finish();

  const int slots = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options.threads), pending.size()));
  const int threads_per_run = std::max(1, options.threads / slots);

  // Workers execute runs; the calling thread stores them (the store has one user) and reports progress.
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<RunRecord> done;
  int workers_left = slots;
  auto work = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= pending.size()) break;
      RunRecord r = ExecuteRun(study, pending[i], threads_per_run);
      std::lock_guard<std::mutex> lock(mutex);
      done.push_back(std::move(r));
      ready.notify_one();
    }
    std::lock_guard<std::mutex> lock(mutex);
    --workers_left;
    ready.notify_one();
  };
  std::vector<std::thread> pool;
  for (int w = 0; w < slots; ++w) pool.emplace_back(work);
  for (;;) {
    std::unique_lock<std::mutex> lock(mutex);
    ready.wait(lock, [&] { return !done.empty() || workers_left == 0; });
    if (done.empty()) break;
    RunRecord r = std::move(done.front());
    done.pop_front();
    lock.unlock();
    if (!keeper.Keep(r)) next.store(pending.size());  // a store failure: no new runs, drain those in flight
  }
  for (auto& t : pool) t.join();
  return keeper.Finish();
}

}  // namespace qtune::study
