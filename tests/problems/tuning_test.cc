// The tuning problems and the objective J (Sec. 2.5.2; docs/model.md section 5).
#include "qtune/problems/tuning.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <random>
#include <thread>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "qtune/core/error.h"
#include "qtune/io/data.h"
#include "qtune/opt/solver.h"
#include "qtune/problems/test_functions.h"

#include "../support/allocation_counter.h"

namespace qtune::problems {
namespace {

double J(const std::string& set) {
  const auto e = EvaluateObjective(io::DefaultPlantParams(), io::ResolveParameterSet(set),
                                   io::ShippedScenario("s1-tuning"));
  EXPECT_EQ(e.status, opt::EvalStatus::kOk) << set;
  return e.cost;
}

TEST(Objective, OrderingsOfSpecSection5) {
  // Table 6's values cannot be reproduced from the stated definition (docs/model.md section 5), but its orderings
  // hold: baseline > GA > PSO in each family, and among the PSO sets PID > LQR > Hinf > SMC.
  double pso[4];
  int k = 0;
  for (const char* c : {"pid", "lqr", "hinf", "smc"}) {
    const std::string family(c);
    const double baseline = J(family + "-baseline"), ga = J(family + "-ga");
    pso[k++] = J(family + "-pso");
    EXPECT_GT(baseline, ga) << family;
    EXPECT_GT(ga, pso[k - 1]) << family;
  }
  EXPECT_GT(pso[0], pso[1]);
  EXPECT_GT(pso[1], pso[2]);
  EXPECT_GT(pso[2], pso[3]);
}

TEST(Objective, PartsRecomputedFromTheStepMetrics) {
  // J assembled by hand from the printed definition and the S1 (20 s) channel metrics.
  const auto plant = io::DefaultPlantParams();
  const auto set = io::ResolveParameterSet("pid-ga");
  const auto scenario = io::ShippedScenario("s1-tuning");
  const auto step = sim::EvaluateStep(plant, set, scenario);
  const double wP[3] = {1, 1, 1.2}, wA[3] = {0.6, 0.6, 1.0};
  double tracking = 0, os = 0, ts = 0;
  for (int i = 0; i < 3; ++i) {
    tracking += wP[i] * (step.channels[i].itae + 0.5 * step.channels[i].iae);
    tracking += wA[i] * (step.channels[3 + i].itae + 0.5 * step.channels[3 + i].iae);
  }
  for (int c : {0, 1, 2, 5}) {
    os += std::max(0.0, step.channels[c].overshoot_pct.value() - 5.0);
    ts += std::max(0.0, step.channels[c].settling_time.value_or(40.0) - 2.0);
  }
  const double expected = tracking + 0.8 * os + 0.6 * ts + 0.05 * step.omega_rms;
  const auto e = EvaluateObjective(plant, set, scenario);
  EXPECT_NEAR(e.cost, expected, 1e-12 * expected);
  EXPECT_NEAR(e.metrics.At("tracking") + e.metrics.At("overshoot_penalty") + e.metrics.At("settling_penalty") +
                  e.metrics.At("rate_penalty"),
              e.cost, 1e-12 * e.cost);
  EXPECT_GT(e.metrics.At("overshoot_penalty"), 0.0);  // pid-ga overshoots more than 5 % somewhere
}

TEST(TuningProblem, FailedSimulationIsAFinitePenaltyWithAStatus) {
  auto scenario = io::ShippedScenario("s1-tuning");
  scenario.integrator.max_rhs_calls = 100;  // every run hits the cap
  const TuningProblem p(sim::FindController("smc"), io::DefaultPlantParams(), scenario);
  const opt::Vector x = (p.GetBounds().lower + p.GetBounds().upper) / 2;
  const auto e = p.Evaluate(x);
  EXPECT_EQ(e.status, opt::EvalStatus::kSimulationFailed);
  EXPECT_EQ(e.cost, p.FailurePenalty());
  EXPECT_TRUE(std::isfinite(e.cost));
}

TEST(TuningProblem, EvaluationAllocatesNothing) {
  // An objective evaluation is an optimizer's hot path (docs/architecture.md, "The hot path"): after a warm-up per thread (the trajectory
  // and metric buffers reach their capacity), PID and SMC candidates allocate nothing at all, counted at malloc
  // level. LQR and H-infinity candidates allocate only in their gain synthesis (Eigen dynamic matrices and
  // LAPACKE workspaces, once per candidate); their simulation allocates nothing (tests/sim/closed_loop_test.cc).
  // Counts measured 2026-12-12: LQR 110, H-infinity about 2,100 per evaluation; bounded here so that a new
  // allocation in the simulation or the metrics (thousands of samples) would show.
  const auto plant = io::DefaultPlantParams();
  const auto scenario = io::ShippedScenario("s1-tuning");
  for (const char* name : {"pid-pso", "smc-pso", "lqr-pso", "hinf-pso", "so3-baseline"}) {
    const auto set = io::ResolveParameterSet(name);
    const TuningProblem problem(set.Of(), plant, scenario);
    const opt::Vector x = problem.GetBounds().Project(
        Eigen::Map<const opt::Vector>(set.values.data(), static_cast<Eigen::Index>(set.values.size())));
    const auto workspace = problem.MakeWorkspace();
    const opt::Evaluation warm = problem.Evaluate(x, workspace.get());
    ASSERT_EQ(warm.status, opt::EvalStatus::kOk) << name;
    const long before = g_allocations.load();
    const opt::Evaluation e = problem.Evaluate(x, workspace.get());
    const long allocations = g_allocations.load() - before;
    EXPECT_EQ(e.cost, warm.cost) << name;
    const std::string_view c = set.controller_name();
    if (c == "lqr") {
      EXPECT_LE(allocations, 200) << name;
    } else if (c == "hinf") {
      EXPECT_LE(allocations, 4000) << name;
    } else {
      EXPECT_EQ(allocations, 0) << name;  // pid, smc, so3: no synthesis step
    }
  }
}

// A D3 objective (24 azimuths of 35 s each) records each azimuth into the workspace's trajectory, so a warm
// workspace grows nothing: what one evaluation still allocates is a handful of small blocks (the candidate's
// prepared attitude law, the result's azimuth and status vectors, the scenario's description in the azimuth
// simulator, the summary's sectors): 6 for PID and SMC, measured 2026-12-17, against 435 when every sweep grew a
// trajectory of its own. Bounded at 8 so that a sweep that records into anything but the workspace shows.
TEST(TuningProblem, ASweepObjectiveRecordsIntoItsWorkspace) {
  for (const char* controller : {"pid", "smc"}) {
    const auto problem = MakeTuningProblem(controller, "d3-worst-tilt");
    const auto set = io::ResolveParameterSet(std::string(controller) + "-pso");
    const opt::Vector x = problem->GetBounds().Project(
        Eigen::Map<const opt::Vector>(set.values.data(), static_cast<Eigen::Index>(set.values.size())));
    const auto workspace = problem->MakeWorkspace();
    const opt::Evaluation warm = problem->Evaluate(x, workspace.get());
    ASSERT_EQ(warm.status, opt::EvalStatus::kOk) << controller;
    const long before = g_allocations.load();
    const opt::Evaluation e = problem->Evaluate(x, workspace.get());
    const long allocations = g_allocations.load() - before;
    EXPECT_EQ(e.cost, warm.cost) << controller;
    EXPECT_LE(allocations, 8) << controller;
  }
}

// The workspace is the only scratch (no thread-local state): a workspace warmed on one thread evaluates on
// another thread without allocating, for J and for an objective whose metrics are derived from a recorded
// response (d2-rmse: the D2 tracking metrics, into the workspace trajectory's own buffers).
TEST(TuningProblem, AWarmWorkspaceEvaluatesOnAnotherThreadWithoutAllocating) {
  for (const char* objective : {"j", "d2-rmse"}) {
    const auto problem = MakeTuningProblem("pid", objective);
    const auto set = io::ResolveParameterSet("pid-pso");
    const opt::Vector x = problem->GetBounds().Project(
        Eigen::Map<const opt::Vector>(set.values.data(), static_cast<Eigen::Index>(set.values.size())));
    const auto workspace = problem->MakeWorkspace();
    const opt::Evaluation warm = problem->Evaluate(x, workspace.get());  // this thread
    ASSERT_EQ(warm.status, opt::EvalStatus::kOk) << objective;
    long allocations = -1;
    opt::Evaluation e;
    std::thread other([&] {
      const long before = g_allocations.load();
      e = problem->Evaluate(x, workspace.get());
      allocations = g_allocations.load() - before;
    });
    other.join();
    EXPECT_EQ(e.cost, warm.cost) << objective;
    EXPECT_EQ(allocations, 0) << objective;
  }
}

TEST(TuningProblem, BatchesOnTwoPersistentWorkersAllocateNothingAfterTheFirst) {
  // The Evaluator keeps its worker threads and one workspace per worker for the whole run, so after the first
  // batch (which warms each workspace) an evaluation on either worker allocates nothing: all a batch
  // allocates is the vector of results it returns. Before the worker pool, a batch of 30 PID candidates on 2
  // threads cost about 400 allocations (fresh threads, and fresh buffers for each).
  const auto plant = io::DefaultPlantParams();
  const auto scenario = io::ShippedScenario("s1-tuning");
  for (const char* name : {"pid", "smc"}) {
    const TuningProblem problem(sim::FindController(name), plant, scenario);
    const opt::Bounds box = problem.GetBounds();
    std::mt19937_64 rng(7);
    std::vector<opt::Vector> xs;
    for (int i = 0; i < 8; ++i) {
      opt::Vector x(box.size());
      for (int k = 0; k < box.size(); ++k)
        x[k] = std::uniform_real_distribution<double>(box.lower[k], box.upper[k])(rng);
      xs.push_back(x);
    }
    opt::Evaluator evaluator(problem, 1000, 2, nullptr);
    evaluator.EvaluateBatch(xs);  // warms both workers' workspaces (dynamic scheduling: maybe not all)
    evaluator.EvaluateBatch(xs);
    const long before = g_allocations.load();
    for (int batch = 0; batch < 3; ++batch) evaluator.EvaluateBatch(xs);
    EXPECT_EQ(g_allocations.load() - before, 3) << name << ": one result vector per batch, nothing else";
  }
}

TEST(Metrics, InlineNamedValues) {
  opt::Metrics m;
  EXPECT_TRUE(m.empty());
  m.Set("tracking", 1.5);
  m.Set("rhs_calls", 10.0);
  m.Set("tracking", 2.5);  // overwrites
  ASSERT_EQ(m.size(), 2);
  EXPECT_EQ(m.At("tracking"), 2.5);
  EXPECT_FALSE(m.Find("gamma").has_value());
  std::vector<std::string> names;
  for (const auto& [name, value] : m) names.emplace_back(name);
  EXPECT_EQ(names, (std::vector<std::string>{"tracking", "rhs_calls"}));  // insertion order
  EXPECT_THROW(m.At("gamma"), InvalidInput);
  EXPECT_THROW(m.Set(std::string(opt::Metrics::kMaxNameLength + 1, 'x'), 1.0), InvalidInput);
  EXPECT_THROW(m.Set("", 1.0), InvalidInput);
  for (int i = 2; i < opt::Metrics::kCapacity; ++i) m.Set(fmt::format("m{}", i), i);
  EXPECT_EQ(m.size(), opt::Metrics::kCapacity);
  EXPECT_THROW(m.Set("one_too_many", 1.0), InvalidInput);
  const long before = g_allocations.load();
  opt::Metrics copy = m;
  copy.Set("tracking", 3.0);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(copy.At("m15"), 15.0);
}

TEST(TuningProblem, BoundsOfTable3AndChecks) {
  const auto plant = io::DefaultPlantParams();
  const auto scenario = io::ShippedScenario("s1-tuning");
  EXPECT_EQ(TuningBounds(sim::FindController("pid")).size(), 8);
  EXPECT_EQ(TuningBounds(sim::FindController("lqr")).size(), 12);
  EXPECT_EQ(TuningBounds(sim::FindController("hinf")).size(), 12);
  EXPECT_EQ(TuningBounds(sim::FindController("smc")).size(), 6);
  const auto smc = TuningBounds(sim::FindController("smc"));
  EXPECT_EQ(smc.lower[4], 100.0);
  EXPECT_EQ(smc.upper[4], 900.0);
  // Table 3 row by row, the outer gains first.
  const auto pid = TuningBounds(sim::FindController("pid"));
  const double lower[] = {2, 0.1, 0.5, 10, 0.5, 0.1, 0.1, 10}, upper[] = {40, 20, 20, 300, 12, 10, 6, 300};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(pid.lower[i], lower[i]) << i;
    EXPECT_EQ(pid.upper[i], upper[i]) << i;
  }
  EXPECT_EQ(TuningBounds(sim::FindController("hinf")).upper[3], 400.0);
  EXPECT_EQ(TuningBounds(sim::FindController("hinf")).upper[11], 3.0);
  EXPECT_EQ(TuningBounds(sim::FindController("lqr")).upper[11], 2.0);
  const TuningProblem p(sim::FindController("pid"), plant, scenario);
  EXPECT_EQ(p.Name(), "pid-pid");
  EXPECT_THROW(p.Evaluate(opt::Vector::Ones(3)), qtune::InvalidInput);
  opt::Vector x = p.GetBounds().lower;
  x[0] = std::nan("");
  EXPECT_EQ(p.Evaluate(x).status, opt::EvalStatus::kInvalidPoint);
  x = p.GetBounds().upper * 2.0;
  EXPECT_EQ(p.Evaluate(x).status, opt::EvalStatus::kInvalidPoint);
  // The PSO set lies inside the box: the problem gives exactly the objective of the set.
  const auto set = io::ResolveParameterSet("pid-pso");
  const opt::Vector v = Eigen::Map<const opt::Vector>(set.values.data(), long(set.values.size()));
  EXPECT_EQ(p.Evaluate(v).cost, EvaluateObjective(plant, set, scenario).cost);
}

TEST(Registry, ProblemsByName) {
  EXPECT_EQ(MakeProblem("smc")->ParameterNames().size(), 6u);
  EXPECT_EQ(MakeProblem("rosenbrock-5")->ParameterNames().size(), 5u);
  EXPECT_EQ(MakeProblem("sphere")->ParameterNames().size(), 2u);
  EXPECT_THROW(MakeProblem("mpc"), qtune::InvalidInput);
  EXPECT_THROW(MakeProblem("sphere-x"), qtune::InvalidInput);
}

TEST(TestFunctions, KnownOptimaShifted) {
  for (auto kind : {TestFunction::Kind::kSphere, TestFunction::Kind::kRosenbrock, TestFunction::Kind::kRastrigin,
                    TestFunction::Kind::kAckley}) {
    const opt::Vector shift = opt::Vector::LinSpaced(3, 0.3, 1.7);
    const TestFunction f(kind, 3, shift);
    EXPECT_NEAR(f.Evaluate(f.Optimum()).cost, 0.0, 1e-12) << f.Name();
    EXPECT_TRUE(f.GetBounds().Contains(f.Optimum()));
    opt::Vector off = f.Optimum();
    off[1] += 0.25;
    EXPECT_GT(f.Evaluate(off).cost, 1e-3) << f.Name();
  }
  // Rastrigin has local minima near the integers: f(1, 0) ~ 1.
  const TestFunction r(TestFunction::Kind::kRastrigin, 2);
  EXPECT_NEAR(r.Evaluate(opt::Vector::Unit(2, 0)).cost, 1.0, 1e-12);
}

}  // namespace
}  // namespace qtune::problems

namespace qtune::problems {
namespace {

TEST(ObjectiveSettings, ShippedFileIsThePapersWeights) {
  const ObjectiveSettings s = DefaultObjectiveSettings();
  const ObjectiveWeights paper;  // Sec. 2.5.2 as printed
  EXPECT_EQ(s.weights.w_position, paper.w_position);
  EXPECT_EQ(s.weights.w_attitude, paper.w_attitude);
  EXPECT_EQ(s.weights.lambda_iae, 0.5);
  EXPECT_EQ(s.weights.lambda_overshoot, 0.8);
  EXPECT_EQ(s.weights.lambda_settling, 0.6);
  EXPECT_EQ(s.weights.lambda_rate, 0.05);
  EXPECT_EQ(s.weights.overshoot_bar, 5.0);
  EXPECT_EQ(s.weights.settling_bar, 2.0);
  EXPECT_EQ(s.scenario, "s1-tuning");
}

TEST(ObjectiveSettings, BadFilesAreRejected) {
  const std::string file = ::testing::TempDir() + "/qtune_objective_bad.json";
  {
    std::ofstream f(file);
    f << R"({"kind": "j", "scenario": "s1-tuning", "w_position": [1, 1], "w_attitude": [1, 1, 1], "lambda_iae": 0.5,
             "lambda_overshoot": 0.8, "lambda_settling": 0.6, "lambda_rate": 0.05, "overshoot_bar_pct": 5,
             "settling_bar_s": 2, "failure_penalty": 1e6})";
  }
  try {
    LoadObjective(file);
    FAIL();
  } catch (const qtune::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("w_position"), std::string::npos);
  }
  {
    std::ofstream f(file);
    f << R"({"lambda_typo": 1})";
  }
  EXPECT_THROW(LoadObjective(file), qtune::InvalidInput);
  // A key given twice was accepted (the last won) while every other input file rejects it.
  {
    std::ofstream f(file);
    f << R"({"kind": "j", "scenario": "s1-tuning", "w_position": [1, 1, 1.2], "w_attitude": [0.6, 0.6, 1], "lambda_iae": 0.5,
             "lambda_overshoot": 0.8, "lambda_settling": 0.6, "lambda_rate": 0.05, "overshoot_bar_pct": 5,
             "settling_bar_s": 2, "failure_penalty": 1e6, "lambda_iae": 5.0})";
  }
  try {
    LoadObjective(file);
    FAIL() << "a duplicated key was accepted";
  } catch (const qtune::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("'lambda_iae' appears twice"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace qtune::problems
