// A study's storage: one SQLite database, DIR/study.db (schema: docs/studies.md).
//
// Durability. The database is in WAL mode with synchronous=FULL; a finished run is written with its whole trace
// in one transaction, so a kill -9 (or a power cut) at any moment leaves every committed run intact and no run
// half-written: a run is in the runs table with status 'finished' exactly when all its evaluations are.
// One writer. A store opened for writing holds an exclusive lock on DIR/study.lock (flock, released by the
// kernel when the process dies, so a killed run never leaves a stale lock); a second writer on the same DIR is
// refused with a message. Readers (status, report, export) take no lock and may read while a study runs.
// Errors: a DIR that is a file, an unwritable DIR, a corrupt or foreign database, a database of another
// specification: qtune::InvalidInput with one line naming the path. No study table is created or changed
// before the checks pass, but a refused open may leave DIR and DIR/study.lock (made first), and an existing
// database is switched to WAL journal mode before it is checked (a no-op for a qtune study, which is in WAL
// mode already). A new database killed before its schema commits is an empty or header-only file, which the
// next open takes for a new study.
// Every SQLite failure later (a full disk, an I/O error) is qtune::InvalidInput naming <DIR>/study.db with
// SQLite's message; a write that fails is rolled back whole. SQLite's busy timeout is 10 s: a statement that
// finds the database locked by another connection waits that long before failing.
// Thread safety: a StudyStore is used from one thread at a time (the runner serializes its writes).
// (Its SQLite connection is opened without SQLite's own mutex.) Several processes may read one study at once.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "qtune/study/study.h"

struct sqlite3;

namespace qtune::study {

// What a study database holds besides its runs: the specification and its resolved plan.
// The tables meta, problems, optimizers and plan of docs/studies.md "The database"; written once, when the
// database is created, and never changed.
struct StudyLayout {
  std::string name;
  std::string spec_text;      // StudySpec::text
  std::string spec_sha256;    // StudySpec::sha256: the study's identity
  std::string qtune_version;  // of the qtune that created the database
  struct Problem {
    std::string label, name;
    long budget = 0;
    int dimension = 0;
    std::vector<std::string> parameter_names;
    std::string cost_unit;   // opt::Problem::CostUnit(): "" dimensionless, "m" for d2-rmse
    std::string definition;  // opt::Problem::Definition(); "" in a study made before qtune stored it
  };
  struct Optimizer {
    std::string label, name;
    int population = 0;
  };
  std::vector<Problem> problems;
  std::vector<Optimizer> optimizers;
  std::vector<RunKey> plan;  // every run of the study, by run_id
};
// The layout of a prepared study (asks each problem for its Dimension() and ParameterNames()), for
// OpenForWriting.
StudyLayout LayoutOf(const PreparedStudy& study);

// An open study database. Owns its SQLite connection and, when opened for writing, the lock (both released
// by the destructor, or by the kernel if the process dies). Made only by the two Open functions.

class StudyStore {
 public:
  // Opens DIR/study.db for adding runs, creating DIR and the database (from `layout`) if needed. An existing
  // database holds the same specification (SHA-256), or one that `layout` continues: a study grows by
  // problems, optimizers and seeds. Then every stored run is kept (renumbered to the new plan's run ids, with
  // its evaluations) and only the new runs are pending. A specification that drops a problem, an optimizer or
  // a seed, or changes a kept one's name, budget, parameters or population, is refused, naming what changed.
  // The messages, in the order of the checks: "<DIR>: exists and is not a directory", "<DIR>/study.db: exists
  // and is not a file", "<DIR>: cannot create the study directory (...)", "<DIR>/study.lock: cannot create
  // the lock file (...)", "<DIR>: the study is in use by another qtune process (lock ... is held)", "<db>:
  // not a qtune study database ...", "<db>: schema version 2 (this qtune reads 1)", "<DIR>: holds study 'a'
  // (sha256
  // ...), which the specification of 'b' does not continue: problem 'pid': its budget changed from 600 to 300
  // (...)", "<DIR>: the stored plan has N runs, the specification M". A new study's schema, specification and
  // plan are one transaction, and so is a growth (a kill leaves the study as it was before).
  static std::unique_ptr<StudyStore> OpenForWriting(const std::filesystem::path& dir, const StudyLayout& layout);
  // Opens an existing study for reading (status, report, export, merge inputs).
  // Takes no lock and changes nothing (a writable database is opened read-write only because SQLite's WAL index
  // needs it). Throws qtune::InvalidInput "<DIR>: no such study directory", "<DIR>: is not a directory", "<DIR>:
  // no study here (<DIR>/study.db is missing)" (also for an empty file), or a corrupt or foreign database's
  // message as above. While a writer runs, a reader sees committed runs only.
  static std::unique_ptr<StudyStore> OpenForReading(const std::filesystem::path& dir);
  ~StudyStore();
  StudyStore(const StudyStore&) = delete;
  StudyStore& operator=(const StudyStore&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  const StudyLayout& layout() const { return layout_; }

  // run_ids with status 'finished', ascending.
  std::vector<long> FinishedRunIds() const;
  // Writes one run (and, if finished, its trace) in one transaction, replacing a failed row of the same run_id.
  // A finished run is never overwritten: writing it again is an error unless the records are identical
  // (wall times aside), which is what merging needs.
  // The trace written is r.trace whatever the status (ExecuteRun's failed records have none). Throws
  // qtune::InvalidInput "StudyStore::WriteRun: run_id outside the plan", "<db>: run 7 is (pid, pso, seed 3) in
  // the plan, not (...)" (problem, optimizer or seed differ; budget and population are not compared), "<db>:
  // run 7 (pid, pso, seed 3) is stored with another result" (a finished row and a different record: a failed
  // record over a finished run included), or an SQLite failure; the database is then unchanged. An identical
  // record over a finished run changes nothing. Only on a store from OpenForWriting: one from OpenForReading
  // holds no lock, and this does not check which it is. Non-finite metric values are stored as null.
  void WriteRun(const RunRecord& r);
  // Every stored run (finished and failed) by run_id; with_trace: also their evaluations.
  // Read back exactly (doubles bit for bit; a stored null reads as NaN). A run stored without best parameters
  // (a failed one) gets the layout's parameter_names; ExecuteRun's failed runs have no trace. Throws
  // qtune::InvalidInput for a query that fails or a stored x that is not a JSON array.
  std::vector<RunRecord> LoadRuns(bool with_trace) const;
  // The same for one run; nullopt if the store holds none for run_id.
  std::optional<RunRecord> LoadRun(long run_id, bool with_trace) const;
  // The SQLite connection, for queries of one's own (read them only: writes bypass the checks above).
  // Owned by the store: do not close it; valid while the store lives; the store's thread rule applies.
  sqlite3* db_handle() const { return db_; }

 private:
  StudyStore() = default;
  void Exec(const char* sql) const;
  std::filesystem::path dir_;
  std::filesystem::path db_path_;
  sqlite3* db_ = nullptr;
  int lock_fd_ = -1;
  StudyLayout layout_;
};

// finished / total per (problem, optimizer), in specification order.
struct StatusRow {
  std::string problem, optimizer;  // labels
  // Runs of the plan; stored as finished; stored as failed (retried on resume). Not stored: total - both.
  long total = 0, finished = 0, failed = 0;
};
// One row per (problem, optimizer) pair, problem-major, from the plan and one query of the runs table
// (qtune::InvalidInput if it fails). Safe while a study runs in another process.
std::vector<StatusRow> StudyStatus(const StudyStore& store);

// Merges the studies in `inputs` (shards of one specification) into `out` (created, or an existing study of the
// same specification). The inputs are checked against each other before `out` is touched: differing
// specifications are an error naming both. A run finished in two places must have the same result
// (SameResult), else the error names it; a failed run is taken only where neither an input nor `out` has it
// finished. Precisely: the inputs are opened for reading and compared with each other (specification, then every
// finished run) before `out` is opened; `out` is then opened for writing (with the first input's layout, taking
// its lock) and each run is written in its own transaction. A finished run of `out` itself that differs from an
// input's is found only while writing: the error then leaves the runs written before it in `out`. Merging
// again changes nothing. Throws qtune::InvalidInput: "study merge: no input directories", "<A> holds study
// 'x' (sha256 ...), <B> holds 'y' (sha256 ...): only shards of one specification can be merged", "run 7 (pid,
// pso, seed 3) differs between <A> and <B>", or the Open and WriteRun errors.
struct MergeResult {
  long finished = 0;    // finished runs in `out` afterwards
  long total = 0;       // runs of the plan
  long duplicates = 0;  // identical copies skipped
};
MergeResult MergeStudies(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out);

// Whether two records of one run are the same result: every column of runs and evaluations but the wall times.
// Doubles compare exactly, except that any two non-finite best_metrics values are equal (the store keeps
// them as null). parameter_names are not compared. Pure; never throws.
bool SameResult(const RunRecord& a, const RunRecord& b);

}  // namespace qtune::study
