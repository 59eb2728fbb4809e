// The body of ode::Integrate (qtune/ode/dormand_prince.h, whose comments are its contract): included by that
// header only. Every rule here is ode45's (the header's opening comment lists them); the comments below say
// which.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "qtune/core/error.h"
#include "qtune/ode/dormand_prince.h"

namespace qtune::ode {

namespace detail {
// MATLAB's eps(t): the spacing of doubles at |t|.
inline double Spacing(double t) {
  const double a = std::fabs(t);
  return std::nextafter(a, std::numeric_limits<double>::infinity()) - a;
}
}  // namespace detail

template <int N, class System, class Observer, class Events>
Result Integrate(System&& f, double t0, double tf, Eigen::Matrix<double, N, 1>& y, const Options& options,
                 Observer&& observe, const Events& events) {
  static_assert(N > 0, "Integrate needs a compile-time state size");
  using Vec = Eigen::Matrix<double, N, 1>;
  using T = DormandPrinceTableau;
  options.Validate();
  Require(std::isfinite(t0) && std::isfinite(tf) && tf > t0, "ode: time span", "needs finite t0 < tf");

  Result result;
  result.t = t0;
  const double rtol = options.rtol;
  const double threshold = options.atol / rtol;
  constexpr double kPow = 1.0 / 5.0;
  const double hmax = options.max_step > 0.0 ? options.max_step : 0.1 * (tf - t0);
  const double htspan = options.first_output_interval > 0.0 ? options.first_output_interval : tf - t0;

  std::array<Vec, 7> k;
  Vec y_stage, y_new, err_vec;
  double g_old[Events::kCount > 0 ? Events::kCount : 1];
  double g_new[Events::kCount > 0 ? Events::kCount : 1];

  double t = t0;
  f(t, y, k[0]);
  result.stats.rhs_calls = 1;
  if (!k[0].allFinite() || !y.allFinite()) {
    result.status = Status::kNonFinite;
    return result;
  }
  if constexpr (Events::kCount > 0) events(t, y, g_old);

  // Initial step (ode45).
  double hmin = 16.0 * detail::Spacing(t);
  double absh;
  if (options.initial_step > 0.0) {
    absh = std::min(hmax, std::max(hmin, options.initial_step));
  } else {
    absh = std::min(hmax, htspan);
    const double rh =
        (k[0].array().abs() / y.array().abs().max(threshold)).maxCoeff() / (0.8 * std::pow(rtol, kPow));
    if (absh * rh > 1.0) absh = 1.0 / rh;
    absh = std::max(absh, hmin);
  }

  bool done = false;
  while (!done) {
    hmin = 16.0 * detail::Spacing(t);
    absh = std::min(hmax, std::max(hmin, absh));
    double h = absh;
    if (1.1 * absh >= std::fabs(tf - t)) {  // stretch the last step onto tf
      h = tf - t;
      absh = std::fabs(h);
      done = true;
    }

    bool no_failed = true;
    double err = 0.0;
    double t_new = t;
    for (;;) {
      if (options.max_rhs_calls > 0 && result.stats.rhs_calls + 6 > options.max_rhs_calls) {
        result.status = Status::kRhsCallCap;
        result.t = t;
        return result;
      }
      y_stage = y + (h * T::a21) * k[0];
      f(t + T::c[1] * h, y_stage, k[1]);
      y_stage = y + h * (T::a31 * k[0] + T::a32 * k[1]);
      f(t + T::c[2] * h, y_stage, k[2]);
      y_stage = y + h * (T::a41 * k[0] + T::a42 * k[1] + T::a43 * k[2]);
      f(t + T::c[3] * h, y_stage, k[3]);
      y_stage = y + h * (T::a51 * k[0] + T::a52 * k[1] + T::a53 * k[2] + T::a54 * k[3]);
      f(t + T::c[4] * h, y_stage, k[4]);
      y_stage = y + h * (T::a61 * k[0] + T::a62 * k[1] + T::a63 * k[2] + T::a64 * k[3] + T::a65 * k[4]);
      f(t + h, y_stage, k[5]);
      t_new = done ? tf : t + h;
      h = t_new - t;
      y_new = y + h * (T::b1 * k[0] + T::b3 * k[2] + T::b4 * k[3] + T::b5 * k[4] + T::b6 * k[5]);
      f(t_new, y_new, k[6]);
      result.stats.rhs_calls += 6;

      err_vec =
          T::e[0] * k[0] + T::e[2] * k[2] + T::e[3] * k[3] + T::e[4] * k[4] + T::e[5] * k[5] + T::e[6] * k[6];
      err =
          absh * (err_vec.array().abs() / y.array().abs().max(y_new.array().abs()).max(threshold)).maxCoeff();
      if (!std::isfinite(err) || !y_new.allFinite() || !k[6].allFinite()) {
        result.status = Status::kNonFinite;
        result.t = t;
        return result;
      }
      if (err <= rtol) break;

      ++result.stats.rejected;
      if (absh <= hmin) {
        result.status = Status::kStepSizeUnderflow;
        result.t = t;
        return result;
      }
      if (no_failed) {
        no_failed = false;
        absh = std::max(hmin, absh * std::max(0.1, 0.8 * std::pow(rtol / err, kPow)));
      } else {
        absh = std::max(hmin, 0.5 * absh);
      }
      h = absh;
      done = false;
    }
    ++result.stats.steps;

    // Terminal events: a crossing from < 0 to >= 0 between t and t_new.
    double t_end = t_new;
    int fired = -1;
    if constexpr (Events::kCount > 0) {
      events(t_new, y_new, g_new);
      DenseStep<N> probe(t, h, t_new, y, y_new, y_new, k);
      for (int i = 0; i < Events::kCount; ++i) {
        if (!(g_old[i] < 0.0 && g_new[i] >= 0.0)) continue;
        // Illinois regula falsi on the interpolant for the earliest crossing among the events.
        double ta = t, tb = t_new, ga = g_old[i], gb = g_new[i];
        int side = 0;
        Vec y_probe;
        double g_probe[Events::kCount];
        for (int it = 0; it < 200 && tb - ta > 128.0 * detail::Spacing(tb); ++it) {
          double tc = tb - gb * (tb - ta) / (gb - ga);
          if (!(tc > ta && tc < tb)) tc = 0.5 * (ta + tb);
          probe.Evaluate(tc, &y_probe);
          events(tc, y_probe, g_probe);
          const double gc = g_probe[i];
          if (gc >= 0.0) {
            tb = tc;
            gb = gc;
            if (side == +1) ga *= 0.5;
            side = +1;
          } else {
            ta = tc;
            ga = gc;
            if (side == -1) gb *= 0.5;
            side = -1;
          }
        }
        if (fired < 0 || tb < t_end) {
          t_end = tb;
          fired = i;
        }
      }
      if (fired >= 0) {
        probe.Evaluate(t_end, &y_stage);
        if (t_end >= t_new) y_stage = y_new;
        Observe(observe, DenseStep<N>(t, h, t_end, y, y_new, y_stage, k));  // the run ends here either way
        y = y_stage;
        result.status = Status::kEvent;
        result.event = fired;
        result.t = t_end;
        return result;
      }
      for (int i = 0; i < Events::kCount; ++i) g_old[i] = g_new[i];
    }

    if (!Observe(observe, DenseStep<N>(t, h, t_new, y, y_new, y_new, k))) {
      y = y_new;
      result.t = t_new;
      result.status = Status::kStopped;
      return result;
    }
    if (done) break;
    if (no_failed) {
      const double temp = 1.25 * std::pow(err / rtol, kPow);
      absh = temp > 0.2 ? absh / temp : 5.0 * absh;
    }
    t = t_new;
    y = y_new;
    k[0] = k[6];
  }
  y = y_new;
  result.t = tf;
  result.status = Status::kReachedEnd;
  return result;
}

}  // namespace qtune::ode
