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
  ASSERT_EQ(units.size(), 5u * 7u + 2u * 5u);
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
  MetricsOptions o = MetricsOptions::for_controller(*ctrl);
  o.window = std::make_pair(0.0, 199.95);
  MetricsAccumulator streaming(o);
  simulate([&streaming](const Sample& s) { streaming.add(s); }, p, circle(), ctrl, 200.0, 0.1, ic);
  const Metrics live = streaming.result();

  const SimulationResult stored = simulate(p, circle(), ctrl, 200.0, 0.1, ic);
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
}
