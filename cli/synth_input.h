// The --input reader of qtune synth (its format: synth_command.cc): the file's matrices and options, parsed and
// checked, apart from the synthesis itself so that tests/fuzz/synth_input_fuzz.cc reaches it without the CLI.
// Every failure is qtune::InvalidInput with one line starting "--input FILE:".
#pragma once

#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "qtune/control/hinf.h"

namespace qtune::cli {

// The text of FILE as a JSON object (the strict reader: duplicate keys are errors).
nlohmann::json ParseSynthInput(const std::string& text, const std::string& file);
nlohmann::json ReadSynthInput(const std::string& file);  // json::ReadInputFile then ParseSynthInput

// synth care|lqr: A, B, Q, R and the optional cross term S (empty when absent).
struct CareInput {
  Eigen::MatrixXd A, B, Q, R, S;
};
CareInput ParseCareInput(const nlohmann::json& in, const std::string& file);

// synth hinf: the generalized plant, the mode, gamma (0 when not given: computed from gamma_opt) and the
// relative width of the final gamma_opt bracket.
struct HinfInput {
  control::GeneralizedPlant plant;
  std::string mode = "state-feedback";  // or "output-feedback"
  double gamma = 0.0;
  double gamma_rel_tol = 1e-6;
};
HinfInput ParseHinfInput(const nlohmann::json& in, const std::string& file);

}  // namespace qtune::cli
