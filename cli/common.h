// Pieces shared by the subcommands.
#pragma once

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include "qtune/core/error.h"
#include "qtune/io/data.h"
#include "qtune/opt/solver.h"
#include "qtune/problems/catalog.h"
#include "qtune/problems/tuning.h"
#include "qtune/sim/controller.h"
#include "qtune/sim/scenario.h"

namespace qtune::cli {

enum class Format { kTable, kJson };

// A CLI11 check that an integer option is a whole decimal number in [lo, hi]. It runs on the text, before
// CLI11's conversion, which saturates on overflow (99999999999999999999 became 2^63 - 1, silently).
inline CLI::Validator IntegerIn(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        long long v = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, v);
        if (ec == std::errc::result_out_of_range || (ec == std::errc() && ptr == end && (v < lo || v > hi)))
          return fmt::format("must be an integer in [{}, {}], got {}", lo, hi, text);
        if (ec != std::errc() || ptr != end) return fmt::format("must be an integer, got '{}'", text);
        return std::string();
      },
      fmt::format("INT in [{}, {}]", lo, hi));
}
// A CLI11 check that a floating-point option is a number, on the text: CLI11 took an empty value (--rtol '')
// as "not given" or as 0, silently, where the integer options reject it. Non-finite values are left to the
// option's own range check, which names them.
inline CLI::Validator RealNumber() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text.empty()) return "must be a number, got an empty value";
        double v = 0.0;
        const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (ptr != text.data() + text.size() || (ec != std::errc() && ec != std::errc::result_out_of_range))
          return fmt::format("must be a number, got '{}'", text);
        return std::string();
      },
      "NUMBER");
}
// A CLI11 check that a path option is not empty (--out "" would otherwise silently write nothing).
inline CLI::Validator NonEmpty() {
  return CLI::Validator([](std::string& text) { return text.empty() ? std::string("must not be empty") : std::string(); },
                        "PATH");
}
// Limits of the integer options: a budget or a seed past them is a typo, not a study.
// The registered controllers ("pid, lqr, hinf, smc or so3"), for --help texts: they list what is there.
inline std::string ControllerChoices() {
  const std::vector<std::string> names = sim::ControllerNames();
  if (names.size() < 2) return fmt::format("{}", fmt::join(names, ""));
  return fmt::format("{} or {}", fmt::join(names.begin(), names.end() - 1, ", "), names.back());
}

inline constexpr long long kMaxBudget = 1'000'000'000;
inline constexpr long long kMaxSeed = 9'223'372'036'854'775'807;  // the largest long
inline constexpr long long kMaxThreads = 1024;
inline constexpr long long kMaxPopulation = 1'000'000;

// Before a long run: the files it will write into --out DIR must not already exist as something other than a
// file (a directory named summary.json would otherwise be found only after the run).
inline void RequireWritableTargets(const std::string& dir, std::initializer_list<const char*> names) {
  for (const char* name : names) {
    const std::filesystem::path p = std::filesystem::path(dir) / name;
    std::error_code ec;
    if (std::filesystem::exists(p, ec) && !std::filesystem::is_regular_file(p, ec))
      throw InvalidInput(fmt::format("--out {}: {} exists and is not a file", dir, p.string()));
  }
}

// A command-line option out of its range or otherwise invalid as a number, found after parsing (by the
// option's own check or a library's): a bad command line like CLI11's own errors, so exit code 2 (main.cc).
// The one rule: a number on the command line outside its range exits 2, integer or not; a bad input file
// exits 1.
struct OptionError : InvalidInput {
  using InvalidInput::InvalidInput;
};

// Runs a library validation whose messages start with a field name ("budget: must be >= 1, got 0") and
// rethrows a failure with that field replaced by the command-line option that sets it ("--budget: ...").
template <class Check>
void ValidateAsOptions(Check&& check, std::initializer_list<std::pair<std::string_view, std::string_view>> fields) {
  try {
    check();
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    for (const auto& [field, flag] : fields) {
      if (what.rfind(field, 0) == 0 && what.compare(field.size(), 2, ": ") == 0)
        throw OptionError(std::string(flag) + what.substr(field.size()));
    }
    throw;
  }
}

// SolveOptions::Validate with its field names mapped to the command-line options that set them.
inline void ValidateSolveOptions(const opt::SolveOptions& options, int dimension) {
  ValidateAsOptions([&] { options.Validate(dimension); }, {{"budget", "--budget"},
                                                           {"threads", "--threads"},
                                                           {"time_limit_s", "--time-limit"},
                                                           {"population", "--population"}});
}

inline Format ParseFormat(const std::string& s) {
  if (s == "table") return Format::kTable;
  if (s == "json") return Format::kJson;
  throw InvalidInput(fmt::format("--format: unknown format '{}' (expected table or json)", s));
}

// --params resolved: the library's message names the set, the command line's the option.
inline sim::ParameterSet ResolveParams(const std::string& params_arg) {
  try {
    return io::ResolveParameterSet(params_arg);
  } catch (const InvalidInput& e) {
    throw InvalidInput(fmt::format("--params: {}", e.what()));
  }
}

// --params resolved and checked against --controller; an empty --controller (not given) is the set's own.
inline sim::ParameterSet ParamsFor(const std::string& controller_name, const std::string& params_arg) {
  if (controller_name.empty()) return ResolveParams(params_arg);
  const sim::Controller& kind = sim::FindController(controller_name);
  sim::ParameterSet set = ResolveParams(params_arg);
  if (set.controller != &kind) {
    throw InvalidInput(fmt::format("--controller {} does not match --params {} (a '{}' parameter set)",
                                   controller_name, params_arg, std::string(set.controller_name())));
  }
  return set;
}

// The problem of optimize/compare: --controller C (its tuning family, for --objective on --scenario) or
// --problem NAME (a test function, or a study-style "C:objective[@scenario]" name). `controller` is set for
// tuning families. The library builds the problem (problems::MakeTuningProblem, MakeProblem); this checks the
// options' combination.
struct ProblemChoice {
  std::unique_ptr<opt::Problem> problem;
  const sim::Controller* controller = nullptr;
};
inline ProblemChoice ProblemFor(std::string_view command, const std::string& controller, const std::string& problem,
                                const std::string& objective, const std::string& scenario) {
  if (controller.empty() == problem.empty())
    throw InvalidInput(fmt::format("qtune {}: give exactly one of --controller C or --problem NAME", command));
  ProblemChoice c;
  if (!controller.empty()) {
    c.controller = &sim::FindController(controller);
    try {
      c.problem = problems::MakeTuningProblem(controller, objective.empty() ? "j" : objective, scenario);
    } catch (const InvalidInput& e) {
      throw InvalidInput(fmt::format("--objective/--scenario: {}", e.what()));
    }
    return c;
  }
  if (!objective.empty() || !scenario.empty())
    throw InvalidInput(fmt::format("qtune {}: --objective and --scenario apply to --controller (a tuning family), "
                                   "not to --problem", command));
  c.problem = problems::MakeProblem(problem);
  c.controller = problems::TunedController(*c.problem);
  return c;
}

// The options ProblemFor reads, for optimize and compare.
inline void AddProblemOptions(CLI::App* sub, std::string* controller, std::string* objective, std::string* scenario,
                              std::string* problem) {
  sub->add_option("--controller", *controller, "A controller (qtune list): tune its family")->check(NonEmpty());
  sub->add_option("--objective", *objective,
                  "Objective: a shipped name (j, d2-rmse, ...: qtune list) or a file (default j)")
      ->check(NonEmpty());
  sub->add_option("--scenario", *scenario, "Scenario to tune on (default: the objective's own; a name or a file)")
      ->check(NonEmpty());
  sub->add_option("--problem", *problem,
                  "Instead of --controller: a test function sphere|rosenbrock|rastrigin|ackley[-N], or "
                  "C:OBJECTIVE[@SCENARIO]")
      ->check(NonEmpty());
}

// Whether `arg` names a shipped scenario (not a file): io::ResolveDataFile's rule.
inline bool IsShippedScenarioName(const std::string& arg) {
  return io::ResolveDataFile(arg, "scenarios", "scenario").shipped;
}

// A shipped scenario name, or a path to a scenario file.
inline sim::Scenario ScenarioFor(const std::string& arg) { return io::ResolveScenario(arg); }

inline std::string_view MetricsKindName(sim::MetricsKind k) {
  switch (k) {
    case sim::MetricsKind::kStep: return "step";
    case sim::MetricsKind::kTracking: return "tracking";
    case sim::MetricsKind::kSweep: return "sweep";
  }
  return "unknown";
}

// The scenario of --scenario ARG, which must be of one of `kinds`; the message names ARG (a file's path), not
// the scenario's internal name.
inline sim::Scenario ScenarioOfKind(const std::string& arg, std::initializer_list<sim::MetricsKind> kinds,
                                    std::string_view needed) {
  sim::Scenario s = ScenarioFor(arg);
  for (const sim::MetricsKind k : kinds) {
    if (s.metrics == k) return s;
  }
  throw InvalidInput(fmt::format("--scenario {}: is a {} scenario; this command needs {}", arg,
                                 MetricsKindName(s.metrics), needed));
}

// The plant: Table 2 (data/plant/table2.json) unless --plant names another: a shipped plant (data/plant/,
// e.g. table2) or a file of the same format (io::ResolveDataFile's rule).
inline model::QuadrotorParams PlantFor(const std::string& plant_file) {
  return plant_file.empty() ? io::DefaultPlantParams()
                            : io::LoadPlantParams(io::ResolveDataFile(plant_file, "plant", "plant").path);
}

// Command-line overrides of a scenario's integrator and sampling settings (Table 4 values otherwise).
struct IntegratorOverrides {
  std::optional<double> rtol, atol, max_step, sample_spacing;
  bool Any() const { return rtol || atol || max_step || sample_spacing; }

  void Register(CLI::App* sub) {
    sub->add_option("--rtol", rtol, "Relative tolerance (default: the scenario's, Table 4)")->check(RealNumber());
    sub->add_option("--atol", atol, "Absolute tolerance (default: the scenario's, Table 4)")->check(RealNumber());
    sub->add_option("--max-step", max_step, "Maximum step [s] (default: the scenario's; 0 = ode45's 0.1 T)")->check(RealNumber());
    sub->add_option("--sample-spacing", sample_spacing, "Maximum spacing of the metric samples [s] (default 1e-3)")->check(RealNumber());
  }
  // Applies and validates (the scenario's Validate names a bad value).
  void Apply(sim::Scenario* s) const {
    if (rtol) s->integrator.rtol = *rtol;
    if (atol) s->integrator.atol = *atol;
    if (max_step) s->integrator.max_step = *max_step;
    if (sample_spacing) {
      ValidateAsOptions([&] { RequirePositive(*sample_spacing, "sample spacing"); },
                        {{"sample spacing", "--sample-spacing"}});
      s->sample_spacing = *sample_spacing;
    }
    // The integrator's own check names its fields ("ode option rtol: ..."); those set here are options.
    ValidateAsOptions([&] { s->integrator.Validate(); }, {{"ode option rtol", "--rtol"},
                                                          {"ode option atol", "--atol"},
                                                          {"ode option max_step", "--max-step"}});
    s->Validate();
  }
};

}  // namespace qtune::cli
