// The statistics of a study (qtune study report): per problem and optimizer the distribution of the runs' best
// costs and their success against targets (ERT); per problem the pairwise Mann-Whitney U tests with Holm's
// correction and Vargha-Delaney effect sizes, and the Kruskal-Wallis test; across problems the ranking of the
// per-problem medians, the Friedman test and pairwise Wilcoxon signed-rank tests. Definitions: qtune/stats and
// docs/studies.md. Only finished runs count; a study still running gives a report of what is there.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "qtune/stats/statistics.h"
#include "qtune/study/store.h"

namespace qtune::study {

struct TargetResult {
  double target = 0.0;
  long runs = 0;
  long successes = 0;        // runs whose best cost reached the target (<=)
  double success_rate = 0.0;
  std::optional<double> ert;  // COCO's expected running time: evaluations of all runs (to the first success, or
                              // all of an unsuccessful run) / successes; nullopt without a success
};

struct OptimizerResult {
  std::string optimizer;
  stats::Summary best_cost;  // of the runs' best costs
  std::vector<TargetResult> targets;
};

struct PairwiseResult {
  std::string a, b;
  double u = 0.0;  // Mann-Whitney U of sample a
  bool exact = false;
  std::optional<double> p_value, p_holm, a12;
  std::string magnitude;  // of a12; empty when a12 is undefined
};

// The fewest finished runs of an optimizer on a problem for a pairwise test, an effect size or Kruskal-Wallis:
// with one run a side, U, p and A12 restate the two values and claim nothing (p = 1, A12 0 or 1, "large").
inline constexpr std::size_t kMinRunsForTests = 2;

struct ProblemReport {
  std::string problem;
  std::vector<double> targets;  // as used for TargetResult (the spec's, else default report targets)
  bool default_targets = true;
  std::vector<OptimizerResult> optimizers;  // in specification order
  std::vector<PairwiseResult> pairwise;     // every pair (a before b in specification order)
  std::optional<stats::KruskalResult> kruskal;  // with at least 3 optimizers, each with kMinRunsForTests runs
  std::string note;  // why tests are missing (an optimizer with fewer than kMinRunsForTests runs); empty if none
};

struct AcrossPairwise {
  std::string a, b;
  int n = 0;  // non-zero differences of the per-problem medians
  bool exact = false;
  std::optional<double> w, p_value, p_holm;
};

struct AcrossReport {
  bool available = false;  // at least 2 problems and 2 optimizers with finished runs in every problem
  std::vector<std::string> problems, optimizers;
  std::map<std::string, std::vector<double>> ranks;  // optimizer -> rank of its median in each problem
  std::map<std::string, double> mean_ranks;
  std::optional<stats::FriedmanResult> friedman;  // with at least 3 optimizers
  std::vector<AcrossPairwise> pairwise;
};

struct StudyReport {
  std::string name, spec_sha256;
  double alpha = 0.05;
  long total = 0, finished = 0;
  bool complete = false;
  std::vector<ProblemReport> problems;
  AcrossReport across;
};

// alpha in (0, 1): the level at which the text report marks differences (the JSON gives the p-values).
StudyReport BuildReport(const StudyStore& store, double alpha);
std::string ReportJson(const StudyReport& r);  // docs/studies.md names; undefined values null
std::string ReportText(const StudyReport& r);

// The default targets of a problem (docs/studies.md): 51 values log-uniform between the best cost of the whole
// study on the problem and the median over runs of each run's first cost (linear when the best is not
// positive; one value when both ends coincide). Empty without a finished run.
std::vector<double> DefaultTargets(const std::vector<RunRecord>& runs_of_problem);
// The same over records held elsewhere (the report and the exports pass their runs without copying traces).
std::vector<double> DefaultTargetsOf(const std::vector<const RunRecord*>& runs_of_problem);

}  // namespace qtune::study
