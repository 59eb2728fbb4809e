#include "qtune/problems/reproduction.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <system_error>
#include <tuple>

#include "qtune/core/error.h"
#include "qtune/io/data.h"
#include "qtune/io/published.h"
#include "qtune/problems/tuning.h"
#include "qtune/sim/metric_table.h"
#include "qtune/study/runner.h"
#include "qtune/study/store.h"

namespace qtune::problems {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::optional<double> Finite(std::optional<double> v) { return v && std::isfinite(*v) ? v : std::nullopt; }

// A published value: a number, or nullopt for the paper's dash or a missing key. ReadPublishedTable has
// checked that every leaf is a number or null.
std::optional<double> PaperValue(const json& v) {
  return v.is_number() ? std::optional<double>(v.get<double>()) : std::nullopt;
}

ComparedValue Compare(std::string column, std::string unit, std::optional<double> ours,
                      std::optional<double> paper) {
  ComparedValue c{std::move(column), std::move(unit), Finite(ours), paper, std::nullopt, std::nullopt};
  if (c.qtune && c.paper) {
    c.deviation = *c.qtune - *c.paper;
    if (*c.paper != 0.0) c.relative_deviation = *c.deviation / std::abs(*c.paper);
  }
  return c;
}

// The value of a reported metric for one evaluation, by its path in the metric table.
const sim::ReportedMetric& Metric(std::string_view path, sim::MetricsKind kind) {
  const sim::ReportedMetric* m = sim::FindReportedMetric(path, kind);
  if (m == nullptr) throw std::logic_error(fmt::format("reproduction: no reported metric '{}'", path));
  return *m;
}

// Tables 7-10: per family the selected and the published set, against the paper's PSO row. Each column pairs
// a metric path with the paper's key path ("recovery_time_output_grid" with "recovery_time").
template <class Responses>
ComparedTable ScenarioTable(std::string id, std::string scenario, std::string title, const json& published,
                            const std::vector<ReproducedFamily>& families, sim::MetricsKind kind,
                            std::initializer_list<std::pair<const char*, const char*>> columns,
                            Responses responses_of) {
  ComparedTable t{std::move(id),
                  std::move(scenario),
                  std::move(title),
                  "the paper's PSO row of each family beside qtune's selected set and the published PSO set "
                  "re-evaluated by qtune",
                  {}};
  for (const ReproducedFamily& f : families) {
    const json paper = io::PublishedRow(published, f.controller, "pso");
    for (const char* set : {"selected", "published"}) {
      ComparedRow row{f.controller, set, {}};
      const ScenarioResponses& r =
          std::string_view(set) == "selected" ? f.selected_responses : f.published_responses;
      for (const auto& [path, paper_path] : columns) {
        const sim::ReportedMetric& m = Metric(path, kind);
        std::optional<double> paper_value;
        if (!paper.is_null()) {
          std::string pointer = std::string("/") + paper_path;
          std::replace(pointer.begin(), pointer.end(), '.', '/');
          const json::json_pointer p(pointer);
          if (paper.contains(p)) paper_value = PaperValue(paper[p]);
        }
        row.values.push_back(Compare(m.path, m.unit, responses_of(m, r), paper_value));
      }
      t.rows.push_back(std::move(row));
    }
  }
  return t;
}

}  // namespace

Reproduction ReproducePaper(const ReproductionOptions& o) {
  if (o.threads < 1) throw InvalidInput(fmt::format("threads: must be >= 1, got {}", o.threads));
  if (o.seed < 0) throw InvalidInput(fmt::format("seed: must be >= 0, got {}", o.seed));
  if (o.budget && (*o.budget < 1 || *o.budget > 1'000'000'000))
    throw InvalidInput(fmt::format("budget: must be in [1, 1000000000], got {}", *o.budget));
  if (!o.make_solver) throw std::invalid_argument("problems::ReproducePaper: make_solver is empty");

  const model::QuadrotorParams plant = io::DefaultPlantParams();
  const ObjectiveSettings settings = DefaultObjectiveSettings();
  const sim::Scenario tuning = io::ShippedScenario(settings.scenario);
  // Every published table is read (and checked) before the hour of tuning, not after it.
  const json table6 = io::ReadPublishedTable("table6_objective.json");
  const json table7 = io::ReadPublishedTable("table7_s1.json"),
             table8 = io::ReadPublishedTable("table8_d1.json");
  const json table9 = io::ReadPublishedTable("table9_d2.json"),
             table10 = io::ReadPublishedTable("table10_d3.json");

  Reproduction out;
  out.seed = o.seed;
  out.threads = o.threads;
  out.budget = o.budget;

  // Table 6: the tuning runs, as a study: the paper's families x {rcga, pso} x one seed, each at its
  // Sec. 2.5.3 budget, in the registry's (the paper's) order.
  std::vector<std::string> paper_families;
  json problem_entries = json::array();
  for (const sim::Controller* c : sim::Controllers()) {
    if (!c->Info().in_paper) continue;
    paper_families.push_back(c->Info().name);
    problem_entries.push_back(
        {{"problem", c->Info().name}, {"budget", o.budget.value_or(c->Info().paper_budget)}});
  }
  const std::string spec_text = json{
      {"name", "reproduce"},
      {"problems", problem_entries},
      {"optimizers", {"rcga", "pso"}},
      {"seeds", {o.seed}},
      {"budget", 600},
      {"population", 30}}.dump();
  const study::PreparedStudy prepared(study::ParseStudySpec(spec_text, "qtune reproduce"),
                                      StudyCatalog(o.make_solver));
  const bool temporary = o.study_dir.empty();
  const fs::path study_dir =
      temporary ? fs::temp_directory_path() / fmt::format("qtune-reproduce-{}", ::getpid()) : o.study_dir;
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
  {
    auto store = study::StudyStore::OpenForWriting(study_dir, study::LayoutOf(prepared));
    study::RunStudyOptions options;
    options.threads = o.threads;
    if (o.on_run)
      options.on_progress = [&](const study::StudyProgress& p) {
        o.on_run(*p.last, p.finished, p.total, p.elapsed_s);
      };
    const study::RunStudyResult r = study::RunStudy(prepared, *store, options);
    if (r.failed)
      throw InvalidInput(fmt::format("reproduce: {} tuning runs failed (qtune study status {})", r.failed,
                                     study_dir.string()));
    out.runs = store->LoadRuns(true);
  }

  for (const std::string& c : paper_families) {
    ReproducedFamily fam;
    fam.controller = c;
    auto j_of = [&](const std::string& name) {
      return EvaluateObjective(plant, io::ResolveParameterSet(name), tuning, settings.weights,
                               settings.failure_penalty)
          .cost;
    };
    fam.baseline_j = j_of(c + "-baseline");
    fam.published_pso_j = j_of(c + "-pso");
    double best = std::numeric_limits<double>::infinity();
    for (const char* optimizer : {"rcga", "pso"}) {
      const auto it = std::find_if(out.runs.begin(), out.runs.end(), [&](const study::RunRecord& r) {
        return r.problem == c && r.optimizer == optimizer && r.status == "finished";
      });
      if (it == out.runs.end() || !it->best_cost)
        throw InvalidInput(fmt::format("reproduce: the {} {} run did not finish", c, optimizer));
      fam.runs.push_back(
          {optimizer, *it->best_cost, it->evaluations, it->wall_time_s, it->parameter_names, it->best_x});
      if (*it->best_cost < best) {  // strictly lower: RCGA on a tie
        best = *it->best_cost;
        fam.selected = optimizer;
        fam.selected_set.values = it->best_x;
      }
    }
    fam.selected_set.controller = &sim::FindController(c);
    fam.selected_set.name = fmt::format("{}-{}-seed{}", c, fam.selected, o.seed);
    fam.selected_set.source = "qtune reproduce";

    // Tables 7-10: the selected set and, for comparison, the published PSO set of the same family.
    const sim::ParameterSet published = io::ResolveParameterSet(c + "-pso");
    using SetAndResponses = std::pair<const sim::ParameterSet*, ScenarioResponses*>;
    for (const auto& [set, responses] : {SetAndResponses{&fam.selected_set, &fam.selected_responses},
                                         SetAndResponses{&published, &fam.published_responses}}) {
      responses->s1 = sim::EvaluateStep(plant, *set, io::ShippedScenario("s1"));
      responses->d1 = sim::EvaluateStep(plant, *set, io::ShippedScenario("d1"));
      responses->d2 = sim::EvaluateTracking(plant, *set, io::ShippedScenario("d2"));
      responses->d3 = sim::EvaluateSweep(plant, *set, io::ShippedScenario("d3"), {.azimuth_step_deg = 15.0});
    }
    if (o.on_family_evaluated) o.on_family_evaluated(c);
    out.families.push_back(std::move(fam));
  }

  // Table 6: J of the baseline and published sets and the two runs' best J, against the paper's columns.
  {
    ComparedTable t{
        "table6",
        settings.scenario,
        "Table 6 (objective J)",
        "J of the published baseline set, of the two runs' best sets and of the published PSO set "
        "re-evaluated by qtune, against the paper's baseline, GA and PSO columns",
        {}};
    for (const ReproducedFamily& f : out.families) {
      const json paper = io::PublishedRow(table6, f.controller, "");
      auto column = [&](const char* key) {
        return paper.is_object() && paper.contains(key) ? PaperValue(paper[key]) : std::nullopt;
      };
      ComparedRow row{f.controller, "", {}};
      row.values.push_back(Compare("baseline", "", f.baseline_j, column("baseline")));
      row.values.push_back(Compare("rcga", "", f.runs[0].best_j, column("ga")));
      row.values.push_back(Compare("pso", "", f.runs[1].best_j, column("pso")));
      row.values.push_back(Compare("published_pso", "", f.published_pso_j, column("pso")));
      t.rows.push_back(std::move(row));
    }
    out.tables.push_back(std::move(t));
  }
  const auto step = [](const sim::ReportedMetric& m, const sim::StepEvaluation& e) { return m.step(e); };
  const std::initializer_list<std::pair<const char*, const char*>> step_columns = {
      {"position.rise_time", "position.rise_time"},
      {"position.settling_time", "position.settling_time"},
      {"position.overshoot_pct", "position.overshoot_pct"},
      {"position.iae", "position.iae"},
      {"position.itae", "position.itae"}};
  out.tables.push_back(ScenarioTable(
      "table7", "s1", "Table 7 (S1)", table7, out.families, sim::MetricsKind::kStep, step_columns,
      [&](const sim::ReportedMetric& m, const ScenarioResponses& r) { return step(m, r.s1); }));
  out.tables.push_back(ScenarioTable(
      "table8", "d1", "Table 8 (D1)", table8, out.families, sim::MetricsKind::kStep, step_columns,
      [&](const sim::ReportedMetric& m, const ScenarioResponses& r) { return step(m, r.d1); }));
  // The paper's D2 recovery time is read on its 0.01 s output grid (docs/model.md section 4).
  out.tables.push_back(ScenarioTable(
      "table9", "d2", "Table 9 (D2)", table9, out.families, sim::MetricsKind::kTracking,
      {{"rmse", "rmse"},
       {"mae", "mae"},
       {"iae", "iae"},
       {"ise", "ise"},
       {"recovery_time_output_grid", "recovery_time"},
       {"effort_normalized", "effort_normalized"}},
      [](const sim::ReportedMetric& m, const ScenarioResponses& r) { return m.tracking(r.d2); }));
  ComparedTable t10 =
      ScenarioTable("table10", "d3", "Table 10 (D3)", table10, out.families, sim::MetricsKind::kSweep,
                    {{"summary.coverage_pct", "coverage_pct"},
                     {"summary.worst_tilt_deg", "worst_tilt_deg"},
                     {"summary.worst_excursion_deg", "worst_excursion_deg"},
                     {"summary.max_saturation_pct", "max_saturation_pct"},
                     {"summary.r_max", "r_max"}},
                    [](const sim::ReportedMetric& m, const ScenarioResponses& r) { return m.sweep(r.d3); });
  t10.note += "; not reproducible from the paper's description (docs/model.md section 6)";
  out.tables.push_back(std::move(t10));
  return out;
}

}  // namespace qtune::problems
