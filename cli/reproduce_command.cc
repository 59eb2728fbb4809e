// qtune reproduce [--out DIR] [--threads T] [--seed S] [--quiet]
// The whole study on the default configuration: the 8 tuning runs of Table 6 (PID, LQR, H-infinity, SMC x RCGA,
// PSO; budget-matched per Sec. 2.5.3, one fixed seed), the better optimizer per family, then S1, D1, D2 and the D3
// sweep with the selected sets and with the published PSO sets, printed beside the paper's values (Tables 6-10),
// and J of the published sets.
// With --out: reproduce.json (everything printed), one trace CSV per tuning run, the selected parameter files, and
// the tuning runs as a study (DIR/study/study.db: qtune study report and export read it).
#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <cmath>
#include <fstream>

#include <unistd.h>

#include "commands.h"
#include "common.h"
#include "published.h"
#include "qtune/opt/trace.h"
#include "qtune/problems/tuning.h"
#include "qtune/sim/evaluate.h"
#include "qtune/solvers/registry.h"
#include "qtune/study/runner.h"
#include "qtune/study/store.h"
#include "report.h"
#include "study_catalog.h"

namespace qtune::cli {
namespace {

namespace fs = std::filesystem;

struct ReproduceOptions {
  std::string out;
  int threads = 2;
  long seed = 1;
  bool quiet = false;
};

json PaperRow(const json& table, const std::string& controller, const std::string& set) {
  if (!table.is_object()) return json();
  for (const auto& r : table["rows"]) {
    if (r.value("controller", "") == controller && r.value("set", "") == set) return r;
  }
  return json();
}

std::string Pair(const json& ours, const json& paper) { return fmt::format("{} ({})", Cell(ours, 5), Cell(paper, 5)); }

int RunReproduce(const ReproduceOptions& o) {
  if (o.threads < 1) throw InvalidInput(fmt::format("--threads: must be >= 1, got {}", o.threads));
  if (o.seed < 0) throw InvalidInput(fmt::format("--seed: must be >= 0, got {}", o.seed));
  if (!o.out.empty()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec || !fs::is_directory(o.out))
      throw InvalidInput(fmt::format("--out {}: cannot create the output directory ({})", o.out, ec.message()));
    RequireWritableTargets(o.out, {"reproduce.json"});
  }
  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const problems::ObjectiveSettings settings = problems::DefaultObjectiveSettings();
  const sim::Scenario tuning = io::ShippedScenario(settings.scenario);
  const json table6 = ReadPublishedTable("table6_objective.json");
  json doc = {{"seed", o.seed}, {"threads", o.threads}};
  json families = json::object();

  // Table 6: the 8 tuning runs, as a study on the study runner (lib/study): 4 families x {rcga, pso} x one
  // seed, budget-matched (Sec. 2.5.3). With --out the study is DIR/study (qtune study report/export read it, and
  // an interrupted reproduce resumes there); without, it lives in a temporary directory.
  // The paper's configurations, in the registry's (the paper's) order, each with its Sec. 2.5.3 budget.
  std::vector<std::string> paper_families;
  json problem_entries = json::array();
  for (const sim::Controller* c : sim::Controllers()) {
    if (!c->Info().in_paper) continue;
    paper_families.push_back(c->Info().name);
    problem_entries.push_back({{"problem", c->Info().name}, {"budget", c->Info().paper_budget}});
  }
  const std::string spec_text =
      json{{"name", "reproduce"}, {"problems", problem_entries}, {"optimizers", {"rcga", "pso"}},
           {"seeds", {o.seed}}, {"budget", 600}, {"population", 30}}.dump();
  const study::PreparedStudy prepared(study::ParseStudySpec(spec_text, "qtune reproduce"), QtuneCatalog());
  const bool temporary = o.out.empty();
  const fs::path study_dir =
      temporary ? fs::temp_directory_path() / fmt::format("qtune-reproduce-{}", ::getpid()) : fs::path(o.out) / "study";
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      if (!dir.empty()) fs::remove_all(dir, ec);
    }
  } cleanup{temporary ? study_dir : fs::path()};
  if (temporary) {
    std::error_code ec;
    fs::remove_all(study_dir, ec);  // a leftover of a crashed process that had the same pid
  }
  std::vector<study::RunRecord> runs;
  {
    auto store = study::StudyStore::OpenForWriting(study_dir, study::LayoutOf(prepared));
    study::RunStudyOptions options;
    options.threads = o.threads;
    options.on_progress = [&](const study::StudyProgress& p) {
      if (!o.quiet)
        fmt::print(stderr, "reproduce: {} {} best J {:.6g} ({} of {} runs, elapsed {:.1f} s)\n", p.last->problem,
                   p.last->optimizer, p.last->best_cost.value_or(std::nan("")), p.finished, p.total, p.elapsed_s);
    };
    const study::RunStudyResult r = study::RunStudy(prepared, *store, options);
    if (r.failed) throw InvalidInput(fmt::format("reproduce: {} tuning runs failed (qtune study status {})", r.failed,
                                                 study_dir.string()));
    runs = store->LoadRuns(true);
  }
  for (const std::string& c : paper_families) {
    json fam;
    auto j_of = [&](const std::string& name) {
      return Number(problems::EvaluateObjective(plant, io::ResolveParameterSet(name), tuning, settings.weights,
                                                settings.failure_penalty).cost);
    };
    fam["baseline_j"] = j_of(c + "-baseline");
    fam["published_pso_j"] = j_of(c + "-pso");
    double best = std::numeric_limits<double>::infinity();
    for (const char* optimizer : {"rcga", "pso"}) {
      const auto it = std::find_if(runs.begin(), runs.end(), [&](const study::RunRecord& r) {
        return r.problem == c && r.optimizer == optimizer && r.status == "finished";
      });
      if (it == runs.end() || !it->best_cost)
        throw InvalidInput(fmt::format("reproduce: the {} {} run did not finish", c, optimizer));
      const study::RunRecord& r = *it;
      if (!o.out.empty()) {
        opt::CsvTraceSink csv(fs::path(o.out) / fmt::format("trace-{}-{}.csv", c, optimizer), r.parameter_names);
        for (std::size_t i = 0; i < r.trace.size(); ++i) {
          opt::TraceRow row;
          row.index = static_cast<long>(i);
          row.x = Eigen::Map<const Eigen::VectorXd>(r.trace[i].x.data(), static_cast<Eigen::Index>(r.trace[i].x.size()));
          row.evaluation.cost = r.trace[i].cost;
          row.evaluation.status = opt::ParseEvalStatus(r.trace[i].status);
          row.best_cost = r.trace[i].best_cost;
          row.seconds = r.trace[i].seconds;
          csv.OnEvaluation(row);
        }
      }
      json run = {{"best_j", Number(*r.best_cost)}, {"evaluations", r.evaluations}, {"wall_time_s", r.wall_time_s}};
      json params = json::object();
      for (std::size_t i = 0; i < r.parameter_names.size(); ++i) params[r.parameter_names[i]] = r.best_x[i];
      run["parameters"] = params;
      fam[optimizer] = run;
      if (*r.best_cost < best) {
        best = *r.best_cost;
        fam["selected"] = optimizer;
        fam["selected_values"] = r.best_x;
      }
    }
    families[c] = fam;
  }

  // Tables 7-10 with the selected sets.
  for (const std::string& c : paper_families) {  // the paper's row order
    json& fam = families[c];
    sim::ParameterSet set;
    set.controller = &sim::FindController(c);
    set.values = fam["selected_values"].get<std::vector<double>>();
    set.name = fmt::format("{}-{}-seed{}", c, fam["selected"].get<std::string>(), o.seed);
    set.source = "qtune reproduce";
    if (!o.out.empty()) io::SaveParameterSet(set, fs::path(o.out) / (set.name + ".json"));
    // The selected set and, for comparison, the published PSO set of the same family.
    const sim::ParameterSet published = io::ResolveParameterSet(c + "-pso");
    for (const auto& [prefix, s] : {std::pair<std::string, const sim::ParameterSet*>{"", &set},
                                    std::pair<std::string, const sim::ParameterSet*>{"published_", &published}}) {
      fam[prefix + "s1"] = ToJson(sim::EvaluateStep(plant, *s, io::ShippedScenario("s1")));
      fam[prefix + "d1"] = ToJson(sim::EvaluateStep(plant, *s, io::ShippedScenario("d1")));
      fam[prefix + "d2"] = ToJson(sim::EvaluateTracking(plant, *s, io::ShippedScenario("d2")));
      fam[prefix + "d3"] = ToJson(
          sim::EvaluateSweep(plant, *s, io::ShippedScenario("d3"), {.azimuth_step_deg = 15.0}))["summary"];
    }
    if (!o.quiet) fmt::print(stderr, "reproduce: {} evaluated on S1, D1, D2, D3\n", c);
    fam.erase("selected_values");
  }
  doc["families"] = families;

  // Print.
  fmt::print("Table 6: objective J (qtune's runs, seed {}; paper in parentheses)\n", o.seed);
  fmt::print("{:<6} {:>22} {:>22} {:>22} {:>10} {:>18}\n", "", "baseline J", "RCGA (GA) best J", "PSO best J",
             "selected", "published PSO set J");
  for (const std::string& c : paper_families) {
      const json& fam = families[c];
    const json p = [&] {
      if (table6.is_object())
        for (const auto& r : table6["rows"]) if (r.value("controller", "") == c) return r;
      return json();
    }();
    fmt::print("{:<6} {:>22} {:>22} {:>22} {:>10} {:>18}\n", c, Pair(fam["baseline_j"], p.value("baseline", json())),
               Pair(fam["rcga"]["best_j"], p.value("ga", json())), Pair(fam["pso"]["best_j"], p.value("pso", json())),
               fam["selected"].get<std::string>(), Cell(fam["published_pso_j"], 5));
  }
  const json t7 = ReadPublishedTable("table7_s1.json"), t8 = ReadPublishedTable("table8_d1.json"),
             t9 = ReadPublishedTable("table9_d2.json"), t10 = ReadPublishedTable("table10_d3.json");
  for (const auto& [label, key, table] :
       {std::tuple{"Table 7 (S1)", "s1", t7}, std::tuple{"Table 8 (D1)", "d1", t8}}) {
    fmt::print("\n{}: selected sets and the published PSO sets (pub); the paper's PSO row in parentheses\n{:<10}",
               label, "");
    const char* cols[] = {"rise_time", "settling_time", "overshoot_pct", "iae", "itae"};
    for (const char* k : cols) fmt::print(" {:>20}", std::string("pos ") + k);
    fmt::print("\n");
    for (const std::string& c : paper_families) {
      const json& fam = families[c];
      const json paper = PaperRow(table, c, "pso");
      for (const std::string prefix : {"", "published_"}) {
        fmt::print("{:<10}", c + (prefix.empty() ? "" : " pub"));
        for (const char* k : cols)
          fmt::print(" {:>20}",
                     Pair(fam[prefix + key]["position"][k], paper.is_null() ? json() : paper["position"][k]));
        fmt::print("\n");
      }
    }
  }
  fmt::print("\nTable 9 (D2): selected sets and the published PSO sets (pub); the paper's PSO row in parentheses\n{:<10}",
             "");
  const char* d2cols[] = {"rmse", "mae", "iae", "ise", "recovery_time_output_grid", "effort_normalized"};
  for (const char* k : d2cols) fmt::print(" {:>22}", k);
  fmt::print("\n");
  for (const std::string& c : paper_families) {
      const json& fam = families[c];
    const json paper = PaperRow(t9, c, "pso");
    for (const std::string prefix : {"", "published_"}) {
      fmt::print("{:<10}", c + (prefix.empty() ? "" : " pub"));
      for (const char* k : d2cols) {
        const std::string pk = std::string(k) == "recovery_time_output_grid" ? "recovery_time" : k;
        fmt::print(" {:>22}", Pair(fam[prefix + "d2"][k], paper.is_null() ? json() : paper[pk]));
      }
      fmt::print("\n");
    }
  }
  fmt::print("\nTable 10 (D3): selected and published (pub) sets; paper in parentheses (docs/model.md section 6: not "
             "reproducible)\n{:<10}", "");
  const char* d3cols[] = {"coverage_pct", "worst_tilt_deg", "worst_excursion_deg", "max_saturation_pct", "r_max"};
  for (const char* k : d3cols) fmt::print(" {:>22}", k);
  fmt::print("\n");
  for (const std::string& c : paper_families) {
      const json& fam = families[c];
    const json paper = PaperRow(t10, c, "pso");
    for (const std::string prefix : {"", "published_"}) {
      const json& d3 = fam[prefix + "d3"];
      fmt::print("{:<10}", c + (prefix.empty() ? "" : " pub"));
      for (const char* k : d3cols)
        fmt::print(" {:>22}", Pair(d3.is_null() ? json() : d3[k], paper.is_null() ? json() : paper[k]));
      fmt::print("\n");
    }
  }
  if (!o.out.empty()) {
    std::ofstream f(fs::path(o.out) / "reproduce.json");
    f << doc.dump(2) << "\n";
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
  sub->add_flag("--quiet", o->quiet, "No progress on stderr");
  return [o] { return RunReproduce(*o); };
}

}  // namespace qtune::cli
