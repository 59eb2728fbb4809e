// Multi-seed optimization studies: problems x optimizers x seeds, run on one machine, on shards or on MPI ranks,
// stored run by run in SQLite, resumed after any interruption (docs/studies.md).
//
// A study is declared by a JSON specification (ParseStudySpec). Its runs are the triples (problem, optimizer,
// seed) in a fixed order: problem, then optimizer, then seed, as listed; a run's run_id is its index in that
// order. A run's result depends only on its problem, optimizer, seed, budget and population: never on the thread
// count, the shard layout, the MPI rank count or the order in which runs finish (the Evaluator's determinism,
// lib/opt/solver.h), so every way of running a study fills the same tables.
// Why studies: the paper compares optimizers on one run each and itself cautions (Sec. 2.5.3) that one seed is
// no evidence of superiority; a study repeats its design over many seeds (data/studies/paper.json) and reports
// the spread and rank tests (report.h). Budgets and populations default to the paper's (Sec. 2.5.3).
//
// This module sees only lib/opt: which names are problems and optimizers is decided by a Catalog the caller
// passes in (the qtune CLI passes problems::MakeProblem and solvers::MakeSolver).
//
// Use (examples/custom_study/main.cc does it against the installed package):
//   const PreparedStudy study(LoadStudySpec(file), catalog);      // every name resolved, every run planned
//   auto store = StudyStore::OpenForWriting(dir, LayoutOf(study));  // store.h: the database and its lock
//   RunStudy(study, *store, RunStudyOptions{.threads = 4});        // runner.h: resumes, skips finished runs
//   std::string text = ReportText(BuildReport(*store, 0.05));     // report.h
//
// Errors: a bad specification or name is qtune::InvalidInput with one line naming the source and the key (or
// the entry), raised before anything runs or is stored. Once runs execute, an exception inside a run (anything
// derived from std::exception) does not escape: ExecuteRun makes it a "failed" record (docs/studies.md
// "Failures"), retried on the next resume.
// Thread safety: ParseStudySpec is reentrant; PreparedStudy's constructor calls the Catalog on its own thread. A
// PreparedStudy is then shared, read-only, by the runners' threads, and ExecuteRun may run concurrently on it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/opt/problem.h"
#include "qtune/opt/solver.h"

namespace qtune::study {

// What names mean: the factories of problems and optimizers, and a problem's default budget. Each factory
// throws qtune::InvalidInput for a name it does not know (the message names the known ones). Called only while
// a study is prepared, on the calling thread.
// make_problem and make_solver are required (PreparedStudy throws without them); each returns a new, non-null
// object the PreparedStudy then owns. On MPI every rank prepares the study with its own Catalog, which must
// resolve the names the same way (problems::StudyCatalog does).
struct Catalog {
  std::function<std::unique_ptr<opt::Problem>(std::string_view name)> make_problem;
  std::function<std::unique_ptr<opt::Solver>(std::string_view name)> make_solver;
  // The budget of a problem the specification gives none for (qtune: 600, 300 for hinf, Sec. 2.5.3). Empty: 600.
  std::function<long(std::string_view name)> default_budget;
};

// One entry of "problems": a string NAME, or {"problem": NAME, "budget": N, "label": L}. Names and labels are
// non-empty, at most 200 bytes, without control characters (they appear in tables and file names).
struct ProblemEntry {
  std::string label;            // the name in results: "name", or the entry's "label"
  std::string name;             // as Catalog::make_problem takes it
  std::optional<long> budget;   // overrides the specification's budget
};
// One entry of "optimizers": a string NAME, or {"optimizer": NAME, "population": N, "label": L}.
struct OptimizerEntry {
  std::string label;                // the name in results (distinct within the list); defaults to `name`
  std::string name;                 // as Catalog::make_solver takes it
  std::optional<int> population;    // overrides the specification's population
};

// A parsed, validated specification (format: docs/studies.md). Limits: at most 10,000 problems, optimizers and
// seeds each and 10^7 runs in all; budgets in [1, 1e9]; populations in [2, 1e6]; seeds in [0, 2^63 - 1].
// Plain data; it resolves no names (PreparedStudy does).
struct StudySpec {
  // A name as ProblemEntry's. The optional "description" must be a string; it is not kept apart (it is in
  // `text`, and in the hash).
  std::string name;
  std::vector<ProblemEntry> problems;      // non-empty, labels distinct
  std::vector<OptimizerEntry> optimizers;  // non-empty, labels distinct
  std::vector<std::uint64_t> seeds;        // non-empty, distinct, as listed ({"count", "first"}: ascending)
  std::optional<long> budget;       // default budget of every problem
  std::optional<int> population;    // default population of every optimizer (else 30, Sec. 2.5.3)
  // Targets per problem label (ERT, success rates, ECDFs); a problem without an entry gets the default targets
  // of the report (docs/studies.md).
  // In the problem's cost units; each key a problem label; each list non-empty, finite, stored sorted ascending
  // without duplicates.
  std::map<std::string, std::vector<double>> targets;
  std::string text;  // the specification as given (the store keeps it: report and export re-parse it)
  // 64 lowercase hex digits. Reformatting the file keeps it; changing any value (the description too) changes
  // it, and with it the study: a store holds one specification (store.h).
  std::string sha256;   // of its canonical form (keys sorted, no white space): what identifies the study
};

// Parses and validates a specification; `source` names it in messages (a file path). Throws qtune::InvalidInput
// with one line naming the source and the key for malformed JSON, unknown or missing keys, wrong types, empty
// lists, duplicate or negative seeds, a budget of 0, duplicate labels.
// Also: duplicated JSON keys, non-integer counts, values outside the limits above, `first + count - 1` past
// 2^63 - 1, more than 10^7 runs, and a targets key that names no problem label. Names are not resolved here.
StudySpec ParseStudySpec(const std::string& text, const std::string& source);
// Reads `file` (at most 64 MiB; a directory or unreadable file is InvalidInput) and parses it, named by its path.
StudySpec LoadStudySpec(const std::filesystem::path& file);

// SHA-256 of a byte string, as 64 lowercase hex digits (OpenSSL's libcrypto).
// Throws std::runtime_error if OpenSSL fails (not an input error). Reentrant.
std::string Sha256Hex(std::string_view bytes);

// One run of the enumeration. budget (evaluations): the problem entry's, else the specification's, else
// Catalog::default_budget's, else 600. population: the optimizer entry's, else the specification's, else 30
// (Sec. 2.5.3).
struct RunKey {
  long run_id = 0;     // its index in PreparedStudy::runs(): problem-major, then optimizer, then seed
  int problem = 0;     // index into StudySpec::problems
  int optimizer = 0;   // index into StudySpec::optimizers
  std::uint64_t seed = 0;
  long budget = 0;
  int population = 30;
};

// A specification with its names resolved: every problem and optimizer built once (so an unknown name fails
// before anything runs), every run's options validated against its problem. Immutable and shared by the
// workers: Problem::Evaluate and Solver::Solve are safe to call concurrently.
class PreparedStudy {
 public:
  // Throws qtune::InvalidInput "PreparedStudy: the catalog needs make_problem and make_solver"; a factory's
  // message prefixed with the entry ("problems[2]: unknown problem 'x' (...)", "optimizers[0]: ..."); and
  // SolveOptions::Validate's for a budget or population the problem cannot take ("problem 'pid' with optimizer
  // 'pso': population: ..."). Other exceptions of the factories propagate. `catalog` is used only here.
  PreparedStudy(StudySpec spec, const Catalog& catalog);
  const StudySpec& spec() const { return spec_; }
  // Every run of the plan, problems x optimizers x seeds; runs()[i].run_id == i.
  const std::vector<RunKey>& runs() const { return runs_; }
  // By index into spec().problems / spec().optimizers (unchecked: an index out of range is a bug). The
  // references are valid as long as the PreparedStudy lives.
  const opt::Problem& problem(int i) const { return *problems_[static_cast<std::size_t>(i)]; }
  const opt::Solver& solver(int i) const { return *solvers_[static_cast<std::size_t>(i)]; }
  long budget_of_problem(int i) const { return budgets_[static_cast<std::size_t>(i)]; }  // evaluations

 private:
  StudySpec spec_;
  std::vector<std::shared_ptr<const opt::Problem>> problems_;
  std::vector<std::shared_ptr<const opt::Solver>> solvers_;
  std::vector<long> budgets_;
  std::vector<RunKey> runs_;
};

// One evaluation of a run, as the Evaluator recorded it.
// (opt::TraceRow without its index, which is the position in RunRecord::trace.)
struct EvaluationRecord {
  double cost = 0.0;       // finite (Problem::Evaluate's guarantee); a lower bound for a "pruned" row
  std::string status;      // opt::EvalStatusName
  double best_cost = 0.0;  // best so far, this one included
  double seconds = 0.0;    // wall time (not part of a run's identity)
  std::vector<double> x;   // the point, in parameter_names order
};

// A finished (or failed) run: what the runs table holds, and its whole trace.
struct RunRecord {
  long run_id = 0;
  std::string problem, optimizer;  // labels
  std::uint64_t seed = 0;
  long budget = 0;
  int population = 0;
  std::string status;   // "finished" or "failed"
  std::string message;  // the solver's message, or why the run failed
  // The fields below are set for a finished run; a failed one has only the fields above and parameter_names.
  std::optional<double> best_cost;  // the Evaluator's best (never a pruned cost)
  long evaluations = 0;             // <= budget
  long iterations = 0;
  double wall_time_s = 0.0;  // [s], not part of a run's identity (SameResult ignores it)
  std::string termination;  // opt::TerminationName; empty for a failed run
  std::string best_status;  // opt::EvalStatusName of the best evaluation
  std::vector<std::string> parameter_names;                  // the problem's, Dimension() of them
  std::vector<double> best_x;                                // Dimension() values, parameter_names order
  std::vector<std::pair<std::string, double>> best_metrics;  // the best evaluation's, in its order
  std::vector<EvaluationRecord> trace;  // every evaluation, in request order (evaluations of them)
};

// Runs one run on `threads` evaluation threads and returns its record. An exception of the solver or the problem
// (a bug or an allocation failure) is a record with status "failed" and its message, never an escape.
// Precisely: anything derived from std::exception (std::bad_alloc: "out of memory"; qtune::InvalidInput, e.g.
// threads < 1, which SolveOptions::Validate rejects inside the run); a run that recorded no evaluation is
// "failed" with "no evaluation finished". `key` must be one of study.runs() (its indices are not checked). The
// evaluation threads are the run's own (SolveOptions::pool is not used). Safe to call concurrently on one
// PreparedStudy for different runs (the problems and solvers are immutable); the trace is kept in memory until
// the record is returned (about 100 bytes plus 8 per parameter per evaluation, docs/studies.md).
RunRecord ExecuteRun(const PreparedStudy& study, const RunKey& key, int threads);

// Run records as bytes and back (the MPI engine's messages): exact, doubles bit for bit. DecodeRunRecord throws
// qtune::InvalidInput for a malformed buffer.
// Little-endian fixed-width fields, strings and vectors with a 64-bit length: the same on every rank of a job,
// not a file format (no version). The messages: "run record: truncated", "run record: bad length" (a length
// past the buffer), "run record: trailing bytes".
std::string EncodeRunRecord(const RunRecord& r);
RunRecord DecodeRunRecord(std::string_view bytes);

}  // namespace qtune::study
