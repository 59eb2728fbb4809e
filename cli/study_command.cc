// qtune study run SPEC --out DIR [--threads N] [--shard I/N] [--quiet]
// qtune study status DIR [--format json]
// qtune study merge DIR1 DIR2 ... --out DIR
// qtune study report DIR [--format json] [--alpha 0.05]
// qtune study export DIR --format csv|iohprofiler --out DIR2
// A thin layer on lib/study (qtune/study/*.h): the catalog of qtune's problems and optimizers, options, output.
// Under mpirun, `study run` is the MPI engine (qtune/study/mpi.h); elsewhere it runs on this machine's threads.
#include <cstdio>
#include <filesystem>
#include <thread>

#include "commands.h"
#include "common.h"
#include "qtune/json/reader.h"
#include "qtune/problems/catalog.h"
#include "qtune/problems/tuning.h"
#include "qtune/solvers/registry.h"
#include "qtune/stats/statistics.h"
#include "qtune/study/export.h"
#include "qtune/study/mpi.h"
#include "qtune/study/report.h"
#include "qtune/study/runner.h"
#include "qtune/study/store.h"
#include "report.h"

namespace qtune::cli {
namespace {

namespace fs = std::filesystem;

struct StudyOptions {
  std::string spec;
  std::string out;
  std::optional<int> threads;
  std::string shard = "0/1";
  bool quiet = false;
  std::string format = "table";
  std::vector<std::string> dirs;
  double alpha = 0.05;
};

std::string Duration(double s) {
  if (s < 120) return fmt::format("{:.1f} s", s);
  if (s < 7200) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}

void PrintSummary(const study::StudyStore& store) {
  const auto rows = study::StudyStatus(store);
  const auto runs = store.LoadRuns(false);
  fmt::print("{:<18} {:<18} {:>9} {:>7} {:>14} {:>14} {:>14}\n", "problem", "optimizer", "finished", "failed",
             "median best", "min best", "max best");
  for (const auto& r : rows) {
    std::vector<double> best;
    for (const auto& run : runs)
      if (run.problem == r.problem && run.optimizer == r.optimizer && run.status == "finished" && run.best_cost)
        best.push_back(*run.best_cost);
    const stats::Summary s = stats::Describe(best);
    fmt::print("{:<18} {:<18} {:>9} {:>7} {:>14} {:>14} {:>14}\n", r.problem, r.optimizer,
               fmt::format("{}/{}", r.finished, r.total), r.failed, Cell(Number(s.median), 6), Cell(Number(s.min), 6),
               Cell(Number(s.max), 6));
  }
}

// The specification with its names resolved; an unknown name is reported with the file it is in.
study::PreparedStudy Prepare(const std::string& text, const std::string& file, const study::Catalog& catalog) {
  study::StudySpec spec = study::ParseStudySpec(text, file);
  try {
    return study::PreparedStudy(std::move(spec), catalog);
  } catch (const InvalidInput& e) {
    throw InvalidInput(fmt::format("{}: {}", file, e.what()));
  }
}

int RunStudyRun(const StudyOptions& o) {
  const study::Shard shard = study::ParseShard(o.shard);
  study::RunStudyOptions options;
  options.shard = shard;
  // A shipped study (data/studies/, e.g. paper) or a specification file.
  const std::string spec_file = io::ResolveDataFile(o.spec, "studies", "study").path.string();
  const std::string text = qtune::json::ReadInputFile(spec_file, spec_file);
  const study::Catalog catalog =
      problems::StudyCatalog([](std::string_view name) { return solvers::MakeSolver(name); });
  std::string label;  // the study's name, once the specification is read
  auto progress = [&](const study::StudyProgress& p) {
    if (o.quiet) return;
    fmt::print(stderr, "study {}: {}/{} runs finished{}, elapsed {}, ETA {} | run {} {} {} seed {}: {} {}\n", label,
               p.finished, p.total, p.failed ? fmt::format(" ({} failed now)", p.failed) : std::string(),
               Duration(p.elapsed_s), p.eta_s ? Duration(*p.eta_s) : std::string("-"), p.last->run_id,
               p.last->problem, p.last->optimizer, p.last->seed,
               p.last->status == "finished" ? "best" : p.last->status,
               p.last->status == "finished" ? Cell(Number(p.last->best_cost), 8) : p.last->message);
  };
  options.on_progress = progress;

  if (study::LaunchedByMpiLauncher() && study::MpiAvailable()) {
    const study::MpiSession session;
    options.threads = o.threads.value_or(1);
    // Rank 0 reports a bad specification inside RunStudyMpi; here it only names the progress lines.
    try {
      label = study::ParseStudySpec(text, spec_file).name;
    } catch (const InvalidInput&) {
    }
    try {
      const auto result = study::RunStudyMpi(session, text, spec_file, catalog, o.out, options);
      if (!result) return 0;  // a worker rank: rank 0 reports
      if (!o.quiet)
        fmt::print(stderr, "study {}: {} runs on {} MPI ranks in {}; {} of {} finished in {}\n", label, result->ran,
                   session.size(), Duration(result->wall_time_s), result->already_finished + result->ran - result->failed,
                   result->total, o.out);
      PrintSummary(*study::StudyStore::OpenForReading(o.out));
      return result->failed ? 1 : 0;
    } catch (const study::PeerFailed&) {
      return 1;
    }
  }

  options.threads = o.threads.value_or(std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
  const study::PreparedStudy prepared = Prepare(text, spec_file, catalog);
  label = prepared.spec().name;
  auto store = study::StudyStore::OpenForWriting(o.out, study::LayoutOf(prepared));
  const study::RunStudyResult r = study::RunStudy(prepared, *store, options);
  if (!o.quiet) {
    if (r.ran == 0)
      fmt::print(stderr, "study {}: all {} runs{} already finished in {}\n", label, r.total,
                 shard.count > 1 ? fmt::format(" of shard {}", o.shard) : std::string(), o.out);
    else
      fmt::print(stderr, "study {}: ran {} runs ({} failed) in {} on {} threads; {} of {} finished\n",
                 label, r.ran, r.failed, Duration(r.wall_time_s), options.threads,
                 r.already_finished + r.ran - r.failed, r.total);
  }
  PrintSummary(*store);
  return r.failed ? 1 : 0;
}

int RunStudyStatus(const StudyOptions& o) {
  const Format format = ParseFormat(o.format);
  const auto store = study::StudyStore::OpenForReading(o.dirs.at(0));
  const auto rows = study::StudyStatus(*store);
  long finished = 0, total = 0, failed = 0;
  for (const auto& r : rows) {
    finished += r.finished;
    total += r.total;
    failed += r.failed;
  }
  if (format == Format::kJson) {
    json doc = {{"study", store->layout().name},
                {"spec_sha256", store->layout().spec_sha256},
                {"finished", finished},
                {"failed", failed},
                {"total", total},
                {"rows", json::array()}};
    for (const auto& r : rows)
      doc["rows"].push_back({{"problem", r.problem}, {"optimizer", r.optimizer}, {"finished", r.finished},
                             {"failed", r.failed}, {"total", r.total}});
    fmt::print("{}\n", doc.dump(2));
    return 0;
  }
  fmt::print("study {} ({}): {}/{} runs finished, {} failed\n", store->layout().name,
             store->layout().spec_sha256.substr(0, 12), finished, total, failed);
  fmt::print("{:<18} {:<18} {:>10} {:>7}\n", "problem", "optimizer", "finished", "failed");
  for (const auto& r : rows)
    fmt::print("{:<18} {:<18} {:>10} {:>7}\n", r.problem, r.optimizer, fmt::format("{}/{}", r.finished, r.total),
               r.failed);
  return 0;
}

int RunStudyMerge(const StudyOptions& o) {
  std::vector<fs::path> inputs(o.dirs.begin(), o.dirs.end());
  for (const auto& d : inputs) {
    std::error_code ec;
    if (fs::equivalent(d, o.out, ec))
      throw InvalidInput(fmt::format("--out {}: is also an input; merge into a new directory", o.out));
  }
  const study::MergeResult r = study::MergeStudies(inputs, o.out);
  fmt::print("merged {} directories into {}: {}/{} runs finished ({} identical duplicates)\n", inputs.size(), o.out,
             r.finished, r.total, r.duplicates);
  return 0;
}

int RunStudyReport(const StudyOptions& o) {
  const Format format = ParseFormat(o.format);
  if (!(o.alpha > 0.0 && o.alpha < 1.0))
    throw OptionError(fmt::format("--alpha: must be in (0, 1), got {}", o.alpha));
  const auto store = study::StudyStore::OpenForReading(o.dirs.at(0));
  const study::StudyReport report = study::BuildReport(*store, o.alpha);
  if (!report.complete && !o.quiet)
    fmt::print(stderr, "qtune: note: {} of {} runs are finished; the report covers those\n", report.finished,
               report.total);
  fmt::print("{}", format == Format::kJson ? study::ReportJson(report) + "\n" : study::ReportText(report));
  return 0;
}

int RunStudyExport(const StudyOptions& o) {
  const auto store = study::StudyStore::OpenForReading(o.dirs.at(0));
  std::vector<std::string> written;
  if (o.format == "csv") written = study::ExportCsv(*store, o.out);
  else if (o.format == "iohprofiler") written = study::ExportIohProfiler(*store, o.out);
  else throw InvalidInput(fmt::format("--format: unknown export format '{}' (expected csv or iohprofiler)", o.format));
  fmt::print("written: {} files in {} ({})\n", written.size(), o.out, o.format);
  return 0;
}

}  // namespace

Run SetupStudy(CLI::App& app) {
  auto o = std::make_shared<StudyOptions>();
  CLI::App* sub = app.add_subcommand("study", "Multi-seed studies: run, status, merge, report, export");
  sub->require_subcommand(1);
  CLI::App* run = sub->add_subcommand("run", "Run (or resume) every unfinished run of a study specification");
  run->add_option("spec", o->spec,
                  "Study specification: a shipped study (data/studies: paper, smoke) or a file (JSON, "
                  "docs/studies.md)")
      ->required()
      ->check(NonEmpty());
  run->add_option("--out", o->out, "Study directory (DIR/study.db)")->required()->check(NonEmpty());
  run->add_option("--threads", o->threads, "Threads (default: every core; under MPI: 1 per rank)")
      ->check(IntegerIn(1, kMaxThreads));
  run->add_option("--shard", o->shard, "I/N: only the runs with run_id % N == I (a job array's task)")
      ->capture_default_str();
  run->add_flag("--quiet", o->quiet, "No progress on stderr");
  CLI::App* status = sub->add_subcommand("status", "Finished / total runs per problem and optimizer");
  status->add_option("dir", o->dirs, "Study directory")->required()->expected(1)->check(NonEmpty());
  status->add_option("--format", o->format, "table or json")->capture_default_str();
  CLI::App* merge = sub->add_subcommand("merge", "Merge shard directories of one specification");
  merge->add_option("dirs", o->dirs, "Study directories")->required()->expected(1, 100000)->check(NonEmpty());
  merge->add_option("--out", o->out, "The merged study directory")->required()->check(NonEmpty());
  CLI::App* report = sub->add_subcommand("report", "Statistics: medians, rank tests, effect sizes, rankings");
  report->add_option("dir", o->dirs, "Study directory")->required()->expected(1)->check(NonEmpty());
  report->add_option("--format", o->format, "table or json")->capture_default_str();
  report->add_option("--alpha", o->alpha, "Significance level of the marks in the table")
      ->capture_default_str()
      ->check(RealNumber());
  report->add_flag("--quiet", o->quiet, "No notes on stderr");
  CLI::App* exp = sub->add_subcommand("export", "Convergence and ECDF data (csv) or IOHanalyzer files");
  exp->add_option("dir", o->dirs, "Study directory")->required()->expected(1)->check(NonEmpty());
  exp->add_option("--format", o->format, "csv or iohprofiler")->required();
  exp->add_option("--out", o->out, "Output directory")->required()->check(NonEmpty());
  return [o, run, status, merge, report, exp] {
    if (run->parsed()) return RunStudyRun(*o);
    if (status->parsed()) return RunStudyStatus(*o);
    if (merge->parsed()) return RunStudyMerge(*o);
    if (report->parsed()) return RunStudyReport(*o);
    if (exp->parsed()) return RunStudyExport(*o);
    return 2;
  };
}

}  // namespace qtune::cli
