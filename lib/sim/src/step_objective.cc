// J's step-response terms on the fly (step_objective.h). Each metric mirrors its walk in metrics.cc piece for
// piece: StepResponse for x, y, z, psi (the reference is y_initial = 0 before t0, y_final from t0 on),
// RegulationResponse's IAE and ITAE for phi and theta, Integral for the squared body rate. A sample piece
// [ta, tb] that contains t0 is split there, with the value at t0 interpolated as ForEachPiece's ValueOnPiece
// does, so both parts and the settling band's start value are those of the walks.
#include "qtune/sim/step_objective.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "piecewise.h"
#include "qtune/core/error.h"
#include "qtune/sim/plant_samples.h"

namespace qtune::sim {
namespace {

using namespace piecewise;

// The plant state of each StepChannel.
constexpr std::array<int, 6> kChannelState = {model::kX, model::kY, model::kZ, model::kPhi, model::kTheta,
                                              model::kPsi};

// Two doubles in one SSE2 register (GCC and Clang vector extensions): each operation acts on both lanes with
// the IEEE rounding of the scalar operation, so a lane's result equals the scalar code's to the bit.
using Pair = double __attribute__((vector_size(16)));
using PairMask = std::int64_t __attribute__((vector_size(16)));  // a comparison's lanes: all ones or zero
inline Pair Load(const double* p) {
  Pair v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void Store(double* p, Pair v) { std::memcpy(p, &v, sizeof v); }
inline Pair Broadcast(double x) { return Pair{x, x}; }
// std::abs: the sign bit cleared.
inline Pair Abs(Pair v) {
  constexpr std::int64_t kMagnitude = std::numeric_limits<std::int64_t>::max();
  return reinterpret_cast<Pair>(reinterpret_cast<PairMask>(v) & PairMask{kMagnitude, kMagnitude});
}

// ValueOnPiece of metrics.cc: the linear interpolant of (ta, va), (tb, vb) at x, exact at the ends.
inline double ValueOnPiece(double ta, double va, double tb, double vb, double x) {
  if (x <= ta) return va;
  if (x >= tb) return vb;
  const double w = (x - ta) / (tb - ta);
  return va + w * (vb - va);
}

class StepObjectiveAccumulator final : public PlantSampleObserver {
 public:
  StepObjectiveAccumulator(const Scenario& scenario, const StepObjectiveStop* stop)
      : t0_(scenario.reference.t_step), horizon_(scenario.horizon), stop_(stop) {
    // StepResponse's own checks, so that a scenario EvaluateStep rejects is rejected here too.
    RequireFinite(t0_, "StepResponse: t0");
    RequirePositive(scenario.band_fraction, "StepResponse: band_fraction");
    for (int j = 0; j < 4; ++j) {
      const double y_final = j < 3 ? scenario.reference.position_final[j] : scenario.reference.yaw_final;
      RequireFinite(y_final, "StepResponse: y_final");
      Require(y_final != 0.0, "StepResponse: y_final", "must differ from y_initial");
      Step& s = step_[j];
      s.y_final = y_final;
      reference_[kStepReferenceChannels[j]] = y_final;
      const double dy = y_final - 0.0;
      s.mag = std::abs(dy);
      s.sgn = dy > 0.0 ? 1.0 : -1.0;
      s.band = BandTracker{-scenario.band_fraction * s.mag, scenario.band_fraction * s.mag};
    }
  }

  // J reads positions, attitude and body rates, not the velocities.
  PlantStateMask StatesRead() const override {
    PlantStateMask mask = 0;
    for (int state : kChannelState) mask |= PlantStateMask(1u << state);
    for (int state : {model::kP, model::kQ, model::kR}) mask |= PlantStateMask(1u << state);
    return mask;
  }

  void OnSamples(const double* t, const double* x, int count) override {
    int m = 0;
    for (; m < count && !steady_; ++m) OnSample(t[m], x + 12 * m);
    if (m < count) SteadyPieces(t + m, x + 12 * m, count - m);
  }

  void OnSample(double t, const double* x) override {
    if (steady_) {
      SteadyPieces(&t, x, 1);
      return;
    }
    double v[6];
    for (int c = 0; c < 6; ++c) v[c] = x[kChannelState[c]];
    const double rate = RateSquared(x);
    if (samples_ == 0) {
      start_ = std::max(t0_, t);
      pre_step_ = t0_ > t;
      for (int j = 0; j < 4; ++j) step_[j].peak = step_[j].sgn * (v[kStepReferenceChannels[j]] - step_[j].y_final);
    } else {
      Piece(t_, v_, rate_, t, v, rate);
    }
    t_ = t;
    for (int c = 0; c < 6; ++c) v_[c] = v[c];
    rate_ = rate;
    ++samples_;
    // From here every piece lies after the step (start_ >= t0_) and the band has started: SteadyPieces' case.
    if (band_started_ && t_ >= start_) {
      steady_ = true;
      for (int c = 0; c < 6; ++c) e_[c] = reference_[c] - v_[c];
    }
  }

  bool Continue(double t) override {
    if (!stop_ || !band_started_) return true;  // bounds from the step on only
    StepObjectiveTerms bounds;
    bounds.defined = true;
    bounds.iae = iae_;
    bounds.itae = itae_;
    for (int j = 0; j < 4; ++j) {
      const Step& s = step_[j];
      bounds.overshoot_pct[j] = 100.0 * std::max(0.0, s.peak) / s.mag;
      // Outside the band at t: it comes back after t or never (then J counts 2 T_f > t - t0).
      bounds.settling_time[j] = s.band.outside ? t - t0_ : s.band.ever_outside ? s.band.last_entry - t0_ : 0.0;
    }
    bounds.omega_rms = std::sqrt(rate_integral_ / horizon_);
    if (!stop_->ShouldStop(bounds)) return true;
    stopped_ = bounds;
    return false;
  }

  StepObjectiveTerms Finish() const {
    if (stopped_) {
      StepObjectiveTerms out = *stopped_;
      out.stopped = true;
      return out;
    }
    StepObjectiveTerms out;
    out.defined = samples_ >= 2 && t_ > t0_;
    if (!out.defined) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      out.iae.fill(nan);
      out.itae.fill(nan);
      out.overshoot_pct.fill(nan);
      out.omega_rms = nan;
      return out;
    }
    out.iae = iae_;
    out.itae = itae_;
    for (int j = 0; j < 4; ++j) {
      const Step& s = step_[j];
      out.overshoot_pct[j] = 100.0 * std::max(0.0, s.peak) / s.mag;
      if (!s.band.outside) out.settling_time[j] = s.band.ever_outside ? s.band.last_entry - t0_ : 0.0;
    }
    out.omega_rms = std::sqrt(rate_integral_ / horizon_);
    return out;
  }

 private:
  struct Step {
    double y_final = 0.0, mag = 0.0, sgn = 1.0, peak = 0.0;
    BandTracker band{0.0, 0.0};
  };
  static bool IsStepChannel(int c) { return c != kChPhi && c != kChTheta; }
  // |omega_B|^2 of a sample, the integrand of the rate term.
  static double RateSquared(const double* x) {
    return x[model::kP] * x[model::kP] + x[model::kQ] * x[model::kQ] + x[model::kR] * x[model::kR];
  }

  // Piece's work on the pieces ending at t[0 .. count) after the step, once the band has started: there
  // lo = ta, a = va, and each channel's signal is its error e = reference - v (0 - v = -v for phi and
  // theta, whose IAE and ITAE depend on |v| and on where v changes sign only, so the pieces are those of
  // Piece to the bit). The six channels go in three pairs through two-lane vectors (each lane the operations
  // of PieceAbs and LinearMoment in their order, so the same bits as one channel at a time); a piece in which
  // some channel changes sign takes the split formulas of PieceAbs and PieceTimeAbs for that channel. That is
  // rare but for psi under the state-feedback laws, whose error hovers about zero once settled (a tenth of
  // LQR's pieces, a quarter of H-infinity's: 6 and 3.5 % of their J; computing the split in the vectors every
  // time instead was slower for every family).
  void SteadyPieces(const double* t, const double* x, int count) {
    // The running state in locals (registers) for the whole batch: the members are written back once.
    double ta = t_, rate_a = rate_, rate_integral = rate_integral_;
    Pair ea[3] = {Load(e_), Load(e_ + 2), Load(e_ + 4)};
    Pair iae_sum[3] = {Load(iae_.data()), Load(iae_.data() + 2), Load(iae_.data() + 4)};
    Pair itae_sum[3] = {Load(itae_.data()), Load(itae_.data() + 2), Load(itae_.data() + 4)};
    const Pair reference[3] = {Load(reference_), Load(reference_ + 2), Load(reference_ + 4)};
    for (int m = 0; m < count; ++m) {
      const double tb = t[m];
      const double* xb = x + 12 * m;
      const double h = tb - ta, wa = ta - t0_, wb = tb - t0_;
      const double rate = RateSquared(xb);
      rate_integral += PieceIntegral(h, rate_a, rate);
      const Pair half_h = Broadcast(0.5 * h), hv = Broadcast(h), wav = Broadcast(wa), wbv = Broadcast(wb);
      Pair eb[3], iae[3], itae[3];
      PairMask sign_change = {0, 0};
      for (int p = 0; p < 3; ++p) {
        const Pair v = {xb[kChannelState[2 * p]], xb[kChannelState[2 * p + 1]]};
        eb[p] = reference[p] - v;
        const Pair aa = Abs(ea[p]), ab = Abs(eb[p]);
        iae[p] = half_h * (aa + ab);                                              // PieceAbs, no sign change
        itae[p] = hv * (wav * (2.0 * aa + ab) + wbv * (aa + 2.0 * ab)) / 6.0;  // LinearMoment
        sign_change |= ((ea[p] < 0.0) & (eb[p] > 0.0)) | ((ea[p] > 0.0) & (eb[p] < 0.0));  // SignChange
      }
      if (sign_change[0] | sign_change[1]) [[unlikely]] {
        for (int c = 0; c < 6; ++c) {
          const double a = ea[c / 2][c % 2], b = eb[c / 2][c % 2];
          if (!SignChange(a, b)) continue;
          iae[c / 2][c % 2] = PieceAbs(h, a, b);
          itae[c / 2][c % 2] = PieceTimeAbs(ta, a, tb, b, t0_);
        }
      }
      for (int p = 0; p < 3; ++p) {
        iae_sum[p] += iae[p];
        itae_sum[p] += itae[p];
      }
      for (int j = 0; j < 4; ++j) {
        const int c = kStepReferenceChannels[j];
        Step& s = step_[j];
        UpdateMax(s.peak, s.sgn * (xb[kChannelState[c]] - s.y_final));
        s.band.Piece(ta, ea[c / 2][c % 2], tb, eb[c / 2][c % 2]);
      }
      ta = tb;
      rate_a = rate;
      for (int p = 0; p < 3; ++p) ea[p] = eb[p];
    }
    t_ = ta;
    rate_ = rate_a;
    rate_integral_ = rate_integral;
    for (int p = 0; p < 3; ++p) {
      Store(e_ + 2 * p, ea[p]);
      Store(iae_.data() + 2 * p, iae_sum[p]);
      Store(itae_.data() + 2 * p, itae_sum[p]);
    }
    samples_ += count;
  }
  static int StepIndex(int c) { return c == kChPsi ? 3 : c; }

  void Piece(double ta, const double* va, double rate_a, double tb, const double* vb, double rate_b) {
    rate_integral_ += PieceIntegral(tb - ta, rate_a, rate_b);
    if (pre_step_ && ta < t0_) {  // the part before the step: [ta, min(tb, t0)]
      const double hi = std::min(tb, t0_);
      for (int c = 0; c < 6; ++c) {
        const double a = ValueOnPiece(ta, va[c], tb, vb[c], ta);
        const double b = ValueOnPiece(ta, va[c], tb, vb[c], hi);
        if (IsStepChannel(c)) {
          Step& s = step_[StepIndex(c)];
          iae_[c] += PieceAbs(hi - ta, 0.0 - a, 0.0 - b);
          UpdateMax(s.peak, s.sgn * (b - s.y_final));
        } else {
          iae_[c] += PieceAbs(hi - ta, a, b);
        }
      }
    }
    if (!(tb > start_)) return;
    const double lo = std::max(ta, start_);  // the part from the step on: [max(ta, start), tb]
    for (int c = 0; c < 6; ++c) {
      const double a = ValueOnPiece(ta, va[c], tb, vb[c], lo);
      const double b = vb[c];
      if (IsStepChannel(c)) {
        Step& s = step_[StepIndex(c)];
        if (!band_started_) {
          // StepResponse's band.Start(y_final - ValueAt(y, start)): this first piece from the step holds start.
          s.band.Start(s.y_final - a);
        }
        const double ea = s.y_final - a;
        const double eb = s.y_final - b;
        iae_[c] += PieceAbs(tb - lo, ea, eb);
        itae_[c] += PieceTimeAbs(lo, ea, tb, eb, t0_);
        UpdateMax(s.peak, s.sgn * (b - s.y_final));
        s.band.Piece(lo, ea, tb, eb);
      } else {
        iae_[c] += PieceAbs(tb - lo, a, b);
        itae_[c] += PieceTimeAbs(lo, a, tb, b, t0_);
      }
    }
    band_started_ = true;
  }

  double t0_, horizon_;
  const StepObjectiveStop* stop_;
  std::optional<StepObjectiveTerms> stopped_;  // the bounds at the stop
  double start_ = 0.0;
  bool pre_step_ = false;
  bool band_started_ = false;
  long samples_ = 0;
  double t_ = 0.0, v_[6] = {}, rate_ = 0.0;  // the previous sample (v_ until steady_, e_ from then on)
  bool steady_ = false;
  alignas(16) double e_[6] = {};
  alignas(16) double reference_[6] = {};  // y_final of x, y, z, psi; 0 for phi and theta
  std::array<double, 6> iae_{}, itae_{};
  Step step_[4];
  double rate_integral_ = 0.0;
};

}  // namespace

StepObjectiveTerms EvaluateStepObjective(const model::QuadrotorParams& plant, const Controller& controller,
                                         std::span<const double> values, const Scenario& scenario,
                                         const StepObjectiveStop* stop) {
  if (scenario.metrics != MetricsKind::kStep)
    throw InvalidInput(fmt::format("scenario {}: is not a step scenario", scenario.name));
  StepObjectiveAccumulator accumulator(scenario, stop);
  SynthesisInfo synthesis;
  const auto sim = controller.SimulateCascadeSamples(plant, values, scenario, accumulator, &synthesis);
  StepObjectiveTerms out = accumulator.Finish();
  out.synthesis = synthesis;
  if (sim) out.sim = *sim;
  return out;
}

StepObjectiveTerms StepObjectiveTermsOf(const StepEvaluation& e) {
  StepObjectiveTerms out;
  out.synthesis = e.synthesis;
  out.sim = e.sim;
  out.defined = !std::isnan(e.omega_rms);  // EvaluateStep leaves every metric NaN for a run without a step response
  for (int c = 0; c < 6; ++c) {
    out.iae[c] = e.channels[c].iae;
    out.itae[c] = e.channels[c].itae;
  }
  for (int j = 0; j < 4; ++j) {
    const StepResponseMetrics& m = e.channels[kStepReferenceChannels[j]];
    out.overshoot_pct[j] = m.overshoot_pct.value_or(std::numeric_limits<double>::quiet_NaN());
    out.settling_time[j] = m.settling_time;
  }
  out.omega_rms = e.omega_rms;
  return out;
}

}  // namespace qtune::sim
