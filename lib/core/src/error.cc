#include "qtune/core/error.h"

#include <cmath>

#include <fmt/format.h>

namespace qtune {

void Require(bool condition, std::string_view what, std::string_view detail) {
  if (!condition) throw InvalidInput(fmt::format("{}: {}", what, detail));
}

void RequireFinite(double value, std::string_view what) {
  if (!std::isfinite(value)) throw InvalidInput(fmt::format("{}: must be a finite number, got {}", what, value));
}

void RequirePositive(double value, std::string_view what) {
  RequireFinite(value, what);
  if (!(value > 0.0)) throw InvalidInput(fmt::format("{}: must be positive, got {}", what, value));
}

void RequireNonNegative(double value, std::string_view what) {
  RequireFinite(value, what);
  if (value < 0.0) throw InvalidInput(fmt::format("{}: must be non-negative, got {}", what, value));
}

}  // namespace qtune

