// qtune sweep --controller pid|lqr|hinf|smc --params FILE|NAME [--azimuth-step DEG] [--disturbance-scale S]
//             [--scenario d3|FILE] [--format table|json] [--quiet]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "commands.h"
#include "common.h"
#include "qtune/io/published.h"
#include "qtune/sim/evaluate.h"
#include "report.h"

namespace qtune::cli {
namespace {

struct SweepOptions {
  std::string plant;
  IntegratorOverrides integrator;
  std::string controller;
  std::string params;
  std::string scenario = "d3";
  std::optional<double> azimuth_step;
  double disturbance_scale = 1.0;
  std::string format = "table";
  bool quiet = false;
};

int RunSweep(const SweepOptions& o) {
  const Format format = ParseFormat(o.format);
  // Checked here as well as in EvaluateSweep so that the message names the option.
  if (o.azimuth_step) {
    const double s = *o.azimuth_step;
    const double count = std::isfinite(s) && s > 0.0 ? 360.0 / s : 0.0;
    if (!(s > 0.0 && s <= 180.0 && std::fabs(count - std::round(count)) < 1e-9))
      throw OptionError(fmt::format("--azimuth-step: must divide 360 degrees (e.g. 15, 90), got {}", s));
  }
  if (!(std::isfinite(o.disturbance_scale) && o.disturbance_scale >= 0.0))
    throw OptionError(
        fmt::format("--disturbance-scale: must be a finite number >= 0, got {}", o.disturbance_scale));
  const sim::ParameterSet set = ParamsFor(o.controller, o.params);
  sim::Scenario scenario = ScenarioOfKind(o.scenario, {sim::MetricsKind::kSweep},
                                          "a sweep one (step and tracking scenarios run with qtune evaluate)");
  o.integrator.Apply(&scenario);
  if (scenario.metrics != sim::MetricsKind::kSweep) {
    throw InvalidInput(fmt::format("--scenario {}: not a sweep scenario; run 'qtune evaluate' for it", o.scenario));
  }
  const model::QuadrotorParams plant = PlantFor(o.plant);
  const double step = o.azimuth_step.value_or(scenario.azimuth_step_deg);
  // Progress: at most one line a second, and the last azimuth's (a 0.4 s sweep prints one line, not 24).
  const long total = std::lround(360.0 / step);
  long done = 0;
  const auto start = std::chrono::steady_clock::now();
  double last_line = -1.0;
  auto progress = [&](const sim::AzimuthMetrics& m) {
    ++done;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (o.quiet || (done < total && last_line >= 0.0 && t - last_line < 1.0) || (done < total && t < 1.0)) return;
    last_line = t;
    fmt::print(stderr, "sweep: {}/{} azimuths, {:.1f} s elapsed (azimuth {} deg: {})\n", done, total, t,
               m.azimuth_deg, sim::D3ClassName(m.cls));
  };
  const sim::SweepEvaluation e = sim::EvaluateSweep(
      plant, set, scenario,
      {.azimuth_step_deg = step, .disturbance_scale = o.disturbance_scale, .on_azimuth = progress});
  json doc = {{"scenario", scenario.name},
              {"controller", std::string(set.controller_name())},
              {"parameters", set.name},
              {"azimuth_step_deg", step},
              {"disturbance_scale", o.disturbance_scale}};
  doc.update(ToJson(e));
  // The paper's D3 row applies only to its own protocol: 15 degree grid, unscaled disturbance.
  const bool paper_protocol = o.plant.empty() && !o.integrator.Any() && IsShippedScenarioName(o.scenario) &&
                              step == 15.0 && o.disturbance_scale == 1.0 && scenario.name == "d3";
  const auto published = paper_protocol ? io::PublishedResults("d3", set) : std::nullopt;
  if (format == Format::kJson) {
    if (published) doc["published"] = *published;
    fmt::print("{}\n", doc.dump(2));
  } else {
    fmt::print("{} ({}), controller {}, parameters {}, step {} deg, disturbance scale {}\n", scenario.name,
               scenario.description, doc["controller"].get<std::string>(), set.name, step, o.disturbance_scale);
    PrintSweepTable(stdout, doc);
    if (published) PrintComparison(stdout, doc, *published);
  }
  // A failed synthesis leaves nothing to sweep, and a numerically failed azimuth (non-finite, step-size underflow,
  // RHS cap) is not a trustworthy result: both are reported in the output and in the exit code.
  if (!e.synthesis.ok) {
    fmt::print(stderr, "qtune: the synthesis failed: {}\n", e.synthesis.status);
    return 1;
  }
  int failed = 0;
  for (const auto& sim : e.sims) failed += sim.status != ode::Status::kReachedEnd && sim.status != ode::Status::kEvent;
  if (failed > 0) {
    fmt::print(stderr, "qtune: {} azimuth simulation(s) failed numerically (see their status)\n", failed);
    return 1;
  }
  return 0;
}

}  // namespace

Run SetupSweep(CLI::App& app) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* sub = app.add_subcommand("sweep", "Run the D3 azimuth sweep of a disturbance moment (Sec. 2.8)");
  sub->add_option("--controller", o->controller,
                  "Inner controller: " + ControllerChoices() + " (default: the controller of --params; if given, it must match)")
      ->check(NonEmpty());
  sub->add_option("--params", o->params, "Parameter file, or a published set (qtune list)")->check(NonEmpty())->required();
  sub->add_option("--azimuth-step", o->azimuth_step, "Azimuth grid step [deg], must divide 360 (default: 15)")
      ->check(RealNumber());
  sub->add_option("--disturbance-scale", o->disturbance_scale, "Factor on the D3 force")
      ->capture_default_str()
      ->check(RealNumber());
  sub->add_option("--scenario", o->scenario, "d3 or a sweep scenario file")->check(NonEmpty())->capture_default_str();
  sub->add_option("--format", o->format, "table or json")->capture_default_str();
  sub->add_flag("--quiet", o->quiet, "No progress on stderr");
  sub->add_option("--plant", o->plant, "Plant parameter file (default: Table 2, data/plant/table2.json)")->check(NonEmpty());
  o->integrator.Register(sub);
  return [o] { return RunSweep(*o); };
}

}  // namespace qtune::cli
