// qtune study, run as a user would: kill -9 and resume, shards and merge, MPI ranks, thread counts, and bad input.
// "The same study" is checked table by table: every column of runs and evaluations except the wall times.
#include <gtest/gtest.h>

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kData = QTUNE_SOURCE_DATA_DIR;

std::string ReadAll(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Result {
  int code = -1;
  std::string out, err;
};

// The tables of a study as text, wall times left out, rows in key order.
std::string Tables(const fs::path& dir) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2((dir / "study.db").c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  std::string out;
  auto dump = [&](const char* sql) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &s, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
    while (sqlite3_step(s) == SQLITE_ROW) {
      for (int c = 0; c < sqlite3_column_count(s); ++c) {
        const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(s, c));
        // Reals as their exact bits: a difference in the last digit is a difference.
        if (sqlite3_column_type(s, c) == SQLITE_FLOAT) {
          const double v = sqlite3_column_double(s, c);
          char b[40];
          std::snprintf(b, sizeof b, "%a", v);
          out += b;
        } else {
          out += t ? t : "NULL";
        }
        out += '|';
      }
      out += '\n';
    }
    sqlite3_finalize(s);
  };
  dump("SELECT run_id, problem, optimizer, seed, budget, population, status, message, best_cost, evaluations, "
       "iterations, termination, best_status, best_parameters, best_metrics FROM runs ORDER BY run_id");
  dump("SELECT run_id, idx, cost, status, best_cost, x FROM evaluations ORDER BY run_id, idx");
  sqlite3_close(db);
  return out;
}

// Read-write: after a kill the database may need WAL recovery, which a read-only connection cannot run.
long CountFinished(const fs::path& dir) {
  sqlite3* db = nullptr;
  if (!fs::exists(dir / "study.db")) return 0;
  if (sqlite3_open_v2((dir / "study.db").c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    return -1;
  }
  long n = -1;
  sqlite3_stmt* s = nullptr;
  // A kill before the schema was committed leaves a database without tables: no run finished yet.
  if (sqlite3_prepare_v2(db, "SELECT count(*) FROM sqlite_master WHERE type = 'table'", -1, &s, nullptr) == SQLITE_OK &&
      sqlite3_step(s) == SQLITE_ROW && sqlite3_column_int64(s, 0) == 0)
    n = 0;
  sqlite3_finalize(s);
  s = nullptr;
  if (n < 0 &&
      sqlite3_prepare_v2(db, "SELECT count(*) FROM runs WHERE status = 'finished'", -1, &s, nullptr) == SQLITE_OK &&
      sqlite3_step(s) == SQLITE_ROW)
    n = static_cast<long>(sqlite3_column_int64(s, 0));
  sqlite3_finalize(s);
  sqlite3_close(db);
  return n;
}

std::string IntegrityCheck(const fs::path& dir) {
  sqlite3* db = nullptr;
  sqlite3_open_v2((dir / "study.db").c_str(), &db, SQLITE_OPEN_READWRITE, nullptr);
  std::string r;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW)
    r = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
  sqlite3_finalize(s);
  sqlite3_close(db);
  return r;
}

class StudyCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("qtune_study_cli_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Runs a command line (argv[0] is the program) to completion.
  Result Exec(std::vector<std::string> args) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const pid_t pid = Spawn(args, out, err);
    int status = 0;
    waitpid(pid, &status, 0);
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = ReadAll(out);
    r.err = ReadAll(err);
    return r;
  }
  Result Qtune(std::vector<std::string> args) const {
    args.insert(args.begin(), QTUNE_EXE);
    return Exec(args);
  }

  // `spec` (`runs` runs) through the command line with one and two threads, and in three shards merged (twice):
  // the same tables every time.
  void ExpectThreadsAndShardsGiveTheSameTables(const fs::path& spec, long runs) const {
    ASSERT_EQ(Qtune({"study", "run", spec, "--out", (dir_ / "t1").string(), "--threads", "1", "--quiet"}).code, 0);
    ASSERT_EQ(Qtune({"study", "run", spec, "--out", (dir_ / "t2").string(), "--threads", "2", "--quiet"}).code, 0);
    const std::string want = Tables(dir_ / "t1");
    ASSERT_EQ(CountFinished(dir_ / "t1"), runs);
    EXPECT_EQ(Tables(dir_ / "t2"), want);
    std::vector<std::string> merge = {"study", "merge"};
    for (int i = 0; i < 3; ++i) {
      const fs::path shard = dir_ / ("shard" + std::to_string(i));
      const Result r = Qtune({"study", "run", spec, "--out", shard.string(), "--shard", std::to_string(i) + "/3",
                              "--threads", "1", "--quiet"});
      ASSERT_EQ(r.code, 0) << r.err;
      EXPECT_EQ(CountFinished(shard), runs / 3);  // every third run
      merge.push_back(shard.string());
    }
    merge.push_back("--out");
    merge.push_back((dir_ / "merged").string());
    const Result m = Qtune(merge);
    ASSERT_EQ(m.code, 0) << m.err;
    EXPECT_EQ(Tables(dir_ / "merged"), want);
    // Merging again (every run present twice, identical) changes nothing.
    ASSERT_EQ(Qtune(merge).code, 0);
    EXPECT_EQ(Tables(dir_ / "merged"), want);
  }

  // `spec` under mpirun with 1 and 2 ranks: the tables of one process.
  void ExpectMpiRanksGiveTheSameTables(const fs::path& spec) const {
#ifndef QTUNE_MPIEXEC
    (void)spec;
#else
    ASSERT_EQ(Qtune({"study", "run", spec, "--out", (dir_ / "plain").string(), "--threads", "1", "--quiet"}).code,
              0);
    std::vector<std::string> mpi = {QTUNE_MPIEXEC, "--oversubscribe", "-np", "2"};
    if (geteuid() == 0) mpi.insert(mpi.begin() + 1, "--allow-run-as-root");
    for (const char* np : {"1", "2"}) {
      std::vector<std::string> cmd = mpi;
      cmd[cmd.size() - 1] = np;
      for (const std::string& a : {std::string(QTUNE_EXE), std::string("study"), std::string("run"), spec.string(),
                                  std::string("--out"), (dir_ / (std::string("np") + np)).string(),
                                  std::string("--quiet")})
        cmd.push_back(a);
      const Result r = Exec(cmd);
      ASSERT_EQ(r.code, 0) << "mpirun -np " << np << ": " << r.err;
      EXPECT_EQ(Tables(dir_ / (std::string("np") + np)), Tables(dir_ / "plain")) << "-np " << np;
    }
#endif
  }
  pid_t Spawn(const std::vector<std::string>& args, const fs::path& out, const fs::path& err) const {
    const pid_t pid = fork();
    if (pid == 0) {
      std::vector<char*> argv;
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      if (!freopen("/dev/null", "r", stdin) || !freopen(out.c_str(), "w", stdout) || !freopen(err.c_str(), "w", stderr))
        _exit(127);
      execv(argv[0], argv.data());
      _exit(127);
    }
    return pid;
  }
  fs::path Write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  fs::path dir_;
};

void ExpectError(const Result& r, std::initializer_list<std::string> parts) {
  EXPECT_TRUE(r.code == 1 || r.code == 2) << r.code << " " << r.err;
  EXPECT_EQ(r.out, "");
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line on stderr:\n" << r.err;
  EXPECT_EQ(r.err.rfind("qtune: error:", 0), 0u) << r.err;
  for (const auto& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "'" << p << "' not in: " << r.err;
}

// A study whose runs commit often and in large transactions (test functions with big budgets, 20,000 rows
// each) next to slow ones (a tuning family): kills land inside transactions and between them.
constexpr const char* kKillSpec = R"({"name": "kill", "problems": [{"problem": "pid", "budget": 40},
  {"problem": "rosenbrock-4", "budget": 20000}, {"problem": "ackley-3", "budget": 5000}],
  "optimizers": ["rcga", "pso"], "seeds": {"count": 4, "first": 11}, "population": 10})";

TEST_F(StudyCli, KillNineAtAnyMomentThenResumeGivesTheUninterruptedTables) {
  const fs::path spec = Write("kill.json", kKillSpec);
  const Result ref = Qtune({"study", "run", spec, "--out", (dir_ / "ref").string(), "--threads", "2", "--quiet"});
  ASSERT_EQ(ref.code, 0) << ref.err;
  const std::string want = Tables(dir_ / "ref");
  ASSERT_EQ(CountFinished(dir_ / "ref"), 24);

  // Kills at different moments: right after start (the database may not exist yet), during the first runs, and
  // in the middle; each followed by a resume that is killed again, until a resume finishes.
  const fs::path killed = dir_ / "killed";
  int kills = 0;
  std::vector<long> finished_at_kill;
  for (const int delay_ms : {30, 400, 900, 1500, 2200}) {
    const pid_t pid = Spawn({QTUNE_EXE, "study", "run", spec.string(), "--out", killed.string(), "--threads", "2",
                             "--quiet"},
                            dir_ / "k.out", dir_ / "k.err");
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    const bool running = kill(pid, SIGKILL) == 0;
    int status = 0;
    waitpid(pid, &status, 0);
    if (running && WIFSIGNALED(status)) {
      ++kills;
      finished_at_kill.push_back(CountFinished(killed));
      if (fs::exists(killed / "study.db")) {
        EXPECT_EQ(IntegrityCheck(killed), "ok") << "after the kill at " << delay_ms << " ms";
      }
    }
  }
  EXPECT_GE(kills, 3) << "the study finished before three kills: make it longer";
  const Result resumed = Qtune({"study", "run", spec, "--out", killed.string(), "--threads", "2", "--quiet"});
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(Tables(killed), want);
  // Progress survived: each kill found at least as many finished runs as the one before.
  for (std::size_t i = 1; i < finished_at_kill.size(); ++i)
    EXPECT_GE(finished_at_kill[i], finished_at_kill[i - 1]) << "kill " << i;
  for (const long n : finished_at_kill) EXPECT_GE(n, 0) << "the database could not be read after a kill";

  // Resuming a finished study runs nothing and changes nothing.
  const Result again = Qtune({"study", "run", spec, "--out", killed.string(), "--threads", "1"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.err.find("already finished"), std::string::npos) << again.err;
  EXPECT_EQ(Tables(killed), want);
}

TEST_F(StudyCli, ThreadCountShardsAndMergeGiveTheSameTables) {
  ExpectThreadsAndShardsGiveTheSameTables(kData / "studies" / "smoke.json", 27);
  if (HasFatalFailure()) return;
  const Result status = Qtune({"study", "status", (dir_ / "shard0").string(), "--format", "json"});
  ASSERT_EQ(status.code, 0) << status.err;
  const json s = json::parse(status.out);
  EXPECT_EQ(s["total"], 27);
  EXPECT_EQ(s["finished"], 9);
  EXPECT_EQ(s["rows"].size(), 9u);
}

TEST_F(StudyCli, MpiRanksGiveTheSameTablesAsOneProcess) {
#ifndef QTUNE_MPIEXEC
  GTEST_SKIP() << "built without MPI";
#endif
  ExpectMpiRanksGiveTheSameTables(kData / "studies" / "smoke.json");
}

// The short forms of the two tests above, for the sanitized pass (which leaves out the tests labelled long):
// a study of 12 runs (one tuning family on a budget of 12, one test function) instead of smoke.json's 27 with
// its budget-60 tuning runs, the same checks through the command line: one and two threads, three shards
// merged (twice), and one and two MPI ranks give the same tables as one process.
constexpr const char* kSmallSpec = R"({"name": "small", "problems": [{"problem": "pid", "budget": 12},
  "rosenbrock-4"], "optimizers": ["rcga", "pso"], "seeds": [1, 2, 3], "budget": 200, "population": 6})";

TEST_F(StudyCli, ThreadCountShardsAndMergeGiveTheSameTablesOnASmallStudy) {
  ExpectThreadsAndShardsGiveTheSameTables(Write("small.json", kSmallSpec), 12);
}

TEST_F(StudyCli, MpiRanksGiveTheSameTablesAsOneProcessOnASmallStudy) {
#ifndef QTUNE_MPIEXEC
  GTEST_SKIP() << "built without MPI";
#endif
  ExpectMpiRanksGiveTheSameTables(Write("small.json", kSmallSpec));
}

TEST_F(StudyCli, AGrownSpecificationContinuesTheStudyAndAConflictingOneNamesTheField) {
  const fs::path study = dir_ / "grows";
  ASSERT_EQ(Qtune({"study", "run", Write("small.json", kSmallSpec), "--out", study.string(), "--quiet"}).code,
            0);
  // One more seed and one more optimizer: the 12 runs stay, the 12 new ones run.
  const fs::path grown =
      Write("grown.json", R"({"name": "small", "problems": [{"problem": "pid", "budget": 12},
    "rosenbrock-4"], "optimizers": ["rcga", "pso", "nlopt:sbplx"], "seeds": [1, 2, 3, 4], "budget": 200,
    "population": 6})");
  const Result r = Qtune({"study", "run", grown, "--out", study.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("ran 12 runs"), std::string::npos) << r.err;  // only the new ones
  EXPECT_EQ(CountFinished(study), 24);
  ASSERT_EQ(Qtune({"study", "run", grown, "--out", (dir_ / "fresh").string(), "--quiet"}).code, 0);
  EXPECT_EQ(Tables(study), Tables(dir_ / "fresh"));  // the same as the grown study run at once
  const fs::path conflict = Write("conflict.json", R"({"name": "small", "problems": [{"problem": "pid",
    "budget": 13}, "rosenbrock-4"], "optimizers": ["rcga", "pso", "nlopt:sbplx"], "seeds": [1, 2, 3, 4],
    "budget": 200, "population": 6})");
  ExpectError(Qtune({"study", "run", conflict, "--out", study.string()}),
              {"does not continue", "problem 'pid': its budget changed from 12 to 13"});
  EXPECT_EQ(CountFinished(study), 24);
}

TEST_F(StudyCli, ReportAndExportReadTheStudy) {
  const fs::path spec = kData / "studies" / "smoke.json";
  ASSERT_EQ(Qtune({"study", "run", spec, "--out", (dir_ / "s").string(), "--quiet"}).code, 0);
  const Result r = Qtune({"study", "report", (dir_ / "s").string(), "--format", "json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["problems"].size(), 3u);
  for (const auto& p : j["problems"]) {
    EXPECT_EQ(p["optimizers"].size(), 3u);
    EXPECT_EQ(p["pairwise"].size(), 3u);
    for (const auto& o : p["optimizers"]) {
      EXPECT_EQ(o["n"], 3);
      for (const char* k : {"optimizer", "median", "q1", "q3", "mean", "sd", "min", "max"}) EXPECT_TRUE(o.contains(k)) << k;
    }
    for (const auto& w : p["pairwise"])
      for (const char* k : {"a", "b", "u", "p_value", "p_holm", "a12", "magnitude"}) EXPECT_TRUE(w.contains(k)) << k;
    EXPECT_TRUE(p["kruskal"].contains("h"));
  }
  EXPECT_EQ(j["across"]["mean_ranks"].size(), 3u);
  EXPECT_TRUE(j["across"]["friedman"].contains("chi2"));
  EXPECT_EQ(j["across"]["pairwise"].size(), 3u);
  const Result text = Qtune({"study", "report", (dir_ / "s").string()});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("Kruskal-Wallis"), std::string::npos);
  EXPECT_NE(text.out.find("mean rank"), std::string::npos);

  const Result csv = Qtune({"study", "export", (dir_ / "s").string(), "--format", "csv", "--out", (dir_ / "csv").string()});
  ASSERT_EQ(csv.code, 0) << csv.err;
  for (const char* f : {"runs.csv", "evaluations.csv", "convergence.csv", "ecdf.csv"}) EXPECT_TRUE(fs::exists(dir_ / "csv" / f)) << f;
  std::ifstream runs(dir_ / "csv" / "runs.csv");
  std::string header;
  std::getline(runs, header);
  EXPECT_EQ(header.rfind("run_id,problem,optimizer,seed,", 0), 0u) << header;
  const Result ioh = Qtune({"study", "export", (dir_ / "s").string(), "--format", "iohprofiler", "--out",
                            (dir_ / "ioh").string()});
  ASSERT_EQ(ioh.code, 0) << ioh.err;
  EXPECT_TRUE(fs::exists(dir_ / "ioh" / "pso-6" / "IOHprofiler_f2_rosenbrock-4.json"));
}

TEST_F(StudyCli, BadInputIsOneLineAndLeavesTheDatabaseUntouched) {
  const fs::path spec = kData / "studies" / "smoke.json";
  const fs::path study = dir_ / "s";
  auto bad = [&](const std::string& name, const std::string& text, std::initializer_list<std::string> parts) {
    SCOPED_TRACE(name);
    const fs::path f = Write(name + ".json", text);
    ExpectError(Qtune({"study", "run", f, "--out", (dir_ / ("bad-" + name)).string()}), parts);
    EXPECT_FALSE(fs::exists(dir_ / ("bad-" + name))) << "a rejected spec created its directory";
  };
  bad("unknown-problem", R"({"name":"x","problems":["pidd"],"optimizers":["pso"],"seeds":[1]})", {"problems[0]", "pidd"});
  bad("unknown-optimizer", R"({"name":"x","problems":["pid"],"optimizers":["psoo"],"seeds":[1]})", {"optimizers[0]", "psoo"});
  bad("empty-problems", R"({"name":"x","problems":[],"optimizers":["pso"],"seeds":[1]})", {"'problems' is empty"});
  bad("empty-seeds", R"({"name":"x","problems":["pid"],"optimizers":["pso"],"seeds":[]})", {"'seeds' is empty"});
  bad("duplicate-seed", R"({"name":"x","problems":["pid"],"optimizers":["pso"],"seeds":[1,2,1]})", {"seeds[2]", "twice"});
  bad("negative-seed", R"({"name":"x","problems":["pid"],"optimizers":["pso"],"seeds":[-1]})", {"seeds[0]", "-1"});
  bad("budget-zero", R"({"name":"x","problems":["pid"],"optimizers":["pso"],"seeds":[1],"budget":0})", {"'budget'", "got 0"});
  bad("budget-real", R"({"name":"x","problems":["pid"],"optimizers":["pso"],"seeds":[1],"budget":60.5})", {"'budget'"});
  bad("unknown-key", R"({"name":"x","problems":["pid"],"optimizers":["pso"],"seeds":[1],"budjet":60})", {"budjet"});
  bad("duplicate-key", R"({"name":"x","name":"y","problems":["pid"],"optimizers":["pso"],"seeds":[1]})", {"twice"});
  bad("duplicate-label", R"({"name":"x","problems":["pid","pid"],"optimizers":["pso"],"seeds":[1]})", {"problems[1]", "twice"});
  bad("malformed", R"({"name":"x",)", {"malformed JSON"});
  bad("no-name", R"({"problems":["pid"],"optimizers":["pso"],"seeds":[1]})", {"'name'"});
  bad("population-vs-budget", R"({"name":"x","problems":["pid"],"optimizers":["pso"],"seeds":[1],"population":1})",
      {"'population'"});

  ASSERT_EQ(Qtune({"study", "run", spec, "--out", study.string(), "--quiet"}).code, 0);
  const std::string want = Tables(study);
  for (const std::string shard : {"3/2", "0/0", "a/b", "1", "-1/2"}) {
    SCOPED_TRACE(shard);
    ExpectError(Qtune({"study", "run", spec, "--out", study.string(), "--shard", shard}), {"shard", shard});
  }
  // Another specification in the same directory: both named.
  const fs::path other = Write("other.json", R"({"name":"other","problems":["sphere-2"],"optimizers":["pso"],"seeds":[1]})");
  ExpectError(Qtune({"study", "run", other, "--out", study.string()}), {"'smoke'", "'other'", "sha256"});
  // Merging different specifications.
  ASSERT_EQ(Qtune({"study", "run", other, "--out", (dir_ / "o").string(), "--quiet"}).code, 0);
  ExpectError(Qtune({"study", "merge", study.string(), (dir_ / "o").string(), "--out", (dir_ / "m").string()}),
              {"smoke", "other", "one specification"});
  EXPECT_FALSE(fs::exists(dir_ / "m"));
  // A DIR that is a file; a missing study; a corrupt database.
  const fs::path file = Write("file.txt", "x");
  ExpectError(Qtune({"study", "run", spec, "--out", file.string()}), {"file.txt", "not a directory"});
  ExpectError(Qtune({"study", "status", (dir_ / "nothing").string()}), {"nothing"});
  fs::create_directories(dir_ / "corrupt");
  Write("corrupt/study.db", std::string(4096, 'x'));
  ExpectError(Qtune({"study", "status", (dir_ / "corrupt").string()}), {"study.db", "not a qtune study database"});
  ExpectError(Qtune({"study", "run", spec, "--out", (dir_ / "corrupt").string()}), {"study.db"});
  // An unwritable place.
  ExpectError(Qtune({"study", "run", spec, "--out", "/proc/self/qtune-study"}), {"/proc/self/qtune-study"});
  if (geteuid() != 0) {
    fs::create_directories(dir_ / "ro");
    fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    ExpectError(Qtune({"study", "run", spec, "--out", (dir_ / "ro").string()}), {"ro"});
    fs::permissions(dir_ / "ro", fs::perms::owner_all);
  }
  // A study in use by another writer.
  const pid_t pid = Spawn({QTUNE_EXE, "study", "run", (kData / "studies" / "smoke.json").string(), "--out",
                           (dir_ / "busy").string(), "--threads", "1", "--quiet"},
                          dir_ / "b.out", dir_ / "b.err");
  for (int i = 0; i < 200 && !fs::exists(dir_ / "busy" / "study.db"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const Result busy = Qtune({"study", "run", spec, "--out", (dir_ / "busy").string()});
  int st = 0;
  const bool was_running = waitpid(pid, &st, WNOHANG) == 0;
  if (was_running) ExpectError(busy, {"in use by another qtune process"});
  waitpid(pid, &st, 0);
  // Nothing above touched the study.
  EXPECT_EQ(Tables(study), want);
  // A command-line error points to the subcommand's help.
  const Result missing = Qtune({"study", "run", spec.string()});
  ExpectError(missing, {"--out", "qtune study run --help"});
  // Report options.
  ExpectError(Qtune({"study", "report", study.string(), "--alpha", "1.5"}), {"--alpha"});
  ExpectError(Qtune({"study", "export", study.string(), "--format", "xml", "--out", (dir_ / "x").string()}), {"xml"});
}

}  // namespace
