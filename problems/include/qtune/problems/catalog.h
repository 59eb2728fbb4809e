// qtune's problems by name, for code that runs them by name: a study (lib/study's Catalog), the paper's
// reproduction (reproduction.h), `qtune optimize --problem`, `qtune study run`.
//
// The optimizers are the caller's: problems/ and solvers/ are peers (both sit on lib/opt, neither sees the
// other), so a catalog is given its optimizer factory, which for qtune's registered optimizers is
// solvers::MakeSolver (qtune/solvers/registry.h). A test can give it its own.
//
// Thread safety: the catalog's functions may be called from any thread once the registries they read
// (controllers, objectives, optimizers) are no longer being added to.
#pragma once

#include <functional>
#include <memory>
#include <string_view>

#include "qtune/opt/problem.h"
#include "qtune/opt/solver.h"
#include "qtune/sim/controller.h"
#include "qtune/study/study.h"

namespace qtune::problems {

// Makes an optimizer by its registered name; throws qtune::InvalidInput for an unknown one.
using SolverFactory = std::function<std::unique_ptr<opt::Solver>(std::string_view name)>;

// The budget of a problem named as MakeProblem takes it when a study gives none: its controller's paper
// budget for a tuning family (Sec. 2.5.3 of the paper: 600 evaluations, 300 for H-infinity), whatever the
// objective and scenario; 600 for anything else (the test functions), as `qtune optimize`.
long DefaultBudget(std::string_view problem_name);

// The catalog of qtune's problems (MakeProblem's names: "pid", "so3:d2-rmse@d1", "sphere-4", ...) with
// DefaultBudget, and the optimizers of `make_solver`. Throws std::invalid_argument if make_solver is empty.
study::Catalog StudyCatalog(SolverFactory make_solver);

// The controller a problem tunes (TuningProblem::controller()), or nullptr for a problem that tunes none (a
// test function, a user's own problem).
const sim::Controller* TunedController(const opt::Problem& problem);

}  // namespace qtune::problems
