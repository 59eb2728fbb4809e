// Trace sinks: a per-evaluation CSV file, a console progress line, and a fan-out to several sinks.
// A CSV trace is flushed after every row, so an interrupted run keeps every evaluation it finished.
#pragma once

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "qtune/opt/solver.h"

namespace qtune::opt {

// index,cost,status,best_cost,seconds,<parameter names...>: one row per evaluation, in evaluation order.
class CsvTraceSink : public TraceSink {
 public:
  // Throws qtune::InvalidInput if the file cannot be created.
  CsvTraceSink(const std::filesystem::path& file, const std::vector<std::string>& parameter_names);
  ~CsvTraceSink() override;
  void OnEvaluation(const TraceRow& row) override;

 private:
  std::FILE* out_ = nullptr;
  std::string path_;
};

// Progress of a run on stderr (or another stream), for people: "label: 120/600 evaluations (20 %), best 5.61,
// 12.3 s elapsed, ETA 49 s[; note]". A line at the first iteration record, then at most one per `interval_s`
// (from iteration records, or from evaluations for solvers that report no iterations, e.g. NLopt's), and a last
// line when the run finishes. Single-threaded use (sinks are called on the solver's thread).
class ProgressSink : public TraceSink {
 public:
  ProgressSink(std::string label, long budget, std::FILE* out = stderr, double interval_s = 1.0)
      : label_(std::move(label)), budget_(budget), out_(out), interval_s_(interval_s),
        start_(std::chrono::steady_clock::now()) {}
  void OnEvaluation(const TraceRow& row) override;
  void OnIteration(const IterationRecord& r) override;
  void OnFinish(const SolveResult& r) override;

 private:
  double Elapsed() const;
  void Line(long used, double best, std::string_view note);
  std::string label_;
  long budget_;
  std::FILE* out_;
  double interval_s_;
  std::chrono::steady_clock::time_point start_;
  double last_line_s_ = -1.0;  // elapsed time of the last line; < 0: none yet
};

// Forwards every call to each sink in order (null sinks are skipped).
class TeeSink : public TraceSink {
 public:
  explicit TeeSink(std::vector<TraceSink*> sinks) : sinks_(std::move(sinks)) {}
  void OnEvaluation(const TraceRow& r) override;
  void OnIteration(const IterationRecord& r) override;
  void OnFinish(const SolveResult& r) override;

 private:
  std::vector<TraceSink*> sinks_;
};

}  // namespace qtune::opt
