// The distributed engine: a study run on the ranks of an MPI job (mpirun -np K qtune study run SPEC --out DIR).
// Rank 0 reads the specification, opens the store (the only process that touches the database), and hands runs
// out one at a time to whichever rank asks (dynamic scheduling: runs differ 100x in cost); it also runs
// runs itself on its own worker threads between messages. Every other rank prepares the same study from the
// specification text rank 0 broadcasts, executes the runs it is given and sends back their records
// (EncodeRunRecord: exact). A run's record does not depend on the rank that ran it, so -np K fills the same
// tables as -np 1 and as RunStudy.
// Built only where CMake finds MPI (OpenMPI from Debian); elsewhere MpiAvailable() is false and RunStudyMpi
// throws qtune::InvalidInput saying so.
// (So does MpiSession's constructor there: "this qtune was built without MPI (install libopenmpi-dev and
// rebuild)".)
//
// Threads: only the thread that calls RunStudyMpi calls MPI, and under MPI_THREAD_FUNNELED it must be the one
// that made the MpiSession. On rank 0 that thread polls for messages (sleeping 2 ms when idle, so that it
// leaves the core to the workers), stores records and calls on_progress; options.threads local threads run
// runs, each on one evaluation thread. Every other rank runs one run at a time on options.threads evaluation
// threads.
// Failures: rank 0 does everything that can fail on bad input (the specification, the catalog's names, opening
// the store) before it releases the other ranks; if that fails, it throws and the others throw PeerFailed. A
// rank that cannot prepare the study sends its message to rank 0, which prints it and aborts the job
// (MPI_Abort), as it does for a record that does not decode. A failed run is a record like any other. A store
// failure stops the handing out of runs; the records still arriving are dropped and the error is rethrown on
// rank 0 (as in RunStudy). MPI errors are std::runtime_error "MPI: <call> failed (code N)".
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "qtune/study/runner.h"

namespace qtune::study {

// True in a build with MPI (the engine below is real), false in one without (it is a stub that throws).
bool MpiAvailable();
// Whether this process was started by an MPI launcher (mpirun, mpiexec, srun with PMI/PMIx): the environment
// variables they set. A plain `qtune study run` does not initialize MPI at all.
// Precisely: OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK is set. In both builds; reads the environment only.
bool LaunchedByMpiLauncher();

// MPI_Init_thread on construction (MPI_THREAD_FUNNELED: only the main thread calls MPI), MPI_Finalize on
// destruction. One per process.
// rank() in [0, size()), over MPI_COMM_WORLD. A failing MPI return code throws std::runtime_error; the thread
// level MPI provides is not checked. Rank, size and finalize go through the PMPI_ (profiling) names: Debian's
// sequential MUMPS, linked in through Ipopt, exports MPI_ stubs that would shadow Open MPI's.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0;
  int size_ = 1;
};

// Thrown on ranks other than 0 when rank 0 failed (it printed why): the process should exit non-zero quietly.
// Also on a rank that could not prepare the study, after it sent rank 0 its reason.
class PeerFailed : public std::runtime_error {
 public:
  PeerFailed() : std::runtime_error("another MPI rank failed") {}
};

// Runs the study of `spec_text` (as read from `spec_source` on rank 0) into `dir` over the session's ranks.
// Returns the result on rank 0, nullopt on the other ranks. options.threads: worker threads of rank 0 and
// evaluation threads of each other rank's run; options.shard restricts the runs as in RunStudy;
// options.on_progress is called on rank 0.
// Collective: every rank must call it with the same spec_text, an equivalent catalog and the same options (the
// threads check, "threads: must be >= 1", comes before any message, so ranks that differ there would hang). Only
// rank 0 uses `dir`, which need exist on its file system only; it holds the store's lock for the call. The
// records, and so the database, are those RunStudy would write (ExecuteRun, encoded exactly); only the order in
// which they are stored differs. on_progress must not throw (as in RunStudy).
std::optional<RunStudyResult> RunStudyMpi(const MpiSession& session, const std::string& spec_text,
                                          const std::string& spec_source, const Catalog& catalog,
                                          const std::filesystem::path& dir, const RunStudyOptions& options);

}  // namespace qtune::study
