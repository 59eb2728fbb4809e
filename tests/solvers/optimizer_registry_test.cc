// The optimizer registry (qtune/solvers/registry.h): a test-only optimizer added by one RegisterOptimizer call is
// made by name and alias, used as either stage of a pipeline according to its role, listed with its description,
// and runs under qtune's budget; malformed registrations are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>

#include "qtune/core/error.h"
#include "qtune/problems/test_functions.h"
#include "qtune/solvers/registry.h"

namespace qtune::solvers {
namespace {

// Evaluates the box's lower corner, then its centre, until the budget is used: a known, seed-free sequence.
class CornerThenCentre : public opt::Solver {
 public:
  std::string Name() const override { return "test-corner"; }

 private:
  void DoSolve(opt::Evaluator& evaluator, const opt::SolveOptions&, opt::SolveResult* result) const override {
    const opt::Bounds& b = evaluator.bounds();
    for (long i = 0; !evaluator.Exhausted(); ++i) {
      if (!evaluator.Evaluate(i == 0 ? b.lower : opt::Vector(0.5 * (b.lower + b.upper)))) break;
    }
    result->iterations = 1;
  }
};

const OptimizerDescriptor& TestOptimizer() {
  static const OptimizerDescriptor& d = RegisterOptimizer(
      {"test-corner", {"corner"}, OptimizerDescriptor::Role::kGlobal, "the box's corner, then its centre (a test)",
       [] { return std::make_unique<CornerThenCentre>(); }});
  return d;
}

opt::SolveOptions Budget(long budget) {
  opt::SolveOptions o;
  o.budget = budget;
  o.seed = 1;
  o.population = 4;
  return o;
}

TEST(OptimizerRegistry, ARegisteredOptimizerIsMadeByNameAndAliasAndListed) {
  const OptimizerDescriptor& d = TestOptimizer();
  EXPECT_EQ(FindOptimizer("test-corner"), &d);
  EXPECT_EQ(FindOptimizer("corner"), &d);
  EXPECT_EQ(MakeSolver("corner")->Name(), "test-corner");
  const auto names = SolverNames();
  EXPECT_EQ(names.back(), "test-corner") << "registered after the shipped ones";
  EXPECT_EQ(std::count(names.begin(), names.end(), "corner"), 0) << "aliases are not names";
  // Unknown names list what is registered, the new one included.
  try {
    MakeSolver("nonesuch");
    FAIL() << "no exception";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("test-corner"), std::string::npos) << e.what();
  }

  const problems::TestFunction sphere(problems::TestFunction::Kind::kSphere, 2);
  const opt::SolveResult r = MakeSolver("test-corner")->Solve(sphere, Budget(5));
  EXPECT_EQ(r.evaluations, 5) << "the budget is exact";
  EXPECT_EQ(r.best.cost, 0.0) << "the centre of the sphere's box is its optimum";
}

TEST(OptimizerRegistry, RolesDecideThePipelineStages) {
  TestOptimizer();
  const problems::TestFunction sphere(problems::TestFunction::Kind::kSphere, 2);
  const opt::SolveResult r = MakeSolver("corner+bobyqa")->Solve(sphere, Budget(40));
  EXPECT_EQ(r.evaluations, 40);
  EXPECT_NE(MakeSolver("corner+bobyqa")->Name().find("test-corner"), std::string::npos);
  // A global is no second stage, and the refiners' list in the message comes from the registry.
  try {
    MakeSolver("pso+corner");
    FAIL() << "no exception";
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("must be a refiner (nlopt:bobyqa"), std::string::npos) << what;
    EXPECT_NE(what.find("ipopt"), std::string::npos) << what;
  }
  EXPECT_THROW(MakeSolver("bobyqa+pso"), InvalidInput);  // a refiner first
  try {
    MakeSolver("nonesuch+pso");
    FAIL() << "no exception";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(std::string(e.what()).rfind("unknown optimizer 'nonesuch'", 0), 0u) << e.what();
  }
  // Every shipped refiner is one, every shipped global is not.
  for (const OptimizerDescriptor* o : Optimizers()) {
    const bool refiner = o->role == OptimizerDescriptor::Role::kRefiner;
    const std::string pipeline = "pso+" + o->name;
    if (refiner) {
      EXPECT_NO_THROW(MakeSolver(pipeline)) << pipeline;
    } else {
      EXPECT_THROW(MakeSolver(pipeline), InvalidInput) << pipeline;
    }
    EXPECT_FALSE(o->description.empty()) << o->name;
  }
}

TEST(OptimizerRegistry, MalformedRegistrationsAreRefused) {
  TestOptimizer();
  auto make = [] { return std::make_unique<CornerThenCentre>(); };
  using Role = OptimizerDescriptor::Role;
  EXPECT_THROW(RegisterOptimizer({"", {}, Role::kGlobal, "x", make}), InvalidInput);
  EXPECT_THROW(RegisterOptimizer({"a+b", {}, Role::kGlobal, "x", make}), InvalidInput);
  EXPECT_THROW(RegisterOptimizer({"Upper", {}, Role::kGlobal, "x", make}), InvalidInput);
  EXPECT_THROW(RegisterOptimizer({"has space", {}, Role::kGlobal, "x", make}), InvalidInput);
  EXPECT_THROW(RegisterOptimizer({"no-factory", {}, Role::kGlobal, "x", {}}), InvalidInput);
  EXPECT_THROW(RegisterOptimizer({"pso", {}, Role::kGlobal, "x", make}), InvalidInput) << "a shipped name";
  EXPECT_THROW(RegisterOptimizer({"fresh", {"crs2"}, Role::kGlobal, "x", make}), InvalidInput) << "a shipped alias";
  EXPECT_THROW(RegisterOptimizer({"corner", {}, Role::kGlobal, "x", make}), InvalidInput) << "a registered alias";
  EXPECT_EQ(FindOptimizer("fresh"), nullptr) << "a refused registration leaves nothing behind";
}

}  // namespace
}  // namespace qtune::solvers
