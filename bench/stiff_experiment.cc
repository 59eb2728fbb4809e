// An experiment (issue 9 point 6, bench/README.md "The stiff SMC family"): can a linearly implicit integrator
// evaluate J of the PID-SMC family at least 3x faster than dopri5, with J's terms within 1e-4 relative?
//
// The SMC candidates are stiff: the boundary layer sat(s) = s / sqrt(s^2 + eps) has slope 1/sqrt(eps) at s = 0,
// so the closed loop has eigenvalues near -k_smc / sqrt(eps) (up to about -6,400 1/s in the Table 3 box) and
// dopri5's steps are held near its stability limit (about 0.6 ms) long after the response has settled.
//
// The integrator tried: Shampine's ode23s formula (L. F. Shampine, M. W. Reichelt, "The MATLAB ODE suite", SIAM
// J. Sci. Comput. 18(1), 1997, Sec. 3.1): a modified Rosenbrock (W-) formula of order 2 with a third-order error
// estimate, L-stable, FSAL, with its quadratic dense output. W = I - h d J with J a forward-difference Jacobian
// (18 right-hand sides), refreshed every step, or kept for `jacobian_every` steps and until a rejection (the formula
// keeps order 2 with any W, so reuse is allowed; the error estimate is then less sharp). S1 is autonomous on
// either side of the step at t_step (no wind, piecewise constant reference), so the integration is split there
// and df/dt = 0 on each part exactly. Samples: as sim::Simulate (every step end, and the dense output at most
// max_spacing apart), so J's metrics come from the same piecewise-linear walks (sim::StepMetricsOf).
//
// Not shipped: it is an experiment whose result is recorded in bench/README.md. Run:
//   QTUNE_DATA_DIR=data build/bench/qtune_stiff_experiment [candidates=20]
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <vector>

#include "qtune/control/inner_laws.h"
#include "qtune/io/data.h"
#include "qtune/problems/objective.h"
#include "qtune/sim/closed_loop.h"
#include "qtune/sim/controller.h"
#include "qtune/sim/controller_plugin.h"
#include "qtune/sim/evaluate.h"
#include "qtune/sim/shipped_controllers.h"
#include "qtune/sim/trajectory.h"

namespace {

using namespace qtune;
using Loop = sim::CascadeLoop<control::SmcAttitudeLaw>;
constexpr int N = Loop::kStates;
using Vec = Eigen::Matrix<double, N, 1>;
using Mat = Eigen::Matrix<double, N, N>;

struct Stats {
  long steps = 0, rejected = 0, rhs_calls = 0, jacobians = 0, factorizations = 0;
  bool ok = true;
};

struct Ode23sOptions {
  double rtol = 1e-5, atol = 1e-6;
  double max_step = 0.0;  // 0: 0.1 (tf - t0)
  int jacobian_every = 1;  // refresh the Jacobian every this many accepted steps (and after a rejection)
  long max_rhs_calls = 5'000'000;
};

// y' = f(y) on [t0, tf] (f autonomous there), in place on y. observe(t0, h, y0, y1, k1, k2) after each accepted
// step: the dense output is y(t0 + s h) = y0 + h (s (1 - s) / (1 - 2d) k1 + s (s - 2d) / (1 - 2d) k2).
template <class Observer>
Stats Ode23s(const Loop& loop, double t0, double tf, Vec& y, const Ode23sOptions& o, Observer&& observe) {
  const double d = 1.0 / (2.0 + std::sqrt(2.0)), e32 = 6.0 + std::sqrt(2.0);
  const double threshold = o.atol / o.rtol;
  const double hmax = o.max_step > 0.0 ? o.max_step : 0.1 * (tf - t0);
  constexpr double kPow = 1.0 / 3.0;
  Stats st;
  auto f = [&](double t, const Vec& x, Vec& dx) {
    loop(t, x, dx);
    ++st.rhs_calls;
  };
  // Time for f: the middle of [t0, tf] side of the split (f does not depend on t inside it).
  const double t_f = 0.5 * (t0 + tf);
  Vec F0, F1, F2, k1, k2, k3, y_new, yd, fd;
  Mat J, W;
  Eigen::PartialPivLU<Mat> lu;
  f(t_f, y, F0);
  double t = t0;
  double absh = std::min(hmax, tf - t0);
  {
    const double rh = (F0.array().abs() / y.array().abs().max(threshold)).maxCoeff() / (0.8 * std::pow(o.rtol, kPow));
    if (absh * rh > 1.0) absh = 1.0 / rh;
  }
  bool need_jacobian = true;
  int since_jacobian = 0;
  double h_factored = -1.0;
  while (t < tf) {
    const double hmin = 16.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::fabs(t));
    absh = std::clamp(absh, hmin, hmax);
    double h = absh;
    if (1.1 * absh >= tf - t) h = absh = tf - t;
    bool failed_once = false;
    for (;;) {
      if (st.rhs_calls + N + 3 > o.max_rhs_calls) {
        st.ok = false;
        return st;
      }
      if (need_jacobian) {
        for (int j = 0; j < N; ++j) {
          const double del = std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(std::fabs(y[j]), 1.0);
          yd = y;
          yd[j] += del;
          f(t_f, yd, fd);
          J.col(j) = (fd - F0) / (yd[j] - y[j]);
        }
        ++st.jacobians;
        need_jacobian = false;
        since_jacobian = 0;
        h_factored = -1.0;
      }
      if (h != h_factored) {
        W = Mat::Identity() - (h * d) * J;
        lu.compute(W);
        ++st.factorizations;
        h_factored = h;
      }
      k1 = lu.solve(F0);
      f(t_f, y + 0.5 * h * k1, F1);
      k2 = lu.solve(F1 - k1) + k1;
      y_new = y + h * k2;
      f(t_f, y_new, F2);
      k3 = lu.solve(F2 - e32 * (k2 - F1) - 2.0 * (k1 - F0));
      const double err =
          (h / 6.0) * ((k1 - 2.0 * k2 + k3).array().abs() / y.array().abs().max(y_new.array().abs()).max(threshold))
                          .maxCoeff();
      if (!std::isfinite(err)) {
        st.ok = false;
        return st;
      }
      if (err <= o.rtol) {
        observe(t, h, y, y_new, k1, k2);
        t = (h == tf - t) ? tf : t + h;
        y = y_new;
        F0 = F2;
        ++st.steps;
        if (++since_jacobian >= o.jacobian_every) need_jacobian = true;
        if (!failed_once) {
          const double temp = 1.25 * std::pow(err / o.rtol, kPow);
          absh = temp > 0.2 ? absh / temp : 5.0 * absh;
        }
        break;
      }
      ++st.rejected;
      if (absh <= hmin) {
        st.ok = false;
        return st;
      }
      absh = failed_once ? std::max(hmin, 0.5 * absh)
                         : std::max(hmin, absh * std::max(0.5, 0.8 * std::pow(o.rtol / err, kPow)));
      failed_once = true;
      need_jacobian = since_jacobian > 0;  // a rejection may mean a stale Jacobian (not one made at this y)
      h = absh;
    }
  }
  return st;
}

// S1 with ode23s, recorded as sim::Simulate records (so StepMetricsOf applies).
Stats SimulateOde23s(const Loop& loop, const sim::Scenario& s, const Ode23sOptions& o, sim::Trajectory* tr) {
  Vec y = Loop::InitialState(), scratch;
  sim::LoopOutputs outputs;
  double plant12[12];
  const double max_spacing = s.sample_spacing;
  auto record = [&](double t, const Vec& state) {
    loop.Evaluate(t, state, scratch, &outputs);
    for (int i = 0; i < 12; ++i) plant12[i] = state[i];
    tr->Append(t, plant12, outputs);
  };
  tr->Clear();
  record(0.0, y);
  const double d = 1.0 / (2.0 + std::sqrt(2.0));
  auto observe = [&](double t0, double h, const Vec& y0, const Vec& y1, const Vec& k1, const Vec& k2) {
    const double t1 = t0 + h;
    if (max_spacing > 0.0 && h > max_spacing) {
      const int pieces = static_cast<int>(std::ceil(h / max_spacing));
      for (int j = 1; j < pieces; ++j) {
        const double si = double(j) / pieces;
        const Vec yi = y0 + h * (si * (1.0 - si) / (1.0 - 2.0 * d) * k1 + si * (si - 2.0 * d) / (1.0 - 2.0 * d) * k2);
        record(t0 + h * si, yi);
      }
    }
    record(t1, y1);
  };
  Stats total;
  const double t_step = s.reference.t_step;
  for (const auto& [a, b] : {std::pair{0.0, t_step}, std::pair{t_step, s.horizon}}) {
    if (!(b > a)) continue;
    const Stats st = Ode23s(loop, a, b, y, o, observe);
    total.steps += st.steps;
    total.rejected += st.rejected;
    total.rhs_calls += st.rhs_calls;
    total.jacobians += st.jacobians;
    total.factorizations += st.factorizations;
    total.ok = total.ok && st.ok;
    if (!st.ok) break;
  }
  return total;
}

Loop MakeLoop(const model::QuadrotorParams& plant, const sim::ParameterSet& set, const sim::Scenario& s) {
  const sim::PidSmcConfig c = sim::ToPidSmc(set);
  const control::OuterLoop outer(c.outer, sim::CascadeOuterLimits(plant), plant.mass, plant.gravity);
  return Loop(plant, outer, control::SmcAttitudeLaw(c.smc, plant), s.reference, s.wind);
}

double Seconds(auto&& run) {  // the best of 3
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < 3; ++r) {
    const auto a = std::chrono::steady_clock::now();
    run();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
  }
  return best;
}

double RelDiff(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-12); }

}  // namespace

int main(int argc, char** argv) {
  const int random_candidates = argc > 1 ? std::atoi(argv[1]) : 20;
  const auto plant = io::DefaultPlantParams();
  const sim::Scenario s1 = io::ShippedScenario("s1-tuning");
  const problems::ObjectiveSpec j_spec = problems::DefaultObjective();
  std::vector<std::pair<std::string, sim::ParameterSet>> sets;
  for (const char* name : {"smc-pso", "smc-ga", "smc-baseline"}) sets.emplace_back(name, io::ResolveParameterSet(name));
  {
    const sim::Controller& smc = sim::FindController("smc");
    std::mt19937_64 rng(1);
    for (int k = 0; k < random_candidates; ++k) {
      sim::ParameterSet set = io::ResolveParameterSet("smc-pso");
      for (std::size_t i = 0; i < set.values.size(); ++i) {
        const auto& p = smc.Info().parameters[i];
        set.values[i] = std::uniform_real_distribution<double>(p.lower, p.upper)(rng);
      }
      sets.emplace_back("random-" + std::to_string(k + 1), set);
    }
  }
  struct Variant {
    const char* name;
    Ode23sOptions o;
  };
  std::vector<Variant> variants;
  for (const double rtol : {1e-4, 1e-5, 1e-6}) {
    for (const int every : {1, 10}) {
      Ode23sOptions o;
      o.rtol = rtol;
      o.atol = rtol * 1e-1;
      o.jacobian_every = every;
      variants.push_back({every == 1 ? "J every step" : "J every 10", o});
    }
  }
  std::printf("candidate,variant,rtol,ok,J_dopri5,J_ode23s,max_rel_dev_terms,rel_dev_J,rhs_dopri5,rhs_ode23s,"
              "steps_ode23s,rejected_ode23s,jacobians,ms_dopri5,ms_ode23s,speedup\n");
  sim::Trajectory tr;
  for (const auto& [name, set] : sets) {
    const Loop loop = MakeLoop(plant, set, s1);
    // dopri5, the product's path (sim::Simulate with the scenario's settings); its J must be the product's.
    sim::SimulationInfo ref_info;
    const double ms_ref = 1e3 * Seconds([&] {
                            ref_info = sim::Simulate(loop, s1.horizon, s1.integrator, s1.sample_spacing, &tr);
                          });
    if (ref_info.status != ode::Status::kReachedEnd) {
      std::fprintf(stderr, "%s: dopri5 run failed (%s), skipped\n", name.c_str(),
                   std::string(ode::StatusName(ref_info.status)).c_str());
      continue;
    }
    const sim::StepEvaluation ref = sim::StepMetricsOf(tr, plant, s1);
    const problems::ObjectiveParts j_ref = problems::Objective(ref, j_spec.weights, s1.horizon);
    const double j_product = problems::EvaluateObjective(plant, set, s1).cost;
    if (j_product != j_ref.total) {
      std::fprintf(stderr, "%s: J of this loop %.17g differs from the product's %.17g\n", name.c_str(), j_ref.total,
                   j_product);
      return 1;
    }
    for (const Variant& v : variants) {
      Stats st;
      const double ms = 1e3 * Seconds([&] { st = SimulateOde23s(loop, s1, v.o, &tr); });
      double j = std::nan(""), dev_terms = std::nan(""), dev_j = std::nan("");
      if (st.ok) {
        const sim::StepEvaluation e = sim::StepMetricsOf(tr, plant, s1);
        const problems::ObjectiveParts p = problems::Objective(e, j_spec.weights, s1.horizon);
        j = p.total;
        dev_j = RelDiff(p.total, j_ref.total);
        dev_terms = std::max({RelDiff(p.tracking, j_ref.tracking), RelDiff(p.overshoot_penalty, j_ref.overshoot_penalty),
                              RelDiff(p.settling_penalty, j_ref.settling_penalty),
                              RelDiff(p.rate_penalty, j_ref.rate_penalty)});
      }
      std::printf("%s,%s,%g,%d,%.10g,%.10g,%.3g,%.3g,%ld,%ld,%ld,%ld,%ld,%.3f,%.3f,%.2f\n", name.c_str(), v.name,
                  v.o.rtol, st.ok ? 1 : 0, j_ref.total, j, dev_terms, dev_j, ref_info.stats.rhs_calls, st.rhs_calls,
                  st.steps, st.rejected, st.jacobians, ms_ref, ms, ms_ref / ms);
      std::fflush(stdout);
    }
  }
  return 0;
}
