#include "qtune/opt/trace.h"

#include <fmt/format.h>

#include "qtune/core/error.h"

namespace qtune::opt {

CsvTraceSink::CsvTraceSink(const std::filesystem::path& file, const std::vector<std::string>& names)
    : out_(std::fopen(file.string().c_str(), "w")), path_(file.string()) {
  if (!out_) throw InvalidInput(fmt::format("{}: cannot write the trace file", path_));
  fmt::print(out_, "index,cost,status,best_cost,seconds");
  for (const auto& n : names) fmt::print(out_, ",{}", n);
  fmt::print(out_, "\n");
  std::fflush(out_);
}

CsvTraceSink::~CsvTraceSink() {
  if (out_) std::fclose(out_);
}

void CsvTraceSink::OnEvaluation(const TraceRow& r) {
  fmt::print(out_, "{},{:.17g},{},{:.17g},{:.6g}", r.index, r.evaluation.cost, EvalStatusName(r.evaluation.status),
             r.best_cost, r.seconds);
  for (Eigen::Index i = 0; i < r.x.size(); ++i) fmt::print(out_, ",{:.17g}", r.x[i]);
  fmt::print(out_, "\n");
  std::fflush(out_);  // an interrupted run loses nothing it finished
}

double ProgressSink::Elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressSink::Line(long used, double best, std::string_view note) {
  const double t = Elapsed();
  last_line_s_ = t;
  std::string eta = "ETA -";
  if (used > 0 && used < budget_) eta = fmt::format("ETA {:.0f} s", t / double(used) * double(budget_ - used));
  if (used >= budget_) eta = "budget used";
  fmt::print(out_, "{}: {}/{} evaluations ({:.0f} %), best {:.6g}, {:.1f} s elapsed, {}{}{}\n", label_, used, budget_,
             budget_ > 0 ? 100.0 * double(used) / double(budget_) : 0.0, best, t, eta, note.empty() ? "" : "; ",
             note);
  std::fflush(out_);
}

void ProgressSink::OnEvaluation(const TraceRow& row) {
  // Solvers without iteration records (NLopt) still show progress, at the same rate.
  if (last_line_s_ >= 0.0 && Elapsed() - last_line_s_ < interval_s_) return;
  if (last_line_s_ < 0.0 && Elapsed() < interval_s_) return;
  Line(row.index + 1, row.best_cost, "");
}

void ProgressSink::OnIteration(const IterationRecord& r) {
  if (last_line_s_ >= 0.0 && Elapsed() - last_line_s_ < interval_s_) return;
  Line(r.evaluations_used, r.best_cost, r.note);
}

void ProgressSink::OnFinish(const SolveResult& r) {
  fmt::print(out_, "{}: done: {} evaluations in {:.1f} s, best {:.6g} ({})\n", label_, r.evaluations, r.wall_time_s,
             r.best.cost, TerminationName(r.termination));
  std::fflush(out_);
}

void TeeSink::OnEvaluation(const TraceRow& r) {
  for (auto* s : sinks_) if (s) s->OnEvaluation(r);
}
void TeeSink::OnIteration(const IterationRecord& r) {
  for (auto* s : sinks_) if (s) s->OnIteration(r);
}
void TeeSink::OnFinish(const SolveResult& r) {
  for (auto* s : sinks_) if (s) s->OnFinish(r);
}

}  // namespace qtune::opt
