#include "qtune/io/data.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

#include "qtune/core/error.h"
#include "qtune/core/math.h"
#include "qtune/core/text.h"
#include "qtune/json/reader.h"

#ifndef QTUNE_DATA_DIR_DEFAULT
#define QTUNE_DATA_DIR_DEFAULT "data"
#endif

namespace qtune::io {
namespace {

namespace fs = std::filesystem;

// Every object of a data file is read through json::Value (qtune/json/reader.h): one rule for keys, numbers and
// names, and messages "<file>: <JSON path>: <problem>".
using json::Value;

// The root object of a data file.
Value Root(const json::Json& j, const fs::path& file) {
  Value r(j, file.string());
  r.RequireObject();
  return r;
}

std::string NameOr(const Value& r, std::string_view key, const std::string& fallback) {
  return r.Has(key) ? r.Name(key) : fallback;
}

}  // namespace

namespace {

std::mutex& PackageDataDirMutex() {
  static std::mutex m;
  return m;
}
std::string& PackageDataDir() {
  static std::string dir;
  return dir;
}

// <directory of the running executable>/../share/qtune/data: the installed CLI finds the data of its own prefix,
// wherever the prefix was moved. Empty if /proc/self/exe cannot be read.
fs::path DataDirBesideExecutable() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) return {};
  return exe.parent_path().parent_path() / "share" / "qtune" / "data";
}

}  // namespace

void SetPackageDataDir(const char* dir) {
  std::lock_guard lock(PackageDataDirMutex());
  PackageDataDir() = dir ? dir : "";
}

std::vector<fs::path> DataDirCandidates() {
  std::vector<fs::path> out;
  {
    std::lock_guard lock(PackageDataDirMutex());
    if (!PackageDataDir().empty()) out.emplace_back(PackageDataDir());
  }
  if (fs::path beside = DataDirBesideExecutable(); !beside.empty()) out.push_back(std::move(beside));
  out.emplace_back(QTUNE_DATA_DIR_DEFAULT);
#ifdef QTUNE_DATA_DIR_INSTALLED
  out.emplace_back(QTUNE_DATA_DIR_INSTALLED);
#endif
  return out;
}

fs::path DataDir() {
  const char* env = std::getenv("QTUNE_DATA_DIR");
  if (env && !*env) throw InvalidInput("QTUNE_DATA_DIR is set but empty (unset it for the default data directory)");
  if (env) {
    const fs::path dir(env);
    if (!fs::is_directory(dir)) {
      std::error_code ec;
      throw InvalidInput(fmt::format("data directory {} (QTUNE_DATA_DIR) {}", Printable(dir.string(), 200),
                                     fs::exists(dir, ec) ? "is not a directory" : "does not exist"));
    }
    return dir;
  }
  // A data directory is one with the plant file in it (a bare share/qtune/ left by another package is not).
  const auto candidates = DataDirCandidates();
  for (const fs::path& dir : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(dir / "plant" / "table2.json", ec)) return dir;
  }
  std::vector<std::string> tried;
  for (const auto& dir : candidates) tried.push_back(dir.string());
  throw InvalidInput(fmt::format("no data directory found (tried {}; set QTUNE_DATA_DIR)", fmt::join(tried, ", ")));
}

model::QuadrotorParams LoadPlantParams(const fs::path& file) {
  const json::Json j = json::ReadFile(file);
  const Value r = Root(j, file);
  r.OnlyKeys({"source", "notes", "units", "mass", "gravity", "inertia", "rotor_inertia", "arm_length",
              "thrust_coefficient", "drag_coefficient", "translational_damping", "rotational_damping", "u1_max",
              "u23_max", "u4_max", "tau_rp_max"});
  r.DocumentationStrings();
  model::QuadrotorParams p;
  p.mass = r.Number("mass");
  p.gravity = r.Number("gravity");
  p.inertia = r.Vector3("inertia");
  p.rotor_inertia = r.Number("rotor_inertia");
  p.arm_length = r.Number("arm_length");
  p.thrust_coefficient = r.Number("thrust_coefficient");
  p.drag_coefficient = r.Number("drag_coefficient");
  p.translational_damping = r.Vector3("translational_damping");
  p.rotational_damping = r.Vector3("rotational_damping");
  p.u1_max = r.Number("u1_max");
  p.u23_max = r.Number("u23_max");
  p.u4_max = r.Number("u4_max");
  // tau_rp_max = l u23_max is derived and informational (printed rounded in Table 2): when given it must agree, so
  // that an edited value is not silently ignored. units, when given, maps keys to unit strings.
  if (r.Has("tau_rp_max")) {
    const double tau = r.Number("tau_rp_max");
    const double derived = p.arm_length * p.u23_max;
    if (!(std::abs(tau - derived) <= 1e-3 * std::abs(derived) + 5e-4))
      throw InvalidInput(fmt::format("{}: 'tau_rp_max' = {} disagrees with arm_length * u23_max = {} (it is derived, "
                                     "not an input)", file.string(), tau, derived));
  }
  if (r.Has("units")) {
    const Value units = r.At("units");
    for (const auto& [key, value] : units.RequireObject().raw().items()) (void)units.String(key);
  }
  try {
    p.Validate();
  } catch (const InvalidInput& e) {
    throw InvalidInput(fmt::format("{}: {}", file.string(), e.what()));
  }
  return p;
}

model::QuadrotorParams DefaultPlantParams() { return LoadPlantParams(DataDir() / "plant" / "table2.json"); }

sim::Scenario LoadScenario(const fs::path& file) {
  const json::Json j = json::ReadFile(file);
  const Value r = Root(j, file);
  r.OnlyKeys({"name", "description", "source", "notes", "plant", "metrics", "horizon", "reference",
              "disturbance", "integrator", "solver", "sampling", "step_metrics", "tracking_metrics",
              "sweep"});
  r.DocumentationStrings();
  sim::Scenario s;
  s.name = r.Name("name");
  s.description = r.StringOr("description", "");
  const std::string plant = r.String("plant");
  if (plant == "full") s.plant = sim::PlantKind::kFull;
  else if (plant == "attitude") s.plant = sim::PlantKind::kAttitudeOnly;
  else throw InvalidInput(fmt::format("{}: unknown plant '{}' (expected full or attitude)", r.where(),
                                       Printable(plant)));
  const std::string metrics = r.String("metrics");
  if (metrics == "step") s.metrics = sim::MetricsKind::kStep;
  else if (metrics == "tracking") s.metrics = sim::MetricsKind::kTracking;
  else if (metrics == "sweep") s.metrics = sim::MetricsKind::kSweep;
  else throw InvalidInput(fmt::format("{}: unknown metrics '{}' (expected step, tracking or sweep)", r.where(),
                                       Printable(metrics)));
  s.horizon = r.Number("horizon");
  // Blocks of another kind of scenario would be ignored; they are errors instead.
  auto only_for = [&](const char* key, bool allowed, const char* kind) {
    if (r.Has(key) && !allowed)
      throw InvalidInput(fmt::format("{}: '{}' applies only to {} scenarios", r.where(), key, kind));
  };
  only_for("step_metrics", s.metrics == sim::MetricsKind::kStep, "step");
  only_for("tracking_metrics", s.metrics == sim::MetricsKind::kTracking, "tracking");
  only_for("sweep", s.metrics == sim::MetricsKind::kSweep, "sweep");
  only_for("reference", s.plant == sim::PlantKind::kFull, "full-plant");

  if (r.Has("reference")) {
    const Value ref = r.At("reference");
    const std::string kind = ref.String("kind");
    if (kind == "step") {
      ref.OnlyKeys({"kind", "t_step", "position", "yaw_deg"});
      s.reference.kind = model::Reference::Kind::kStep;
      s.reference.t_step = ref.Number("t_step");
      s.reference.position_final = ref.Vector3("position");
      s.reference.yaw_final = ref.Number("yaw_deg") * kDegToRad;
    } else if (kind == "helix") {
      ref.OnlyKeys({"kind", "radius", "angular_rate", "climb_rate", "z0", "yaw_deg"});
      s.reference.kind = model::Reference::Kind::kHelix;
      s.reference.radius = ref.Number("radius");
      s.reference.angular_rate = ref.Number("angular_rate");
      s.reference.climb_rate = ref.Number("climb_rate");
      s.reference.z0 = ref.Number("z0");
      s.reference.helix_yaw = ref.Number("yaw_deg") * kDegToRad;
    } else {
      throw InvalidInput(fmt::format("{}: unknown reference kind '{}' (expected step or helix)", ref.where(),
                                     Printable(kind)));
    }
  } else if (s.plant == sim::PlantKind::kFull) {
    throw InvalidInput(fmt::format("{}: missing key 'reference'", r.where()));
  }

  if (r.Has("disturbance")) {
    const Value d = r.At("disturbance");
    d.OnlyKeys({"force", "r_cp", "t_on", "t_off", "tau_g"});
    // A sweep sets the force per azimuth; any other disturbance needs its force (no silent zero wind).
    if (s.metrics == sim::MetricsKind::kSweep) {
      if (d.Has("force"))
        throw InvalidInput(fmt::format("{}: a sweep sets the force per azimuth ('sweep' block), not 'force'",
                                       d.where()));
    } else {
      s.wind.force_B = d.Vector3("force");
    }
    s.wind.r_cp = d.Has("r_cp") ? d.Vector3("r_cp") : Eigen::Vector3d::Zero();
    s.wind.t_on = d.Number("t_on");
    s.wind.t_off = d.Number("t_off");
    s.wind.tau_g = d.Number("tau_g");
    if (!(s.wind.t_on < s.horizon))
      throw InvalidInput(fmt::format("{}: t_on = {} s is not inside the {} s horizon (the disturbance would never act)",
                                     d.where(), s.wind.t_on, s.horizon));
  }

  // The ODE integrator's settings. "solver", the block's name before 0.x, is still read (one word for one
  // meaning: "solver" is the optimizer's word on the command line and in study specs), with a note on stderr.
  if (r.Contains("integrator") && r.Contains("solver"))
    r.Fail("give the integrator's settings once, as 'integrator' ('solver' is its old name)");
  if (r.Contains("solver") && !r.Contains("integrator"))
    fmt::print(stderr,
               "qtune: note: {}: the scenario block 'solver' is now called 'integrator' (read as such)\n",
               r.where());
  const Value integrator = r.At(r.Contains("solver") ? "solver" : "integrator");
  integrator.OnlyKeys(
      {"method", "rtol", "atol", "max_step", "initial_step", "output_interval", "max_rhs_calls"});
  const std::string method = integrator.StringOr("method", "dopri5");
  if (method != "dopri5")
    throw InvalidInput(
        fmt::format("{}: unknown method '{}' (expected dopri5)", integrator.where(), Printable(method)));
  s.integrator.rtol = integrator.Number("rtol");
  s.integrator.atol = integrator.Number("atol");
  s.integrator.max_step = integrator.NumberOr("max_step", 0.0);
  s.integrator.initial_step = integrator.NumberOr("initial_step", 0.0);
  s.integrator.first_output_interval = integrator.NumberOr("output_interval", 0.0);
  const double max_rhs_calls = integrator.NumberOr("max_rhs_calls", 0.0);
  if (!(max_rhs_calls >= 0.0 && max_rhs_calls <= 1e15 && max_rhs_calls == std::floor(max_rhs_calls)))
    throw InvalidInput(fmt::format("{}: 'max_rhs_calls' must be a whole number in [0, 1e15], got {}",
                                   integrator.where(), max_rhs_calls));
  s.integrator.max_rhs_calls = static_cast<long>(max_rhs_calls);

  if (r.Has("sampling")) {
    const Value sampling = r.At("sampling");
    sampling.OnlyKeys({"max_spacing"});
    s.sample_spacing = sampling.Number("max_spacing");
  }
  if (r.Has("step_metrics")) {
    const Value m = r.At("step_metrics");
    m.OnlyKeys({"band_fraction"});
    s.band_fraction = m.Number("band_fraction");
  }
  if (s.metrics == sim::MetricsKind::kTracking) {
    Require(r.Has("disturbance"), r.where(), "a tracking scenario needs a 'disturbance' (its window sets the metrics)");
    const Value m = r.At("tracking_metrics");
    m.OnlyKeys({"pre_window", "hold", "threshold_sigmas"});
    s.tracking.wind_on = s.wind.t_on;
    s.tracking.wind_off = s.wind.t_off;
    s.tracking.pre_window = m.Number("pre_window");
    s.tracking.hold = m.Number("hold");
    s.tracking.threshold_sigmas = m.Number("threshold_sigmas");
  }
  if (s.metrics == sim::MetricsKind::kSweep) {
    Require(r.Has("disturbance"), r.where(), "a sweep scenario needs a 'disturbance' (timing and r_cp)");
    const Value sw = r.At("sweep");
    sw.OnlyKeys({"horizontal_force", "vertical_force", "azimuth_step_deg", "events", "thresholds",
                 "saturation_level"});
    s.sweep_horizontal_force = sw.Number("horizontal_force");
    s.sweep_vertical_force = sw.Number("vertical_force");
    s.azimuth_step_deg = sw.Number("azimuth_step_deg");
    const Value ev = sw.At("events");
    ev.OnlyKeys({"excursion_deg", "rate_rp"});
    s.event_excursion_deg = ev.Number("excursion_deg");
    s.event_rate_rp = ev.Number("rate_rp");
    const Value th = sw.At("thresholds");
    th.OnlyKeys({"safe_excursion_deg", "flip_excursion_deg", "rate_limit", "saturation_pct", "recovery_window",
                 "recovery_excursion_deg", "recovery_rate"});
    auto& t = s.d3.thresholds;
    t.safe_excursion_deg = th.Number("safe_excursion_deg");
    t.flip_excursion_deg = th.Number("flip_excursion_deg");
    t.rate_limit = th.Number("rate_limit");
    t.saturation_pct = th.Number("saturation_pct");
    t.recovery_window = th.Number("recovery_window");
    t.recovery_excursion_deg = th.Number("recovery_excursion_deg");
    t.recovery_rate = th.Number("recovery_rate");
    s.d3.saturation_level = sw.Number("saturation_level");
    s.d3.t_off = s.wind.t_off;
    s.d3.horizon = s.horizon;
  }
  try {
    s.Validate();
  } catch (const InvalidInput& e) {
    throw InvalidInput(fmt::format("{}: {}", file.string(), e.what()));
  }
  return s;
}

std::vector<std::string> ShippedNames(std::string_view folder) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(DataDir() / folder, ec)) {
    if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

DataFileArgument ResolveDataFile(std::string_view arg, std::string_view folder, std::string_view what) {
  if (arg.empty())
    throw InvalidInput(fmt::format("{}: empty name (expected a shipped name or a file path)", what));
  const bool maybe_name = arg.find('/') == std::string_view::npos && !arg.ends_with(".json");
  if (maybe_name) {
    const auto names = ShippedNames(folder);
    if (std::find(names.begin(), names.end(), arg) != names.end())
      return {DataDir() / folder / (std::string(arg) + ".json"), true};
    std::error_code ec;
    if (!fs::exists(fs::path(arg), ec))
      throw InvalidInput(fmt::format("unknown {} '{}' (shipped: {}; or a file path)", what, Printable(arg),
                                     fmt::join(names, ", ")));
  }
  return {fs::path(arg), false};
}

std::vector<std::string> ShippedScenarioNames() { return ShippedNames("scenarios"); }

sim::Scenario ShippedScenario(std::string_view name) {
  const DataFileArgument file = ResolveDataFile(name, "scenarios", "scenario");
  if (!file.shipped)
    throw InvalidInput(fmt::format("unknown scenario '{}' (expected one of: {})", Printable(name),
                                   fmt::join(ShippedScenarioNames(), ", ")));
  return LoadScenario(file.path);
}

sim::Scenario ResolveScenario(std::string_view arg) {
  return LoadScenario(ResolveDataFile(arg, "scenarios", "scenario").path);
}

sim::ParameterSet LoadParameterSet(const fs::path& file) {
  const json::Json j = json::ReadFile(file);
  const Value r = Root(j, file);
  r.OnlyKeys({"controller", "name", "source", "notes", "parameters"});
  r.DocumentationStrings();
  // The controller and the parameter names go to the registry as Printable: its messages echo them, and text
  // from the file must not break them over lines (every valid name is printable as it is).
  const std::string controller = Printable(r.String("controller"));  // its messages already name the file
  const sim::Controller& kind = [&]() -> const sim::Controller& {
    try {
      return sim::FindController(controller);
    } catch (const InvalidInput& e) {
      throw InvalidInput(fmt::format("{}: {}", file.string(), e.what()));
    }
  }();
  const Value params = r.At("parameters");
  std::vector<std::pair<std::string, double>> values;
  for (const auto& [key, value] : params.RequireObject().raw().items()) {
    if (!value.is_number())
      throw InvalidInput(fmt::format("{}: parameter '{}' must be a number, got {}", file.string(), Printable(key),
                                     json::Echo(value)));
    values.emplace_back(Printable(key), value.get<double>());
  }
  sim::ParameterSet set = sim::MakeParameterSet(kind, values, file.string());
  set.name = NameOr(r, "name", file.stem().string());
  set.source = r.StringOr("source", file.string());
  return set;
}

std::vector<std::string> PublishedSetNames() { return ShippedNames("params"); }

sim::ParameterSet ResolveParameterSet(std::string_view arg) {
  return LoadParameterSet(ResolveDataFile(arg, "params", "parameter set").path);
}

void SaveParameterSet(const sim::ParameterSet& set, const fs::path& file) {
  json::Json j;
  j["controller"] = std::string(set.controller_name());
  j["name"] = set.name;
  if (!set.source.empty()) j["source"] = set.source;
  json::Json params = json::Json::object();
  const auto names = sim::ParameterNames(set.Of());
  for (std::size_t i = 0; i < names.size(); ++i) params[names[i]] = set.values.at(i);
  j["parameters"] = params;
  std::ofstream out(file);
  if (!out) throw InvalidInput(fmt::format("{}: cannot write file", file.string()));
  out << j.dump(2) << "\n";
  if (!out) throw InvalidInput(fmt::format("{}: write failed", file.string()));
}

}  // namespace qtune::io
