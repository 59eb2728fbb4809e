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
    for (; m < count; ++m) SteadyPiece(t[m], x + 12 * m);
  }

  void OnSample(double t, const double* x) override {
    if (steady_) {
      SteadyPiece(t, x);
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
    // From here every piece lies after the step (start_ >= t0_) and the band has started: SteadyPiece's case.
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

  // Piece's work on a piece [t_, t] after the step, once the band has started: there lo = ta, a = va, and
  // each channel's signal is its error e = reference - v (0 - v = -v for phi and theta, whose IAE and ITAE
  // depend on |v| and on where v changes sign only, so the pieces are those of Piece to the bit). The six
  // channels go in three pairs through two-lane vectors (each lane the operations of PieceAbs and
  // LinearMoment in their order, so the same bits as one channel at a time); a piece in which some channel
  // changes sign, which is rare, takes the split formulas of PieceAbs and PieceTimeAbs for that channel.
  void SteadyPiece(double tb, const double* x) {
    const double ta = t_;
    const double h = tb - ta, wa = ta - t0_, wb = tb - t0_;
    const double rate = RateSquared(x);
    rate_integral_ += PieceIntegral(h, rate_, rate);
    alignas(16) double v[6], eb[6], iae[6], itae[6];
    for (int c = 0; c < 6; ++c) v[c] = x[kChannelState[c]];
    const Pair half_h = Broadcast(0.5 * h), hv = Broadcast(h), wav = Broadcast(wa), wbv = Broadcast(wb);
    PairMask sign_change = {0, 0};
    for (int c = 0; c < 6; c += 2) {
      const Pair ea = Load(e_ + c);
      const Pair ebv = Load(reference_ + c) - Load(v + c);
      const Pair aa = Abs(ea), ab = Abs(ebv);
      Store(eb + c, ebv);
      Store(iae + c, half_h * (aa + ab));  // PieceAbs, no sign change
      Store(itae + c, hv * (wav * (2.0 * aa + ab) + wbv * (aa + 2.0 * ab)) / 6.0);  // LinearMoment
      sign_change |= ((ea < 0.0) & (ebv > 0.0)) | ((ea > 0.0) & (ebv < 0.0));       // SignChange
    }
    if (sign_change[0] | sign_change[1]) {
      for (int c = 0; c < 6; ++c) {
        if (!SignChange(e_[c], eb[c])) continue;
        iae[c] = PieceAbs(h, e_[c], eb[c]);
        itae[c] = PieceTimeAbs(ta, e_[c], tb, eb[c], t0_);
      }
    }
    for (int c = 0; c < 6; c += 2) {
      Store(iae_.data() + c, Load(iae_.data() + c) + Load(iae + c));
      Store(itae_.data() + c, Load(itae_.data() + c) + Load(itae + c));
    }
    for (int j = 0; j < 4; ++j) {
      const int c = kStepReferenceChannels[j];
      Step& s = step_[j];
      UpdateMax(s.peak, s.sgn * (v[c] - s.y_final));
      s.band.Piece(ta, e_[c], tb, eb[c]);
    }
    t_ = tb;
    for (int c = 0; c < 6; ++c) e_[c] = eb[c];
    rate_ = rate;
    ++samples_;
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
