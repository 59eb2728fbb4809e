// The flip-robustness envelope: how large a D3 disturbance each controller survives, direction by direction (the
// quantity the paper names as future work). For each azimuth alpha the critical scale s*(alpha) is the smallest
// multiplier of the D3 disturbance (force and moment together, Scenario::sweep_* and r_cp) at which the response
// is no longer `stable` (the D3 classification, Sec. 2.8). The margin is min over alpha of s*(alpha).
//
// Method, per azimuth (qtune's own; results in docs/reproduction.md):
//   bracketing: from s = 1, doubling while the response is stable (up to scale_max) or halving while it is not
//   (down to 2^-20); then bisection of [s_lo stable, s_hi not stable] until s_hi - s_lo <= rel_tol s_hi.
//   s* is reported as s_hi (the smallest scale seen not stable), with s_lo beside it; the class met at s_hi and
//   the worst tilt at s_lo ("just below") come with it. Stable up to scale_max: s* is nullopt, with a note.
//   The bisection assumes that a larger disturbance is never more benign; it is checked on a coarse grid below
//   s_lo (check_points scales k s_lo / (check_points + 1)), and every azimuth where a grid scale is not stable
//   (a stable scale above an unstable one) is reported in `monotonicity_violations`, not hidden.
// Sectors at a scale: the classes at the sampled azimuths, and between two neighbours of different classes the
// edge found by bisection on the azimuth to `edge_tol_deg`: sectors are intervals with measured ends.
// Coverage against scale: from the s* of the sampled azimuths (so under the monotonicity assumption): the
// percentage of azimuths whose response is stable at the scale (s* > scale, or stable up to scale_max).
// Determinism: azimuths run in parallel on `threads` threads, each result depends only on its azimuth.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "qtune/sim/evaluate.h"

namespace qtune::sim {

struct EnvelopeOptions {
  double azimuth_step_deg = 15.0;  // must divide 360
  double scale_max = 200.0;        // >= 1
  double rel_tol = 1e-3;           // in (0, 0.5)
  int check_points = 3;            // monotonicity check below s_lo (0: none)
  int threads = 1;
  std::optional<double> at_scale;  // also compute the sectors at this scale (>= 0)
  double edge_tol_deg = 0.01;      // azimuth bisection of the sector edges
  std::function<void(int done, int total)> on_progress;  // called from the calling thread
  void Validate() const;  // throws qtune::InvalidInput naming the field
};

struct AzimuthEnvelope {
  double azimuth_deg = 0.0;
  std::optional<double> critical_scale;  // s_hi; nullopt: stable up to scale_max
  std::optional<double> stable_scale;    // s_lo (the largest scale seen stable); nullopt if none was
  std::optional<D3Class> class_above;    // the class at s_hi
  std::optional<double> tilt_below_deg;  // worst tilt at s_lo
  std::vector<double> monotonicity_violations;  // scales below s_lo that were not stable
  int simulations = 0;
  std::string note;
};

struct EdgeSector {
  D3Class cls = D3Class::kStable;
  double from_deg = 0.0, to_deg = 0.0;  // to_deg may exceed 360 for a sector that wraps through 0
};

struct EnvelopeResult {
  SynthesisInfo synthesis;  // a failed synthesis: no azimuth, the status says why
  std::vector<AzimuthEnvelope> azimuths;
  std::optional<double> margin;              // min s* (nullopt if every azimuth is stable up to scale_max)
  std::optional<double> margin_azimuth_deg;  // first azimuth of the margin
  std::optional<double>
      mean_critical_scale;  // over the azimuths with an s* (those stable to scale_max left out)
  // Over every azimuth, those stable up to scale_max counted at scale_max: a lower bound of the mean s* over
  // the circle (their s* is above the cap), where mean_critical_scale is an average over the fragile
  // directions only. Equal to it when no azimuth is stable to the cap; nullopt only without azimuths (a
  // failed synthesis).
  std::optional<double> mean_critical_scale_capped;
  int stable_to_max = 0;                     // azimuths stable up to scale_max
  struct CoveragePoint {
    double scale = 0.0, coverage_pct = 0.0;
  };
  std::vector<CoveragePoint> coverage_vs_scale;  // scales 1, 2, 5, 10, 20, 50, ... up to scale_max, and the margin
  std::vector<EdgeSector> sectors;               // with at_scale
  std::vector<AzimuthMetrics> at_scale_azimuths; // the sampled azimuths at at_scale
};

EnvelopeResult EvaluateEnvelope(const model::QuadrotorParams& plant, const sim::ParameterSet& params,
                                const Scenario& scenario, const EnvelopeOptions& options);

// The critical scale of one azimuth (the per-azimuth step of EvaluateEnvelope).
AzimuthEnvelope CriticalScale(const AzimuthSimulator& simulator, double azimuth_deg, const EnvelopeOptions& options,
                              Trajectory* workspace);

// The flip margin capped at `cap`: min(cap, s_min), s_min the margin of the envelope above (same azimuth grid,
// same bisection tolerance, no monotonicity check), for an objective whose penalty depends only on the shortfall
// max(0, cap - s_min) (the robust objective, qtune/problems/objective.h). Cheaper than the envelope: it keeps an
// upper bound m of the result (m = cap at first) and, azimuth by azimuth in order, simulates at m; a stable
// response cannot lower the minimum (under the monotonicity assumption) and costs that one simulation; an unstable
// one is bracketed from below (s = min(1, m/2), halving while not stable) and bisected on [s_lo, m] until
// m - s_lo <= rel_tol m, and m becomes the smallest scale seen not stable. So the result is within rel_tol of the
// envelope's margin when that is below the cap (both bisect to the same tolerance, from different brackets).
// `stop` (optional) is called with m after each decrease; returning true abandons the search, which is then
// reported `stopped` with m (an upper bound of the complete search's result) as the margin. A failed synthesis:
// simulator.ok() is false and this must not be called. Thread safety: as AzimuthSimulator::Run (one workspace
// per thread).
struct CappedMarginOptions {
  double azimuth_step_deg = 15.0;  // must divide 360
  double cap = 5.0;                // > 0
  double rel_tol = 1e-2;           // in (0, 0.5)
  void Validate() const;           // throws qtune::InvalidInput naming the field
};

struct CappedMargin {
  double margin = 0.0;                 // min(cap, s_min); with `stopped`, an upper bound of it
  std::optional<double> azimuth_deg;   // the first azimuth of the margin when it is below the cap
  int simulations = 0;
  double rhs_calls = 0.0;  // over all its simulations
  bool stopped = false;
};

CappedMargin CappedFlipMargin(const AzimuthSimulator& simulator, const CappedMarginOptions& options,
                              Trajectory* workspace, const std::function<bool(double margin_above)>& stop = {});

}  // namespace qtune::sim
