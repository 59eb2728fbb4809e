// qtune synth care|lqr|hinf --input FILE.json [--format table|json]
// qtune synth lqr|hinf|pid --params FILE|NAME [--format table|json]
//
// --input: matrices as row-major nested arrays. care, lqr: A, B, Q, R (optional S, the cross term); hinf: A, B1,
// B2, C1, C2, D11, D12, D21, D22, optional "gamma" and "mode": "state-feedback" | "output-feedback" (default
// state-feedback; without gamma, gamma_opt is computed and gamma = 1.01 gamma_opt), optional "gamma_rel_tol"
// (the relative width of the final gamma_opt bracket, in (0, 1), default 1e-6). Every file may carry "name" and
// "source" strings, as the data files do; any other key is an error (a misspelt "gamma" must not be ignored).
// --params: the quadrotor hover attitude model (Eq. 70) with the weights of a parameter set, plus the Sec. 2.6
// checks (controllability rank, Routh-Hurwitz of the PID channels, closed-loop eigenvalues).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <set>
#include <sstream>
#include <vector>

#include <Eigen/Eigenvalues>

#include "commands.h"
#include "common.h"
#include "qtune/control/attitude_synthesis.h"
#include "qtune/control/hinf.h"
#include "qtune/control/riccati.h"
#include "qtune/control/stability.h"
#include "qtune/json/reader.h"
#include "report.h"
#include "synth_input.h"

namespace qtune::cli {
namespace {

struct SynthOptions {
  std::string problem;  // care, lqr, hinf, pid
  std::string input;
  std::string params;
  std::string format = "table";
  std::string plant;
};

json ToJson(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(Number(m(r, c)));
    rows.push_back(row);
  }
  return rows;
}

json ToJson(const Eigen::VectorXcd& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back({Number(v[i].real()), Number(v[i].imag())});
  return out;
}

void Print(const json& doc) {
  for (const auto& [key, value] : doc.items()) {
    if (value.is_array() && !value.empty() && value[0].is_array()) {
      fmt::print("{}:\n", key);
      for (const auto& row : value) {
        fmt::print("  ");
        for (const auto& x : row) fmt::print(" {:>13}", Cell(x, 6));
        fmt::print("\n");
      }
    } else if (value.is_object()) {
      fmt::print("{}:\n", key);
      for (const auto& [k, v] : value.items()) fmt::print("  {:<22} {}\n", k, v.is_array() ? v.dump() : Cell(v, 8));
    } else if (value.is_array()) {
      fmt::print("{:<24} {}\n", key, value.dump());
    } else {
      fmt::print("{:<24} {}\n", key, Cell(value, 10));
    }
  }
}

json SynthCareOrLqr(const json& in, const std::string& file, bool lqr) {
  const auto [A, B, Q, R, S] = ParseCareInput(in, file);
  json doc;
  if (lqr) {
    const control::LqrResult r = control::Lqr(A, B, Q, R, S);
    doc["status"] = std::string(control::CareStatusName(r.status));
    doc["X"] = ToJson(r.X);
    doc["K"] = ToJson(r.K);
    doc["residual"] = Number(r.residual);
    doc["closed_loop_poles"] = ToJson(r.closed_loop_poles);
  } else {
    const control::CareResult r = control::SolveCare(A, B, Q, R, S);
    doc["status"] = std::string(control::CareStatusName(r.status));
    doc["X"] = ToJson(r.X);
    doc["residual"] = Number(r.residual);
    doc["rcond"] = Number(r.rcond);
    doc["closed_loop_poles"] = ToJson(r.closed_loop_poles);
  }
  return doc;
}

json SynthHinf(const json& in, const std::string& file) {
  const HinfInput h = ParseHinfInput(in, file);
  const control::GeneralizedPlant& g = h.plant;
  const std::string& mode = h.mode;
  const bool state_feedback = mode == "state-feedback";
  json doc;
  doc["mode"] = mode;
  double gamma = h.gamma;
  const double rel_tol = h.gamma_rel_tol;
  const control::GammaOptResult opt = state_feedback ? control::HinfGammaOptStateFeedback(g, rel_tol)
                                                     : control::HinfGammaOptOutputFeedback(g, rel_tol);
  doc["gamma_rel_tol"] = rel_tol;
  // gamma_opt lies in (gamma_lower, gamma_opt]: the final bisection bracket.
  doc["gamma_opt"] = opt.status == control::HinfStatus::kOk ? Number(opt.gamma_opt) : json(nullptr);
  doc["gamma_lower"] = opt.status == control::HinfStatus::kOk ? Number(opt.lower) : json(nullptr);
  // Inconclusive gamma tests (numerical failures, counted as infeasible): gamma_opt may then be an overestimate.
  doc["gamma_tests_inconclusive"] = opt.inconclusive;
  if (gamma == 0.0) {
    if (opt.status != control::HinfStatus::kOk) {
      doc["status"] = std::string(control::HinfStatusName(opt.status));
      return doc;
    }
    gamma = 1.01 * opt.gamma_opt;
  }
  doc["gamma"] = gamma;
  if (state_feedback) {
    const auto r = control::HinfStateFeedback(g, gamma);
    doc["status"] = std::string(control::HinfStatusName(r.status));
    doc["X"] = ToJson(r.X);
    doc["K"] = ToJson(r.K);
    doc["residual"] = Number(r.residual);
    doc["closed_loop_norm"] = Number(r.closed_loop_norm);
    doc["closed_loop_poles"] = ToJson(r.closed_loop_poles);
  } else {
    const auto r = control::HinfOutputFeedback(g, gamma);
    doc["status"] = std::string(control::HinfStatusName(r.status));
    doc["X"] = ToJson(r.X);
    doc["Y"] = ToJson(r.Y);
    doc["Ak"] = ToJson(r.controller.A);
    doc["Bk"] = ToJson(r.controller.B);
    doc["Ck"] = ToJson(r.controller.C);
    doc["Dk"] = ToJson(r.controller.D);
    doc["closed_loop_norm"] = Number(r.closed_loop_norm);
    doc["closed_loop_poles"] = ToJson(r.closed_loop_poles);
  }
  return doc;
}

json SynthForParams(const SynthOptions& o) {
  const sim::ParameterSet set = ResolveParams(o.params);
  const model::QuadrotorParams plant = PlantFor(o.plant);
  const control::AttitudeModel m = control::HoverAttitudeModel(plant);
  json doc;
  doc["parameters"] = set.name;
  doc["controller"] = std::string(set.controller_name());
  doc["controllability_rank"] = control::ControllabilityRank(m.A, m.B);
  const std::string want = o.problem;
  if (doc["controller"] != want) {
    throw InvalidInput(fmt::format("qtune synth {} --params {}: a '{}' parameter set", want, o.params,
                                   doc["controller"].get<std::string>()));
  }
  // The law says what it offers (sim::Controller::AnalyzeAtHover): a synthesized gain, a Routh-Hurwitz check.
  const sim::HoverAnalysis analysis = set.Of().AnalyzeAtHover(plant, set.values);
  if (analysis.empty())
    throw InvalidInput(fmt::format("qtune synth --params {}: a '{}' set has no synthesis step", o.params,
                                   set.controller_name()));
  if (analysis.routh_hurwitz) {
    const char* names[] = {"phi", "theta", "psi"};
    json rh = json::object();
    for (int i = 0; i < 3; ++i) {
      const auto& c = (*analysis.routh_hurwitz)[static_cast<std::size_t>(i)];
      Eigen::VectorXcd roots = c.roots;
      rh[names[i]] = {{"a3", c.a3}, {"a2", c.a2}, {"a1", c.a1}, {"a0", c.a0}, {"stable", c.stable},
                      {"roots", ToJson(roots)}};
    }
    doc["routh_hurwitz"] = rh;
  }
  if (!analysis.gain) return doc;
  const control::AttitudeGain& gain = *analysis.gain;
  if (analysis.gain_has_gamma) {
    doc["gamma_opt"] = Number(gain.gamma_opt);
    doc["gamma"] = Number(gain.gamma);
    doc["closed_loop_norm"] = Number(gain.closed_loop_norm);
  }
  doc["status"] = gain.status;
  doc["K"] = ToJson(Eigen::MatrixXd(gain.K));
  doc["residual"] = Number(gain.residual);
  doc["closed_loop_poles"] = ToJson(gain.closed_loop_poles);
  return doc;
}

int RunSynth(const SynthOptions& o) {
  const Format format = ParseFormat(o.format);
  if (o.input.empty() == o.params.empty())
    throw InvalidInput("qtune synth: give exactly one of --input FILE.json or --params SET");
  json doc;
  if (!o.params.empty()) {
    if (o.problem == "care") throw InvalidInput("qtune synth care: takes --input, not --params");
    doc = SynthForParams(o);
  } else {
    if (o.problem != "care" && o.problem != "lqr" && o.problem != "hinf")
      throw InvalidInput(fmt::format(
          "qtune synth {}: takes --params, not --input (--input is for care, lqr, hinf)", o.problem));
    if (!o.plant.empty()) throw InvalidInput("qtune synth: --plant applies to --params only (--input carries its matrices)");
    const json in = ReadSynthInput(o.input);
    try {
      doc = o.problem == "hinf" ? SynthHinf(in, o.input) : SynthCareOrLqr(in, o.input, o.problem == "lqr");
    } catch (const InvalidInput& e) {  // the library's size and value checks: name the file
      const std::string what = e.what();
      if (what.rfind("--input", 0) == 0) throw;
      throw InvalidInput(fmt::format("--input {}: {}", o.input, what));
    }
  }
  if (format == Format::kJson) fmt::print("{}\n", doc.dump(2));
  else Print(doc);
  const bool ok = !doc.contains("status") || doc["status"] == "ok";
  if (!ok) fmt::print(stderr, "qtune: the synthesis ended with status {}\n", doc["status"].get<std::string>());
  return ok ? 0 : 1;
}

}  // namespace

Run SetupSynth(CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* sub = app.add_subcommand("synth", "Riccati / LQR / H-infinity synthesis, and the Sec. 2.6 checks");
  // care, lqr, hinf with --input; with --params, any registered controller whose law has a linear analysis.
  std::vector<std::string> problems = {"care"};
  for (const std::string& name : sim::ControllerNames()) problems.push_back(name);
  sub->add_option("problem", o->problem,
                  fmt::format("care, lqr or hinf (--input); with --params a controller ({})",
                              fmt::join(sim::ControllerNames(), ", ")))
      ->required()
      ->check(CLI::IsMember(problems));
  sub->add_option("--input", o->input, "Matrices as JSON (row-major nested arrays)")->check(NonEmpty());
  sub->add_option("--params", o->params, "A parameter set: the quadrotor attitude model with its weights")->check(NonEmpty());
  sub->add_option("--plant", o->plant, "Plant parameter file for --params (default: Table 2)")->check(NonEmpty());
  sub->add_option("--format", o->format, "table or json")->capture_default_str();
  return [o] { return RunSynth(*o); };
}

}  // namespace qtune::cli
