// Tests of the gradient-based refiners, CeresRefiner (trust region on the residual r = sqrt(f), LM and dogleg)
// and IpoptRefiner (interior point, L-BFGS), through the opt::Solver contract: known optima from a start near
// (not at) them within stated budgets, budget exactness with the finite-difference probes counted, determinism
// across thread counts, bounds, exceptions thrown inside the libraries' callbacks, pipelines (a shared
// Evaluator with a stage limit), negative costs (Ceres) and option validation.
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "qtune/core/error.h"
#include "qtune/opt/solver.h"
#include "qtune/problems/test_functions.h"
#include "qtune/solvers/ceres_refiner.h"
#include "qtune/solvers/ipopt_refiner.h"
#include "../../solvers/src/refiner_support.h"  // the probes, tested directly

namespace qtune::solvers {
namespace {

using problems::TestFunction;
using Kind = TestFunction::Kind;

// Records everything a run reports.
class CountingSink : public opt::TraceSink {
 public:
  void OnEvaluation(const opt::TraceRow& row) override { rows.push_back(row); }
  void OnIteration(const opt::IterationRecord& r) override { iterations.push_back(r); }
  void OnFinish(const opt::SolveResult&) override { ++finished; }
  std::vector<opt::TraceRow> rows;
  std::vector<opt::IterationRecord> iterations;
  int finished = 0;
};

// Wraps a problem: its own box (the optimum may lie outside it), a cost offset, a call counter (every call the
// problem sees, whoever makes it) and, optionally, an exception from the `throw_at`-th call on (0-based).
class Wrapped : public opt::Problem {
 public:
  Wrapped(TestFunction f, opt::Bounds box, double offset = 0.0, long throw_at = -1)
      : f_(std::move(f)), box_(std::move(box)), offset_(offset), throw_at_(throw_at) {}
  explicit Wrapped(TestFunction f, long throw_at = -1)
      : Wrapped(f, f.GetBounds(), 0.0, throw_at) {}
  std::string Name() const override { return "wrapped " + f_.Name(); }
  opt::Bounds GetBounds() const override { return box_; }
  std::vector<std::string> ParameterNames() const override { return f_.ParameterNames(); }
  long calls() const { return calls_.load(); }

 private:
  opt::Evaluation DoEvaluate(const opt::Vector& x) const override {
    const long call = calls_.fetch_add(1);
    if (throw_at_ >= 0 && call >= throw_at_) throw std::runtime_error("problem bug");
    opt::Evaluation e = f_.Evaluate(x);
    e.cost += offset_;
    return e;
  }
  TestFunction f_;
  opt::Bounds box_;
  double offset_;
  long throw_at_;
  mutable std::atomic<long> calls_{0};
};

// Throws from its `throw_at`-th OnIteration on: a buggy trace sink, called from inside the libraries.
class ThrowingSink : public opt::TraceSink {
 public:
  explicit ThrowingSink(int throw_at) : throw_at_(throw_at) {}
  void OnIteration(const opt::IterationRecord&) override {
    if (++seen_ > throw_at_) throw std::runtime_error("sink bug");
  }

 private:
  int throw_at_;
  int seen_ = 0;
};

// Rosenbrock-4 taking about a millisecond per evaluation, for the time limit.
class Slow : public opt::Problem {
 public:
  std::string Name() const override { return "slow"; }
  opt::Bounds GetBounds() const override { return f_.GetBounds(); }
  std::vector<std::string> ParameterNames() const override { return f_.ParameterNames(); }

 private:
  opt::Evaluation DoEvaluate(const opt::Vector& x) const override {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return f_.Evaluate(x);
  }
  TestFunction f_{Kind::kRosenbrock, 4};
};

opt::SolveOptions Options(long budget, const opt::Vector& start, int threads = 1) {
  opt::SolveOptions o;
  o.budget = budget;
  o.threads = threads;
  o.initial_points = {start};
  return o;
}

opt::Vector Vec(std::initializer_list<double> v) {
  opt::Vector x(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double e : v) x[i++] = e;
  return x;
}

// Sphere-4 with its optimum shifted to s (not the origin); the start s + d, |d| ~ 1.4.
const opt::Vector kSphereOptimum = Vec({1.3, -0.7, 2.1, 0.4});
const opt::Vector kSphereStart = kSphereOptimum + Vec({0.8, 0.5, -0.6, 0.9});
// Rosenbrock-2 with its optimum shifted from (1, 1) to s = (1.5, 0.5); the start s + (-0.4, 0.3) is off the
// valley floor (f = 22.5 there).
const opt::Vector kRosenOptimum = Vec({1.5, 0.5});
const opt::Vector kRosenStart = kRosenOptimum + Vec({-0.4, 0.3});

// ---------------------------------------------------------------------------------------------------------
// Cases common to both refiners: one parameterized suite, instantiated as Ceres/... and Ipopt/....

struct RefinerCase {
  std::string name;
  long sphere_budget;  // sphere-4 to f < 1e-8 within this budget
  long rosen_budget;   // Rosenbrock-2 to f < 1e-6 within this budget
};

std::unique_ptr<opt::Solver> Make(const std::string& name) {
  if (name == "ceres-lm") return std::make_unique<CeresRefiner>();
  if (name == "ceres-dogleg") {
    CeresRefinerOptions o;
    o.strategy = CeresRefinerOptions::Strategy::kDogleg;
    return std::make_unique<CeresRefiner>(o);
  }
  if (name == "ipopt") return std::make_unique<IpoptRefiner>();
  throw std::invalid_argument("unknown refiner " + name);
}

void PrintTo(const RefinerCase& c, std::ostream* os) { *os << c.name; }

class GradientRefiner : public ::testing::TestWithParam<RefinerCase> {};

// Measured (this build): ceres-lm and ceres-dogleg reach sphere f < 1e-8 after 6 evaluations (one Polyak step:
// exact on a sphere) and converge after 23-25; Rosenbrock f < 1e-6 after 28. Ipopt: sphere converges after 39,
// Rosenbrock f < 1e-6 after 35 (converged after 262). The budgets leave a wide margin.
TEST_P(GradientRefiner, ReachesSphereOptimum) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  TestFunction sphere(Kind::kSphere, 4, kSphereOptimum);
  const opt::SolveResult r = solver->Solve(sphere, Options(GetParam().sphere_budget, kSphereStart));
  EXPECT_LT(r.best.cost, 1e-8) << r.message;
  EXPECT_LT((r.best_x - kSphereOptimum).norm(), 1e-4);
  EXPECT_LE(r.evaluations, GetParam().sphere_budget);
  EXPECT_EQ(r.termination, opt::Termination::kConverged) << r.message;
  EXPECT_EQ(r.solver, GetParam().name);
  EXPECT_GT(r.iterations, 0);
}

TEST_P(GradientRefiner, ReachesRosenbrockOptimum) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  TestFunction rosen(Kind::kRosenbrock, 2, kRosenOptimum);
  const opt::SolveResult r = solver->Solve(rosen, Options(GetParam().rosen_budget, kRosenStart));
  EXPECT_LT(r.best.cost, 1e-6) << r.message;
  EXPECT_LT((r.best_x - kRosenOptimum).norm(), 1e-2);
  EXPECT_LE(r.evaluations, GetParam().rosen_budget);
}

// Every evaluation goes through the Evaluator: trace rows == SolveResult::evaluations == the calls the problem
// saw, never more than the budget, finite-difference probes included. Budget 23 on Rosenbrock-4 (a gradient
// costs 5) does not divide into gradients; every budget 1..40 is also checked, with at most n = 4 left unused
// (the refiners refuse a batch they cannot finish rather than start it).
TEST_P(GradientRefiner, BudgetIsExactWithProbesCounted) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  const opt::Vector start = opt::Vector::Constant(4, -0.5);
  {
    Wrapped rosen(TestFunction(Kind::kRosenbrock, 4));
    CountingSink sink;
    const opt::SolveResult r = solver->Solve(rosen, Options(23, start), &sink);
    EXPECT_EQ(static_cast<long>(sink.rows.size()), r.evaluations);
    EXPECT_EQ(rosen.calls(), r.evaluations);
    EXPECT_LE(r.evaluations, 23);
    EXPECT_GE(r.evaluations, 23 - 4);
    EXPECT_EQ(r.termination, opt::Termination::kBudgetExhausted) << r.message;
    for (std::size_t i = 0; i < sink.rows.size(); ++i) EXPECT_EQ(sink.rows[i].index, static_cast<long>(i));
    // The first batch: the start point, then its 4 forward-difference probes, each one coordinate off it.
    ASSERT_GE(sink.rows.size(), 5u);
    for (int j = 0; j < 4; ++j) {
      const opt::Vector d = sink.rows[static_cast<std::size_t>(j) + 1].x - sink.rows[0].x;
      EXPECT_GT(std::abs(d[j]), 0.0);
      EXPECT_LT(std::abs(d[j]), 1e-6);
      EXPECT_EQ(d.cwiseAbs().sum(), std::abs(d[j]));
    }
    EXPECT_FALSE(sink.iterations.empty());
    EXPECT_EQ(sink.finished, 1);
  }
  for (long budget = 1; budget <= 40; ++budget) {
    Wrapped rosen(TestFunction(Kind::kRosenbrock, 4));
    CountingSink sink;
    const opt::SolveResult r = solver->Solve(rosen, Options(budget, start), &sink);
    EXPECT_EQ(static_cast<long>(sink.rows.size()), r.evaluations) << "budget " << budget;
    EXPECT_EQ(rosen.calls(), r.evaluations) << "budget " << budget;
    EXPECT_LE(r.evaluations, budget);
    EXPECT_GE(r.evaluations, std::min(budget, budget - 4)) << "budget " << budget;
    EXPECT_GE(r.evaluations, 1);
    EXPECT_EQ(r.termination, opt::Termination::kBudgetExhausted) << "budget " << budget << ": " << r.message;
  }
}

// The probe batches are evaluated in parallel and recorded in index order: the same run, bit for bit, whatever
// the thread count.
TEST_P(GradientRefiner, TracesIdenticalAcrossThreadCounts) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  TestFunction rosen(Kind::kRosenbrock, 4);
  auto run = [&](int threads) {
    CountingSink sink;
    solver->Solve(rosen, Options(150, opt::Vector::Constant(4, -0.5), threads), &sink);
    return sink;
  };
  const CountingSink one = run(1);
  for (int threads : {2, 3}) {
    const CountingSink other = run(threads);
    ASSERT_EQ(one.rows.size(), other.rows.size()) << threads << " threads";
    for (std::size_t i = 0; i < one.rows.size(); ++i) {
      EXPECT_EQ(one.rows[i].x, other.rows[i].x) << "row " << i;
      EXPECT_EQ(one.rows[i].evaluation.cost, other.rows[i].evaluation.cost) << "row " << i;
      EXPECT_EQ(one.rows[i].best_cost, other.rows[i].best_cost) << "row " << i;
    }
    ASSERT_EQ(one.iterations.size(), other.iterations.size());
    for (std::size_t i = 0; i < one.iterations.size(); ++i) {
      EXPECT_EQ(one.iterations[i].note, other.iterations[i].note);
      EXPECT_EQ(one.iterations[i].evaluations_used, other.iterations[i].evaluations_used);
    }
  }
  EXPECT_LE(one.rows.size(), 150u);
  EXPECT_GE(one.rows.size(), 150u - 4u);  // the budget ended the run, at most n = 4 left unused
}

// Sphere-4 with its optimum (1, 0, -2, 0.2) partly outside the box [-1, 0.5]^4: the solution is
// (0.5, 0, -1, 0.2), on the upper bound in x0 and the lower bound in x2. Every evaluated point, probes included,
// lies in the box. Ceres projects onto the box, so its bounds are met exactly; Ipopt (interior point, no bound
// relaxation) approaches them from inside.
TEST_P(GradientRefiner, RespectsBounds) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  const opt::Bounds box{opt::Vector::Constant(4, -1.0), opt::Vector::Constant(4, 0.5)};
  Wrapped boxed(TestFunction(Kind::kSphere, 4, Vec({1.0, 0.0, -2.0, 0.2})), box);
  CountingSink sink;
  const opt::SolveResult r = solver->Solve(boxed, Options(400, Vec({-0.3, 0.3, 0.1, -0.4})), &sink);
  const opt::Vector expected = Vec({0.5, 0.0, -1.0, 0.2});
  EXPECT_LT((r.best_x - expected).cwiseAbs().maxCoeff(), 1e-6) << r.message;
  EXPECT_NEAR(r.best.cost, 0.25 + 1.0, 1e-5);
  for (const opt::TraceRow& row : sink.rows) EXPECT_TRUE(box.Contains(row.x)) << "row " << row.index;
  if (GetParam().name != "ipopt") {
    EXPECT_EQ(r.best_x[0], 0.5);
    EXPECT_EQ(r.best_x[2], -1.0);
  }
}

// An exception from the problem, thrown inside the library's callback (Ceres' CostFunction::Evaluate, Ipopt's
// eval_f / eval_grad_f), is caught, stops the library and comes out of Solve; with one thread the problem sees
// no call after the throwing one (the library was stopped). With two threads, the batch stops too.
TEST_P(GradientRefiner, ProblemExceptionPropagatesOutOfSolve) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  for (long throw_at : {0L, 3L, 8L, 40L}) {
    for (int threads : {1, 2}) {
      Wrapped rosen(TestFunction(Kind::kRosenbrock, 4), throw_at);
      EXPECT_THROW(solver->Solve(rosen, Options(500, opt::Vector::Constant(4, -0.5), threads)), std::runtime_error)
          << "throw_at " << throw_at << ", " << threads << " threads";
      if (threads == 1) {
        EXPECT_EQ(rosen.calls(), throw_at + 1) << "throw_at " << throw_at;
      }
    }
  }
}

// The same for an exception from the trace sink's OnIteration (called from the iteration callbacks).
TEST_P(GradientRefiner, SinkExceptionPropagatesOutOfSolve) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  TestFunction rosen(Kind::kRosenbrock, 4);
  ThrowingSink sink(2);
  EXPECT_THROW(solver->Solve(rosen, Options(500, opt::Vector::Constant(4, -0.5)), &sink), std::runtime_error);
}

// A pipeline: a global stage has evaluated points on the shared Evaluator; the refiner continues from its best
// (no initial point given), whose cost is known, so its first batch is the n probes alone, and it stops at the
// stage limit.
TEST_P(GradientRefiner, ContinuesFromTheEvaluatorsBestWithinTheStageLimit) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  TestFunction rosen(Kind::kRosenbrock, 2, kRosenOptimum);
  CountingSink sink;
  opt::Evaluator evaluator(rosen, 1000, 1, &sink);
  evaluator.Evaluate(kRosenOptimum + Vec({2.0, 3.0}));
  evaluator.Evaluate(kRosenStart);  // the best so far
  ASSERT_EQ(evaluator.best_x(), kRosenStart);
  evaluator.SetStageLimit(evaluator.used() + 100);
  opt::SolveOptions options;
  options.budget = 1000;
  opt::SolveResult result;
  solver->SolveOn(evaluator, options, &result);
  EXPECT_LE(evaluator.used(), 102);
  EXPECT_EQ(result.evaluations, evaluator.used());
  EXPECT_LT(result.best.cost, 1e-6) << result.message;
  ASSERT_GE(sink.rows.size(), 4u);
  for (int j = 0; j < 2; ++j) {  // rows 2, 3: the probes of the start, the start itself not re-evaluated
    const opt::Vector d = sink.rows[static_cast<std::size_t>(j) + 2].x - kRosenStart;
    EXPECT_GT(std::abs(d[j]), 0.0) << j;
    EXPECT_EQ(d.cwiseAbs().sum(), std::abs(d[j])) << j;
  }
}

// The wall-clock limit stops the run between evaluations (the Evaluator refuses once it has passed; the
// iteration callbacks see it): kTimeLimit, well inside the budget.
TEST_P(GradientRefiner, StopsAtTheTimeLimit) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  Slow slow;
  CountingSink sink;
  opt::SolveOptions options = Options(100000, opt::Vector::Constant(4, -0.5));
  options.time_limit_s = 0.05;
  const opt::SolveResult r = solver->Solve(slow, options, &sink);
  EXPECT_EQ(r.termination, opt::Termination::kTimeLimit) << r.message;
  EXPECT_LT(r.evaluations, 1000);
  EXPECT_GT(r.evaluations, 5);
  EXPECT_EQ(static_cast<long>(sink.rows.size()), r.evaluations);
  EXPECT_LT(r.wall_time_s, 1.0);
}

std::string CaseName(const ::testing::TestParamInfo<RefinerCase>& info) {
  std::string s = info.param.name;
  for (char& c : s) {
    if (c == '-') c = '_';
  }
  return s;
}

// A sphere whose half-space x0 > 0.5 fails (a simulation that blows up, say): the failure penalty is not a cost.
// The constrained optimum is (0.5, 0.2), f = 0.04. Before the refiners read EvalStatus they differentiated the
// penalty whenever a probe fell in the failing region (a gradient ~ 1e14).
class FailingHalfSpace : public opt::Problem {
 public:
  std::string Name() const override { return "failing-half-space"; }
  opt::Bounds GetBounds() const override { return {opt::Vector::Zero(2), opt::Vector::Ones(2)}; }
  std::vector<std::string> ParameterNames() const override { return {"x0", "x1"}; }
  double FailurePenalty() const override { return 1e6; }
  mutable std::atomic<long> failed{0};

 private:
  opt::Evaluation DoEvaluate(const opt::Vector& x) const override {
    opt::Evaluation e;
    if (x[0] > 0.5) {
      ++failed;
      e.cost = FailurePenalty();
      e.status = opt::EvalStatus::kSimulationFailed;
      return e;
    }
    e.cost = (x[0] - 0.7) * (x[0] - 0.7) + (x[1] - 0.2) * (x[1] - 0.2);
    return e;
  }
};

TEST_P(GradientRefiner, AFailedEvaluationIsNotACostToDifferentiate) {
  const std::unique_ptr<opt::Solver> solver = Make(GetParam().name);
  const FailingHalfSpace problem;
  const opt::SolveResult r = solver->Solve(problem, Options(120, Vec({0.3, 0.5})));
  EXPECT_EQ(r.best.status, opt::EvalStatus::kOk);
  EXPECT_LE(r.best_x[0], 0.5);
  // From 0.13 at the start (0.3, 0.5). Measured: Ceres (trust region: the step is rejected) and Ipopt (line
  // search: it backtracks on an evaluation error) both walk to the hidden boundary at about (0.5, 0.35), 0.0625,
  // and stall there: their steps point into the failing region they cannot see. No failed point is ever taken
  // as a best, and no penalty enters a gradient (RefinerProbes below).
  EXPECT_LT(r.best.cost, 0.0626) << r.message;
  EXPECT_GT(problem.failed.load(), 0);  // the failing region was met
}

TEST(RefinerProbes, AFailedProbeIsReplacedByTheMirroredOneAndAFailedBaseHasNoDerivative) {
  const FailingHalfSpace problem;
  opt::Evaluator evaluator(problem, 20, 1, nullptr);
  internal::CostCache cache;
  internal::Probes probes;
  const opt::Vector x = Vec({0.5 - 1e-9, 0.5});
  ASSERT_EQ(internal::EvaluateProbes(evaluator, x, {}, cache, &probes), internal::ProbeResult::kOk);
  EXPECT_LT(probes.step[0], 0.0);  // the backward difference
  const double dfdx0 = (probes.cost[0] - probes.base_cost) / probes.step[0];
  EXPECT_NEAR(dfdx0, 2.0 * (x[0] - 0.7), 1e-5);
  EXPECT_NEAR((probes.cost[1] - probes.base_cost) / probes.step[1], 2.0 * (0.5 - 0.2), 1e-5);
  EXPECT_EQ(evaluator.used(), 4);  // base, two probes, one mirror
  // At a failing point: no derivative, and the cached failure is not re-evaluated.
  const opt::Vector bad = Vec({0.75, 0.5});
  EXPECT_EQ(internal::EvaluateProbes(evaluator, bad, {}, cache, &probes), internal::ProbeResult::kFailed);
  EXPECT_EQ(internal::EvaluateProbes(evaluator, bad, {}, cache, &probes), internal::ProbeResult::kFailed);
  EXPECT_EQ(evaluator.used(), 4 + 3);
}

INSTANTIATE_TEST_SUITE_P(Ceres, GradientRefiner,
                         ::testing::Values(RefinerCase{"ceres-lm", 60, 200}, RefinerCase{"ceres-dogleg", 60, 200}),
                         CaseName);
INSTANTIATE_TEST_SUITE_P(Ipopt, GradientRefiner, ::testing::Values(RefinerCase{"ipopt", 60, 200}), CaseName);

// ---------------------------------------------------------------------------------------------------------
// Refiner-specific cases.

// The classic start (-1.2, 1) of Rosenbrock-2, far along the curved valley: Ipopt (L-BFGS) needs 89 evaluations
// for f < 1e-6 (measured); budget 600. (The Ceres refiner, a first-order method here, needs ~16000: see its
// header.)
TEST(IpoptRefiner, ReachesRosenbrockFromTheClassicStart) {
  TestFunction rosen(Kind::kRosenbrock, 2);
  const opt::SolveResult r = IpoptRefiner().Solve(rosen, Options(600, Vec({-1.2, 1.0})));
  EXPECT_LT(r.best.cost, 1e-6) << r.message;
  EXPECT_EQ(r.termination, opt::Termination::kConverged) << r.message;
}

TEST(IpoptRefiner, AdaptiveMuStrategyAlsoConverges) {
  IpoptRefinerOptions o;
  o.mu_strategy = IpoptRefinerOptions::MuStrategy::kAdaptive;
  TestFunction rosen(Kind::kRosenbrock, 2, kRosenOptimum);
  const opt::SolveResult r = IpoptRefiner(o).Solve(rosen, Options(400, kRosenStart));
  EXPECT_LT(r.best.cost, 1e-6) << r.message;
}

TEST(IpoptRefiner, ValidatesOptions) {
  auto bad = [](auto mutate) {
    IpoptRefinerOptions o;
    mutate(o);
    EXPECT_THROW(IpoptRefiner{o}, InvalidInput);
  };
  bad([](IpoptRefinerOptions& o) { o.tol = 0.0; });
  bad([](IpoptRefinerOptions& o) { o.acceptable_tol = 1e-12; });
  bad([](IpoptRefinerOptions& o) { o.acceptable_iter = -1; });
  bad([](IpoptRefinerOptions& o) { o.max_iter = -1; });
  bad([](IpoptRefinerOptions& o) { o.limited_memory_max_history = 0; });
  bad([](IpoptRefinerOptions& o) { o.fd_relative_step = std::nan(""); });
  bad([](IpoptRefinerOptions& o) { o.fd_range_fraction = -1.0; });
  EXPECT_NO_THROW(IpoptRefiner{});
}

// A problem whose cost can be negative (sphere - 1, minimum -1). With the default cost_floor 0 the residual is
// clamped to 0 below the floor: no NaN, a finite result, and the message says so. With cost_floor -1 (a known
// lower bound) the minimum is found.
TEST(CeresRefiner, NegativeCostsAreClampedOrShiftedByTheFloor) {
  const opt::Vector optimum = Vec({0.5, -0.5});
  Wrapped shifted(TestFunction(Kind::kSphere, 2, optimum), TestFunction(Kind::kSphere, 2, optimum).GetBounds(),
                  -1.0);
  const opt::Vector start = optimum + Vec({1.5, -1.0});
  {
    const opt::SolveResult r = CeresRefiner().Solve(shifted, Options(200, start));
    EXPECT_TRUE(std::isfinite(r.best.cost));
    EXPECT_LE(r.best.cost, 0.0);
    EXPECT_NE(r.message.find("clamped"), std::string::npos) << r.message;
  }
  {
    CeresRefinerOptions o;
    o.cost_floor = -1.0;
    const opt::SolveResult r = CeresRefiner(o).Solve(shifted, Options(200, start));
    EXPECT_LT(r.best.cost, -1.0 + 1e-8) << r.message;
    EXPECT_EQ(r.message.find("clamped"), std::string::npos) << r.message;
  }
}

TEST(CeresRefiner, NamesAndValidatesOptions) {
  EXPECT_EQ(CeresRefiner().Name(), "ceres-lm");
  CeresRefinerOptions dogleg;
  dogleg.strategy = CeresRefinerOptions::Strategy::kDogleg;
  EXPECT_EQ(CeresRefiner(dogleg).Name(), "ceres-dogleg");
  auto bad = [](auto mutate) {
    CeresRefinerOptions o;
    mutate(o);
    EXPECT_THROW(CeresRefiner{o}, InvalidInput);
  };
  bad([](CeresRefinerOptions& o) { o.function_tolerance = 0.0; });
  bad([](CeresRefinerOptions& o) { o.gradient_tolerance = -1.0; });
  bad([](CeresRefinerOptions& o) { o.parameter_tolerance = std::nan(""); });
  bad([](CeresRefinerOptions& o) { o.fd_relative_step = 0.0; });
  bad([](CeresRefinerOptions& o) { o.fd_range_fraction = 0.0; });
  bad([](CeresRefinerOptions& o) { o.cost_floor = INFINITY; });
}

// A budget too small for one gradient (n + 1 = 5): the start point alone is evaluated, nothing else.
TEST(CeresRefiner, BudgetBelowOneGradientEvaluatesTheStartOnly) {
  TestFunction sphere(Kind::kSphere, 4, kSphereOptimum);
  for (const std::string name : {"ceres-lm", "ipopt"}) {
    const opt::SolveResult r = Make(name)->Solve(sphere, Options(4, kSphereStart));
    EXPECT_EQ(r.evaluations, 1) << name;
    EXPECT_EQ(r.best_x, kSphereStart) << name;
    EXPECT_EQ(r.termination, opt::Termination::kBudgetExhausted) << name;
  }
}

}  // namespace
}  // namespace qtune::solvers
