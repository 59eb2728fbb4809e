// The flip-robustness envelope against independent truth: a dense scan of the disturbance scale at a few
// azimuths must find the first unstable scale where the bracketing and bisection put s*; sector edges must
// separate the classes; the thread count cannot change a number; bad options are errors naming the field.
#include "qtune/sim/envelope.h"

#include <gtest/gtest.h>

#include <cmath>

#include "qtune/core/error.h"
#include "qtune/io/data.h"

namespace qtune::sim {
namespace {

struct Fixture {
  model::QuadrotorParams plant = io::DefaultPlantParams();
  sim::ParameterSet set = io::ResolveParameterSet("pid-pso");
  Scenario scenario = io::ShippedScenario("d3");
};

TEST(Envelope, BisectionAgreesWithADenseScanOfTheScale) {
  const Fixture f;
  const AzimuthSimulator sim(f.plant, f.set, f.scenario);
  ASSERT_TRUE(sim.ok());
  EnvelopeOptions o;
  o.rel_tol = 1e-3;
  Trajectory ws;
  for (const double azimuth : {0.0, 90.0, 300.0}) {
    SCOPED_TRACE(azimuth);
    const AzimuthEnvelope e = CriticalScale(sim, azimuth, o, &ws);
    ASSERT_TRUE(e.critical_scale.has_value()) << e.note;
    ASSERT_TRUE(e.stable_scale.has_value());
    const double s = *e.critical_scale;
    EXPECT_LE(s - *e.stable_scale, o.rel_tol * s);
    EXPECT_EQ(sim.Run(azimuth, *e.stable_scale, &ws).cls, D3Class::kStable);
    EXPECT_NE(sim.Run(azimuth, s, &ws).cls, D3Class::kStable);
    // The dense scan: 201 scales over [0.9 s*, 1.1 s*]; the first that is not stable must lie within the
    // bisection's bracket widened by one grid step.
    const double lo = 0.9 * s, step = 0.2 * s / 200.0;
    std::optional<double> first;
    for (int k = 0; k <= 200 && !first; ++k) {
      const double scale = lo + step * k;
      if (sim.Run(azimuth, scale, &ws).cls != D3Class::kStable) first = scale;
    }
    ASSERT_TRUE(first.has_value());
    EXPECT_NEAR(*first, s, step + o.rel_tol * s) << "dense scan " << *first << ", bisection " << s;
    // And below: a coarse scan from 0 finds nothing unstable (the response is monotone here).
    for (int k = 1; k <= 8; ++k) EXPECT_EQ(sim.Run(azimuth, 0.9 * s * k / 8.0, &ws).cls, D3Class::kStable) << k;
  }
}

// The short form of the test above, for the sanitized pass (which leaves out the tests labelled long): one
// azimuth, a coarser scan. The bisection must end on the first bracket within rel_tol: s_hi - s_lo <= rel_tol
// s_hi, while the bracket one halving earlier, twice as wide, was not (so a bisection that stopped one halving
// early, or went on one more, fails here); the simulator itself must find s_lo stable and s_hi not, and a scan
// of 21 scales over [0.9 s*, 1.1 s*] its first unstable scale within one scan step of s*.
TEST(Envelope, BisectionEndsOnTheFirstBracketWithinTheTolerance) {
  const Fixture f;
  const AzimuthSimulator sim(f.plant, f.set, f.scenario);
  ASSERT_TRUE(sim.ok());
  EnvelopeOptions o;
  o.rel_tol = 1e-3;
  o.check_points = 0;
  Trajectory ws;
  const double azimuth = 90.0;
  const AzimuthEnvelope e = CriticalScale(sim, azimuth, o, &ws);
  ASSERT_TRUE(e.critical_scale.has_value()) << e.note;
  ASSERT_TRUE(e.stable_scale.has_value());
  const double s = *e.critical_scale, width = s - *e.stable_scale;
  EXPECT_LE(width, o.rel_tol * s);
  EXPECT_GT(2.0 * width, o.rel_tol * s);
  EXPECT_EQ(sim.Run(azimuth, *e.stable_scale, &ws).cls, D3Class::kStable);
  EXPECT_NE(sim.Run(azimuth, s, &ws).cls, D3Class::kStable);
  const double lo = 0.9 * s, step = 0.2 * s / 20.0;
  std::optional<double> first;
  for (int k = 0; k <= 20 && !first; ++k) {
    const double scale = lo + step * k;
    if (sim.Run(azimuth, scale, &ws).cls != D3Class::kStable) first = scale;
  }
  ASSERT_TRUE(first.has_value());
  EXPECT_NEAR(*first, s, step + o.rel_tol * s) << "scan " << *first << ", bisection " << s;
}

// The envelope under `o` with one and two threads: the same numbers, the margin is the smallest s*, each sector
// edge separates its classes when simulated `probe_deg` inside and outside its start, and the sectors cover the
// circle once. `split`: the scale must split the circle (there are edges to check).
void ExpectThreadFreeEnvelopeWithSeparatingEdges(const Fixture& f, EnvelopeOptions o, std::size_t azimuths,
                                                  double probe_deg, bool split) {
  o.threads = 1;
  const EnvelopeResult one = EvaluateEnvelope(f.plant, f.set, f.scenario, o);
  o.threads = 2;
  const EnvelopeResult two = EvaluateEnvelope(f.plant, f.set, f.scenario, o);
  ASSERT_EQ(one.azimuths.size(), azimuths);
  for (std::size_t k = 0; k < one.azimuths.size(); ++k) {
    EXPECT_EQ(one.azimuths[k].critical_scale, two.azimuths[k].critical_scale) << k;
    EXPECT_EQ(one.azimuths[k].tilt_below_deg, two.azimuths[k].tilt_below_deg) << k;
  }
  ASSERT_TRUE(one.margin.has_value());
  EXPECT_EQ(one.margin, two.margin);
  double min = 1e300;
  for (const auto& a : one.azimuths)
    if (a.critical_scale) min = std::min(min, *a.critical_scale);
  EXPECT_EQ(*one.margin, min);
  // Coverage at the scale: every azimuth but those at the margin is stable there.
  ASSERT_FALSE(one.sectors.empty());
  ASSERT_EQ(one.sectors.size(), two.sectors.size());
  if (split) {
    ASSERT_GT(one.sectors.size(), 1u);
  }
  const AzimuthSimulator sim(f.plant, f.set, f.scenario);
  Trajectory ws;
  double covered = 0.0;
  for (std::size_t i = 0; i < one.sectors.size(); ++i) {
    const EdgeSector& s = one.sectors[i];
    EXPECT_EQ(s.from_deg, two.sectors[i].from_deg) << i;
    EXPECT_LT(s.from_deg, s.to_deg);
    covered += s.to_deg - s.from_deg;
    // Just inside each end of a sector the class is the sector's, just outside the start it is another.
    if (one.sectors.size() > 1) {
      EXPECT_EQ(sim.Run(std::fmod(s.from_deg + probe_deg, 360.0), *o.at_scale, &ws).cls, s.cls) << i;
      EXPECT_NE(sim.Run(std::fmod(s.from_deg - probe_deg + 360.0, 360.0), *o.at_scale, &ws).cls, s.cls) << i;
    }
  }
  EXPECT_NEAR(covered, 360.0, 1e-9);
}

TEST(Envelope, ThreadsDoNotChangeTheEnvelopeAndSectorEdgesSeparateTheClasses) {
  EnvelopeOptions o;
  o.azimuth_step_deg = 30.0;
  o.at_scale = 5.0;
  ExpectThreadFreeEnvelopeWithSeparatingEdges(Fixture(), o, 12, 0.02, false);
}

// The short form of the test above, for the sanitized pass: 4 azimuths and coarser tolerances (under 1 s in
// Release against 2.3 to 2.9 s), the same checks, probed one edge tolerance inside and outside each edge.
TEST(Envelope, OneOrTwoThreadsGiveTheSameEnvelopeAndSectorEdgesSeparateTheClasses) {
  EnvelopeOptions o;
  o.azimuth_step_deg = 90.0;
  o.rel_tol = 5e-2;
  o.check_points = 0;
  o.at_scale = 4.0;
  o.edge_tol_deg = 0.5;
  ExpectThreadFreeEnvelopeWithSeparatingEdges(Fixture(), o, 4, o.edge_tol_deg, true);
}

// The capped margin against the envelope computed independently (its own bracketing from s = 1): the same
// minimum within the two bisections' tolerances when it is below the cap, the cap otherwise; one simulation per
// azimuth that cannot lower the minimum; a stop abandons the search with an upper bound.
TEST(Envelope, TheCappedMarginIsTheEnvelopesMarginCappedAndCheaper) {
  const Fixture f;
  const AzimuthSimulator sim(f.plant, f.set, f.scenario);
  ASSERT_TRUE(sim.ok());
  EnvelopeOptions e;
  e.azimuth_step_deg = 30.0;
  e.rel_tol = 1e-2;
  e.check_points = 0;
  const EnvelopeResult envelope = EvaluateEnvelope(f.plant, f.set, f.scenario, e);
  ASSERT_TRUE(envelope.margin.has_value());
  int envelope_simulations = 0;
  for (const auto& a : envelope.azimuths) envelope_simulations += a.simulations;
  Trajectory ws;
  CappedMarginOptions o;
  o.azimuth_step_deg = 30.0;
  o.rel_tol = 1e-2;
  o.cap = 5.0;
  ASSERT_LT(*envelope.margin, o.cap);  // PID-PSO: about 3.2-3.5
  const CappedMargin capped = CappedFlipMargin(sim, o, &ws);
  EXPECT_FALSE(capped.stopped);
  EXPECT_NEAR(capped.margin, *envelope.margin, 2.0 * o.rel_tol * *envelope.margin);
  ASSERT_TRUE(capped.azimuth_deg.has_value());
  EXPECT_EQ(*capped.azimuth_deg, *envelope.margin_azimuth_deg);
  EXPECT_NE(sim.Run(*capped.azimuth_deg, capped.margin, &ws).cls, D3Class::kStable);
  EXPECT_LT(capped.simulations, envelope_simulations);
  // A cap below the margin: one simulation per azimuth, the cap as the margin, no azimuth.
  o.cap = 1.5;
  const CappedMargin below = CappedFlipMargin(sim, o, &ws);
  EXPECT_EQ(below.margin, 1.5);
  EXPECT_FALSE(below.azimuth_deg.has_value());
  EXPECT_EQ(below.simulations, 12);
  // A stop at the first decrease: an upper bound of the complete result, reported stopped.
  o.cap = 5.0;
  std::vector<double> seen;
  const CappedMargin stopped = CappedFlipMargin(sim, o, &ws, [&](double m) {
    seen.push_back(m);
    return true;
  });
  EXPECT_TRUE(stopped.stopped);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(stopped.margin, seen[0]);
  EXPECT_GE(stopped.margin, capped.margin);
  EXPECT_LE(stopped.simulations, capped.simulations);
  // Bad options name the field.
  o.cap = 0.0;
  EXPECT_THROW(CappedFlipMargin(sim, o, &ws), InvalidInput);
  o.cap = 5.0;
  o.azimuth_step_deg = 7.0;
  EXPECT_THROW(CappedFlipMargin(sim, o, &ws), InvalidInput);
}

TEST(Envelope, BadOptionsNameTheField) {
  const Fixture f;
  auto bad = [&](auto change, const char* field) {
    EnvelopeOptions o;
    change(o);
    try {
      EvaluateEnvelope(f.plant, f.set, f.scenario, o);
      ADD_FAILURE() << field << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  bad([](EnvelopeOptions& o) { o.scale_max = 0.5; }, "scale max");
  bad([](EnvelopeOptions& o) { o.scale_max = std::nan(""); }, "scale max");
  bad([](EnvelopeOptions& o) { o.rel_tol = 0.5; }, "relative tolerance");
  bad([](EnvelopeOptions& o) { o.rel_tol = 0.0; }, "relative tolerance");
  bad([](EnvelopeOptions& o) { o.at_scale = -1.0; }, "at scale");
  bad([](EnvelopeOptions& o) { o.azimuth_step_deg = 7.0; }, "azimuth step");
  bad([](EnvelopeOptions& o) { o.threads = 0; }, "threads");
}

}  // namespace
}  // namespace qtune::sim
