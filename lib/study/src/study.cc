#include "qtune/study/study.h"

#include <openssl/evp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "qtune/core/error.h"
#include "qtune/core/text.h"
#include "qtune/json/reader.h"

namespace qtune::study {
namespace {


constexpr std::size_t kMaxListLength = 10'000;
constexpr double kMaxRuns = 1e7;
constexpr long kMaxBudget = 1'000'000'000;
constexpr int kMaxPopulation = 1'000'000;
constexpr std::uint64_t kMaxSeed = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());

using qtune::json::Echo;
using qtune::json::Value;

// A name in a specification (a problem, an optimizer, a label): it is printed in tables and file names.
std::string NameString(const Value& v) { return v.AsName(200); }

// The entries of `list_key` ("problems", "optimizers"): each a name, or an object {KIND: NAME, EXTRA: N,
// "label": L} (KIND "problem" or "optimizer"); labels default to the names and must be distinct. `read_extra`
// reads the EXTRA key (a budget, a population) into the entry.
template <class Entry, class ReadExtra>
std::vector<Entry> ParseEntries(const Value& spec, const char* list_key, const char* kind, const char* extra_key,
                                const char* article, ReadExtra read_extra) {
  std::vector<Entry> entries;
  std::set<std::string> labels;
  const Value list = spec.At(list_key);
  const std::size_t n = list.ArraySize(kMaxListLength);
  for (std::size_t i = 0; i < n; ++i) {
    const Value v = list.Element(i);
    Entry e;
    if (v.IsString()) {
      e.name = NameString(v);
    } else if (v.IsObject()) {
      v.OnlyKeys({kind, extra_key, "label"});
      e.name = NameString(v.At(kind));
      if (v.Contains(extra_key)) read_extra(v.At(extra_key), &e);
      if (v.Contains("label")) e.label = NameString(v.At("label"));
    } else {
      v.Fail(fmt::format("expected {} {} name or an object {{\"{}\": NAME, ...}}, got {}", article, kind, kind,
                         Echo(v.raw())));
    }
    if (e.label.empty()) e.label = e.name;
    if (!labels.insert(e.label).second)
      v.Fail(fmt::format("{} '{}' is listed twice (give each entry a distinct \"label\")", kind, e.label));
    entries.push_back(std::move(e));
  }
  return entries;
}

// The canonical form that identifies a study: nlohmann's objects are sorted maps, so dump() sorts keys; no
// white space, numbers in their shortest round-trip form.
std::string Canonical(const json::Json& j) { return j.dump(-1, ' ', false, json::Json::error_handler_t::strict); }

}  // namespace

std::string Sha256Hex(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 (OpenSSL EVP_Digest) failed");
  std::string hex;
  hex.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) hex += fmt::format("{:02x}", digest[i]);
  return hex;
}

StudySpec ParseStudySpec(const std::string& text, const std::string& source) {
  const json::Json j = json::ParseStrict(text, source);
  const Value spec(j, source);
  if (!spec.IsObject()) spec.Fail("a study specification is a JSON object");
  spec.OnlyKeys({"name", "description", "problems", "optimizers", "seeds", "budget", "population", "targets"});
  StudySpec s;
  s.text = text;
  s.sha256 = Sha256Hex(Canonical(j));
  s.name = NameString(spec.At("name"));
  if (spec.Contains("description")) (void)spec.String("description");
  if (spec.Contains("budget")) s.budget = spec.Integer("budget", 1, kMaxBudget);
  if (spec.Contains("population")) s.population = static_cast<int>(spec.Integer("population", 2, kMaxPopulation));

  s.problems = ParseEntries<ProblemEntry>(spec, "problems", "problem", "budget", "a",
                                         [](const Value& v, ProblemEntry* e) { e->budget = v.AsInteger(1, kMaxBudget); });
  s.optimizers = ParseEntries<OptimizerEntry>(spec, "optimizers", "optimizer", "population", "an",
                                             [](const Value& v, OptimizerEntry* e) {
                                               e->population = static_cast<int>(v.AsInteger(2, kMaxPopulation));
                                             });

  const Value seeds = spec.At("seeds");
  const auto max_seed = static_cast<long long>(kMaxSeed);
  if (seeds.IsObject()) {
    seeds.OnlyKeys({"count", "first"});
    const long long count = seeds.Integer("count", 1, kMaxListLength);
    const long long first = seeds.Contains("first") ? seeds.Integer("first", 0, max_seed) : 0;
    if (static_cast<std::uint64_t>(first) > kMaxSeed - static_cast<std::uint64_t>(count - 1))
      seeds.Fail(fmt::format("first + count - 1 exceeds {}", kMaxSeed));
    for (long long k = 0; k < count; ++k) s.seeds.push_back(static_cast<std::uint64_t>(first + k));
  } else if (seeds.IsArray()) {
    const std::size_t n = seeds.ArraySize(kMaxListLength);
    std::set<std::uint64_t> seen;
    for (std::size_t i = 0; i < n; ++i) {
      const Value v = seeds.Element(i);
      const auto seed = static_cast<std::uint64_t>(v.AsInteger(0, max_seed));
      if (!seen.insert(seed).second) v.Fail(fmt::format("seed {} is listed twice", seed));
      s.seeds.push_back(seed);
    }
  } else {
    seeds.Fail(fmt::format("must be a list of distinct integers >= 0 or {{\"count\": N, \"first\": S}}, got {}",
                           Echo(seeds.raw())));
  }
  const double runs = static_cast<double>(s.problems.size()) * static_cast<double>(s.optimizers.size()) *
                      static_cast<double>(s.seeds.size());
  if (runs > kMaxRuns) spec.Fail(fmt::format("{} runs exceed the limit of {}", runs, kMaxRuns));

  if (spec.Contains("targets")) {
    const Value targets = spec.At("targets");
    if (!targets.IsObject()) targets.Fail("must be an object {problem: [target, ...]}");
    for (const auto& item : targets.raw().items()) {
      // Named, not a structured binding: clang before 16 cannot capture a binding in the lambda below.
      const std::string& key = item.key();
      const Value list = targets.At(key);
      const bool known = std::any_of(s.problems.begin(), s.problems.end(),
                                     [&](const ProblemEntry& e) { return e.label == key; });
      if (!known) list.Fail(fmt::format("no problem of the study is called '{}'", Printable(key)));
      (void)list.ArraySize(kMaxListLength);
      std::vector<double> values = list.AsNumbers();
      std::sort(values.begin(), values.end());
      values.erase(std::unique(values.begin(), values.end()), values.end());
      s.targets[key] = std::move(values);
    }
  }
  return s;
}

StudySpec LoadStudySpec(const std::filesystem::path& file) {
  return ParseStudySpec(json::ReadInputFile(file, file.string()), file.string());
}

PreparedStudy::PreparedStudy(StudySpec spec, const Catalog& catalog) : spec_(std::move(spec)) {
  Require(static_cast<bool>(catalog.make_problem) && static_cast<bool>(catalog.make_solver), "PreparedStudy",
          "the catalog needs make_problem and make_solver");
  for (std::size_t i = 0; i < spec_.problems.size(); ++i) {
    const ProblemEntry& e = spec_.problems[i];
    std::unique_ptr<opt::Problem> p;
    try {
      p = catalog.make_problem(e.name);
    } catch (const InvalidInput& err) {
      throw InvalidInput(fmt::format("problems[{}]: {}", i, err.what()));
    }
    const long budget = e.budget ? *e.budget
                        : spec_.budget ? *spec_.budget
                        : catalog.default_budget ? catalog.default_budget(e.name)
                                                 : 600;
    budgets_.push_back(budget);
    problems_.push_back(std::move(p));
  }
  for (std::size_t i = 0; i < spec_.optimizers.size(); ++i) {
    try {
      solvers_.push_back(catalog.make_solver(spec_.optimizers[i].name));
    } catch (const InvalidInput& err) {
      throw InvalidInput(fmt::format("optimizers[{}]: {}", i, err.what()));
    }
  }
  long id = 0;
  for (int p = 0; p < static_cast<int>(spec_.problems.size()); ++p) {
    for (int o = 0; o < static_cast<int>(spec_.optimizers.size()); ++o) {
      const OptimizerEntry& oe = spec_.optimizers[static_cast<std::size_t>(o)];
      const int population = oe.population ? *oe.population : spec_.population ? *spec_.population : 30;
      // Validate once per (problem, optimizer): the options differ between seeds only in the seed.
      opt::SolveOptions options;
      options.budget = budgets_[static_cast<std::size_t>(p)];
      options.population = population;
      try {
        options.Validate(problems_[static_cast<std::size_t>(p)]->Dimension());
      } catch (const InvalidInput& err) {
        throw InvalidInput(fmt::format("problem '{}' with optimizer '{}': {}", spec_.problems[static_cast<std::size_t>(p)].label,
                                       oe.label, err.what()));
      }
      for (const std::uint64_t seed : spec_.seeds) {
        runs_.push_back(RunKey{id++, p, o, seed, options.budget, population});
      }
    }
  }
}

namespace {

// Collects a run's trace in memory; the store writes it in the run's one transaction.
class RecordingSink : public opt::TraceSink {
 public:
  explicit RecordingSink(RunRecord* r) : r_(r) {}
  void OnEvaluation(const opt::TraceRow& row) override {
    EvaluationRecord e;
    e.cost = row.evaluation.cost;
    e.status = std::string(opt::EvalStatusName(row.evaluation.status));
    e.best_cost = row.best_cost;
    e.seconds = row.seconds;
    e.x.assign(row.x.data(), row.x.data() + row.x.size());
    r_->trace.push_back(std::move(e));
  }

 private:
  RunRecord* r_;
};

}  // namespace

RunRecord ExecuteRun(const PreparedStudy& study, const RunKey& key, int threads) {
  RunRecord r;
  r.run_id = key.run_id;
  r.problem = study.spec().problems[static_cast<std::size_t>(key.problem)].label;
  r.optimizer = study.spec().optimizers[static_cast<std::size_t>(key.optimizer)].label;
  r.seed = key.seed;
  r.budget = key.budget;
  r.population = key.population;
  const opt::Problem& problem = study.problem(key.problem);
  try {
    r.parameter_names = problem.ParameterNames();
    r.trace.reserve(static_cast<std::size_t>(std::min<long>(key.budget, 1'000'000)));
    opt::SolveOptions options;
    options.budget = key.budget;
    options.seed = key.seed;
    options.threads = threads;
    options.population = key.population;
    RecordingSink sink(&r);
    const opt::SolveResult s = study.solver(key.optimizer).Solve(problem, options, &sink);
    r.status = "finished";
    r.message = s.message;
    r.evaluations = s.evaluations;
    r.iterations = s.iterations;
    r.wall_time_s = s.wall_time_s;
    r.termination = std::string(opt::TerminationName(s.termination));
    if (s.evaluations > 0 && s.best_x.size() == problem.Dimension()) {
      r.best_cost = s.best.cost;
      r.best_status = std::string(opt::EvalStatusName(s.best.status));
      r.best_x.assign(s.best_x.data(), s.best_x.data() + s.best_x.size());
      for (const auto& [name, value] : s.best.metrics) r.best_metrics.emplace_back(std::string(name), value);
    } else {
      r.status = "failed";
      r.message = "no evaluation finished";
    }
  } catch (const std::bad_alloc&) {
    r.status = "failed";
    r.message = "out of memory";
  } catch (const std::exception& e) {
    r.status = "failed";
    r.message = e.what();
  }
  if (r.status == "failed") {  // a failed run keeps its identity and its message, nothing else
    RunRecord f;
    f.run_id = r.run_id;
    f.problem = std::move(r.problem);
    f.optimizer = std::move(r.optimizer);
    f.seed = r.seed;
    f.budget = r.budget;
    f.population = r.population;
    f.status = "failed";
    f.message = std::move(r.message);
    f.parameter_names = std::move(r.parameter_names);
    return f;
  }
  return r;
}

// Encoding: little-endian fixed-width integers and IEEE doubles, strings and vectors with a 64-bit length.
namespace {

class Writer {
 public:
  void U64(std::uint64_t v) {
    char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xff);
    out_.append(b, 8);
  }
  void I64(long long v) { U64(static_cast<std::uint64_t>(v)); }
  void F64(double v) { U64(std::bit_cast<std::uint64_t>(v)); }
  void Str(const std::string& s) {
    U64(s.size());
    out_ += s;
  }
  std::string out_;
};

class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  std::uint64_t U64() {
    if (in_.size() - pos_ < 8 || pos_ > in_.size()) throw InvalidInput("run record: truncated");
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in_[pos_ + static_cast<std::size_t>(i)])) << (8 * i);
    pos_ += 8;
    return v;
  }
  long long I64() { return static_cast<long long>(U64()); }
  double F64() { return std::bit_cast<double>(U64()); }
  std::size_t Count(std::size_t element_size) {
    const std::uint64_t n = U64();
    if (n > (in_.size() - pos_) / std::max<std::size_t>(element_size, 1)) throw InvalidInput("run record: bad length");
    return static_cast<std::size_t>(n);
  }
  std::string Str() {
    const std::size_t n = Count(1);
    std::string s(in_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  bool AtEnd() const { return pos_ == in_.size(); }

 private:
  std::string_view in_;
  std::size_t pos_ = 0;
};

}  // namespace

std::string EncodeRunRecord(const RunRecord& r) {
  Writer w;
  w.I64(r.run_id);
  w.Str(r.problem);
  w.Str(r.optimizer);
  w.U64(r.seed);
  w.I64(r.budget);
  w.I64(r.population);
  w.Str(r.status);
  w.Str(r.message);
  w.U64(r.best_cost ? 1 : 0);
  w.F64(r.best_cost.value_or(0.0));
  w.I64(r.evaluations);
  w.I64(r.iterations);
  w.F64(r.wall_time_s);
  w.Str(r.termination);
  w.Str(r.best_status);
  w.U64(r.parameter_names.size());
  for (const auto& n : r.parameter_names) w.Str(n);
  w.U64(r.best_x.size());
  for (double v : r.best_x) w.F64(v);
  w.U64(r.best_metrics.size());
  for (const auto& [k, v] : r.best_metrics) {
    w.Str(k);
    w.F64(v);
  }
  w.U64(r.trace.size());
  for (const auto& e : r.trace) {
    w.F64(e.cost);
    w.Str(e.status);
    w.F64(e.best_cost);
    w.F64(e.seconds);
    w.U64(e.x.size());
    for (double v : e.x) w.F64(v);
  }
  return std::move(w.out_);
}

RunRecord DecodeRunRecord(std::string_view bytes) {
  Reader in(bytes);
  RunRecord r;
  r.run_id = in.I64();
  r.problem = in.Str();
  r.optimizer = in.Str();
  r.seed = in.U64();
  r.budget = in.I64();
  r.population = static_cast<int>(in.I64());
  r.status = in.Str();
  r.message = in.Str();
  const bool has_best = in.U64() != 0;
  const double best = in.F64();
  if (has_best) r.best_cost = best;
  r.evaluations = in.I64();
  r.iterations = in.I64();
  r.wall_time_s = in.F64();
  r.termination = in.Str();
  r.best_status = in.Str();
  r.parameter_names.resize(in.Count(8));
  for (auto& n : r.parameter_names) n = in.Str();
  r.best_x.resize(in.Count(8));
  for (auto& v : r.best_x) v = in.F64();
  r.best_metrics.resize(in.Count(16));
  for (auto& [k, v] : r.best_metrics) {
    k = in.Str();
    v = in.F64();
  }
  r.trace.resize(in.Count(40));
  for (auto& e : r.trace) {
    e.cost = in.F64();
    e.status = in.Str();
    e.best_cost = in.F64();
    e.seconds = in.F64();
    e.x.resize(in.Count(8));
    for (auto& v : e.x) v = in.F64();
  }
  if (!in.AtEnd()) throw InvalidInput("run record: trailing bytes");
  return r;
}

}  // namespace qtune::study
