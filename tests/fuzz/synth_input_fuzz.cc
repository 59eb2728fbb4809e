// The --input reader of qtune synth (cli/synth_input.h), then, for small matrices, the synthesis it feeds: the
// library's size and value checks must turn every mismatch into InvalidInput as well. An object with "B1" is read
// as an H-infinity input, anything else as a CARE/LQR input.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "qtune/control/hinf.h"
#include "qtune/control/riccati.h"
#include "synth_input.h"

namespace {

// The synthesis is dense O(n^3) and bisects gamma: past a few states an input spends the fuzzer's time on
// arithmetic instead of on the checks.
constexpr Eigen::Index kMaxSynthSize = 6;
bool Small(const Eigen::MatrixXd& m) { return m.rows() <= kMaxSynthSize && m.cols() <= kMaxSynthSize; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace qtune;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::ExpectReaderContract([&] {
    const nlohmann::json in = cli::ParseSynthInput(text, "fuzz.json");
    if (in.contains("B1")) {
      const cli::HinfInput h = cli::ParseHinfInput(in, "fuzz.json");
      const control::GeneralizedPlant& g = h.plant;
      for (const auto* m : {&g.A, &g.B1, &g.B2, &g.C1, &g.C2, &g.D11, &g.D12, &g.D21, &g.D22})
        if (!Small(*m)) return;
      if (h.mode == "state-feedback") {
        (void)control::HinfGammaOptStateFeedback(g, h.gamma_rel_tol);
        if (h.gamma > 0) (void)control::HinfStateFeedback(g, h.gamma);
      } else {
        (void)control::HinfGammaOptOutputFeedback(g, h.gamma_rel_tol);
        if (h.gamma > 0) (void)control::HinfOutputFeedback(g, h.gamma);
      }
    } else {
      const cli::CareInput c = cli::ParseCareInput(in, "fuzz.json");
      for (const auto* m : {&c.A, &c.B, &c.Q, &c.R, &c.S})
        if (!Small(*m)) return;
      (void)control::SolveCare(c.A, c.B, c.Q, c.R, c.S);
      (void)control::Lqr(c.A, c.B, c.Q, c.R, c.S);
    }
  });
  return 0;
}
