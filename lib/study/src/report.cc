#include "qtune/study/report.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "qtune/core/error.h"

namespace qtune::study {
namespace {

using ojson = nlohmann::ordered_json;

ojson Num(const std::optional<double>& v) { return v && std::isfinite(*v) ? ojson(*v) : ojson(nullptr); }

std::string Cell(const std::optional<double>& v, int precision = 5) {
  return v && std::isfinite(*v) ? fmt::format("{:.{}g}", *v, precision) : std::string("-");
}

// The evaluation (1-based) at which a run's best-so-far cost first reaches `target`; nullopt if it never does.
std::optional<long> FirstHit(const RunRecord& r, double target) {
  for (std::size_t i = 0; i < r.trace.size(); ++i)
    if (r.trace[i].best_cost <= target) return static_cast<long>(i) + 1;
  return std::nullopt;
}

}  // namespace

std::vector<double> DefaultTargets(const std::vector<RunRecord>& runs) {
  std::vector<const RunRecord*> pointers;
  for (const RunRecord& r : runs) pointers.push_back(&r);
  return DefaultTargetsOf(pointers);
}

std::vector<double> DefaultTargetsOf(const std::vector<const RunRecord*>& runs) {
  std::vector<double> first;
  double best = std::numeric_limits<double>::infinity();
  for (const RunRecord* run : runs) {
    const RunRecord& r = *run;
    if (r.status != "finished" || r.trace.empty()) continue;
    first.push_back(r.trace.front().cost);
    for (const auto& e : r.trace) best = std::min(best, e.best_cost);
  }
  if (first.empty()) return {};
  const double hi = std::max(best, stats::Quantile(first, 0.5));
  const double lo = best;
  constexpr int kTargets = 51;
  std::vector<double> t;
  if (!(hi > lo)) return {lo};
  for (int i = 0; i < kTargets; ++i) {
    const double f = static_cast<double>(i) / (kTargets - 1);
    t.push_back(lo > 0.0 ? std::exp(std::log(lo) + f * (std::log(hi) - std::log(lo))) : lo + f * (hi - lo));
  }
  t.front() = lo;  // exactly the best, so that at least one run reaches the lowest target
  t.back() = hi;
  return t;
}

StudyReport BuildReport(const StudyStore& store, double alpha) {
  Require(alpha > 0.0 && alpha < 1.0, "alpha", "must be in (0, 1)");
  const StudyLayout& layout = store.layout();
  const StudySpec spec = ParseStudySpec(layout.spec_text, (store.dir() / "study.db").string());
  StudyReport rep;
  rep.name = layout.name;
  rep.spec_sha256 = layout.spec_sha256;
  rep.alpha = alpha;
  rep.total = static_cast<long>(layout.plan.size());
  const std::vector<RunRecord> all = store.LoadRuns(true);
  std::vector<std::vector<std::vector<const RunRecord*>>> by(layout.problems.size(),
                                                            std::vector<std::vector<const RunRecord*>>(layout.optimizers.size()));
  for (const RunRecord& r : all) {
    if (r.status != "finished" || !r.best_cost) continue;
    const RunKey& k = layout.plan.at(static_cast<std::size_t>(r.run_id));
    by[static_cast<std::size_t>(k.problem)][static_cast<std::size_t>(k.optimizer)].push_back(&r);
    ++rep.finished;
  }
  rep.complete = rep.finished == rep.total;

  for (std::size_t p = 0; p < layout.problems.size(); ++p) {
    ProblemReport pr;
    pr.problem = layout.problems[p].label;
    pr.cost_unit = layout.problems[p].cost_unit;
    pr.definition = layout.problems[p].definition;
    std::vector<const RunRecord*> runs_of_problem;
    for (const auto& list : by[p]) runs_of_problem.insert(runs_of_problem.end(), list.begin(), list.end());
    if (const auto it = spec.targets.find(pr.problem); it != spec.targets.end()) {
      pr.targets = it->second;
      pr.default_targets = false;
    } else {
      // The report shows six of the 51 default targets (every tenth): readable, and the same grid as ecdf.csv.
      const std::vector<double> t = DefaultTargetsOf(runs_of_problem);
      for (std::size_t i = 0; i < t.size(); i += 10) pr.targets.push_back(t[i]);
    }
    std::vector<std::vector<double>> samples;
    for (std::size_t o = 0; o < layout.optimizers.size(); ++o) {
      OptimizerResult orr;
      orr.optimizer = layout.optimizers[o].label;
      std::vector<double> best;
      for (const RunRecord* r : by[p][o]) best.push_back(*r->best_cost);
      orr.best_cost = stats::Describe(best);
      for (const double target : pr.targets) {
        TargetResult t;
        t.target = target;
        t.runs = static_cast<long>(by[p][o].size());
        double evaluations = 0.0;
        for (const RunRecord* r : by[p][o]) {
          const auto hit = FirstHit(*r, target);
          if (hit) ++t.successes;
          evaluations += static_cast<double>(hit ? *hit : r->evaluations);
        }
        t.success_rate = t.runs ? static_cast<double>(t.successes) / static_cast<double>(t.runs) : 0.0;
        if (t.successes) t.ert = evaluations / static_cast<double>(t.successes);
        orr.targets.push_back(t);
      }
      samples.push_back(std::move(best));
      pr.optimizers.push_back(std::move(orr));
    }
    // A rank test or an effect size between one run and one run (or none) would only restate the two values
    // (U of 0 or 1, p = 1, A12 of 0 or 1 "large"): below kMinRunsForTests runs on a side there is none.
    std::vector<std::string> thin;
    for (std::size_t o = 0; o < samples.size(); ++o)
      if (samples[o].size() < kMinRunsForTests) thin.push_back(layout.optimizers[o].label);
    std::vector<std::optional<double>> p_values;
    for (std::size_t a = 0; a < samples.size(); ++a) {
      for (std::size_t b = a + 1; b < samples.size(); ++b) {
        PairwiseResult pw;
        pw.a = layout.optimizers[a].label;
        pw.b = layout.optimizers[b].label;
        if (samples[a].size() >= kMinRunsForTests && samples[b].size() >= kMinRunsForTests) {
          const stats::MannWhitneyResult mw = stats::MannWhitneyU(samples[a], samples[b]);
          pw.u = mw.u;
          pw.exact = mw.exact;
          pw.p_value = mw.p_value;
          pw.a12 = stats::VarghaDelaneyA12(samples[a], samples[b]);
          if (pw.a12) pw.magnitude = std::string(stats::A12Magnitude(*pw.a12));
        }
        p_values.push_back(pw.p_value);
        pr.pairwise.push_back(std::move(pw));
      }
    }
    const auto holm = stats::HolmAdjust(p_values);
    for (std::size_t i = 0; i < pr.pairwise.size(); ++i) pr.pairwise[i].p_holm = holm[i];
    if (samples.size() >= 3 && thin.empty()) pr.kruskal = stats::KruskalWallis(samples);
    if (!thin.empty())
      pr.note = fmt::format("no test or effect size with fewer than {} finished runs on a side ({} {}){}",
                            kMinRunsForTests, fmt::join(thin, ", "), thin.size() == 1 ? "has" : "have",
                            samples.size() >= 3 ? "; no Kruskal-Wallis test" : "");
    rep.problems.push_back(std::move(pr));
  }

  // Across problems: the optimizers with finished runs in every problem, compared on their per-problem medians.
  AcrossReport& ac = rep.across;
  for (std::size_t o = 0; o < layout.optimizers.size(); ++o) {
    bool everywhere = true;
    for (std::size_t p = 0; p < layout.problems.size(); ++p) everywhere = everywhere && !by[p][o].empty();
    if (everywhere) ac.optimizers.push_back(layout.optimizers[o].label);
  }
  for (const auto& p : layout.problems) ac.problems.push_back(p.label);
  ac.available = ac.problems.size() >= 2 && ac.optimizers.size() >= 2;
  if (ac.available) {
    std::vector<std::vector<double>> medians(ac.optimizers.size());  // [optimizer][problem]
    for (std::size_t p = 0; p < rep.problems.size(); ++p) {
      std::vector<double> row;
      for (std::size_t j = 0; j < ac.optimizers.size(); ++j) {
        for (const auto& orr : rep.problems[p].optimizers)
          if (orr.optimizer == ac.optimizers[j]) row.push_back(*orr.best_cost.median);
      }
      const std::vector<double> ranks = stats::Ranks(row);
      for (std::size_t j = 0; j < ac.optimizers.size(); ++j) {
        medians[j].push_back(row[j]);
        ac.ranks[ac.optimizers[j]].push_back(ranks[j]);
      }
    }
    for (const auto& [o, ranks] : ac.ranks) {
      double sum = 0.0;
      for (double r : ranks) sum += r;
      ac.mean_ranks[o] = sum / static_cast<double>(ranks.size());
    }
    if (ac.optimizers.size() >= 3) ac.friedman = stats::FriedmanTest(medians);
    std::vector<std::optional<double>> p_values;
    for (std::size_t a = 0; a < ac.optimizers.size(); ++a) {
      for (std::size_t b = a + 1; b < ac.optimizers.size(); ++b) {
        const stats::WilcoxonResult w = stats::WilcoxonSignedRank(medians[a], medians[b]);
        ac.pairwise.push_back({ac.optimizers[a], ac.optimizers[b], w.n, w.exact, w.w, w.p_value, std::nullopt});
        p_values.push_back(w.p_value);
      }
    }
    const auto holm = stats::HolmAdjust(p_values);
    for (std::size_t i = 0; i < ac.pairwise.size(); ++i) ac.pairwise[i].p_holm = holm[i];
  }
  return rep;
}

std::string ReportJson(const StudyReport& r) {
  ojson doc;
  doc["study"] = r.name;
  doc["spec_sha256"] = r.spec_sha256;
  doc["alpha"] = r.alpha;
  doc["runs_total"] = r.total;
  doc["runs_finished"] = r.finished;
  doc["complete"] = r.complete;
  doc["problems"] = ojson::array();
  for (const ProblemReport& p : r.problems) {
    ojson jp;
    jp["problem"] = p.problem;
    jp["cost_unit"] = p.cost_unit;
    jp["definition"] = p.definition.empty() ? ojson(nullptr) : ojson::parse(p.definition, nullptr, false);
    jp["targets"] = p.targets;
    jp["default_targets"] = p.default_targets;
    jp["optimizers"] = ojson::array();
    for (const OptimizerResult& o : p.optimizers) {
      const stats::Summary& s = o.best_cost;
      ojson jo = {{"optimizer", o.optimizer}, {"n", s.n},          {"median", Num(s.median)}, {"q1", Num(s.q1)},
                  {"q3", Num(s.q3)},          {"mean", Num(s.mean)}, {"sd", Num(s.sd)},         {"min", Num(s.min)},
                  {"max", Num(s.max)}};
      jo["targets"] = ojson::array();
      for (const TargetResult& t : o.targets)
        jo["targets"].push_back({{"target", t.target},
                                 {"runs", t.runs},
                                 {"successes", t.successes},
                                 {"success_rate", t.success_rate},
                                 {"ert", Num(t.ert)}});
      jp["optimizers"].push_back(std::move(jo));
    }
    jp["pairwise"] = ojson::array();
    for (const PairwiseResult& w : p.pairwise)
      jp["pairwise"].push_back({{"a", w.a},
                                {"b", w.b},
                                {"u", w.p_value ? ojson(w.u) : ojson(nullptr)},
                                {"exact", w.exact},
                                {"p_value", Num(w.p_value)},
                                {"p_holm", Num(w.p_holm)},
                                {"a12", Num(w.a12)},
                                {"magnitude", w.magnitude.empty() ? ojson(nullptr) : ojson(w.magnitude)}});
    jp["kruskal"] = p.kruskal ? ojson{{"h", Num(p.kruskal->h)}, {"p_value", Num(p.kruskal->p_value)}} : ojson(nullptr);
    jp["note"] = p.note.empty() ? ojson(nullptr) : ojson(p.note);
    doc["problems"].push_back(std::move(jp));
  }
  ojson across;
  if (r.across.available) {
    across["problems"] = r.across.problems;
    across["optimizers"] = r.across.optimizers;
    across["ranks"] = ojson::object();
    for (const auto& o : r.across.optimizers) across["ranks"][o] = r.across.ranks.at(o);
    across["mean_ranks"] = ojson::object();
    for (const auto& o : r.across.optimizers) across["mean_ranks"][o] = r.across.mean_ranks.at(o);
    across["friedman"] = r.across.friedman ? ojson{{"chi2", Num(r.across.friedman->chi2)},
                                                   {"p_value", Num(r.across.friedman->p_value)}}
                                           : ojson(nullptr);
    across["pairwise"] = ojson::array();
    for (const AcrossPairwise& w : r.across.pairwise)
      across["pairwise"].push_back({{"a", w.a},
                                    {"b", w.b},
                                    {"n", w.n},
                                    {"exact", w.exact},
                                    {"w", Num(w.w)},
                                    {"p_value", Num(w.p_value)},
                                    {"p_holm", Num(w.p_holm)}});
  } else {
    across = nullptr;
  }
  doc["across"] = across;
  return doc.dump(2);
}

std::string ReportText(const StudyReport& r) {
  std::string s = fmt::format("study {} ({}): {}/{} runs finished{}\n", r.name, r.spec_sha256.substr(0, 12),
                              r.finished, r.total, r.complete ? "" : " (incomplete)");
  for (const ProblemReport& p : r.problems) {
    // The unit when the study stored it (studies made before qtune did have no definition).
    const std::string unit = !p.cost_unit.empty()   ? " (best cost in " + p.cost_unit + ")"
                             : p.definition.empty() ? std::string()
                                                    : std::string(" (best cost dimensionless)");
    s += fmt::format("\n== {}{} ==\n", p.problem, unit);
    // Ranked by median (undefined medians last).
    std::vector<const OptimizerResult*> order;
    for (const auto& o : p.optimizers) order.push_back(&o);
    std::stable_sort(order.begin(), order.end(), [](const OptimizerResult* a, const OptimizerResult* b) {
      const double x = a->best_cost.median.value_or(std::numeric_limits<double>::infinity());
      const double y = b->best_cost.median.value_or(std::numeric_limits<double>::infinity());
      return x < y;
    });
    s += fmt::format("{:<4} {:<18} {:>4} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}\n", "rank", "optimizer",
                     "n", "median", "q1", "q3", "mean", "sd", "min", "max");
    for (std::size_t i = 0; i < order.size(); ++i) {
      const stats::Summary& b = order[i]->best_cost;
      s += fmt::format("{:<4} {:<18} {:>4} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}\n", i + 1,
                       order[i]->optimizer, b.n, Cell(b.median, 6), Cell(b.q1, 6), Cell(b.q3, 6), Cell(b.mean, 6),
                       Cell(b.sd, 3), Cell(b.min, 6), Cell(b.max, 6));
    }
    if (!p.targets.empty()) {
      s += fmt::format("targets ({}): success rate / ERT [evaluations]\n",
                       p.default_targets ? "every 10th of the 51 default targets" : "the specification's");
      s += fmt::format("{:<18}", "target");
      for (const auto& o : p.optimizers) s += fmt::format(" {:>22}", o.optimizer);
      s += "\n";
      for (std::size_t t = 0; t < p.targets.size(); ++t) {
        s += fmt::format("{:<18}", fmt::format("{:.6g}", p.targets[t]));
        for (const auto& o : p.optimizers)
          s += fmt::format(" {:>22}", fmt::format("{:.0f}% / {}", 100.0 * o.targets[t].success_rate,
                                                  Cell(o.targets[t].ert, 4)));
        s += "\n";
      }
    }
    if (!p.pairwise.empty()) {
      s += fmt::format("pairwise Mann-Whitney U (two-sided), Holm-adjusted; * p_holm < {}; A12 = P(a lower than b)\n",
                       r.alpha);
      s += fmt::format("{:<18} {:<18} {:>8} {:>11} {:>11} {:>7} {:<10}\n", "a", "b", "U", "p", "p_holm", "A12",
                       "magnitude");
      for (const PairwiseResult& w : p.pairwise) {
        const bool sig = w.p_holm && *w.p_holm < r.alpha;
        s += fmt::format("{:<18} {:<18} {:>8} {:>11} {:>10}{} {:>7} {:<10}\n", w.a, w.b,
                         w.p_value ? fmt::format("{:g}", w.u) : std::string("-"), Cell(w.p_value, 4),
                         Cell(w.p_holm, 4), sig ? "*" : " ", Cell(w.a12, 3), w.magnitude.empty() ? "-" : w.magnitude);
      }
    }
    if (p.kruskal)
      s += fmt::format("Kruskal-Wallis: H = {}, p = {}\n", Cell(p.kruskal->h, 6), Cell(p.kruskal->p_value, 4));
    if (!p.note.empty()) s += fmt::format("({})\n", p.note);
  }
  if (r.across.available) {
    const AcrossReport& a = r.across;
    s += fmt::format("\n== across {} problems (ranks of the per-problem medians, 1 = best) ==\n", a.problems.size());
    std::vector<std::string> order = a.optimizers;
    std::stable_sort(order.begin(), order.end(),
                     [&](const std::string& x, const std::string& y) { return a.mean_ranks.at(x) < a.mean_ranks.at(y); });
    s += fmt::format("{:<18} {:>9}\n", "optimizer", "mean rank");
    for (const auto& o : order) s += fmt::format("{:<18} {:>9.3f}\n", o, a.mean_ranks.at(o));
    if (a.friedman)
      s += fmt::format("Friedman: chi2 = {}, p = {}\n", Cell(a.friedman->chi2, 6), Cell(a.friedman->p_value, 4));
    s += fmt::format("pairwise Wilcoxon signed-rank on the medians, Holm-adjusted; * p_holm < {}\n", r.alpha);
    s += fmt::format("{:<18} {:<18} {:>3} {:>8} {:>11} {:>11}\n", "a", "b", "n", "W", "p", "p_holm");
    for (const AcrossPairwise& w : a.pairwise) {
      const bool sig = w.p_holm && *w.p_holm < r.alpha;
      s += fmt::format("{:<18} {:<18} {:>3} {:>8} {:>11} {:>10}{}\n", w.a, w.b, w.n, Cell(w.w, 6),
                       Cell(w.p_value, 4), Cell(w.p_holm, 4), sig ? "*" : "");
    }
  } else {
    s += "\n(no across-problem comparison: it needs at least 2 problems and 2 optimizers with finished runs in each)\n";
  }
  return s;
}

}  // namespace qtune::study
