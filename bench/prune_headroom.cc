// An analysis, not a benchmark (issue 9 point 4, bench/README.md "The evaluation engine, part 6"): how many
// right-hand-side calls can PSO's exact early stop save at most on a recorded run, and what would a physical
// bound of the error still to come add?
//
// Input: a PSO trace (`qtune optimize ... --out DIR` writes trace.csv; `qtune reproduce` writes
// trace-FAMILY-pso.csv) and its family. Each particle's best before each evaluation is rebuilt from the trace
// (evaluation k is particle k mod swarm; a pruned cost is never a best), and every candidate is simulated
// again:
//   - without a stop: its full J and RHS calls (the run without pruning);
//   - with PSO's stop (JAbove of problems/src/objective.cc: J of the terms' lower bounds above the particle's
//     best): the RHS calls pruning spends; the bound at the stop must equal the trace's pruned cost
//     (checked);
//   - with the same stop plus a physical tail: the error e of each channel at a step's end cannot fall faster
//     than |e| - |de/dt| s - a s^2 / 2 if |d2e/dt2| <= a, so the ITAE and IAE still to come are at least that
//     profile's, and a channel outside its settling band re-enters no sooner than the profile reaches the
//     band. a: the thrust limit over the mass (x, y), its excess over gravity or gravity (z), the torque
//     limits over the inertias (phi, theta, psi), with drag, gyroscopic and damping terms left out. A
//     continuous-time estimate without the integrator's error, so not a sound bound: an upper estimate of
//     what one could add.
// The floor of any exact pruning is the RHS calls of the evaluations it cannot stop (the first of each
// particle, the improvements, the failures); `ceiling` is the no-pruning total over that floor.
//
// Run: QTUNE_DATA_DIR=data build/bench/qtune_prune_headroom CONTROLLER TRACE.csv [swarm=30]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "qtune/core/error.h"
#include "qtune/problems/tuning.h"
#include "qtune/sim/plant_samples.h"
#include "qtune/sim/step_objective.h"

namespace {

using namespace qtune;

struct TraceRow {
  long index = 0;
  double cost = 0.0;
  std::string status;
  opt::Vector x;
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  std::string field;
  while (std::getline(in, field, ',')) out.push_back(field);
  return out;
}

std::vector<TraceRow> ReadTrace(const std::string& path, const std::vector<std::string>& names) {
  std::ifstream in(path);
  if (!in) throw InvalidInput(path + ": cannot be read");
  std::string line;
  std::getline(in, line);
  const auto header = SplitCsv(line);
  const std::size_t first = 5;  // index, cost, status, best_cost, seconds, then the parameters
  if (header.size() != first + names.size() || header[0] != "index" || header[2] != "status")
    throw InvalidInput(path + ": not a trace of this family (header " + line + ")");
  for (std::size_t i = 0; i < names.size(); ++i)
    if (header[first + i] != names[i])
      throw InvalidInput(path + ": column " + header[first + i] + " is not " + names[i]);
  std::vector<TraceRow> rows;
  while (std::getline(in, line)) {
    const auto f = SplitCsv(line);
    if (f.size() != header.size()) throw InvalidInput(path + ": malformed row " + line);
    auto number = [&](const std::string& field) {
      char* end = nullptr;
      const double v = std::strtod(field.c_str(), &end);
      if (field.empty() || *end != '\0' || !std::isfinite(v))
        throw InvalidInput(path + ": '" + field + "' is not a finite number, in row " + line);
      return v;
    };
    TraceRow r;
    const double index = number(f[0]);
    if (index < 0.0 || index != std::floor(index)) throw InvalidInput(path + ": bad index in row " + line);
    r.index = static_cast<long>(index);
    r.cost = number(f[1]);
    r.status = f[2];
    r.x.resize(static_cast<int>(names.size()));
    for (std::size_t i = 0; i < names.size(); ++i) r.x[static_cast<int>(i)] = number(f[first + i]);
    rows.push_back(std::move(r));
  }
  return rows;
}

// The plant state at each accepted step's end (the observer's Continue follows a step's last sample).
class StepEnds final : public sim::PlantSampleObserver {
 public:
  void OnSample(double t, const double* x) override {
    t_ = t;
    std::copy(x, x + 12, last_);
  }
  bool Continue(double) override {
    ends_.push_back(End{t_, {}});
    std::copy(last_, last_ + 12, ends_.back().x);
    return true;
  }
  struct End {
    double t;
    double x[12];
  };
  std::vector<End> ends_;

 private:
  double t_ = 0.0, last_[12] = {};
};

// PSO's stop (J of the bounds above the threshold), optionally with the physical tail of the state at the
// matching step end. ShouldStop is called for every step from the band's start: the first call is the step
// after the last one that ends at or before the step time.
class Stop final : public sim::StepObjectiveStop {
 public:
  Stop(const problems::TuningProblem& p, double threshold, const std::vector<StepEnds::End>* ends, int offset)
      : p_(p), threshold_(threshold), ends_(ends), offset_(offset) {}
  bool ShouldStop(const sim::StepObjectiveTerms& b) const override {
    const auto& w = p_.objective().spec().weights;
    const double horizon = p_.objective().scenario().horizon;
    double j = problems::Objective(b, w, horizon).total;
    const int k = offset_ + calls_++;
    if (ends_ && k < static_cast<int>(ends_->size())) j += Tail(b, (*ends_)[k]);
    bound_ = j;
    return j > threshold_;
  }
  double bound() const { return bound_; }

 private:
  double Tail(const sim::StepObjectiveTerms& b, const StepEnds::End& e) const {
    const auto& w = p_.objective().spec().weights;
    const auto& sc = p_.objective().scenario();
    const auto& m = p_.plant();
    const double t0 = sc.reference.t_step, tk = e.t, left = sc.horizon - tk;
    const double a[6] = {m.u1_max / m.mass,
                         m.u1_max / m.mass,
                         std::max(m.u1_max / m.mass - m.gravity, m.gravity),
                         m.arm_length * m.u23_max / m.inertia[0],
                         m.arm_length * m.u23_max / m.inertia[1],
                         m.u4_max / m.inertia[2]};
    const double ref[6] = {sc.reference.position_final[0],
                           sc.reference.position_final[1],
                           sc.reference.position_final[2],
                           0.0,
                           0.0,
                           sc.reference.yaw_final};
    const int pos[6] = {model::kX, model::kY, model::kZ, model::kPhi, model::kTheta, model::kPsi};
    const int vel[6] = {model::kVx, model::kVy, model::kVz, model::kP, model::kQ, model::kR};
    const double weight[6] = {w.w_position[0], w.w_position[1], w.w_position[2],
                              w.w_attitude[0], w.w_attitude[1], w.w_attitude[2]};
    double tail = 0.0;
    for (int c = 0; c < 6; ++c) {
      // Euler rates are not body rates away from level flight; the estimate takes them as equal.
      const double err = std::abs(ref[c] - e.x[pos[c]]), rate = std::abs(e.x[vel[c]]);
      auto profile = [&](double s) { return err - rate * s - 0.5 * a[c] * s * s; };
      auto reach = [&](double level) {  // first s >= 0 where the profile falls to level (<= err)
        return (-rate + std::sqrt(rate * rate + 2.0 * a[c] * (err - level))) / a[c];
      };
      const double tau = std::min(reach(0.0), left);
      const int n = 64;
      double iae = 0.0, itae = 0.0;
      for (int q = 0; q < n; ++q) {  // midpoint rule: the estimate needs no more
        const double s = (q + 0.5) * tau / n, v = std::max(0.0, profile(s));
        iae += v * tau / n;
        itae += (tk + s - t0) * v * tau / n;
      }
      tail += weight[c] * (itae + w.lambda_iae * iae);
      const int j = c < 3 ? c : c == 5 ? 3 : -1;  // settling channel
      if (j < 0) continue;
      const double band = sc.band_fraction * std::abs(ref[c]);
      if (err <= band) continue;
      // Outside the band at tk: the bound already counts tk - t0; re-entry is at least `reach(band)` later.
      const double ts = b.settling_time[j].value_or(tk - t0);
      const double later = ts + std::min(reach(band), left);
      tail +=
          w.lambda_settling * (std::max(0.0, later - w.settling_bar) - std::max(0.0, ts - w.settling_bar));
    }
    return tail;
  }

  const problems::TuningProblem& p_;
  double threshold_;
  const std::vector<StepEnds::End>* ends_;
  int offset_;
  mutable int calls_ = 0;
  mutable double bound_ = 0.0;
};

int Run(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: qtune_prune_headroom CONTROLLER TRACE.csv [swarm=30]\n");
    return 2;
  }
  const auto problem = problems::MakeTuningProblem(argv[1]);
  int swarm = 30;
  if (argc > 3) {
    char* end = nullptr;
    const long value = std::strtol(argv[3], &end, 10);
    if (end == argv[3] || *end != '\0' || value <= 0 || value > 1000000)
      throw InvalidInput(std::string("swarm: must be an integer in [1, 1000000], got '") + argv[3] + "'");
    swarm = static_cast<int>(value);
  }
  const auto rows = ReadTrace(argv[2], problem->ParameterNames());
  const auto& scenario = problem->objective().scenario();
  const double penalty = problem->FailurePenalty();
  std::vector<double> best(swarm, std::numeric_limits<double>::infinity());
  long rhs_full = 0, rhs_pruned = 0, rhs_tail = 0, rhs_floor = 0, pruned = 0, mismatched = 0, tail_pruned = 0;
  std::vector<double> margin;  // J / threshold of the pruned candidates
  std::vector<double> stop_fraction;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const TraceRow& r = rows[k];
    const int particle = static_cast<int>(r.index % swarm);
    const double threshold = best[particle];
    const auto set = problem->ToParameterSet(r.x, "row " + std::to_string(r.index));
    const auto& controller = set.Of();
    const auto full = sim::EvaluateStepObjective(problem->plant(), controller, set.values, scenario);
    const long full_rhs = full.sim.stats.rhs_calls;
    rhs_full += full_rhs;
    const bool prunable = std::isfinite(threshold) && threshold <= penalty;
    if (r.status != "pruned") {
      rhs_floor += full_rhs;
      rhs_pruned += full_rhs;
      rhs_tail += full_rhs;
      if (r.cost < best[particle]) best[particle] = r.cost;
      if (prunable) {  // the exact stop must not fire on an evaluation the trace completed
        const Stop stop(*problem, threshold, nullptr, 0);
        if (sim::EvaluateStepObjective(problem->plant(), controller, set.values, scenario, &stop).stopped) {
          ++mismatched;
          std::fprintf(stderr, "row %ld: completed in the trace, but the stop fires at its threshold %.17g\n",
                       r.index, threshold);
        }
      }
      continue;
    }
    ++pruned;
    margin.push_back(problems::Objective(full, problem->objective().spec().weights, scenario.horizon).total /
                     threshold);
    const Stop stop(*problem, threshold, nullptr, 0);
    const auto cut = sim::EvaluateStepObjective(problem->plant(), controller, set.values, scenario, &stop);
    if (!cut.stopped || stop.bound() != r.cost) {
      ++mismatched;
      std::fprintf(stderr, "row %ld: pruned in the trace at %.17g, here %s at %.17g (another build?)\n",
                   r.index, r.cost, cut.stopped ? "stopped" : "not stopped", stop.bound());
    }
    rhs_pruned += cut.sim.stats.rhs_calls;
    stop_fraction.push_back(static_cast<double>(cut.sim.stats.rhs_calls) / static_cast<double>(full_rhs));
    StepEnds ends;
    sim::SynthesisInfo synthesis;
    controller.SimulateCascadeSamples(problem->plant(), set.values, scenario, ends, &synthesis);
    int offset = 0;
    while (offset < static_cast<int>(ends.ends_.size()) &&
           !(ends.ends_[offset].t > scenario.reference.t_step))
      ++offset;
    const Stop with_tail(*problem, threshold, &ends.ends_, offset);
    const auto tail =
        sim::EvaluateStepObjective(problem->plant(), controller, set.values, scenario, &with_tail);
    rhs_tail += tail.sim.stats.rhs_calls;
    tail_pruned += tail.stopped;
    if ((k + 1) % 50 == 0) std::fprintf(stderr, "%zu of %zu\n", k + 1, rows.size());
  }
  auto quantile = [](std::vector<double> v, double q) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  std::printf(
      "{\"controller\": \"%s\", \"evaluations\": %zu, \"pruned\": %ld, \"pruned_with_physical_tail\": %ld, "
      "\"mismatched\": %ld,\n",
      argv[1], rows.size(), pruned, tail_pruned, mismatched);
  std::printf(
      " \"rhs_calls\": {\"no_prune\": %ld, \"pruned\": %ld, \"with_physical_tail\": %ld, \"floor\": %ld},\n",
      rhs_full, rhs_pruned, rhs_tail, rhs_floor);
  std::printf(" \"ratio\": {\"pruned\": %.4f, \"with_physical_tail\": %.4f, \"ceiling\": %.4f},\n",
              double(rhs_full) / double(rhs_pruned), double(rhs_full) / double(rhs_tail),
              double(rhs_full) / double(rhs_floor));
  std::printf(" \"pruned_j_over_threshold\": {\"q10\": %.4f, \"median\": %.4f, \"q90\": %.4f},\n",
              quantile(margin, 0.1), quantile(margin, 0.5), quantile(margin, 0.9));
  std::printf(" \"pruned_rhs_fraction_spent\": {\"q10\": %.4f, \"median\": %.4f, \"q90\": %.4f}}\n",
              quantile(stop_fraction, 0.1), quantile(stop_fraction, 0.5), quantile(stop_fraction, 0.9));
  return mismatched == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qtune_prune_headroom: %s\n", e.what());
    return 1;
  }
}
