// Running a study: every run of the plan that is not finished in the store, on worker threads of this process
// (RunStudy), or handed out to MPI ranks (RunStudyMpi, mpi.h). Resuming is running again: finished runs are
// skipped, failed and unstarted ones run.
//
// Each record is stored as it arrives (RunStudy: on the calling thread; RunStudyMpi: on rank 0's), in its own
// transaction (store.h), so an interruption at any moment loses only the runs in flight. Results do not depend
// on threads or shards (study.h); only wall times and the order in which records are stored do.
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "qtune/study/store.h"
#include "qtune/study/study.h"

namespace qtune::study {

// Which runs a process takes: those with run_id % count == index (a cluster job array's task index).
// Valid: 1 <= count <= 100000, 0 <= index < count; ParseShard checks text, RunStudy the struct it is given
// (Contains itself does not check: a count of 0 there is a division by zero, a bug). Each shard writes its
// own study directory; MergeStudies (store.h) joins them.
struct Shard {
  int index = 0;
  int count = 1;
  bool Contains(long run_id) const { return run_id % count == index; }
};
// Parses "I/N" with 0 <= I < N <= 100000; throws qtune::InvalidInput naming the text otherwise.
// The messages: "shard '<text>': expected I/N with whole numbers, e.g. 0/4" and "shard '<text>': needs 0 <= I
// < N <= 100000".
Shard ParseShard(const std::string& text);

// The runs of `shard` that the store does not hold as finished, in run_id order.
// Failed runs are pending again. `store` must hold this study (OpenForWriting checked the specification); it
// is queried once. Throws qtune::InvalidInput if the query fails.
std::vector<RunKey> PendingRuns(const PreparedStudy& study, const StudyStore& store, Shard shard);

// What RunStudyOptions::on_progress sees after each stored run (RunStudy and RunStudyMpi).
struct StudyProgress {
  long finished = 0;        // finished runs of the shard (stored before this call included)
  long total = 0;           // runs of the shard
  long failed = 0;          // runs that failed in this call
  double elapsed_s = 0.0;   // since RunStudy started
  // [s]: elapsed x (budgets of the runs left) / (budgets of the runs stored in this call); nullopt before the
  // first. Budgets, not evaluations: a run that converged early counts in full.
  std::optional<double> eta_s;  // from the budgets left and the evaluation rate of this call
  const RunRecord* last = nullptr;  // the run just stored; valid only during the callback
};

struct RunStudyOptions {
  // Threads of this process. Runs are the unit of parallelism: min(threads, pending) runs at a time, each on
  // threads / (runs at a time) evaluation threads, so both a study of many runs and a single long run keep every
  // thread busy. The results do not depend on it.
  int threads = 1;
  // The runs to take (default 0/1: all of them).
  Shard shard;
  // Called on the calling thread after each stored run.
  // May be empty. It must not throw: an exception from it leaves RunStudy while its worker threads still run,
  // which terminates the program (std::thread is destroyed joinable).
  std::function<void(const StudyProgress&)> on_progress;
};

struct RunStudyResult {
  long total = 0;             // runs of the shard
  long already_finished = 0;  // before this call
  long ran = 0;               // runs executed by this call
  long failed = 0;            // of those, failed
  double wall_time_s = 0.0;
};

// Executes PendingRuns(study, store, options.shard) and stores each record in `store`, which must be the one
// OpenForWriting made for this study (its lock held). Runs are handed out dynamically to min(threads,
// pending) worker threads, each run on options.threads / that many evaluation threads (ExecuteRun); the
// calling thread only stores records and calls on_progress. A failed run is stored as such and counted; it
// does not stop the study. Throws qtune::InvalidInput "threads: must be >= 1" or "shard: needs 0 <= index <
// count" before anything runs. If storing a record fails, no further run starts, the runs in flight finish
// (their records are dropped), and the store's exception is rethrown; the runs stored before it stay. `study`
// and `store` are used only during the call.
RunStudyResult RunStudy(const PreparedStudy& study, StudyStore& store, const RunStudyOptions& options);

// The ETA helper shared by the engines: evaluations left / evaluations per second so far.
// = elapsed_s * evaluations_left / evaluations_done [s]; nullopt when evaluations_done <= 0 or elapsed_s <= 0.
std::optional<double> EstimateRemaining(double elapsed_s, long evaluations_done, long evaluations_left);

}  // namespace qtune::study
