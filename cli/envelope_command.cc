// qtune envelope [--controller C] --params P [--azimuth-step 15] [--scale-max 200] [--rel-tol 1e-3]
//                [--at-scale S] [--threads N] [--scenario d3|FILE] [--format table|json] [--quiet]
// The flip-robustness envelope (qtune/sim/envelope.h): the critical disturbance scale s*(alpha) per azimuth,
// the margin min s*, coverage against scale, and with --at-scale the sectors with measured edges.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <optional>

#include "commands.h"
#include "common.h"
#include "qtune/core/math.h"
#include "qtune/model/disturbance.h"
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

  // The disturbance at s = 1 (docs/model.md section 3): the force F(a) = [F_h cos a, F_h sin a, F_z] [N] at
  // r_cp, whose moment r_cp x F(a) [N m] is what acts on the attitude plant; s scales both.
  const Eigen::Vector3d r_cp = scenario.wind.r_cp;
  double moment_min = std::numeric_limits<double>::infinity(), moment_max = 0.0;
  for (const auto& a : r.azimuths) {
    const double m =
        r_cp.cross(model::AzimuthForce(a.azimuth_deg * kDegToRad, scenario.sweep_horizontal_force,
                                       scenario.sweep_vertical_force))
            .norm();
    moment_min = std::min(moment_min, m);
    moment_max = std::max(moment_max, m);
  }
  const json disturbance = {{"horizontal_force_N", scenario.sweep_horizontal_force},
                            {"vertical_force_N", scenario.sweep_vertical_force},
                            {"r_cp_m", {r_cp[0], r_cp[1], r_cp[2]}},
                            {"moment_min_N_m", r.azimuths.empty() ? json(nullptr) : Number(moment_min)},
                            {"moment_max_N_m", r.azimuths.empty() ? json(nullptr) : Number(moment_max)}};
  json doc = {{"controller", std::string(set.controller_name())},
              {"disturbance_at_unit_scale", disturbance},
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
                    {"mean_critical_scale_capped", Opt(r.mean_critical_scale_capped)},
                    {"azimuths_stable_to_scale_max", r.stable_to_max}};
  json coverage = json::array();
  for (const auto& c : r.coverage_vs_scale) coverage.push_back({{"scale", c.scale}, {"coverage_pct", c.coverage_pct}});
  doc["coverage_vs_scale"] = coverage;
  if (o.at_scale) {
    json sectors = json::array();
    for (const auto& s : r.sectors)
      sectors.push_back({{"class", std::string(sim::D3ClassName(s.cls))},
                         {"from_deg", s.from_deg},
                         {"to_deg", s.to_deg},  // past 360 for a sector through 0
                         {"wraps_through_zero", s.to_deg > 360.0}});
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
    fmt::print(
        "disturbance at s = 1: F = [{0:g} cos a, {0:g} sin a, {1:g}] N at r_cp = [{2:g}, {3:g}, {4:g}] m, "
        "moment "
        "|r_cp x F| {5} to {6} N m over the azimuths; s scales both\n",
        scenario.sweep_horizontal_force, scenario.sweep_vertical_force, r_cp[0], r_cp[1], r_cp[2],
        Cell(disturbance["moment_min_N_m"], 4), Cell(disturbance["moment_max_N_m"], 4));
    fmt::print("{:>8} {:>12} {:>20} {:>16}  {}\n", "az [deg]", "s*", "class above s*", "tilt below [deg]", "note");
    for (const auto& a : doc["azimuths"])
      fmt::print("{:>8} {:>12} {:>20} {:>16}  {}\n", Cell(a["azimuth_deg"], 5), Cell(a["critical_scale"], 6),
                 a["class_above"].is_null() ? "-" : a["class_above"].get<std::string>(), Cell(a["tilt_below_deg"], 4),
                 a["note"].is_null() ? "" : a["note"].get<std::string>());
    fmt::print(
        "tilt below: the worst tilt acos(cos phi cos theta) at the largest stable scale; the classes judge "
        "the "
        "per-axis excursion max(|phi|, |theta|) (safe <= {:g} deg), which never exceeds the tilt\n",
        scenario.d3.thresholds.safe_excursion_deg);
    fmt::print("margin s_min = {} at {} deg; mean s* = {} over the {} azimuths with an s*",
               Cell(doc["summary"]["margin"], 6), Cell(doc["summary"]["margin_azimuth_deg"], 5),
               Cell(doc["summary"]["mean_critical_scale"], 6),
               r.azimuths.size() - static_cast<std::size_t>(r.stable_to_max));
    if (r.stable_to_max > 0)
      fmt::print(" ({} counting the {} azimuths stable up to {} at {})",
                 Cell(doc["summary"]["mean_critical_scale_capped"], 6), r.stable_to_max, o.envelope.scale_max,
                 o.envelope.scale_max);
    fmt::print("; {} azimuths stable up to {}\n", r.stable_to_max, o.envelope.scale_max);
    fmt::print("coverage [%] against scale:");
    for (const auto& c : r.coverage_vs_scale) fmt::print("  {:g}: {:.1f}", c.scale, c.coverage_pct);
    fmt::print("\n");
    if (!violations.empty())
      fmt::print("monotonicity violations (a stable scale above an unstable one) at {} azimuths\n", violations.size());
    if (o.at_scale) {
      fmt::print("sectors at scale {}:\n", *o.at_scale);
      for (const auto& s : r.sectors) {
        // Within [0, 360): a sector through 0 shows its end past the wrap.
        const bool wraps = s.to_deg > 360.0;
        fmt::print("  {:<20} {:>9.3f} .. {:>9.3f} deg{}\n", std::string(sim::D3ClassName(s.cls)), s.from_deg,
                   wraps ? s.to_deg - 360.0 : s.to_deg, wraps ? " (through 0)" : "");
      }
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
