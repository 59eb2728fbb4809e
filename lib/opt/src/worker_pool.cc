#include "qtune/opt/worker_pool.h"

#include <fmt/format.h>

#include "qtune/core/error.h"

namespace qtune::opt {

WorkerPool::WorkerPool(int threads) {
  if (threads < 1 || threads > 1024)
    throw InvalidInput(fmt::format("WorkerPool: threads must be in [1, 1024], got {}", threads));
  threads_.reserve(static_cast<std::size_t>(threads - 1));
  for (int w = 1; w < threads; ++w) threads_.emplace_back([this, w] { Loop(w); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

void WorkerPool::Call(int worker) {
  try {
    call_(context_, worker);
  } catch (...) {
    std::lock_guard lock(mutex_);
    if (!error_) error_ = std::current_exception();
  }
}

void WorkerPool::Loop(int worker) {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    Call(worker);
    {
      std::lock_guard lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }
}

void WorkerPool::RunErased(Trampoline call, void* context) {
  std::lock_guard run_lock(run_mutex_);
  {
    std::lock_guard lock(mutex_);
    call_ = call;
    context_ = context;
    error_ = nullptr;
    pending_ = static_cast<int>(threads_.size());
    ++generation_;
  }
  wake_.notify_all();
  Call(0);
  std::exception_ptr error;
  {
    std::unique_lock lock(mutex_);
    done_.wait(lock, [&] { return pending_ == 0; });
    error = error_;
    error_ = nullptr;
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace qtune::opt
