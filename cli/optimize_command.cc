// qtune optimize --controller C [--objective J|FILE] [--scenario S] --optimizer rcga|pso|... [--budget N] [--seed S]
//                [--threads T] [--population P] [--out DIR] [--quiet]
// qtune optimize --problem sphere-4 --optimizer pso ...   (a test function instead of a tuning family)
// Progress on stderr, a result table on stdout; with --out: trace.csv (one row per evaluation, flushed as it
// goes), summary.json (the run) and best-params.json (a parameter file `qtune evaluate` accepts).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>

#include "commands.h"
#include "common.h"
#include "qtune/opt/trace.h"
#include "qtune/problems/tuning.h"
#include "qtune/solvers/registry.h"
#include "report.h"

namespace qtune::cli {
namespace {

namespace fs = std::filesystem;

struct OptimizeOptions {
  std::string controller;
  std::string problem;
  std::string objective;
  std::string scenario;
  std::string optimizer;
  std::optional<long> budget;
  long seed = 1;
  int threads = 1;
  int population = 30;
  double time_limit = 0.0;
  std::string out;
  bool quiet = false;
  bool no_prune = false;
  std::string format = "table";
};

void WriteText(const fs::path& file, const std::string& text) {
  std::ofstream f(file);
  if (!f) throw InvalidInput(fmt::format("{}: cannot write file", file.string()));
  f << text;
  if (!f.flush()) throw InvalidInput(fmt::format("{}: write failed", file.string()));
}

int RunOptimize(const OptimizeOptions& o) {
  const Format format = ParseFormat(o.format);
  const ProblemChoice choice = ProblemFor("optimize", o.controller, o.problem, o.objective, o.scenario);
  const sim::Controller* kind = choice.controller;
  const auto& problem = choice.problem;
  const auto solver = solvers::MakeSolver(o.optimizer);

  opt::SolveOptions options;
  options.budget = o.budget.value_or(kind ? kind->Info().paper_budget : 600);
  if (o.budget && *o.budget <= 0) throw OptionError(fmt::format("--budget: must be >= 1, got {}", *o.budget));
  if (o.seed < 0) throw OptionError(fmt::format("--seed: must be >= 0, got {}", o.seed));
  options.seed = static_cast<std::uint64_t>(o.seed);
  options.threads = o.threads;
  options.population = o.population;
  options.time_limit_s = o.time_limit;
  options.prune = !o.no_prune;
  ValidateSolveOptions(options, static_cast<int>(problem->ParameterNames().size()));

  std::unique_ptr<opt::CsvTraceSink> csv;
  if (!o.out.empty()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec || !fs::is_directory(o.out))
      throw InvalidInput(fmt::format("--out {}: cannot create the output directory ({})", o.out, ec.message()));
    RequireWritableTargets(o.out, {"trace.csv", "summary.json", "best-params.json"});
    csv = std::make_unique<opt::CsvTraceSink>(fs::path(o.out) / "trace.csv", problem->ParameterNames());
  }
  opt::ProgressSink progress(fmt::format("{} on {}", solver->Name(), problem->Name()), options.budget);
  opt::TeeSink sink({csv.get(), o.quiet ? nullptr : &progress});
  const opt::SolveResult r = solver->Solve(*problem, options, &sink);
  const bool has_best = r.evaluations > 0 && r.best_x.size() == problem->Dimension();

  const BestPointJson point = BestPointOf(*problem, r);
  const json& best = point.parameters;
  const json& on_box = point.on_bounds;  // the coordinates of the best point that lie on a bound of the box
  const auto names = problem->ParameterNames();
  json doc = {
      {"problem", problem->Name()},
      {"optimizer", r.solver},
      {"budget", options.budget},
      {"seed", options.seed},
      {"threads", options.threads},
      {"population", options.population},
      {"evaluations", r.evaluations},
      {"evaluations_pruned", r.evaluations_pruned},
      {"rhs_calls", Number(r.rhs_calls)},
      {"iterations", r.iterations},
      {"termination", std::string(opt::TerminationName(r.termination))},
      {"message", r.message},
      {"wall_time_s", Number(r.wall_time_s)},
      {"best_cost", has_best ? Number(r.best.cost) : json(nullptr)},
      {"best_status", has_best ? json(std::string(opt::EvalStatusName(r.best.status))) : json(nullptr)},
      {"best_parameters", best},
      {"best_parameters_on_bounds", on_box},
      {"best_metrics", point.metrics},
      {"cost_unit", problem->CostUnit()},
      {"problem_definition", json::parse(problem->Definition())}};
  if (!o.out.empty()) {
    WriteText(fs::path(o.out) / "summary.json", doc.dump(2) + "\n");
    if (kind && has_best) {
      sim::ParameterSet set;
      set.controller = kind;
      set.values.assign(r.best_x.data(), r.best_x.data() + r.best_x.size());
      set.name = fmt::format("{}-{}-seed{}", kind->Info().name, r.solver, options.seed);
      set.source = fmt::format("qtune optimize --controller {} --optimizer {} --budget {} --seed {} (problem {})",
                               kind->Info().name, o.optimizer, options.budget, options.seed, problem->Name());
      io::SaveParameterSet(set, fs::path(o.out) / "best-params.json");
    }
  }
  if (format == Format::kJson) {
    fmt::print("{}\n", doc.dump(2));
  } else {
    fmt::print("{} on {}: best cost = {} ({}) after {} of {} evaluations, {} iterations, {:.2f} s, {}\n", r.solver,
               problem->Name(), Cell(doc["best_cost"], 8), has_best ? doc["best_status"].get<std::string>() : "none",
               r.evaluations,
               options.budget, r.iterations, r.wall_time_s, doc["termination"].get<std::string>());
    // In the problem's decision-vector order (compare's), with units; a coordinate on the box is flagged.
    for (std::size_t i = 0; i < names.size() && i < std::size_t(r.best_x.size()); ++i) {
      const std::string flag =
          on_box.contains(names[i]) ? "on the " + on_box[names[i]].get<std::string>() + " bound" : "";
      std::string line = fmt::format("  {:<10} {:>14} {:<10} {}", names[i], Cell(best[names[i]], 8),
                                     ParameterUnit(*problem, i), flag);
      line.erase(line.find_last_not_of(' ') + 1);
      fmt::print("{}\n", line);
    }
    if (!o.out.empty())
      fmt::print("written: {}/trace.csv, summary.json{}\n", o.out, kind && has_best ? ", best-params.json" : "");
  }
  // A run that finished no evaluation (a tiny --time-limit) has no result: say so, and fail.
  if (!has_best) {
    fmt::print(stderr, "qtune: no evaluation finished (termination {}), so there is no best point\n",
               doc["termination"].get<std::string>());
    return 1;
  }
  return 0;
}

}  // namespace

Run SetupOptimize(CLI::App& app) {
  auto o = std::make_shared<OptimizeOptions>();
  CLI::App* sub = app.add_subcommand("optimize", "Tune a controller configuration (or minimize a test function)");
  AddProblemOptions(sub, &o->controller, &o->objective, &o->scenario, &o->problem);
  sub->add_option("--optimizer", o->optimizer,
                  fmt::format("{}, or GLOBAL+REFINER (qtune list describes them)", fmt::join(solvers::SolverNames(), ", ")))->check(NonEmpty())->required();
  sub->add_option("--budget", o->budget, "Evaluations (default: Sec. 2.5.3, 600; 300 for hinf)")
      ->check(IntegerIn(1, kMaxBudget));
  sub->add_option("--seed", o->seed, "Random seed")->capture_default_str()->check(IntegerIn(0, kMaxSeed));
  sub->add_option("--threads", o->threads, "Parallel evaluations (results do not depend on it)")
      ->capture_default_str()
      ->check(IntegerIn(1, kMaxThreads));
  sub->add_option("--population", o->population, "Population / swarm size")
      ->capture_default_str()
      ->check(IntegerIn(2, kMaxPopulation));
  sub->add_option("--time-limit", o->time_limit, "Stop after this many seconds (0: none; results then depend on the machine)")
      ->capture_default_str()
      ->check(RealNumber());
  sub->add_option("--out", o->out, "Directory for trace.csv, summary.json and best-params.json")->check(NonEmpty());
  sub->add_option("--format", o->format, "table or json")->capture_default_str();
  sub->add_flag("--quiet", o->quiet, "No progress on stderr");
  sub->add_flag("--no-prune", o->no_prune,
                "Evaluate every candidate to the end (PSO stops those provably worse than their particle's best "
                "by default; the results are identical)");
  return [o] { return RunOptimize(*o); };
}

}  // namespace qtune::cli
