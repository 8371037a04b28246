// Waypoint paths and closest points (path.hpp, docs/theory.md#paths): the spline through
// the waypoints at constant speed (interpolation, arc length, derivatives, continuity,
// end conditions, periodicity, curvature, bad input), and closest_point on every built-in
// path against a brute-force search that uses evaluate() only.
#include "test_helpers.hpp"

#include <random>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

using Waypoints = WaypointPath::Waypoints;

Waypoints rows(std::initializer_list<std::pair<double, double>> pts) {
  Waypoints w(Eigen::Index(pts.size()), 2);
  Eigen::Index i = 0;
  for (const auto& p : pts) {
    w(i, 0) = p.first;
    w(i, 1) = p.second;
    ++i;
  }
  return w;
}

/// A lawnmower survey: `legs` legs of length 40 m along x, 10 m apart.
Waypoints lawnmower(int legs) {
  Waypoints w(2 * legs, 2);
  for (int k = 0; k < legs; ++k) {
    const double y = 10.0 * k, a = k % 2 ? 40.0 : 0.0, b = k % 2 ? 0.0 : 40.0;
    w.row(2 * k) << a, y;
    w.row(2 * k + 1) << b, y;
  }
  return w;
}

/// An irregular closed loop (spacings from 3 m to 17 m, turns of both signs).
Waypoints loop() { return rows({{0, 0}, {12, -3}, {20, 4}, {17, 12}, {9, 9}, {4, 14}, {-3, 8}}); }

struct NamedWaypointPath {
  std::string name;
  std::shared_ptr<const WaypointPath> path;
};

std::vector<NamedWaypointPath> waypoint_paths() {
  return {
      {"lawnmower(6), degree 5", std::make_shared<WaypointPath>(lawnmower(6), 0.2)},
      {"lawnmower(6), degree 7", std::make_shared<WaypointPath>(lawnmower(6), 0.2, false, 7)},
      {"loop, closed, degree 5", std::make_shared<WaypointPath>(loop(), 0.5, true)},
      {"loop, closed, degree 7", std::make_shared<WaypointPath>(loop(), 0.5, true, 7)},
      {"uneven open",
       std::make_shared<WaypointPath>(rows({{0, 0}, {1, 0.5}, {30, 2}, {31, 6}, {10, 20}}), 1.5)},
  };
}

/// Time scale of a waypoint path: the time to travel one minimum radius of curvature.
double time_scale(const WaypointPath& p) { return 1.0 / (p.max_curvature() * p.speed()); }

/// Largest |entry| of column `col` of the derivative table over the path (dense samples).
double column_scale(const Path& p, double t0, double t1, int col) {
  double m = 0;
  for (int i = 0; i <= 2000; ++i)
    m = std::max(
        m, p.evaluate(i == 2000 ? t1 : t0 + (t1 - t0) * i / 2000).col(col).cwiseAbs().maxCoeff());
  return m;
}

std::vector<double> knot_times(const WaypointPath& p) {
  std::vector<double> t;
  for (double s : p.waypoint_arc_lengths()) t.push_back(s / p.speed());
  return t;
}

bool near_a_knot(const WaypointPath& p, double t, double margin) {
  for (double tk : knot_times(p))
    if (std::abs(t - tk) < margin || std::abs(t - tk - p.duration()) < margin) return true;
  return false;
}

}  // namespace

// ------------------------------------------------------------------ WaypointPath

TEST(WaypointPath, PassesThroughEveryWaypointAtItsArcLength) {
  for (const auto& np : waypoint_paths()) {
    const WaypointPath& p = *np.path;
    const auto& s = p.waypoint_arc_lengths();
    ASSERT_EQ(Eigen::Index(s.size()), p.waypoints().rows()) << np.name;
    EXPECT_EQ(s[0], 0.0);
    // chord <= arc between consecutive waypoints (a straight chord is shortest)
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Eigen::Vector2d a = p.waypoints().row(Eigen::Index(i)).transpose();
      const Eigen::Vector2d x = p.evaluate(s[i] / p.speed()).col(0);
      EXPECT_LT((x - a).norm(), 1e-9) << np.name << " waypoint " << i;
      const double next_s = i + 1 < s.size() ? s[i + 1] : p.length();
      const Eigen::Index next = Eigen::Index((i + 1) % s.size());
      if (i + 1 < s.size() || p.closed()) {
        EXPECT_GE(next_s - s[i],
                  (p.waypoints().row(next) - p.waypoints().row(Eigen::Index(i))).norm())
            << np.name;
      }
    }
    EXPECT_NEAR(p.duration(), p.length() / p.speed(), 1e-12 * p.duration());
  }
}

TEST(WaypointPath, SpeedIsExactAndPositionsAdvanceByArcLength) {
  // |x'| = speed by construction of the table; independently, the positions alone: the
  // chord between t - h and t + h of a curve travelled at speed v is
  //   2 v h (1 - kappa^2 (v h)^2 / 6 + O((v h)^3 kappa kappa')),
  // with v h = 2e-4 m the correction is <= 7e-9 kappa^2 and the remainder ~1e-11; the
  // rounding of positions (~1e-14 m) over 4e-4 m is ~3e-11. A relative bound of 1e-9 after
  // the correction checks the arc-length parameterization far below any quadrature or
  // Newton error that would matter (an error of theta(s) shows as a speed error).
  std::mt19937 rng(7);
  for (const auto& np : waypoint_paths()) {
    const WaypointPath& p = *np.path;
    std::uniform_real_distribution<double> T(1e-3, p.duration() - 1e-3);
    const double h = 2e-4 / p.speed();
    for (int i = 0; i < 200; ++i) {
      const double t = T(rng);
      const PathDerivatives d = p.evaluate(t);
      EXPECT_NEAR(d.col(1).norm(), p.speed(), 1e-10 * p.speed()) << np.name << " t=" << t;
      const double chord = (p.evaluate(t + h).col(0) - p.evaluate(t - h).col(0)).norm();
      const double kappa = p.curvature(p.speed() * t), vh = p.speed() * h;
      EXPECT_NEAR(chord / (2 * vh), 1 - kappa * kappa * vh * vh / 6, 1e-9) << np.name << " t=" << t;
    }
  }
}

TEST(WaypointPath, DerivativeTablesMatchFiniteDifferences) {
  // Fourth-order central differences with h = 0.004 T (T: time per minimum radius of
  // curvature). Near the lawnmower's corners the derivatives change on ~0.3 T (measured:
  // the second-order stencil's error is 1.6e-6 of the column's scale at h = 1e-3 T), so
  // the truncation (h / 0.3 T)^4 / 30 is ~1e-9 of the column's scale; rounding
  // 1.5 eps |f| / h is ~1e-12. Within 2h of a knot the path is only C^4 (degree 5), so the
  // stencil's remainder is not small there: those times are left to the continuity test.
  std::mt19937 rng(11);
  for (const auto& np : waypoint_paths()) {
    const WaypointPath& p = *np.path;
    const double T = time_scale(p), h = 0.004 * T;
    std::uniform_real_distribution<double> U(3 * h, p.duration() - 3 * h);
    double scale[4];
    for (int col = 0; col < 4; ++col) scale[col] = column_scale(p, 0, p.duration(), col);
    int checked = 0;
    while (checked < 60) {
      const double t = U(rng);
      if (near_a_knot(p, t, 2.5 * h)) continue;
      ++checked;
      const PathDerivatives d = p.evaluate(t);
      for (int row = 0; row < 2; ++row)
        for (int col = 0; col < 3; ++col) {
          const double fd = fd4([&](double tt) { return p.evaluate(tt)(row, col); }, t, h);
          EXPECT_NEAR(fd, d(row, col + 1), 1e-7 * scale[col + 1])
              << np.name << " t=" << t << " row=" << row << " col=" << col + 1;
        }
    }
  }
}

TEST(WaypointPath, ContinuousUpToThirdOrderAcrossTheKnots) {
  // At each knot time t_k the table at t_k -/+ eps (eps = 1e-6 T) differs by about
  // 2 eps |next column| ~ 2e-6 of the column's scale for a C^3 path; a jump of any of the
  // first three derivatives would be of the order of the column's scale. The bound 1e-4
  // separates both by far. Closed paths: t_k = 0 is checked from both sides (-eps, eps).
  for (const auto& np : waypoint_paths()) {
    const WaypointPath& p = *np.path;
    const double eps = 1e-6 * time_scale(p);
    double scale[4];
    for (int col = 0; col < 4; ++col) scale[col] = column_scale(p, 0, p.duration(), col);
    const std::vector<double> tk = knot_times(p);
    for (std::size_t k = p.closed() ? 0 : 1; k < tk.size() - (p.closed() ? 0 : 1); ++k) {
      const PathDerivatives a = p.evaluate(tk[k] - eps), b = p.evaluate(tk[k] + eps);
      for (int col = 0; col < 4; ++col)
        EXPECT_LT((a.col(col) - b.col(col)).cwiseAbs().maxCoeff(), 1e-4 * scale[col])
            << np.name << " knot " << k << " col " << col;
    }
    EXPECT_GT(scale[3], 0.0) << np.name;  // the third derivative is not trivially zero
  }
}

TEST(WaypointPath, OpenEndsFollowTheEndChordsWithZeroHigherDerivatives) {
  for (int degree : {5, 7}) {
    const WaypointPath p(rows({{0, 0}, {3, 4}, {10, 4}, {12, -2}}), 0.3, false, degree);
    const PathDerivatives a = p.evaluate(0.0), b = p.evaluate(p.duration());
    EXPECT_LT((a.col(0) - Eigen::Vector2d(0, 0)).norm(), 1e-12);
    EXPECT_LT((b.col(0) - Eigen::Vector2d(12, -2)).norm(), 1e-9);
    EXPECT_LT((a.col(1) - 0.3 * Eigen::Vector2d(0.6, 0.8)).norm(), 1e-14);
    const Eigen::Vector2d end_dir = Eigen::Vector2d(2, -6).normalized();
    EXPECT_LT((b.col(1) - 0.3 * end_dir).norm(), 1e-12);
    // second derivative zero (and, for degree 7, the third): the path starts straight
    EXPECT_LT(a.col(2).norm(), 1e-14) << degree;
    EXPECT_LT(b.col(2).norm(), 1e-12) << degree;
    const double x3 = column_scale(p, 0, p.duration(), 3);
    if (degree == 7) {
      EXPECT_LT(a.col(3).norm(), 1e-10 * x3);
      EXPECT_LT(b.col(3).norm(), 1e-8 * x3);
    } else {
      EXPECT_GT(a.col(3).norm(), 1e-3 * x3);  // degree 5 leaves the third free
    }
    EXPECT_NEAR(p.curvature(0.0), 0.0, 1e-12);
  }
}

TEST(WaypointPath, CollinearPointsGiveAStraightLine) {
  // The linear interpolant satisfies every condition of the spline, which is unique.
  const WaypointPath p(rows({{1, 2}, {2, 2}, {5, 2}, {5.5, 2}}), 0.25);
  EXPECT_NEAR(p.length(), 4.5, 1e-12);
  EXPECT_LT(p.max_curvature(), 1e-12);
  for (double t : {0.0, 3.0, 11.1, 17.9}) {
    const PathDerivatives d = p.evaluate(t);
    EXPECT_NEAR(d(0, 0), 1 + 0.25 * t, 1e-12);
    EXPECT_NEAR(d(1, 0), 2.0, 1e-12);
    EXPECT_NEAR(d(0, 1), 0.25, 1e-13);
    EXPECT_LT(d.rightCols<2>().cwiseAbs().maxCoeff(), 1e-12);
  }
  const WaypointPath two(rows({{0, 0}, {3, 4}}), 1.0);
  EXPECT_NEAR(two.length(), 5.0, 1e-13);
  EXPECT_NEAR(two.evaluate(2.5)(1, 0), 2.0, 1e-13);
}

TEST(WaypointPath, ClosedPathsArePeriodicInTime) {
  for (const auto& np : waypoint_paths()) {
    const WaypointPath& p = *np.path;
    if (!p.closed()) continue;
    double scale[4];
    for (int col = 0; col < 4; ++col) scale[col] = column_scale(p, 0, p.duration(), col);
    for (double t : {0.0, 1.7, 0.4 * p.duration(), p.duration() - 0.1}) {
      const PathDerivatives a = p.evaluate(t);
      for (double shift : {p.duration(), -p.duration(), 3 * p.duration()}) {
        const PathDerivatives b = p.evaluate(t + shift);
        for (int col = 0; col < 4; ++col)
          EXPECT_LT((a.col(col) - b.col(col)).cwiseAbs().maxCoeff(), 1e-9 * scale[col])
              << np.name << " t=" << t << " shift=" << shift << " col " << col;
      }
    }
  }
  // a repeated last point closes the same loop
  Waypoints repeated(loop().rows() + 1, 2);
  repeated << loop(), loop().row(0);
  const WaypointPath a(loop(), 0.5, true), b(repeated, 0.5, true);
  EXPECT_EQ(a.length(), b.length());
  EXPECT_EQ(a.evaluate(12.3), b.evaluate(12.3));
  EXPECT_EQ(b.waypoints().rows(), loop().rows() + 1);  // kept as given
}

TEST(WaypointPath, CurvatureMatchesTheKinematicsAndItsMaximum) {
  for (const auto& np : waypoint_paths()) {
    const WaypointPath& p = *np.path;
    double sampled = 0;
    for (int i = 0; i <= 20000; ++i) {
      const double s = p.length() * i / 20000;
      sampled = std::max(sampled, std::abs(p.curvature(s)));
    }
    EXPECT_GE(p.max_curvature(), sampled * (1 - 1e-12)) << np.name;
    EXPECT_LE(p.max_curvature(), sampled * (1 + 1e-4)) << np.name;
    for (double f : {0.13, 0.5, 0.77}) {
      const double t = f * p.duration();
      const PathKinematics k = PathKinematics::from(p.evaluate(t), t);
      // omega = kappa v_P, positive turning left
      EXPECT_NEAR(p.curvature(p.speed() * t), k.omega / k.v_P, 1e-9 * p.max_curvature()) << np.name;
    }
  }
  // the loop's points go counter-clockwise overall: mean curvature > 0
  const WaypointPath ccw(loop(), 0.5, true);
  double total = 0;
  for (int i = 0; i < 1000; ++i) total += ccw.curvature(ccw.length() * i / 1000);
  EXPECT_NEAR(total / 1000 * ccw.length(), 2 * M_PI, 1e-3);  // the turning number is one
}

TEST(WaypointPath, OpenPathsRefuseTimesOutsideTheirDuration) {
  const WaypointPath p(lawnmower(2), 0.2);
  EXPECT_NO_THROW(p.evaluate(p.duration()));
  EXPECT_TRUE(throws_invalid([&] { p.evaluate(p.duration() * (1 + 1e-9)); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { p.evaluate(-1e-3); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { p.curvature(p.length() + 1.0); }, "s"));
  const WaypointPath c(loop(), 0.5, true);
  EXPECT_NO_THROW(c.evaluate(-5.0));
}

TEST(WaypointPath, BadInputNamesTheArgument) {
  const Waypoints ok = rows({{0, 0}, {1, 0}, {1, 1}});
  EXPECT_TRUE(throws_invalid([] { WaypointPath(rows({{0, 0}}), 0.2); }, "waypoints"));
  EXPECT_TRUE(throws_invalid([] { WaypointPath(Waypoints(0, 2), 0.2); }, "waypoints"));
  EXPECT_TRUE(throws_invalid([] { WaypointPath(rows({{0, 0}, {1, 0}}), 0.2, true); }, "waypoints"));
  EXPECT_TRUE(throws_invalid([] { WaypointPath(rows({{0, 0}, {1, 0}, {0, 0}}), 0.2, true); },
                             "waypoints"));  // two distinct points do not make a loop
  EXPECT_TRUE(throws_invalid([] { WaypointPath(rows({{0, 0}, {1, 0}, {1, 0}, {2, 3}}), 0.2); },
                             "waypoints"));
  EXPECT_TRUE(throws_invalid([] { WaypointPath(rows({{0, 0}, {std::nan(""), 0}, {2, 3}}), 0.2); },
                             "waypoints"));
  EXPECT_TRUE(
      throws_invalid([] { WaypointPath(rows({{0, 0}, {HUGE_VAL, 0}}), 0.2); }, "waypoints"));
  for (double speed : {0.0, -0.2, std::nan(""), HUGE_VAL})
    EXPECT_TRUE(throws_invalid([&] { WaypointPath(ok, speed); }, "speed")) << speed;
  for (int degree : {3, 4, 6, -5, 17})
    EXPECT_TRUE(throws_invalid([&] { WaypointPath(ok, 0.2, false, degree); }, "degree")) << degree;
  EXPECT_NO_THROW(WaypointPath(ok, 0.2, false, 15));
  EXPECT_TRUE(throws_invalid([&] { WaypointPath(ok, 0.2).closest_point(std::nan(""), 0); }, "x"));
  EXPECT_TRUE(
      throws_invalid([&] { WaypointPath(ok, 0.2).closest_point(0, 0, HUGE_VAL); }, "s_guess"));
}

TEST(WaypointPath, ASplineDoublingBackOnALineIsACusp) {
  // Collinear waypoints that reverse: the parameter speed passes through zero between the
  // curvature samples, so the path has no tangent there (not max_curvature 0).
  EXPECT_TRUE(throws_invalid([] { WaypointPath(rows({{0, 0}, {1, 0}, {0, 0}, {1, 0}}), 1.0); },
                             "waypoints"));
  EXPECT_TRUE(throws_invalid([] { WaypointPath(rows({{0, 0}, {2, 0}, {1, 0}, {3, 0}}), 1.0); },
                             "waypoints"));
}

TEST(WaypointPath, SteppersStopAtTheEndOfAnOpenPath) {
  // CVODE steps ahead of the requested time; without a stop time the steppers evaluated
  // the path past its last waypoint and could not reach its end.
  const auto path = std::make_shared<WaypointPath>(rows({{0, 0}, {20, 0}, {20, 10}}), 0.3);
  const auto los = std::make_shared<LOSController>(VehicleParams::paper(), path);
  ClosedLoopStepper st(VehicleParams::paper(), path, los);
  st.advance_to(path->duration());
  EXPECT_EQ(st.time(), path->duration());
  EXPECT_TRUE(throws_invalid([&] { st.advance_to(path->duration() + 1.0); }, "t"));
  EXPECT_EQ(st.time(), path->duration());
  EXPECT_TRUE(throws_invalid(
      [&] { simulate(VehicleParams::paper(), path, los, path->duration() + 1.0, 1.0); }, "t_end"));
  TrackerStepper tracker(path, los);
  State measured = State::Zero();
  measured[3] = 0.3;
  tracker.set_measured_state(measured);
  tracker.advance_to(path->duration());
  EXPECT_EQ(tracker.time(), path->duration());
}

TEST(WaypointPath, Repr) {
  const WaypointPath p(rows({{0, 0}, {1.5, 0}, {1, 1}}), 0.2, true, 7);
  EXPECT_EQ(p.repr(),
            "WaypointPath(waypoints=[(0, 0), (1.5, 0), (1, 1)], speed=0.20000000000000001, "
            "closed=True, degree=7)");
}

// ------------------------------------------------------------------ closest_point

namespace {

struct ClosestCase {
  std::string name;
  PathPtr path;
  double t0, t1;      // the brute-force window (one period, or the open path, or a window)
  double period;      // [s], 0 if none
  double min_radius;  // smallest radius of curvature [m] (lines: a length scale)
};

std::vector<ClosestCase> closest_cases() {
  const auto lm = std::make_shared<WaypointPath>(lawnmower(6), 0.2);
  const auto lp = std::make_shared<WaypointPath>(loop(), 0.5, true);
  const auto lp7 = std::make_shared<WaypointPath>(loop(), 0.5, true, 7);
  const double T = 2 * M_PI;
  return {
      {"Circle()", std::make_shared<Circle>(), 0, T / 0.01, T / 0.01, 10},
      {"Circle(5, -0.2, (1, 2), 0.7)",
       std::make_shared<Circle>(5.0, -0.2, Eigen::Vector2d(1, 2), 0.7), 0, T / 0.2, T / 0.2, 5},
      // min radius of curvature of the figure eight: 0.5 A at theta = pi/2 (measured below)
      {"FigureEight()", std::make_shared<FigureEight>(), 0, T / 0.01, T / 0.01, 10},
      {"FigureEight(3, -0.1, (-1, 4), 0.3)",
       std::make_shared<FigureEight>(3.0, -0.1, Eigen::Vector2d(-1, 4), 0.3), 0, T / 0.1, T / 0.1,
       1.5},
      {"StraightLine((1, 2), 0.4, 0.3)",
       std::make_shared<StraightLine>(Eigen::Vector2d(1, 2), 0.4, 0.3), -500, 500, 0, 5},
      {"WaypointPath(lawnmower)", lm, 0, lm->duration(), 0, 1 / lm->max_curvature()},
      {"WaypointPath(loop, closed)", lp, 0, lp->duration(), lp->duration(),
       1 / lp->max_curvature()},
      {"WaypointPath(loop, closed, degree 7)", lp7, 0, lp7->duration(), lp7->duration(),
       1 / lp7->max_curvature()},
  };
}

Eigen::Vector2d position(const Path& p, double t) { return p.evaluate(t).col(0); }

/// The brute-force closest time: dense samples of evaluate() over [t0, t1], the best
/// refined by golden-section search on its two neighbouring intervals.
double brute_force_closest(const Path& p, const Eigen::Vector2d& q, double t0, double t1) {
  const int n = 20000;
  int best = 0;
  double dbest = HUGE_VAL;
  for (int i = 0; i <= n; ++i) {
    const double d = (position(p, t0 + (t1 - t0) * i / n) - q).squaredNorm();
    if (d < dbest) {
      dbest = d;
      best = i;
    }
  }
  double a = t0 + (t1 - t0) * std::max(best - 1, 0) / n,
         b = t0 + (t1 - t0) * std::min(best + 1, n) / n;
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  for (int it = 0; it < 200 && b - a > 1e-13 * (t1 - t0); ++it) {
    const double x1 = b - g * (b - a), x2 = a + g * (b - a);
    if ((position(p, x1) - q).squaredNorm() < (position(p, x2) - q).squaredNorm())
      b = x2;
    else
      a = x1;
  }
  return 0.5 * (a + b);
}

/// Arc length from t = 0 to t by composite Simpson on |x'(t)| (4000 intervals; exact for
/// the constant-speed paths, ~1e-13 relative for the figure eight's smooth speed).
double arc_length(const Path& p, double t) {
  const int n = 4000;
  const double h = t / n;
  double sum = 0;
  for (int i = 0; i <= n; ++i) {
    const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    sum += w * p.evaluate(i * h).col(1).norm();
  }
  return sum * h / 3;
}

/// The result is a point of the path at its time t, with its tangent angle, and the
/// cross-track distance signed to the left of the direction of travel (the whole distance
/// unless the point is an open path's end, where the distance need not be normal).
void expect_consistent(const ClosestCase& c, const Eigen::Vector2d& q, const ClosestPoint& r) {
  const PathDerivatives d = c.path->evaluate(r.t);
  const Eigen::Vector2d p(r.x_p, r.y_p);
  EXPECT_LT((d.col(0) - p).norm(), 1e-9 * std::max(1.0, p.norm())) << c.name;
  EXPECT_NEAR(r.tangent_angle, std::atan2(d(1, 1), d(0, 1)), 1e-9) << c.name;
  const Eigen::Vector2d left(-std::sin(r.tangent_angle), std::cos(r.tangent_angle));
  EXPECT_NEAR(r.cross_track, (q - p).dot(left), 1e-12 * std::max(1.0, (q - p).norm())) << c.name;
  const auto* wp = dynamic_cast<const WaypointPath*>(c.path.get());
  const bool at_an_end = wp && !wp->closed() && (r.t <= 0.0 || r.t >= wp->duration());
  if (!at_an_end) {
    EXPECT_NEAR(std::abs(r.cross_track), (q - p).norm(), 1e-9 * std::max(1.0, (q - p).norm()))
        << c.name;
  }
  EXPECT_NEAR(r.s, arc_length(*c.path, r.t), 1e-9 * std::max(1.0, std::abs(r.s))) << c.name;
}

}  // namespace

TEST(ClosestPoint, GlobalEqualsABruteForceSearch) {
  // Random query points in the path's bounding box grown by 30%. The brute force's time
  // is golden-section accurate to ~1e-8 of its window (the distance is flat at its
  // minimum), its distance to rounding; the distances must agree to 1e-9 m and the points
  // to 1e-5 m (the golden-section time times the speed, with margin).
  std::mt19937 rng(3);
  for (const auto& c : closest_cases()) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(HUGE_VAL), hi = -lo;
    const double w0 = c.period == 0 && c.t0 < 0 ? -20 : c.t0,
                 w1 = c.period == 0 && c.t0 < 0 ? 20 : c.t1;
    for (int i = 0; i <= 400; ++i) {
      const Eigen::Vector2d x = position(*c.path, w0 + (w1 - w0) * i / 400);
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    const Eigen::Vector2d grow = 0.3 * (hi - lo) + Eigen::Vector2d::Constant(1.0);
    std::uniform_real_distribution<double> X(lo[0] - grow[0], hi[0] + grow[0]),
        Y(lo[1] - grow[1], hi[1] + grow[1]);
    const double L = c.period > 0 ? arc_length(*c.path, c.period) : 0.0;
    for (int i = 0; i < (kSanitizedBuild ? 6 : 40); ++i) {
      const Eigen::Vector2d q(X(rng), Y(rng));
      const ClosestPoint r = c.path->closest_point(q[0], q[1]);
      const double tb = brute_force_closest(*c.path, q, c.t0, c.t1);
      const Eigen::Vector2d pb = position(*c.path, tb);
      EXPECT_NEAR((Eigen::Vector2d(r.x_p, r.y_p) - q).norm(), (pb - q).norm(), 1e-9)
          << c.name << " q=" << q.transpose();
      EXPECT_LT((Eigen::Vector2d(r.x_p, r.y_p) - pb).norm(), 1e-5)
          << c.name << " q=" << q.transpose();
      expect_consistent(c, q, r);
      if (c.period > 0) {
        EXPECT_GE(r.s, 0.0) << c.name;
        EXPECT_LT(r.s, L * (1 + 1e-12)) << c.name;
      }
    }
  }
}

TEST(ClosestPoint, WithAGuessFindsTheLocalBranchAndSignsTheCrossTrack) {
  // q = x(t0) + delta n(t0), n the left normal and |delta| < min radius / 3: the foot
  // point at t0 is a strict local minimum with cross_track = delta. A guess near s(t0)
  // (off by 5% of the radius), one period further or back for periodic paths, returns
  // that minimum on the guess's branch (s not wrapped).
  std::mt19937 rng(5);
  for (const auto& c : closest_cases()) {
    std::uniform_real_distribution<double> T(c.t0 + 0.05 * (c.t1 - c.t0),
                                             c.t1 - 0.05 * (c.t1 - c.t0)),
        D(-c.min_radius / 3, c.min_radius / 3), G(-0.05 * c.min_radius, 0.05 * c.min_radius);
    const double L = c.period > 0 ? arc_length(*c.path, c.period) : 0.0;
    for (int i = 0; i < 25; ++i) {
      const double t0 = c.period == 0 && c.t0 < 0 ? T(rng) / 25 : T(rng), delta = D(rng);
      const PathDerivatives d = c.path->evaluate(t0);
      const Eigen::Vector2d n = Eigen::Vector2d(-d(1, 1), d(0, 1)).normalized();
      const Eigen::Vector2d q = d.col(0) + delta * n;
      const double s0 = arc_length(*c.path, t0);
      for (int lap : {0, 1, -1}) {
        if (lap != 0 && c.period == 0) continue;
        const ClosestPoint r = c.path->closest_point(q[0], q[1], s0 + lap * L + G(rng));
        EXPECT_NEAR(r.cross_track, delta, 1e-9 * c.min_radius) << c.name << " t0=" << t0;
        EXPECT_NEAR(r.t, t0 + lap * c.period, 1e-7 * std::max(1.0, std::abs(t0)))
            << c.name << " t0=" << t0 << " lap " << lap;
        EXPECT_NEAR(r.s, s0 + lap * L, 1e-9 * std::max(1.0, std::abs(s0) + L)) << c.name;
        const ClosestPoint g = c.path->closest_point(q[0], q[1]);
        EXPECT_LE(std::abs(g.cross_track), std::abs(r.cross_track) + 1e-12) << c.name;
      }
    }
  }
}

TEST(ClosestPoint, TheGuessSelectsBetweenNearbyBranches) {
  // Figure eight: both lobes cross the centre (theta = 0 and pi). Near it, the guess on
  // either branch keeps that branch; without a guess, the nearer one wins.
  const FigureEight f;  // A = 20, rate 0.01: theta = 0 at t = 0, pi at t = 314.16 s
  const Eigen::Vector2d q(0.1, 0.3);
  const ClosestPoint a = f.closest_point(q[0], q[1], 0.5);
  const ClosestPoint b = f.closest_point(q[0], q[1], arc_length(f, M_PI / 0.01) + 0.5);
  EXPECT_NEAR(a.t, 0.0, 2.0);          // the branch through theta = 0 (heading +x, +y)
  EXPECT_NEAR(b.t, M_PI / 0.01, 2.0);  // theta = pi (heading -x, +y)
  EXPECT_GT(std::abs(a.cross_track - b.cross_track), 0.05);
  EXPECT_NEAR(a.cross_track, 0.2 / std::sqrt(2.0), 0.02);   // left of the first branch
  EXPECT_NEAR(b.cross_track, -0.4 / std::sqrt(2.0), 0.02);  // right of the second
  const ClosestPoint g = f.closest_point(q[0], q[1]);
  EXPECT_NEAR(std::abs(g.cross_track), std::min(std::abs(a.cross_track), std::abs(b.cross_track)),
              1e-12);

  // Lawnmower: from a point between the first two legs (y = 0 and y = 10; the spline's
  // legs swing between their corners), a guess on either leg keeps that leg; both are
  // local minima of the distance, the global one is the nearer. Leg 1 runs +x and leg 2
  // -x, so the point (above leg 1, below leg 2) is to the left of both.
  const WaypointPath lm(lawnmower(6), 0.2);
  const auto& arcs = lm.waypoint_arc_lengths();
  const Eigen::Vector2d q2(20.0, 3.0);
  const ClosestPoint on1 = lm.closest_point(q2[0], q2[1], 0.5 * (arcs[0] + arcs[1]));
  const ClosestPoint on2 = lm.closest_point(q2[0], q2[1], 0.5 * (arcs[2] + arcs[3]));
  EXPECT_GT(on1.s, arcs[0]);
  EXPECT_LT(on1.s, arcs[1]);
  EXPECT_GT(on2.s, arcs[2]);
  EXPECT_LT(on2.s, arcs[3]);
  EXPECT_GT(on1.cross_track, 0.0);
  EXPECT_GT(on2.cross_track, 0.0);
  for (const ClosestPoint& r : {on1, on2})
    for (double ds : {-1e-3, 1e-3}) {
      const Eigen::Vector2d x = lm.evaluate((r.s + ds) / lm.speed()).col(0);
      EXPECT_GT((x - q2).norm(), std::abs(r.cross_track));
    }
  const ClosestPoint g2 = lm.closest_point(q2[0], q2[1]);
  EXPECT_NEAR(std::abs(g2.cross_track),
              std::min(std::abs(on1.cross_track), std::abs(on2.cross_track)), 1e-12);
}

TEST(ClosestPoint, CircleAndLineClosedForms) {
  const Circle c;  // clockwise from (0, 10)
  const ClosestPoint r = c.closest_point(0.0, 12.0);
  EXPECT_NEAR(r.s, 0.0, 1e-12);
  EXPECT_NEAR(r.cross_track, 2.0, 1e-12);  // outside a clockwise circle: left
  EXPECT_NEAR(r.tangent_angle, 0.0, 1e-15);
  const ClosestPoint r2 = c.closest_point(5.0, 0.0);  // a quarter turn later
  EXPECT_NEAR(r2.s, 0.25 * 2 * M_PI * 10, 1e-12);
  EXPECT_NEAR(r2.t, M_PI / 2 / 0.01, 1e-10);
  EXPECT_NEAR(r2.cross_track, -5.0, 1e-12);
  const StraightLine l(Eigen::Vector2d(1, 2), 0.4, 0.3);
  const ClosestPoint rl = l.closest_point(1 - 3 * std::sin(0.4), 2 + 3 * std::cos(0.4));
  EXPECT_NEAR(rl.s, 0.0, 1e-14);
  EXPECT_NEAR(rl.cross_track, 3.0, 1e-14);
  EXPECT_NEAR(l.closest_point(1 - 10 * std::cos(0.4), 2 - 10 * std::sin(0.4)).t, -10 / 0.3, 1e-12);
}

TEST(ClosestPoint, FunctionPathHasNone) {
  const FunctionPath p([](double) { return PathDerivatives::Zero().eval(); }, "userpath");
  EXPECT_TRUE(throws_invalid([&] { p.closest_point(0, 0); }, "path"));
}
