// Known answers for the Riccati, Lyapunov, LQR and controllability components (Sec. 2.4.2, 2.6.3; riccati.h).
#include "qtune/control/riccati.h"

#include <gtest/gtest.h>
#include <lapacke.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "qtune/core/error.h"

namespace qtune::control {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

// Uniform in [lo, hi) from the raw 64-bit output of mt19937_64, which the standard fixes exactly (the
// distributions are implementation defined), so the random cases are the same everywhere.
double Uniform(std::mt19937_64& rng, double lo, double hi) {
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

MatrixXd RandomMatrix(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& rng, double scale = 1.0) {
  MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = Uniform(rng, -scale, scale);
  }
  return m;
}

bool AllStable(const VectorXcd& poles) {
  for (const auto& p : poles) {
    if (!(p.real() < 0.0)) return false;
  }
  return true;
}

// Eigenvalues by LAPACK dgeev (Eigen's Householder-based solvers trip -Wmaybe-uninitialized in its headers).
VectorXcd Eig(MatrixXd a) {
  const int n = static_cast<int>(a.rows());
  VectorXd wr(n), wi(n);
  double dummy = 0.0;
  EXPECT_EQ(
      LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', n, a.data(), n, wr.data(), wi.data(), &dummy, 1, &dummy, 1),
      0);
  VectorXcd l(n);
  for (int i = 0; i < n; ++i) l[i] = std::complex<double>(wr[i], wi[i]);
  return l;
}

// Relative residual of the standard form, computed here independently of the library:
// ||A'X + XA - (XB + S) R^-1 (B'X + S') + Q|| / (||A'X|| + ||XA|| + ||(XB + S) R^-1 (B'X + S')|| + ||Q||).
double StandardResidual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                        const MatrixXd& S, const MatrixXd& X) {
  const MatrixXd xbs = S.size() == 0 ? MatrixXd(X * B) : MatrixXd(X * B + S);
  const MatrixXd quad = xbs * R.llt().solve(xbs.transpose());
  const MatrixXd f = A.transpose() * X + X * A - quad + Q;
  return f.norm() / ((A.transpose() * X).norm() + (X * A).norm() + quad.norm() + Q.norm());
}

// The attitude model of Eq. (70): x = [phi theta psi p q r], A = [0 I; 0 -J^-1 K_r],
// B = [0; J^-1 diag(l, l, 1)].
struct AttitudeModel {
  MatrixXd A, B;
};
AttitudeModel Quadrotor() {
  const double jx = 5.2e-3, jy = 5.2e-3, jz = 9.4e-3, kr = 0.15, l = 0.2;
  AttitudeModel m;
  m.A = MatrixXd::Zero(6, 6);
  m.A.topRightCorner(3, 3).setIdentity();
  m.A(3, 3) = -kr / jx;
  m.A(4, 4) = -kr / jy;
  m.A(5, 5) = -kr / jz;
  m.B = MatrixXd::Zero(6, 3);
  m.B(3, 0) = l / jx;
  m.B(4, 1) = l / jy;
  m.B(5, 2) = 1.0 / jz;
  return m;
}

TEST(CareTest, DoubleIntegratorClosedForm) {
  // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: the CARE entries give x12^2 = 1, x11 = x12 x22, 2 x12 = x22^2 -
  // 1, so X = [sqrt3 1; 1 sqrt3] and K = B'X = [1 sqrt3].
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const LqrResult r = Lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  ASSERT_EQ(r.status, CareStatus::kOk);
  const double s3 = std::sqrt(3.0);
  EXPECT_NEAR(r.X(0, 0), s3, 1e-13);
  EXPECT_NEAR(r.X(0, 1), 1.0, 1e-13);
  EXPECT_NEAR(r.X(1, 1), s3, 1e-13);
  EXPECT_EQ(r.X(0, 1), r.X(1, 0));
  EXPECT_NEAR(r.K(0, 0), 1.0, 1e-13);
  EXPECT_NEAR(r.K(0, 1), s3, 1e-13);
  EXPECT_LT(r.residual, 1e-14);
  // Closed loop s^2 + sqrt3 s + 1: poles -sqrt3/2 +- j/2.
  ASSERT_EQ(r.closed_loop_poles.size(), 2);
  for (const auto& p : r.closed_loop_poles) {
    EXPECT_NEAR(p.real(), -s3 / 2, 1e-12);
    EXPECT_NEAR(std::abs(p.imag()), 0.5, 1e-12);
  }
}

TEST(CareTest, ScalarClosedFormRoot) {
  // 2 a X - (b^2 / r) X^2 + q = 0 has the stabilizing root X = r (a + sqrt(a^2 + b^2 q / r)) / b^2
  // (a - b^2 X / r = -sqrt(a^2 + b^2 q / r) < 0).
  for (const double a : {-3.0, -0.2, 0.0, 1.5, 40.0}) {
    const double b = 2.0, q = 3.0, r = 0.5;
    const CareResult c = SolveCare(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                   MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
    ASSERT_EQ(c.status, CareStatus::kOk) << "a = " << a;
    const double x = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
    EXPECT_NEAR(c.X(0, 0), x, 1e-13 * x) << "a = " << a;
    EXPECT_NEAR(c.closed_loop_poles[0].real(), -std::sqrt(a * a + b * b * q / r), 1e-12 * std::abs(x));
  }
}

TEST(CareTest, GeneralFormWithIndefiniteG) {
  // H-infinity-like sign: A = -1, G = -1/2, Q = 1: -2X + X^2/2 + 1 = 0, X = 2 -+ sqrt2; the stabilizing root
  // has A - G X = -1 + X/2 < 0, i.e. X = 2 - sqrt2.
  const CareResult c = SolveCareGeneral(MatrixXd::Constant(1, 1, -1.0), MatrixXd::Constant(1, 1, -0.5),
                                        MatrixXd::Constant(1, 1, 1.0));
  ASSERT_EQ(c.status, CareStatus::kOk);
  EXPECT_NEAR(c.X(0, 0), 2.0 - std::sqrt(2.0), 1e-14);
}

TEST(CareTest, CrossTermMatchesTransformedProblem) {
  // With u = v - R^-1 S' x, the cost x'Qx + 2x'Su + u'Ru becomes x'(Q - S R^-1 S')x + v'Rv for
  // x' = (A - B R^-1 S')x + Bv: the same X, and K = K~ + R^-1 S'.
  std::mt19937_64 rng(20240611);
  const int n = 5, m = 2;
  const MatrixXd A = RandomMatrix(n, n, rng);
  const MatrixXd B = RandomMatrix(n, m, rng);
  const MatrixXd e = RandomMatrix(m, m, rng);
  const MatrixXd R = e * e.transpose() + MatrixXd::Identity(m, m);
  const MatrixXd S = RandomMatrix(n, m, rng);
  const MatrixXd c = RandomMatrix(3, n, rng);
  const MatrixXd q_tilde = c.transpose() * c + 0.1 * MatrixXd::Identity(n, n);
  const MatrixXd Q = q_tilde + S * R.inverse() * S.transpose();
  const MatrixXd Qs = 0.5 * (Q + Q.transpose());
  const LqrResult with_s = Lqr(A, B, Qs, R, S);
  const LqrResult transformed = Lqr(A - B * R.inverse() * S.transpose(), B, q_tilde, R);
  ASSERT_EQ(with_s.status, CareStatus::kOk);
  ASSERT_EQ(transformed.status, CareStatus::kOk);
  EXPECT_LT((with_s.X - transformed.X).norm(), 1e-11 * transformed.X.norm());
  EXPECT_LT((with_s.K - (transformed.K + R.inverse() * S.transpose())).norm(), 1e-11 * with_s.K.norm());
  EXPECT_LT(StandardResidual(A, B, Qs, R, S, with_s.X), 1e-12);
  EXPECT_TRUE(AllStable(Eig(A - B * with_s.K)));
}

TEST(CareTest, RandomStabilizableSystems) {
  for (const int n : {6, 12}) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      std::mt19937_64 rng(1000 * static_cast<std::uint64_t>(n) + seed);
      const int m = n / 3;
      const MatrixXd A = RandomMatrix(n, n, rng, 2.0);  // typically several unstable eigenvalues
      const MatrixXd B = RandomMatrix(n, m, rng);       // controllable with probability 1
      const MatrixXd c = RandomMatrix(n / 2, n, rng);
      const MatrixXd Q = c.transpose() * c + 1e-2 * MatrixXd::Identity(n, n);
      const MatrixXd e = RandomMatrix(m, m, rng);
      const MatrixXd R = e * e.transpose() + 0.5 * MatrixXd::Identity(m, m);
      ASSERT_EQ(ControllabilityRank(A, B), n);
      const LqrResult r = Lqr(A, B, Q, R);
      ASSERT_EQ(r.status, CareStatus::kOk) << "n = " << n << " seed = " << seed;
      EXPECT_LT(r.residual, 1e-10);
      EXPECT_LT(StandardResidual(A, B, Q, R, MatrixXd(), r.X), 1e-10) << "n = " << n << " seed = " << seed;
      EXPECT_TRUE(r.X == r.X.transpose());
      EXPECT_EQ(Eigen::LLT<MatrixXd>(r.X).info(), Eigen::Success);  // X > 0 (Q > 0)
      EXPECT_TRUE(AllStable(Eig(A - B * r.K))) << "n = " << n << " seed = " << seed;
      EXPECT_TRUE(AllStable(r.closed_loop_poles));
    }
  }
}

TEST(CareTest, OptionsGiveTheSameSolution) {
  std::mt19937_64 rng(7);
  const int n = 6, m = 2;
  const MatrixXd A = RandomMatrix(n, n, rng), B = RandomMatrix(n, m, rng);
  const MatrixXd Q = MatrixXd::Identity(n, n), R = MatrixXd::Identity(m, m);
  const CareResult ref = SolveCare(A, B, Q, R);
  ASSERT_EQ(ref.status, CareStatus::kOk);
  CareOptions plain;
  plain.balance = false;
  plain.max_newton_steps = 0;
  const CareResult c = SolveCare(A, B, Q, R, MatrixXd(), plain);
  ASSERT_EQ(c.status, CareStatus::kOk);
  EXPECT_LT((c.X - ref.X).norm(), 1e-10 * ref.X.norm());
  EXPECT_LE(ref.residual, c.residual);  // refinement only keeps steps that lower the residual
  EXPECT_GT(ref.rcond, 1e-6);
  EXPECT_LE(ref.rcond, 1.0);
}

// The relative residual of riccati.h's CareResult::residual, ||A'X + XA - XGX + Q||_F / max(1, ||A'X||_F +
// ||XA||_F + ||XGX||_F + ||Q||_F), computed here in long double (64-bit mantissa) from the returned X, so
// that residuals near 1e-16 are measured, not rounded: independent of the library's own double computation.
long double ResidualInLongDouble(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& X) {
  using MatrixXld = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const MatrixXld a = A.cast<long double>(), g = G.cast<long double>(), q = Q.cast<long double>(),
                  x = X.cast<long double>();
  const MatrixXld atx = a.transpose() * x, xa = x * a, xgx = x * g * x;
  const long double scale = atx.norm() + xa.norm() + xgx.norm() + q.norm();
  return (atx + xa - xgx + q).norm() / std::max<long double>(1.0L, scale);
}

// Two ill-conditioned CAREs of the CAREX collection (P. Benner, A. J. Laub & V. Mehrmann, "A collection of
// benchmark examples for the numerical solution of algebraic Riccati equations I: continuous-time case", TU
// Chemnitz-Zwickau, 1995; carex.m), at the collection's default parameters: the Schur method alone leaves a
// relative residual above 1e-15 and the Newton-Kleinman refinement brings it under (measured in long double
// above). Example 9, A = [0 d; 0 0], G = [0 0; 0 1], Q = I, d = 1e6, also has the closed-form solution
// X = [s/d 1; 1 s], s = sqrt(1 + 2d). Fails if the refinement is switched off (the solver's status and
// max_residual would not notice: both residuals are far under 1e-6).
TEST(CareTest, NewtonRefinementBringsIllConditionedCarexResidualsUnder1e15) {
  struct Case {
    const char* name;
    MatrixXd A, G, Q;
    MatrixXd exact;  // empty: no closed form
  };
  std::vector<Case> cases;
  {
    const double d = 1e6, s = std::sqrt(1.0 + 2.0 * d);  // carex(9)
    MatrixXd A(2, 2), G(2, 2), X(2, 2);
    A << 0, d, 0, 0;
    G << 0, 0, 0, 1;
    X << s / d, 1, 1, s;
    cases.push_back({"carex 9", A, G, MatrixXd::Identity(2, 2), X});
  }
  {
    const double d = 1e-6;  // carex(13)
    MatrixXd A(4, 4), B(4, 1);
    A << 0, 0.4, 0, 0, 0, 0, 0.345, 0, 0, -0.524 / d, -0.465 / d, 0.262 / d, 0, 0, 0, -1 / d;
    B << 0, 0, 0, 1 / d;
    const MatrixXd Q = Eigen::Vector4d(1, 0, 1, 0).asDiagonal();
    cases.push_back({"carex 13", A, B * B.transpose(), Q, MatrixXd()});
  }
  CareOptions schur_only;
  schur_only.max_newton_steps = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    // Schur alone: 3.3e-15 (carex 9) and 8.5e-11 (carex 13); refined: 6.3e-17 and 8.8e-17.
    const CareResult plain = SolveCareGeneral(c.A, c.G, c.Q, schur_only);
    ASSERT_EQ(plain.status, CareStatus::kOk);
    EXPECT_GT(ResidualInLongDouble(c.A, c.G, c.Q, plain.X), 1e-15L);  // the case needs the refinement
    const CareResult refined = SolveCareGeneral(c.A, c.G, c.Q);
    ASSERT_EQ(refined.status, CareStatus::kOk);
    EXPECT_LE(ResidualInLongDouble(c.A, c.G, c.Q, refined.X), 1e-15L);
    // Against the closed form: the refined X to rounding (the Schur one is 2.4e-15 off).
    if (c.exact.size() > 0) {
      EXPECT_LE((refined.X - c.exact).norm(), 1e-15 * c.exact.norm());
    }
  }
}

TEST(CareTest, UnstabilizablePairIsReported) {
  // The mode at +1 is not reached by B: no stabilizing solution; a status, not an exception.
  MatrixXd A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;
  B << 0, 1;
  EXPECT_EQ(ControllabilityRank(A, B), 1);
  CareResult c;
  ASSERT_NO_THROW(c = SolveCare(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)));
  EXPECT_EQ(c.status, CareStatus::kNotStabilizable);
  EXPECT_EQ(c.X.size(), 0);
  EXPECT_EQ(Lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)).status,
            CareStatus::kNotStabilizable);
}

TEST(CareTest, UnstabilizableRepeatedEigenvalueIsReportedWithAnEmptyX) {
  // A = I, B = [1; 0] (a user's report): the second mode at +1 is unreachable. Balancing the decoupled
  // Hamiltonian used to scale the basis out of range: status ill_conditioned, rcond 1, X full of NaN and -inf.
  const MatrixXd A = MatrixXd::Identity(2, 2);
  MatrixXd B(2, 1);
  B << 1, 0;
  EXPECT_EQ(ControllabilityRank(A, B), 1);
  for (const bool balance : {true, false}) {
    CareOptions o;
    o.balance = balance;
    const CareResult c = SolveCare(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), MatrixXd(), o);
    EXPECT_EQ(c.status, CareStatus::kNotStabilizable) << "balance " << balance;
    EXPECT_EQ(c.X.size(), 0);
    const LqrResult l = Lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), MatrixXd(), o);
    EXPECT_EQ(l.status, CareStatus::kNotStabilizable);
    EXPECT_EQ(l.K.size(), 0);
  }
  // Reachable through the other input: solvable, and X is the scalar root 1 + sqrt(2) on each mode.
  MatrixXd B2 = MatrixXd::Identity(2, 2);
  const CareResult ok = SolveCare(A, B2, MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2));
  ASSERT_EQ(ok.status, CareStatus::kOk);
  EXPECT_NEAR(ok.X(0, 0), 1.0 + std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(ok.X(1, 1), 1.0 + std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(ok.X(0, 1), 0.0, 1e-12);
}

TEST(CareTest, ImaginaryAxisEigenvaluesAreReported) {
  // A = [0 1; -1 0], B = 0, Q = 0: H = diag(A, -A') has eigenvalues +-j (twice).
  MatrixXd A(2, 2);
  A << 0, 1, -1, 0;
  const CareResult c = SolveCare(A, MatrixXd::Zero(2, 1), MatrixXd::Zero(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_EQ(c.status, CareStatus::kImaginaryAxisEigenvalues);
  EXPECT_EQ(c.X.size(), 0);
  // H-infinity below gamma_opt: A = -2, G = 1 - 1/gamma^2, Q = 1 gives H eigenvalues +-sqrt(5 - 1/gamma^2),
  // imaginary for gamma < 1/sqrt5.
  const double gamma = 0.9 / std::sqrt(5.0);
  const CareResult h =
      SolveCareGeneral(MatrixXd::Constant(1, 1, -2.0), MatrixXd::Constant(1, 1, 1.0 - 1.0 / (gamma * gamma)),
                       MatrixXd::Constant(1, 1, 1.0));
  EXPECT_EQ(h.status, CareStatus::kImaginaryAxisEigenvalues);
}

TEST(CareTest, IndefiniteSolutionIsReported) {
  // A = -1, G = 1, Q = -1/2: X^2 + 2X + 1/2 = 0; the stabilizing root (A - GX = -1 - X < 0) is
  // X = -1 + sqrt(1/2) < 0.
  const MatrixXd a = MatrixXd::Constant(1, 1, -1.0), g = MatrixXd::Constant(1, 1, 1.0);
  const MatrixXd q = MatrixXd::Constant(1, 1, -0.5);
  const CareResult c = SolveCareGeneral(a, g, q);
  EXPECT_EQ(c.status, CareStatus::kNotPositiveSemidefinite);
  ASSERT_EQ(c.X.size(), 1);
  EXPECT_NEAR(c.X(0, 0), -1.0 + std::sqrt(0.5), 1e-14);
  CareOptions o;
  o.require_psd = false;
  EXPECT_EQ(SolveCareGeneral(a, g, q, o).status, CareStatus::kOk);
}

TEST(CareTest, ThresholdsGiveIllConditioned) {
  std::mt19937_64 rng(11);
  const MatrixXd A = RandomMatrix(6, 6, rng), B = RandomMatrix(6, 2, rng);
  const MatrixXd Q = MatrixXd::Identity(6, 6), R = MatrixXd::Identity(2, 2);
  CareOptions tight_residual;
  tight_residual.max_residual = 1e-300;
  const CareResult a = SolveCare(A, B, Q, R, MatrixXd(), tight_residual);
  EXPECT_EQ(a.status, CareStatus::kIllConditioned);
  EXPECT_EQ(a.X.rows(), 6);  // the solution exists; it just does not meet the threshold
  CareOptions tight_rcond;
  tight_rcond.min_rcond = 1.0;  // rcond(U11) < 1 unless U11 is a multiple of an orthogonal matrix
  EXPECT_EQ(SolveCare(A, B, Q, R, MatrixXd(), tight_rcond).status, CareStatus::kIllConditioned);
}

TEST(CareTest, MisuseThrowsNamingTheArgument) {
  const MatrixXd A = MatrixXd::Identity(2, 2), B = MatrixXd::Ones(2, 1), Q = MatrixXd::Identity(2, 2);
  auto expect_message = [](auto&& f, const std::string& text) {
    try {
      f();
      ADD_FAILURE() << "no exception, expected: " << text;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  expect_message([&] { SolveCare(A, B, Q, MatrixXd::Constant(1, 1, -1.0)); },
                 "SolveCare: R must be symmetric positive definite");
  expect_message([&] { SolveCare(A, B, Q, MatrixXd::Zero(1, 1)); }, "R must be symmetric positive definite");
  MatrixXd r2(2, 2);
  r2 << 2, 1, 0, 2;
  expect_message([&] { SolveCare(A, MatrixXd::Ones(2, 2), Q, r2); }, "R must be symmetric positive definite");
  expect_message([&] { SolveCare(A, MatrixXd::Ones(3, 1), Q, MatrixXd::Identity(1, 1)); },
                 "SolveCare: B must be 2 x 1");
  expect_message([&] { Lqr(A, B, Q, MatrixXd::Identity(1, 1), MatrixXd::Ones(3, 3)); },
                 "Lqr: S must be 2 x 1");
  MatrixXd qa = Q;
  qa(0, 1) = 1.0;
  expect_message([&] { SolveCare(A, B, qa, MatrixXd::Identity(1, 1)); }, "SolveCare: Q must be symmetric");
  expect_message([&] { SolveCareGeneral(A, qa, Q); }, "SolveCareGeneral: G must be symmetric");
  MatrixXd an = A;
  an(1, 1) = std::nan("");
  expect_message([&] { SolveCareGeneral(an, Q, Q); }, "SolveCareGeneral: A must have finite entries");
  expect_message([&] { SolveCareGeneral(MatrixXd::Ones(2, 3), Q, Q); }, "SolveCareGeneral: A must be 2 x 2");
  CareOptions bad;
  bad.max_newton_steps = -1;
  expect_message([&] { SolveCareGeneral(A, Q, Q, bad); }, "max_newton_steps");
  MatrixXd x;
  expect_message([&] { SolveLyapunov(A, MatrixXd::Ones(3, 3), &x); }, "SolveLyapunov: Q must be 2 x 2");
  expect_message([&] { SolveLyapunov(A, Q, nullptr); }, "SolveLyapunov: X must not be null");
  expect_message([&] { ControllabilityRank(A, MatrixXd::Ones(3, 1)); },
                 "ControllabilityRank: B must be 2 x 1");
}

TEST(CareTest, StatusNames) {
  EXPECT_EQ(CareStatusName(CareStatus::kOk), "ok");
  EXPECT_EQ(CareStatusName(CareStatus::kImaginaryAxisEigenvalues), "imaginary_axis_eigenvalues");
  EXPECT_EQ(CareStatusName(CareStatus::kNotStabilizable), "not_stabilizable");
  EXPECT_EQ(CareStatusName(CareStatus::kNotPositiveSemidefinite), "not_positive_semidefinite");
  EXPECT_EQ(CareStatusName(CareStatus::kIllConditioned), "ill_conditioned");
}

TEST(LyapunovTest, DiagonalClosedForm) {
  // A = diag(a_i): (a_i + a_j) X_ij + Q_ij = 0, X_ij = -Q_ij / (a_i + a_j).
  MatrixXd A(2, 2), Q(2, 2), X;
  A << -1, 0, 0, -2;
  Q << 1, 1, 1, 1;
  ASSERT_TRUE(SolveLyapunov(A, Q, &X));
  EXPECT_NEAR(X(0, 0), 0.5, 1e-15);
  EXPECT_NEAR(X(0, 1), 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(X(1, 0), 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(X(1, 1), 0.25, 1e-15);
  ASSERT_TRUE(SolveLyapunov(MatrixXd::Constant(1, 1, -3.0), MatrixXd::Constant(1, 1, 2.0), &X));
  EXPECT_NEAR(X(0, 0), 1.0 / 3.0, 1e-15);
}

TEST(LyapunovTest, NonNormalAgainstKroneckerForm) {
  // vec(A'X + XA) = (I kron A' + A' kron I) vec(X): a dense solve of the same equation, done here.
  std::mt19937_64 rng(3);
  const int n = 5;
  MatrixXd A = RandomMatrix(n, n, rng);
  A.diagonal().array() -= 3.0;  // stable, non-normal
  const MatrixXd c = RandomMatrix(n, n, rng);
  const MatrixXd Q = c * c.transpose();
  MatrixXd X;
  ASSERT_TRUE(SolveLyapunov(A, Q, &X));
  MatrixXd k = MatrixXd::Zero(n * n, n * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      k.block(i * n, j * n, n, n) += (i == j ? 1.0 : 0.0) * A.transpose();
      k.block(i * n, j * n, n, n).diagonal().array() += A(j, i);
    }
  }
  const VectorXd vec_x = k.fullPivLu().solve(-Eigen::Map<const VectorXd>(Q.data(), n * n));
  const Eigen::Map<const MatrixXd> x_ref(vec_x.data(), n, n);
  EXPECT_LT((X - x_ref).norm(), 1e-12 * x_ref.norm());
  EXPECT_LT((A.transpose() * X + X * A + Q).norm(), 1e-13 * Q.norm());
}

TEST(LyapunovTest, NoUniqueSolutionReturnsFalse) {
  MatrixXd X = MatrixXd::Constant(2, 2, 7.0);
  MatrixXd A(2, 2);
  A << 0, 1, 0, 0;  // lambda = 0 twice
  EXPECT_FALSE(SolveLyapunov(A, MatrixXd::Identity(2, 2), &X));
  A << 1, 0, 0, -1;  // lambda_1 + lambda_2 = 0
  EXPECT_FALSE(SolveLyapunov(A, MatrixXd::Identity(2, 2), &X));
  EXPECT_EQ(X, MatrixXd::Constant(2, 2, 7.0));  // untouched
}

TEST(ControllabilityTest, Ranks) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  EXPECT_EQ(ControllabilityRank(A, B), 2);
  A << -1, 0, 0, -2;
  B << 1, 0;
  EXPECT_EQ(ControllabilityRank(A, B), 1);  // the second mode is not reached
  EXPECT_EQ(ControllabilityRank(A, MatrixXd::Zero(2, 1)), 0);
  // Sec. 2.6.3: [B AB] = [0 G_tau; G_tau -J^-1 K_r G_tau] has rank 6.
  const AttitudeModel q = Quadrotor();
  EXPECT_EQ(ControllabilityRank(q.A, q.B), 6);
}

TEST(LqrTest, QuadrotorTableA2Weights) {
  const AttitudeModel q = Quadrotor();
  VectorXd qd(6), rd(3);
  qd << 191.46, 199.91, 52.1, 0.16, 0.1, 1.98;  // Table A2, PSO-optimized
  rd << 0.16, 0.58, 0.35;
  const MatrixXd Q = qd.asDiagonal(), R = rd.asDiagonal();
  const LqrResult r = Lqr(q.A, q.B, Q, R);
  ASSERT_EQ(r.status, CareStatus::kOk);
  EXPECT_LT(r.residual, 1e-10);
  EXPECT_LT(StandardResidual(q.A, q.B, Q, R, MatrixXd(), r.X), 1e-10);
  EXPECT_TRUE(AllStable(Eig(q.A - q.B * r.K)));
  EXPECT_EQ(ControllabilityRank(q.A, q.B), 6);
  // The axes decouple into x' = [0 1; 0 -d] x + [0; g] u with weights diag(qa, qr), r. The CARE entries give
  // g^2/r x12^2 = qa, x11 = d x12 + (g^2/r) x12 x22, (g^2/r) x22^2 + 2 d x22 = 2 x12 + qr, so
  // K = (g/r) [x12, x22] = [sqrt(qa/r), (g/r) x22].
  for (int i = 0; i < 3; ++i) {
    const double d = -q.A(3 + i, 3 + i), g = q.B(3 + i, i), qa = qd[i], qr = qd[3 + i], rr = rd[i];
    const double k = g * g / rr;
    const double x12 = std::sqrt(qa / k);
    const double x22 = (-d + std::sqrt(d * d + k * (2.0 * x12 + qr))) / k;
    const double x11 = d * x12 + k * x12 * x22;
    EXPECT_NEAR(r.X(i, i), x11, 1e-10 * x11);
    EXPECT_NEAR(r.X(i, 3 + i), x12, 1e-10 * x12);
    EXPECT_NEAR(r.X(3 + i, 3 + i), x22, 1e-10 * x22);
    EXPECT_NEAR(r.K(i, i), std::sqrt(qa / rr), 1e-10 * std::sqrt(qa / rr));
    EXPECT_NEAR(r.K(i, 3 + i), g * x22 / rr, 1e-10 * g * x22 / rr);
  }
}

}  // namespace
}  // namespace qtune::control
