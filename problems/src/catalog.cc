#include "qtune/problems/catalog.h"

#include <stdexcept>
#include <utility>

#include "qtune/problems/tuning.h"

namespace qtune::problems {

long DefaultBudget(std::string_view problem_name) {
  const sim::Controller* controller = sim::LookupController(problem_name.substr(0, problem_name.find(':')));
  return controller ? controller->Info().paper_budget : 600;
}

study::Catalog StudyCatalog(SolverFactory make_solver) {
  if (!make_solver) throw std::invalid_argument("problems::StudyCatalog: make_solver is empty");
  study::Catalog c;
  c.make_problem = [](std::string_view name) { return MakeProblem(name); };
  c.make_solver = std::move(make_solver);
  c.default_budget = [](std::string_view name) { return DefaultBudget(name); };
  return c;
}

const sim::Controller* TunedController(const opt::Problem& problem) {
  const auto* tuning = dynamic_cast<const TuningProblem*>(&problem);
  return tuning ? &tuning->controller() : nullptr;
}

}  // namespace qtune::problems
