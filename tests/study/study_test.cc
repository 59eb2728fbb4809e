// Library-level tests of qtune::study (lib/study): specifications, the prepared plan, run records and their
// encoding, the SQLite store, the runner (threads, shards, merge, resume), the report and the exports.
// The CLI-level behaviour (kill -9 and resume, MPI, the command line) is tested in tests/cli/study_cli_test.cc.
//
// Where the expected values come from:
//  - SHA-256: the FIPS 180-2 known answers (Appendix B: "abc", the 448-bit message, one million 'a') and the
//    well-known digest of the empty string.
//  - The report: a store filled with hand-made RunRecords whose best costs and traces are chosen here, and every
//    expected number computed by hand in the comments (numpy's linear quantiles, Mann-Whitney U by counting pairs,
//    Kruskal-Wallis H and Friedman chi2 by their textbook formulas, chi-square tails with 2 degrees of freedom
//    sf = exp(-x / 2), a Wilcoxon normal approximation that reduces to erfc(1), Holm's step-down by hand).
//  - Budgets: Sec. 2.5.3 (600 evaluations, 300 for H-infinity), populations: the documented default 30.
//  - Export layouts: the headers documented in export.cc and IOHexperimenter's analyzer format.
// Tests named "...Bug..." exercise defects found while writing these tests; they fail until lib/study is fixed.
#include "qtune/study/study.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/core/error.h"
#include "qtune/opt/problem.h"
#include "qtune/opt/solver.h"
#include "qtune/problems/catalog.h"
#include "qtune/problems/tuning.h"
#include "qtune/sim/shipped_controllers.h"
#include "qtune/solvers/registry.h"
#include "qtune/study/export.h"
#include "qtune/study/report.h"
#include "qtune/study/runner.h"
#include "qtune/study/store.h"

namespace qtune::study {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------------------------
// Helpers

// The data directory for the tuning problems (pid, hinf), as ctest sets it; also when the binary is run directly.
class DataDirEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { ::setenv("QTUNE_DATA_DIR", QTUNE_SOURCE_DATA_DIR, 0); }
};
[[maybe_unused]] const auto* const kDataDirEnvironment = ::testing::AddGlobalTestEnvironment(new DataDirEnvironment);

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("qtune_study_test_" + std::string(info->test_suite_name()) + "_" +
                                         info->name() + "_" + std::to_string(::getpid()));
    std::error_code ec;
    fs::remove_all(path_, ec);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& s) const { return path_ / s; }

 private:
  fs::path path_;
};

// Problems of the test catalog besides qtune's: one that throws from Evaluate, one whose metric is infinite.
class CustomProblem : public opt::Problem {
 public:
  enum class Mode { kThrow, kInfiniteMetric };
  explicit CustomProblem(Mode mode) : mode_(mode) {}
  std::string Name() const override { return mode_ == Mode::kThrow ? "throwing" : "inf-metric"; }
  opt::Bounds GetBounds() const override {
    opt::Bounds b;
    b.lower = opt::Vector::Constant(2, -1.0);
    b.upper = opt::Vector::Constant(2, 1.0);
    return b;
  }
  std::vector<std::string> ParameterNames() const override { return {"a", "b"}; }

 private:
  opt::Evaluation DoEvaluate(const opt::Vector& x) const override {
    if (mode_ == Mode::kThrow) throw std::runtime_error("boom from the problem");
    opt::Evaluation e;
    e.cost = x.squaredNorm();
    e.metrics.Set("settling_time", kInf);  // e.g. a response that never settles
    return e;
  }
  Mode mode_;
};

// The catalog of problems::StudyCatalog (qtune's problems and optimizers, Sec. 2.5.3 budgets), plus the two
// custom problems above.
Catalog TestCatalog(bool with_default_budget = true) {
  Catalog c;
  c.make_problem = [](std::string_view name) -> std::unique_ptr<opt::Problem> {
    if (name == "throwing") return std::make_unique<CustomProblem>(CustomProblem::Mode::kThrow);
    if (name == "inf-metric") return std::make_unique<CustomProblem>(CustomProblem::Mode::kInfiniteMetric);
    return problems::MakeProblem(name);
  };
  c.make_solver = [](std::string_view name) { return solvers::MakeSolver(name); };
  if (with_default_budget) {
    c.default_budget = [](std::string_view name) { return problems::DefaultBudget(name); };
  }
  return c;
}

StudySpec Parse(const std::string& text) { return ParseStudySpec(text, "spec.json"); }
PreparedStudy Prepare(const std::string& text, bool with_default_budget = true) {
  return PreparedStudy(Parse(text), TestCatalog(with_default_budget));
}

// The message of the qtune::InvalidInput that f throws, or a marker saying what happened instead.
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("<not qtune::InvalidInput: ") + e.what() + ">";
  }
  return "<no exception>";
}

// Expects f to throw qtune::InvalidInput whose message contains every one of `parts`.
template <class F>
void ExpectInvalid(F&& f, const std::vector<std::string>& parts, const std::string& what) {
  const std::string message = ErrorOf(std::forward<F>(f));
  EXPECT_FALSE(message.starts_with("<")) << what << ": " << message;
  for (const std::string& p : parts)
    EXPECT_NE(message.find(p), std::string::npos) << what << ": message '" << message << "' lacks '" << p << "'";
}

std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }

std::string ReadAll(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string line;
  while (std::getline(s, line)) out.push_back(line);
  return out;
}

// RFC 4180 fields of one line (no field of these files holds a line break).
std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

void ExpectSameRuns(const std::vector<RunRecord>& a, const std::vector<RunRecord>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_TRUE(SameResult(a[i], b[i])) << what << ": run " << a[i].run_id << " vs " << b[i].run_id;
}

// Holm's step-down adjustment, written out: sort ascending, multiply the j-th smallest (0-based) by m - j, cap
// at 1, take the running maximum.
std::vector<double> HolmByHand(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return p[x] < p[y]; });
  std::vector<double> adjusted(m);
  double running = 0.0;
  for (std::size_t j = 0; j < m; ++j) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - j) * p[order[j]]));
    adjusted[order[j]] = running;
  }
  return adjusted;
}

void ExpectRel(double actual, double expected, double rel, const std::string& what) {
  EXPECT_NEAR(actual, expected, rel * std::max(1.0, std::fabs(expected))) << what;
}

// ---------------------------------------------------------------------------------------------------------------
// 1. SHA-256

TEST(Sha256Hex, FipsKnownAnswers) {
  // FIPS 180-2, Appendix B.1 and B.2; the digest of the empty message.
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // FIPS 180-2, Appendix B.3: one million 'a'.
  EXPECT_EQ(Sha256Hex(std::string(1'000'000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // Embedded NUL bytes count (the view's size, not a C string).
  EXPECT_NE(Sha256Hex(std::string_view("a\0b", 3)), Sha256Hex("a"));
}

// ---------------------------------------------------------------------------------------------------------------
// 2. ParseStudySpec

TEST(ParseStudySpec, ValidSpecWithEveryKey) {
  const std::string text = R"({
    "name": "full",
    "description": "every key",
    "problems": ["sphere-3", {"problem": "rastrigin-2", "budget": 50, "label": "ras"}, {"problem": "pid"}],
    "optimizers": ["rcga", {"optimizer": "pso", "population": 6, "label": "pso-6"}, {"optimizer": "pso"}],
    "seeds": [7, 0, 9223372036854775807],
    "budget": 120,
    "population": 12,
    "targets": {"ras": [2.5, 0.5, 2.5, 1e-3], "sphere-3": [0]}
  })";
  const StudySpec s = Parse(text);
  EXPECT_EQ(s.name, "full");
  ASSERT_EQ(s.problems.size(), 3u);
  EXPECT_EQ(s.problems[0].label, "sphere-3");
  EXPECT_EQ(s.problems[0].name, "sphere-3");
  EXPECT_FALSE(s.problems[0].budget);
  EXPECT_EQ(s.problems[1].label, "ras");
  EXPECT_EQ(s.problems[1].name, "rastrigin-2");
  EXPECT_EQ(s.problems[1].budget, std::optional<long>(50));
  EXPECT_EQ(s.problems[2].label, "pid");
  EXPECT_EQ(s.problems[2].name, "pid");
  EXPECT_FALSE(s.problems[2].budget);
  ASSERT_EQ(s.optimizers.size(), 3u);
  EXPECT_EQ(s.optimizers[0].label, "rcga");
  EXPECT_EQ(s.optimizers[0].name, "rcga");
  EXPECT_FALSE(s.optimizers[0].population);
  EXPECT_EQ(s.optimizers[1].label, "pso-6");
  EXPECT_EQ(s.optimizers[1].name, "pso");
  EXPECT_EQ(s.optimizers[1].population, std::optional<int>(6));
  EXPECT_EQ(s.optimizers[2].label, "pso");
  EXPECT_EQ(s.optimizers[2].name, "pso");
  EXPECT_FALSE(s.optimizers[2].population);
  // Seeds as listed (not sorted); 2^63 - 1 is the largest allowed.
  EXPECT_EQ(s.seeds, (std::vector<std::uint64_t>{7, 0, 9223372036854775807ull}));
  EXPECT_EQ(s.budget, std::optional<long>(120));
  EXPECT_EQ(s.population, std::optional<int>(12));
  ASSERT_EQ(s.targets.size(), 2u);
  // Targets by label, sorted and without duplicates.
  EXPECT_EQ(s.targets.at("ras"), (std::vector<double>{1e-3, 0.5, 2.5}));
  EXPECT_EQ(s.targets.at("sphere-3"), (std::vector<double>{0.0}));
  EXPECT_EQ(s.text, text);
  EXPECT_EQ(s.sha256.size(), 64u);
  EXPECT_EQ(s.sha256.find_first_not_of("0123456789abcdef"), std::string::npos);
}

TEST(ParseStudySpec, SeedsCountAndFirst) {
  const std::string head = R"({"name": "s", "problems": ["sphere-2"], "optimizers": ["pso"], "seeds": )";
  EXPECT_EQ(Parse(head + R"({"count": 3, "first": 5}})").seeds, (std::vector<std::uint64_t>{5, 6, 7}));
  EXPECT_EQ(Parse(head + R"({"count": 2}})").seeds, (std::vector<std::uint64_t>{0, 1}));
  // The last seeds below 2^63: first + count - 1 = 2^63 - 1 exactly.
  EXPECT_EQ(Parse(head + R"({"count": 2, "first": 9223372036854775806}})").seeds,
            (std::vector<std::uint64_t>{9223372036854775806ull, 9223372036854775807ull}));
}

TEST(ParseStudySpec, Sha256OfTheCanonicalForm) {
  const std::string a = R"({"name": "h", "problems": ["sphere-2", {"problem": "rastrigin-2", "budget": 30}],
                            "optimizers": ["pso"], "seeds": [1, 2], "budget": 40})";
  const std::string b = "{\n\t\"budget\" :40 ,\"seeds\":[ 1,2 ],\"optimizers\":[\"pso\"],\n  \"problems\":[\"sphere-2\","
                        "{ \"budget\":30, \"problem\" : \"rastrigin-2\" }], \"name\":\"h\"}\n";
  const std::string c = R"({"name": "h", "problems": ["sphere-2", {"problem": "rastrigin-2", "budget": 30}],
                            "optimizers": ["pso"], "seeds": [1, 3], "budget": 40})";
  const std::string d = R"({"name": "h", "problems": ["sphere-2", {"problem": "rastrigin-2", "budget": 30}],
                            "optimizers": ["pso"], "seeds": [2, 1], "budget": 40})";
  EXPECT_EQ(Parse(a).sha256, Parse(b).sha256) << "white space and key order must not matter";
  EXPECT_NE(Parse(a).sha256, Parse(c).sha256) << "another seed list is another study";
  EXPECT_NE(Parse(a).sha256, Parse(d).sha256) << "the seed order is the run order";
  // The canonical form: keys sorted, no white space (the header's definition), hashed.
  const std::string canonical =
      R"({"budget":40,"name":"h","optimizers":["pso"],"problems":["sphere-2",{"budget":30,"problem":"rastrigin-2"}],"seeds":[1,2]})";
  EXPECT_EQ(Parse(a).sha256, Sha256Hex(canonical));
}

TEST(ParseStudySpec, ErrorsNameTheKey) {
  const std::string p = R"("problems": ["sphere-2"])";
  const std::string o = R"("optimizers": ["pso"])";
  const std::string s = R"("seeds": [1])";
  const std::string n = R"("name": "e")";
  auto spec = [](std::vector<std::string> parts) {
    std::string t = "{";
    for (std::size_t i = 0; i < parts.size(); ++i) t += (i ? ", " : "") + parts[i];
    return t + "}";
  };
  struct Case {
    std::string text;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {spec({n, p, o, s, R"("bugdet": 5)"}), {"unknown key", "bugdet"}},
      {spec({n, R"("problems": [{"problem": "sphere-2", "budgett": 3}])", o, s}), {"problems[0]", "budgett"}},
      {spec({n, p, R"("optimizers": [{"optimizer": "pso", "pop": 3}])", s}), {"optimizers[0]", "pop"}},
      {spec({n, p, o, R"("seeds": {"count": 2, "start": 3})"}), {"seeds", "start"}},
      {spec({p, o, s}), {"'name'"}},
      {spec({n, o, s}), {"'problems'"}},
      {spec({n, p, s}), {"'optimizers'"}},
      {spec({n, p, o}), {"'seeds'"}},
      {spec({R"("name": "")", p, o, s}), {"'name'"}},
      {spec({R"("name": 3)", p, o, s}), {"'name'"}},
      {spec({n, R"("problems": [])", o, s}), {"'problems'", "empty"}},
      {spec({n, p, R"("optimizers": [])", s}), {"'optimizers'", "empty"}},
      {spec({n, p, o, R"("seeds": [])"}), {"'seeds'", "empty"}},
      {spec({n, R"("problems": "sphere-2")", o, s}), {"'problems'"}},
      {spec({n, R"("problems": [3])", o, s}), {"problems[0]"}},
      {spec({n, R"("problems": [{"budget": 3}])", o, s}), {"problems[0]", "'problem'"}},
      {spec({n, p, R"("optimizers": [{"population": 3}])", s}), {"optimizers[0]", "'optimizer'"}},
      {spec({n, p, o, R"("seeds": [1, 2, 1])"}), {"seeds[2]", "twice"}},
      {spec({n, p, o, R"("seeds": [-1])"}), {"seeds[0]"}},
      {spec({n, p, o, R"("seeds": [9223372036854775808])"}), {"seeds[0]"}},
      {spec({n, p, o, R"("seeds": [1.5])"}), {"seeds[0]"}},
      {spec({n, p, o, R"("seeds": 3)"}), {"'seeds'"}},
      {spec({n, p, o, R"("seeds": {"count": 0})"}), {"seeds.count"}},
      {spec({n, p, o, R"("seeds": {"first": 1})"}), {"seeds", "'count'"}},
      {spec({n, p, o, R"("seeds": {"count": 2, "first": -1})"}), {"seeds.first"}},
      {spec({n, p, o, R"("seeds": {"count": 2, "first": 9223372036854775807})"}), {"seeds", "first + count - 1"}},
      {spec({n, p, o, R"("seeds": {"count": 10000, "first": 9223372036854770000})"}), {"seeds", "first + count - 1"}},
      {spec({n, p, o, s, R"("budget": 60.5)"}), {"'budget'"}},
      {spec({n, p, o, s, R"("budget": 6e2)"}), {"'budget'"}},
      {spec({n, p, o, s, R"("budget": 0)"}), {"'budget'"}},
      {spec({n, p, o, s, R"("budget": "600")"}), {"'budget'"}},
      {spec({n, R"("problems": [{"problem": "sphere-2", "budget": 60.5}])", o, s}), {"problems[0].budget"}},
      {spec({n, R"("problems": [{"problem": "sphere-2", "budget": 0}])", o, s}), {"problems[0].budget"}},
      {spec({n, p, o, s, R"("population": 1)"}), {"'population'"}},
      {spec({n, p, R"("optimizers": [{"optimizer": "pso", "population": 1}])", s}), {"optimizers[0].population"}},
      {spec({n, R"("problems": ["sphere-2", "sphere-2"])", o, s}), {"problems[1]", "twice"}},
      {spec({n, R"("problems": [{"problem": "sphere-2", "label": "a"}, {"problem": "sphere-3", "label": "a"}])", o,
             s}),
       {"problems[1]", "'a'"}},
      {spec({n, p, R"("optimizers": ["pso", {"optimizer": "rcga", "label": "pso"}])", s}), {"optimizers[1]", "twice"}},
      {spec({n, p, o, s, R"("targets": {"nosuch": [1]})"}), {"targets.nosuch"}},
      {spec({n, R"("problems": [{"problem": "sphere-2", "label": "a"}])", o, s, R"("targets": {"sphere-2": [1]})"}),
       {"targets.sphere-2"}},
      {spec({n, p, o, s, R"("targets": {"sphere-2": ["a"]})"}), {"targets.sphere-2"}},
      {spec({n, p, o, s, R"("targets": {"sphere-2": [null]})"}), {"targets.sphere-2"}},
      {spec({n, p, o, s, R"("targets": {"sphere-2": []})"}), {"targets.sphere-2"}},
      {spec({n, p, o, s, R"("targets": {"sphere-2": 1})"}), {"targets.sphere-2"}},
      {spec({n, p, o, s, R"("targets": [1])"}), {"'targets'"}},
      // JSON has no infinity: a number too large for a double is where a non-finite target could come from.
      // The parser refuses it before the key is known; the message names the offending number.
      {spec({n, p, o, s, R"("targets": {"sphere-2": [1e999]})"}), {"1e999"}},
      {spec({n, p, o, s, R"("description": 3)"}), {"'description'"}},
      {R"([{"name": "e"}])", {"JSON object"}},
      {R"("just a string")", {"JSON object"}},
      {spec({n, p, o, s, n}), {"'name'", "twice"}},
      {R"({"name": "e", )", {"malformed JSON"}},
  };
  for (const Case& c : cases) ExpectInvalid([&] { Parse(c.text); }, [&] {
      std::vector<std::string> parts = c.parts;
      parts.push_back("spec.json");  // the source is named too
      return parts;
    }(), c.text);

  // Nesting beyond 64 levels (json::ParseStrict's limit), inside an otherwise allowed key.
  const std::string deep = "{" + n + ", " + p + ", " + o + ", " + s + R"(, "description": )" + std::string(100, '[') +
                           std::string(100, ']') + "}";
  ExpectInvalid([&] { Parse(deep); }, {"spec.json", "deeper than 64"}, "deep nesting");
  // 60 levels are fine for the parser (the description is then refused for its type, not its depth).
  const std::string shallow = "{" + n + ", " + p + ", " + o + ", " + s + R"(, "description": )" +
                              std::string(60, '[') + std::string(60, ']') + "}";
  const std::string m = ErrorOf([&] { Parse(shallow); });
  EXPECT_NE(m.find("'description'"), std::string::npos) << m;
  EXPECT_EQ(m.find("deeper"), std::string::npos) << m;
}

TEST(ParseStudySpec, KeysFromTheFileAreEscapedInMessages) {
  // Found by tests/fuzz: an unknown key or a targets key with a newline split the message over two lines.
  const std::string base = R"("name": "e", "problems": ["sphere-2"], "optimizers": ["pso"], "seeds": [1])";
  const std::string unknown = ErrorOf([&] { Parse("{" + base + R"(, "bud\nget": 5})"); });
  EXPECT_NE(unknown.find(R"(unknown key 'bud\nget')"), std::string::npos) << unknown;
  const std::string target = ErrorOf([&] { Parse("{" + base + R"(, "targets": {"sphere\n2": [1]}})"); });
  EXPECT_NE(target.find(R"(targets.sphere\n2: no problem of the study is called 'sphere\n2')"), std::string::npos)
      << target;
  for (const std::string& m : {unknown, target}) EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

// ---------------------------------------------------------------------------------------------------------------
// 3. PreparedStudy

TEST(PreparedStudy, EnumerationOrderIsProblemOptimizerSeed) {
  const PreparedStudy st = Prepare(R"({"name": "enum", "problems": ["sphere-2", "rastrigin-3"],
      "optimizers": ["rcga", "pso", {"optimizer": "pso", "label": "pso-b"}], "seeds": [5, 3, 9], "budget": 50})");
  const std::vector<std::uint64_t> seeds = {5, 3, 9};
  ASSERT_EQ(st.runs().size(), 18u);
  for (std::size_t i = 0; i < 18; ++i) {
    const RunKey& k = st.runs()[i];
    EXPECT_EQ(k.run_id, static_cast<long>(i));
    EXPECT_EQ(k.problem, static_cast<int>(i / 9)) << i;
    EXPECT_EQ(k.optimizer, static_cast<int>((i / 3) % 3)) << i;
    EXPECT_EQ(k.seed, seeds[i % 3]) << i;
    EXPECT_EQ(k.budget, 50);
    EXPECT_EQ(k.population, 30);  // the default population (Sec. 2.5.3)
  }
  EXPECT_EQ(st.problem(0).Dimension(), 2);
  EXPECT_EQ(st.problem(1).Dimension(), 3);
  EXPECT_EQ(st.solver(0).Name(), solvers::MakeSolver("rcga")->Name());
  EXPECT_EQ(st.solver(2).Name(), solvers::MakeSolver("pso")->Name());

  const StudyLayout l = LayoutOf(st);
  EXPECT_EQ(l.name, "enum");
  EXPECT_EQ(l.spec_sha256, st.spec().sha256);
  ASSERT_EQ(l.problems.size(), 2u);
  EXPECT_EQ(l.problems[1].label, "rastrigin-3");
  EXPECT_EQ(l.problems[1].dimension, 3);
  EXPECT_EQ(l.problems[1].budget, 50);
  EXPECT_EQ(l.problems[1].parameter_names.size(), 3u);
  ASSERT_EQ(l.optimizers.size(), 3u);
  EXPECT_EQ(l.optimizers[2].label, "pso-b");
  EXPECT_EQ(l.optimizers[2].name, "pso");
  EXPECT_EQ(l.optimizers[2].population, 30);
  ASSERT_EQ(l.plan.size(), 18u);
  for (std::size_t i = 0; i < 18; ++i) {
    EXPECT_EQ(l.plan[i].run_id, st.runs()[i].run_id);
    EXPECT_EQ(l.plan[i].seed, st.runs()[i].seed);
  }
}

TEST(PreparedStudy, BudgetPrecedence) {
  const std::string problems =
      R"("problems": [{"problem": "pid", "budget": 60, "label": "pid-60"}, "pid", "hinf", "sphere-2"])";
  const std::string rest = R"("optimizers": ["pso"], "seeds": [1])";
  // No spec budget: the entry's, else the catalog's (Sec. 2.5.3: 600, 300 for H-infinity; test functions 600).
  {
    const PreparedStudy st = Prepare("{\"name\": \"b\", " + problems + ", " + rest + "}");
    EXPECT_EQ(st.budget_of_problem(0), 60);
    EXPECT_EQ(st.budget_of_problem(1), 600);
    EXPECT_EQ(st.budget_of_problem(2), 300);
    EXPECT_EQ(st.budget_of_problem(3), 600);
    ASSERT_EQ(st.runs().size(), 4u);
    EXPECT_EQ(st.runs()[0].budget, 60);
    EXPECT_EQ(st.runs()[1].budget, 600);
    EXPECT_EQ(st.runs()[2].budget, 300);
    EXPECT_EQ(st.runs()[3].budget, 600);
    EXPECT_EQ(LayoutOf(st).problems[2].budget, 300);
  }
  // A spec budget beats the catalog, an entry budget beats the spec.
  {
    const PreparedStudy st = Prepare("{\"name\": \"b\", " + problems + ", " + rest + ", \"budget\": 400}");
    EXPECT_EQ(st.budget_of_problem(0), 60);
    EXPECT_EQ(st.budget_of_problem(1), 400);
    EXPECT_EQ(st.budget_of_problem(2), 400);
    EXPECT_EQ(st.budget_of_problem(3), 400);
    EXPECT_EQ(st.runs()[2].budget, 400);
  }
  // A catalog without default_budget: 600 for every problem, H-infinity included.
  {
    const PreparedStudy st = Prepare("{\"name\": \"b\", " + problems + ", " + rest + "}", false);
    EXPECT_EQ(st.budget_of_problem(0), 60);
    EXPECT_EQ(st.budget_of_problem(1), 600);
    EXPECT_EQ(st.budget_of_problem(2), 600);
    EXPECT_EQ(st.budget_of_problem(3), 600);
  }
}

TEST(PreparedStudy, PopulationPrecedence) {
  const std::string optimizers = R"("optimizers": ["rcga", {"optimizer": "pso", "population": 6, "label": "pso-6"}])";
  {
    const PreparedStudy st =
        Prepare(R"({"name": "p", "problems": ["sphere-2"], )" + optimizers + R"(, "seeds": [1], "population": 12})");
    ASSERT_EQ(st.runs().size(), 2u);
    EXPECT_EQ(st.runs()[0].population, 12);
    EXPECT_EQ(st.runs()[1].population, 6);
    const StudyLayout l = LayoutOf(st);
    EXPECT_EQ(l.optimizers[0].population, 12);
    EXPECT_EQ(l.optimizers[1].population, 6);
  }
  {
    const PreparedStudy st = Prepare(R"({"name": "p", "problems": ["sphere-2"], )" + optimizers + R"(, "seeds": [1]})");
    EXPECT_EQ(st.runs()[0].population, 30);
    EXPECT_EQ(st.runs()[1].population, 6);
    EXPECT_EQ(LayoutOf(st).optimizers[0].population, 30);
  }
}

TEST(PreparedStudy, UnknownNamesAndInvalidOptions) {
  ExpectInvalid(
      [] {
        Prepare(R"({"name": "u", "problems": ["sphere-2", "nosuch-problem"], "optimizers": ["pso"], "seeds": [1]})");
      },
      {"problems[1]", "nosuch-problem"}, "unknown problem");
  ExpectInvalid(
      [] {
        Prepare(R"({"name": "u", "problems": ["sphere-2"], "optimizers": ["pso", "rcga", "nosuch"], "seeds": [1]})");
      },
      {"optimizers[2]", "nosuch"}, "unknown optimizer");
  ExpectInvalid([] { PreparedStudy(Parse(R"({"name": "u", "problems": ["sphere-2"], "optimizers": ["pso"],
                                             "seeds": [1]})"),
                                   Catalog{}); },
                {"catalog"}, "empty catalog");

  // A population larger than the budget is allowed by opt::SolveOptions::Validate (lib/opt/src/solver.cc checks
  // only budget >= 1, population in [2, 1e6] and population x dimension <= 1e7), and the run uses the budget.
  const PreparedStudy st =
      Prepare(R"({"name": "u", "problems": ["sphere-2"], "optimizers": ["pso"], "seeds": [1], "budget": 5,
                  "population": 50})");
  ASSERT_EQ(st.runs().size(), 1u);
  EXPECT_EQ(st.runs()[0].budget, 5);
  EXPECT_EQ(st.runs()[0].population, 50);
  const RunRecord r = ExecuteRun(st, st.runs()[0], 1);
  EXPECT_EQ(r.status, "finished") << r.message;
  EXPECT_EQ(r.evaluations, 5);
  EXPECT_EQ(r.trace.size(), 5u);

  // population x dimension above 1e7 is what Validate refuses: the error names the problem and the optimizer.
  ExpectInvalid(
      [] {
        Prepare(R"({"name": "u", "problems": ["sphere-2", "sphere-11"], "optimizers": ["rcga", {"optimizer": "pso",
                    "label": "big", "population": 1000000}], "seeds": [1]})");
      },
      {"sphere-11", "big", "population"}, "population x dimension");
}

// ---------------------------------------------------------------------------------------------------------------
// 4. EncodeRunRecord / DecodeRunRecord

RunRecord FullRecord() {
  RunRecord r;
  r.run_id = 42;
  r.problem = "sphere-2";
  r.optimizer = "pso, \"quoted\"";
  r.seed = 9223372036854775807ull;
  r.budget = 1'000'000'000;
  r.population = 1'000'000;
  r.status = "finished";
  r.message = std::string("two\nlines and a NUL \0 inside", 28);
  r.best_cost = 0.1 + 0.2;  // 0.30000000000000004
  r.evaluations = 3;
  r.iterations = 2;
  r.wall_time_s = 1.25e-7;
  r.termination = "budget_exhausted";
  r.best_status = "ok";
  r.parameter_names = {"kp", "ki"};
  r.best_x = {-0.0, 5e-324};  // negative zero and the smallest denormal
  r.best_metrics = {{"tracking", 1.0 / 3.0}, {"steps", 1e300}};
  r.trace = {{1.5, "ok", 1.5, 0.001, {1.0, -2.0}},
             {std::nextafter(1.0, 2.0), "simulation_failed", 1.0 + 0.5, 2.5e-3, {}},
             {0.30000000000000004, "ok", 0.30000000000000004, 0.0, {-0.0, 5e-324}}};
  return r;
}

void ExpectBitIdentical(const RunRecord& a, const RunRecord& b) {
  EXPECT_EQ(a.run_id, b.run_id);
  EXPECT_EQ(a.problem, b.problem);
  EXPECT_EQ(a.optimizer, b.optimizer);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.budget, b.budget);
  EXPECT_EQ(a.population, b.population);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  ASSERT_EQ(a.best_cost.has_value(), b.best_cost.has_value());
  if (a.best_cost) {
    EXPECT_EQ(Bits(*a.best_cost), Bits(*b.best_cost));
  }
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(Bits(a.wall_time_s), Bits(b.wall_time_s));
  EXPECT_EQ(a.termination, b.termination);
  EXPECT_EQ(a.best_status, b.best_status);
  EXPECT_EQ(a.parameter_names, b.parameter_names);
  ASSERT_EQ(a.best_x.size(), b.best_x.size());
  for (std::size_t i = 0; i < a.best_x.size(); ++i) EXPECT_EQ(Bits(a.best_x[i]), Bits(b.best_x[i])) << i;
  ASSERT_EQ(a.best_metrics.size(), b.best_metrics.size());
  for (std::size_t i = 0; i < a.best_metrics.size(); ++i) {
    EXPECT_EQ(a.best_metrics[i].first, b.best_metrics[i].first);
    EXPECT_EQ(Bits(a.best_metrics[i].second), Bits(b.best_metrics[i].second));
  }
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    EXPECT_EQ(Bits(a.trace[i].cost), Bits(b.trace[i].cost)) << i;
    EXPECT_EQ(a.trace[i].status, b.trace[i].status) << i;
    EXPECT_EQ(Bits(a.trace[i].best_cost), Bits(b.trace[i].best_cost)) << i;
    EXPECT_EQ(Bits(a.trace[i].seconds), Bits(b.trace[i].seconds)) << i;
    ASSERT_EQ(a.trace[i].x.size(), b.trace[i].x.size()) << i;
    for (std::size_t j = 0; j < a.trace[i].x.size(); ++j) EXPECT_EQ(Bits(a.trace[i].x[j]), Bits(b.trace[i].x[j]));
  }
}

TEST(RunRecordCodec, RoundTripIsExact) {
  const RunRecord full = FullRecord();
  ExpectBitIdentical(DecodeRunRecord(EncodeRunRecord(full)), full);
  EXPECT_TRUE(SameResult(DecodeRunRecord(EncodeRunRecord(full)), full));

  // A failed run: no best cost (an empty optional, not 0), nothing else.
  RunRecord failed;
  failed.run_id = 7;
  failed.problem = "p";
  failed.optimizer = "o";
  failed.seed = 3;
  failed.budget = 10;
  failed.population = 2;
  failed.status = "failed";
  failed.message = "boom";
  const RunRecord back = DecodeRunRecord(EncodeRunRecord(failed));
  EXPECT_FALSE(back.best_cost.has_value());
  ExpectBitIdentical(back, failed);

  // A best cost of exactly 0 stays a value (the optional is not conflated with 0).
  RunRecord zero = failed;
  zero.best_cost = 0.0;
  ASSERT_TRUE(DecodeRunRecord(EncodeRunRecord(zero)).best_cost.has_value());
  EXPECT_EQ(*DecodeRunRecord(EncodeRunRecord(zero)).best_cost, 0.0);
}

TEST(RunRecordCodec, TruncatedAndTrailingBytesThrow) {
  const std::string bytes = EncodeRunRecord(FullRecord());
  ASSERT_GT(bytes.size(), 100u);
  for (std::size_t len = 0; len < bytes.size(); ++len)
    EXPECT_THROW(DecodeRunRecord(std::string_view(bytes).substr(0, len)), InvalidInput) << "length " << len;
  EXPECT_THROW(DecodeRunRecord(bytes + '\0'), InvalidInput);
  EXPECT_THROW(DecodeRunRecord(bytes + "trailing"), InvalidInput);
  EXPECT_NO_THROW(DecodeRunRecord(bytes));

  // A length field far beyond the buffer is refused before anything is allocated.
  std::string huge = bytes.substr(0, 8);  // run_id
  for (int i = 0; i < 7; ++i) huge += '\0';
  huge += '\x40';  // problem length 2^62
  huge += "abc";
  const std::string m = ErrorOf([&] { DecodeRunRecord(huge); });
  EXPECT_NE(m.find("run record"), std::string::npos) << m;
}

// ---------------------------------------------------------------------------------------------------------------
// 5. ExecuteRun

TEST(ExecuteRun, PsoOnSphere) {
  const PreparedStudy st = Prepare(R"({"name": "x", "problems": ["sphere-3"], "optimizers": ["pso"],
                                       "seeds": [11, 12], "budget": 200, "population": 10})");
  ASSERT_EQ(st.runs().size(), 2u);
  const RunRecord r = ExecuteRun(st, st.runs()[0], 1);
  EXPECT_EQ(r.status, "finished") << r.message;
  EXPECT_EQ(r.run_id, 0);
  EXPECT_EQ(r.problem, "sphere-3");
  EXPECT_EQ(r.optimizer, "pso");
  EXPECT_EQ(r.seed, 11u);
  EXPECT_EQ(r.budget, 200);
  EXPECT_EQ(r.population, 10);
  EXPECT_EQ(r.evaluations, 200);
  EXPECT_EQ(r.termination, "budget_exhausted");
  EXPECT_EQ(r.parameter_names.size(), 3u);
  ASSERT_EQ(r.trace.size(), 200u);
  double running = kInf, lowest = kInf;
  std::size_t argmin = 0;
  for (std::size_t i = 0; i < r.trace.size(); ++i) {
    const EvaluationRecord& e = r.trace[i];
    ASSERT_EQ(e.x.size(), 3u);
    // sphere: f = sum x_i^2 (test_functions.h) - the cost is the function at the recorded point.
    double f = 0.0;
    for (double v : e.x) f += v * v;
    EXPECT_NEAR(e.cost, f, 1e-12 * std::max(1.0, f)) << i;
    running = std::min(running, e.cost);
    EXPECT_EQ(e.best_cost, running) << "best_cost is the running minimum, at " << i;
    if (i > 0) {
      EXPECT_LE(e.best_cost, r.trace[i - 1].best_cost) << i;
    }
    if (e.cost < lowest) {
      lowest = e.cost;
      argmin = i;
    }
  }
  ASSERT_TRUE(r.best_cost);
  EXPECT_EQ(*r.best_cost, lowest);
  EXPECT_EQ(r.best_x, r.trace[argmin].x);
  EXPECT_EQ(r.best_status, "ok");
  EXPECT_LT(*r.best_cost, r.trace.front().cost) << "200 evaluations of PSO improve on the first point";

  // The thread count does not change the result; another seed does.
  const RunRecord r2 = ExecuteRun(st, st.runs()[0], 2);
  EXPECT_TRUE(SameResult(r, r2));
  const RunRecord other = ExecuteRun(st, st.runs()[1], 1);
  EXPECT_EQ(other.status, "finished");
  EXPECT_EQ(other.seed, 12u);
  EXPECT_FALSE(SameResult(r, other));
  RunRecord other_as_r = other;  // even with the identity made equal, the results differ
  other_as_r.run_id = r.run_id;
  other_as_r.seed = r.seed;
  EXPECT_FALSE(SameResult(r, other_as_r));
}

TEST(ExecuteRun, AThrowingProblemIsAFailedRecord) {
  const PreparedStudy st = Prepare(R"({"name": "t", "problems": ["throwing"], "optimizers": ["pso"],
                                       "seeds": [1], "budget": 20, "population": 4})");
  RunRecord r;
  ASSERT_NO_THROW(r = ExecuteRun(st, st.runs()[0], 2));
  EXPECT_EQ(r.status, "failed");
  EXPECT_NE(r.message.find("boom from the problem"), std::string::npos) << r.message;
  EXPECT_FALSE(r.best_cost);
  EXPECT_TRUE(r.trace.empty());
  EXPECT_EQ(r.evaluations, 0);
  EXPECT_EQ(r.problem, "throwing");
  EXPECT_EQ(r.seed, 1u);
}

// ---------------------------------------------------------------------------------------------------------------
// 6. StudyStore

const char* const kStoreSpec = R"({"name": "store", "problems": ["sphere-2"], "optimizers": ["pso"],
                                   "seeds": [1, 2], "budget": 30, "population": 5})";

TEST(StudyStore, WriteLoadReopenAndErrors) {
  TempDir tmp;
  const PreparedStudy st = Prepare(kStoreSpec);
  const StudyLayout layout = LayoutOf(st);
  const fs::path dir = tmp / "nested/study";
  const RunRecord r0 = ExecuteRun(st, st.runs()[0], 1);
  const RunRecord r1 = ExecuteRun(st, st.runs()[1], 1);
  ASSERT_EQ(r0.status, "finished");
  ASSERT_EQ(r1.status, "finished");
  {
    auto store = StudyStore::OpenForWriting(dir, layout);
    EXPECT_TRUE(fs::is_regular_file(dir / "study.db"));
    EXPECT_EQ(store->dir(), dir);
    EXPECT_EQ(store->layout().spec_sha256, layout.spec_sha256);
    EXPECT_TRUE(store->FinishedRunIds().empty());
    EXPECT_FALSE(store->LoadRun(0, true));

    store->WriteRun(r0);
    const auto back = store->LoadRun(0, true);
    ASSERT_TRUE(back);
    EXPECT_TRUE(SameResult(*back, r0));
    EXPECT_EQ(back->parameter_names, r0.parameter_names);
    EXPECT_EQ(back->trace.size(), 30u);
    EXPECT_NEAR(back->wall_time_s, r0.wall_time_s, 1e-12);
    const auto no_trace = store->LoadRun(0, false);
    ASSERT_TRUE(no_trace);
    EXPECT_TRUE(no_trace->trace.empty());
    EXPECT_EQ(store->FinishedRunIds(), (std::vector<long>{0}));

    // The same finished run again: identical (wall times aside) is a no-op, another result is an error.
    RunRecord again = r0;
    again.wall_time_s += 1.0;
    for (auto& e : again.trace) e.seconds += 1.0;
    EXPECT_NO_THROW(store->WriteRun(again));
    EXPECT_TRUE(SameResult(*store->LoadRun(0, true), r0));
    RunRecord changed = r0;
    changed.trace[5].cost += 1e-9;
    ExpectInvalid([&] { store->WriteRun(changed); }, {"run 0", "another result"}, "changed trace");
    RunRecord changed_best = r0;
    *changed_best.best_cost *= 2.0;
    ExpectInvalid([&] { store->WriteRun(changed_best); }, {"run 0"}, "changed best cost");
    EXPECT_TRUE(SameResult(*store->LoadRun(0, true), r0)) << "a refused write leaves the run as it was";
    // A record that is not the plan's run is refused.
    RunRecord wrong_seed = r1;
    wrong_seed.seed = 99;
    ExpectInvalid([&] { store->WriteRun(wrong_seed); }, {"run 1"}, "wrong seed");

    // A failed run, then a finished one replacing it.
    RunRecord failed;
    failed.run_id = 1;
    failed.problem = r1.problem;
    failed.optimizer = r1.optimizer;
    failed.seed = r1.seed;
    failed.budget = r1.budget;
    failed.population = r1.population;
    failed.status = "failed";
    failed.message = "out of memory";
    store->WriteRun(failed);
    EXPECT_EQ(store->FinishedRunIds(), (std::vector<long>{0}));
    EXPECT_EQ(store->LoadRun(1, true)->status, "failed");
    {
      const auto status = StudyStatus(*store);
      ASSERT_EQ(status.size(), 1u);
      EXPECT_EQ(status[0].problem, "sphere-2");
      EXPECT_EQ(status[0].optimizer, "pso");
      EXPECT_EQ(status[0].total, 2);
      EXPECT_EQ(status[0].finished, 1);
      EXPECT_EQ(status[0].failed, 1);
    }
    store->WriteRun(r1);
    EXPECT_EQ(store->FinishedRunIds(), (std::vector<long>{0, 1}));
    EXPECT_TRUE(SameResult(*store->LoadRun(1, true), r1));
    const auto all = store->LoadRuns(true);
    ASSERT_EQ(all.size(), 2u);
    EXPECT_TRUE(SameResult(all[0], r0));
    EXPECT_TRUE(SameResult(all[1], r1));
    {
      const auto status = StudyStatus(*store);
      EXPECT_EQ(status[0].finished, 2);
      EXPECT_EQ(status[0].failed, 0);
    }

    // One writer per directory (the second open is refused while the first is alive).
    ExpectInvalid([&] { StudyStore::OpenForWriting(dir, layout); }, {"in use"}, "second writer");
    // Readers may read while the writer is open.
    auto reader = StudyStore::OpenForReading(dir);
    EXPECT_EQ(reader->FinishedRunIds(), (std::vector<long>{0, 1}));
    EXPECT_EQ(reader->layout().name, "store");
    EXPECT_EQ(reader->layout().plan.size(), 2u);
    EXPECT_TRUE(SameResult(*reader->LoadRun(1, true), r1));
  }
  // Reopening with the same layout keeps the runs; the lock went with the first store.
  {
    auto store = StudyStore::OpenForWriting(dir, layout);
    EXPECT_EQ(store->FinishedRunIds(), (std::vector<long>{0, 1}));
    EXPECT_EQ(store->layout().problems.size(), 1u);
    EXPECT_EQ(store->layout().problems[0].parameter_names, layout.problems[0].parameter_names);
    EXPECT_EQ(store->layout().optimizers[0].population, 5);
  }
  // Another specification in the same directory is refused, naming both studies.
  {
    const PreparedStudy other = Prepare(R"({"name": "other", "problems": ["sphere-2"], "optimizers": ["pso"],
                                            "seeds": [1, 3], "budget": 30, "population": 5})");
    ExpectInvalid([&] { StudyStore::OpenForWriting(dir, LayoutOf(other)); }, {"'store'", "'other'"},
                  "other specification");
    auto store = StudyStore::OpenForReading(dir);
    EXPECT_EQ(store->FinishedRunIds(), (std::vector<long>{0, 1})) << "the refused open changed nothing";
  }
}

TEST(StudyStore, AStudyGrowsByProblemsOptimizersAndSeedsAndKeepsEveryRun) {
  TempDir tmp;
  const fs::path dir = tmp / "grows";
  {
    const PreparedStudy small = Prepare(kStoreSpec);  // sphere-2 x pso x seeds 1, 2
    auto store = StudyStore::OpenForWriting(dir, LayoutOf(small));
    ASSERT_EQ(RunStudy(small, *store, {}).ran, 2);
  }
  const std::vector<RunRecord> before = StudyStore::OpenForReading(dir)->LoadRuns(true);
  // Grown: a problem before the old one, an optimizer, a seed; the old runs move to other run ids.
  const char* const grown_spec = R"({"name": "store", "problems": ["sphere-3", "sphere-2"],
                                     "optimizers": ["rcga", "pso"], "seeds": [1, 2, 3], "budget": 30,
                                     "population": 5})";
  const PreparedStudy grown = Prepare(grown_spec);
  {
    auto store = StudyStore::OpenForWriting(dir, LayoutOf(grown));
    EXPECT_EQ(store->layout().plan.size(), 12u);
    ASSERT_EQ(store->FinishedRunIds().size(), 2u);
    for (const RunRecord& old : before) {
      // The run of the same problem, optimizer and seed in the grown plan holds the old record.
      const auto key = std::find_if(grown.runs().begin(), grown.runs().end(), [&](const RunKey& k) {
        return grown.spec().problems[std::size_t(k.problem)].label == old.problem &&
               grown.spec().optimizers[std::size_t(k.optimizer)].label == old.optimizer && k.seed == old.seed;
      });
      ASSERT_NE(key, grown.runs().end());
      EXPECT_NE(key->run_id, old.run_id);  // renumbered
      const std::optional<RunRecord> moved = store->LoadRun(key->run_id, true);
      ASSERT_TRUE(moved.has_value());
      RunRecord renumbered = old;
      renumbered.run_id = key->run_id;
      EXPECT_TRUE(SameResult(*moved, renumbered));
      EXPECT_EQ(moved->wall_time_s, old.wall_time_s);  // the stored run itself, not a re-run
      EXPECT_EQ(moved->trace.size(), old.trace.size());
    }
    const RunStudyResult r = RunStudy(grown, *store, {});
    EXPECT_EQ(r.already_finished, 2);
    EXPECT_EQ(r.ran, 10);
  }
  // The grown study holds what the grown specification run from scratch holds, run by run.
  {
    auto fresh = StudyStore::OpenForWriting(tmp / "fresh", LayoutOf(grown));
    RunStudy(grown, *fresh, {});
  }
  ExpectSameRuns(StudyStore::OpenForReading(dir)->LoadRuns(true),
                 StudyStore::OpenForReading(tmp / "fresh")->LoadRuns(true), "grown vs fresh");
  // What does not continue it is refused, naming the field that changed, and changes nothing.
  const struct {
    const char* spec;
    std::vector<std::string> parts;
  } conflicts[] = {
      {R"({"name": "store", "problems": ["sphere-3", "sphere-2"], "optimizers": ["rcga", "pso"],
           "seeds": [1, 2, 3], "budget": 40, "population": 5})",
       {"problem 'sphere-3': its budget changed from 30 to 40"}},
      {R"({"name": "store", "problems": ["sphere-3", "sphere-2"], "optimizers": ["rcga", "pso"],
           "seeds": [1, 2, 3], "budget": 30, "population": 6})",
       {"optimizer 'rcga': its population changed from 5 to 6"}},
      {R"({"name": "store", "problems": ["sphere-3", "sphere-2"], "optimizers": ["pso"],
           "seeds": [1, 2, 3], "budget": 30, "population": 5})",
       {"optimizer 'rcga' is no longer in it"}},
      {R"({"name": "store", "problems": ["sphere-3", {"problem": "sphere-4", "label": "sphere-2"}],
           "optimizers": ["rcga", "pso"], "seeds": [1, 2, 3], "budget": 30, "population": 5})",
       {"problem 'sphere-2': its name changed from 'sphere-2' to 'sphere-4'"}},
      {R"({"name": "store", "problems": ["sphere-3", "sphere-2"], "optimizers": ["rcga", "pso"],
           "seeds": [1, 3], "budget": 30, "population": 5})",
       {"seed 2 is no longer in it"}},
  };
  for (const auto& c : conflicts) {
    const PreparedStudy other = Prepare(c.spec);
    std::vector<std::string> parts = c.parts;
    parts.push_back("does not continue");
    ExpectInvalid([&] { StudyStore::OpenForWriting(dir, LayoutOf(other)); }, parts, c.parts[0]);
  }
  EXPECT_EQ(StudyStore::OpenForReading(dir)->FinishedRunIds().size(), 12u);
}

TEST(StudyStore, KeepsWhatEachProblemIsAndRefusesOneThatChangedMeaning) {
  TempDir tmp;
  // A study of a tuning problem on an objective file of our own, and a test function.
  const fs::path objective = tmp / "rmse.json";
  std::ofstream(objective) << R"({"kind": "weighted_sum", "name": "rmse", "scenario": "d2",
                                  "terms": [{"metric": "rmse", "weight": 1.0}], "failure_penalty": 1e6})";
  const std::string spec = fmt::format(R"({{"name": "defs", "problems": ["so3:{}", "sphere-2"],
                                          "optimizers": ["pso"], "seeds": [1], "budget": 4, "population": 2}})",
                                       objective.string());
  const PreparedStudy st = Prepare(spec);
  const fs::path dir = tmp / "defs";
  {
    auto store = StudyStore::OpenForWriting(dir, LayoutOf(st));
    RunStudy(st, *store, {});
  }
  {
    auto reader = StudyStore::OpenForReading(dir);
    const auto& problems = reader->layout().problems;
    EXPECT_EQ(problems[0].cost_unit, "m");
    EXPECT_EQ(problems[0].definition, st.problem(0).Definition());
    EXPECT_NE(problems[0].definition.find("\"controller\":\"so3\""), std::string::npos)
        << problems[0].definition;
    EXPECT_EQ(problems[1].cost_unit, "");
    EXPECT_EQ(problems[1].definition, R"({"dimension":2,"function":"sphere","optimum":[0.0,0.0]})");
    const StudyReport report = BuildReport(*reader, 0.05);
    EXPECT_EQ(report.problems[0].cost_unit, "m");
    EXPECT_NE(ReportText(report).find("(best cost in m)"), std::string::npos) << ReportText(report);
  }
  // The objective file edited: the same specification now means another problem.
  std::ofstream(objective) << R"({"kind": "weighted_sum", "name": "rmse", "scenario": "d2",
                                  "terms": [{"metric": "rmse", "weight": 2.0}], "failure_penalty": 1e6})";
  const PreparedStudy edited = Prepare(spec);
  ExpectInvalid([&] { StudyStore::OpenForWriting(dir, LayoutOf(edited)); },
                {"problem 'so3:", "its definition changed", "\"weight\":2.0"}, "edited objective");
}

TEST(StudyStore, AStudyMadeBeforeDefinitionsWereStoredGetsThemOnItsNextRun) {
  TempDir tmp;
  const PreparedStudy st = Prepare(kStoreSpec);
  const fs::path dir = tmp / "old";
  {
    auto store = StudyStore::OpenForWriting(dir, LayoutOf(st));
    RunStudy(st, *store, {});
  }
  // The problems table as qtune wrote it before: without the two columns.
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir / "study.db").c_str(), &db), SQLITE_OK);
    for (const char* sql :
         {"ALTER TABLE problems DROP COLUMN cost_unit", "ALTER TABLE problems DROP COLUMN definition"})
      ASSERT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
    sqlite3_close(db);
  }
  EXPECT_EQ(StudyStore::OpenForReading(dir)->layout().problems[0].definition, "");  // read as unknown
  EXPECT_EQ(ReportText(BuildReport(*StudyStore::OpenForReading(dir), 0.05)).find("best cost"),
            std::string::npos);
  {
    auto store = StudyStore::OpenForWriting(dir, LayoutOf(st));
    EXPECT_EQ(store->FinishedRunIds().size(), 2u);
  }
  EXPECT_EQ(StudyStore::OpenForReading(dir)->layout().problems[0].definition, st.problem(0).Definition());
}

TEST(StudyStore, OpenErrors) {
  TempDir tmp;
  ExpectInvalid([&] { StudyStore::OpenForReading(tmp / "missing"); }, {"missing", "no such study directory"},
                "missing dir");
  fs::create_directories(tmp / "empty");
  ExpectInvalid([&] { StudyStore::OpenForReading(tmp / "empty"); }, {"empty", "no study here"}, "empty dir");
  fs::create_directories(tmp / "garbage");
  const std::string garbage = "this is not an SQLite database, just some text that is long enough to fill a header "
                              "and then some more bytes.................................................";
  {
    std::ofstream(tmp / "garbage/study.db", std::ios::binary) << garbage;
  }
  ExpectInvalid([&] { StudyStore::OpenForReading(tmp / "garbage"); }, {"study.db", "not a qtune study database"},
                "garbage database (read)");
  const StudyLayout layout = LayoutOf(Prepare(kStoreSpec));
  ExpectInvalid([&] { StudyStore::OpenForWriting(tmp / "garbage", layout); },
                {"study.db", "not a qtune study database"}, "garbage database (write)");
  EXPECT_EQ(ReadAll(tmp / "garbage/study.db"), garbage) << "a refused database is left as it was";
  // A file where the directory should be.
  {
    std::ofstream(tmp / "file") << "x";
  }
  ExpectInvalid([&] { StudyStore::OpenForReading(tmp / "file"); }, {"not a directory"}, "file as dir (read)");
  ExpectInvalid([&] { StudyStore::OpenForWriting(tmp / "file", layout); }, {"not a directory"},
                "file as dir (write)");
}

TEST(StudyStore, ADatabaseKilledBeforeItsSchemaIsANewStudy) {
  // A study killed between its first PRAGMA and the commit of its schema leaves a study.db without tables: an
  // empty file, or one with the header the journal_mode pragma writes. Resuming used to refuse the second as
  // "not a qtune study database" (its size was taken to mean a study was there).
  TempDir tmp;
  const StudyLayout layout = LayoutOf(Prepare(kStoreSpec));
  for (const bool header : {false, true}) {
    SCOPED_TRACE(header ? "WAL header, no tables" : "empty file");
    const fs::path dir = tmp / (header ? "header" : "empty");
    fs::create_directories(dir);
    const fs::path db = dir / "study.db";
    if (header) {
      sqlite3* raw = nullptr;
      ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
      ASSERT_EQ(sqlite3_exec(raw, "PRAGMA journal_mode=WAL", nullptr, nullptr, nullptr), SQLITE_OK);
      sqlite3_close(raw);
      ASSERT_GT(fs::file_size(db), 0u);
    } else {
      std::ofstream(db, std::ios::binary).flush();
    }
    std::unique_ptr<StudyStore> store;
    ASSERT_NO_THROW(store = StudyStore::OpenForWriting(dir, layout));
    EXPECT_EQ(store->layout().spec_sha256, layout.spec_sha256);
    EXPECT_TRUE(store->FinishedRunIds().empty());
    store.reset();
    EXPECT_EQ(StudyStore::OpenForReading(dir)->layout().plan.size(), layout.plan.size());
  }
}

// Bug (lib/study/src/store.cc, SameResult and the best_metrics column): a non-finite metric is stored as JSON null
// and read back as NaN, and SameResult compares metrics with operator!=, so a run whose best evaluation has an
// infinite (or NaN) metric never equals its stored copy: writing the identical record again throws "stored with
// another result" instead of being a no-op, and merging a study into an output that already holds it fails.
TEST(StudyStore, BugNonFiniteMetricBreaksIdenticalRewriteAndRemerge) {
  TempDir tmp;
  const PreparedStudy st = Prepare(R"({"name": "inf", "problems": ["inf-metric"], "optimizers": ["pso"],
                                       "seeds": [1, 2], "budget": 20, "population": 4})");
  {
    auto store = StudyStore::OpenForWriting(tmp / "a", LayoutOf(st));
    RunStudy(st, *store, {});
    const RunRecord r = ExecuteRun(st, st.runs()[0], 1);
    ASSERT_EQ(r.status, "finished");
    ASSERT_EQ(r.best_metrics.size(), 1u);
    ASSERT_TRUE(std::isinf(r.best_metrics[0].second));
    EXPECT_NO_THROW(store->WriteRun(r)) << "the identical record again must be a no-op";
  }
  EXPECT_NO_THROW(MergeStudies({tmp / "a"}, tmp / "m"));
  EXPECT_NO_THROW(MergeStudies({tmp / "a"}, tmp / "m")) << "merging the same input again must skip identical runs";
}

// Bug (lib/study/src/text.h DoublesJson with store.cc ParseDoubles): a trace point's -0.0 is written as "-0",
// which nlohmann::json parses as the integer 0, so it reads back as +0.0 - text.h promises that the text reads
// back bit for bit. (SameResult does not see it: -0.0 == 0.0.)
TEST(StudyStore, BugNegativeZeroInTraceXReadsBackAsPositiveZero) {
  TempDir tmp;
  const PreparedStudy st = Prepare(kStoreSpec);
  RunRecord r = ExecuteRun(st, st.runs()[0], 1);
  ASSERT_EQ(r.status, "finished");
  r.trace[0].x = {-0.0, 5e-324};
  r.best_x = {-0.0, 1.0};
  auto store = StudyStore::OpenForWriting(tmp / "s", LayoutOf(st));
  store->WriteRun(r);
  const RunRecord back = *store->LoadRun(0, true);
  EXPECT_TRUE(std::signbit(back.best_x[0])) << "best_x keeps -0.0";
  ASSERT_EQ(back.trace[0].x.size(), 2u);
  EXPECT_EQ(Bits(back.trace[0].x[1]), Bits(5e-324));
  EXPECT_TRUE(std::signbit(back.trace[0].x[0])) << "trace x: -0.0 read back as +0.0";
}

// ---------------------------------------------------------------------------------------------------------------
// 7. RunStudy, shards, merge, resume

const char* const kSmallSpec = R"({"name": "small", "problems": ["sphere-3", "rastrigin-2"],
                                   "optimizers": ["rcga", "pso"], "seeds": [1, 2, 3], "budget": 100,
                                   "population": 10})";

void CheckIohExport(const StudyStore& store, const fs::path& out);

TEST(RunStudy, ThreadsShardsMergeProgressResume) {
  TempDir tmp;
  const PreparedStudy st = Prepare(kSmallSpec);
  const StudyLayout layout = LayoutOf(st);
  ASSERT_EQ(st.runs().size(), 12u);

  std::vector<RunRecord> one_thread;
  {
    auto store = StudyStore::OpenForWriting(tmp / "t1", layout);
    std::vector<StudyProgress> progress;
    std::vector<long> last_ids;
    RunStudyOptions o;
    o.threads = 1;
    o.on_progress = [&](const StudyProgress& p) {
      progress.push_back(p);
      ASSERT_NE(p.last, nullptr);
      last_ids.push_back(p.last->run_id);
      EXPECT_EQ(p.last->status, "finished");
    };
    const RunStudyResult res = RunStudy(st, *store, o);
    EXPECT_EQ(res.total, 12);
    EXPECT_EQ(res.already_finished, 0);
    EXPECT_EQ(res.ran, 12);
    EXPECT_EQ(res.failed, 0);
    ASSERT_EQ(progress.size(), 12u) << "once per run";
    for (std::size_t i = 0; i < progress.size(); ++i) {
      EXPECT_EQ(progress[i].finished, static_cast<long>(i) + 1);
      EXPECT_EQ(progress[i].total, 12);
      EXPECT_EQ(progress[i].failed, 0);
      if (i) {
        EXPECT_GE(progress[i].elapsed_s, progress[i - 1].elapsed_s);
      }
    }
    std::sort(last_ids.begin(), last_ids.end());
    EXPECT_EQ(last_ids, (std::vector<long>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11})) << "every run reported once";
    one_thread = store->LoadRuns(true);
    ASSERT_EQ(one_thread.size(), 12u);
    for (const RunRecord& r : one_thread) {
      EXPECT_EQ(r.status, "finished") << r.message;
      EXPECT_EQ(r.evaluations, 100);
      EXPECT_EQ(r.trace.size(), 100u);
    }
    // The records are ExecuteRun's.
    EXPECT_TRUE(SameResult(one_thread[7], ExecuteRun(st, st.runs()[7], 1)));

    // Resuming a finished study runs nothing.
    int calls = 0;
    RunStudyOptions again;
    again.threads = 2;
    again.on_progress = [&](const StudyProgress&) { ++calls; };
    const RunStudyResult res2 = RunStudy(st, *store, again);
    EXPECT_EQ(res2.total, 12);
    EXPECT_EQ(res2.already_finished, 12);
    EXPECT_EQ(res2.ran, 0);
    EXPECT_EQ(calls, 0);
    EXPECT_TRUE(PendingRuns(st, *store, Shard{}).empty());
    // A shard struct built by hand is checked, not divided by.
    RunStudyOptions bad_shard;
    bad_shard.shard = Shard{0, 0};
    EXPECT_THROW(RunStudy(st, *store, bad_shard), InvalidInput);
    bad_shard.shard = Shard{3, 2};
    EXPECT_THROW(RunStudy(st, *store, bad_shard), InvalidInput);
  }
  {
    auto store = StudyStore::OpenForWriting(tmp / "t2", layout);
    RunStudyOptions o;
    o.threads = 2;
    const RunStudyResult res = RunStudy(st, *store, o);
    EXPECT_EQ(res.ran, 12);
    ExpectSameRuns(store->LoadRuns(true), one_thread, "threads 2 vs 1");
  }
  // Shards 0/2 and 1/2 in two directories, then merged.
  for (int i = 0; i < 2; ++i) {
    auto store = StudyStore::OpenForWriting(tmp / ("shard" + std::to_string(i)), layout);
    RunStudyOptions o;
    o.threads = 2;
    o.shard = ParseShard(std::to_string(i) + "/2");
    long calls = 0;
    o.on_progress = [&](const StudyProgress& p) {
      ++calls;
      EXPECT_EQ(p.total, 6);
      EXPECT_EQ(p.finished, calls);
      EXPECT_EQ(p.last->run_id % 2, i);
    };
    const RunStudyResult res = RunStudy(st, *store, o);
    EXPECT_EQ(res.total, 6);
    EXPECT_EQ(res.ran, 6);
    EXPECT_EQ(calls, 6);
    const std::vector<long> ids = store->FinishedRunIds();
    ASSERT_EQ(ids.size(), 6u);
    for (long id : ids) EXPECT_EQ(id % 2, i);
  }
  const MergeResult m = MergeStudies({tmp / "shard0", tmp / "shard1"}, tmp / "merged");
  EXPECT_EQ(m.finished, 12);
  EXPECT_EQ(m.total, 12);
  EXPECT_EQ(m.duplicates, 0);
  {
    auto merged = StudyStore::OpenForReading(tmp / "merged");
    EXPECT_EQ(merged->layout().spec_sha256, layout.spec_sha256);
    ExpectSameRuns(merged->LoadRuns(true), one_thread, "shards merged vs unsharded");
  }
  // Merging again into the same output skips the identical runs; a whole study merged with a shard of it too.
  const MergeResult again = MergeStudies({tmp / "shard0", tmp / "shard1"}, tmp / "merged");
  EXPECT_EQ(again.finished, 12);
  EXPECT_EQ(again.duplicates, 12);
  const MergeResult overlap = MergeStudies({tmp / "t1", tmp / "shard1"}, tmp / "merged2");
  EXPECT_EQ(overlap.finished, 12);
  EXPECT_EQ(overlap.duplicates, 6);
  // Another specification is refused before the output is touched.
  {
    const PreparedStudy other = Prepare(R"({"name": "other", "problems": ["sphere-3"], "optimizers": ["pso"],
                                            "seeds": [1], "budget": 100, "population": 10})");
    auto store = StudyStore::OpenForWriting(tmp / "other", LayoutOf(other));
  }
  ExpectInvalid([&] { MergeStudies({tmp / "shard0", tmp / "other"}, tmp / "merged3"); }, {"'small'", "'other'"},
                "merge of two specifications");
  EXPECT_FALSE(fs::exists(tmp / "merged3"));

  // The IOHprofiler layout on real traces (checked in detail with hand-made runs below).
  auto store = StudyStore::OpenForReading(tmp / "t1");
  CheckIohExport(*store, tmp / "ioh");
}

// ---------------------------------------------------------------------------------------------------------------
// 8. BuildReport, DefaultTargets, with hand-made runs

// Two problems x three optimizers x five seeds (run_id = 15 p + 5 o + s), budget 10, targets [1, 3] for
// sphere-2 (given as [3, 1, 3]: sorted and deduplicated), the default targets for rastrigin-2. Run 4 stops after
// 8 evaluations; sphere-2 / pso-6 seed 5 failed; rastrigin-2 / pso-6 has only its seed-1 run.
const char* const kHandSpec = R"({"name": "hand", "problems": ["sphere-2", "rastrigin-2"],
    "optimizers": ["rcga", "pso", {"optimizer": "pso", "population": 6, "label": "pso-6"}],
    "seeds": [1, 2, 3, 4, 5], "budget": 10, "targets": {"sphere-2": [3.0, 1.0, 3.0]}})";
constexpr double kNotRun = -1.0, kFailed = -2.0;
// Best costs by [problem][optimizer][seed index].
constexpr double kHandBest[2][3][5] = {
    {{0.5, 1.5, 2.5, 3.5, 4.5}, {0.2, 0.9, 1.5, 6.0, 7.0}, {3.0, 4.0, 5.0, 8.0, kFailed}},
    {{2.0, 4.0, 6.0, 8.0, 9.0}, {1.0, 3.0, 5.0, 7.0, 9.5}, {0.1, kNotRun, kNotRun, kNotRun, kNotRun}}};
constexpr double kFirstCost = 10.0, kWorseCost = 20.0;
constexpr long kHandEvaluations = 10;

// A finished run of `evaluations` evaluations (10, the budget, unless it stopped early): cost 10 first, then 20,
// except `best` at evaluation drop_at = 2 + seed index; so the best-so-far is 10 before drop_at and `best` from
// it on.
RunRecord HandRecord(const StudyLayout& l, long run_id, double best, long evaluations = kHandEvaluations) {
  const RunKey& k = l.plan.at(static_cast<std::size_t>(run_id));
  const long drop_at = 2 + (run_id % 5);
  RunRecord r;
  r.run_id = run_id;
  r.problem = l.problems[static_cast<std::size_t>(k.problem)].label;
  r.optimizer = l.optimizers[static_cast<std::size_t>(k.optimizer)].label;
  r.seed = k.seed;
  r.budget = k.budget;
  r.population = k.population;
  r.status = "finished";
  r.message = "hand-made";
  r.best_cost = best;
  r.evaluations = evaluations;
  r.iterations = 5;
  r.wall_time_s = 0.5;
  r.termination = "budget_exhausted";
  r.best_status = "ok";
  r.parameter_names = l.problems[static_cast<std::size_t>(k.problem)].parameter_names;
  r.best_x = {best, -best};
  r.best_metrics = {{"tracking", best}};
  double running = kInf;
  for (long i = 1; i <= evaluations; ++i) {
    const double cost = i == 1 ? kFirstCost : i == drop_at ? best : kWorseCost;
    running = std::min(running, cost);
    const double xi = static_cast<double>(i);
    r.trace.push_back({cost, "ok", running, 1e-3, cost == best ? std::vector<double>{best, -best}
                                                               : std::vector<double>{xi, -xi}});
  }
  return r;
}

std::unique_ptr<StudyStore> HandStore(const fs::path& dir) {
  const PreparedStudy st = Prepare(kHandSpec);
  const StudyLayout layout = LayoutOf(st);
  auto store = StudyStore::OpenForWriting(dir, layout);
  for (int p = 0; p < 2; ++p)
    for (int o = 0; o < 3; ++o)
      for (int s = 0; s < 5; ++s) {
        const long id = 15 * p + 5 * o + s;
        const RunKey& k = layout.plan.at(static_cast<std::size_t>(id));
        EXPECT_EQ(k.problem, p);
        EXPECT_EQ(k.optimizer, o);
        EXPECT_EQ(k.seed, static_cast<std::uint64_t>(s + 1));
        const double best = kHandBest[p][o][s];
        if (best == kNotRun) continue;
        if (best == kFailed) {
          RunRecord f;
          f.run_id = id;
          f.problem = layout.problems[static_cast<std::size_t>(p)].label;
          f.optimizer = layout.optimizers[static_cast<std::size_t>(o)].label;
          f.seed = k.seed;
          f.budget = k.budget;
          f.population = k.population;
          f.status = "failed";
          f.message = "hand-made failure";
          store->WriteRun(f);
          continue;
        }
        // Run 4 (sphere-2, rcga, seed 5) stopped after 8 of its 10 evaluations (e.g. converged).
        store->WriteRun(HandRecord(layout, id, best, id == 4 ? 8 : kHandEvaluations));
      }
  return store;
}

const OptimizerResult& Opt(const ProblemReport& p, const std::string& name) {
  for (const auto& o : p.optimizers)
    if (o.optimizer == name) return o;
  throw std::runtime_error("no optimizer " + name);
}

TEST(BuildReport, HandMadeRuns) {
  TempDir tmp;
  const auto store = HandStore(tmp / "s");
  const StudyReport rep = BuildReport(*store, 0.05);
  EXPECT_EQ(rep.name, "hand");
  EXPECT_EQ(rep.spec_sha256, store->layout().spec_sha256);
  EXPECT_EQ(rep.total, 30);
  EXPECT_EQ(rep.finished, 25);  // 5 + 5 + 4 + 5 + 5 + 1: the failed and unrun ones do not count
  EXPECT_FALSE(rep.complete);
  ASSERT_EQ(rep.problems.size(), 2u);
  const ProblemReport& p0 = rep.problems[0];
  const ProblemReport& p1 = rep.problems[1];
  EXPECT_EQ(p0.problem, "sphere-2");
  EXPECT_EQ(p1.problem, "rastrigin-2");
  ASSERT_EQ(p0.optimizers.size(), 3u);
  EXPECT_EQ(p0.optimizers[0].optimizer, "rcga");
  EXPECT_EQ(p0.optimizers[1].optimizer, "pso");
  EXPECT_EQ(p0.optimizers[2].optimizer, "pso-6");

  // Summaries (numpy linear quantiles, h = (n - 1) p on the sorted sample).
  struct Expected {
    int problem;
    std::string optimizer;
    int n;
    double median, q1, q3, mean, min, max;
    std::optional<double> sd;
  };
  const std::vector<Expected> summaries = {
      // [0.5 1.5 2.5 3.5 4.5]: h = 1, 2, 3; sd^2 = (4 + 1 + 0 + 1 + 4) / 4
      {0, "rcga", 5, 2.5, 1.5, 3.5, 2.5, 0.5, 4.5, std::sqrt(10.0 / 4.0)},
      // [0.2 0.9 1.5 6 7]: mean 15.6 / 5 = 3.12; squares of deviations 8.5264 4.9284 2.6244 8.2944 15.0544
      {0, "pso", 5, 1.5, 0.9, 6.0, 3.12, 0.2, 7.0, std::sqrt(39.428 / 4.0)},
      // [3 4 5 8] (seed 5 failed): median h = 1.5 -> 4.5; q1 h = 0.75 -> 3.75; q3 h = 2.25 -> 5 + 0.25 * 3
      {0, "pso-6", 4, 4.5, 3.75, 5.75, 5.0, 3.0, 8.0, std::sqrt(14.0 / 3.0)},
      {1, "rcga", 5, 6.0, 4.0, 8.0, 29.0 / 5.0, 2.0, 9.0, std::nullopt},
      {1, "pso", 5, 5.0, 3.0, 7.0, 25.5 / 5.0, 1.0, 9.5, std::nullopt},
      // one run: everything is that run, no standard deviation
      {1, "pso-6", 1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, std::nullopt},
  };
  for (const Expected& e : summaries) {
    const stats::Summary& s = Opt(rep.problems[static_cast<std::size_t>(e.problem)], e.optimizer).best_cost;
    const std::string what = std::to_string(e.problem) + "/" + e.optimizer;
    EXPECT_EQ(s.n, e.n) << what;
    ASSERT_TRUE(s.median && s.q1 && s.q3 && s.mean && s.min && s.max) << what;
    ExpectRel(*s.median, e.median, 1e-12, what + " median");
    ExpectRel(*s.q1, e.q1, 1e-12, what + " q1");
    ExpectRel(*s.q3, e.q3, 1e-12, what + " q3");
    ExpectRel(*s.mean, e.mean, 1e-12, what + " mean");
    EXPECT_EQ(*s.min, e.min) << what;
    EXPECT_EQ(*s.max, e.max) << what;
    if (e.problem == 0) {
      ASSERT_TRUE(s.sd) << what;
      ExpectRel(*s.sd, *e.sd, 1e-12, what + " sd");
    }
  }
  EXPECT_FALSE(Opt(p1, "pso-6").best_cost.sd) << "sd of one run is undefined";

  // Pairwise: u counts the pairs with a_i > b_j (ties 1/2), A12 = 1 - u / (n_a n_b).
  struct Pair {
    int problem;
    std::string a, b;
    double u, a12;
    std::string magnitude;
  };
  const std::vector<Pair> pairs = {
      // 0.5 > {0.2}; 1.5 > {0.2, 0.9} and = 1.5; 2.5, 3.5, 4.5 > {0.2, 0.9, 1.5}: 1 + 2.5 + 3 + 3 + 3
      {0, "rcga", "pso", 12.5, 0.5, "negligible"},
      // 3.5 > {3}; 4.5 > {3, 4}
      {0, "rcga", "pso-6", 3.0, 1.0 - 3.0 / 20.0, "large"},
      // 6 > {3, 4, 5}; 7 > {3, 4, 5}
      {0, "pso", "pso-6", 6.0, 1.0 - 6.0 / 20.0, "medium"},
      // 2 > {1}; 4 > {1, 3}; 6 > {1, 3, 5}; 8 > {1, 3, 5, 7}; 9 > {1, 3, 5, 7}
      {1, "rcga", "pso", 14.0, 1.0 - 14.0 / 25.0, "small"},
  };
  for (int p = 0; p < 2; ++p) ASSERT_EQ(rep.problems[static_cast<std::size_t>(p)].pairwise.size(), 3u);
  // rastrigin-2's pso-6 has one run: against it no test and no effect size (U = 0 and A12 = 0 "large" would
  // only say that its one value is below the other side's five), and the report says why once.
  for (std::size_t i : {1u, 2u}) {
    const PairwiseResult& w = p1.pairwise[i];
    EXPECT_EQ(w.b, "pso-6");
    EXPECT_FALSE(w.p_value || w.p_holm || w.a12) << w.a;
    EXPECT_TRUE(w.magnitude.empty()) << w.a;
  }
  EXPECT_EQ(p1.note, "no test or effect size with fewer than 2 finished runs on a side (pso-6 has); "
                     "no Kruskal-Wallis test");
  EXPECT_TRUE(p0.note.empty());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const Pair& e = pairs[i];
    const PairwiseResult& w = rep.problems[static_cast<std::size_t>(e.problem)].pairwise[i % 3];
    const std::string what = std::to_string(e.problem) + " " + e.a + " vs " + e.b;
    EXPECT_EQ(w.a, e.a) << what;
    EXPECT_EQ(w.b, e.b) << what;
    EXPECT_EQ(w.u, e.u) << what;
    ASSERT_TRUE(w.a12 && w.p_value && w.p_holm) << what;
    ExpectRel(*w.a12, e.a12, 1e-12, what + " a12");
    EXPECT_EQ(w.magnitude, e.magnitude) << what;
    EXPECT_GE(*w.p_value, 0.0);
    EXPECT_LE(*w.p_value, 1.0);
  }
  {
    std::vector<double> p;
    for (const auto& w : p0.pairwise) p.push_back(*w.p_value);
    const std::vector<double> holm = HolmByHand(p);
    for (std::size_t i = 0; i < 3; ++i) ExpectRel(*p0.pairwise[i].p_holm, holm[i], 1e-12, "sphere-2 holm");
    // One test on rastrigin-2: Holm leaves its p-value as it is.
    EXPECT_EQ(*p1.pairwise[0].p_holm, *p1.pairwise[0].p_value);
  }
  // With n = 5 and 5 and no ties, the exact p-value of u = 14 (rastrigin-2 rcga vs pso) is 2 P(U >= 14): the
  // null counts of U = 0..11 are the coefficients of the Gaussian binomial [10 choose 5]_q,
  // 1 1 2 3 5 7 9 11 14 16 18 19 (sum 106), and P(U >= 14) = P(U <= 11) = 106 / 252 by symmetry.
  EXPECT_TRUE(p1.pairwise[0].exact);
  ExpectRel(*p1.pairwise[0].p_value, 2.0 * 106.0 / 252.0, 1e-10, "exact p of U = 14, 5 vs 5");

  // Kruskal-Wallis (3 optimizers), by hand. sphere-2: pooled ranks give rank sums 30.5, 33.5, 41 for n = 5, 5, 4
  // (N = 14; one tie of two at 1.5): H = (12 / (14 * 15) * (30.5^2 / 5 + 33.5^2 / 5 + 41^2 / 4) - 3 * 15) /
  // (1 - 6 / (14^3 - 14)); p = exp(-H / 2) (chi-square, 2 degrees of freedom).
  ASSERT_TRUE(p0.kruskal && p0.kruskal->h && p0.kruskal->p_value);
  const double h0 = (12.0 / 210.0 * (30.5 * 30.5 / 5 + 33.5 * 33.5 / 5 + 41.0 * 41.0 / 4) - 45.0) / (1.0 - 6.0 / 2730.0);
  ExpectRel(*p0.kruskal->h, h0, 1e-12, "kruskal h sphere-2");
  ExpectRel(*p0.kruskal->p_value, std::exp(-h0 / 2.0), 1e-10, "kruskal p sphere-2");
  // rastrigin-2: pso-6's one run is no sample to rank.
  EXPECT_FALSE(p1.kruskal);

  // Targets of sphere-2: the spec's [1, 3]. Every run's best-so-far is 10 before evaluation 2 + s and its best
  // from there on; ERT = sum over runs of (first hit, else 10) / successes.
  EXPECT_FALSE(p0.default_targets);
  EXPECT_EQ(p0.targets, (std::vector<double>{1.0, 3.0}));
  struct Target {
    std::string optimizer;
    double target;
    long runs, successes;
    std::optional<double> ert;
  };
  const std::vector<Target> targets = {
      // 0.5 at evaluation 2; the others never: 10, 10, 10 and 8 (run 4 stopped at 8) evaluations
      {"rcga", 1.0, 5, 1, (2.0 + 3 * 10.0 + 8.0) / 1},
      {"rcga", 3.0, 5, 3, (2.0 + 3.0 + 4.0 + 10.0 + 8.0) / 3},  // 0.5, 1.5, 2.5 at 2, 3, 4
      {"pso", 1.0, 5, 2, (2.0 + 3.0 + 3 * 10.0) / 2},          // 0.2, 0.9 at 2, 3
      {"pso", 3.0, 5, 3, (2.0 + 3.0 + 4.0 + 2 * 10.0) / 3},    // 0.2, 0.9, 1.5
      {"pso-6", 1.0, 4, 0, std::nullopt},                      // nothing below 3
      {"pso-6", 3.0, 4, 1, (2.0 + 3 * 10.0) / 1},              // 3.0 <= 3 at evaluation 2
  };
  for (const Target& e : targets) {
    const OptimizerResult& o = Opt(p0, e.optimizer);
    ASSERT_EQ(o.targets.size(), 2u);
    const TargetResult& t = o.targets[e.target == 1.0 ? 0 : 1];
    const std::string what = e.optimizer + " target " + std::to_string(e.target);
    EXPECT_EQ(t.target, e.target) << what;
    EXPECT_EQ(t.runs, e.runs) << what;
    EXPECT_EQ(t.successes, e.successes) << what;
    ExpectRel(t.success_rate, static_cast<double>(e.successes) / static_cast<double>(e.runs), 1e-15, what);
    ASSERT_EQ(t.ert.has_value(), e.ert.has_value()) << what;
    if (e.ert) ExpectRel(*t.ert, *e.ert, 1e-12, what + " ert");
  }
  // rastrigin-2: every 10th of the 51 default targets, log-uniform from the best (0.1) to the median first cost
  // (10): 0.1 * 100^(k / 5), k = 0..5.
  EXPECT_TRUE(p1.default_targets);
  ASSERT_EQ(p1.targets.size(), 6u);
  for (int k = 0; k < 6; ++k)
    ExpectRel(p1.targets[static_cast<std::size_t>(k)], 0.1 * std::pow(100.0, k / 5.0), 1e-12, "default target");
  // The largest (10) is reached at evaluation 1 by every run; the smallest (0.1) only by pso-6's run, at 2.
  for (const auto& o : p1.optimizers) {
    EXPECT_EQ(o.targets.back().success_rate, 1.0) << o.optimizer;
    ASSERT_TRUE(o.targets.back().ert);
    EXPECT_EQ(*o.targets.back().ert, 1.0) << o.optimizer;
  }
  EXPECT_FALSE(Opt(p1, "rcga").targets.front().ert);
  EXPECT_EQ(Opt(p1, "rcga").targets.front().successes, 0);
  ASSERT_TRUE(Opt(p1, "pso-6").targets.front().ert);
  EXPECT_EQ(*Opt(p1, "pso-6").targets.front().ert, 2.0);

  // Across problems: ranks of the medians. sphere-2: rcga 2.5, pso 1.5, pso-6 4.5 -> 2, 1, 3;
  // rastrigin-2: rcga 6, pso 5, pso-6 0.1 -> 3, 2, 1. Mean ranks 2.5, 1.5, 2.
  const AcrossReport& ac = rep.across;
  ASSERT_TRUE(ac.available);
  EXPECT_EQ(ac.problems, (std::vector<std::string>{"sphere-2", "rastrigin-2"}));
  EXPECT_EQ(ac.optimizers, (std::vector<std::string>{"rcga", "pso", "pso-6"}));
  EXPECT_EQ(ac.ranks.at("rcga"), (std::vector<double>{2, 3}));
  EXPECT_EQ(ac.ranks.at("pso"), (std::vector<double>{1, 2}));
  EXPECT_EQ(ac.ranks.at("pso-6"), (std::vector<double>{3, 1}));
  EXPECT_EQ(ac.mean_ranks.at("rcga"), 2.5);
  EXPECT_EQ(ac.mean_ranks.at("pso"), 1.5);
  EXPECT_EQ(ac.mean_ranks.at("pso-6"), 2.0);
  // Friedman: rank sums 5, 3, 4 over n = 2 blocks, k = 3: 12 / (2 * 3 * 4) * (25 + 9 + 16) - 3 * 2 * 4 = 1.
  ASSERT_TRUE(ac.friedman && ac.friedman->chi2 && ac.friedman->p_value);
  ExpectRel(*ac.friedman->chi2, 1.0, 1e-12, "friedman chi2");
  ExpectRel(*ac.friedman->p_value, std::exp(-0.5), 1e-10, "friedman p");
  // Wilcoxon on the medians. rcga - pso: differences 1, 1 (tied): W = 0, normal approximation with the tie
  // correction: var = 2 * 3 * 5 / 24 - (2^3 - 2) / 48 = 1.125, z = -1.5 / sqrt(1.125) = -sqrt(2), p = erfc(1).
  // rcga - pso-6: -2, 5.9 -> W+ = 2, W- = 1, W = 1, exact: P(W <= 1) = 2 / 4, two-sided 1. pso - pso-6 alike.
  ASSERT_EQ(ac.pairwise.size(), 3u);
  const std::vector<std::pair<std::string, std::string>> names = {{"rcga", "pso"}, {"rcga", "pso-6"}, {"pso", "pso-6"}};
  const std::vector<double> w = {0.0, 1.0, 1.0}, p = {std::erfc(1.0), 1.0, 1.0};
  const std::vector<double> holm = {3.0 * std::erfc(1.0), 1.0, 1.0};  // 3 p_(1), max(., 2 * 1), max(., 1)
  for (std::size_t i = 0; i < 3; ++i) {
    const AcrossPairwise& x = ac.pairwise[i];
    EXPECT_EQ(x.a, names[i].first);
    EXPECT_EQ(x.b, names[i].second);
    EXPECT_EQ(x.n, 2);
    ASSERT_TRUE(x.w && x.p_value && x.p_holm) << i;
    EXPECT_EQ(*x.w, w[i]) << i;
    ExpectRel(*x.p_value, p[i], 1e-10, "wilcoxon p " + std::to_string(i));
    ExpectRel(*x.p_holm, holm[i], 1e-10, "wilcoxon p_holm " + std::to_string(i));
  }
  EXPECT_FALSE(ac.pairwise[0].exact);
  EXPECT_TRUE(ac.pairwise[1].exact);

  // The JSON names (docs: problems[].optimizers[]..., across...), undefined values null.
  const json j = json::parse(ReportJson(rep));
  EXPECT_EQ(j.at("study"), "hand");
  ASSERT_EQ(j.at("problems").size(), 2u);
  EXPECT_EQ(j["problems"][0].at("problem"), "sphere-2");
  for (const json& jp : j["problems"]) {
    ASSERT_EQ(jp.at("optimizers").size(), 3u);
    for (const json& jo : jp["optimizers"])
      for (const char* key : {"optimizer", "n", "median", "q1", "q3", "mean", "sd", "min", "max"})
        EXPECT_TRUE(jo.contains(key)) << key;
    ASSERT_EQ(jp.at("pairwise").size(), 3u);
    for (const json& jw : jp["pairwise"])
      for (const char* key : {"a", "b", "u", "p_value", "p_holm", "a12", "magnitude"}) EXPECT_TRUE(jw.contains(key)) << key;
    EXPECT_TRUE(jp.contains("note"));
  }
  EXPECT_TRUE(j["problems"][0].at("kruskal").contains("h"));
  EXPECT_TRUE(j["problems"][0].at("kruskal").contains("p_value"));
  EXPECT_TRUE(j["problems"][0].at("note").is_null());
  EXPECT_TRUE(j["problems"][1].at("kruskal").is_null());
  EXPECT_EQ(j["problems"][1].at("note"), p1.note);
  for (const char* key : {"u", "p_value", "p_holm", "a12", "magnitude"})
    EXPECT_TRUE(j["problems"][1]["pairwise"][2].at(key).is_null()) << key;
  const json& j0 = j["problems"][0]["optimizers"][2];
  EXPECT_EQ(j0.at("optimizer"), "pso-6");
  EXPECT_EQ(j0.at("n"), 4);
  EXPECT_EQ(j0.at("median").get<double>(), 4.5);
  EXPECT_EQ(j0.at("q1").get<double>(), 3.75);
  EXPECT_EQ(j0.at("q3").get<double>(), 5.75);
  EXPECT_EQ(j0.at("min").get<double>(), 3.0);
  EXPECT_EQ(j0.at("max").get<double>(), 8.0);
  EXPECT_TRUE(j["problems"][1]["optimizers"][2].at("sd").is_null()) << "sd of one run is null";
  EXPECT_EQ(j["problems"][1]["optimizers"][2].at("n"), 1);
  EXPECT_EQ(j["problems"][0]["pairwise"][0].at("u").get<double>(), 12.5);
  EXPECT_EQ(j["problems"][0]["pairwise"][0].at("a"), "rcga");
  EXPECT_EQ(j["problems"][0]["pairwise"][0].at("b"), "pso");
  EXPECT_EQ(j["problems"][0]["pairwise"][1].at("magnitude"), "large");
  ExpectRel(j["problems"][0]["kruskal"]["h"].get<double>(), h0, 1e-12, "json kruskal");
  EXPECT_TRUE(j["problems"][0]["optimizers"][2]["targets"][0].at("ert").is_null()) << "ERT without a success";
  const json& ja = j.at("across");
  EXPECT_EQ(ja.at("mean_ranks").at("rcga").get<double>(), 2.5);
  EXPECT_EQ(ja.at("mean_ranks").at("pso").get<double>(), 1.5);
  EXPECT_EQ(ja.at("mean_ranks").at("pso-6").get<double>(), 2.0);
  ExpectRel(ja.at("friedman").at("chi2").get<double>(), 1.0, 1e-12, "json friedman");
  EXPECT_TRUE(ja.at("friedman").contains("p_value"));
  ASSERT_EQ(ja.at("pairwise").size(), 3u);
  for (const json& jw : ja["pairwise"])
    for (const char* key : {"a", "b", "w", "p_value", "p_holm"}) EXPECT_TRUE(jw.contains(key)) << key;
  EXPECT_EQ(ja["pairwise"][0].at("w").get<double>(), 0.0);
  // The text: the note once for rastrigin-2, dashes in its pso-6 rows, a max column, headed across rows.
  const std::string text = ReportText(rep);
  EXPECT_NE(text.find("(" + p1.note + ")\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("no test or effect size"), text.rfind("no test or effect size")) << "said once";
  EXPECT_NE(text.find(" min          max\n"), std::string::npos) << text;
  EXPECT_NE(text.find("optimizer          mean rank\n"), std::string::npos) << text;

  EXPECT_THROW(BuildReport(*store, 0.0), InvalidInput);
  EXPECT_THROW(BuildReport(*store, 1.0), InvalidInput);
}

TEST(BuildReport, UndefinedValuesAreNull) {
  // One problem, two optimizers, one finished run of one of them: no pairwise test, no across comparison.
  TempDir tmp;
  const PreparedStudy st = Prepare(R"({"name": "thin", "problems": ["sphere-2"], "optimizers": ["rcga", "pso"],
                                       "seeds": [1, 2], "budget": 10})");
  const StudyLayout layout = LayoutOf(st);
  auto store = StudyStore::OpenForWriting(tmp / "s", layout);
  store->WriteRun(HandRecord(layout, 0, 0.5));
  const StudyReport rep = BuildReport(*store, 0.05);
  EXPECT_EQ(rep.finished, 1);
  EXPECT_FALSE(rep.across.available);
  ASSERT_EQ(rep.problems[0].pairwise.size(), 1u);
  EXPECT_FALSE(rep.problems[0].pairwise[0].p_value);
  EXPECT_FALSE(rep.problems[0].kruskal) << "fewer than 3 optimizers";
  const json j = json::parse(ReportJson(rep));
  const json& o0 = j["problems"][0]["optimizers"][0];
  EXPECT_EQ(o0.at("n"), 1);
  EXPECT_TRUE(o0.at("sd").is_null());
  const json& o1 = j["problems"][0]["optimizers"][1];
  EXPECT_EQ(o1.at("n"), 0);
  for (const char* key : {"median", "q1", "q3", "mean", "sd", "min", "max"}) EXPECT_TRUE(o1.at(key).is_null()) << key;
  const json& w = j["problems"][0]["pairwise"][0];
  for (const char* key : {"u", "p_value", "p_holm", "a12", "magnitude"}) EXPECT_TRUE(w.at(key).is_null()) << key;
  EXPECT_TRUE(j["problems"][0].at("kruskal").is_null());
  EXPECT_TRUE(j.at("across").is_null());
}

RunRecord TraceRecord(const std::vector<double>& costs, const std::string& status = "finished") {
  RunRecord r;
  r.status = status;
  double running = kInf;
  for (double c : costs) {
    running = std::min(running, c);
    r.trace.push_back({c, "ok", running, 0.0, {}});
  }
  r.evaluations = static_cast<long>(costs.size());
  if (!costs.empty()) r.best_cost = running;
  return r;
}

TEST(DefaultTargets, LogUniformLinearAndDegenerate) {
  // First costs 8, 4, 2 (median 4); best of all 0.25; the failed run's lower cost does not count.
  const std::vector<RunRecord> runs = {TraceRecord({8, 1, 0.5}), TraceRecord({4, 4, 0.25}), TraceRecord({2, 3}),
                                       TraceRecord({1e-9, 1e-9}, "failed")};
  const std::vector<double> t = DefaultTargets(runs);
  ASSERT_EQ(t.size(), 51u);
  EXPECT_EQ(t.front(), 0.25);
  EXPECT_EQ(t.back(), 4.0);
  const double ratio = std::pow(16.0, 1.0 / 50.0);  // (4 / 0.25)^(1/50)
  for (std::size_t i = 1; i < t.size(); ++i) ExpectRel(t[i] / t[i - 1], ratio, 1e-12, "ratio " + std::to_string(i));

  // A best of 0: linear from 0 to the median first cost (of 8, 6, 2: 6).
  const std::vector<double> lin = DefaultTargets({TraceRecord({8, 0}), TraceRecord({6, 1}), TraceRecord({2, 2})});
  ASSERT_EQ(lin.size(), 51u);
  EXPECT_EQ(lin.front(), 0.0);
  EXPECT_EQ(lin.back(), 6.0);
  for (std::size_t i = 0; i < lin.size(); ++i)
    EXPECT_NEAR(lin[i], 6.0 * static_cast<double>(i) / 50.0, 1e-12) << i;
  // A negative best: linear too.
  const std::vector<double> neg = DefaultTargets({TraceRecord({3, -2}), TraceRecord({3})});
  ASSERT_EQ(neg.size(), 51u);
  EXPECT_EQ(neg.front(), -2.0);
  EXPECT_EQ(neg.back(), 3.0);
  EXPECT_NEAR(neg[10], -2.0 + 5.0 * 10.0 / 50.0, 1e-12);
  // Both ends the same: one target. No finished run: none.
  EXPECT_EQ(DefaultTargets({TraceRecord({3, 3}), TraceRecord({3})}), (std::vector<double>{3.0}));
  EXPECT_TRUE(DefaultTargets({TraceRecord({1, 2}, "failed")}).empty());
  EXPECT_TRUE(DefaultTargets({}).empty());
}

// ---------------------------------------------------------------------------------------------------------------
// 9. Exports

std::vector<std::vector<std::string>> ReadCsv(const fs::path& file, const std::string& header) {
  const std::vector<std::string> lines = Lines(ReadAll(file));
  EXPECT_FALSE(lines.empty()) << file;
  if (lines.empty()) return {};
  EXPECT_EQ(lines.front(), header) << file;
  const std::size_t columns = SplitCsv(header).size();
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    rows.push_back(SplitCsv(lines[i]));
    EXPECT_EQ(rows.back().size(), columns) << file << " line " << i + 1 << ": " << lines[i];
    rows.back().resize(columns);  // so that a malformed row fails the test instead of crashing it
  }
  return rows;
}

TEST(ExportCsv, HandMadeRuns) {
  TempDir tmp;
  const auto store = HandStore(tmp / "s");
  const fs::path out = tmp / "csv";
  const std::vector<std::string> written = ExportCsv(*store, out);
  EXPECT_EQ(written.size(), 4u);
  for (const char* f : {"runs.csv", "evaluations.csv", "convergence.csv", "ecdf.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
    EXPECT_NE(std::find(written.begin(), written.end(), (out / f).string()), written.end()) << f;
  }

  const auto runs =
      ReadCsv(out / "runs.csv",
              "run_id,problem,optimizer,seed,budget,population,status,message,best_cost,evaluations,"
              "iterations,wall_time_s,termination,best_status,best_parameters,cost_unit");
  EXPECT_EQ(runs.size(), 26u) << "every stored run, the failed one included";
  long failed_rows = 0;
  for (const auto& r : runs) failed_rows += r[6] == "failed" ? 1 : 0;
  EXPECT_EQ(failed_rows, 1);
  ASSERT_FALSE(runs.empty());
  EXPECT_EQ(runs[0][0], "0");
  EXPECT_EQ(runs[0][1], "sphere-2");
  EXPECT_EQ(runs[0][2], "rcga");
  EXPECT_EQ(std::stod(runs[0][8]), 0.5);
  EXPECT_EQ(json::parse(runs[0][14]).size(), 2u) << "best_parameters: a JSON object of the two parameters";

  const auto evals = ReadCsv(out / "evaluations.csv",
                             "run_id,problem,optimizer,seed,index,cost,status,best_cost,seconds,parameters");
  EXPECT_EQ(evals.size(), 24u * 10u + 8u) << "one row per evaluation of every finished run";
  std::map<long, long> per_run;
  for (const auto& r : evals) {
    const long id = std::stol(r[0]);
    EXPECT_EQ(std::stol(r[4]), per_run[id]) << "index counts from 0 within a run";
    ++per_run[id];
    const json point = json::parse(r[9]);  // by parameter name, in decision-vector order
    ASSERT_EQ(point.size(), 2u) << r[9];
    EXPECT_TRUE(point.contains("x0") && point.contains("x1")) << r[9];
  }
  EXPECT_EQ(per_run.size(), 25u);
  EXPECT_EQ(per_run[4], 8);
  EXPECT_EQ(per_run[0], 10);
  // Run 1 (sphere-2, rcga, seed 2): 10, 20, 1.5 (at evaluation 3), 20, ...
  ASSERT_GE(evals.size(), 13u);
  EXPECT_EQ(evals[10][0], "1");
  EXPECT_EQ(std::stod(evals[10][5]), 10.0);
  EXPECT_EQ(std::stod(evals[12][5]), 1.5);
  EXPECT_EQ(std::stod(evals[12][7]), 1.5);
  EXPECT_EQ(std::stod(evals[11][7]), 10.0);

  // Convergence: the median of the best-so-far at the last grid point is the median of the best costs.
  const auto conv =
      ReadCsv(out / "convergence.csv", "problem,optimizer,evaluations,runs,median,q1,q3,cost_unit");
  std::map<std::string, std::vector<std::vector<std::string>>> by;
  for (const auto& r : conv) by[r[0] + "/" + r[1]].push_back(r);
  const std::map<std::string, std::pair<double, long>> last_median = {
      {"sphere-2/rcga", {2.5, 5}},     {"sphere-2/pso", {1.5, 5}},     {"sphere-2/pso-6", {4.5, 4}},
      {"rastrigin-2/rcga", {6.0, 5}}, {"rastrigin-2/pso", {5.0, 5}}, {"rastrigin-2/pso-6", {0.1, 1}}};
  EXPECT_EQ(by.size(), 6u);
  for (const auto& [key, expected] : last_median) {
    ASSERT_TRUE(by.count(key)) << key;
    const auto& rows = by[key];
    EXPECT_EQ(rows.back()[2], "10") << key;
    EXPECT_EQ(std::stod(rows.back()[4]), expected.first) << key;
    EXPECT_EQ(std::stol(rows.back()[3]), expected.second) << key;
    EXPECT_EQ(rows.front()[2], "1") << key;
    EXPECT_EQ(std::stod(rows.front()[4]), kFirstCost) << key << ": every run starts at 10";
    for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_LT(std::stol(rows[i - 1][2]), std::stol(rows[i][2])) << key;
  }
  // sphere-2 / pso-6 after 3 evaluations: best-so-far 3, 4 (drop at 2, 3), 10, 10 -> median 7, q1 h = 0.75 -> 3.75.
  for (const auto& r : by["sphere-2/pso-6"])
    if (r[2] == "3") {
      EXPECT_EQ(std::stod(r[4]), 7.0);
      EXPECT_EQ(std::stod(r[5]), 3.75);
      EXPECT_EQ(std::stod(r[6]), 10.0);
    }

  // ECDF: non-decreasing in evaluations; at the budget the fraction of (run, target) pairs reached, by hand.
  const auto ecdf = ReadCsv(out / "ecdf.csv", "problem,optimizer,evaluations,targets,runs,fraction");
  std::map<std::string, std::vector<std::vector<std::string>>> eby;
  for (const auto& r : ecdf) eby[r[0] + "/" + r[1]].push_back(r);
  EXPECT_EQ(eby.size(), 6u);
  for (const auto& [key, rows] : eby) {
    for (std::size_t i = 1; i < rows.size(); ++i) {
      EXPECT_LT(std::stol(rows[i - 1][2]), std::stol(rows[i][2])) << key;
      EXPECT_LE(std::stod(rows[i - 1][5]), std::stod(rows[i][5])) << key;
    }
    EXPECT_EQ(rows.back()[2], "10") << key;
    EXPECT_EQ(rows.front()[2], "1") << key;
  }
  // sphere-2, targets [1, 3]: rcga bests 0.5 1.5 2.5 3.5 4.5 reach 1 + 3 of 10 pairs; pso 0.2 0.9 1.5 6 7 reach
  // 2 + 3 of 10; pso-6 3 4 5 8 reach 0 + 1 of 8.
  const std::map<std::string, std::pair<double, std::string>> at_budget = {
      {"sphere-2/rcga", {0.4, "2"}}, {"sphere-2/pso", {0.5, "2"}}, {"sphere-2/pso-6", {0.125, "2"}}};
  for (const auto& [key, expected] : at_budget) {
    EXPECT_EQ(std::stod(eby[key].back()[5]), expected.first) << key;
    EXPECT_EQ(eby[key].back()[3], expected.second) << key;
    EXPECT_EQ(std::stod(eby[key].front()[5]), 0.0) << key << ": 10 reaches neither target";
  }
  // rastrigin-2, the 51 default targets 0.1 * 100^(i / 50): after one evaluation (best-so-far 10 = the largest
  // target) every run reaches exactly 1 of 51.
  for (const char* o : {"rcga", "pso", "pso-6"}) {
    const auto& rows = eby[std::string("rastrigin-2/") + o];
    EXPECT_EQ(rows.front()[3], "51");
    ExpectRel(std::stod(rows.front()[5]), 1.0 / 51.0, 1e-12, o);
  }
  // pso-6's single run reaches the smallest target 0.1 too: all 51 at the budget.
  EXPECT_EQ(std::stod(eby["rastrigin-2/pso-6"].back()[5]), 1.0);
  // rcga's bests 2, 4, 6, 8, 9 reach the targets t_i >= b, i >= 25 log10(10 b): i >= 32.53, 40.05, 44.45, 47.57,
  // 48.86, i.e. 18, 10, 6, 3, 2 of 51.
  ExpectRel(std::stod(eby["rastrigin-2/rcga"].back()[5]), (18.0 + 10 + 6 + 3 + 2) / (51.0 * 5), 1e-12, "rcga");
}

// The IOHprofiler layout of every optimizer folder and problem, checked against the run records.
void CheckIohExport(const StudyStore& store, const fs::path& out) {
  const std::vector<std::string> written = ExportIohProfiler(store, out);
  EXPECT_FALSE(written.empty());
  const StudyLayout& l = store.layout();
  std::map<std::pair<int, int>, std::vector<RunRecord>> by;
  for (RunRecord& r : store.LoadRuns(true)) {
    if (r.status != "finished") continue;
    const RunKey& k = l.plan.at(static_cast<std::size_t>(r.run_id));
    by[{k.problem, k.optimizer}].push_back(std::move(r));
  }
  std::size_t files = 0;
  for (std::size_t o = 0; o < l.optimizers.size(); ++o) {
    const fs::path folder = out / l.optimizers[o].label;  // the labels of these tests are file-name safe
    EXPECT_TRUE(fs::is_directory(folder)) << folder;
    for (std::size_t p = 0; p < l.problems.size(); ++p) {
      const int fid = static_cast<int>(p) + 1;
      const std::string name = l.problems[p].label;
      const fs::path meta_file = folder / ("IOHprofiler_f" + std::to_string(fid) + "_" + name + ".json");
      const auto it = by.find({static_cast<int>(p), static_cast<int>(o)});
      if (it == by.end()) {
        EXPECT_FALSE(fs::exists(meta_file)) << meta_file << ": no finished run, no file";
        continue;
      }
      const std::vector<RunRecord>& runs = it->second;
      ++files;
      ASSERT_TRUE(fs::is_regular_file(meta_file)) << meta_file;
      const json meta = json::parse(ReadAll(meta_file));
      for (const char* key : {"version", "suite", "function_id", "function_name", "maximization", "algorithm",
                              "attributes", "scenarios"})
        EXPECT_TRUE(meta.contains(key)) << meta_file << " lacks " << key;
      EXPECT_TRUE(meta.at("function_id").is_number_integer()) << meta_file;
      EXPECT_EQ(meta.at("function_id").get<int>(), fid);
      EXPECT_EQ(meta.at("function_name"), name);
      EXPECT_TRUE(meta.at("maximization").is_boolean());
      EXPECT_EQ(meta.at("maximization"), false);
      EXPECT_EQ(meta.at("algorithm").at("name"), l.optimizers[o].label);
      EXPECT_EQ(meta.at("attributes"), json::array({"evaluations", "raw_y"}));
      EXPECT_EQ(meta.at("run_attributes"), json::array({"seed"}));
      ASSERT_EQ(meta.at("scenarios").size(), 1u);
      const json& sc = meta["scenarios"][0];
      const int dim = l.problems[p].dimension;
      EXPECT_EQ(sc.at("dimension").get<int>(), dim);
      const std::string expected_path = "data_f" + std::to_string(fid) + "_" + name + "/IOHprofiler_f" +
                                        std::to_string(fid) + "_DIM" + std::to_string(dim) + ".dat";
      EXPECT_EQ(sc.at("path"), expected_path);
      const fs::path dat = folder / sc.at("path").get<std::string>();
      ASSERT_TRUE(fs::is_regular_file(dat)) << dat;
      const json& jruns = sc.at("runs");
      ASSERT_EQ(jruns.size(), runs.size()) << meta_file;

      // The .dat: blocks of rows, each after one "evaluations raw_y" header.
      std::vector<std::vector<std::pair<long, double>>> blocks;
      for (const std::string& line : Lines(ReadAll(dat))) {
        if (line == "evaluations raw_y") {
          blocks.emplace_back();
          continue;
        }
        ASSERT_FALSE(blocks.empty()) << dat << ": a row before the first header";
        std::istringstream in(line);
        long e = 0;
        std::string y;
        in >> e >> y;
        ASSERT_TRUE(static_cast<bool>(in)) << dat << ": " << line;
        blocks.back().emplace_back(e, std::stod(y));
      }
      ASSERT_EQ(blocks.size(), runs.size()) << dat << ": one header per run";
      for (std::size_t b = 0; b < blocks.size(); ++b) {
        const RunRecord& r = runs[b];
        const auto& rows = blocks[b];
        ASSERT_FALSE(rows.empty()) << dat << " block " << b;
        EXPECT_EQ(rows.front().first, 1) << dat << " block " << b;
        EXPECT_EQ(rows.back().first, r.evaluations) << "the last row is the run's last evaluation";
        double best = kInf;
        for (std::size_t i = 0; i < rows.size(); ++i) {
          if (i) {
            EXPECT_LT(rows[i - 1].first, rows[i].first) << dat << " block " << b;
          }
          const auto idx = static_cast<std::size_t>(rows[i].first - 1);
          ASSERT_LT(idx, r.trace.size());
          EXPECT_EQ(rows[i].second, r.trace[idx].cost) << "raw_y is that evaluation's cost";
          const bool improvement = rows[i].second < best;
          if (i + 1 < rows.size()) {
            EXPECT_TRUE(improvement) << dat << " block " << b << " row " << i;
          }
          best = std::min(best, rows[i].second);
        }
        // Every strict improvement of the trace is a row (computed from the trace, independently).
        std::vector<long> expected_rows;
        double running = kInf;
        for (std::size_t i = 0; i < r.trace.size(); ++i) {
          if (r.trace[i].cost < running || i + 1 == r.trace.size()) expected_rows.push_back(static_cast<long>(i) + 1);
          running = std::min(running, r.trace[i].cost);
        }
        std::vector<long> got_rows;
        for (const auto& row : rows) got_rows.push_back(row.first);
        EXPECT_EQ(got_rows, expected_rows) << dat << " block " << b;

        const json& jr = jruns[b];
        EXPECT_EQ(jr.at("evals").get<long>(), r.evaluations);
        EXPECT_EQ(jr.at("instance").get<int>(), 1);
        EXPECT_EQ(jr.at("seed").get<std::uint64_t>(), r.seed);
        double lowest = kInf;
        long first_lowest = 0;
        for (std::size_t i = 0; i < r.trace.size(); ++i)
          if (r.trace[i].cost < lowest) {
            lowest = r.trace[i].cost;
            first_lowest = static_cast<long>(i) + 1;
          }
        EXPECT_EQ(jr.at("best").at("evals").get<long>(), first_lowest);
        EXPECT_EQ(jr.at("best").at("y").get<double>(), lowest);
        ASSERT_TRUE(r.best_cost);
        EXPECT_EQ(jr.at("best").at("y").get<double>(), *r.best_cost);
        EXPECT_EQ(jr.at("best").at("x").size(), static_cast<std::size_t>(dim));
        EXPECT_EQ(jr.at("best").at("x").get<std::vector<double>>(), r.best_x);
      }
    }
  }
  EXPECT_EQ(files, by.size());
}

TEST(ExportIohProfiler, HandMadeRuns) {
  TempDir tmp;
  const auto store = HandStore(tmp / "s");
  CheckIohExport(*store, tmp / "ioh");
  // sphere-2 / pso-6: four finished runs (the failed one is left out); rastrigin-2 / pso-6: one.
  const json m = json::parse(ReadAll(tmp / "ioh/pso-6/IOHprofiler_f1_sphere-2.json"));
  EXPECT_EQ(m["scenarios"][0]["runs"].size(), 4u);
  const json m2 = json::parse(ReadAll(tmp / "ioh/pso-6/IOHprofiler_f2_rastrigin-2.json"));
  EXPECT_EQ(m2["scenarios"][0]["runs"].size(), 1u);
  EXPECT_EQ(m2["scenarios"][0]["runs"][0]["best"]["y"].get<double>(), 0.1);
  EXPECT_EQ(m2["scenarios"][0]["runs"][0]["best"]["evals"].get<long>(), 2);
  // A hand-made run's block: rows at evaluation 1 (10), at the drop (its best) and at the last (20).
  const std::vector<std::string> lines = Lines(ReadAll(tmp / "ioh/rcga/data_f1_sphere-2/IOHprofiler_f1_DIM2.dat"));
  ASSERT_GE(lines.size(), 4u);
  EXPECT_EQ(lines[0], "evaluations raw_y");
  EXPECT_EQ(lines[1], "1 10");
  EXPECT_EQ(lines[2], "2 0.5");
  EXPECT_EQ(lines[3], "10 20");
  ASSERT_EQ(lines.size(), 5u * 4u);
  // Run 4 stopped at 8 evaluations: rows 1 (10), 6 (its best 4.5) and 8 (its last).
  EXPECT_EQ(lines[16], "evaluations raw_y");
  EXPECT_EQ(lines[17], "1 10");
  EXPECT_EQ(lines[18], "6 4.5");
  EXPECT_EQ(lines[19], "8 20");
  const json m1 = json::parse(ReadAll(tmp / "ioh/rcga/IOHprofiler_f1_sphere-2.json"));
  EXPECT_EQ(m1["scenarios"][0]["runs"][4]["evals"].get<long>(), 8);
  EXPECT_EQ(m1["scenarios"][0]["runs"][4]["best"]["evals"].get<long>(), 6);
  EXPECT_EQ(m1["scenarios"][0]["runs"][4]["seed"].get<long>(), 5);
}

// ---------------------------------------------------------------------------------------------------------------
// 10. ParseShard

TEST(ParseShard, ValidAndInvalid) {
  const Shard a = ParseShard("0/1");
  EXPECT_EQ(a.index, 0);
  EXPECT_EQ(a.count, 1);
  const Shard b = ParseShard("2/3");
  EXPECT_EQ(b.index, 2);
  EXPECT_EQ(b.count, 3);
  EXPECT_TRUE(b.Contains(5));
  EXPECT_FALSE(b.Contains(4));
  EXPECT_EQ(ParseShard("99999/100000").count, 100000);
  for (const char* bad : {"3/2", "2/2", "0/0", "a/b", "1", "-1/2", "1/2/3", "", "/", "1/", "/2", " 1/2", "1/2 ",
                          "+1/2", "0/100001", "0/99999999999"})
    ExpectInvalid([&] { ParseShard(bad); }, {"shard", std::string("'") + bad + "'"}, std::string("shard ") + bad);
}

}  // namespace
}  // namespace qtune::study
