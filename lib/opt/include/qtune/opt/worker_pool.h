// A fixed set of worker threads that live as long as the pool, for the Evaluator's batches (solver.h): a
// batch costs a wake-up and a join, not the creation of threads, and what a worker keeps between batches (its
// workspace: the candidate's parameter set and trajectory, opt::Workspace) stays warm, so an evaluation
// allocates nothing after a worker's first (docs/architecture.md "The hot path"). Nothing is thread-local.
//
// Ownership and threads: the pool owns its size() - 1 background threads; worker 0 is the thread that calls
// Run. Run may be called from any thread, one batch at a time (concurrent calls wait for each other), so one
// pool can serve several runs in turn (SolveOptions::pool). Destroying the pool joins its threads; it must
// not be destroyed during a Run.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace qtune::opt {

class WorkerPool {
 public:
  // threads >= 1 (1: no background thread, Run calls the task on the caller). Throws qtune::InvalidInput otherwise.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int size() const { return static_cast<int>(threads_.size()) + 1; }

  // Calls task(worker) once on each worker, worker = 0 .. size() - 1 (0 on the calling thread), and returns when
  // all calls have returned. If calls throw, the first exception (in time) is rethrown here after all returned.
  // The task is referenced, not copied: nothing is allocated.
  template <class Task>
  void Run(Task&& task) {
    using T = std::remove_reference_t<Task>;
    RunErased(
        [](void* context, int worker) { (*static_cast<T*>(context))(worker); },
        const_cast<void*>(static_cast<const void*>(&task)));
  }

 private:
  using Trampoline = void (*)(void*, int);
  void RunErased(Trampoline call, void* context);
  void Loop(int worker);
  void Call(int worker);

  std::vector<std::thread> threads_;
  std::mutex run_mutex_;  // one batch at a time
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::uint64_t generation_ = 0;  // incremented for each batch; workers run the batch they have not seen yet
  int pending_ = 0;               // background workers still in the current batch
  bool stop_ = false;
  Trampoline call_ = nullptr;
  void* context_ = nullptr;
  std::exception_ptr error_;
};

}  // namespace qtune::opt
