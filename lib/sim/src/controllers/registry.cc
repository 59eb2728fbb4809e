#include "builtin.h"

namespace qtune::sim {

// The registration lines: one per shipped controller, the paper's four first in the paper's order.
std::vector<std::unique_ptr<Controller>> BuiltinControllers() {
  std::vector<std::unique_ptr<Controller>> out;
  out.push_back(MakePidController());
  out.push_back(MakeLqrController());
  out.push_back(MakeHinfController());
  out.push_back(MakeSmcController());
  out.push_back(MakeSo3Controller());
  return out;
}

}  // namespace qtune::sim
