// The paper's study reproduced, as a library function: the tuning runs of Table 6, the selection of the
// better optimizer per family, and Tables 7-10 re-evaluated with the selected sets and with the published PSO
// sets, each value beside the paper's and its deviation. `qtune reproduce` prints this struct and writes its
// files; a user's study or test can call it directly.
//
// What it runs (the paper, "Quadrotor controller tuning as black-box optimization", Secs. 2.5-2.8):
//   - the families the paper tunes (the controllers whose descriptor has in_paper: PID, LQR, H-infinity, SMC,
//     in that order) x {RCGA, PSO} x one seed, each at its Sec. 2.5.3 budget (600 evaluations, 300 for
//     H-infinity), population 30, on the objective J of Sec. 2.5.2 (data/objectives/j.json) and the plant of
//     Table 2; as a study (lib/study), so an interrupted reproduction resumes where it stopped;
//   - per family the optimizer with the lower best J (RCGA on a tie, the paper's column order);
//   - S1, D1 (Tables 7, 8: step metrics), D2 (Table 9: tracking metrics; the recovery time on the paper's
//     0.01 s output grid) and the D3 sweep at 15 degree azimuths (Table 10: its summary) of the selected set
//     and of the published PSO set; J of the published baseline and PSO sets.
// The paper's values are read from data/published/ (qtune/io/published.h). Where a comparison is known not to
// reproduce (Table 10, D3: docs/model.md section 6) the table says so in its note.
//
// Results are deterministic: the same seed gives the same struct, whatever `threads` (wall times aside).
// Thread safety: one call at a time per study directory; the call uses `threads` threads of its own.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/problems/catalog.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/shipped_controllers.h"
#include "qtune/study/study.h"

namespace qtune::problems {

struct ReproductionOptions {
  long seed = 1;    // the seed of every tuning run, in [0, 2^63 - 1]
  int threads = 2;  // >= 1; the results do not depend on it
  // Evaluations per tuning run instead of each family's Sec. 2.5.3 budget, in [1, 10^9]: a quick look (a
  // smoke test, a short form in a test suite), not the paper's protocol. Empty: the paper's budgets.
  std::optional<long> budget;
  // Where the tuning runs are stored as a study (study.db: `qtune study report` and `export` read it). Empty:
  // a temporary directory, removed when the call returns. A directory holding an earlier reproduction with
  // the same seed resumes it; one of another seed or configuration is qtune::InvalidInput (the study's own
  // check).
  std::filesystem::path study_dir;
  // Makes the optimizers "rcga" and "pso" (solvers::MakeSolver for qtune's own; catalog.h says why it is
  // given).
  SolverFactory make_solver;
  // Progress, called on the calling thread: after each stored tuning run, and after each family's
  // re-evaluation on S1, D1, D2 and D3 (`controller` names it). Either may be empty.
  std::function<void(const study::RunRecord& run, long finished, long total, double elapsed_s)> on_run;
  std::function<void(std::string_view controller)> on_family_evaluated;
};

// One value of a table beside the paper's.
struct ComparedValue {
  std::string column;  // the column's name: a reported metric's path ("position.rise_time", "rmse",
                       // "summary.coverage_pct": qtune/sim/metric_table.h) or, in Table 6, the J column
                       // ("baseline", "rcga", "pso", "published_pso")
  std::string unit;    // the metric table's unit ("s", "m", "%", "deg", "" for a dimensionless value)
  std::optional<double>
      qtune;  // nullopt where the metric is undefined for this response (never settles, ...)
  std::optional<double> paper;  // nullopt where the paper has no value (a dash, or no such row or column)
  // qtune - paper in the column's unit, and that over |paper| (nullopt when either is missing, or paper is
  // 0).
  std::optional<double> deviation, relative_deviation;
};

struct ComparedRow {
  std::string controller;  // "pid", ...
  // "selected" (qtune's selected set), "published" (the paper's published PSO set re-evaluated by qtune), or,
  // in Table 6, "" (its sets are columns).
  std::string set;
  std::vector<ComparedValue> values;  // in the table's column order
};

struct ComparedTable {
  std::string id;        // "table6", "table7", "table8", "table9", "table10"
  std::string scenario;  // "s1", "d1", "d2", "d3"; Table 6: the tuning scenario "s1"
  std::string title;     // "Table 7 (S1)"
  // What the paper value of a row is: Table 6 the paper's J per column; Tables 7-10 the paper's PSO row of
  // the family, beside both the selected and the published set (the published set re-evaluated should match
  // it).
  std::string note;
  std::vector<ComparedRow> rows;  // families in the paper's order; Tables 7-10: selected, then published
};

// One finished tuning run of Table 6.
struct ReproducedRun {
  std::string optimizer;  // "rcga" or "pso"
  double best_j = 0.0;
  long evaluations = 0;
  double wall_time_s = 0.0;
  std::vector<std::string> parameter_names;  // the family's ParameterSpec names, in order
  std::vector<double> best_x;
};

// The responses of one parameter set on the four scenarios (Sec. 2.7).
struct ScenarioResponses {
  sim::StepEvaluation s1, d1;
  sim::TrackingEvaluation d2;
  sim::SweepEvaluation d3;  // 24 azimuths, 15 degrees apart
};

struct ReproducedFamily {
  std::string controller;
  double baseline_j = 0.0;          // J of the family's published baseline set (Table 3)
  double published_pso_j = 0.0;     // J of the family's published PSO set (Table 5)
  std::vector<ReproducedRun> runs;  // rcga, pso
  std::string selected;             // the optimizer of the lower best J
  sim::ParameterSet selected_set;   // named "<controller>-<optimizer>-seed<seed>", source "qtune reproduce"
  ScenarioResponses selected_responses, published_responses;
};

struct Reproduction {
  long seed = 1;
  int threads = 2;
  std::optional<long> budget;              // as in the options: empty for the paper's budgets
  std::vector<ReproducedFamily> families;  // the paper's order
  std::vector<study::RunRecord> runs;      // every tuning run as stored, with its trace
  std::vector<ComparedTable> tables;       // Tables 6, 7, 8, 9, 10
};

// Runs the reproduction. Throws qtune::InvalidInput for options out of range (naming the field: "seed: ...",
// "threads: ...", "budget: ..."), an unusable study_dir, missing or malformed shipped data (naming the file),
// and a tuning run that failed (the study's status names it); std::invalid_argument if make_solver is empty.
Reproduction ReproducePaper(const ReproductionOptions& options);

}  // namespace qtune::problems
