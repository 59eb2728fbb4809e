#include "qtune/study/store.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <system_error>
#include <tuple>

#include "qtune/core/error.h"
#include "text.h"

#ifndef QTUNE_VERSION
#define QTUNE_VERSION "unknown"
#endif

namespace qtune::study {
namespace {

using internal::DoublesJson;

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

constexpr int kSchemaVersion = 1;

constexpr const char* kSchema = R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE problems(problem_index INTEGER PRIMARY KEY, problem TEXT NOT NULL UNIQUE, name TEXT NOT NULL,
                      budget INTEGER NOT NULL, dimension INTEGER NOT NULL, parameter_names TEXT NOT NULL,
                      cost_unit TEXT NOT NULL DEFAULT '', definition TEXT NOT NULL DEFAULT '');
CREATE TABLE optimizers(optimizer_index INTEGER PRIMARY KEY, optimizer TEXT NOT NULL UNIQUE, name TEXT NOT NULL,
                        population INTEGER NOT NULL);
CREATE TABLE plan(run_id INTEGER PRIMARY KEY, problem TEXT NOT NULL, optimizer TEXT NOT NULL, seed INTEGER NOT NULL,
                  budget INTEGER NOT NULL, population INTEGER NOT NULL);
CREATE TABLE runs(run_id INTEGER PRIMARY KEY REFERENCES plan(run_id), problem TEXT NOT NULL, optimizer TEXT NOT NULL,
                  seed INTEGER NOT NULL, budget INTEGER NOT NULL, population INTEGER NOT NULL, status TEXT NOT NULL,
                  message TEXT NOT NULL, best_cost REAL, evaluations INTEGER NOT NULL, iterations INTEGER NOT NULL,
                  wall_time_s REAL NOT NULL, termination TEXT NOT NULL, best_status TEXT, best_parameters TEXT,
                  best_metrics TEXT);
CREATE TABLE evaluations(run_id INTEGER NOT NULL REFERENCES runs(run_id), idx INTEGER NOT NULL, cost REAL NOT NULL,
                         status TEXT NOT NULL, best_cost REAL NOT NULL, seconds REAL NOT NULL, x TEXT NOT NULL,
                         PRIMARY KEY(run_id, idx)) WITHOUT ROWID;
)sql";

// A prepared statement, finalized on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql, fs::path where) : db_(db), where_(std::move(where)) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK) Fail("preparing a query");
  }
  ~Statement() { sqlite3_finalize(s_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  [[noreturn]] void Fail(const char* doing) const {
    throw InvalidInput(fmt::format("{}: {} failed ({})", where_.string(), doing, sqlite3_errmsg(db_)));
  }
  void Bind(int i, long long v) { Check(sqlite3_bind_int64(s_, i, v)); }
  void Bind(int i, double v) { Check(sqlite3_bind_double(s_, i, v)); }
  void Bind(int i, const std::string& v) {
    Check(sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  void Bind(int i, std::optional<double> v) { v ? Bind(i, *v) : Check(sqlite3_bind_null(s_, i)); }
  void BindNull(int i) { Check(sqlite3_bind_null(s_, i)); }
  // true: a row is there.
  bool Step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    Fail("a query");
  }
  void Run() {
    Step();
    Reset();
  }
  void Reset() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  long long Int(int c) const { return sqlite3_column_int64(s_, c); }
  double Real(int c) const { return sqlite3_column_double(s_, c); }
  bool IsNull(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  std::optional<double> OptReal(int c) const { return IsNull(c) ? std::nullopt : std::optional<double>(Real(c)); }
  std::string Text(int c) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(s_, c));
    return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(s_, c))) : std::string();
  }

 private:
  void Check(int rc) const {
    if (rc != SQLITE_OK) Fail("binding a value");
  }
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
  fs::path where_;
};


std::vector<double> ParseDoubles(const std::string& text, const fs::path& where) {
  const json j = json::parse(text, nullptr, false);
  if (!j.is_array()) throw InvalidInput(fmt::format("{}: a stored vector is not a JSON array", where.string()));
  std::vector<double> v;
  v.reserve(j.size());
  for (const json& e : j) v.push_back(e.is_number() ? e.get<double>() : std::nan(""));
  return v;
}

std::string NamedJson(const std::vector<std::string>& names, const std::vector<double>& values) {
  ordered_json o = ordered_json::object();
  for (std::size_t i = 0; i < names.size() && i < values.size(); ++i)
    o[names[i]] = std::isfinite(values[i]) ? ordered_json(values[i]) : ordered_json(nullptr);
  return o.dump();
}

}  // namespace

StudyLayout LayoutOf(const PreparedStudy& study) {
  StudyLayout l;
  const StudySpec& spec = study.spec();
  l.name = spec.name;
  l.spec_text = spec.text;
  l.spec_sha256 = spec.sha256;
  l.qtune_version = QTUNE_VERSION;
  for (std::size_t i = 0; i < spec.problems.size(); ++i) {
    const opt::Problem& p = study.problem(static_cast<int>(i));
    l.problems.push_back({spec.problems[i].label, spec.problems[i].name,
                          study.budget_of_problem(static_cast<int>(i)), p.Dimension(), p.ParameterNames(),
                          p.CostUnit(), p.Definition()});
  }
  for (std::size_t i = 0; i < spec.optimizers.size(); ++i) {
    const OptimizerEntry& o = spec.optimizers[i];
    l.optimizers.push_back({o.label, o.name, o.population ? *o.population : spec.population.value_or(30)});
  }
  l.plan = study.runs();
  return l;
}

StudyStore::~StudyStore() {
  if (db_) sqlite3_close_v2(db_);
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

void StudyStore::Exec(const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string what = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    throw InvalidInput(fmt::format("{}: {}", db_path_.string(), what));
  }
}

namespace {

// Whether `table` has `column` (a column added after the first studies were written).
bool HasColumn(sqlite3* db, const char* table, const char* column, const fs::path& where) {
  Statement s(
      db,
      fmt::format("SELECT count(*) FROM pragma_table_info('{}') WHERE name = '{}'", table, column).c_str(),
      where);
  return s.Step() && s.Int(0) > 0;
}

// Adds the columns of the problems table that studies made before qtune stored them lack (inside the caller's
// transaction).
void AddProblemDescriptionColumns(sqlite3* db, const fs::path& where) {
  if (HasColumn(db, "problems", "definition", where)) return;
  for (const char* sql : {"ALTER TABLE problems ADD COLUMN cost_unit TEXT NOT NULL DEFAULT ''",
                          "ALTER TABLE problems ADD COLUMN definition TEXT NOT NULL DEFAULT ''"}) {
    Statement a(db, sql, where);
    a.Run();
  }
}

// Reads what the database says the study is; throws for a database that is not a qtune study.
StudyLayout ReadLayout(sqlite3* db, const fs::path& where) {
  StudyLayout l;
  {
    Statement s(db, "SELECT key, value FROM meta", where);
    while (s.Step()) {
      const std::string k = s.Text(0), v = s.Text(1);
      if (k == "name") l.name = v;
      else if (k == "spec") l.spec_text = v;
      else if (k == "spec_sha256") l.spec_sha256 = v;
      else if (k == "qtune_version") l.qtune_version = v;
      else if (k == "schema_version" && v != std::to_string(kSchemaVersion))
        throw InvalidInput(fmt::format("{}: schema version {} (this qtune reads {})", where.string(), v, kSchemaVersion));
    }
  }
  if (l.spec_sha256.empty()) throw InvalidInput(fmt::format("{}: not a qtune study database (no specification)", where.string()));
  {
    // cost_unit and definition: only in studies made since qtune stores them (read as "" otherwise).
    const bool described = HasColumn(db, "problems", "definition", where);
    Statement s(db,
                described ? "SELECT problem, name, budget, dimension, parameter_names, cost_unit, definition "
                            "FROM problems ORDER BY problem_index"
                          : "SELECT problem, name, budget, dimension, parameter_names, '', '' FROM problems "
                            "ORDER BY problem_index",
                where);
    while (s.Step()) {
      StudyLayout::Problem p{
          s.Text(0), s.Text(1), static_cast<long>(s.Int(2)), static_cast<int>(s.Int(3)), {},
          s.Text(5), s.Text(6)};
      const json names = json::parse(s.Text(4), nullptr, false);
      if (names.is_array())
        for (const json& n : names) p.parameter_names.push_back(n.is_string() ? n.get<std::string>() : std::string());
      l.problems.push_back(std::move(p));
    }
  }
  {
    Statement s(db, "SELECT optimizer, name, population FROM optimizers ORDER BY optimizer_index", where);
    while (s.Step()) l.optimizers.push_back({s.Text(0), s.Text(1), static_cast<int>(s.Int(2))});
  }
  {
    Statement s(db, "SELECT run_id, problem, optimizer, seed, budget, population FROM plan ORDER BY run_id", where);
    while (s.Step()) {
      RunKey k;
      k.run_id = static_cast<long>(s.Int(0));
      const std::string p = s.Text(1), o = s.Text(2);
      k.problem = -1;
      k.optimizer = -1;
      for (std::size_t i = 0; i < l.problems.size(); ++i)
        if (l.problems[i].label == p) k.problem = static_cast<int>(i);
      for (std::size_t i = 0; i < l.optimizers.size(); ++i)
        if (l.optimizers[i].label == o) k.optimizer = static_cast<int>(i);
      if (k.problem < 0 || k.optimizer < 0)
        throw InvalidInput(fmt::format("{}: run {} names an unknown problem or optimizer", where.string(), k.run_id));
      k.seed = static_cast<std::uint64_t>(s.Int(3));
      k.budget = static_cast<long>(s.Int(4));
      k.population = static_cast<int>(s.Int(5));
      l.plan.push_back(k);
    }
  }
  return l;
}

sqlite3* OpenDatabase(const fs::path& file, int flags) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(file.c_str(), &db, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string what = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close_v2(db);
    throw InvalidInput(fmt::format("{}: cannot open the study database ({})", file.string(), what));
  }
  sqlite3_busy_timeout(db, 10000);
  sqlite3_extended_result_codes(db, 0);
  return db;
}

// Turns SQLite's "file is not a database" and friends into one line that says what the file is not.
template <class F>
auto AsStudyDatabase(const fs::path& file, F&& f) {
  try {
    return f();
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    if (what.find("file is not a database") != std::string::npos ||
        what.find("database disk image is malformed") != std::string::npos ||
        what.find("no such table") != std::string::npos)
      throw InvalidInput(fmt::format("{}: not a qtune study database, or corrupt ({})", file.string(),
                                     what.substr(what.rfind('(') + 1, what.size() - what.rfind('(') - 2)));
    throw;
  }
}

}  // namespace

// The problems, optimizers and plan tables of `layout` (into empty tables, inside the caller's transaction).
void WriteLayoutTables(sqlite3* db, const StudyLayout& layout, const fs::path& db_file) {
  {
    Statement p(
        db,
        "INSERT INTO problems(problem_index, problem, name, budget, dimension, parameter_names, cost_unit, "
        "definition) VALUES(?, ?, ?, ?, ?, ?, ?, ?)",
        db_file);
    for (std::size_t i = 0; i < layout.problems.size(); ++i) {
      const auto& e = layout.problems[i];
      p.Bind(1, static_cast<long long>(i));
      p.Bind(2, e.label);
      p.Bind(3, e.name);
      p.Bind(4, static_cast<long long>(e.budget));
      p.Bind(5, static_cast<long long>(e.dimension));
      p.Bind(6, json(e.parameter_names).dump());
      p.Bind(7, e.cost_unit);
      p.Bind(8, e.definition);
      p.Run();
    }
  }
  {
    Statement o(db, "INSERT INTO optimizers VALUES(?, ?, ?, ?)", db_file);
    for (std::size_t i = 0; i < layout.optimizers.size(); ++i) {
      const auto& e = layout.optimizers[i];
      o.Bind(1, static_cast<long long>(i));
      o.Bind(2, e.label);
      o.Bind(3, e.name);
      o.Bind(4, static_cast<long long>(e.population));
      o.Run();
    }
  }
  {
    Statement p(db, "INSERT INTO plan VALUES(?, ?, ?, ?, ?, ?)", db_file);
    for (const RunKey& k : layout.plan) {
      p.Bind(1, static_cast<long long>(k.run_id));
      p.Bind(2, layout.problems[static_cast<std::size_t>(k.problem)].label);
      p.Bind(3, layout.optimizers[static_cast<std::size_t>(k.optimizer)].label);
      p.Bind(4, static_cast<long long>(k.seed));
      p.Bind(5, static_cast<long long>(k.budget));
      p.Bind(6, static_cast<long long>(k.population));
      p.Run();
    }
  }
}

// Whether `grown` continues `stored`: every stored problem and optimizer is in it under the same label with
// the same definition, and every stored run is in its plan. Throws qtune::InvalidInput naming the first field
// that changed; returns the stored run_id -> grown run_id map.
std::vector<std::pair<long, long>> GrowthOf(const StudyLayout& stored, const StudyLayout& grown,
                                            const fs::path& dir) {
  const auto conflict = [&](const std::string& what) {
    return InvalidInput(
        fmt::format("{}: holds study '{}' (sha256 {}), which the specification of '{}' does not "
                    "continue: {} (a study grows by problems, optimizers and seeds; use another "
                    "--out directory for another study)",
                    dir.string(), stored.name, stored.spec_sha256.substr(0, 12), grown.name, what));
  };
  for (const StudyLayout::Problem& p : stored.problems) {
    const auto it = std::find_if(grown.problems.begin(), grown.problems.end(),
                                 [&](const StudyLayout::Problem& q) { return q.label == p.label; });
    if (it == grown.problems.end()) throw conflict(fmt::format("problem '{}' is no longer in it", p.label));
    if (it->name != p.name)
      throw conflict(
          fmt::format("problem '{}': its name changed from '{}' to '{}'", p.label, p.name, it->name));
    if (it->budget != p.budget)
      throw conflict(
          fmt::format("problem '{}': its budget changed from {} to {}", p.label, p.budget, it->budget));
    if (it->dimension != p.dimension || it->parameter_names != p.parameter_names)
      throw conflict(fmt::format("problem '{}': its parameters changed ({} to {})", p.label,
                                 json(p.parameter_names).dump(), json(it->parameter_names).dump()));
    if (!p.definition.empty() && it->definition != p.definition)
      throw conflict(
          fmt::format("problem '{}': its definition changed (an objective or scenario file edited since "
                      "the study began?) from {} to {}",
                      p.label, p.definition, it->definition));
  }
  for (const StudyLayout::Optimizer& o : stored.optimizers) {
    const auto it = std::find_if(grown.optimizers.begin(), grown.optimizers.end(),
                                 [&](const StudyLayout::Optimizer& q) { return q.label == o.label; });
    if (it == grown.optimizers.end())
      throw conflict(fmt::format("optimizer '{}' is no longer in it", o.label));
    if (it->name != o.name)
      throw conflict(
          fmt::format("optimizer '{}': its name changed from '{}' to '{}'", o.label, o.name, it->name));
    if (it->population != o.population)
      throw conflict(fmt::format("optimizer '{}': its population changed from {} to {}", o.label,
                                 o.population, it->population));
  }
  std::map<std::tuple<std::string, std::string, std::uint64_t>, long> grown_ids;
  for (const RunKey& k : grown.plan)
    grown_ids[{grown.problems[std::size_t(k.problem)].label, grown.optimizers[std::size_t(k.optimizer)].label,
               k.seed}] = k.run_id;
  std::vector<std::pair<long, long>> remap;
  for (const RunKey& k : stored.plan) {
    const std::string& problem = stored.problems[std::size_t(k.problem)].label;
    const std::string& optimizer = stored.optimizers[std::size_t(k.optimizer)].label;
    const auto it = grown_ids.find({problem, optimizer, k.seed});
    if (it == grown_ids.end()) throw conflict(fmt::format("seed {} is no longer in it", k.seed));
    remap.emplace_back(k.run_id, it->second);
  }
  return remap;
}

std::unique_ptr<StudyStore> StudyStore::OpenForWriting(const fs::path& dir, const StudyLayout& layout) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InvalidInput(fmt::format("{}: exists and is not a directory", dir.string()));
  const fs::path db_file = dir / "study.db";
  if (fs::exists(db_file, ec) && !fs::is_regular_file(db_file, ec))
    throw InvalidInput(fmt::format("{}: exists and is not a file", db_file.string()));
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InvalidInput(fmt::format("{}: cannot create the study directory ({})", dir.string(), ec.message()));
  std::unique_ptr<StudyStore> s(new StudyStore());
  s->dir_ = dir;
  s->db_path_ = db_file;
  // One writer per directory: the lock is taken before the database is touched.
  const fs::path lock_file = dir / "study.lock";
  s->lock_fd_ = ::open(lock_file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (s->lock_fd_ < 0)
    throw InvalidInput(fmt::format("{}: cannot create the lock file ({})", lock_file.string(), std::strerror(errno)));
  if (::flock(s->lock_fd_, LOCK_EX | LOCK_NB) != 0)
    throw InvalidInput(fmt::format("{}: the study is in use by another qtune process (lock {} is held)", dir.string(),
                                   lock_file.string()));
  s->db_ = OpenDatabase(db_file, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX);
  AsStudyDatabase(db_file, [&] {
    s->Exec("PRAGMA journal_mode=WAL");
    s->Exec("PRAGMA synchronous=FULL");
    s->Exec("PRAGMA foreign_keys=ON");
    // A study exists when the database has tables. A file without any is a study that was killed before its
    // schema was committed (an empty file, or one the journal_mode pragma above already wrote a header to):
    // it is made now, as a new one. (Testing the file's size instead took the second case for a study.)
    const bool existed = [&] {  // the statement finalized before any schema change below
      Statement tables(s->db_, "SELECT count(*) FROM sqlite_master WHERE type = 'table'", db_file);
      return tables.Step() && tables.Int(0) > 0;
    }();
    if (existed) {
      s->layout_ = ReadLayout(s->db_, db_file);
      if (s->layout_.spec_sha256 != layout.spec_sha256) {
        // Another specification: a study that grew (more problems, optimizers or seeds) continues with every
        // run it has; anything else is refused, naming what changed. The tables, the run ids of the runs and
        // their evaluations (the new plan's numbering) and the specification change in one transaction.
        const std::vector<std::pair<long, long>> remap = GrowthOf(s->layout_, layout, dir);
        s->Exec("BEGIN IMMEDIATE");
        s->Exec("PRAGMA defer_foreign_keys = ON");
        s->Exec("CREATE TEMP TABLE remap(old INTEGER PRIMARY KEY, new INTEGER NOT NULL)");
        {
          Statement r(s->db_, "INSERT INTO remap VALUES(?, ?)", db_file);
          for (const auto& [from, to] : remap) {
            r.Bind(1, static_cast<long long>(from));
            r.Bind(2, static_cast<long long>(to));
            r.Run();
          }
        }
        // Through negative ids, so that no intermediate id collides with one not yet moved.
        for (const char* table : {"evaluations", "runs"}) {
          s->Exec(fmt::format("UPDATE {} SET run_id = -1 - (SELECT new FROM remap WHERE old = {}.run_id)",
                              table, table)
                      .c_str());
          s->Exec(fmt::format("UPDATE {} SET run_id = -1 - run_id", table).c_str());
        }
        s->Exec("DROP TABLE remap");
        AddProblemDescriptionColumns(s->db_, db_file);
        s->Exec("DELETE FROM plan");
        s->Exec("DELETE FROM problems");
        s->Exec("DELETE FROM optimizers");
        WriteLayoutTables(s->db_, layout, db_file);
        {
          Statement m(s->db_, "UPDATE meta SET value = ? WHERE key = ?", db_file);
          for (const auto& [k, v] : {std::pair<std::string, std::string>{"name", layout.name},
                                     {"spec", layout.spec_text},
                                     {"spec_sha256", layout.spec_sha256}}) {
            m.Bind(1, v);
            m.Bind(2, k);
            m.Run();
          }
        }
        s->Exec("COMMIT");
        s->layout_ = layout;
        return 0;
      }
      if (s->layout_.plan.size() != layout.plan.size())
        throw InvalidInput(fmt::format("{}: the stored plan has {} runs, the specification {}", dir.string(),
                                       s->layout_.plan.size(), layout.plan.size()));
      // The same specification, but its problems must still mean what they meant: an objective or scenario
      // file edited between two sessions would mix two problems under one label.
      bool undescribed = false;
      for (std::size_t i = 0; i < layout.problems.size(); ++i) {
        const StudyLayout::Problem &stored = s->layout_.problems[i], &now = layout.problems[i];
        if (stored.definition.empty()) {
          undescribed = true;
        } else if (stored.definition != now.definition) {
          throw InvalidInput(
              fmt::format("{}: problem '{}': its definition changed since the study began (an "
                          "objective or scenario file edited?): from {} to {}",
                          dir.string(), stored.label, stored.definition, now.definition));
        }
      }
      if (undescribed) {  // a study made before qtune stored definitions: record them now
        s->Exec("BEGIN IMMEDIATE");
        AddProblemDescriptionColumns(s->db_, db_file);
        Statement u(s->db_, "UPDATE problems SET cost_unit = ?, definition = ? WHERE problem = ?", db_file);
        for (std::size_t i = 0; i < layout.problems.size(); ++i) {
          u.Bind(1, layout.problems[i].cost_unit);
          u.Bind(2, layout.problems[i].definition);
          u.Bind(3, layout.problems[i].label);
          u.Run();
          s->layout_.problems[i].cost_unit = layout.problems[i].cost_unit;
          s->layout_.problems[i].definition = layout.problems[i].definition;
        }
        s->Exec("COMMIT");
      }
      return 0;
    }
    // A new study: schema, specification and plan in one transaction (a kill leaves no half-made study).
    s->Exec("BEGIN IMMEDIATE");
    s->Exec(kSchema);
    {
      Statement m(s->db_, "INSERT INTO meta(key, value) VALUES(?, ?)", db_file);
      const std::pair<std::string, std::string> rows[] = {{"name", layout.name},
                                                          {"spec", layout.spec_text},
                                                          {"spec_sha256", layout.spec_sha256},
                                                          {"qtune_version", layout.qtune_version},
                                                          {"schema_version", std::to_string(kSchemaVersion)}};
      for (const auto& [k, v] : rows) {
        m.Bind(1, k);
        m.Bind(2, v);
        m.Run();
      }
    }
    WriteLayoutTables(s->db_, layout, db_file);
    s->Exec("COMMIT");
    s->layout_ = layout;
    return 0;
  });
  return s;
}

std::unique_ptr<StudyStore> StudyStore::OpenForReading(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InvalidInput(fmt::format("{}: no such study directory", dir.string()));
  if (!fs::is_directory(dir, ec)) throw InvalidInput(fmt::format("{}: is not a directory", dir.string()));
  const fs::path db_file = dir / "study.db";
  if (!fs::is_regular_file(db_file, ec) || fs::file_size(db_file, ec) == 0)
    throw InvalidInput(fmt::format("{}: no study here ({} is missing)", dir.string(), db_file.string()));
  std::unique_ptr<StudyStore> s(new StudyStore());
  s->dir_ = dir;
  s->db_path_ = db_file;
  // Read-write when possible: a WAL database is read through its shared-memory index, which a read-only
  // connection cannot create. Nothing is written.
  const bool writable = ::access(db_file.c_str(), W_OK) == 0 && ::access(dir.c_str(), W_OK) == 0;
  s->db_ = OpenDatabase(db_file, (writable ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY) | SQLITE_OPEN_NOMUTEX);
  AsStudyDatabase(db_file, [&] {
    s->layout_ = ReadLayout(s->db_, db_file);
    return 0;
  });
  return s;
}

std::vector<long> StudyStore::FinishedRunIds() const {
  Statement s(db_, "SELECT run_id FROM runs WHERE status = 'finished' ORDER BY run_id", db_path_);
  std::vector<long> ids;
  while (s.Step()) ids.push_back(static_cast<long>(s.Int(0)));
  return ids;
}

bool SameResult(const RunRecord& a, const RunRecord& b) {
  if (a.run_id != b.run_id || a.problem != b.problem || a.optimizer != b.optimizer || a.seed != b.seed ||
      a.budget != b.budget || a.population != b.population || a.status != b.status || a.message != b.message ||
      a.evaluations != b.evaluations || a.iterations != b.iterations || a.termination != b.termination ||
      a.best_status != b.best_status || a.best_x != b.best_x || a.best_metrics.size() != b.best_metrics.size() ||
      a.best_cost != b.best_cost || a.trace.size() != b.trace.size())
    return false;
  // The store keeps a non-finite metric as null (read back as NaN): every non-finite value is the same here.
  for (std::size_t i = 0; i < a.best_metrics.size(); ++i) {
    const auto &[ka, va] = a.best_metrics[i];
    const auto &[kb, vb] = b.best_metrics[i];
    if (ka != kb || !(va == vb || (!std::isfinite(va) && !std::isfinite(vb)))) return false;
  }
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    const auto &x = a.trace[i], &y = b.trace[i];
    if (x.cost != y.cost || x.status != y.status || x.best_cost != y.best_cost || x.x != y.x) return false;
  }
  return true;
}

void StudyStore::WriteRun(const RunRecord& r) {
  Require(r.run_id >= 0 && r.run_id < static_cast<long>(layout_.plan.size()), "StudyStore::WriteRun",
          "run_id outside the plan");
  const RunKey& k = layout_.plan[static_cast<std::size_t>(r.run_id)];
  if (r.problem != layout_.problems[static_cast<std::size_t>(k.problem)].label ||
      r.optimizer != layout_.optimizers[static_cast<std::size_t>(k.optimizer)].label || r.seed != k.seed)
    throw InvalidInput(fmt::format("{}: run {} is ({}, {}, seed {}) in the plan, not ({}, {}, seed {})",
                                   db_path_.string(), r.run_id, layout_.problems[static_cast<std::size_t>(k.problem)].label,
                                   layout_.optimizers[static_cast<std::size_t>(k.optimizer)].label, k.seed, r.problem,
                                   r.optimizer, r.seed));
  Exec("BEGIN IMMEDIATE");
  try {
    if (const auto old = LoadRun(r.run_id, true); old && old->status == "finished") {
      if (!SameResult(*old, r))
        throw InvalidInput(fmt::format("{}: run {} ({}, {}, seed {}) is stored with another result", db_path_.string(),
                                       r.run_id, r.problem, r.optimizer, r.seed));
      Exec("ROLLBACK");
      return;
    }
    {
      Statement d(db_, "DELETE FROM evaluations WHERE run_id = ?", db_path_);
      d.Bind(1, static_cast<long long>(r.run_id));
      d.Run();
    }
    {
      Statement w(db_, "INSERT OR REPLACE INTO runs VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", db_path_);
      w.Bind(1, static_cast<long long>(r.run_id));
      w.Bind(2, r.problem);
      w.Bind(3, r.optimizer);
      w.Bind(4, static_cast<long long>(r.seed));
      w.Bind(5, static_cast<long long>(r.budget));
      w.Bind(6, static_cast<long long>(r.population));
      w.Bind(7, r.status);
      w.Bind(8, r.message);
      w.Bind(9, r.best_cost);
      w.Bind(10, static_cast<long long>(r.evaluations));
      w.Bind(11, static_cast<long long>(r.iterations));
      w.Bind(12, r.wall_time_s);
      w.Bind(13, r.termination);
      if (r.best_status.empty()) w.BindNull(14);
      else w.Bind(14, r.best_status);
      if (r.best_x.empty()) w.BindNull(15);
      else w.Bind(15, NamedJson(r.parameter_names, r.best_x));
      ordered_json metrics = ordered_json::object();
      for (const auto& [name, value] : r.best_metrics)
        metrics[name] = std::isfinite(value) ? ordered_json(value) : ordered_json(nullptr);
      w.Bind(16, metrics.dump());
      w.Run();
    }
    {
      Statement e(db_, "INSERT INTO evaluations VALUES(?, ?, ?, ?, ?, ?, ?)", db_path_);
      for (std::size_t i = 0; i < r.trace.size(); ++i) {
        const EvaluationRecord& v = r.trace[i];
        e.Bind(1, static_cast<long long>(r.run_id));
        e.Bind(2, static_cast<long long>(i));
        e.Bind(3, v.cost);
        e.Bind(4, v.status);
        e.Bind(5, v.best_cost);
        e.Bind(6, v.seconds);
        e.Bind(7, DoublesJson(v.x));
        e.Run();
      }
    }
    Exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

std::optional<RunRecord> StudyStore::LoadRun(long run_id, bool with_trace) const {
  Statement s(db_,
              "SELECT run_id, problem, optimizer, seed, budget, population, status, message, best_cost, evaluations, "
              "iterations, wall_time_s, termination, best_status, best_parameters, best_metrics FROM runs WHERE "
              "run_id = ?",
              db_path_);
  s.Bind(1, static_cast<long long>(run_id));
  if (!s.Step()) return std::nullopt;
  RunRecord r;
  r.run_id = static_cast<long>(s.Int(0));
  r.problem = s.Text(1);
  r.optimizer = s.Text(2);
  r.seed = static_cast<std::uint64_t>(s.Int(3));
  r.budget = static_cast<long>(s.Int(4));
  r.population = static_cast<int>(s.Int(5));
  r.status = s.Text(6);
  r.message = s.Text(7);
  r.best_cost = s.OptReal(8);
  r.evaluations = static_cast<long>(s.Int(9));
  r.iterations = static_cast<long>(s.Int(10));
  r.wall_time_s = s.Real(11);
  r.termination = s.Text(12);
  r.best_status = s.IsNull(13) ? std::string() : s.Text(13);
  if (!s.IsNull(14)) {
    const ordered_json p = ordered_json::parse(s.Text(14), nullptr, false);
    if (p.is_object())
      for (const auto& [k, v] : p.items()) {
        r.parameter_names.push_back(k);
        r.best_x.push_back(v.is_number() ? v.get<double>() : std::nan(""));
      }
  }
  if (r.parameter_names.empty() && r.run_id < static_cast<long>(layout_.plan.size()))
    r.parameter_names = layout_.problems[static_cast<std::size_t>(layout_.plan[static_cast<std::size_t>(r.run_id)].problem)].parameter_names;
  if (!s.IsNull(15)) {
    const ordered_json m = ordered_json::parse(s.Text(15), nullptr, false);
    if (m.is_object())
      for (const auto& [k, v] : m.items()) r.best_metrics.emplace_back(k, v.is_number() ? v.get<double>() : std::nan(""));
  }
  if (with_trace) {
    Statement e(db_, "SELECT cost, status, best_cost, seconds, x FROM evaluations WHERE run_id = ? ORDER BY idx",
                db_path_);
    e.Bind(1, static_cast<long long>(run_id));
    while (e.Step()) r.trace.push_back({e.Real(0), e.Text(1), e.Real(2), e.Real(3), ParseDoubles(e.Text(4), db_path_)});
  }
  return r;
}

std::vector<RunRecord> StudyStore::LoadRuns(bool with_trace) const {
  std::vector<RunRecord> out;
  Statement s(db_, "SELECT run_id FROM runs ORDER BY run_id", db_path_);
  while (s.Step()) {
    if (auto r = LoadRun(static_cast<long>(s.Int(0)), with_trace)) out.push_back(std::move(*r));
  }
  return out;
}

std::vector<StatusRow> StudyStatus(const StudyStore& store) {
  const StudyLayout& l = store.layout();
  std::vector<StatusRow> rows;
  for (const auto& p : l.problems)
    for (const auto& o : l.optimizers) rows.push_back({p.label, o.label, 0, 0, 0});
  const std::size_t no = l.optimizers.size();
  for (const RunKey& k : l.plan) ++rows[static_cast<std::size_t>(k.problem) * no + static_cast<std::size_t>(k.optimizer)].total;
  Statement s(store.db_handle(), "SELECT run_id, status FROM runs", store.dir() / "study.db");
  while (s.Step()) {
    const auto id = static_cast<std::size_t>(s.Int(0));
    if (id >= l.plan.size()) continue;
    const RunKey& k = l.plan[id];
    StatusRow& row = rows[static_cast<std::size_t>(k.problem) * no + static_cast<std::size_t>(k.optimizer)];
    if (s.Text(1) == "finished") ++row.finished;
    else ++row.failed;
  }
  return rows;
}

MergeResult MergeStudies(const std::vector<fs::path>& inputs, const fs::path& out) {
  if (inputs.empty()) throw InvalidInput("study merge: no input directories");
  std::vector<std::unique_ptr<StudyStore>> in;
  for (const fs::path& d : inputs) {
    in.push_back(StudyStore::OpenForReading(d));
    const StudyLayout& a = in.front()->layout();
    const StudyLayout& b = in.back()->layout();
    if (a.spec_sha256 != b.spec_sha256)
      throw InvalidInput(fmt::format("{} holds study '{}' (sha256 {}), {} holds '{}' (sha256 {}): only shards of "
                                     "one specification can be merged",
                                     inputs.front().string(), a.name, a.spec_sha256.substr(0, 12), d.string(), b.name,
                                     b.spec_sha256.substr(0, 12)));
  }
  // Every finished run must agree wherever it appears, checked before the output is touched.
  std::map<long, std::pair<std::size_t, RunRecord>> finished;
  MergeResult result;
  for (std::size_t i = 0; i < in.size(); ++i) {
    for (const long id : in[i]->FinishedRunIds()) {
      std::optional<RunRecord> r = in[i]->LoadRun(id, true);
      if (!r) continue;
      const auto it = finished.find(id);
      if (it == finished.end()) {
        finished.emplace(id, std::make_pair(i, std::move(*r)));
      } else if (!SameResult(it->second.second, *r)) {
        throw InvalidInput(fmt::format("run {} ({}, {}, seed {}) differs between {} and {}", id, r->problem,
                                       r->optimizer, r->seed, inputs[it->second.first].string(), inputs[i].string()));
      } else {
        ++result.duplicates;
      }
    }
  }
  std::unique_ptr<StudyStore> o = StudyStore::OpenForWriting(out, in.front()->layout());
  const std::vector<long> had = o->FinishedRunIds();
  const std::set<long> out_finished(had.begin(), had.end());
  for (const auto& [id, entry] : finished) {
    if (out_finished.count(id)) {
      const std::optional<RunRecord> mine = o->LoadRun(id, true);
      if (mine && !SameResult(*mine, entry.second))
        throw InvalidInput(fmt::format("run {} ({}, {}, seed {}) differs between {} and {}", id, entry.second.problem,
                                       entry.second.optimizer, entry.second.seed, out.string(),
                                       inputs[entry.first].string()));
      ++result.duplicates;
      continue;
    }
    o->WriteRun(entry.second);
  }
  for (std::size_t i = 0; i < in.size(); ++i) {
    for (const RunRecord& r : in[i]->LoadRuns(false)) {
      if (r.status == "finished" || finished.count(r.run_id) || out_finished.count(r.run_id)) continue;
      o->WriteRun(r);
    }
  }
  result.finished = static_cast<long>(o->FinishedRunIds().size());
  result.total = static_cast<long>(o->layout().plan.size());
  return result;
}

}  // namespace qtune::study
