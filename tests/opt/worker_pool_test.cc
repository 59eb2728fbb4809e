// The persistent worker pool (qtune/opt/worker_pool.h) and the Evaluator's workspaces: every worker runs each
// batch once, threads live across batches, exceptions reach the caller, and worker w always gets workspace w.
#include "qtune/opt/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "qtune/core/error.h"
#include "qtune/opt/solver.h"

namespace qtune::opt {
namespace {

TEST(WorkerPool, RunsEachWorkerOncePerBatchOnThreadsThatPersist) {
  WorkerPool pool(3);
  ASSERT_EQ(pool.size(), 3);
  std::vector<std::set<std::thread::id>> ids(3);
  std::mutex m;
  for (int batch = 0; batch < 50; ++batch) {
    std::vector<int> calls(3, 0);
    pool.Run([&](int w) {
      ++calls[static_cast<std::size_t>(w)];
      std::lock_guard lock(m);
      ids[static_cast<std::size_t>(w)].insert(std::this_thread::get_id());
    });
    EXPECT_EQ(calls, (std::vector<int>{1, 1, 1})) << "batch " << batch;
  }
  // The same three threads for all 50 batches, worker 0 being the caller.
  for (const auto& s : ids) EXPECT_EQ(s.size(), 1u);
  EXPECT_EQ(*ids[0].begin(), std::this_thread::get_id());
  EXPECT_NE(*ids[1].begin(), *ids[2].begin());
  EXPECT_NE(*ids[1].begin(), std::this_thread::get_id());
}

TEST(WorkerPool, OneThreadRunsOnTheCaller) {
  WorkerPool pool(1);
  std::thread::id id;
  pool.Run([&](int w) {
    EXPECT_EQ(w, 0);
    id = std::this_thread::get_id();
  });
  EXPECT_EQ(id, std::this_thread::get_id());
}

TEST(WorkerPool, AnExceptionOfAnyWorkerReachesTheCallerAndThePoolGoesOn) {
  WorkerPool pool(2);
  EXPECT_THROW(pool.Run([](int w) {
                 if (w == 1) throw std::runtime_error("worker 1");
               }),
               std::runtime_error);
  EXPECT_THROW(pool.Run([](int w) {
                 if (w == 0) throw std::logic_error("caller");
               }),
               std::logic_error);
  std::atomic<int> calls{0};
  pool.Run([&](int) { ++calls; });
  EXPECT_EQ(calls.load(), 2);
}

TEST(WorkerPool, ConcurrentRunsFromTwoThreadsTakeTurns) {
  WorkerPool pool(2);
  std::atomic<int> inside{0}, most{0}, total{0};
  auto batch = [&] {
    for (int k = 0; k < 200; ++k) {
      pool.Run([&](int) {
        const int now = ++inside;
        int m = most.load();
        while (now > m && !most.compare_exchange_weak(m, now)) {
        }
        ++total;
        --inside;
      });
    }
  };
  std::thread a(batch), b(batch);
  a.join();
  b.join();
  EXPECT_EQ(total.load(), 2 * 200 * 2);
  EXPECT_LE(most.load(), 2);  // never more than one batch's two workers at once
}

TEST(WorkerPool, RejectsABadThreadCount) {
  EXPECT_THROW(WorkerPool(0), InvalidInput);
  EXPECT_THROW(WorkerPool(1025), InvalidInput);
}

// Records which workspace each evaluation got and on which thread.
class WorkspaceProbe : public Problem {
 public:
  struct Scratch final : Workspace {
    int id = 0;
    std::set<std::thread::id> threads;
  };
  std::string Name() const override { return "probe"; }
  Bounds GetBounds() const override { return {Vector::Constant(1, -1.0), Vector::Constant(1, 1.0)}; }
  std::vector<std::string> ParameterNames() const override { return {"a"}; }
  std::unique_ptr<Workspace> MakeWorkspace() const override {
    auto w = std::make_unique<Scratch>();
    w->id = ++made;
    return w;
  }
  mutable std::atomic<int> made{0};
  mutable std::atomic<int> without{0};
  mutable std::mutex m;
  mutable std::vector<Scratch*> seen;  // valid while the Evaluator that owns them lives
  mutable std::set<std::thread::id> threads;

 private:
  Evaluation DoEvaluate(const Vector& x) const override {
    ++without;
    Evaluation e;
    e.cost = x[0];
    return e;
  }
  Evaluation DoEvaluateIn(const Vector& x, Workspace& workspace, double) const override {
    auto& s = static_cast<Scratch&>(workspace);
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    {
      std::lock_guard lock(m);
      s.threads.insert(std::this_thread::get_id());
      seen.push_back(&s);
      threads.insert(std::this_thread::get_id());
    }
    Evaluation e;
    e.cost = x[0] * x[0];
    return e;
  }
};

TEST(Evaluator, OneWorkspacePerWorkerMadeOnceAndNeverShared) {
  WorkspaceProbe p;
  Evaluator ev(p, 1000, 2, nullptr);
  std::vector<Vector> xs(20, Vector::Constant(1, 0.5));
  for (int batch = 0; batch < 10; ++batch) ev.EvaluateBatch(xs);
  ev.Evaluate(Vector::Constant(1, 0.25));
  EXPECT_EQ(p.made.load(), 2);     // one per worker, for the whole run
  EXPECT_EQ(p.without.load(), 0);  // every evaluation got its workspace
  std::set<WorkspaceProbe::Scratch*> workspaces(p.seen.begin(), p.seen.end());
  EXPECT_LE(workspaces.size(), 2u);  // (a loaded machine may leave one worker without an item)
  for (auto* w : workspaces) EXPECT_EQ(w->threads.size(), 1u) << "workspace " << w->id << " used by two threads";
  EXPECT_EQ(p.seen.size(), 201u);
}

TEST(Evaluator, ASharedPoolServesRunAfterRun) {
  WorkerPool pool(2);
  WorkspaceProbe p;
  for (int run = 0; run < 3; ++run) {
    Evaluator ev(p, 10, 1, nullptr, 0.0, &pool);  // the pool's size, not 1, is the thread count
    ev.EvaluateBatch(std::vector<Vector>(10, Vector::Constant(1, 0.5)));
    EXPECT_EQ(ev.used(), 10);
  }
  EXPECT_LE(p.threads.size(), 2u);  // the caller and the pool's one thread, for all three runs
  EXPECT_EQ(p.made.load(), 6);    // workspaces are per run (per problem), threads per pool
}

}  // namespace
}  // namespace qtune::opt
