#include "qtune/study/export.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "qtune/core/error.h"
#include "text.h"
#include "qtune/stats/statistics.h"
#include "qtune/study/report.h"

namespace qtune::study {
namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

void PrepareDir(const fs::path& out) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw InvalidInput(fmt::format("{}: exists and is not a directory", out.string()));
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out))
    throw InvalidInput(fmt::format("{}: cannot create the directory ({})", out.string(), ec.message()));
}

class File {
 public:
  File(const fs::path& p, std::vector<std::string>* written) : path_(p) {
    std::error_code ec;
    if (fs::exists(p, ec) && !fs::is_regular_file(p, ec))
      throw InvalidInput(fmt::format("{}: exists and is not a file", p.string()));
    f_.open(p, std::ios::binary | std::ios::trunc);
    if (!f_) throw InvalidInput(fmt::format("{}: cannot write the file", p.string()));
    written->push_back(p.string());
  }
  ~File() noexcept(false) {
    f_.flush();
    if (!f_ && std::uncaught_exceptions() == 0) throw InvalidInput(fmt::format("{}: write failed", path_.string()));
  }
  template <class... A>
  void Print(fmt::format_string<A...> f, A&&... a) {
    f_ << fmt::format(f, std::forward<A>(a)...);
  }

 private:
  fs::path path_;
  std::ofstream f_;
};

// RFC 4180 quoting where a field needs it.
std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
std::string Num(const std::optional<double>& v) { return v && std::isfinite(*v) ? fmt::format("{}", *v) : ""; }
std::string Num(double v) { return std::isfinite(v) ? fmt::format("{}", v) : ""; }


// Finished runs grouped [problem][optimizer], each in run_id order.
std::vector<std::vector<std::vector<RunRecord>>> Grouped(const StudyStore& store) {
  const StudyLayout& l = store.layout();
  std::vector<std::vector<std::vector<RunRecord>>> by(l.problems.size(),
                                                      std::vector<std::vector<RunRecord>>(l.optimizers.size()));
  for (RunRecord& r : store.LoadRuns(true)) {
    if (r.status != "finished") continue;
    const RunKey& k = l.plan.at(static_cast<std::size_t>(r.run_id));
    by[static_cast<std::size_t>(k.problem)][static_cast<std::size_t>(k.optimizer)].push_back(std::move(r));
  }
  return by;
}

// Best-so-far after `n` evaluations (a run that stopped earlier keeps its final best).
double BestAfter(const RunRecord& r, long n) {
  const auto i = static_cast<std::size_t>(std::min<long>(n, static_cast<long>(r.trace.size())) - 1);
  return r.trace[i].best_cost;
}

// The evaluations of the longest run (at least 1): where a problem's grids end.
long LongestTrace(const std::vector<RunRecord>& runs) {
  long longest = 1;
  for (const RunRecord& r : runs) longest = std::max<long>(longest, static_cast<long>(r.trace.size()));
  return longest;
}

// A file-name-safe form of a label.
std::string Safe(const std::string& s) {
  std::string o;
  for (char c : s) o += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.') ? c : '_';
  return o;
}

}  // namespace

std::vector<long> LogGrid(long budget) {
  std::set<long> g;
  for (int k = 0;; ++k) {
    const double v = std::pow(10.0, k / 20.0);
    if (v > static_cast<double>(budget)) break;
    g.insert(std::lround(v));
  }
  g.insert(budget);
  return {g.begin(), g.end()};
}

std::vector<long> ConvergenceGrid(long budget) {
  std::set<long> g;
  for (long n = 1; n <= std::min(budget, 100L); ++n) g.insert(n);
  for (long n : LogGrid(budget)) g.insert(n);
  for (int i = 1; i <= 200; ++i) g.insert(std::max(1L, std::lround(static_cast<double>(budget) * i / 200.0)));
  return {g.begin(), g.end()};
}

std::vector<std::string> ExportCsv(const StudyStore& store, const fs::path& out) {
  PrepareDir(out);
  const StudyLayout& l = store.layout();
  const StudySpec spec = ParseStudySpec(l.spec_text, (store.dir() / "study.db").string());
  const auto by = Grouped(store);
  std::vector<std::string> written;
  {
    File f(out / "runs.csv", &written);
    f.Print(
        "run_id,problem,optimizer,seed,budget,population,status,message,best_cost,evaluations,iterations,"
        "wall_time_s,termination,best_status,best_parameters,cost_unit\n");
    for (const RunRecord& r : store.LoadRuns(false)) {
      ojson params = ojson::object();
      for (std::size_t i = 0; i < r.best_x.size() && i < r.parameter_names.size(); ++i) params[r.parameter_names[i]] = r.best_x[i];
      f.Print(
          "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.run_id, Csv(r.problem), Csv(r.optimizer),
          r.seed, r.budget, r.population, r.status, Csv(r.message), Num(r.best_cost), r.evaluations,
          r.iterations, Num(r.wall_time_s), r.termination, r.best_status, Csv(params.dump()),
          Csv(l.problems.at(static_cast<std::size_t>(l.plan.at(static_cast<std::size_t>(r.run_id)).problem))
                  .cost_unit));
    }
  }
  {
    File f(out / "evaluations.csv", &written);
    // "index" as in a trace CSV (the database's column is idx: INDEX is an SQL keyword); the point as an
    // object of the problem's parameter names, in decision-vector order.
    f.Print("run_id,problem,optimizer,seed,index,cost,status,best_cost,seconds,parameters\n");
    for (const auto& per_problem : by)
      for (const auto& runs : per_problem)
        for (const RunRecord& r : runs)
          for (std::size_t i = 0; i < r.trace.size(); ++i) {
            const EvaluationRecord& e = r.trace[i];
            ojson point = ojson::object();
            for (std::size_t k = 0; k < e.x.size() && k < r.parameter_names.size(); ++k)
              point[r.parameter_names[k]] = e.x[k];
            f.Print("{},{},{},{},{},{},{},{},{},{}\n", r.run_id, Csv(r.problem), Csv(r.optimizer), r.seed, i,
                    Num(e.cost), e.status, Num(e.best_cost), Num(e.seconds), Csv(point.dump()));
          }
  }
  {
    File f(out / "convergence.csv", &written);
    f.Print("problem,optimizer,evaluations,runs,median,q1,q3,cost_unit\n");
    for (std::size_t p = 0; p < by.size(); ++p)
      for (std::size_t o = 0; o < by[p].size(); ++o) {
        const auto& runs = by[p][o];
        if (runs.empty()) continue;
        for (const long n : ConvergenceGrid(LongestTrace(runs))) {
          std::vector<double> v;
          for (const RunRecord& r : runs)
            if (!r.trace.empty()) v.push_back(BestAfter(r, n));
          if (v.empty()) continue;
          f.Print("{},{},{},{},{},{},{},{}\n", Csv(l.problems[p].label), Csv(l.optimizers[o].label), n,
                  v.size(), Num(stats::Quantile(v, 0.5)), Num(stats::Quantile(v, 0.25)),
                  Num(stats::Quantile(v, 0.75)), Csv(l.problems[p].cost_unit));
        }
      }
  }
  {
    File f(out / "ecdf.csv", &written);
    f.Print("problem,optimizer,evaluations,targets,runs,fraction\n");
    for (std::size_t p = 0; p < by.size(); ++p) {
      std::vector<const RunRecord*> all;
      for (const auto& runs : by[p])
        for (const RunRecord& r : runs) all.push_back(&r);
      const auto it = spec.targets.find(l.problems[p].label);
      const std::vector<double> targets = it != spec.targets.end() ? it->second : DefaultTargetsOf(all);
      if (targets.empty()) continue;
      for (std::size_t o = 0; o < by[p].size(); ++o) {
        const auto& runs = by[p][o];
        if (runs.empty()) continue;
        for (const long n : LogGrid(LongestTrace(runs))) {
          long reached = 0;
          for (const RunRecord& r : runs) {
            if (r.trace.empty()) continue;
            const double b = BestAfter(r, n);
            for (double t : targets) reached += b <= t ? 1 : 0;
          }
          f.Print("{},{},{},{},{},{}\n", Csv(l.problems[p].label), Csv(l.optimizers[o].label), n, targets.size(),
                  runs.size(), Num(static_cast<double>(reached) / static_cast<double>(targets.size() * runs.size())));
        }
      }
    }
  }
  return written;
}

std::vector<std::string> ExportIohProfiler(const StudyStore& store, const fs::path& out) {
  PrepareDir(out);
  const StudyLayout& l = store.layout();
  const auto by = Grouped(store);
  std::vector<std::string> written;
  std::set<std::string> folders;
  for (std::size_t o = 0; o < l.optimizers.size(); ++o) {
    // One folder per optimizer: IOHanalyzer names the algorithm from the meta file, and two algorithms' files
    // of the same function would collide in one folder.
    std::string folder = Safe(l.optimizers[o].label);
    while (!folders.insert(folder).second) folder += "_";
    const fs::path dir = out / folder;
    PrepareDir(dir);
    for (std::size_t p = 0; p < l.problems.size(); ++p) {
      const auto& runs = by[p][o];
      if (runs.empty()) continue;
      const int fid = static_cast<int>(p) + 1;
      const std::string fname = Safe(l.problems[p].label);
      const int dim = l.problems[p].dimension;
      const std::string data_dir = fmt::format("data_f{}_{}", fid, fname);
      const std::string dat = fmt::format("{}/IOHprofiler_f{}_DIM{}.dat", data_dir, fid, dim);
      PrepareDir(dir / data_dir);
      ojson meta;
      // "1.0.0": IOHanalyzer reads the JSON format only for a version it accepts; its readers have compared
      // the version both as a string against "1.0.0" and as a number against 0.3.3, and 1.0.0 passes both.
      meta["version"] = "1.0.0";
      meta["suite"] = "qtune:" + l.name;
      meta["function_id"] = fid;
      meta["function_name"] = l.problems[p].label;
      meta["maximization"] = false;
      meta["algorithm"] = {{"name", l.optimizers[o].label},
                           {"info", fmt::format("qtune optimizer {} (population {})", l.optimizers[o].name,
                                                l.optimizers[o].population)}};
      meta["attributes"] = {"evaluations", "raw_y"};
      ojson scenario = {{"dimension", dim}, {"path", dat}, {"runs", ojson::array()}};
      File f(dir / dat, &written);
      for (const RunRecord& r : runs) {
        // A row at each strict improvement of the cost (the first evaluation included) and at the last
        // evaluation: IOHexperimenter's on-improvement trigger; raw_y is that evaluation's own cost.
        f.Print("evaluations raw_y\n");
        double best = std::numeric_limits<double>::infinity();
        std::size_t best_index = 0;
        for (std::size_t i = 0; i < r.trace.size(); ++i) {
          const double y = r.trace[i].cost;
          const bool improved = y < best;
          if (improved) {
            best = y;
            best_index = i;
          }
          if (improved || i + 1 == r.trace.size()) f.Print("{} {}\n", i + 1, Num(y));
        }
        ojson run = {{"instance", 1}, {"evals", static_cast<long>(r.trace.size())}};
        run["best"] = {{"evals", static_cast<long>(best_index) + 1},
                       {"y", r.trace.empty() ? 0.0 : r.trace[best_index].cost},
                       {"x", r.trace.empty() ? std::vector<double>() : r.trace[best_index].x}};
        run["seed"] = r.seed;
        scenario["runs"].push_back(std::move(run));
      }
      meta["run_attributes"] = {"seed"};
      meta["scenarios"] = ojson::array({scenario});
      File m(dir / fmt::format("IOHprofiler_f{}_{}.json", fid, fname), &written);
      m.Print("{}\n", meta.dump(2));
    }
  }
  return written;
}

}  // namespace qtune::study
