// Paths and path kinematics (path.hpp, docs/theory.md#paths): closed forms, derivative
// tables and PathKinematics against finite differences, directions of travel.
#include "test_helpers.hpp"

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

struct NamedPath {
  std::string name;
  PathPtr path;
  double time_scale;  // 1 / (fastest angular frequency in the path) [s]
};

std::vector<NamedPath> built_in_paths() {
  return {
      {"Circle()", std::make_shared<Circle>(), 1 / 0.01},
      {"Circle(5, -0.2, (1, 2), 0.7)",
       std::make_shared<Circle>(5.0, -0.2, Eigen::Vector2d(1, 2), 0.7), 1 / 0.2},
      {"FigureEight()", std::make_shared<FigureEight>(), 1 / 0.02},
      {"FigureEight(3, -0.1, (-1, 4), 0.3)",
       std::make_shared<FigureEight>(3.0, -0.1, Eigen::Vector2d(-1, 4), 0.3), 1 / 0.2},
      {"StraightLine((1, 2), 0.4, 0.3)",
       std::make_shared<StraightLine>(Eigen::Vector2d(1, 2), 0.4, 0.3), 1.0},
      // A user path with varying speed and curvature: a decelerating spiral
      // x = (10 + t) sin(0.05 t), y = (10 + t) cos(0.05 t) (speed ~ 0.5 .. 1.5 m/s).
      {"FunctionPath(spiral)",
       std::make_shared<FunctionPath>(
           [](double t) {
             const double w = 0.05, s = std::sin(w * t), c = std::cos(w * t), R = 10 + t;
             PathDerivatives d;
             d << R * s, s + R * w * c, 2 * w * c - R * w * w * s,
                 -3 * w * w * s - R * w * w * w * c,  //
                 R * c, c - R * w * s, -2 * w * s - R * w * w * c,
                 -3 * w * w * c + R * w * w * w * s;
             return d;
           },
           "spiral"),
       1 / 0.05},
  };
}

}  // namespace

TEST(Path, CircleClosedForm) {
  const Circle c;  // R = 10, rate 0.01, center 0, phase 0: the paper's eq. 23
  EXPECT_EQ(c.radius(), 10.0);
  EXPECT_EQ(c.rate(), 0.01);
  EXPECT_EQ(c.phase(), 0.0);
  EXPECT_EQ(c.center(), Eigen::Vector2d::Zero());
  const PathDerivatives d0 = c.evaluate(0.0);
  PathDerivatives e;
  e << 0, 0.1, 0, -1e-5, 10, 0, -1e-3, 0;
  EXPECT_LT((d0 - e).cwiseAbs().maxCoeff(), 1e-17);
  // A quarter turn later (theta = pi/2): at (10, 0) heading -y (clockwise).
  const PathDerivatives d1 = c.evaluate(M_PI / 2 / 0.01);
  EXPECT_NEAR(d1(0, 0), 10.0, 1e-13);
  EXPECT_NEAR(d1(1, 0), 0.0, 1e-13);
  EXPECT_NEAR(d1(0, 1), 0.0, 1e-15);
  EXPECT_NEAR(d1(1, 1), -0.1, 1e-15);
  EXPECT_TRUE(contains(c.repr(), "Circle(")) << c.repr();
}

TEST(Path, FigureEightAndStraightLineClosedForm) {
  const FigureEight f;  // A = 20, rate 0.01
  EXPECT_EQ(f.amplitude(), 20.0);
  const double th = 1.3, t = th / 0.01;
  const PathDerivatives d = f.evaluate(t);
  EXPECT_NEAR(d(0, 0), 20 * std::sin(th), 1e-13);
  EXPECT_NEAR(d(1, 0), 20 * std::sin(th) * std::cos(th), 1e-13);
  EXPECT_TRUE(contains(f.repr(), "FigureEight(")) << f.repr();

  const StraightLine s(Eigen::Vector2d(1, 2), 0.4, 0.3);
  const PathDerivatives ds = s.evaluate(10.0);
  EXPECT_NEAR(ds(0, 0), 1 + 3 * std::cos(0.4), 1e-14);
  EXPECT_NEAR(ds(1, 0), 2 + 3 * std::sin(0.4), 1e-14);
  EXPECT_NEAR(ds(0, 1), 0.3 * std::cos(0.4), 1e-16);
  EXPECT_NEAR(ds(1, 1), 0.3 * std::sin(0.4), 1e-16);
  EXPECT_EQ(ds.rightCols<2>(), (Eigen::Matrix<double, 2, 2>::Zero()));
  EXPECT_EQ(StraightLine().speed(), 0.2);
  EXPECT_TRUE(contains(s.repr(), "StraightLine(")) << s.repr();
}

TEST(Path, DerivativeTablesMatchFiniteDifferences) {
  // Column k+1 against the fourth-order central difference of column k, step
  // h = 0.01 T (T = 1 / fastest angular frequency). Truncation: for a sinusoid of
  // frequency W the stencil's relative error is (h W)^4 / 30 <= 1e-8 / 30; roundoff:
  // 1.5 eps |f| / h relative to |f'| ~ |f| / T is ~ 1.5 eps / 0.01 ~ 3e-14 (times the
  // ratio of offset to amplitude). A relative bound of 1e-8 of the column's scale
  // therefore has margin on both sides, and any wrong factor or sign is O(1).
  for (const auto& np : built_in_paths()) {
    const double h = 0.01 * np.time_scale;
    for (double t : {0.0, 3.7, 41.0, 123.4, 250.0}) {
      auto entry = [&](int row, int col) {
        return [&, row, col](double tt) { return np.path->evaluate(tt)(row, col); };
      };
      const PathDerivatives d = np.path->evaluate(t);
      for (int row = 0; row < 2; ++row)
        for (int col = 0; col < 3; ++col) {
          // scale of column col+1: |f^(k+1)| ~ amplitude / T^(k+1); use the table's norm.
          double scale = 0;
          for (double ts : {t, t + 0.25 * np.time_scale, t + 0.5 * np.time_scale})
            scale = std::max(scale, np.path->evaluate(ts).col(col + 1).cwiseAbs().maxCoeff());
          const double fd = fd4(entry(row, col), t, h);
          EXPECT_NEAR(fd, d(row, col + 1), 1e-8 * scale + 1e-15)
              << np.name << " t=" << t << " row=" << row << " col=" << col + 1;
        }
    }
  }
}

TEST(PathKinematics, KnownValues) {
  const PathKinematics kc = PathKinematics::from(Circle().evaluate(12.0), 12.0);
  EXPECT_NEAR(kc.v_P, 0.1, 1e-16);
  EXPECT_NEAR(kc.omega, -0.01, 1e-17);  // clockwise for rate > 0
  EXPECT_NEAR(kc.v_P_dot, 0.0, 1e-17);
  EXPECT_NEAR(kc.v_P_ddot, 0.0, 1e-17);
  EXPECT_NEAR(kc.omega_dot, 0.0, 1e-17);

  // Negative rate reverses the direction: counter-clockwise, omega > 0.
  const Circle ccw(10.0, -0.01);
  const PathKinematics kw = PathKinematics::from(ccw.evaluate(5.0), 5.0);
  EXPECT_NEAR(kw.v_P, 0.1, 1e-16);
  EXPECT_NEAR(kw.omega, 0.01, 1e-17);
  const PathDerivatives d0 = ccw.evaluate(0.0);
  EXPECT_NEAR(d0(0, 1), -0.1, 1e-16);  // starts at (0, 10) heading -x

  // Figure-eight at theta = 0: omega = 0 (curvature sign change), v_P = sqrt(2) A w,
  // and omega = -A^2 w^3 sin(th) (2 cos^2 th + 1) / v_P^2 elsewhere.
  const FigureEight f;
  const PathKinematics k0 = PathKinematics::from(f.evaluate(0.0), 0.0);
  EXPECT_NEAR(k0.omega, 0.0, 1e-18);
  EXPECT_NEAR(k0.v_P, std::sqrt(2.0) * 0.2, 1e-15);
  const double th = 0.8;
  const PathKinematics k1 = PathKinematics::from(f.evaluate(th / 0.01), th / 0.01);
  const double v2 = 0.04 * (std::pow(std::cos(th), 2) + std::pow(std::cos(2 * th), 2));
  EXPECT_NEAR(k1.v_P, std::sqrt(v2), 1e-15);
  EXPECT_NEAR(k1.omega, -400 * 1e-6 * std::sin(th) * (2 * std::pow(std::cos(th), 2) + 1) / v2,
              1e-15);

  const PathKinematics ks = PathKinematics::from(StraightLine().evaluate(3.0), 3.0);
  EXPECT_NEAR(ks.v_P, 0.2, 1e-16);
  EXPECT_EQ(ks.omega, 0.0);
}

TEST(PathKinematics, DerivativesMatchFiniteDifferences) {
  // v_P_dot, v_P_ddot, omega_dot against the fourth-order difference of v_P, v_P_dot,
  // omega (built from the analytic tables). The kinematic signals are rational functions
  // of the sinusoids: on the small, fast figure-eight (A = 3) omega has strong harmonics
  // (curvature peaks at the lobes), so the step is h = 0.002 T: truncation h^4/30 f^(5)
  // with harmonics up to ~5 W gives (0.01)^4/30 ~ 3e-10 relative, roundoff
  // 1.5 eps |f| / h ~ 1.5e-13 relative; the bound is 1e-7 of each signal's scale over
  // the path (v_P / T^k, |omega| / T): wide against both, tight against any wrong term.
  for (const auto& np : built_in_paths()) {
    const double T = np.time_scale, h = 0.002 * T;
    auto kin = [&](double t) { return PathKinematics::from(np.path->evaluate(t), t); };
    double vscale = 0, wscale = 0;
    for (int i = 0; i <= 400; ++i) {  // covers every test time below
      const PathKinematics k = kin(i * std::max(0.05 * T, 1.0));
      vscale = std::max(vscale, k.v_P);
      wscale = std::max(wscale, std::abs(k.omega));
    }
    for (double t : {1.0, 17.0, 60.0, 150.5, 333.0}) {
      const PathKinematics k = kin(t);
      const double d_v = fd4([&](double s) { return kin(s).v_P; }, t, h);
      const double d_vd = fd4([&](double s) { return kin(s).v_P_dot; }, t, h);
      const double d_w = fd4([&](double s) { return kin(s).omega; }, t, h);
      EXPECT_NEAR(d_v, k.v_P_dot, 1e-7 * vscale / T + 1e-16) << np.name << " t=" << t;
      EXPECT_NEAR(d_vd, k.v_P_ddot, 1e-7 * vscale / (T * T) + 1e-16) << np.name << " t=" << t;
      EXPECT_NEAR(d_w, k.omega_dot, 1e-7 * wscale / T + 1e-16) << np.name << " t=" << t;
    }
  }
}

TEST(PathKinematics, SpiralHasVaryingSpeedAndCurvature) {
  // Guard that the finite-difference test above sees non-trivial derivatives.
  const auto paths = built_in_paths();
  const PathPtr spiral = paths.back().path;
  const PathKinematics k = PathKinematics::from(spiral->evaluate(20.0), 20.0);
  EXPECT_GT(std::abs(k.v_P_dot), 1e-3);
  EXPECT_GT(std::abs(k.v_P_ddot), 1e-6);
  EXPECT_GT(std::abs(k.omega_dot), 1e-6);
  const PathKinematics f = PathKinematics::from(FigureEight().evaluate(40.0), 40.0);
  EXPECT_GT(std::abs(f.v_P_dot), 1e-4);
  EXPECT_GT(std::abs(f.omega_dot), 1e-5);
}

TEST(PathKinematics, ZeroSpeedIsInfeasibleWithTheTime) {
  PathDerivatives d = PathDerivatives::Zero();
  d(0, 0) = 3.0;
  try {
    PathKinematics::from(d, 42.5);
    FAIL() << "expected InfeasibleReference";
  } catch (const InfeasibleReference& e) {
    EXPECT_EQ(e.time(), 42.5);
    EXPECT_TRUE(contains(e.what(), "42.5")) << e.what();
  }
}

TEST(FunctionPath, ReturnsTheFunctionsTableAndChecksIt) {
  const FunctionPath p(
      [](double t) {
        PathDerivatives d = PathDerivatives::Zero();
        d(0, 0) = t;
        d(0, 1) = 1.0;
        return d;
      },
      "unit line");
  EXPECT_EQ(p.evaluate(2.5)(0, 0), 2.5);
  EXPECT_EQ(p.repr(), "unit line");
  const FunctionPath bad(
      [](double t) {
        PathDerivatives d = PathDerivatives::Zero();
        d(0, 1) = 1.0;
        if (t > 1.0) d(1, 2) = std::nan("");
        return d;
      },
      "badpath");
  EXPECT_NO_THROW(bad.evaluate(0.5));
  EXPECT_THROW(bad.evaluate(2.0), InvalidArgument);
}
