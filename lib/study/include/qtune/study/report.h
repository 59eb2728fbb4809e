// The statistics of a study (qtune study report): per problem and optimizer the distribution of the runs' best
// costs and their success against targets (ERT); per problem the pairwise Mann-Whitney U tests with Holm's
// correction and Vargha-Delaney effect sizes, and the Kruskal-Wallis test; across problems the ranking of the
// per-problem medians, the Friedman test and pairwise Wilcoxon signed-rank tests. Definitions: qtune/stats and
// docs/studies.md. Only finished runs count; a study still running gives a report of what is there.
//
// What is compared is each run's best cost (the problem's cost units: J, dimensionless, for the tuning
// families); running times are in evaluations. These statistics are qtune's, not the paper's: the paper reports
// one run per optimizer and family (Table 6) and cautions itself that this is no evidence (Sec. 2.5.3).
// The report types are plain data, filled by BuildReport; undefined statistics are nullopt (null in the JSON,
// "-" in the text). The functions are reentrant; BuildReport reads the store and so follows its thread rule.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "qtune/stats/statistics.h"
#include "qtune/study/store.h"

namespace qtune::study {

// Success against one target by one optimizer on one problem.
struct TargetResult {
  double target = 0.0;       // a cost, in the problem's units
  long runs = 0;             // the optimizer's finished runs on the problem
  long successes = 0;        // runs whose best cost reached the target (<=)
  double success_rate = 0.0;  // successes / runs; 0 without runs
  std::optional<double> ert;  // COCO's expected running time: evaluations of all runs (to the first success, or
                              // all of an unsuccessful run) / successes; nullopt without a success
};

// One optimizer on one problem.
struct OptimizerResult {
  std::string optimizer;  // the label
  // n, median, q1, q3 (numpy.percentile's linear method), mean, sd (n - 1), min, max; nullopt where n is too
  // small for them (every one with n = 0).
  stats::Summary best_cost;  // of the runs' best costs
  std::vector<TargetResult> targets;  // one per ProblemReport::targets, in that order
};

// The two-sided Mann-Whitney U test and the Vargha-Delaney effect size between the best costs of optimizers a and
// b on one problem (docs/studies.md "The report"). With fewer than kMinRunsForTests runs on a side every optional
// is nullopt and u is 0 (meaningless: the JSON writes null). `exact`: the exact null distribution (both samples
// at most 8 values, no ties), else the normal approximation with tie and continuity corrections.
struct PairwiseResult {
  std::string a, b;  // labels, a listed before b
  double u = 0.0;  // Mann-Whitney U of sample a
  bool exact = false;
  // p_holm: Holm's step-down adjustment over this problem's pairs that have a test. a12: P(a run of a has a lower
  // cost than a run of b), ties one half; > 0.5 favours a.
  std::optional<double> p_value, p_holm, a12;
  std::string magnitude;  // of a12; empty when a12 is undefined
  // (on max(A12, 1 - A12): "negligible" < 0.56 <= "small" < 0.64 <= "medium" < 0.71 <= "large")
};

// The fewest finished runs of an optimizer on a problem for a pairwise test, an effect size or Kruskal-Wallis:
// with one run a side, U, p and A12 restate the two values and claim nothing (p = 1, A12 0 or 1, "large").
inline constexpr std::size_t kMinRunsForTests = 2;

struct ProblemReport {
  std::string problem;  // the label
  std::string cost_unit;   // the best costs' unit (opt::Problem::CostUnit; "" dimensionless or not stored)
  std::string definition;  // opt::Problem::Definition() as stored ("" in a study made before qtune stored it)
  // The spec's targets for the problem, else every tenth of the 51 DefaultTargetsOf (six values, fewer when the
  // default targets collapse to one); empty without a finished run.
  std::vector<double> targets;  // as used for TargetResult (the spec's, else default report targets)
  bool default_targets = true;  // false: the specification's
  std::vector<OptimizerResult> optimizers;  // in specification order
  std::vector<PairwiseResult> pairwise;     // every pair (a before b in specification order)
  // H with the tie correction and its chi-square p-value (whose fields may still be nullopt, e.g. all ties).
  std::optional<stats::KruskalResult> kruskal;  // with at least 3 optimizers, each with kMinRunsForTests runs
  std::string note;  // why tests are missing (an optimizer with fewer than kMinRunsForTests runs); empty if none
};

// The two-sided Wilcoxon signed-rank test between the per-problem medians of two optimizers (paired by problem):
// w the smaller signed-rank sum, exact for n <= 50 without ties, Holm-adjusted over the pairs. n counts problems,
// so few problems cannot give a small p (with 4: p >= 0.125, docs/studies.md).
struct AcrossPairwise {
  std::string a, b;
  int n = 0;  // non-zero differences of the per-problem medians
  bool exact = false;
  std::optional<double> w, p_value, p_holm;  // nullopt for n = 0
};

// The comparison across problems; ranks, mean_ranks, friedman and pairwise are empty unless `available`.
struct AcrossReport {
  bool available = false;  // at least 2 problems and 2 optimizers with finished runs in every problem
  // Every problem of the study; the optimizers that have finished runs in all of them (specification order).
  std::vector<std::string> problems, optimizers;
  // Ranks 1 = best (lowest median), ties averaged, in `problems` order.
  std::map<std::string, std::vector<double>> ranks;  // optimizer -> rank of its median in each problem
  std::map<std::string, double> mean_ranks;
  std::optional<stats::FriedmanResult> friedman;  // with at least 3 optimizers
  std::vector<AcrossPairwise> pairwise;           // every pair of `optimizers`, a listed before b
};

struct StudyReport {
  std::string name, spec_sha256;
  double alpha = 0.05;           // for the text's marks (the JSON records it)
  long total = 0, finished = 0;  // runs of the plan; finished runs with a best cost
  bool complete = false;         // finished == total
  std::vector<ProblemReport> problems;
  AcrossReport across;
};

// alpha in (0, 1): the level at which the text report marks differences (the JSON gives the p-values).
// Throws qtune::InvalidInput "alpha: must be in (0, 1)", the specification's parse errors (it re-reads the stored
// text for its targets) and the store's query errors. Loads every stored run with its trace into memory. Works on
// a store opened for reading, also while the study runs.
StudyReport BuildReport(const StudyStore& store, double alpha);
std::string ReportJson(const StudyReport& r);  // docs/studies.md names; undefined values null
// For people: per problem the optimizers ranked by median, the targets' success rates and ERTs, the pairwise
// tests with "*" where p_holm < alpha; then the across-problem ranks and tests.
std::string ReportText(const StudyReport& r);

// The default targets of a problem (docs/studies.md): 51 values log-uniform between the best cost of the whole
// study on the problem and the median over runs of each run's first cost (linear when the best is not
// positive; one value when both ends coincide). Empty without a finished run.
// Counts only finished runs with a trace (runs loaded with_trace). The lowest target is exactly the best cost,
// so at least one run reaches it; the highest is max(best, median of first costs). Never throws.
std::vector<double> DefaultTargets(const std::vector<RunRecord>& runs_of_problem);
// The same over records held elsewhere (the report and the exports pass their runs without copying traces).
// The pointers must be non-null and valid during the call.
std::vector<double> DefaultTargetsOf(const std::vector<const RunRecord*>& runs_of_problem);

}  // namespace qtune::study
