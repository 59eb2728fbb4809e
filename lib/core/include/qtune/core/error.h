// Errors for misuse and bad input. Expected numerical outcomes (an unstable candidate, a step-size underflow)
// are never exceptions: they are status values in the result types of each module.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace qtune {

// Thrown for bad input: a malformed file, an unknown name, a value out of range or not finite. The message
// names the input and the offending value, in one line, so the CLI can print it as it is.
class InvalidInput : public std::invalid_argument {
 public:
  explicit InvalidInput(const std::string& message) : std::invalid_argument(message) {}
};

// Throws InvalidInput("<what>: <detail>") unless `condition` holds. Allocates nothing when it holds (callers
// on hot paths pass literals), so checks can stay in per-simulation code.
void Require(bool condition, std::string_view what, std::string_view detail);

// Require with a formatted detail, formatted only when the check fails: a passing check allocates nothing.
template <class... Args>
void RequireFormat(bool condition, std::string_view what, fmt::format_string<Args...> detail, Args&&... args) {
  if (!condition) Require(false, what, fmt::format(detail, std::forward<Args>(args)...));
}

// Throws InvalidInput unless `value` is finite (and, with the other helpers, in range). `what` names the input.
void RequireFinite(double value, std::string_view what);
void RequirePositive(double value, std::string_view what);
void RequireNonNegative(double value, std::string_view what);

}  // namespace qtune
