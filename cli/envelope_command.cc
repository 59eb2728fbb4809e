// qtune envelope [--controller C] --params P [--azimuth-step 15] [--scale-max 200] [--rel-tol 1e-3]
//                [--at-scale S] [--threads N] [--scenario d3|FILE] [--format table|json] [--quiet]
// The flip-robustness envelope (qtune/sim/envelope.h): the critical disturbance scale s*(alpha) per azimuth,
// the margin min s*, coverage against scale, and with --at-scale the sectors with measured edges.
#include <cstdio>
#include <optional>

#include "commands.h"
#include "common.h"
#include "qtune/sim/envelope.h"
#include "report.h"

namespace qtune::cli {
namespace {

struct EnvelopeCliOptions {
  std::string plant;
  std::string controller;
  std::string params;
  std::string scenario = "d3";
  sim::EnvelopeOptions envelope;
  std::optional<double> at_scale;
  std::string format = "table";
  bool quiet = false;
};

json Opt(const std::optional<double>& v) { return v ? Number(*v) : json(nullptr); }

int RunEnvelope(EnvelopeCliOptions o) {
  const Format format = ParseFormat(o.format);
  o.envelope.at_scale = o.at_scale;
  // Before any simulation; the library names its fields, the messages name the options.
  ValidateAsOptions([&] { o.envelope.Validate(); }, {{"scale max", "--scale-max"},
                                                     {"relative tolerance", "--rel-tol"},
                                                     {"at scale", "--at-scale"},
                                                     {"azimuth step", "--azimuth-step"},
                                                     {"threads", "--threads"}});
  const sim::ParameterSet set = ParamsFor(o.controller, o.params);
  const sim::Scenario scenario = ScenarioOfKind(o.scenario, {sim::MetricsKind::kSweep}, "a sweep scenario (d3)");
  const model::QuadrotorParams plant = PlantFor(o.plant);
  if (!o.quiet)
    o.envelope.on_progress = [&](int done, int total) {
      fmt::print(stderr, "envelope {}: {}/{} azimuths\n", set.name, done, total);
    };
  const sim::EnvelopeResult r = sim::EvaluateEnvelope(plant, set, scenario, o.envelope);

  json doc = {{"controller", std::string(set.controller_name())},
              {"parameters", set.name},
              {"scenario", scenario.name},
              {"azimuth_step_deg", o.envelope.azimuth_step_deg},
              {"scale_max", o.envelope.scale_max},
              {"rel_tol", o.envelope.rel_tol},
              {"synthesis", ToJson(r.synthesis)}};
  json azimuths = json::array();
  json violations = json::array();
  for (const auto& a : r.azimuths) {
    azimuths.push_back({{"azimuth_deg", a.azimuth_deg},
                        {"critical_scale", Opt(a.critical_scale)},
                        {"stable_scale", Opt(a.stable_scale)},
                        {"class_above", a.class_above ? json(std::string(sim::D3ClassName(*a.class_above))) : json(nullptr)},
                        {"tilt_below_deg", Opt(a.tilt_below_deg)},
                        {"simulations", a.simulations},
                        {"note", a.note.empty() ? json(nullptr) : json(a.note)}});
    if (!a.monotonicity_violations.empty())
      violations.push_back({{"azimuth_deg", a.azimuth_deg}, {"unstable_scales", a.monotonicity_violations}});
  }
  doc["azimuths"] = azimuths;
  doc["monotonicity_violations"] = violations;
  doc["summary"] = {{"margin", Opt(r.margin)},
                    {"margin_azimuth_deg", Opt(r.margin_azimuth_deg)},
                    {"mean_critical_scale", Opt(r.mean_critical_scale)},
                    {"azimuths_stable_to_scale_max", r.stable_to_max}};
  json coverage = json::array();
  for (const auto& c : r.coverage_vs_scale) coverage.push_back({{"scale", c.scale}, {"coverage_pct", c.coverage_pct}});
  doc["coverage_vs_scale"] = coverage;
  if (o.at_scale) {
    json sectors = json::array();
    for (const auto& s : r.sectors)
      sectors.push_back({{"class", std::string(sim::D3ClassName(s.cls))}, {"from_deg", s.from_deg}, {"to_deg", s.to_deg}});
    doc["at_scale"] = *o.at_scale;
    doc["sectors"] = sectors;
  }
  const bool synthesis_failed = r.azimuths.empty();
  if (format == Format::kJson) {
    fmt::print("{}\n", doc.dump(2));
  } else {
    fmt::print("flip-robustness envelope of {} ({}), D3 disturbance x s, step {} deg, s <= {}, rel. tol. {}\n",
               set.name, doc["controller"].get<std::string>(), o.envelope.azimuth_step_deg, o.envelope.scale_max,
               o.envelope.rel_tol);
    fmt::print("{:>8} {:>12} {:>20} {:>16}  {}\n", "az [deg]", "s*", "class above s*", "tilt below [deg]", "note");
    for (const auto& a : doc["azimuths"])
      fmt::print("{:>8} {:>12} {:>20} {:>16}  {}\n", Cell(a["azimuth_deg"], 5), Cell(a["critical_scale"], 6),
                 a["class_above"].is_null() ? "-" : a["class_above"].get<std::string>(), Cell(a["tilt_below_deg"], 4),
                 a["note"].is_null() ? "" : a["note"].get<std::string>());
    fmt::print("margin s_min = {} at {} deg; mean s* = {}; {} azimuths stable up to {}\n",
               Cell(doc["summary"]["margin"], 6), Cell(doc["summary"]["margin_azimuth_deg"], 5),
               Cell(doc["summary"]["mean_critical_scale"], 6), r.stable_to_max, o.envelope.scale_max);
    fmt::print("coverage [%] against scale:");
    for (const auto& c : r.coverage_vs_scale) fmt::print("  {:g}: {:.1f}", c.scale, c.coverage_pct);
    fmt::print("\n");
    if (!violations.empty())
      fmt::print("monotonicity violations (a stable scale above an unstable one) at {} azimuths\n", violations.size());
    if (o.at_scale) {
      fmt::print("sectors at scale {}:\n", *o.at_scale);
      for (const auto& s : r.sectors)
        fmt::print("  {:<20} {:>9.3f} .. {:>9.3f} deg\n", std::string(sim::D3ClassName(s.cls)), s.from_deg, s.to_deg);
    }
  }
  if (synthesis_failed) {
    fmt::print(stderr, "qtune: the synthesis failed ({}): no envelope\n", r.synthesis.status);
    return 1;
  }
  return 0;
}

}  // namespace

Run SetupEnvelope(CLI::App& app) {
  auto o = std::make_shared<EnvelopeCliOptions>();
  CLI::App* sub = app.add_subcommand("envelope", "Flip-robustness envelope: critical D3 disturbance scale per azimuth");
  sub->add_option("--controller", o->controller, ControllerChoices() + " (default: the controller of --params)")
      ->check(NonEmpty());
  sub->add_option("--params", o->params, "Parameter file or published set")->required()->check(NonEmpty());
  sub->add_option("--scenario", o->scenario, "d3 or a sweep scenario file")->capture_default_str()->check(NonEmpty());
  sub->add_option("--plant", o->plant, "Plant parameter file (default: Table 2)")->check(NonEmpty());
  sub->add_option("--azimuth-step", o->envelope.azimuth_step_deg, "Azimuth grid step [deg], must divide 360")
      ->capture_default_str()
      ->check(RealNumber());
  sub->add_option("--scale-max", o->envelope.scale_max, "Largest disturbance scale tried (>= 1)")
      ->capture_default_str()
      ->check(RealNumber());
  sub->add_option("--rel-tol", o->envelope.rel_tol, "Relative width of the s* bracket, in (0, 0.5)")
      ->capture_default_str()
      ->check(RealNumber());
  sub->add_option("--at-scale", o->at_scale, "Also the sectors at this scale, edges to 0.01 deg")->check(RealNumber());
  sub->add_option("--threads", o->envelope.threads, "Azimuths in parallel (results do not depend on it)")
      ->capture_default_str()
      ->check(IntegerIn(1, kMaxThreads));
  sub->add_option("--format", o->format, "table or json")->capture_default_str();
  sub->add_flag("--quiet", o->quiet, "No progress on stderr");
  return [o] { return RunEnvelope(*o); };
}

}  // namespace qtune::cli
