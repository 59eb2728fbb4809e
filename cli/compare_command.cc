// qtune compare --controller C [--objective J|FILE] [--scenario S] | --problem NAME --optimizers rcga,pso,nlopt:crs2,pso+bobyqa,... [--budget N]
//               [--seed S] [--threads T] [--out DIR] [--format table|json] [--quiet]
// Runs every optimizer on the same problem with the same budget and seed: a side-by-side table (best J,
// evaluations used, wall time, termination) on stdout, and with --out the convergence data (best J against
// evaluations, one column per optimizer) as DIR/convergence.csv plus each run's trace as DIR/<optimizer>.csv.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "qtune/opt/trace.h"
#include "qtune/problems/tuning.h"
#include "qtune/solvers/registry.h"
#include "report.h"

namespace qtune::cli {
namespace {

namespace fs = std::filesystem;

struct CompareOptions {
  std::string controller, problem, objective, scenario, optimizers, out, format = "table";
  std::optional<long> budget;
  long seed = 1;
  int threads = 1;
  int population = 30;
  bool quiet = false;
  bool no_prune = false;
};

// Best cost so far after each evaluation.
struct BestCurve : opt::TraceSink {
  std::vector<double> best;
  void OnEvaluation(const opt::TraceRow& r) override { best.push_back(r.best_cost); }
};

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) throw InvalidInput(fmt::format("--optimizers '{}': empty name in the list", s));
    out.push_back(item);
  }
  if (!s.empty() && s.back() == ',') throw InvalidInput(fmt::format("--optimizers '{}': empty name in the list", s));
  if (out.empty()) throw InvalidInput("--optimizers: needs at least one optimizer");
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (out[i] == out[j]) throw InvalidInput(fmt::format("--optimizers '{}': '{}' appears twice", s, out[i]));
    }
  }
  return out;
}

int RunCompare(const CompareOptions& o) {
  const Format format = ParseFormat(o.format);
  const ProblemChoice choice = ProblemFor("compare", o.controller, o.problem, o.objective, o.scenario);
  const sim::Controller* kind = choice.controller;
  const auto& problem = choice.problem;
  const auto names = SplitList(o.optimizers);
  std::vector<std::unique_ptr<opt::Solver>> solvers;
  for (const auto& n : names) solvers.push_back(solvers::MakeSolver(n));  // all names checked before any run
  opt::SolveOptions options;
  if (o.budget && *o.budget <= 0) throw OptionError(fmt::format("--budget: must be >= 1, got {}", *o.budget));
  if (o.seed < 0) throw OptionError(fmt::format("--seed: must be >= 0, got {}", o.seed));
  options.budget = o.budget.value_or(kind ? kind->Info().paper_budget : 600);
  options.seed = static_cast<std::uint64_t>(o.seed);
  options.threads = o.threads;
  options.population = o.population;
  options.prune = !o.no_prune;
  ValidateSolveOptions(options, problem->Dimension());
  if (!o.out.empty()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec || !fs::is_directory(o.out))
      throw InvalidInput(fmt::format("--out {}: cannot create the output directory ({})", o.out, ec.message()));
    RequireWritableTargets(o.out, {"convergence.csv"});
  }

  json runs = json::array();
  std::vector<BestCurve> curves(solvers.size());
  for (std::size_t i = 0; i < solvers.size(); ++i) {
    std::unique_ptr<opt::CsvTraceSink> csv;
    if (!o.out.empty()) {
      std::string file = names[i];
      for (char& c : file) if (c == ':' || c == '+') c = '_';
      csv = std::make_unique<opt::CsvTraceSink>(fs::path(o.out) / (file + ".csv"), problem->ParameterNames());
    }
    opt::ProgressSink progress(fmt::format("{} on {}", names[i], problem->Name()), options.budget);
    opt::TeeSink sink({&curves[i], csv.get(), o.quiet ? nullptr : &progress});
    const opt::SolveResult r = solvers[i]->Solve(*problem, options, &sink);
    const BestPointJson point = BestPointOf(*problem, r);
    runs.push_back({{"optimizer", names[i]},
                    {"best_parameters", point.parameters},
                    {"best_parameters_on_bounds", point.on_bounds},
                    {"best_metrics", point.metrics},
                    {"best_cost", Number(r.best.cost)},
                    {"best_status", std::string(opt::EvalStatusName(r.best.status))},
                    {"evaluations", r.evaluations},
                    {"evaluations_pruned", r.evaluations_pruned},
                    {"rhs_calls", Number(r.rhs_calls)},
                    {"population", options.population},
                    {"wall_time_s", Number(r.wall_time_s)},
                    {"termination", std::string(opt::TerminationName(r.termination))},
                    {"message", r.message}});
  }
  if (!o.out.empty()) {
    std::ofstream f(fs::path(o.out) / "convergence.csv");
    if (!f) throw InvalidInput(fmt::format("--out {}: cannot write convergence.csv", o.out));
    f << "evaluations";
    for (const auto& n : names) f << "," << n;
    f << "\n";
    for (long k = 0; k < options.budget; ++k) {
      f << (k + 1);
      for (const auto& c : curves) {
        f << ",";
        if (k < long(c.best.size())) f << fmt::format("{:.17g}", c.best[std::size_t(k)]);  // empty after a stop
      }
      f << "\n";
    }
    if (!f.flush()) throw InvalidInput(fmt::format("--out {}: writing convergence.csv failed", o.out));
  }
  // For reference, the cost of the controller's shipped sets (baseline and published, Tables 3 and 5) on the
  // same problem: what the optimizers' results compare against.
  json reference = json::array();
  if (kind) {
    for (const std::string& set_name : kind->Info().shipped_sets) {
      const sim::ParameterSet set = io::ResolveParameterSet(set_name);
      const opt::Evaluation e = problem->Evaluate(
          Eigen::Map<const Eigen::VectorXd>(set.values.data(), Eigen::Index(set.values.size())));
      reference.push_back({{"set", set_name},
                           {"cost", Number(e.cost)},
                           {"status", std::string(opt::EvalStatusName(e.status))}});
    }
  }
  const json doc = {{"problem", problem->Name()},       {"budget", options.budget},   {"seed", options.seed},
                    {"population", options.population}, {"threads", options.threads}, {"runs", runs},
                    {"reference_sets", reference}};
  if (format == Format::kJson) {
    fmt::print("{}\n", doc.dump(2));
  } else {
    fmt::print("{} with budget {} and seed {}:\n\n{:<22} {:>14} {:>12} {:>10} {:>10}  {}\n", problem->Name(),
               options.budget, options.seed, "optimizer", "best J", "evaluations", "time (s)", "status", "termination");
    for (const auto& r : runs) {
      fmt::print("{:<22} {:>14} {:>12} {:>10.2f} {:>10}  {}\n", r["optimizer"].get<std::string>(),
                 Cell(r["best_cost"], 8), r["evaluations"].get<long>(), r["wall_time_s"].get<double>(),
                 r["best_status"].get<std::string>(), r["termination"].get<std::string>());
    }
    if (!reference.empty()) {
      fmt::print("\nfor reference, the shipped sets on the same problem:");
      for (const auto& ref : reference)
        fmt::print("  {} {}{}", ref["set"].get<std::string>(), Cell(ref["cost"], 8),
                   ref["status"] == "ok" ? "" : " (" + ref["status"].get<std::string>() + ")");
      fmt::print("\n");
    }
    // The parts of each best cost (J's terms, or each weighted term's metric; the simulation's statistics).
    std::vector<std::string> part_names;
    for (const auto& r : runs)
      for (const auto& [k, v] : r["best_metrics"].items())
        if (std::find(part_names.begin(), part_names.end(), k) == part_names.end()) part_names.push_back(k);
    if (!part_names.empty()) {
      fmt::print("\nparts of the best cost\n{:<22}", "part");
      for (const auto& r : runs) fmt::print(" {:>16}", r["optimizer"].get<std::string>());
      fmt::print("\n");
      for (const auto& part : part_names) {
        fmt::print("{:<22}", part);
        for (const auto& r : runs) fmt::print(" {:>16}", Cell(r["best_metrics"].value(part, json()), 8));
        fmt::print("\n");
      }
    }
    // The best parameters, one column per optimizer, in decision-vector order; '*' marks a value on the box.
    bool any_on_box = false;
    fmt::print("\nbest parameters\n{:<22}", "parameter");
    for (const auto& r : runs) fmt::print(" {:>16}", r["optimizer"].get<std::string>());
    fmt::print("\n");
    const auto parameter_names = problem->ParameterNames();
    for (std::size_t k = 0; k < parameter_names.size(); ++k) {
      const std::string& name = parameter_names[k];
      fmt::print("{:<22}", fmt::format("{} {}", name, ParameterUnit(*problem, k)));
      for (const auto& r : runs) {
        const bool hit = r["best_parameters_on_bounds"].contains(name);
        any_on_box = any_on_box || hit;
        fmt::print(" {:>16}", Cell(r["best_parameters"].value(name, json()), 8) + (hit ? "*" : ""));
      }
      fmt::print("\n");
    }
    if (any_on_box) fmt::print("* on a bound of the box\n");
    if (!o.out.empty()) fmt::print("\nwritten: {}/convergence.csv and one trace per optimizer\n", o.out);
  }
  return 0;
}

}  // namespace

Run SetupCompare(CLI::App& app) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* sub = app.add_subcommand("compare", "Run several optimizers on one problem with the same budget and seed");
  AddProblemOptions(sub, &o->controller, &o->objective, &o->scenario, &o->problem);
  sub->add_option("--optimizers", o->optimizers, "Comma-separated, e.g. rcga,pso,nlopt:crs2,pso+bobyqa")->required();
  sub->add_option("--budget", o->budget, "Evaluations per optimizer (default: Sec. 2.5.3)")
      ->check(IntegerIn(1, kMaxBudget));
  sub->add_option("--seed", o->seed, "Random seed (the same for every optimizer)")
      ->capture_default_str()
      ->check(IntegerIn(0, kMaxSeed));
  sub->add_option("--threads", o->threads, "Parallel evaluations (results do not depend on it)")
      ->capture_default_str()
      ->check(IntegerIn(1, kMaxThreads));
  sub->add_option("--population", o->population, "Population / swarm size of every population-based optimizer")
      ->capture_default_str()
      ->check(IntegerIn(2, kMaxPopulation));
  sub->add_option("--out", o->out, "Directory for convergence.csv and the traces")->check(NonEmpty());
  sub->add_option("--format", o->format, "table or json")->capture_default_str();
  sub->add_flag("--quiet", o->quiet, "No progress on stderr");
  sub->add_flag("--no-prune", o->no_prune,
                "Evaluate every candidate to the end (PSO stops those provably worse than their particle's best "
                "by default; the results are identical)");
  return [o] { return RunCompare(*o); };
}

}  // namespace qtune::cli
