// The shipped optimizers: one row each (registry.h). A new optimizer of qtune's own is its files plus one row.
#include "builtin_optimizers.h"

#include "qtune/solvers/ceres_refiner.h"
#include "qtune/solvers/ipopt_refiner.h"
#include "qtune/solvers/nlopt_solver.h"
#include "qtune/solvers/pso.h"
#include "qtune/solvers/rcga.h"

namespace qtune::solvers {

std::vector<OptimizerDescriptor> BuiltinOptimizers() {
  using Role = OptimizerDescriptor::Role;
  std::vector<OptimizerDescriptor> table = {
      {"rcga", {}, Role::kGlobal, "real-coded GA, the paper's settings (Sec. 2.5.4)",
       [] { return std::make_unique<Rcga>(); }},
      {"pso", {}, Role::kGlobal, "particle swarm, w = 0.7, c1 = c2 = 1.5 (Sec. 2.5.5), exact early stop",
       [] { return std::make_unique<Pso>(); }},
  };
  // NLopt's algorithms (nlopt_solver.h's table), each also by its bare name.
  for (const NloptAlgorithmInfo& a : NloptAlgorithms()) {
    const std::string name(a.name);
    table.push_back({"nlopt:" + name, {name}, a.local ? Role::kRefiner : Role::kGlobal,
                     "NLopt " + std::string(a.description), [name] { return MakeNloptSolver(name); }});
  }
  table.push_back({"ceres", {}, Role::kRefiner,
                   "Ceres Levenberg-Marquardt on the residual sqrt(cost), forward differences",
                   [] { return std::make_unique<CeresRefiner>(); }});
  table.push_back({"ceres-dogleg", {}, Role::kRefiner,
                   "Ceres dogleg trust region on the residual sqrt(cost), forward differences",
                   [] {
                     CeresRefinerOptions o;
                     o.strategy = CeresRefinerOptions::Strategy::kDogleg;
                     return std::make_unique<CeresRefiner>(o);
                   }});
  table.push_back({"ipopt", {}, Role::kRefiner, "Ipopt interior point, L-BFGS Hessian, forward-difference gradients",
                   [] { return std::make_unique<IpoptRefiner>(); }});
  return table;
}

}  // namespace qtune::solvers
