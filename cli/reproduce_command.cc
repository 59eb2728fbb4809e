// qtune reproduce [--out DIR] [--threads T] [--seed S] [--budget N] [--quiet]
// The whole study on the default configuration: the 8 tuning runs of Table 6 (PID, LQR, H-infinity, SMC x
// RCGA, PSO; budget-matched per Sec. 2.5.3, one fixed seed), the better optimizer per family, then S1, D1, D2
// and the D3 sweep with the selected sets and with the published PSO sets, printed beside the paper's values
// (Tables 6-10), and J of the published sets. The work is problems::ReproducePaper
// (qtune/problems/reproduction.h); this prints its tables and writes its files. With --out: reproduce.json
// (everything printed), one trace CSV per tuning run, the selected parameter files, and the tuning runs as a
// study (DIR/study/study.db: qtune study report and export read it).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "commands.h"
#include "common.h"
#include "qtune/opt/trace.h"
#include "qtune/problems/reproduction.h"
#include "qtune/sim/evaluate.h"
#include "qtune/solvers/registry.h"
#include "report.h"

namespace qtune::cli {
namespace {

namespace fs = std::filesystem;

struct ReproduceOptions {
  std::string out;
  int threads = 2;
  long seed = 1;
  std::optional<long> budget;
  bool quiet = false;
};

std::string Pair(const problems::ComparedValue& v) {
  return fmt::format("{} ({})", Cell(Number(v.qtune), 5), Cell(Number(v.paper), 5));
}

const problems::ComparedTable& TableOf(const problems::Reproduction& r, std::string_view id) {
  for (const auto& t : r.tables)
    if (t.id == id) return t;
  throw std::logic_error(fmt::format("reproduce: no {}", id));
}

json ValueJson(const problems::ComparedValue& v) {
  return {{"column", v.column},
          {"unit", v.unit},
          {"qtune", Number(v.qtune)},
          {"paper", Number(v.paper)},
          {"deviation", Number(v.deviation)},
          {"relative_deviation", Number(v.relative_deviation)}};
}

json TableJson(const problems::ComparedTable& t) {
  json rows = json::array();
  for (const auto& r : t.rows) {
    json values = json::array();
    for (const auto& v : r.values) values.push_back(ValueJson(v));
    rows.push_back({{"controller", r.controller}, {"set", r.set}, {"values", values}});
  }
  return {{"id", t.id}, {"scenario", t.scenario}, {"title", t.title}, {"note", t.note}, {"rows", rows}};
}

// The file reproduce.json: per family its runs, selection and responses (qtune evaluate's JSON), and the
// tables.
json ReproductionJson(const problems::Reproduction& r) {
  json families = json::object();
  for (const problems::ReproducedFamily& f : r.families) {
    json fam = {{"baseline_j", Number(f.baseline_j)},
                {"published_pso_j", Number(f.published_pso_j)},
                {"selected", f.selected}};
    for (const problems::ReproducedRun& run : f.runs) {
      json params = json::object();
      for (std::size_t i = 0; i < run.parameter_names.size(); ++i)
        params[run.parameter_names[i]] = run.best_x[i];
      fam[run.optimizer] = {{"best_j", Number(run.best_j)},
                            {"evaluations", run.evaluations},
                            {"wall_time_s", run.wall_time_s},
                            {"parameters", params}};
    }
    for (const auto& [prefix, s] :
         {std::pair{"", &f.selected_responses}, std::pair{"published_", &f.published_responses}}) {
      fam[std::string(prefix) + "s1"] = ToJson(s->s1);
      fam[std::string(prefix) + "d1"] = ToJson(s->d1);
      fam[std::string(prefix) + "d2"] = ToJson(s->d2);
      fam[std::string(prefix) + "d3"] = ToJson(s->d3)["summary"];
    }
    families[f.controller] = fam;
  }
  json tables = json::array();
  for (const auto& t : r.tables) tables.push_back(TableJson(t));
  json doc = {{"seed", r.seed}, {"threads", r.threads}, {"families", families}, {"tables", tables}};
  if (r.budget) doc["budget"] = *r.budget;  // only when it is not the paper's
  return doc;
}

void WriteTraces(const problems::Reproduction& r, const fs::path& dir) {
  for (const study::RunRecord& run : r.runs) {
    opt::CsvTraceSink csv(dir / fmt::format("trace-{}-{}.csv", run.problem, run.optimizer),
                          run.parameter_names);
    for (std::size_t i = 0; i < run.trace.size(); ++i) {
      opt::TraceRow row;
      row.index = static_cast<long>(i);
      row.x = Eigen::Map<const Eigen::VectorXd>(run.trace[i].x.data(),
                                                static_cast<Eigen::Index>(run.trace[i].x.size()));
      row.evaluation.cost = run.trace[i].cost;
      row.evaluation.status = opt::ParseEvalStatus(run.trace[i].status);
      row.best_cost = run.trace[i].best_cost;
      row.seconds = run.trace[i].seconds;
      csv.OnEvaluation(row);
    }
  }
}

// Tables 7-10: a row per family and set, the paper's PSO row in parentheses.
void PrintScenarioTable(const problems::ComparedTable& t, int width, bool metric_headers) {
  fmt::print("{:<10}", "");
  for (const auto& v : t.rows.front().values) {
    const std::string& c = v.column;
    const std::string header =
        metric_headers ? "pos " + c.substr(c.find('.') + 1) : c.substr(c.find('.') + 1);
    fmt::print(" {:>{}}", header, width);
  }
  fmt::print("\n");
  for (const auto& row : t.rows) {
    fmt::print("{:<10}", row.controller + (row.set == "published" ? " pub" : ""));
    for (const auto& v : row.values) fmt::print(" {:>{}}", Pair(v), width);
    fmt::print("\n");
  }
}

int RunReproduce(const ReproduceOptions& o) {
  if (!o.out.empty()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec || !fs::is_directory(o.out))
      throw InvalidInput(fmt::format("--out {}: cannot create the output directory ({})", o.out, ec.message()));
    RequireWritableTargets(o.out, {"reproduce.json"});
  }
  problems::ReproductionOptions options;
  options.seed = o.seed;
  options.threads = o.threads;
  options.budget = o.budget;
  if (!o.out.empty()) options.study_dir = fs::path(o.out) / "study";
  options.make_solver = [](std::string_view name) { return solvers::MakeSolver(name); };
  if (!o.quiet) {
    options.on_run = [](const study::RunRecord& run, long finished, long total, double elapsed_s) {
      fmt::print(stderr, "reproduce: {} {} best J {:.6g} ({} of {} runs, elapsed {:.1f} s)\n", run.problem,
                 run.optimizer, run.best_cost.value_or(std::nan("")), finished, total, elapsed_s);
    };
    options.on_family_evaluated = [](std::string_view c) {
      fmt::print(stderr, "reproduce: {} evaluated on S1, D1, D2, D3\n", c);
    };
  }
  problems::Reproduction r;
  ValidateAsOptions([&] { r = problems::ReproducePaper(options); },
                    {{"seed", "--seed"}, {"threads", "--threads"}, {"budget", "--budget"}});
  if (!o.out.empty()) {
    WriteTraces(r, o.out);
    for (const auto& f : r.families)
      io::SaveParameterSet(f.selected_set, fs::path(o.out) / (f.selected_set.name + ".json"));
  }

  fmt::print(
      "Table 6: objective J (qtune's runs, seed {}{}; paper in parentheses)\n", o.seed,
      o.budget ? fmt::format(", {} evaluations per run instead of the paper's budgets", *o.budget) : "");
  fmt::print("{:<6} {:>22} {:>22} {:>22} {:>10} {:>18}\n", "", "baseline J", "RCGA (GA) best J", "PSO best J",
             "selected", "published PSO set J");
  const problems::ComparedTable& t6 = TableOf(r, "table6");
  for (std::size_t i = 0; i < r.families.size(); ++i) {
    const auto& v = t6.rows[i].values;  // baseline, rcga, pso, published_pso
    fmt::print("{:<6} {:>22} {:>22} {:>22} {:>10} {:>18}\n", r.families[i].controller, Pair(v[0]), Pair(v[1]),
               Pair(v[2]), r.families[i].selected, Cell(Number(v[3].qtune), 5));
  }
  for (const char* id : {"table7", "table8"}) {
    const problems::ComparedTable& t = TableOf(r, id);
    fmt::print("\n{}: selected sets and the published PSO sets (pub); the paper's PSO row in parentheses\n",
               t.title);
    PrintScenarioTable(t, 20, true);
  }
  fmt::print(
      "\nTable 9 (D2): selected sets and the published PSO sets (pub); the paper's PSO row in parentheses\n");
  PrintScenarioTable(TableOf(r, "table9"), 22, false);
  fmt::print(
      "\nTable 10 (D3): selected and published (pub) sets; paper in parentheses (docs/model.md section 6: "
      "not "
      "reproducible)\n");
  PrintScenarioTable(TableOf(r, "table10"), 22, false);
  if (!o.out.empty()) {
    std::ofstream f(fs::path(o.out) / "reproduce.json");
    f << ReproductionJson(r).dump(2) << "\n";
    if (!f.flush()) throw InvalidInput(fmt::format("--out {}: writing reproduce.json failed", o.out));
    fmt::print("\nwritten: {}/reproduce.json, the tuning traces and the selected parameter files\n", o.out);
  }
  return 0;
}

}  // namespace

Run SetupReproduce(CLI::App& app) {
  auto o = std::make_shared<ReproduceOptions>();
  CLI::App* sub = app.add_subcommand("reproduce", "The whole study: 8 tuning runs, then Tables 6-10 beside the paper");
  sub->add_option("--out", o->out, "Directory for reproduce.json, traces and the selected parameter files")->check(NonEmpty());
  sub->add_option("--threads", o->threads, "Parallel evaluations (results do not depend on it)")
      ->capture_default_str()
      ->check(IntegerIn(1, kMaxThreads));
  sub->add_option("--seed", o->seed, "Random seed of every tuning run")
      ->capture_default_str()
      ->check(IntegerIn(0, kMaxSeed));
  sub->add_option(
         "--budget", o->budget,
         "Evaluations per tuning run instead of the paper's (600, 300 for hinf): a quick look, not the "
         "paper's protocol")
      ->check(IntegerIn(1, kMaxBudget));
  sub->add_flag("--quiet", o->quiet, "No progress on stderr");
  return [o] { return RunReproduce(*o); };
}

}  // namespace qtune::cli
