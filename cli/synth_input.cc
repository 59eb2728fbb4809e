#include "synth_input.h"

#include <cmath>
#include <cstddef>
#include <initializer_list>

#include <fmt/format.h>

#include "qtune/core/error.h"
#include "qtune/core/text.h"
#include "qtune/json/reader.h"

namespace qtune::cli {
namespace {

using nlohmann::json;
using qtune::json::Value;

// The documentation keys "name" and "source", when present, must be strings.
void DocumentationStrings(const Value& in) {
  for (const char* key : {"name", "source"})
    if (in.Contains(key)) (void)in.String(key);
}

// A row-major nested array -> matrix (json::Value::AsMatrix: every row the same length, finite entries, at most
// 1000 x 1000: the solvers are dense O(n^3), so beyond that an input is a mistake or a job for a sparse solver).
Eigen::MatrixXd Matrix(const Value& in, const char* key, bool required = true) {
  if (!in.Has(key)) {
    if (required) in.Fail(fmt::format("missing matrix '{}'", key));
    return Eigen::MatrixXd();
  }
  return in.At(key).AsMatrix(1000);
}

Value Input(const json& in, const std::string& file) { return Value(in, "--input " + file); }

}  // namespace

json ParseSynthInput(const std::string& text, const std::string& file) {
  json j = qtune::json::ParseStrict(text, "--input " + file);
  Input(j, file).RequireObject();
  return j;
}

json ReadSynthInput(const std::string& file) {
  return ParseSynthInput(qtune::json::ReadInputFile(file, "--input " + file), file);
}

CareInput ParseCareInput(const json& j, const std::string& file) {
  const Value in = Input(j, file);
  in.OnlyKeys({"A", "B", "Q", "R", "S", "name", "source"});
  DocumentationStrings(in);
  CareInput c;
  c.A = Matrix(in, "A");
  c.B = Matrix(in, "B");
  c.Q = Matrix(in, "Q");
  c.R = Matrix(in, "R");
  c.S = Matrix(in, "S", false);
  return c;
}

HinfInput ParseHinfInput(const json& j, const std::string& file) {
  const Value in = Input(j, file);
  in.OnlyKeys({"A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22", "gamma", "mode", "gamma_rel_tol", "name",
               "source"});
  DocumentationStrings(in);
  HinfInput h;
  control::GeneralizedPlant& g = h.plant;
  g.A = Matrix(in, "A");
  g.B1 = Matrix(in, "B1");
  g.B2 = Matrix(in, "B2");
  g.C1 = Matrix(in, "C1");
  g.C2 = Matrix(in, "C2");
  g.D11 = Matrix(in, "D11");
  g.D12 = Matrix(in, "D12");
  g.D21 = Matrix(in, "D21");
  g.D22 = Matrix(in, "D22");
  if (in.Contains("mode") && !in.At("mode").IsString())
    in.At("mode").Fail("must be a string (state-feedback or output-feedback)");
  h.mode = in.StringOr("mode", "state-feedback");
  if (h.mode != "state-feedback" && h.mode != "output-feedback")
    in.At("mode").Fail(fmt::format("is unknown: '{}' (expected state-feedback or output-feedback)", Printable(h.mode)));
  if (in.Has("gamma")) {
    h.gamma = in.Number("gamma");
    if (!(h.gamma > 0)) in.At("gamma").Fail(fmt::format("must be positive, got {}", h.gamma));
  }
  if (in.Contains("gamma_rel_tol")) {
    const Value t = in.At("gamma_rel_tol");
    if (!t.raw().is_number() || !(t.raw().get<double>() > 0.0 && t.raw().get<double>() < 1.0))
      t.Fail(fmt::format("must be a number in (0, 1), got {}", qtune::json::Echo(t.raw())));
    h.gamma_rel_tol = t.raw().get<double>();
  }
  return h;
}

}  // namespace qtune::cli
