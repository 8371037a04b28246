// Tracking metrics (metrics.hpp, docs/guidance.md#metrics): each statistic on constructed
// inputs whose trapezoid-rule values are known in closed form, window handling, settling,
// effort and saturation, bad options, and the streaming accumulator of a running
// simulation against the same metrics of the stored run.
#include "test_helpers.hpp"

#include <limits>
#include <map>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

using Values = std::map<std::string, double>;

Values as_map(const Metrics& m) {
  Values v;
  for (const auto& [k, x] : m) v[k] = x;
  return v;
}

/// A point at time t whose position error is (dx, dy) relative to a reference moving along
/// direction `direction` [rad]; headings psi = psi_R + psi_e, psi_R = direction.
MetricsInput point(double t, double dx, double dy, double direction = 0.0, double psi_e = 0.0,
                   double F_u = 0.0, double F_r = 0.0) {
  MetricsInput in;
  in.t = t;
  in.x_R = 3.0;
  in.y_R = -2.0;
  in.x_dot_R = 0.4 * std::cos(direction);
  in.y_dot_R = 0.4 * std::sin(direction);
  in.psi_R = direction;
  in.x = in.x_R + dx;
  in.y = in.y_R + dy;
  in.psi = direction + psi_e;
  in.psi_e = psi_e;
  in.F_u = F_u;
  in.F_r = F_r;
  return in;
}

Values run(const std::vector<MetricsInput>& points, const MetricsOptions& o = {}) {
  MetricsAccumulator acc(o);
  for (const auto& p : points) acc.add(p);
  return as_map(acc.result());
}

/// e_p = t along the path (+x) at t = 0, 0.5, ..., 2.
std::vector<MetricsInput> ramp() {
  std::vector<MetricsInput> pts;
  for (int i = 0; i <= 4; ++i) pts.push_back(point(0.5 * i, 0.5 * i, 0.0));
  return pts;
}

}  // namespace

TEST(Metrics, KeysAndUnitsInOrder) {
  const Values m = run(ramp());
  const auto& units = metric_units();
  ASSERT_EQ(units.size(), 6u * 7u + 2u * 5u);
  EXPECT_EQ(m.size(), units.size());
  const Metrics flat = [] {
    MetricsAccumulator acc;
    for (const auto& p : ramp()) acc.add(p);
    return acc.result();
  }();
  for (std::size_t i = 0; i < units.size(); ++i) EXPECT_EQ(flat[i].first, units[i].first);
  const std::map<std::string, std::string> u(units.begin(), units.end());
  EXPECT_EQ(u.at("e_p_iae"), "m s");
  EXPECT_EQ(u.at("cross_track_ise"), "m^2 s");
  EXPECT_EQ(u.at("psi_e_itae"), "rad s^2");
  EXPECT_EQ(u.at("psi_e_rms"), "rad");
  EXPECT_EQ(u.at("e_L_settling"), "s");
  EXPECT_EQ(u.at("F_u_sq_int"), "N^2 s");
  EXPECT_EQ(u.at("F_r_abs_int"), "N m s");
  EXPECT_EQ(u.at("F_r_tv"), "N m");
  EXPECT_EQ(u.at("F_r_saturated_fraction"), "1");
  EXPECT_EQ(u.at("path_error_iae"), "m s");
  EXPECT_EQ(u.at("path_error_settling"), "s");
  // path_error after cross_track, before psi_e; present (NaN) without a path.
  EXPECT_EQ(flat[4 * 7].first, "path_error_iae");
  EXPECT_EQ(flat[5 * 7].first, "psi_e_iae");
  EXPECT_TRUE(std::isnan(m.at("path_error_iae")) && std::isnan(m.at("path_error_settling")));
}

TEST(Metrics, TrapezoidStatisticsOfARamp) {
  // e_p = along_track = t on the grid 0, 0.5, ..., 2; trapezoid of t: exact, 2; of t^2 (and
  // of t * t for ITAE, t_a = 0): 0.5 (0/2 + 0.25 + 1 + 2.25 + 4/2) = 2.75.
  const Values m = run(ramp());
  EXPECT_DOUBLE_EQ(m.at("e_p_iae"), 2.0);
  EXPECT_DOUBLE_EQ(m.at("e_p_ise"), 2.75);
  EXPECT_DOUBLE_EQ(m.at("e_p_itae"), 2.75);
  EXPECT_DOUBLE_EQ(m.at("e_p_rms"), std::sqrt(2.75 / 2.0));
  EXPECT_DOUBLE_EQ(m.at("e_p_max"), 2.0);
  EXPECT_DOUBLE_EQ(m.at("e_p_final"), 2.0);
  EXPECT_TRUE(std::isnan(m.at("e_p_settling")));  // leaves the 1 cm band and stays out
  EXPECT_DOUBLE_EQ(m.at("along_track_iae"), 2.0);
  EXPECT_DOUBLE_EQ(m.at("cross_track_max"), 0.0);
  EXPECT_DOUBLE_EQ(m.at("cross_track_settling"), 0.0);  // inside from the start
  EXPECT_DOUBLE_EQ(m.at("psi_e_max"), 0.0);
  // Same heading as the reference: the look-ahead points are offset like the centres.
  EXPECT_DOUBLE_EQ(m.at("e_L_iae"), 2.0);
}

TEST(Metrics, AlongAndCrossTrackFollowThePathDirection) {
  // Path heading +y (direction pi/2): an offset (dx, dy) = (-1, 2) is 2 m ahead and 1 m to
  // the left.
  const double up = M_PI / 2;
  const Values m = run({point(0, -1, 2, up), point(1, -1, 2, up)});
  EXPECT_NEAR(m.at("along_track_final"), 2.0, 1e-15);
  EXPECT_NEAR(m.at("cross_track_final"), 1.0, 1e-15);
  EXPECT_NEAR(m.at("e_p_final"), std::sqrt(5.0), 1e-15);
  // To the right of a path heading -x: positive y offset is to the right, |cross| = 0.3.
  const Values r = run({point(0, 0, 0.3, M_PI), point(1, 0, 0.3, M_PI)});
  EXPECT_NEAR(r.at("cross_track_final"), 0.3, 1e-15);
  EXPECT_NEAR(r.at("along_track_final"), 0.0, 1e-15);
}

TEST(Metrics, LookAheadPointErrorUsesL) {
  // Centres coincide, psi = 0 and psi_R = pi/2: e_L = |L (1, 0) - L (0, 1)| = sqrt(2) L.
  MetricsOptions o;
  o.lookahead = 2.0;
  const Values m =
      run({point(0, 0, 0, M_PI / 2, -M_PI / 2), point(1, 0, 0, M_PI / 2, -M_PI / 2)}, o);
  EXPECT_NEAR(m.at("e_L_final"), 2.0 * std::sqrt(2.0), 1e-14);
  EXPECT_DOUBLE_EQ(m.at("e_p_final"), 0.0);
  EXPECT_DOUBLE_EQ(m.at("psi_e_final"), M_PI / 2);
  EXPECT_DOUBLE_EQ(m.at("psi_e_iae"), M_PI / 2);
}

TEST(Metrics, SettlingIsTheFirstPointFromWhichTheValueStaysInTheBand) {
  // |cross_track| = 1, 0.005, 0.02, 0.005, 0.001 at t = 0..4: in the band from t = 3 on.
  const std::vector<double> e = {1.0, 0.005, 0.02, 0.005, 0.001};
  std::vector<MetricsInput> pts;
  for (std::size_t i = 0; i < e.size(); ++i) pts.push_back(point(double(i), 0, -e[i]));
  EXPECT_DOUBLE_EQ(run(pts).at("cross_track_settling"), 3.0);
  // A band of 0.03 holds from t = 1 on; a band per signal leaves the others at 0.01.
  MetricsOptions o;
  o.set_band("cross_track", 0.03);
  const Values wide = run(pts, o);
  EXPECT_DOUBLE_EQ(wide.at("cross_track_settling"), 1.0);
  EXPECT_DOUBLE_EQ(wide.at("e_p_settling"), 3.0);
  // Exactly on the band counts as inside.
  o.set_band(0.005);
  EXPECT_DOUBLE_EQ(run(pts, o).at("e_p_settling"), 3.0);
  // Leaving the band at the last point: never settles.
  pts.push_back(point(5.0, 0, 0.5));
  EXPECT_TRUE(std::isnan(run(pts).at("cross_track_settling")));
}

TEST(Metrics, WindowEndsAreInterpolated) {
  // e_p = t, window (0.25, 1.75): the integral of the linear interpolant is exact,
  // (1.75^2 - 0.25^2) / 2 = 1.5; final and max are the interpolated value at t_b.
  MetricsOptions o;
  o.window = std::make_pair(0.25, 1.75);
  const Values m = run(ramp(), o);
  EXPECT_DOUBLE_EQ(m.at("e_p_iae"), 1.5);
  EXPECT_DOUBLE_EQ(m.at("e_p_final"), 1.75);
  EXPECT_DOUBLE_EQ(m.at("e_p_max"), 1.75);
  // ITAE with time from t_a: points (0.25, 0.25), (0.5, 0.5), (1, 1), (1.5, 1.5), (1.75,
  // 1.75) weighted by t - 0.25.
  const double itae = 0.5 * 0.25 * (0 + 0.25 * 0.5) + 0.5 * 0.5 * (0.25 * 0.5 + 0.75 * 1) +
                      0.5 * 0.5 * (0.75 * 1 + 1.25 * 1.5) + 0.5 * 0.25 * (1.25 * 1.5 + 1.5 * 1.75);
  EXPECT_DOUBLE_EQ(m.at("e_p_itae"), itae);
  // A window on grid points equals the run cut to them.
  o.window = std::make_pair(0.5, 1.5);
  const Values cut = run({ramp()[1], ramp()[2], ramp()[3]});
  const Values on_grid = run(ramp(), o);
  for (const auto& [k, v] : cut) {
    if (std::isnan(v))
      EXPECT_TRUE(std::isnan(on_grid.at(k))) << k;
    else
      EXPECT_EQ(on_grid.at(k), v) << k;
  }
  EXPECT_DOUBLE_EQ(on_grid.at("e_p_rms"), std::sqrt(on_grid.at("e_p_ise") / 1.0));
}

TEST(Metrics, HeadingErrorInterpolatesAlongTheShorterArc) {
  // psi_e from 3.1 to -3.1 rad: across the wrap, halfway is +-pi, not 0.
  MetricsOptions o;
  o.window = std::make_pair(0.0, 0.5);
  const Values m = run({point(0, 0, 0, 0, 3.1), point(1, 0, 0, 0, -3.1)}, o);
  EXPECT_NEAR(m.at("psi_e_final"), M_PI, 1e-12);
}

TEST(Metrics, EffortAndSaturation) {
  // F_u = 0, 10, -10, 5 at t = 0..3 with |F_u| <= 10: TV 10 + 20 + 15, abs integral
  // 5 + 10 + 7.5, squares 50 + 100 + 62.5, saturated at t = 1, 2: 0.5 + 1 + 0.5 of 3 s.
  std::vector<MetricsInput> pts;
  const std::vector<double> F = {0, 10, -10, 5};
  for (std::size_t i = 0; i < F.size(); ++i)
    pts.push_back(point(double(i), 0, 0, 0, 0, F[i], -0.5 * F[i]));
  MetricsOptions o;
  o.limits.F_u_max = 10.0;
  const Values m = run(pts, o);
  EXPECT_DOUBLE_EQ(m.at("F_u_tv"), 45.0);
  EXPECT_DOUBLE_EQ(m.at("F_u_abs_int"), 22.5);
  EXPECT_DOUBLE_EQ(m.at("F_u_sq_int"), 212.5);
  EXPECT_DOUBLE_EQ(m.at("F_u_peak"), 10.0);
  EXPECT_DOUBLE_EQ(m.at("F_u_saturated_fraction"), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.at("F_r_tv"), 22.5);
  EXPECT_DOUBLE_EQ(m.at("F_r_peak"), 5.0);
  EXPECT_DOUBLE_EQ(m.at("F_r_saturated_fraction"), 0.0);  // no limit
  o.limits.F_r_max = 4.0;                                 // |F_r| = 5 at t = 1, 2
  EXPECT_DOUBLE_EQ(run(pts, o).at("F_r_saturated_fraction"), 2.0 / 3.0);
}

TEST(Metrics, BadOptionsAndInputsNameTheParameter) {
  const auto with = [](auto change) {
    MetricsOptions o;
    change(o);
    return [o] { MetricsAccumulator acc(o); };
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(throws_invalid(with([](MetricsOptions& o) { o.window = std::make_pair(1.0, 1.0); }),
                             "window"));
  EXPECT_TRUE(throws_invalid(with([](MetricsOptions& o) { o.window = std::make_pair(2.0, 1.0); }),
                             "window"));
  EXPECT_TRUE(throws_invalid(
      with([nan](MetricsOptions& o) { o.window = std::make_pair(nan, 1.0); }), "window"));
  EXPECT_TRUE(throws_invalid(with([](MetricsOptions& o) { o.lookahead = 0.0; }), "lookahead"));
  EXPECT_TRUE(throws_invalid(with([](MetricsOptions& o) { o.set_band(-1.0); }), "band"));
  EXPECT_TRUE(throws_invalid(with([nan](MetricsOptions& o) { o.set_band("psi_e", nan); }), "band"));
  EXPECT_TRUE(throws_invalid([] { MetricsOptions().set_band("speed", 1.0); }, "band"));
  EXPECT_TRUE(throws_invalid(with([](MetricsOptions& o) { o.limits.F_u_max = 0.0; }), "F_u_max"));
  // Window outside the run, at either end.
  for (const auto& w : {std::make_pair(-0.1, 1.0), std::make_pair(0.5, 2.5)}) {
    MetricsOptions o;
    o.window = w;
    EXPECT_TRUE(throws_invalid([&] { run(ramp(), o); }, "window"));
  }
  EXPECT_TRUE(throws_invalid([] { run({point(0, 0, 0)}); }, "window"));  // one point
  EXPECT_TRUE(throws_invalid([] { run({point(1, 0, 0), point(1, 0, 0)}); }, "t"));
  EXPECT_TRUE(throws_invalid([] { run({point(1, 0, 0), point(0.5, 0, 0)}); }, "t"));
  EXPECT_TRUE(
      throws_invalid([] { run({point(std::numeric_limits<double>::infinity(), 0, 0)}); }, "t"));
}

TEST(Metrics, OptionsOfAController) {
  const VehicleParams p = VehicleParams::paper();
  ActuatorLimits lim;
  lim.F_u_max = 300.0;
  const InverseDynamicsController look(p, Vector2(25, 25), Vector2(5, 5), 0.7, lim);
  const MetricsOptions a = MetricsOptions::for_controller(look);
  EXPECT_EQ(a.lookahead, 0.7);
  EXPECT_EQ(a.limits.F_u_max, std::optional<double>(300.0));
  EXPECT_FALSE(a.limits.F_r_max);
  const PaperInverseDynamicsController literal(p, Vector3(25, 25, 25), Vector3(5, 5, 5));
  EXPECT_EQ(MetricsOptions::for_controller(literal).lookahead, 1.0);
  EXPECT_EQ(MetricsOptions::for_controller(literal, 2.5).lookahead, 2.5);
  EXPECT_FALSE(a.path);
  const PathPtr path = circle();
  const MetricsOptions b = MetricsOptions::for_controller(look, path);
  EXPECT_EQ(b.path, path);
  EXPECT_EQ(b.lookahead, 0.7);
  EXPECT_EQ(MetricsOptions::for_controller(literal, path, 2.5).lookahead, 2.5);
  // A LOS controller has no look-ahead point: e_L uses L = 1 m.
  const LOSController los(p, path, LOSMode::LOS, 2.0);
  EXPECT_FALSE(point_lookahead(los));
  EXPECT_EQ(MetricsOptions::for_controller(los, path).lookahead, 1.0);
}

TEST(Metrics, StreamingEqualsStoredOnThePaperScenario) {
  // The paper's circle from (x_e, y_e, psi_e) = (0.5, 1, 1) at rest, with a surge limit
  // that is active at the start; 200 s at dt = 0.1.
  const VehicleParams p = VehicleParams::paper();
  ActuatorLimits lim;
  lim.F_u_max = 150.0;
  const auto ctrl =
      std::make_shared<InverseDynamicsController>(p, Vector2(25, 25), Vector2(5, 5), 1.0, lim);
  const InitialCondition ic = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 1.0));
  const PathPtr path = circle();
  MetricsOptions o = MetricsOptions::for_controller(*ctrl, path);
  o.window = std::make_pair(0.0, 199.95);
  MetricsAccumulator streaming(o);
  simulate([&streaming](const Sample& s) { streaming.add(s); }, p, path, ctrl, 200.0, 0.1, ic);
  const Metrics live = streaming.result();

  const SimulationResult stored = simulate(p, path, ctrl, 200.0, 0.1, ic);
  const Metrics from_samples = compute_metrics(stored.samples, o);
  // The arrays of the stored run, one vector per signal.
  std::map<std::string, std::vector<double>> col;
  for (const Sample& s : stored.samples) {
    const MetricsInput in = MetricsInput::of(s);
    col["t"].push_back(in.t);
    col["x"].push_back(in.x);
    col["y"].push_back(in.y);
    col["psi"].push_back(in.psi);
    col["psi_e"].push_back(in.psi_e);
    col["F_u"].push_back(in.F_u);
    col["F_r"].push_back(in.F_r);
    col["x_R"].push_back(in.x_R);
    col["y_R"].push_back(in.y_R);
    col["psi_R"].push_back(in.psi_R);
    col["x_dot_R"].push_back(in.x_dot_R);
    col["y_dot_R"].push_back(in.y_dot_R);
  }
  MetricsArrays a;
  a.n = stored.samples.size();
  a.t = col["t"].data();
  a.x = col["x"].data();
  a.y = col["y"].data();
  a.psi = col["psi"].data();
  a.psi_e = col["psi_e"].data();
  a.F_u = col["F_u"].data();
  a.F_r = col["F_r"].data();
  a.x_R = col["x_R"].data();
  a.y_R = col["y_R"].data();
  a.psi_R = col["psi_R"].data();
  a.x_dot_R = col["x_dot_R"].data();
  a.y_dot_R = col["y_dot_R"].data();
  const Metrics from_arrays = compute_metrics(a, o);

  ASSERT_EQ(live.size(), from_samples.size());
  ASSERT_EQ(live.size(), from_arrays.size());
  for (std::size_t i = 0; i < live.size(); ++i) {
    const double v = live[i].second;
    if (std::isnan(v)) {
      EXPECT_TRUE(std::isnan(from_samples[i].second) && std::isnan(from_arrays[i].second))
          << live[i].first;
    } else {
      EXPECT_EQ(v, from_samples[i].second) << live[i].first;  // bit for bit
      EXPECT_EQ(v, from_arrays[i].second) << live[i].first;
    }
  }
  // Values that can be wrong: the run converges (the settle bound of the paper scenario is
  // reached well before 200 s), the surge limit is hit at the start and the peak is that
  // limit.
  const Values m = as_map(live);
  EXPECT_LT(m.at("e_p_final"), 1e-4);
  EXPECT_LT(m.at("e_p_settling"), 100.0);
  EXPECT_GT(m.at("e_p_max"), 0.9);
  EXPECT_DOUBLE_EQ(m.at("F_u_peak"), 150.0);
  EXPECT_GT(m.at("F_u_saturated_fraction"), 0.0);
  EXPECT_LT(m.at("F_u_saturated_fraction"), 0.2);
  double peak = 0;
  for (const Sample& s : stored.samples)
    if (s.t <= 199.95) peak = std::max(peak, std::abs(s.forces.F_r));
  EXPECT_EQ(m.at("F_r_peak"), peak);
  // path_error is measured (the path has a closest point) and converges with e_p.
  EXPECT_FALSE(std::isnan(m.at("path_error_iae")));
  EXPECT_LT(m.at("path_error_final"), 1e-4);
  EXPECT_LT(m.at("path_error_settling"), 100.0);
}

// ------------------------------------------------------------------ path_error

namespace {

/// The seven statistics of |a| on the whole grid t, computed here independently (one
/// plain loop per statistic), keyed like the metrics.
Values error_statistics(const std::string& name, const std::vector<double>& t,
                        const std::vector<double>& a, double band = 0.01) {
  double iae = 0, ise = 0, itae = 0, max = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double dt = t[i] - t[i - 1], p = std::abs(a[i]), q = std::abs(a[i - 1]);
    iae += 0.5 * (p + q) * dt;
    ise += 0.5 * (p * p + q * q) * dt;
    itae += 0.5 * ((t[i] - t[0]) * p + (t[i - 1] - t[0]) * q) * dt;
  }
  for (double v : a) max = std::max(max, std::abs(v));
  std::size_t last_outside = t.size();  // none
  for (std::size_t i = 0; i < t.size(); ++i)
    if (std::abs(a[i]) > band) last_outside = i;
  double settling = t[0];
  if (last_outside == t.size() - 1)
    settling = std::numeric_limits<double>::quiet_NaN();
  else if (last_outside < t.size())
    settling = t[last_outside + 1];
  return {{name + "_iae", iae},          {name + "_ise", ise},
          {name + "_itae", itae},        {name + "_rms", std::sqrt(ise / (t.back() - t.front()))},
          {name + "_max", max},          {name + "_final", std::abs(a.back())},
          {name + "_settling", settling}};
}

/// Every key of `expected` in `got`, to rtol relative plus atol absolute (NaN matches NaN).
void expect_statistics(const Values& got, const Values& expected, double rtol, double atol) {
  for (const auto& [key, value] : expected) {
    if (std::isnan(value)) {
      EXPECT_TRUE(std::isnan(got.at(key))) << key;
    } else {
      EXPECT_NEAR(got.at(key), value, rtol * std::abs(value) + atol) << key;
    }
  }
}

/// The signed distance to `path` of q by brute force: the squared distance sampled
/// every `step` [s] of path time over [t_lo, t_hi], the best sample refined by golden-
/// section search; the sign of (q - c) . n with n the left normal there. Returns (t, d).
std::pair<double, double> brute_force_closest(const Path& path, const Eigen::Vector2d& q,
                                              double t_lo, double t_hi, double step) {
  const auto d2 = [&](double t) { return (path.evaluate(t).col(0) - q).squaredNorm(); };
  double best = t_lo, best_d2 = d2(t_lo);
  for (double t = t_lo; t <= t_hi; t += step)
    if (const double v = d2(t); v < best_d2) best = t, best_d2 = v;
  double a = best - step, b = best + step;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int k = 0; k < 200 && b - a > 1e-13; ++k) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (d2(c) < d2(d))
      b = d;
    else
      a = c;
  }
  const double t = 0.5 * (a + b);
  const PathDerivatives D = path.evaluate(t);
  const Eigen::Vector2d n = Eigen::Vector2d(-D(1, 1), D(0, 1)).normalized();
  return {t, (q - D.col(0)).dot(n)};
}

}  // namespace

TEST(Metrics, PathErrorIsTheSignedOffsetFromAStraightLine) {
  // Offsets e along the left normal of a line heading 0.3 rad, anywhere along it: |e| =
  // 0.4, 0.3, 0.02, 0.005, 0.001 at t = 0..4 (in the 1 cm band from t = 3 on).
  const double heading = 0.3;
  const Eigen::Vector2d start(1.0, 2.0), along(std::cos(heading), std::sin(heading)),
      left(-std::sin(heading), std::cos(heading));
  const PathPtr line = std::make_shared<StraightLine>(start, heading, 0.5);
  const std::vector<double> e = {-0.4, 0.3, 0.02, -0.005, 0.001};
  std::vector<MetricsInput> pts;
  std::vector<double> t;
  for (std::size_t i = 0; i < e.size(); ++i) {
    MetricsInput in = point(double(i), 0, 0);
    const Eigen::Vector2d q = start + (3.0 * i - 2.0) * along + e[i] * left;
    in.x = q[0];
    in.y = q[1];
    pts.push_back(in);
    t.push_back(double(i));
  }
  MetricsOptions o;
  o.path = line;
  const Values m = run(pts, o);
  // The closest point of a line is exact to rounding: coordinates of a few m, 1e-15 m.
  expect_statistics(m, error_statistics("path_error", t, e), 1e-13, 1e-14);
  EXPECT_NEAR(m.at("path_error_max"), 0.4, 1e-15);
  EXPECT_EQ(m.at("path_error_settling"), 3.0);
  o.set_band("path_error", 0.03);
  EXPECT_EQ(run(pts, o).at("path_error_settling"), 2.0);
  for (std::size_t i = 0; i < kNumMetricSignals; ++i)  // the other bands keep 0.01
    if (static_cast<MetricSignal>(i) != MetricSignal::path_error) {
      EXPECT_EQ(o.bands[i], 0.01);
    }
}

TEST(Metrics, PathErrorIsNaNWithoutAPathOrAClosestPoint) {
  const PathPtr function_path = std::make_shared<FunctionPath>([](double t) {
    PathDerivatives d = PathDerivatives::Zero();
    d(0, 0) = t;
    d(0, 1) = 1.0;
    return d;
  });
  MetricsOptions with_function;
  with_function.path = function_path;
  MetricsOptions with_line;
  with_line.path = std::make_shared<StraightLine>();
  for (const MetricsOptions& o : {MetricsOptions{}, with_function}) {
    const Metrics flat = [&] {
      MetricsAccumulator acc(o);
      for (const auto& p : ramp()) acc.add(p);
      return acc.result();
    }();
    ASSERT_EQ(flat.size(), metric_units().size());  // the same keys
    const Values line = run(ramp(), with_line);
    for (const auto& [key, value] : flat) {
      if (key.rfind("path_error_", 0) == 0) {
        EXPECT_TRUE(std::isnan(value)) << key;
      } else if (std::isnan(value)) {  // the other signals are not affected
        EXPECT_TRUE(std::isnan(line.at(key))) << key;
      } else {
        EXPECT_EQ(value, line.at(key)) << key;
      }
    }
  }
  // ramp() moves along y = -2, parallel to the default line (the x axis): |path_error| = 2.
  const Values line = run(ramp(), with_line);
  EXPECT_DOUBLE_EQ(line.at("path_error_max"), 2.0);
  EXPECT_DOUBLE_EQ(line.at("path_error_iae"), 4.0);
  EXPECT_TRUE(std::isnan(line.at("path_error_settling")));
}

TEST(Metrics, PathErrorOfACircleRunIsTheRadialOffset) {
  // The paper circle (clockwise, R = 10 m about the origin): the left of the travel is
  // outwards, path_error = |p| - R. Stream and stored arrays alike.
  const VehicleParams p = VehicleParams::paper();
  const auto ctrl = std::make_shared<InverseDynamicsController>(p, Vector2(25, 25), Vector2(5, 5));
  const InitialCondition ic = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 1.0));
  const PathPtr path = circle();
  const MetricsOptions o = MetricsOptions::for_controller(*ctrl, path);
  const SimulationResult stored = simulate(p, path, ctrl, 100.0, 0.1, ic);
  std::vector<double> t, d;
  for (const Sample& s : stored.samples) {
    t.push_back(s.t);
    d.push_back(std::hypot(s.state[0], s.state[1]) - 10.0);
  }
  const Values m = as_map(compute_metrics(stored.samples, o));
  // |p| and the closest point's projection differ by rounding of 10 m coordinates (1e-14
  // m); summed over 1000 steps the integrals agree to 1e-12 relative.
  expect_statistics(m, error_statistics("path_error", t, d), 1e-12, 1e-13);
  EXPECT_NEAR(m.at("path_error_max"), std::hypot(0.5, 11.0) - 10.0, 1e-12);  // the start
  EXPECT_LT(m.at("path_error_settling"), 100.0);
  MetricsAccumulator streaming(o);
  simulate([&streaming](const Sample& s) { streaming.add(s); }, p, path, ctrl, 100.0, 0.1, ic);
  const Values live = as_map(streaming.result());
  for (const auto& [key, value] : m)
    if (!std::isnan(value)) {
      EXPECT_EQ(live.at(key), value) << key;  // bit for bit
    }
}

TEST(Metrics, PathErrorOfAnyCircleIsItsClosestPointsOffset) {
  // The accumulator takes a circle's offset in closed form: the same as the closest
  // point's cross_track to the rounding of the coordinates (1e-14 m here), inside and
  // outside, for both directions of travel, about an offset center.
  for (const double rate : {0.02, -0.02}) {
    const auto path = std::make_shared<Circle>(7.0, rate, Eigen::Vector2d(3.0, -4.0), 0.4);
    MetricsOptions o;
    o.path = path;
    for (const Eigen::Vector2d& q : {Eigen::Vector2d(3.5, 4.0), Eigen::Vector2d(-5.0, -4.5),
                                     Eigen::Vector2d(3.0, -4.0), Eigen::Vector2d(9.0, -1.0)}) {
      MetricsAccumulator acc(o);
      for (const double t : {0.0, 1.0}) {
        MetricsInput in;
        in.t = t;
        in.x = q[0];
        in.y = q[1];
        in.x_dot_R = 1.0;
        acc.add(in);
      }
      const Values m = as_map(acc.result());
      const double expected = std::abs(path->closest_point(q[0], q[1]).cross_track);
      EXPECT_NEAR(m.at("path_error_final"), expected, 1e-13) << rate << " " << q.transpose();
      EXPECT_NEAR(m.at("path_error_iae"), expected, 1e-13) << rate << " " << q.transpose();
    }
  }
}

TEST(Metrics, PathErrorStaysOnTheTravelledBranchOfAFigureEight) {
  // Points 0.5 m to the left of the figure-eight through its crossing (theta = pi):
  // following the travelled branch, |path_error| = 0.5 at every point (the curvature
  // radius there, > 90 m, is far larger than the offset). At the crossing the point lies
  // on the other branch (to 4e-5 m, its curvature), which a global search would take.
  const PathPtr eight = figure_eight();
  std::vector<MetricsInput> pts;
  for (int k = -40; k <= 40; ++k) {
    const double t = (M_PI + 0.005 * k) / 0.01;
    const PathDerivatives D = eight->evaluate(t);
    const Eigen::Vector2d q = D.col(0) + 0.5 * Eigen::Vector2d(-D(1, 1), D(0, 1)).normalized();
    MetricsInput in;
    in.t = t;
    in.x = in.x_R = q[0];
    in.y = in.y_R = q[1];
    in.x_dot_R = D(0, 1);
    in.y_dot_R = D(1, 1);
    pts.push_back(in);
    if (k == 0) {
      EXPECT_LT(std::abs(eight->closest_point(q[0], q[1]).cross_track), 1e-4);
    }
  }
  MetricsOptions o;
  o.path = eight;
  const Values m = run(pts, o);
  const double duration = pts.back().t - pts.front().t;
  EXPECT_NEAR(m.at("path_error_max"), 0.5, 1e-12);
  EXPECT_NEAR(m.at("path_error_final"), 0.5, 1e-12);
  EXPECT_NEAR(m.at("path_error_iae"), 0.5 * duration, 1e-10);
  EXPECT_NEAR(m.at("path_error_ise"), 0.25 * duration, 1e-10);
  EXPECT_TRUE(std::isnan(m.at("path_error_settling")));
}

TEST(Metrics, PathErrorOfAFigureEightRunMatchesALocalBruteForceSearch) {
  // A run starting 0.1 rad before the crossing, 1 m to the side and at rest: the vehicle
  // passes the crossing with an error, where the other branch is nearer for a while.
  // Reference: each point's closest point by brute force within +-3 s of path time of the
  // previous one (the first over a whole period).
  const VehicleParams p = VehicleParams::paper();
  const auto ctrl = std::make_shared<InverseDynamicsController>(p, Vector2(25, 25), Vector2(5, 5));
  const double phase = M_PI - 0.1, rate = 0.01;
  const PathPtr eight = figure_eight(phase);
  const SimulationResult stored =
      simulate(p, eight, ctrl, 60.0, 0.1, InitialCondition::from_pose_error(Vector3(0, 1, 0)));
  std::vector<double> t, d;
  double nearer_by = -1;
  double tp = 0;
  for (const Sample& s : stored.samples) {
    const Eigen::Vector2d q(s.state[0], s.state[1]);
    const double period = 2 * M_PI / rate;
    const auto [tc, dist] = t.empty() ? brute_force_closest(*eight, q, 0.0, period, 0.01)
                                      : brute_force_closest(*eight, q, tp - 3.0, tp + 3.0, 1e-2);
    tp = tc;
    t.push_back(s.t);
    d.push_back(dist);
    // Coarse global distance (samples 0.06 m apart at most: it overestimates by < 1 mm
    // at 0.5 m): is another part of the path nearer than the local one?
    double global = std::numeric_limits<double>::infinity();
    for (double u = 0; u < period; u += 0.2)
      global = std::min(global, (eight->evaluate(u).col(0) - q).norm());
    nearer_by = std::max(nearer_by, std::abs(dist) - global);
  }
  ASSERT_GT(nearer_by, 0.05);  // the case this test is about does occur (0.1 m)
  const Values m =
      as_map(compute_metrics(stored.samples, MetricsOptions::for_controller(*ctrl, eight)));
  // Both searches locate the minimum to rounding; the signed distance is second order in
  // the error of the path time, so it agrees to the rounding of 20 m coordinates.
  expect_statistics(m, error_statistics("path_error", t, d), 1e-9, 1e-12);
}
