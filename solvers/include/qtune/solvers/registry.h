// Optimizers by name: a table of descriptors the CLI, studies and `qtune list` read, so that a new optimizer is
// its own files plus one registration (a line in solvers/src/builtin_optimizers.cc, or a RegisterOptimizer
// call from a user's or a plug-in's code).
//
// Shipped: "rcga" and "pso" (the paper's Secs. 2.5.4 and 2.5.5, with its settings); "nlopt:<alg>" for every
// NLopt algorithm of nlopt_solver.h (globals crs2, isres, esch, direct-l, mlsl; locals bobyqa, sbplx,
// neldermead, cobyla, praxis), each also by its bare name (crs2 = nlopt:crs2); the refiners "ceres"
// (Levenberg-Marquardt), "ceres-dogleg" and "ipopt". And pipelines "GLOBAL+REFINER" (e.g. pso+bobyqa,
// rcga+ceres) of any registered global optimizer and any registered refiner, sharing one budget, 80 % global
// (pipeline.h).
//
// Thread safety: lookups (FindOptimizer, Optimizers, MakeSolver) may run on any thread; RegisterOptimizer takes
// a lock and must not race with a lookup of the same name (register at start-up). Registered descriptors live
// until the program exits, so the pointers returned stay valid.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/opt/solver.h"

namespace qtune::solvers {

struct OptimizerDescriptor {
  // How a pipeline may use it: a global optimizer explores the box from nothing (it may come first); a refiner
  // improves the best point found so far (it may come second, and cannot stand first).
  enum class Role { kGlobal, kRefiner };

  std::string name;                  // as --optimizer and study specs spell it: lower case, no '+' or space
  std::vector<std::string> aliases;  // other accepted spellings ("crs2" for "nlopt:crs2")
  Role role = Role::kGlobal;
  std::string description;           // one line for `qtune list` and --help: what it is, its defaults' source
  // A new solver with default options; called once per run (a solver object may be reused across runs, but
  // the registry never shares one). Must not be empty.
  std::function<std::unique_ptr<opt::Solver>()> make;
};

// Adds an optimizer. Throws qtune::InvalidInput for an empty name or factory, a name or alias with '+',
// white space or upper case, or one that is already registered (as a name or an alias).
const OptimizerDescriptor& RegisterOptimizer(OptimizerDescriptor descriptor);
// Every registered optimizer: the shipped ones in their table's order, then the registered ones.
std::vector<const OptimizerDescriptor*> Optimizers();
// By name or alias; nullptr when unknown.
const OptimizerDescriptor* FindOptimizer(std::string_view name);

// A solver by name, alias or pipeline GLOBAL+REFINER. Throws qtune::InvalidInput naming the registered
// optimizers for an unknown name, and for a malformed pipeline (a refiner first, a global second, more than two
// stages).
std::unique_ptr<opt::Solver> MakeSolver(std::string_view name);
// The registered names (not the aliases), in the order of Optimizers().
std::vector<std::string> SolverNames();

}  // namespace qtune::solvers
