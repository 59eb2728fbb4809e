#include "synth_input.h"

#include <cmath>
#include <cstddef>
#include <initializer_list>

#include <fmt/format.h>

#include "qtune/core/error.h"
#include "qtune/core/text.h"
#include "qtune/io/data.h"
#include "qtune/io/json.h"

namespace qtune::cli {
namespace {

using nlohmann::json;

// Rejects keys outside `allowed` and the documentation keys "name" and "source" (which must be strings).
void RequireKnownKeys(const json& in, const std::string& file, std::initializer_list<const char*> allowed) {
  std::string expected;
  for (const char* k : allowed) expected += (expected.empty() ? "" : ", ") + std::string(k);
  for (const auto& [key, value] : in.items()) {
    if (key == "name" || key == "source") {
      if (!value.is_string()) throw InvalidInput(fmt::format("--input {}: '{}' must be a string", file, key));
      continue;
    }
    bool known = false;
    for (const char* k : allowed) known = known || key == k;
    if (!known)
      throw InvalidInput(fmt::format("--input {}: unknown key '{}' (expected {}, name, source)", file, Printable(key),
                                     expected));
  }
}

// A row-major nested array -> matrix, every row the same length, every entry a finite number.
Eigen::MatrixXd Matrix(const json& j, const std::string& file, const std::string& key, bool required = true) {
  if (!j.contains(key) || j[key].is_null()) {
    if (required) throw InvalidInput(fmt::format("--input {}: missing matrix '{}'", file, key));
    return Eigen::MatrixXd();
  }
  const json& m = j[key];
  auto bad = [&](const std::string& why) {
    return InvalidInput(fmt::format("--input {}: matrix '{}' {}", file, key, why));
  };
  if (!m.is_array() || m.empty()) throw bad("must be a non-empty array of rows");
  const std::size_t cols = m[0].is_array() ? m[0].size() : 0;
  if (cols == 0) throw bad("must be an array of non-empty rows (row-major nested arrays)");
  // The solvers are dense O(n^3) (a 12 x 12 Hamiltonian takes microseconds, n = 3000 minutes): beyond this size
  // an input is a mistake or a job for a sparse solver.
  constexpr std::size_t kMaxSize = 1000;
  if (m.size() > kMaxSize || cols > kMaxSize)
    throw bad(fmt::format("is {} x {}; at most {} x {} (dense solvers)", m.size(), cols, kMaxSize, kMaxSize));
  Eigen::MatrixXd out(static_cast<Eigen::Index>(m.size()), static_cast<Eigen::Index>(cols));
  for (std::size_t r = 0; r < m.size(); ++r) {
    if (!m[r].is_array() || m[r].size() != cols) throw bad(fmt::format("row {} does not have {} entries", r, cols));
    for (std::size_t c = 0; c < cols; ++c) {
      if (!m[r][c].is_number()) throw bad(fmt::format("entry ({}, {}) is not a number", r, c));
      const double v = m[r][c].get<double>();
      if (!std::isfinite(v)) throw bad(fmt::format("entry ({}, {}) is not finite", r, c));
      out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = v;
    }
  }
  return out;
}

}  // namespace

json ParseSynthInput(const std::string& text, const std::string& file) {
  json j = io::ParseJsonStrict(text, "--input " + file);
  if (!j.is_object()) throw InvalidInput(fmt::format("--input {}: expected a JSON object", file));
  return j;
}

json ReadSynthInput(const std::string& file) { return ParseSynthInput(io::ReadInputFile(file, "--input " + file), file); }

CareInput ParseCareInput(const json& in, const std::string& file) {
  RequireKnownKeys(in, file, {"A", "B", "Q", "R", "S"});
  CareInput c;
  c.A = Matrix(in, file, "A");
  c.B = Matrix(in, file, "B");
  c.Q = Matrix(in, file, "Q");
  c.R = Matrix(in, file, "R");
  c.S = Matrix(in, file, "S", false);
  return c;
}

HinfInput ParseHinfInput(const json& in, const std::string& file) {
  RequireKnownKeys(in, file,
                   {"A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22", "gamma", "mode", "gamma_rel_tol"});
  HinfInput h;
  control::GeneralizedPlant& g = h.plant;
  g.A = Matrix(in, file, "A");
  g.B1 = Matrix(in, file, "B1");
  g.B2 = Matrix(in, file, "B2");
  g.C1 = Matrix(in, file, "C1");
  g.C2 = Matrix(in, file, "C2");
  g.D11 = Matrix(in, file, "D11");
  g.D12 = Matrix(in, file, "D12");
  g.D21 = Matrix(in, file, "D21");
  g.D22 = Matrix(in, file, "D22");
  if (in.contains("mode") && !in["mode"].is_string())
    throw InvalidInput(fmt::format("--input {}: 'mode' must be a string (state-feedback or output-feedback)", file));
  h.mode = in.value("mode", "state-feedback");
  if (h.mode != "state-feedback" && h.mode != "output-feedback")
    throw InvalidInput(fmt::format("--input {}: unknown mode '{}' (expected state-feedback or output-feedback)", file,
                                   Printable(h.mode)));
  if (in.contains("gamma") && !in["gamma"].is_null()) {
    if (!in["gamma"].is_number()) throw InvalidInput(fmt::format("--input {}: 'gamma' must be a number", file));
    h.gamma = in["gamma"].get<double>();
    if (!(std::isfinite(h.gamma) && h.gamma > 0))
      throw InvalidInput(fmt::format("--input {}: 'gamma' must be positive, got {}", file, h.gamma));
  }
  if (in.contains("gamma_rel_tol")) {
    const json& t = in["gamma_rel_tol"];
    if (!t.is_number() || !(t.get<double>() > 0.0 && t.get<double>() < 1.0))
      throw InvalidInput(fmt::format("--input {}: 'gamma_rel_tol' must be a number in (0, 1), got {}", file, t.dump()));
    h.gamma_rel_tol = t.get<double>();
  }
  return h;
}

}  // namespace qtune::cli
