// Closed-loop simulation (simulator.hpp, docs/theory.md#controllers and
// docs/theory.md#simulation): the paper scenario with both
// controllers, starting on the reference, the figure-eight, model mismatch and constant
// disturbances against the analytic steady offset, initial-condition forms, solver
// settings.
#include "checked_values.hpp"
#include "test_helpers.hpp"

#include <Eigen/LU>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

const VehicleParams kPaper = VehicleParams::paper();
const double kHorizon = checked("paper_scenario", "t_end");  // one full circle, 628.3185 s
const double kDt = checked("paper_scenario", "dt");
// The look-ahead controller's convergence: every error below kSettleBound from kSettleTime
// on, forces within kForceTol of the open-loop ones at kForceTime.
const double kSettleTime = checked("paper_scenario", "settle_time");
const double kSettleBound = checked("paper_scenario", "settle_bound");
const double kForceTime = checked("paper_scenario", "force_time");
const double kForceTol = checked("paper_scenario", "force_abs_tol");
const double kFu = checked("paper_circle", "F_uR");
const double kFr = checked("paper_circle", "F_rR");

std::shared_ptr<const InverseDynamicsController> look_ahead(const VehicleParams& p = kPaper) {
  return std::make_shared<InverseDynamicsController>(p, Vector2(25, 25), Vector2(5, 5), 1.0);
}
std::shared_ptr<const PaperInverseDynamicsController> paper_literal() {
  return std::make_shared<PaperInverseDynamicsController>(kPaper, Vector3(25, 25, 25),
                                                          Vector3(5, 5, 5));
}
/// docs/paper.md#paper-scenario: x_e = 0.5 m, y_e = 1 m, psi_e = 1 rad, at rest.
Vector3 paper_pose_error() {
  const std::vector<double> e = checked_vector("paper_scenario", "initial_error");
  return Vector3(e.at(0), e.at(1), e.at(2));
}
InitialCondition paper_start() { return InitialCondition::from_pose_error(paper_pose_error()); }
/// The state that start is (x, y, psi, u, v, r).
State paper_state() {
  const std::vector<double> s = checked_vector("paper_scenario", "initial_state");
  return state(s.at(0), s.at(1), s.at(2), s.at(3), s.at(4), s.at(5));
}

double max_error_after(const SimulationResult& r, int i, double t_from) {
  double m = 0;
  for (const Sample& s : r.samples)
    if (s.t >= t_from) m = std::max(m, std::abs(s.errors[i]));
  return m;
}

Eigen::Matrix2d rot(double a) {
  Eigen::Matrix2d R;
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return R;
}

/// Look-ahead point error e_p = p - p_R of a sample (controller's L).
Vector2 point_error(const Sample& s, double L) {
  const Vector2 p = s.state.head<2>() + L * Vector2(std::cos(s.state[2]), std::sin(s.state[2]));
  const Vector2 pR = Vector2(s.reference.x, s.reference.y) +
                     L * Vector2(std::cos(s.reference.psi), std::sin(s.reference.psi));
  return p - pR;
}

/// Steady point error predicted for a constant body-frame acceleration defect d (actual
/// minus commanded, in the look-ahead point's body coordinates). With e = R(psi) eta and a
/// relative equilibrium (eta, r constant), e'' + K_D e' + K_P e = R(psi) d becomes
///     [(K_P - r^2) I + K_D r J] eta = d,   J = [[0, -1], [1, 0]].
Vector2 predicted_point_error(const Sample& s, const Vector2& d, double kp, double kd) {
  const double r = s.state[5];
  Eigen::Matrix2d M;
  M << kp - r * r, -kd * r, kd * r, kp - r * r;
  return rot(s.state[2]) * (M.inverse() * d);
}

/// The paper scenario with each controller, run once per test program.
class PaperScenarioRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    la_ = new SimulationResult(
        simulate(kPaper, circle(), look_ahead(), kHorizon, kDt, paper_start()));
    pl_ = new SimulationResult(
        simulate(kPaper, circle(), paper_literal(), kHorizon, kDt, paper_start()));
  }
  static void TearDownTestSuite() {
    delete la_;
    delete pl_;
    la_ = pl_ = nullptr;
  }
  static SimulationResult* la_;
  static SimulationResult* pl_;
};
SimulationResult* PaperScenarioRun::la_ = nullptr;
SimulationResult* PaperScenarioRun::pl_ = nullptr;

}  // namespace

TEST_F(PaperScenarioRun, GridAndInitialState) {
  const SimulationResult& r = *la_;
  // 0, 0.1, ..., 628.3, and t_end = 628.3185...
  ASSERT_EQ(double(r.samples.size()), checked("paper_scenario", "n_samples"));
  EXPECT_EQ(r.samples.front().t, 0.0);
  EXPECT_EQ(r.samples.back().t, kHorizon);
  EXPECT_NEAR(r.samples[1234].t, 123.4, 1e-12);
  // docs/paper.md#paper-scenario: the state (0.5, 11, 0.9785949122665, 0, 0, 0).
  const State s0 = r.samples.front().state;
  const State want = paper_state();
  const double state_tol = checked("paper_scenario", "initial_state_abs_tol");
  EXPECT_NEAR(s0[0], want[0], 1e-15);
  EXPECT_NEAR(s0[1], want[1], 1e-15);
  EXPECT_NEAR(s0[2], want[2], state_tol);
  EXPECT_EQ(s0.tail<3>(), Vector3::Zero());
  EXPECT_EQ(want.tail<3>(), Vector3::Zero());
  // ...whose errors are (0.5, 1, 1, -u_R, -v_R, -r_R) (the paper lists the opposite signs).
  const State e0 = r.samples.front().errors;
  const Vector3 pose = paper_pose_error();
  EXPECT_NEAR(e0[0], pose[0], 1e-15);
  EXPECT_NEAR(e0[1], pose[1], 1e-15);
  EXPECT_NEAR(e0[2], pose[2], 1e-15);
  EXPECT_NEAR(e0[3], -checked("paper_circle", "u_R"), 1e-12);
  EXPECT_NEAR(e0[4], -checked("paper_circle", "v_R"), 1e-12);
  EXPECT_NEAR(e0[5], -checked("paper_circle", "r_R"), 1e-12);
  // One CVODE problem, interpolated output: no restart on the 6285-point grid.
  EXPECT_EQ(r.stats.restarts, 0);
  EXPECT_GT(r.stats.steps, 100);
  EXPECT_GE(r.stats.rhs_evaluations, r.stats.steps);
}

TEST_F(PaperScenarioRun, LookAheadEveryErrorBelow1e4AfterOneHundredSeconds) {
  const char* names[] = {"x_e", "y_e", "psi_e", "u_e", "v_e", "r_e"};
  for (int i = 0; i < 6; ++i) {
    const double m = max_error_after(*la_, i, kSettleTime);
    EXPECT_LT(m, kSettleBound) << names[i];
    EXPECT_TRUE(std::isfinite(m));
  }
  // It does converge from a real initial error (not vacuous): 0.7 m left at 10 s.
  EXPECT_GT(position_error(sample_at(*la_, 10.0)), 0.1);
  // Forces settle at the open-loop forces (within 1e-4 N, N m at t = 600 s).
  const Sample& s = sample_at(*la_, kForceTime);
  EXPECT_NEAR(s.t, kForceTime, 1e-9);
  EXPECT_NEAR(s.forces.F_u, s.reference.F_u, kForceTol);
  EXPECT_NEAR(s.forces.F_r, s.reference.F_r, kForceTol);
  EXPECT_NEAR(s.forces.F_u, kFu, kForceTol);
  EXPECT_NEAR(s.forces.F_r, kFr, kForceTol);
}

TEST_F(PaperScenarioRun, LookAheadInitialForcePeaks) {
  // docs/paper.md#paper-scenario: peaks of about 8.4 kN and 2.0 kN m in the first second
  // (they are at t = 0, from the start at rest with 1.1 m, 1 rad error). Quoted to two
  // digits.
  double Fu = 0, Fr = 0;
  for (const Sample& s : la_->samples)
    if (s.t <= checked("paper_scenario", "peak_window")) {
      Fu = std::max(Fu, std::abs(s.forces.F_u));
      Fr = std::max(Fr, std::abs(s.forces.F_r));
    }
  EXPECT_NEAR(Fu, checked("paper_scenario", "peak_F_u"),
              checked("paper_scenario", "peak_F_u_abs_tol"));
  EXPECT_NEAR(Fr, checked("paper_scenario", "peak_F_r"),
              checked("paper_scenario", "peak_F_r_abs_tol"));
}

TEST_F(PaperScenarioRun, PaperLiteralPositionErrorDoesNotConverge) {
  // docs/theory.md#controllers: |(x_e, y_e)| = 1.46 m at 10 s and 1.67 m at 600 s, slowly
  // growing,
  // psi_e -> 0. Printed to three digits: +-0.005 m is the rounding interval. (Measured:
  // 1.46306 m and 1.67057 m.) What happens: heading and yaw rate lock onto the reference
  // within seconds, and with psi_e = r_e = 0 the sway row (dropped, unactuated) leaves the
  // cross-track error without a restoring force: the vehicle circles inside the reference
  // circle, radius 8.54 m at 10 s shrinking to 8.33 m at 600 s, at the surge speed that
  // radius needs (u = |r| x radius, u_e = -0.0167 m/s at 600 s). The error is almost all
  // radial (along-track part ~0.03 m).
  const double quoted_tol = checked("paper_literal", "position_error_abs_tol");
  EXPECT_NEAR(position_error(sample_at(*pl_, 10.0)), checked("paper_literal", "position_error_10s"),
              quoted_tol);
  EXPECT_NEAR(position_error(sample_at(*pl_, 600.0)),
              checked("paper_literal", "position_error_600s"), quoted_tol);
  EXPECT_NEAR(position_error(pl_->samples.back()), checked("paper_literal", "position_error_t_end"),
              quoted_tol);
  for (double t : {10.0, 300.0, 600.0}) {
    const Sample& s = sample_at(*pl_, t);
    const double radius = s.state.head<2>().norm();
    EXPECT_LT(radius, 10.0) << t;
    // radial deficit = position error, up to the along-track part (0.03^2 / 3.3 ~ 3e-4 m)
    EXPECT_NEAR(10.0 - radius, position_error(s), 2e-3) << t;
    EXPECT_NEAR(s.state[3], std::abs(s.state[5]) * radius, 1e-3 * s.state[3]) << t;
  }
  // Slowly growing: monotone from 50 s on, by ~0.03 m per 100 s.
  double last = 0;
  for (double t = 50; t <= 600; t += 50) {
    const double e = position_error(sample_at(*pl_, t));
    EXPECT_GT(e, last) << t;
    last = e;
  }
  const double growth =
      position_error(sample_at(*pl_, 600.0)) - position_error(sample_at(*pl_, 100.0));
  EXPECT_GT(growth, 0.1);
  EXPECT_LT(growth, 0.2);
  // The heading converges (to the solver's noise).
  EXPECT_LT(max_error_after(*pl_, 2, 50.0), 1e-8);
  EXPECT_LT(max_error_after(*pl_, 5, 50.0), 1e-8);
  // And the look-ahead controller, same start, is at ~1e-6 m by then: the difference is
  // the law, not the set-up.
  EXPECT_LT(position_error(sample_at(*la_, 600.0)), 1e-5);
}

TEST(ClosedLoop, OnReferenceBothControllersGiveOpenLoopForcesAndStay) {
  // docs/theory.md#controllers: exactly on the reference, the forces at t0 are
  // (F_uR, F_rR) to 1e-9 relative, and over 600 s the position error stays below 1e-6 m
  // (look-ahead) and 1e-5 m (paper-literal, no restoring force on the position: its drift
  // is the integrated solver error). Measured: ~1e-8 m (circle), 2e-8 / 3e-7 m
  // (figure-eight).
  const double rel = checked("on_reference", "open_loop_force_rel_tol");
  const std::vector<std::pair<ControllerPtr, double>> cases = {
      {look_ahead(), checked("on_reference", "position_error_look_ahead")},
      {paper_literal(), checked("on_reference", "position_error_paper_literal")}};
  for (const auto& [ctrl, bound] : cases) {
    for (const PathPtr& path : {circle(), figure_eight(0.3)}) {
      const SimulationResult r =
          simulate(kPaper, path, ctrl, checked("on_reference", "horizon"), 0.1);
      const Sample& s0 = r.samples.front();
      EXPECT_EQ(s0.errors, State::Zero()) << ctrl->repr();
      EXPECT_TRUE(near_rel(s0.forces.F_u, s0.reference.F_u, rel)) << ctrl->repr();
      EXPECT_TRUE(near_rel(s0.forces.F_r, s0.reference.F_r, rel)) << ctrl->repr();
      double worst = 0;
      for (const Sample& s : r.samples) worst = std::max(worst, position_error(s));
      EXPECT_LT(worst, bound) << ctrl->repr() << " on " << path->repr();
    }
  }
  // On the paper circle the forces are the checked values.
  const SimulationResult r = simulate(kPaper, circle(), look_ahead(), 10.0, 1.0);
  EXPECT_TRUE(near_rel(r.samples.front().forces.F_u, kFu, rel));
  EXPECT_TRUE(near_rel(r.samples.front().forces.F_r, kFr, rel));
}

TEST(ClosedLoop, LookAheadConvergesOnTheFigureEight) {
  const SimulationResult r =
      simulate(kPaper, std::make_shared<FigureEight>(), look_ahead(), kHorizon, kDt, paper_start());
  for (int i = 0; i < 6; ++i) EXPECT_LT(max_error_after(r, i, kSettleTime), kSettleBound) << i;
  const Sample& s = sample_at(r, kForceTime);
  EXPECT_NEAR(s.forces.F_u, s.reference.F_u, kForceTol);
  EXPECT_NEAR(s.forces.F_r, s.reference.F_r, kForceTol);
  EXPECT_GT(position_error(sample_at(r, 5.0)), 0.1);
}

TEST(ClosedLoop, ModelMismatchStaysBoundedWithThePredictedSteadyOffset) {
  // Plant m22 +10 % (291.5 kg), controller and reference with the paper's parameters.
  // The commanded accelerations are then missed by (actual - commanded)
  //   du' = (m22p - m22) v r / m11,  dv' = v'_plant - v'_model,  dr' = -(m22p - m22) u v / m33,
  // and the look-ahead point's error obeys e'' + K_D e' + K_P e = R(psi) (du', dv' + L dr').
  // On the circle the loop settles into a relative equilibrium (v' = 0, so dv' = 0) with a
  // constant point error in the body frame: predicted_point_error() (derivation there).
  // Magnitude: |d| ~ L |dr'| = 26.5 * 0.1 * 0.00214 / 80 = 7.1e-5 m/s^2, so |e_p| ~
  // |d| / K_P = 2.84e-6 m: small, nonzero, reported (not hidden by the controller).
  VehicleParams plant = kPaper;
  plant.m22 *= 1.1;
  SimulationSetup setup;
  setup.solver.rtol = 1e-10;  // the offset is ~3e-6 m: keep the solver's error ~1e-10 m
  setup.solver.atol = 1e-12;
  const SimulationResult r =
      simulate(plant, circle(), look_ahead(), kHorizon, 0.1, paper_start(), setup);
  double worst = 0;
  for (const Sample& s : r.samples) {
    ASSERT_TRUE(s.state.allFinite() && s.errors.allFinite()) << s.t;
    worst = std::max(worst, position_error(s));
  }
  EXPECT_LT(worst, 1.2);  // never worse than the initial 1.118 m
  const Vehicle model(kPaper), real(plant);
  for (double t : {400.0, 600.0}) {
    const Sample& s = sample_at(r, t);
    const Vector3 nu = s.state.tail<3>();
    const Vector3 defect = real.accelerations(nu, s.forces) - model.accelerations(nu, s.forces);
    const Vector2 d(defect[0], defect[1] + 1.0 * defect[2]);
    const Vector2 e = point_error(s, 1.0);
    const Vector2 pred = predicted_point_error(s, d, 25.0, 5.0);
    // Prediction exact at the relative equilibrium (transient ~e^{-0.15 t}, gone), solver
    // error ~1e-10 m against 2.8e-6 m: 1e-3 relative.
    EXPECT_LT((e - pred).norm(), 1e-3 * pred.norm()) << "t = " << t;
    EXPECT_NEAR(pred.norm(), 2.84e-6, 0.03e-6);
    // The vehicle's own position error: measured 2.85e-6 m; the heading offset is tiny
    // (steady sway v is independent of m22 on a circle), so it equals the point's.
    EXPECT_NEAR(position_error(s), pred.norm(), 0.05 * pred.norm());
    EXPECT_GT(position_error(s), 2e-6);  // 100x the matched loop's solver floor
  }
  // Mismatch on the figure-eight (v' != 0 there): bounded, errors of order 1e-4 reported.
  const SimulationResult f =
      simulate(plant, std::make_shared<FigureEight>(), look_ahead(), kHorizon, 0.1, paper_start());
  double fmax = 0;
  for (const Sample& s : f.samples) {
    ASSERT_TRUE(s.state.allFinite()) << s.t;
    if (s.t >= 100) fmax = std::max(fmax, position_error(s));
  }
  EXPECT_GT(fmax, 1e-5);  // measured 2.2e-4 m: the mismatch shows
  EXPECT_LT(fmax, 1e-3);
}

TEST(ClosedLoop, ConstantDisturbanceGivesTheAnalyticSteadyOffset) {
  // Matched plant, constant body disturbance (X, Y, N) = (10 N, 5 N, 2 N m), unknown to
  // the controller. The commanded accelerations are missed by exactly
  //   du' = X / m11,  dv' = Y / m22,  dr' = N / m33
  // (the controller's model is the plant's), so the point error obeys
  // e'' + K_D e' + K_P e = R(psi) d with d = (X/m11, Y/m22 + L N/m33) and settles at
  // predicted_point_error(): |e_p| ~ |d| / K_P = 0.064 / 25 = 2.6e-3 m. X > 0 pushes the
  // point ahead (eta_x > 0).
  const Vector3 dist(10.0, 5.0, 2.0);
  const SimulationResult r = simulate(kPaper, circle(), look_ahead(), kHorizon, 0.1, paper_start(),
                                      SimulationSetup{}, Disturbance(dist));
  const Vector2 d(dist[0] / kPaper.m11, dist[1] / kPaper.m22 + 1.0 * dist[2] / kPaper.m33);
  for (double t : {300.0, 600.0}) {
    const Sample& s = sample_at(r, t);
    EXPECT_EQ(s.disturbance, dist);
    const Vector2 e = point_error(s, 1.0);
    const Vector2 pred = predicted_point_error(s, d, 25.0, 5.0);
    // Exact at the relative equilibrium; solver error ~1e-8 m against 2.6e-3 m.
    EXPECT_LT((e - pred).norm(), 1e-5 * pred.norm()) << "t = " << t;
    EXPECT_NEAR(pred.norm(), d.norm() / 25.0, 0.01 * d.norm() / 25.0);
    const Vector2 eta = rot(-s.state[2]) * e;  // body frame
    EXPECT_GT(eta[0], 0.0);
    EXPECT_GT(eta[1], 0.0);
  }
  // Without the disturbance there is no offset: the offset is the disturbance's.
  const SimulationResult clean =
      simulate(kPaper, circle(), look_ahead(), 600.0, 1.0, paper_start());
  EXPECT_LT(point_error(sample_at(clean, 600.0), 1.0).norm(), 1e-6);
}

TEST(ClosedLoop, FunctionDisturbanceEqualsConstant) {
  const Vector3 dist(10.0, 5.0, 2.0);
  const SimulationResult a = simulate(kPaper, circle(), look_ahead(), 100.0, 1.0, paper_start(),
                                      SimulationSetup{}, Disturbance(dist));
  const SimulationResult b =
      simulate(kPaper, circle(), look_ahead(), 100.0, 1.0, paper_start(), SimulationSetup{},
               Disturbance(DisturbanceFunction([dist](double) { return dist; })));
  for (std::size_t i = 0; i < a.samples.size(); ++i)
    for (int j = 0; j < 6; ++j) EXPECT_EQ(a.samples[i].state[j], b.samples[i].state[j]);
  // A time-varying one acts: a surge push during [10, 20] s only.
  const SimulationResult c =
      simulate(kPaper, circle(), look_ahead(), 100.0, 1.0, InitialCondition::on_reference(),
               SimulationSetup{}, Disturbance(DisturbanceFunction([](double t) {
                 return Vector3(t >= 10 && t <= 20 ? 50.0 : 0.0, 0.0, 0.0);
               })));
  EXPECT_LT(position_error(sample_at(c, 9.0)), 1e-6);
  EXPECT_GT(position_error(sample_at(c, 15.0)), 1e-3);
  EXPECT_EQ(sample_at(c, 15.0).disturbance[0], 50.0);
  EXPECT_LT(position_error(sample_at(c, 100.0)), 1e-4);  // recovers afterwards
}

TEST(ClosedLoop, InitialConditionForms) {
  ReferenceGenerator gen(kPaper, circle());
  const ReferencePoint ref = gen.at(0.0);
  const State on = on_reference(ref);
  EXPECT_EQ(InitialCondition::on_reference().resolve(ref), on);
  const State rest = InitialCondition::from_pose_error(paper_pose_error()).resolve(ref);
  EXPECT_TRUE(rest.isApprox(paper_state(), 1e-12));
  const State refvel =
      InitialCondition::from_pose_error(paper_pose_error(), InitialCondition::Velocity::Reference)
          .resolve(ref);
  EXPECT_EQ(refvel.tail<3>(), on.tail<3>());
  EXPECT_EQ(refvel.head<3>(), rest.head<3>());
  const State given = InitialCondition::from_pose_error(
                          Vector3(0, 0, 0), InitialCondition::Velocity::Given, Vector3(1, 2, 3))
                          .resolve(ref);
  EXPECT_EQ(given, state(on[0], on[1], on[2], 1, 2, 3));
  // Six errors, with the velocity errors of a vehicle at rest, is the rest start.
  const State six =
      InitialCondition::from_errors(state(0.5, 1.0, 1.0, -ref.u, -ref.v, -ref.r)).resolve(ref);
  EXPECT_LT((six - rest).cwiseAbs().maxCoeff(), 1e-15);
  const State abs = state(1, 2, 3, 4, 5, 6);
  EXPECT_EQ(InitialCondition::from_state(abs).resolve(ref), abs);
  // The forms give the same simulation.
  const SimulationResult a = simulate(kPaper, circle(), look_ahead(), 20.0, 1.0, paper_start());
  const SimulationResult b = simulate(kPaper, circle(), look_ahead(), 20.0, 1.0,
                                      InitialCondition::from_state(paper_state()));
  for (std::size_t i = 0; i < a.samples.size(); ++i)
    EXPECT_LT((a.samples[i].state - b.samples[i].state).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(ClosedLoop, BdfAndPaperFormulationAgreeWithTheDefault) {
  // Same paper scenario, BDF instead of Adams, and the paper reference formulation: both
  // at rtol 1e-8, atol 1e-10; the solutions differ by the two runs' global errors,
  // ~100 (rtol |y| + atol) = 1e-5 for |x|, |y| ~ 10 m.
  const SimulationResult a = simulate(kPaper, circle(), look_ahead(), 200.0, 1.0, paper_start());
  SimulationSetup bdf;
  bdf.solver.method = Method::BDF;
  const SimulationResult b =
      simulate(kPaper, circle(), look_ahead(), 200.0, 1.0, paper_start(), bdf);
  SimulationSetup pap;
  pap.formulation = Formulation::Paper;
  const SimulationResult c =
      simulate(kPaper, circle(), look_ahead(), 200.0, 1.0, paper_start(), pap);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    EXPECT_LT((a.samples[i].state - b.samples[i].state).cwiseAbs().maxCoeff(), 1e-5) << i;
    EXPECT_LT((a.samples[i].state - c.samples[i].state).cwiseAbs().maxCoeff(), 1e-5) << i;
  }
  EXPECT_GT(b.stats.nonlinear_iterations, 0);
}

TEST(ClosedLoop, ActuatorLimitsAreHonouredInTheLoop) {
  ActuatorLimits lim;
  lim.F_u_max = 500.0;
  lim.F_r_max = 100.0;
  const auto ctrl =
      std::make_shared<InverseDynamicsController>(kPaper, Vector2(25, 25), Vector2(5, 5), 1.0, lim);
  const SimulationResult r = simulate(kPaper, circle(), ctrl, 300.0, 0.1, paper_start());
  bool saturated = false;
  for (const Sample& s : r.samples) {
    EXPECT_LE(std::abs(s.forces.F_u), 500.0);
    EXPECT_LE(std::abs(s.forces.F_r), 100.0);
    saturated = saturated || std::abs(s.forces.F_u) == 500.0;
    ASSERT_TRUE(s.state.allFinite());
  }
  EXPECT_TRUE(saturated);
  // Saturation slows the start but the loop still converges on the circle.
  EXPECT_LT(position_error(r.samples.back()), 1e-3);
}

TEST(ClosedLoop, NonZeroStartTime) {
  SimulationSetup setup;
  setup.t0 = 100.0;
  const SimulationResult r =
      simulate(kPaper, circle(), look_ahead(), 110.0, 0.5, InitialCondition::on_reference(), setup);
  ASSERT_EQ(r.samples.size(), 21u);
  EXPECT_EQ(r.samples.front().t, 100.0);
  EXPECT_EQ(r.samples.back().t, 110.0);
  EXPECT_NEAR(r.samples.front().state[0], 10 * std::sin(1.0), 1e-14);
  // On the reference: the 1e-6 m bound (the solver may commit local errors up to
  // rtol |y| = 1e-7 m on |y| ~ 10 m; measured 4e-7 m transient after t0 = 100 s, damped).
  const double bound = checked("on_reference", "position_error_look_ahead");
  for (const Sample& smp : r.samples) EXPECT_LT(position_error(smp), bound) << smp.t;
}

TEST(ClosedLoop, StreamingSimulateHandsOverTheSameSamplesInOrder) {
  // simulate(sink, ...) is the run simulate(...) stores: same samples bit for bit, in time
  // order, and the same statistics.
  const SimulationResult stored =
      simulate(kPaper, circle(), look_ahead(), 60.0, 0.5, paper_start());
  std::vector<Sample> seen;
  const SolverStats stats = simulate([&seen](const Sample& s) { seen.push_back(s); }, kPaper,
                                     circle(), look_ahead(), 60.0, 0.5, paper_start());
  ASSERT_EQ(seen.size(), stored.samples.size());
  EXPECT_EQ(seen.size(), time_grid(0.0, 60.0, 0.5).size());
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].t, stored.samples[i].t);
    EXPECT_EQ(seen[i].state, stored.samples[i].state);
    EXPECT_EQ(seen[i].errors, stored.samples[i].errors);
    EXPECT_EQ(seen[i].forces.F_u, stored.samples[i].forces.F_u);
    EXPECT_EQ(seen[i].reference.F_r, stored.samples[i].reference.F_r);
  }
  EXPECT_EQ(stats.steps, stored.stats.steps);
  EXPECT_EQ(stats.rhs_evaluations, stored.stats.rhs_evaluations);
  // A sink that throws ends the run with its exception; a null sink is a bad argument.
  int calls = 0;
  EXPECT_THROW(simulate(
                   [&calls](const Sample& s) {
                     ++calls;
                     if (s.t >= 10.0) throw std::runtime_error("enough");
                   },
                   kPaper, circle(), look_ahead(), 60.0, 0.5, paper_start()),
               std::runtime_error);
  EXPECT_EQ(calls, 21);
  EXPECT_TRUE(throws_invalid(
      [] { simulate(SampleSink{}, kPaper, circle(), look_ahead(), 60.0, 0.5); }, "sink"));
}

namespace {
/// Two Samples hold the same numbers, bit for bit.
void expect_same_sample(const Sample& a, const Sample& b) {
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.forces.F_u, b.forces.F_u);
  EXPECT_EQ(a.forces.F_r, b.forces.F_r);
  EXPECT_EQ(a.errors, b.errors);
  EXPECT_EQ(a.disturbance, b.disturbance);
  EXPECT_EQ(a.relative_velocity, b.relative_velocity);
  EXPECT_EQ(a.current, b.current);
  EXPECT_EQ(a.controller_state, b.controller_state);
  for (const ReferenceSignal& f : reference_signals())
    EXPECT_EQ(a.reference.*(f.member), b.reference.*(f.member)) << f.name;
}
}  // namespace

TEST(SimulateGrid, StoredIntegratedVectorsGiveTheRunsSamplesAfterwards) {
  // The derived signals of a stored result: sample_at() of the integrated vectors a
  // simulate_grid() sink stored, evaluated after the run, equals the samples simulate()
  // streamed during it; core_at() the fields the metrics read. A current, a disturbance
  // function and an inertial force, and a controller with internal states.
  SimulationSetup setup;
  setup.current = std::make_shared<ConstantCurrent>(0.1, 0.5);
  setup.known_current = setup.current;
  const Disturbance d([](double t) { return Vector3(0.5 * std::sin(0.3 * t), -0.2, 0.01 * t); },
                      InertialForce{3.0, -1.0});
  const ControllerPtr los = std::make_shared<LOSController>(kPaper, circle());
  for (const ControllerPtr& ctrl : {ControllerPtr(look_ahead()), los}) {
    std::vector<Sample> streamed;
    simulate([&streamed](const Sample& s) { streamed.push_back(s); }, kPaper, circle(), ctrl, 30.0,
             0.5, paper_start(), setup, d);
    std::vector<double> t, y;
    int size = 0;
    const std::unique_ptr<ClosedLoopStepper> run = simulate_grid(
        [&](const ClosedLoopStepper& st) {
          t.push_back(st.time());
          size = st.size();
          y.insert(y.end(), st.integrated(), st.integrated() + st.size());
        },
        kPaper, circle(), ctrl, 30.0, 0.5, paper_start(), setup, d);
    ASSERT_EQ(t.size(), streamed.size());
    EXPECT_EQ(size, ClosedLoopStepper::kSize + ctrl->state_size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double* yi = &y[i * std::size_t(size)];
      const Sample later = run->sample_at(t[i], yi);
      expect_same_sample(later, streamed[i]);
      const ClosedLoopStepper::Core core = run->core_at(t[i], yi);
      EXPECT_EQ(core.state, later.state);
      EXPECT_EQ(core.forces.F_u, later.forces.F_u);
      EXPECT_EQ(core.forces.F_r, later.forces.F_r);
      EXPECT_EQ(core.psi_e, later.errors[2]);
      EXPECT_EQ(core.reference.psi, later.reference.psi);
      EXPECT_EQ(core.reference.x_dot, later.reference.x_dot);
    }
    EXPECT_EQ(run->stats().steps,
              simulate(kPaper, circle(), ctrl, 30.0, 0.5, paper_start(), setup, d).stats.steps);
  }
  EXPECT_TRUE(throws_invalid(
      [] { simulate_grid(StepperSink{}, kPaper, circle(), look_ahead(), 60.0, 0.5); }, "sink"));
}
