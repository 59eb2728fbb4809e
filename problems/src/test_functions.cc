#include "qtune/problems/test_functions.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "qtune/core/error.h"

namespace qtune::problems {
namespace {

const char* KindName(TestFunction::Kind k) {
  switch (k) {
    case TestFunction::Kind::kSphere: return "sphere";
    case TestFunction::Kind::kRosenbrock: return "rosenbrock";
    case TestFunction::Kind::kRastrigin: return "rastrigin";
    case TestFunction::Kind::kAckley: return "ackley";
  }
  return "unknown";
}

}  // namespace

TestFunction::TestFunction(Kind kind, int dimension, const opt::Vector& shift) : kind_(kind), dimension_(dimension) {
  Require(dimension >= (kind == Kind::kRosenbrock ? 2 : 1), fmt::format("test function {}", KindName(kind)),
          "dimension too small");
  Require(shift.size() == 0 || shift.size() == dimension, fmt::format("test function {}", KindName(kind)),
          "shift must be empty or have one entry per dimension");
  const opt::Vector canonical = kind == Kind::kRosenbrock ? opt::Vector::Ones(dimension) : opt::Vector::Zero(dimension);
  optimum_ = shift.size() ? shift : canonical;
  offset_ = optimum_ - canonical;
  double lo = -5.12, hi = 5.12;
  if (kind == Kind::kRosenbrock) lo = -5.0, hi = 10.0;
  if (kind == Kind::kAckley) lo = -32.768, hi = 32.768;
  bounds_.lower = opt::Vector::Constant(dimension, lo);
  bounds_.upper = opt::Vector::Constant(dimension, hi);
  Require(bounds_.Contains(optimum_), fmt::format("test function {}", KindName(kind)),
          "the shifted optimum must lie inside the box");
}

std::string TestFunction::Name() const { return fmt::format("{}-{}", KindName(kind_), dimension_); }

std::string TestFunction::Definition() const {
  nlohmann::json optimum = nlohmann::json::array();
  for (int i = 0; i < dimension_; ++i) optimum.push_back(optimum_[i]);
  return nlohmann::json{{"function", KindName(kind_)}, {"dimension", dimension_}, {"optimum", optimum}}
      .dump();
}

std::vector<std::string> TestFunction::ParameterNames() const {
  std::vector<std::string> names;
  for (int i = 0; i < dimension_; ++i) names.push_back(fmt::format("x{}", i));
  return names;
}

opt::Evaluation TestFunction::DoEvaluate(const opt::Vector& x_in) const {
  const opt::Vector x = x_in - offset_;
  const double n = dimension_;
  double f = 0.0;
  switch (kind_) {
    case Kind::kSphere: f = x.squaredNorm(); break;
    case Kind::kRosenbrock:
      for (int i = 0; i + 1 < dimension_; ++i)
        f += 100.0 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1.0 - x[i], 2);
      break;
    case Kind::kRastrigin:
      f = 10.0 * n;
      for (int i = 0; i < dimension_; ++i) f += x[i] * x[i] - 10.0 * std::cos(2.0 * std::numbers::pi * x[i]);
      break;
    case Kind::kAckley: {
      double c = 0.0;
      for (int i = 0; i < dimension_; ++i) c += std::cos(2.0 * std::numbers::pi * x[i]);
      f = -20.0 * std::exp(-0.2 * std::sqrt(x.squaredNorm() / n)) - std::exp(c / n) + 20.0 + std::numbers::e;
      break;
    }
  }
  opt::Evaluation e;
  e.cost = f;
  return e;
}

TestFunction::Kind ParseTestFunction(std::string_view name) {
  for (auto k : {TestFunction::Kind::kSphere, TestFunction::Kind::kRosenbrock, TestFunction::Kind::kRastrigin,
                 TestFunction::Kind::kAckley}) {
    if (name == KindName(k)) return k;
  }
  throw InvalidInput(fmt::format("unknown test function '{}' (expected sphere, rosenbrock, rastrigin or ackley)", name));
}

}  // namespace qtune::problems
