// The shipped optimizers' table (builtin_optimizers.cc), read once by the registry.
#pragma once

#include <vector>

#include "qtune/solvers/registry.h"

namespace qtune::solvers {

std::vector<OptimizerDescriptor> BuiltinOptimizers();

}  // namespace qtune::solvers
