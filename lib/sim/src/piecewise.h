// Exact integrals and searches on one linear piece of a sampled signal, shared by the metric walks of
// metrics.cc and the on-the-fly step objective of step_objective.cc. One definition, so that both compute
// every piece with the same operations in the same order: their results agree to the last bit.
#pragma once

#include <algorithm>
#include <cmath>

namespace qtune::sim::piecewise {

// NaN-propagating running maximum: a NaN anywhere in the window makes the maximum NaN rather than hiding it.
inline void UpdateMax(double& m, double x) {
  if (std::isnan(m)) return;
  if (x > m || std::isnan(x)) m = x;
}

// -----------------------------------------------------------------------------------------------------------
// Exact integrals over one linear piece of length h.

inline double PieceIntegral(double h, double va, double vb) { return 0.5 * h * (va + vb); }

// int_0^h (va + (vb - va) u/h)^2 du.
inline double PieceSquare(double h, double va, double vb) { return h * (va * va + va * vb + vb * vb) / 3.0; }

inline bool SignChange(double va, double vb) { return (va < 0.0 && vb > 0.0) || (va > 0.0 && vb < 0.0); }

// int |v| over the piece: a sign change splits it into two triangles at the zero crossing.
inline double PieceAbs(double h, double va, double vb) {
  const double aa = std::abs(va);
  const double ab = std::abs(vb);
  if (SignChange(va, vb)) return 0.5 * h * (aa * aa + ab * ab) / (aa + ab);
  return 0.5 * h * (aa + ab);
}

// int w u dt over a piece of length h on which w and u are both linear (w the time weight t - t_ref, u >= 0):
// Simpson is exact for the quadratic integrand, h/6 (wa ua + 4 wm um + wb ub), which expands to this.
inline double LinearMoment(double h, double wa, double ua, double wb, double ub) {
  return h * (wa * (2.0 * ua + ub) + wb * (ua + 2.0 * ub)) / 6.0;
}

// int_ta^tb (t - t_ref) |v| dt, split at the zero crossing of v so that |v| is linear on each part.
inline double PieceTimeAbs(double ta, double va, double tb, double vb, double t_ref) {
  const double aa = std::abs(va);
  const double ab = std::abs(vb);
  if (SignChange(va, vb)) {
    const double tc = ta + (tb - ta) * (aa / (aa + ab));
    return LinearMoment(tc - ta, ta - t_ref, aa, tc - t_ref, 0.0) +
           LinearMoment(tb - tc, tc - t_ref, 0.0, tb - t_ref, ab);
  }
  return LinearMoment(tb - ta, ta - t_ref, aa, tb - t_ref, ab);
}

// The time in [ta, tb] at which the linear piece takes the value `level` (which lies between va and vb).
inline double CrossTime(double ta, double va, double tb, double vb, double level) {
  const double tc = ta + (tb - ta) * ((level - va) / (vb - va));
  return std::clamp(tc, ta, tb);
}

// Measure of {v >= level} on the piece.
inline double PieceAtOrAbove(double ta, double va, double tb, double vb, double level) {
  const bool a_in = va >= level;
  const bool b_in = vb >= level;
  if (a_in && b_in) return tb - ta;
  if (a_in) return CrossTime(ta, va, tb, vb, level) - ta;
  if (b_in) return tb - CrossTime(ta, va, tb, vb, level);
  return 0.0;
}

// -----------------------------------------------------------------------------------------------------------
// Band tracking for settling (Sec. 2.7.4) and D3 recovery (Sec. 2.8.4): along a forward walk, the last time
// the signal comes back into the closed band [lo, hi], i.e. the last exit from the band seen backwards from
// the end. A linear piece whose ends are both in the (convex) band stays in it, so only pieces that end
// inside after starting outside can hold that time.
struct BandTracker {
  double lo;
  double hi;
  bool outside = false;       // at the current end of the walk
  bool ever_outside = false;  // anywhere in the walk so far
  double last_entry = 0.0;    // valid once ever_outside and !outside

  bool Inside(double x) const { return x >= lo && x <= hi; }
  void Start(double x) {
    outside = !Inside(x);
    ever_outside = outside;
  }
  void Piece(double ta, double xa, double tb, double xb) {
    const bool b_out = !Inside(xb);
    if (outside && !b_out) last_entry = CrossTime(ta, xa, tb, xb, xa > hi ? hi : lo);
    outside = b_out;
    ever_outside = ever_outside || b_out;
  }
};

}  // namespace qtune::sim::piecewise
