// Standard test functions with known optima, as Problems, for testing and benchmarking solvers.
//   sphere      f = sum x_i^2                                        min 0 at 0, box [-5.12, 5.12]^n
//   rosenbrock  f = sum 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2         min 0 at 1, box [-5, 10]^n
//   rastrigin   f = 10 n + sum (x_i^2 - 10 cos(2 pi x_i))             min 0 at 0, box [-5.12, 5.12]^n
//   ackley      f = -20 exp(-0.2 sqrt(mean x_i^2)) - exp(mean cos(2 pi x_i)) + 20 + e
//                                                                     min 0 at 0, box [-32.768, 32.768]^n
// Optionally shifted so that the optimum is not at the box centre (a solver that only samples the centre must
// not pass): x* = shift, which must lie inside the canonical box; the box stays where it is.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/opt/problem.h"

namespace qtune::problems {

class TestFunction : public opt::Problem {
 public:
  enum class Kind { kSphere, kRosenbrock, kRastrigin, kAckley };
  // dimension >= 1 (Rosenbrock: >= 2); shift: the location of the optimum (size dimension, or empty for the
  // canonical optimum); throws qtune::InvalidInput otherwise.
  TestFunction(Kind kind, int dimension, const opt::Vector& shift = opt::Vector());
  std::string Name() const override;
  opt::Bounds GetBounds() const override { return bounds_; }
  std::vector<std::string> ParameterNames() const override;
  int Dimension() const override { return dimension_; }
  // {"function": "rosenbrock", "dimension": 4, "optimum": [...]}: the kind, the size and where f = 0.
  std::string Definition() const override;
  opt::Vector Optimum() const { return optimum_; }
  static constexpr double kOptimalValue = 0.0;

 private:
  opt::Evaluation DoEvaluate(const opt::Vector& x) const override;
  Kind kind_;
  int dimension_;
  opt::Vector optimum_;  // where f = 0
  opt::Vector offset_;   // x - offset_ is the canonical argument
  opt::Bounds bounds_;
};

// "sphere", "rosenbrock", "rastrigin", "ackley"; throws naming the known ones.
TestFunction::Kind ParseTestFunction(std::string_view name);

}  // namespace qtune::problems
