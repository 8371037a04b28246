// Controllers with internal states (controller.hpp) integrated in the closed loop
// (simulator.hpp), and the line-of-sight family (los.hpp): convergence on a line, the LOS
// offset in a cross current that docs/guidance.md#line-of-sight-guidance derives, ILOS and
// ALOS removing it, the closest-point state against a brute-force search, snapshots.
#include "test_helpers.hpp"

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

const VehicleParams kPaper = VehicleParams::paper();
constexpr double kPi = 3.14159265358979323846;

/// The straight line of the checked behaviour: 0.3 m/s, heading 0.4 rad (not an axis, so
/// that both coordinates take part).
constexpr double kHeading = 0.4, kSpeed = 0.3;
PathPtr line() {
  return std::make_shared<StraightLine>(Eigen::Vector2d(1.0, -2.0), kHeading, kSpeed);
}

std::shared_ptr<const LOSController> los(const PathPtr& path, LOSMode mode,
                                         const ActuatorLimits& limits = {}) {
  return std::make_shared<LOSController>(kPaper, path, mode, 5.0, std::nullopt, LOSGains{}, limits);
}

/// At rest, 3 m to the left of the line's start, heading along the line.
InitialCondition three_m_left() {
  return InitialCondition::from_pose_error(
      Vector3(-3.0 * std::sin(kHeading), 3.0 * std::cos(kHeading), 0.0));
}

/// Signed cross-track error of a position w.r.t. the line (positive to the left).
double line_cross_track(const State& s) {
  return -(s[0] - 1.0) * std::sin(kHeading) + (s[1] + 2.0) * std::cos(kHeading);
}

SimulationSetup in_cross_current(double V_c) {
  SimulationSetup setup;
  setup.current = std::make_shared<ConstantCurrent>(V_c, kHeading + 0.5 * kPi);
  return setup;
}

std::size_t index_of(const Controller& c, const std::string& name) {
  const auto names = c.state_names();
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

}  // namespace

TEST(StatefulInterface, StatelessControllersIgnoreTimeAndState) {
  const InverseDynamicsController c(kPaper, Vector2(25, 25), Vector2(5, 5), 1.0,
                                    ActuatorLimits{200.0, 10.0});
  EXPECT_EQ(c.state_size(), 0);
  EXPECT_TRUE(c.state_names().empty());
  ReferenceModel ref(kPaper, circle());
  const ReferencePoint p = ref.evaluate(3.0, ref.initial_state(3.0));
  State s;
  s << 0.3, 10.2, -0.1, 0.05, 0.01, -0.02;
  const Forces a = c.forces(s, p), b = c.forces(3.0, s, p, nullptr);
  EXPECT_EQ(a.F_u, b.F_u);
  EXPECT_EQ(a.F_r, b.F_r);
}

TEST(StatefulInterface, StateNamesAndSize) {
  for (LOSMode mode : {LOSMode::LOS, LOSMode::ILOS, LOSMode::ALOS}) {
    const auto c = los(line(), mode);
    EXPECT_EQ(static_cast<std::size_t>(c->state_size()), c->state_names().size());
    EXPECT_EQ(c->state_names().front(), "tau");
  }
  EXPECT_EQ(los(line(), LOSMode::ILOS)->state_names().back(), "y_int");
  EXPECT_EQ(los(line(), LOSMode::ALOS)->state_names().back(), "beta_hat");
  // A stateful controller's forces need its states.
  const auto c = los(line(), LOSMode::LOS);
  EXPECT_THROW(c->forces(State::Zero(), ReferencePoint{}), InvalidArgument);
}

TEST(LOSController, ConvergesOnALineWithoutCurrent) {
  for (LOSMode mode : {LOSMode::LOS, LOSMode::ILOS, LOSMode::ALOS}) {
    const auto c = los(line(), mode);
    const SimulationResult r = simulate(kPaper, line(), c, 1500.0, 1.0, three_m_left());
    const Sample& end = r.samples.back();
    EXPECT_LT(std::abs(line_cross_track(end.state)), 1e-3) << to_string(mode);
    // Speed along the line reaches the path speed (default U_d), heading along the line.
    EXPECT_NEAR(end.state[3], kSpeed, 1e-6) << to_string(mode);
    EXPECT_NEAR(wrap_angle(end.state[2] - kHeading), 0.0, 1e-4) << to_string(mode);
    // Starting 3 m off, the cross-track error first decreases.
    EXPECT_LT(std::abs(line_cross_track(r.samples[200].state)), 1.0) << to_string(mode);
  }
}

TEST(LOSController, CrossCurrentOffsetAndItsRemoval) {
  const double V_c = 0.05;
  // docs/guidance.md#line-of-sight-guidance: in steady state the vehicle crabs into the
  // current by beta_c with sin(beta_c) = V_c / U_r (U_r its speed through the water); the
  // current unknown, the surge loop holds the measured surge u = U_d, so
  // sin(beta_c) = (sqrt(U_d^2 + 4 V_c^2) - U_d) / (2 V_c), and LOS keeps the offset
  // Delta tan(beta_c), positive (downstream: the current flows to the left of the line).
  const double crab = std::asin((std::sqrt(kSpeed * kSpeed + 4 * V_c * V_c) - kSpeed) / (2 * V_c));
  const double offset = 5.0 * std::tan(crab);
  const SimulationSetup setup = in_cross_current(V_c);
  {
    const SimulationResult r =
        simulate(kPaper, line(), los(line(), LOSMode::LOS), 1500.0, 1.0, three_m_left(), setup);
    const Sample& end = r.samples.back();
    EXPECT_NEAR(line_cross_track(end.state), offset, 1e-6);
    EXPECT_GT(offset, 0.8);
    // U_r at the end: sin(beta_c) = V_c / U_r.
    EXPECT_NEAR(std::asin(V_c / end.relative_velocity.norm()), crab, 1e-8);
  }
  {
    // The exact current known: the surge loop holds u_r = U_d, sin(beta_c) = V_c / U_d.
    SimulationSetup known = setup;
    known.known_current = setup.current;
    const SimulationResult r =
        simulate(kPaper, line(), los(line(), LOSMode::LOS), 1500.0, 1.0, three_m_left(), known);
    EXPECT_NEAR(line_cross_track(r.samples.back().state), 5.0 * std::tan(std::asin(V_c / kSpeed)),
                1e-6);
  }
  for (LOSMode mode : {LOSMode::ILOS, LOSMode::ALOS}) {
    const auto c = los(line(), mode);
    const SimulationResult r = simulate(kPaper, line(), c, 1500.0, 1.0, three_m_left(), setup);
    const Sample& end = r.samples.back();
    EXPECT_LT(std::abs(line_cross_track(end.state)), 1e-3) << to_string(mode);
    // The vehicle heads into the current by the crab angle; course - heading = beta_c.
    EXPECT_NEAR(end.state[2], kHeading - crab, 1e-6) << to_string(mode);
    EXPECT_NEAR(std::atan2(end.state[4], end.state[3]), crab, 1e-6) << to_string(mode);
    if (mode == LOSMode::ALOS) {
      EXPECT_NEAR(end.controller_state[index_of(*c, "beta_hat")], crab, 1e-6);
    }
  }
}

TEST(LOSController, ClosestPointStateFollowsTheBruteForceClosestPoint) {
  // A curved path: the circle, the vehicle starting 2 m outside it and cutting in.
  const PathPtr path = std::make_shared<Circle>(20.0, 0.015);
  const auto c = los(path, LOSMode::ALOS);
  const SimulationResult r = simulate(kPaper, path, c, 300.0, 5.0,
                                      InitialCondition::from_pose_error(Vector3(0.0, 2.0, 0.3)));
  const std::size_t tau = index_of(*c, "tau");
  double last_tau = -1e300;
  for (const Sample& s : r.samples) {
    // Brute force: the nearest of dense samples of the path time around the state.
    const double t_c = s.controller_state[tau];
    double best = t_c, best_d = 1e300;
    for (int k = -20000; k <= 20000; ++k) {
      const double tt = t_c + k * 1e-3;
      const PathDerivatives D = path->evaluate(tt);
      const double d = std::hypot(s.state[0] - D(0, 0), s.state[1] - D(1, 0));
      if (d < best_d) best_d = d, best = tt;
    }
    // Path speed 0.3 m/s: 1e-3 s of grid is 3e-4 m of path; the state agrees to that grid.
    EXPECT_NEAR(t_c, best, 1.5e-3) << "t = " << s.t;
    const PathDerivatives D = path->evaluate(t_c);
    const Eigen::Vector2d d(s.state[0] - D(0, 0), s.state[1] - D(1, 0));
    EXPECT_NEAR(d.dot(D.col(1)), 0.0, 1e-6) << "t = " << s.t;  // f = (p - c).c' = 0
    EXPECT_GT(t_c, last_tau);                                  // moving forward
    last_tau = t_c;
  }
}

TEST(LOSController, InitialStateIsTheGlobalClosestPoint) {
  const PathPtr path = line();
  const auto c = los(path, LOSMode::ILOS);
  State s;
  s << 30.0, 15.0, 1.0, 0.1, 0.0, 0.02;
  std::vector<double> xc(static_cast<std::size_t>(c->state_size()), -1.0);
  c->initial_state(0.0, s, ReferencePoint{}, xc.data());
  // Along-line distance of (30, 15) from the start (1, -2), over the speed.
  const double along = (29.0 * std::cos(kHeading) + 17.0 * std::sin(kHeading)) / kSpeed;
  EXPECT_NEAR(xc[0], along, 1e-9 * along);
  EXPECT_EQ(xc[1], 1.0);   // psi_f = psi
  EXPECT_EQ(xc[2], 0.02);  // r_f = r
  for (std::size_t i = 3; i < xc.size(); ++i) EXPECT_EQ(xc[i], 0.0);
}

TEST(LOSController, SnapshotRestoreReproducesTheRun) {
  const auto c = los(line(), LOSMode::ALOS);
  const SimulationSetup setup = in_cross_current(0.05);
  ClosedLoopStepper a(kPaper, line(), c, three_m_left(), setup);
  a.advance_to(50.0);
  const ClosedLoopStepper::Snapshot snap = a.save();
  ASSERT_EQ(snap.controller.size(), 7u);
  a.advance_to(200.0);
  const Sample first = a.sample();
  ClosedLoopStepper b(kPaper, line(), c, InitialCondition::on_reference(), setup);
  b.restore(snap);
  EXPECT_EQ(b.controller_state(), snap.controller);
  b.advance_to(200.0);
  const Sample second = b.sample();
  // Two runs that differ by one restart: a global error of ~100 local tolerances of the
  // largest states (tau ~ 200 s, positions ~ 60 m; rtol 1e-8).
  for (std::size_t i = 0; i < first.controller_state.size(); ++i)
    EXPECT_NEAR(first.controller_state[i], second.controller_state[i], 100 * 1e-8 * 200.0);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(first.state[i], second.state[i], 100 * 1e-8 * 60.0);
  // A snapshot without the controller states is rejected, naming it.
  ClosedLoopStepper::Snapshot bad = snap;
  bad.controller.pop_back();
  try {
    b.restore(bad);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(contains(e.what(), "snapshot.controller")) << e.what();
  }
  // The ALOS snapshot into an ILOS stepper (also 7 states, the last one y_int, not
  // beta_hat): rejected by the recorded names; without names (unknown) it is not checked.
  EXPECT_EQ(snap.controller_names, c->state_names());
  ClosedLoopStepper ilos(kPaper, line(), los(line(), LOSMode::ILOS), three_m_left(), setup);
  try {
    ilos.restore(snap);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.parameter(), "snapshot");
    EXPECT_TRUE(contains(e.what(), "beta_hat") && contains(e.what(), "y_int")) << e.what();
  }
  ClosedLoopStepper::Snapshot unnamed = snap;
  unnamed.controller_names.clear();
  EXPECT_NO_THROW(ilos.restore(unnamed));
  // The same for the tracker's snapshots.
  TrackerStepper tr_alos(line(), c), tr_ilos(line(), los(line(), LOSMode::ILOS));
  tr_alos.set_measured_state(a.state());
  tr_ilos.set_measured_state(a.state());
  EXPECT_THROW(tr_ilos.restore(tr_alos.save()), InvalidArgument);
  EXPECT_NO_THROW(tr_alos.restore(tr_alos.save()));
}

TEST(LOSController, ActuatorLimitsHoldAndItStillConverges) {
  const auto c = los(line(), LOSMode::ILOS, ActuatorLimits{20.0, 2.0});
  const SimulationResult r =
      simulate(kPaper, line(), c, 1500.0, 1.0, three_m_left(), in_cross_current(0.05));
  double peak_u = 0, peak_r = 0;
  for (const Sample& s : r.samples) {
    peak_u = std::max(peak_u, std::abs(s.forces.F_u));
    peak_r = std::max(peak_r, std::abs(s.forces.F_r));
  }
  EXPECT_LE(peak_u, 20.0);
  EXPECT_LE(peak_r, 2.0);
  EXPECT_EQ(peak_r, 2.0);  // the limit is reached
  EXPECT_LT(std::abs(line_cross_track(r.samples.back().state)), 1e-3);
}

TEST(LOSController, TrackerStepperIntegratesTheStates) {
  const auto c = los(line(), LOSMode::LOS);
  TrackerStepper tr(line(), c);
  State s;
  s << 1.0, 1.0, kHeading, 0.0, 0.0, 0.0;
  EXPECT_THROW(tr.advance_to(1.0), InvalidArgument);
  tr.set_measured_state(s);
  const double tau0 = tr.controller_state()[0];
  tr.advance_to(1.0);
  // Held measurement at rest: tau' = k_tau f / |c'|^2 with f = 0: tau stays.
  EXPECT_NEAR(tr.controller_state()[0], tau0, 1e-9);
  const Sample out = tr.respond(s);
  EXPECT_EQ(out.controller_state.size(), 6u);
  EXPECT_TRUE(std::isfinite(out.forces.F_u));
}

TEST(LOSController, BadInput) {
  const auto expect_names = [](const std::function<void()>& f, const std::string& name) {
    try {
      f();
      FAIL() << "expected InvalidArgument naming " << name;
    } catch (const InvalidArgument& e) {
      EXPECT_TRUE(contains(e.what(), name)) << e.what();
    }
  };
  expect_names([] { LOSController(kPaper, nullptr); }, "path");
  expect_names([] { LOSController(kPaper, line(), LOSMode::LOS, 0.0); }, "lookahead_distance");
  expect_names([] { LOSController(kPaper, line(), LOSMode::LOS, 5.0, -0.1); }, "U_d");
  expect_names(
      [] {
        LOSGains g;
        g.omega_f = std::nan("");
        LOSController(kPaper, line(), LOSMode::LOS, 5.0, std::nullopt, g);
      },
      "omega_f");
  expect_names([] { parse_los_mode("pid"); }, "mode");
  // A path without closest_point.
  const PathPtr fn = std::make_shared<FunctionPath>([](double t) {
    PathDerivatives d = PathDerivatives::Zero();
    d(0, 0) = t;
    d(0, 1) = 1.0;
    return d;
  });
  expect_names([&] { LOSController(kPaper, fn); }, "path");
}
