#include "qtune/ode/dormand_prince.h"

#include <fmt/format.h>

namespace qtune::ode {

std::string_view StatusName(Status status) {
  switch (status) {
    case Status::kReachedEnd: return "reached_end";
    case Status::kEvent: return "event";
    case Status::kStepSizeUnderflow: return "step_size_underflow";
    case Status::kRhsCallCap: return "rhs_call_cap";
    case Status::kNonFinite: return "non_finite";
    case Status::kStopped: return "stopped";
  }
  return "unknown";
}

void Options::Validate() const {
  // ode45 raises a too-small rtol to 100 eps with a warning; a silent change is not ours to make.
  RequireFinite(rtol, "ode option rtol");
  if (!(rtol >= 100.0 * std::numeric_limits<double>::epsilon() && rtol < 1.0))
    throw InvalidInput(fmt::format("ode option rtol: must be in [100 eps, 1), got {}", rtol));
  RequirePositive(atol, "ode option atol");
  RequireNonNegative(max_step, "ode option max_step");
  RequireNonNegative(initial_step, "ode option initial_step");
  RequireNonNegative(first_output_interval, "ode option first_output_interval");
  if (max_rhs_calls < 0)
    throw InvalidInput(fmt::format("ode option max_rhs_calls: must be >= 0, got {}", max_rhs_calls));
}

}  // namespace qtune::ode
