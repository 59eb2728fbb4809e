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

namespace qtune {

std::string CutForMessage(std::string_view text, std::size_t max_chars) {
  const bool cut = text.size() > max_chars;
  const std::string_view shown = cut ? text.substr(0, max_chars) : text;
  std::string out;
  out.reserve(shown.size() + 24);
  for (const char c : shown) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (u < 0x20 || u == 0x7f) out += fmt::format("\\x{:02x}", u);
    else out += c;
  }
  if (cut) out += fmt::format("... ({} bytes)", text.size());
  return out;
}

}  // namespace qtune
