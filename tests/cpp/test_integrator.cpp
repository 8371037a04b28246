// The CVODE wrapper (integrator.hpp): accuracy, dense output without restarts, statistics,
// failures reported with the flag name and the time, exceptions kept out of CVODE's
// C frames and rethrown with their original type.
#include "kernel_check.hpp"
#include "test_helpers.hpp"

#include <Eigen/Dense>

#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

// y1' = -y1 (decay), (y2, y3)' = (y3, -y2) (harmonic oscillator): exact solution known.
void linear_rhs(double, const double* y, double* yd) {
  yd[0] = -y[0];
  yd[1] = y[2];
  yd[2] = -y[1];
}

struct MyRhsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace

class IntegratorMethods : public ::testing::TestWithParam<Method> {};

namespace {
struct GridRun {
  double worst;  // max |y - exact| over the grid
  SolverStats stats;
};

GridRun run_on_grid(Method method, double rtol, double atol) {
  SolverOptions opt;
  opt.method = method;
  opt.rtol = rtol;
  opt.atol = atol;
  Integrator integ(3, linear_rhs, opt);
  const double y0[3] = {1.0, 0.0, 1.0};
  integ.reset(0.0, y0);
  double y[3];
  GridRun out{0.0, {}};
  for (int k = 1; k <= 200; ++k) {
    const double t = 0.05 * k;
    integ.advance(t, y);
    EXPECT_EQ(integ.time(), t);
    out.worst = std::max({out.worst, std::abs(y[0] - std::exp(-t)), std::abs(y[1] - std::sin(t)),
                          std::abs(y[2] - std::cos(t))});
  }
  out.stats = integ.stats();
  return out;
}
}  // namespace

TEST_P(IntegratorMethods, MatchesExactSolutionOnGridWithoutRestarts) {
  // CVODE controls the local error (rtol |y| + atol); the global error over 10 s (1.6
  // periods of the oscillator) is that times a problem-dependent factor, typically
  // 10-1000. So: at rtol 1e-10 the error must be below 1e-7 (factor 1000), and the
  // tolerances must actually reach CVODE: tightening them 1e4-fold must shrink the
  // error at least 100-fold (tolerance proportionality).
  const GridRun loose = run_on_grid(GetParam(), 1e-6, 1e-8);
  const GridRun tight = run_on_grid(GetParam(), 1e-10, 1e-12);
  EXPECT_LT(tight.worst, 1e-7);
  EXPECT_LT(tight.worst, 1e-2 * loose.worst);
  EXPECT_GT(tight.stats.steps, loose.stats.steps);
  const SolverStats& st = tight.stats;
  EXPECT_EQ(st.restarts, 0);  // 200 outputs, no reinitialization
  EXPECT_GT(st.steps, 0);
  EXPECT_LT(st.steps, 200 * 20);  // interpolated output: not a fresh start per point
  EXPECT_GE(st.rhs_evaluations, st.steps);
  const auto m = st.as_map();
  EXPECT_EQ(m.at("steps"), double(st.steps));
  EXPECT_EQ(m.at("rhs_evaluations"), double(st.rhs_evaluations));
  EXPECT_EQ(m.at("restarts"), 0.0);
}

INSTANTIATE_TEST_SUITE_P(AdamsAndBdf, IntegratorMethods,
                         ::testing::Values(Method::Adams, Method::BDF));

// ---------------------------------------------------------------- private numerics
//
// The Integrator replaces SUNDIALS' serial vector kernels and dense LU with fixed-length
// loops and a small inverse-based direct solver (cpp/src/vector_kernels.cpp, dense_solver.cpp).
// Sizes 2, 6 and 8 take the fixed-length versions, all others the run-time-length ones.

class IntegratorKernels : public ::testing::TestWithParam<int> {};

TEST_P(IntegratorKernels, AgreeWithSundialsSerialAndDenseImplementations) {
  // Inputs are O(1) (in [-2, 2]); each vector entry is a sum of at most 4 products and each
  // reduction a sum of n, so re-ordered rounding differs by at most ~n eps relative: allow
  // 16 n eps. The linear systems have condition numbers of a few (I - gamma J with small
  // gamma |J|, a row permutation of a diagonally dominant matrix): both solutions are
  // within cond * n eps of the exact one; allow 1e-13. "vectors_without_kernels" and
  // "matrices_without_kernels" (clones included) and "singular_matrix" (setup fails
  // recoverably at the right column) are counts of failures: 0.
  const int n = GetParam();
  const double eps = std::numeric_limits<double>::epsilon();
  for (unsigned seed : {1u, 2u, 3u}) {
    const std::map<std::string, double> d = test_support::integrator_kernel_discrepancies(n, seed);
    for (const char* name : {"linear_sum",
                             "const",
                             "prod",
                             "div",
                             "scale",
                             "abs",
                             "inv",
                             "add_const",
                             "dot",
                             "max_norm",
                             "wrms_norm",
                             "weighted_square_sum",
                             "min",
                             "linear_combination",
                             "scale_add_multi",
                             "scale_vector_array",
                             "linear_sum_vector_array",
                             "const_vector_array",
                             "wrms_norm_vector_array",
                             "linear_solve",
                             "vectors_without_kernels",
                             "singular_matrix",
                             "matrix_copy_scale_add_identity",
                             "matrices_without_kernels"})
      ASSERT_EQ(d.count(name), 1u) << name;
    for (const auto& [name, value] : d) {
      const double tol = name == "linear_solve" ? 1e-13 : 16.0 * n * eps;
      EXPECT_LE(value, tol) << name << " n = " << n << " seed " << seed;
    }
  }
  EXPECT_THROW(test_support::integrator_kernel_discrepancies(0, 1), InvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(FixedAndRunTimeLengths, IntegratorKernels,
                         ::testing::Values(1, 2, 3, 6, 8, 9));

namespace {
/// y' = A y with A = S D S^-1: eigenvalues D = -(25, 0.2, 60, 1, ...) (stiff) and an
/// eigenvector matrix S = I + 0.4 C (C a fixed pattern of +-1 entries), so that A is
/// dense, non-symmetric and has its large entries off the diagonal (the Newton matrix
/// I - gamma A needs pivoting). Exact solution y(t) = S exp(D t) S^-1 y0.
struct StiffLinear {
  Eigen::MatrixXd A, S, S_inv;
  Eigen::VectorXd d;
  explicit StiffLinear(int n) : S(n, n), d(n) {
    const double rates[] = {25.0, 0.2, 60.0, 1.0, 5.0, 40.0, 0.5, 12.0, 3.0};
    for (int i = 0; i < n; ++i) d[i] = -rates[i % 9];
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        S(i, j) = (i == j ? 1.0 : 0.0) + 0.4 * (((i * 7 + j * 3) % 5) < 2 ? 1.0 : -1.0);
    S_inv = S.inverse();
    A = S * d.asDiagonal() * S_inv;
  }
  Eigen::VectorXd exact(double t, const Eigen::VectorXd& y0) const {
    return S * (d * t).array().exp().matrix().asDiagonal() * S_inv * y0;
  }
};
}  // namespace

class IntegratorStiffSizes : public ::testing::TestWithParam<std::tuple<int, Method>> {};

TEST_P(IntegratorStiffSizes, DenseStiffLinearSystemMatchesExactSolution) {
  // rtol 1e-10, atol 1e-12 on a solution of size O(1) decaying over 20 s: as in
  // MatchesExactSolutionOnGridWithoutRestarts, the global error stays below 1e3 times the
  // local tolerance, 1e-7 (the stiff modes are damped, not accumulated).
  const auto [n, method] = GetParam();
  const StiffLinear sys(n);
  ASSERT_GT(sys.A.cwiseAbs().maxCoeff(), 10.0);
  SolverOptions opt;
  opt.method = method;
  opt.rtol = 1e-10;
  opt.atol = 1e-12;
  Integrator integ(
      n,
      [&sys, n](double, const double* y, double* yd) {
        Eigen::Map<Eigen::VectorXd>(yd, n) = sys.A * Eigen::Map<const Eigen::VectorXd>(y, n);
      },
      opt);
  Eigen::VectorXd y0(n), y(n);
  for (int i = 0; i < n; ++i) y0[i] = 1.0 - 0.3 * i;
  integ.reset(0.0, y0.data());
  double worst = 0.0;
  for (int k = 1; k <= 40; ++k) {
    const double t = 0.5 * k;
    integ.advance(t, y.data());
    worst = std::max(worst, (y - sys.exact(t, y0)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-7) << "n = " << n;
  EXPECT_GT(integ.stats().linear_solver_setups, 0);
  EXPECT_GT(integ.stats().jacobian_evaluations, 0);
}

INSTANTIATE_TEST_SUITE_P(Sizes, IntegratorStiffSizes,
                         ::testing::Combine(::testing::Values(1, 2, 5, 6, 8, 9),
                                            ::testing::Values(Method::Adams, Method::BDF)));

TEST(Integrator, ResetCountsRestartsAndAccumulatesStatistics) {
  Integrator integ(3, linear_rhs, SolverOptions{});
  const double y0[3] = {1.0, 0.0, 1.0};
  double y[3];
  integ.reset(0.0, y0);
  integ.advance(1.0, y);
  const SolverStats first = integ.stats();
  integ.reset(1.0, y);  // restart from the same point
  integ.advance(2.0, y);
  const SolverStats second = integ.stats();
  EXPECT_EQ(first.restarts, 0);
  EXPECT_EQ(second.restarts, 1);
  EXPECT_GT(second.steps, first.steps);  // accumulated across the restart
  EXPECT_GT(second.rhs_evaluations, first.rhs_evaluations);
  EXPECT_NEAR(y[0], std::exp(-2.0), 1e-7);
}

TEST(Integrator, AdvanceToCurrentTimeReturnsCurrentState) {
  Integrator integ(3, linear_rhs, SolverOptions{});
  const double y0[3] = {2.0, 0.5, -1.0};
  double y[3] = {0, 0, 0};
  integ.reset(3.0, y0);
  integ.advance(3.0, y);
  EXPECT_EQ(y[0], 2.0);
  EXPECT_EQ(y[1], 0.5);
  EXPECT_EQ(y[2], -1.0);
}

TEST(Integrator, StopExactlyGivesSameSolution) {
  Integrator a(3, linear_rhs, SolverOptions{}), b(3, linear_rhs, SolverOptions{});
  const double y0[3] = {1.0, 0.0, 1.0};
  a.reset(0.0, y0);
  b.reset(0.0, y0);
  double ya[3], yb[3];
  for (int k = 1; k <= 10; ++k) {
    a.advance(0.7 * k, ya);
    b.advance(0.7 * k, yb, /*stop_exactly=*/true);
  }
  // CVODE controls the local error per step (rtol |y| + atol); on the undamped oscillator
  // (y1, y2) = (sin t, cos t) the global error grows at most about linearly with the
  // number of steps, so both runs are within steps * rtol of the exact solution, and of
  // each other within twice that.
  const double bound = double(std::max(a.stats().steps, b.stats().steps)) * 1e-8;
  const double exact[3] = {std::exp(-7.0), std::sin(7.0), std::cos(7.0)};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(ya[i], exact[i], bound);
    EXPECT_NEAR(yb[i], exact[i], bound);
    EXPECT_NEAR(ya[i], yb[i], 2 * bound);
  }
  EXPECT_LT(bound, 2e-6);  // the bound itself stays meaningful
  EXPECT_NEAR(yb[0], std::exp(-7.0), 1e-8);
}

TEST(Integrator, StopExactlyThenFreeAdvanceAndRestart) {
  // A stop time must not outlive the call that asked for it: advancing freely after a
  // stop_exactly call, or after a reset, integrates on (SUNDIALS 6.4 keeps the stop time
  // set after returning at it).
  Integrator integ(3, linear_rhs, SolverOptions{});
  const double y0[3] = {1.0, 0.0, 1.0};
  double y[3];
  integ.reset(0.0, y0);
  integ.advance(1.0, y, /*stop_exactly=*/true);
  integ.advance(2.0, y);
  EXPECT_NEAR(y[0], std::exp(-2.0), 1e-7);
  integ.advance(3.0, y, true);
  integ.reset(3.0, y);
  integ.advance(4.0, y);
  EXPECT_NEAR(y[0], std::exp(-4.0), 1e-7);
  integ.reset(0.0, y0);  // back to an earlier time, after a stop at 3
  integ.advance(3.5, y, true);
  integ.reset(0.5, y0);
  integ.advance(1.5, y);
  EXPECT_NEAR(y[0], std::exp(-1.0), 1e-7);
}

namespace {
// linear_rhs's exact solution from (t0, y0) at t.
std::vector<double> linear_exact(double t0, const double* y0, double t) {
  const double h = t - t0, c = std::cos(h), s = std::sin(h);
  return {y0[0] * std::exp(-h), c * y0[1] + s * y0[2], -s * y0[1] + c * y0[2]};
}
}  // namespace

TEST(Integrator, AnAdvanceTooShortForCVodesFirstStepIsIntegratedByRungeKutta) {
  // CVODE cannot start over a few roundings of the time: one and two units of 5 s were
  // CV_TOO_CLOSE, 1e-300 s from t = 0 a corrector failure, and 100 units of 5 s with a
  // stop time there returned before its first step had covered the interval (65 % of the
  // change missing). These are Runge-Kutta steps from the start, exact to rounding, and
  // the next advance is CVODE's own integration from the start. Without a stop time
  // close by, CVODE itself takes intervals of more than 4 units.
  const double y0[3] = {1.0, 0.5, -1.0};
  const double start_times[] = {0.0, 5.0, -600.0};
  for (const double t0 : start_times) {
    const double unit = std::max(std::abs(t0), 1.0) * 2.2e-16;
    const double shorts[] = {std::nextafter(t0, 1e9), t0 + 2 * unit, t0 + 100 * unit,
                             t0 + 990 * unit,         t0 + 1e-300,   t0 + 5e-324};
    for (const double t1 : shorts) {
      if (!(t1 > t0)) continue;  // 1e-300 is lost in the rounding of 5 s
      for (const bool stop_exactly : {false, true}) {
        Integrator integ(3, linear_rhs, SolverOptions{});
        integ.reset(t0, y0);
        double y[3];
        integ.advance(t1, y, stop_exactly);
        EXPECT_EQ(integ.time(), t1);
        const bool runge_kutta = stop_exactly || t1 - t0 <= 4 * unit;
        EXPECT_EQ(integ.stats().steps == 0, runge_kutta) << t0 << " " << t1;
        const std::vector<double> exact = linear_exact(t0, y0, t1);
        for (int i = 0; i < 3; ++i) {
          // Runge-Kutta: the change y - y0 = (t1 - t0) f itself right to rounding;
          // CVODE: to its tolerance
          const double change = exact[std::size_t(i)] - y0[i];
          const double allowed = runge_kutta ? 1e-12 * std::abs(change) + 4.5e-16 : 1e-9;
          EXPECT_NEAR(y[i] - y0[i], change, allowed) << t0 << " " << t1 << " " << stop_exactly;
        }
        if (!runge_kutta) continue;
        // one step checked by two halves, or alone where no time lies between its ends
        const double mid = t0 + 0.5 * (t1 - t0);
        EXPECT_EQ(integ.stats().rhs_evaluations, mid > t0 && mid < t1 ? 12 : 4);
        // On from there: the same numbers as CVODE integrating from the start directly.
        Integrator direct(3, linear_rhs, SolverOptions{});
        direct.reset(t0, y0);
        double yd[3];
        direct.advance(t0 + 1.0, yd);
        integ.advance(t0 + 1.0, y);
        for (int i = 0; i < 3; ++i) EXPECT_EQ(y[i], yd[i]) << t0 << " " << t1;
      }
    }
  }
  // Several short advances in a row, after a restart too: each a step from the last.
  Integrator integ(3, linear_rhs, SolverOptions{});
  integ.reset(1.0, y0);
  double y[3];
  integ.advance(2.0, y);
  integ.reset(2.0, y);
  const std::vector<double> at_two(y, y + 3);
  double t = 2.0;
  for (int k = 0; k < 3; ++k) {
    t = std::nextafter(t, 3.0);
    integ.advance(t, y);
    const std::vector<double> exact = linear_exact(2.0, at_two.data(), t);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(y[i], exact[std::size_t(i)], 4.5e-16);
  }
  // Longer than the shortcut's bound, or after CVODE has stepped: CVODE's own answer.
  const long before = integ.stats().steps;
  integ.advance(2.0 + 4000 * 2.2e-16 * 2.0, y);
  EXPECT_GT(integ.stats().steps, before);
  integ.advance(3.0, y);  // CVODE's last step ends past 3 s: what follows is interpolated
  const long evaluations = integ.stats().rhs_evaluations;
  integ.advance(std::nextafter(3.0, 4.0), y);
  EXPECT_EQ(integ.stats().rhs_evaluations, evaluations);
}

TEST(Integrator, AShortAdvanceResolvesAFastModeInsteadOfAmplifyingIt) {
  // y' = -lambda y at t = 1.7e9 s, where 1000 roundings are 3.8e-4 s: lambda h = 38, far
  // outside one Runge-Kutta step's stability (found by the hostile review: 7.6e4 instead
  // of 4e-17). Step doubling to the solver tolerance resolves it; so does CVODE just past
  // the bound.
  const double lambda = 1e5;
  const auto rhs = [lambda](double, const double* y, double* yd) { yd[0] = -lambda * y[0]; };
  const double t0 = 1.7e9;
  for (const double k : {999.0, 500.0, 4.0, 1001.0}) {
    const double t1 = t0 + k * 2.2e-16 * t0;
    Integrator integ(1, rhs, SolverOptions{});
    const double y0[1] = {1.0};
    integ.reset(t0, y0);
    double y[1];
    integ.advance(t1, y, /*stop_exactly=*/true);
    const double exact = std::exp(-lambda * (t1 - t0));
    EXPECT_NEAR(y[0], exact, 1e-9) << k;  // a few atol of 1e-10
  }
}

TEST(Integrator, ARightHandSideFailingAfterAShortAdvanceIsReportedAsItself) {
  // A short advance moves the output past CVODE's start; when the right-hand side then
  // fails there, that failure is the error (not CVODE's refusal of the short interval).
  const double t0 = 5.0, u = std::nextafter(t0, 6.0) - t0;
  const auto rhs = [t1 = t0 + u](double t, const double* y, double* yd) {
    if (t > t1) throw MyRhsError("undefined");
    linear_rhs(t, y, yd);
  };
  Integrator integ(3, rhs, SolverOptions{});
  const double y0[3] = {1.0, 0.5, -1.0};
  integ.reset(t0, y0);
  double y[3];
  integ.advance(t0 + u, y);  // its stages lie within [t0, t0 + u]
  EXPECT_THROW(integ.advance(t0 + 2 * u, y), MyRhsError);
  EXPECT_EQ(integ.time(), t0 + u);
  // A non-finite derivative in the interval: a solver error at its time, not a NaN state.
  Integrator nan_after(
      3,
      [t1 = t0 + u](double t, const double* y, double* yd) {
        linear_rhs(t, y, yd);
        if (t > t1) yd[1] = std::nan("");
      },
      SolverOptions{});
  nan_after.reset(t0, y0);
  nan_after.advance(t0 + u, y);
  try {
    nan_after.advance(t0 + 3 * u, y);
    ADD_FAILURE() << "no error";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
    EXPECT_GT(e.time(), t0 + u);
  }
  EXPECT_EQ(nan_after.time(), t0 + u);
  for (double v : y) EXPECT_TRUE(std::isfinite(v));
}

TEST(Integrator, BackwardsAndNonFiniteTimesAreRejected) {
  Integrator integ(3, linear_rhs, SolverOptions{});
  const double y0[3] = {1.0, 0.0, 1.0};
  double y[3];
  EXPECT_THROW(integ.advance(1.0, y), Error);  // before reset
  integ.reset(0.0, y0);
  integ.advance(1.0, y);
  EXPECT_TRUE(throws_invalid([&] { integ.advance(0.5, y); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { integ.advance(std::nan(""), y); }, "t"));
  const double bad[3] = {1.0, std::nan(""), 0.0};
  EXPECT_THROW(integ.reset(1.0, bad), InvalidArgument);
  EXPECT_TRUE(
      throws_invalid([&] { integ.reset(std::numeric_limits<double>::infinity(), y0); }, "t0"));
}

TEST(Integrator, TooMuchWorkIsSolverErrorWithFlagNameAndTime) {
  SolverOptions opt;
  opt.max_steps = 1;
  Integrator integ(3, linear_rhs, opt);
  const double y0[3] = {1.0, 0.0, 1.0};
  double y[3];
  integ.reset(0.0, y0);
  try {
    integ.advance(100.0, y);
    FAIL() << "expected SolverError";
  } catch (const SolverError& e) {
    EXPECT_EQ(e.flag_name(), "CV_TOO_MUCH_WORK");
    EXPECT_LT(e.flag(), 0);
    EXPECT_GT(e.time(), 0.0);  // one step was taken
    EXPECT_LT(e.time(), 100.0);
    EXPECT_TRUE(contains(e.what(), "CV_TOO_MUCH_WORK")) << e.what();
    EXPECT_TRUE(contains(e.what(), "t = ")) << e.what();
  }
}

TEST(Integrator, NonFiniteRightHandSideIsSolverError) {
  // Finite until t = 1, NaN afterwards: CVODE cannot continue past t = 1.
  Integrator integ(
      1, [](double t, const double* y, double* yd) { yd[0] = t < 1.0 ? -y[0] : std::nan(""); },
      SolverOptions{});
  const double y0[1] = {1.0};
  double y[1];
  integ.reset(0.0, y0);
  try {
    integ.advance(5.0, y);
    FAIL() << "expected SolverError";
  } catch (const SolverError& e) {
    EXPECT_FALSE(e.flag_name().empty());
    EXPECT_TRUE(contains(e.what(), e.flag_name())) << e.what();
    EXPECT_GE(e.time(), 0.0);
    EXPECT_LE(e.time(), 5.0);
  }
}

TEST(Integrator, ExceptionInRightHandSidePropagatesWithItsType) {
  Integrator integ(
      1,
      [](double t, const double* y, double* yd) {
        if (t > 2.0) throw MyRhsError("boom at t > 2");
        yd[0] = -y[0];
      },
      SolverOptions{});
  const double y0[1] = {1.0};
  double y[1];
  integ.reset(0.0, y0);
  integ.advance(1.0, y);
  EXPECT_NEAR(y[0], std::exp(-1.0), 1e-7);
  EXPECT_THROW(integ.advance(10.0, y), MyRhsError);
  EXPECT_EQ(integ.time(), 1.0);  // the last good output
  // It continues from there (CVODE itself had stepped past 2 s before the throw).
  integ.advance(1.5, y);
  EXPECT_NEAR(y[0], std::exp(-1.5), 1e-7);
  EXPECT_EQ(integ.stats().restarts, 1);
  // And it can be restarted explicitly.
  integ.reset(0.0, y0);
  integ.advance(1.5, y);
  EXPECT_NEAR(y[0], std::exp(-1.5), 1e-7);
}

TEST(Integrator, ContinuesFromTheLastOutputAfterASolverError) {
  SolverOptions opt;
  opt.max_steps = 50;
  Integrator integ(3, linear_rhs, opt);
  const double y0[3] = {1.0, 0.0, 1.0};
  double y[3];
  integ.reset(0.0, y0);
  integ.advance(0.5, y);
  EXPECT_THROW(integ.advance(1e4, y), SolverError);  // too much work
  EXPECT_EQ(integ.time(), 0.5);
  integ.advance(1.0, y);  // CVODE's internal time is far beyond 1 s by now
  EXPECT_NEAR(y[0], std::exp(-1.0), 1e-7);
}

TEST(Integrator, LibraryExceptionInRightHandSideKeepsItsType) {
  Integrator integ(
      1, [](double t, const double*, double*) { throw InfeasibleReference(t, "test"); },
      SolverOptions{});
  const double y0[1] = {1.0};
  double y[1];
  integ.reset(0.0, y0);
  EXPECT_THROW(integ.advance(1.0, y), InfeasibleReference);
}

namespace {
// A damped Van der Pol oscillator with a decaying third state: nonlinear, steps of varied
// size.
void van_der_pol_rhs(double, const double* y, double* yd) {
  yd[0] = y[1];
  yd[1] = 2.0 * (1.0 - y[0] * y[0]) * y[1] - y[0];
  yd[2] = -0.3 * y[2] + 0.1 * y[0];
}

// The (tout, stop_time) calls of a master that adds h to its time and ends at `stop` (a
// step landing within 1e-9 past it is clamped to it, as the FMUs do), then asks for `stop`
// itself: its last times lie within rounding below the stop time.
void append_accumulated_grid(std::vector<std::pair<double, double>>& calls, double t0, double h,
                             double stop) {
  double t = t0;
  while (t + h <= stop + 1e-9) {
    t = std::min(t + h, stop);
    calls.emplace_back(t, stop);
  }
  if (t < stop) calls.emplace_back(stop, stop);
}

// Integrator::advance over `calls` gives, bit for bit, what CVode() itself returns for the
// same calls (test_support::cvode_normal_outputs): the wrapper's own bookkeeping (stop
// times tracked and replaced, outputs copied) must not change a value; a shortcut that
// read outputs from the interpolant without CVode() would (SUNDIALS 6.6.1 and newer test
// the stop time first).
void expect_cvode_outputs(const Integrator::Rhs& rhs, const std::vector<double>& y0,
                          const std::vector<std::pair<double, double>>& calls, const char* what) {
  const SolverOptions options{};
  const int n = static_cast<int>(y0.size());
  const auto expected = test_support::cvode_normal_outputs(n, rhs, options, 0.0, y0, calls);
  Integrator integ(n, rhs, options);
  integ.reset(0.0, y0.data());
  std::vector<double> y(y0.size());
  int differing = 0;
  std::size_t compared = 0;
  for (std::size_t k = 0; k < calls.size(); ++k, ++compared) {
    if (expected[k].empty()) {
      // A stop time behind CVODE's own time, which CVODE refuses: the Integrator restarts
      // at its last output and goes on (tests/cpp/test_steppers.cpp), so the two part here.
      EXPECT_NO_THROW(integ.advance(calls[k].first, y.data(), calls[k].second)) << what;
      break;
    }
    integ.advance(calls[k].first, y.data(), calls[k].second);
    if (std::memcmp(y.data(), expected[k].data(), y.size() * sizeof(double)) != 0 &&
        differing++ == 0)
      ADD_FAILURE() << what << ": first difference at call " << k << ", t = " << std::hexfloat
                    << calls[k].first << ", stop " << calls[k].second << ": " << y[0]
                    << " vs CVode's " << expected[k][0];
  }
  EXPECT_EQ(differing, 0) << what;
  EXPECT_GT(compared, calls.size() / 4) << what;  // a good part of the calls compared
}
}  // namespace

TEST(Integrator, OutputsAreCVodesOwnBitForBitNearAndAcrossStopTimes) {
  const std::vector<double> y0 = {2.0, 0.0, 1.0};
  const double inf = Integrator::kNoStopTime;
  // Accumulated communication grids ending at a stop time: CVODE's last step may end on
  // the stop time before the output reaches it (SUNDIALS 6.6.1 and newer then answer an
  // output within rounding of the stop time with the state at the stop time).
  for (double h : {0.1, 0.01, 0.3}) {
    std::vector<std::pair<double, double>> calls;
    for (int k = 1; k <= 20; ++k) {
      const double start = calls.empty() ? 0.0 : calls.back().first;
      append_accumulated_grid(calls, start, h, start + 0.5 * k);
    }
    expect_cvode_outputs(van_der_pol_rhs, y0, calls, "accumulated grids");
  }
  // Stop times set and moved on while the outputs lie inside CVODE's last step (a stop
  // time set since the last CVode() call shortens the next step there).
  std::vector<std::pair<double, double>> calls = {{1.0, inf}};
  for (int i = 0; i < 60; ++i) {
    const double t = calls.back().first;
    calls.emplace_back(t + 0.001, t + 0.3);
    calls.emplace_back(t + 0.002, t + 0.3);
    calls.emplace_back(t + 0.5, t + 5.0);
    calls.emplace_back(t + 0.6, inf);
  }
  expect_cvode_outputs(van_der_pol_rhs, y0, calls, "moving stop times");
  expect_cvode_outputs(linear_rhs, {1.0, 0.0, 1.0}, calls, "moving stop times, linear");
  // Outputs one rounding unit apart, the same stop time twice, a stop at the output.
  calls.assign(1, {1.0, inf});
  double t = 1.0;
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 400; ++i) {
    const double r = unit(gen);
    const double next = r < 0.2 ? std::nextafter(t, inf) : t + 0.4 * unit(gen);
    calls.emplace_back(next, r < 0.5 ? inf : next + (r < 0.7 ? 0.0 : 2.0));
    t = next;
  }
  expect_cvode_outputs(van_der_pol_rhs, y0, calls, "random outputs");
}

TEST(SolverOptions, ParseMethod) {
  EXPECT_EQ(parse_method("adams"), Method::Adams);
  EXPECT_EQ(parse_method("bdf"), Method::BDF);
  EXPECT_EQ(to_string(Method::Adams), "adams");
  EXPECT_EQ(to_string(Method::BDF), "bdf");
  EXPECT_TRUE(throws_invalid([] { parse_method("rk45"); }, "method"));
}
