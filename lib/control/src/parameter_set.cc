#include "qtune/control/parameter_set.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "qtune/core/error.h"

namespace qtune::control {
namespace {

constexpr std::array<std::string_view, 8> kPidNames = {"kp_o", "ki_o", "kd_o", "nf_o",
                                                        "kp_a", "ki_a", "kd_a", "nf_a"};
constexpr std::array<std::string_view, 12> kLqrNames = {"kp_o", "ki_o", "kd_o", "q_phi", "q_theta", "q_psi",
                                                         "q_p",  "q_q",  "q_r",  "r_2",   "r_3",     "r_4"};
constexpr std::array<std::string_view, 12> kHinfNames = {"kp_o",   "ki_o", "kd_o", "wa_phi", "wa_theta", "wa_psi",
                                                          "wr_p",   "wr_q", "wr_r", "wu_2",   "wu_3",     "wu_4"};
constexpr std::array<std::string_view, 6> kSmcNames = {"kp_o", "ki_o", "kd_o", "beta", "k_smc", "eps"};

// Integral and derivative gains may be zero (a P or PD loop); everything else (proportional gains, filter
// bandwidths, weights, SMC parameters) must be strictly positive for the law or the synthesis to be defined.
bool MayBeZero(std::string_view name) { return name.starts_with("ki_") || name.starts_with("kd_"); }

}  // namespace

std::string_view ControllerName(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kPid: return "pid";
    case ControllerKind::kLqr: return "lqr";
    case ControllerKind::kHinf: return "hinf";
    case ControllerKind::kSmc: return "smc";
  }
  return "unknown";
}

ControllerKind ParseControllerKind(std::string_view name) {
  for (ControllerKind k : {ControllerKind::kPid, ControllerKind::kLqr, ControllerKind::kHinf, ControllerKind::kSmc}) {
    if (ControllerName(k) == name) return k;
  }
  throw InvalidInput(fmt::format("unknown controller '{}' (expected pid, lqr, hinf or smc)", name));
}

std::span<const std::string_view> ParameterNames(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kPid: return kPidNames;
    case ControllerKind::kLqr: return kLqrNames;
    case ControllerKind::kHinf: return kHinfNames;
    case ControllerKind::kSmc: return kSmcNames;
  }
  return {};
}

void ValidateParameterValues(ControllerKind kind, std::span<const double> values, std::string_view origin) {
  const auto names = ParameterNames(kind);
  if (values.size() != names.size())
    throw InvalidInput(fmt::format("{}: {} parameters needed for controller '{}', got {}", origin, names.size(),
                                   ControllerName(kind), values.size()));
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double v = values[i];
    if (!std::isfinite(v))
      throw InvalidInput(fmt::format("{}: parameter '{}' must be a finite number, got {}", origin, names[i], v));
    if (MayBeZero(names[i]) ? v < 0.0 : !(v > 0.0))
      throw InvalidInput(fmt::format("{}: parameter '{}' must be {}, got {}", origin, names[i],
                                     MayBeZero(names[i]) ? "non-negative" : "positive", v));
  }
}

ParameterSet MakeParameterSet(ControllerKind kind, std::span<const std::pair<std::string, double>> values,
                              std::string_view origin) {
  const auto names = ParameterNames(kind);
  std::vector<double> ordered(names.size(), std::nan(""));
  std::vector<bool> seen(names.size(), false);
  for (const auto& [name, value] : values) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end())
      throw InvalidInput(fmt::format("{}: unknown parameter '{}' for controller '{}' (expected {})", origin, name,
                                     ControllerName(kind), fmt::join(names, ", ")));
    const auto i = static_cast<std::size_t>(it - names.begin());
    if (seen[i]) throw InvalidInput(fmt::format("{}: parameter '{}' given twice", origin, name));
    seen[i] = true;
    ordered[i] = value;
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!seen[i])
      throw InvalidInput(fmt::format("{}: missing parameter '{}' for controller '{}'", origin, names[i],
                                     ControllerName(kind)));
  }
  ValidateParameterValues(kind, ordered, origin);
  ParameterSet set;
  set.controller = kind;
  set.values = std::move(ordered);
  set.name = std::string(origin);
  return set;
}

double ParameterSet::Get(std::string_view parameter) const {
  const auto names = ParameterNames(controller);
  const auto it = std::find(names.begin(), names.end(), parameter);
  if (it == names.end() || values.size() != names.size())
    throw InvalidInput(fmt::format("parameter set '{}': no parameter '{}'", name, parameter));
  return values[static_cast<std::size_t>(it - names.begin())];
}

// The checks of every To* below: the set is for `kind`, and its values are valid. Formats only on failure (the
// objective evaluation calls these per candidate).
namespace {
void RequireConfiguration(const ParameterSet& set, ControllerKind kind) {
  if (set.controller != kind)
    throw InvalidInput(fmt::format("parameter set {}: is for controller '{}', not '{}'", set.name,
                                   ControllerName(set.controller), ControllerName(kind)));
  ValidateParameterValues(set.controller, set.values, set.name);
}
}  // namespace

PidPidConfig ToPidPid(const ParameterSet& set) {
  RequireConfiguration(set, ControllerKind::kPid);
  const auto& v = set.values;
  return {{v[0], v[1], v[2], v[3]}, {v[4], v[5], v[6], v[7]}};
}

PidSmcConfig ToPidSmc(const ParameterSet& set) {
  RequireConfiguration(set, ControllerKind::kSmc);
  const auto& v = set.values;
  return {{v[0], v[1], v[2], kFixedOuterFilterBandwidth}, {v[3], v[4], v[5]}};
}

PidLqrConfig ToPidLqr(const ParameterSet& set) {
  RequireConfiguration(set, ControllerKind::kLqr);
  const auto& v = set.values;
  PidLqrConfig c;
  c.outer = {v[0], v[1], v[2], kFixedOuterFilterBandwidth};
  c.q << v[3], v[4], v[5], v[6], v[7], v[8];
  c.r << v[9], v[10], v[11];
  return c;
}

PidHinfConfig ToPidHinf(const ParameterSet& set) {
  RequireConfiguration(set, ControllerKind::kHinf);
  const auto& v = set.values;
  PidHinfConfig c;
  c.outer = {v[0], v[1], v[2], kFixedOuterFilterBandwidth};
  c.wa << v[3], v[4], v[5];
  c.wr << v[6], v[7], v[8];
  c.wu << v[9], v[10], v[11];
  return c;
}

}  // namespace qtune::control
