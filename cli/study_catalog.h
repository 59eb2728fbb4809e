// The catalog of qtune's own problems and optimizers, for lib/study: the names `qtune optimize` accepts
// (problems::MakeProblem: "pid", "so3:d2-rmse", "sphere-4", ...; solvers::MakeSolver).
#pragma once

#include <string_view>

#include "qtune/problems/tuning.h"
#include "qtune/sim/controller.h"
#include "qtune/solvers/registry.h"
#include "qtune/study/study.h"

namespace qtune::cli {

inline study::Catalog QtuneCatalog() {
  study::Catalog c;
  c.make_problem = [](std::string_view name) { return problems::MakeProblem(name); };
  c.make_solver = [](std::string_view name) { return solvers::MakeSolver(name); };
  // A tuning family's budget is its controller's (Sec. 2.5.3: 600 evaluations, 300 for H-infinity), whatever the
  // objective; test functions 600 as `qtune optimize`.
  c.default_budget = [](std::string_view name) -> long {
    const sim::Controller* controller = sim::LookupController(name.substr(0, name.find(':')));
    return controller ? controller->Info().paper_budget : 600;
  };
  return c;
}

}  // namespace qtune::cli
