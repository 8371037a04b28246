// Controllers (controller.hpp, docs/theory.md#controllers): open-loop forces at zero error,
// each control law checked against its defining equation through the vehicle model,
// actuator limits, angle wrapping and tracking errors.
#include "checked_values.hpp"
#include "test_helpers.hpp"

#include <cmath>
#include <cstring>
#include <vector>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

const VehicleParams kPaper = VehicleParams::paper();

Eigen::Matrix2d rot(double a) {
  Eigen::Matrix2d R;
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return R;
}

/// Reference points with non-trivial accelerations: figure-eight (both formulations) and
/// the circle, at several times.
std::vector<ReferencePoint> reference_points() {
  std::vector<ReferencePoint> pts;
  // rtol 1e-12: through the curvature sign change at t = 284 s the paper formulation's
  // u_R comes within ~6e-9 relative of v_P, which the default rtol cannot resolve (it may
  // land on the spurious branch u_R = v_P, which check_solution() rejects; over many
  // output grids some runs do at rtol 1e-10 and 1e-11, none at 1e-12).
  SolverOptions o;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  for (Formulation f : {Formulation::Sideslip, Formulation::Paper}) {
    ReferenceGenerator gen(kPaper, figure_eight(0.3), f, {}, 0.0, o);
    for (double t : {0.0, 35.0, 140.0, 333.0}) pts.push_back(gen.at(t));
  }
  ReferenceGenerator c(kPaper, circle());
  pts.push_back(c.at(0.0));
  pts.push_back(c.at(200.0));
  return pts;
}

std::vector<State> perturbations() {
  return {state(0.3, -0.2, 0.1, -0.05, 0.01, 0.02), state(-1.0, 0.5, -0.8, 0.2, -0.1, -0.05),
          state(0.5, 1.0, 1.0, 0.0, 0.0, 0.0) /* "at rest" kind of error */,
          state(2.0, -3.0, 2.5, 0.4, 0.2, 0.3)};
}

}  // namespace

TEST(Controllers, OpenLoopForcesAtZeroError) {
  const InverseDynamicsController la(kPaper, Vector2(25, 25), Vector2(5, 5), 1.0);
  const InverseDynamicsController la2(kPaper, Vector2(4, 9), Vector2(1, 3), 2.5);
  const PaperInverseDynamicsController pl(kPaper, Vector3(25, 25, 25), Vector3(5, 5, 5));
  const PaperInverseDynamicsController pl2(kPaper, Vector3(1, 2, 3), Vector3(4, 5, 6));
  const double rel = checked("on_reference", "open_loop_force_rel_tol");
  for (const ReferencePoint& p : reference_points()) {
    const State s = on_reference(p);
    for (const Controller* c : std::initializer_list<const Controller*>{&la, &la2, &pl, &pl2}) {
      const Forces f = c->forces(s, p);
      // Exact inverse dynamics at zero error: only rounding (1e-9 relative,
      // docs/theory.md#controllers).
      EXPECT_TRUE(near_rel(f.F_u, p.F_u, rel)) << c->repr() << " t=" << p.t;
      EXPECT_TRUE(near_rel(f.F_r, p.F_r, rel)) << c->repr() << " t=" << p.t;
    }
    EXPECT_EQ(tracking_errors(s, p), State::Zero());
  }
}

TEST(Controllers, LookAheadPointObeysTheCommandedAcceleration) {
  // With the plant equal to the controller's model, the look-ahead point's acceleration
  // p'' = R(psi) (u' - r (v + L r), v' + L r' + r u) must equal
  // a = p_R'' + K_D (p_R' - p') + K_P (p_R - p), per axis gains. p_R and its derivatives
  // are computed here from the reference's *body* signals (p_R' = R(psi_R)(u_R, v_R + L r_R)
  // and the analogue of p''), an independent route from the controller's path-derivative
  // formulas; they agree only if the reference is consistent too.
  const Vector2 kp(25, 16), kd(5, 3);
  const double L = 1.3;
  const InverseDynamicsController ctrl(kPaper, kp, kd, L);
  EXPECT_EQ(ctrl.kp(), kp);
  EXPECT_EQ(ctrl.kd(), kd);
  EXPECT_EQ(ctrl.lookahead(), L);
  EXPECT_EQ(ctrl.params(), kPaper);
  const Vehicle plant(kPaper);
  for (const ReferencePoint& ref : reference_points()) {
    for (const State& ds : perturbations()) {
      const State s = on_reference(ref) + ds;
      const double psi = s[2], u = s[3], v = s[4], r = s[5];
      const Forces f = ctrl.forces(s, ref);
      const Vector3 acc = plant.accelerations(Vector3(u, v, r), f);
      const Vector2 p = s.head<2>() + L * Vector2(std::cos(psi), std::sin(psi));
      const Vector2 p_dot = rot(psi) * Vector2(u, v + L * r);
      const Vector2 p_ddot =
          rot(psi) * Vector2(acc[0] - r * (v + L * r), acc[1] + L * acc[2] + r * u);
      const Vector2 pR = Vector2(ref.x, ref.y) + L * Vector2(std::cos(ref.psi), std::sin(ref.psi));
      const Vector2 pR_dot = rot(ref.psi) * Vector2(ref.u, ref.v + L * ref.r);
      const Vector2 pR_ddot = rot(ref.psi) * Vector2(ref.u_dot - ref.r * (ref.v + L * ref.r),
                                                     ref.v_dot + L * ref.r_dot + ref.r * ref.u);
      const Vector2 a = pR_ddot + kd.cwiseProduct(pR_dot - p_dot) + kp.cwiseProduct(pR - p);
      // a is O(10..100) m/s^2 for these errors; rounding only (and the reference's own
      // consistency, exact to rounding): 1e-10 absolute.
      EXPECT_NEAR(p_ddot[0], a[0], 1e-10 * (1 + a.norm())) << "t=" << ref.t;
      EXPECT_NEAR(p_ddot[1], a[1], 1e-10 * (1 + a.norm())) << "t=" << ref.t;
    }
  }
}

TEST(Controllers, PaperLiteralLawKeepsSurgeAndYawRows) {
  // nu'_cmd = J(psi)^T (q''_cmd - J'(psi) nu) with
  // q''_cmd = q_R'' + K_D (q_R' - q') + K_P (q_R - q), heading error wrap(psi_R - psi);
  // the plant (same model) must realize the surge and yaw rows exactly.
  const Vector3 kp(25, 16, 9), kd(5, 4, 3);
  const PaperInverseDynamicsController ctrl(kPaper, kp, kd);
  EXPECT_EQ(ctrl.kp(), kp);
  EXPECT_EQ(ctrl.kd(), kd);
  const Vehicle plant(kPaper);
  std::vector<State> ds = perturbations();
  ds.push_back(state(0.1, 0.1, 4.0, 0.0, 0.0, 0.0));   // heading error wraps: -4 -> 2.28
  ds.push_back(state(0.1, 0.1, -3.5, 0.0, 0.0, 0.0));  // 3.5 -> -2.78
  for (const ReferencePoint& ref : reference_points()) {
    for (const State& d : ds) {
      const State s = on_reference(ref) + d;
      const double psi = s[2], u = s[3], v = s[4], r = s[5];
      const double c = std::cos(psi), sn = std::sin(psi);
      const Vector3 q_dot(u * c - v * sn, u * sn + v * c, r);
      const Vector3 e(ref.x - s[0], ref.y - s[1], std::remainder(ref.psi - psi, 2 * M_PI));
      const Vector3 qdd = Vector3(ref.x_ddot, ref.y_ddot, ref.r_dot) +
                          kd.cwiseProduct(Vector3(ref.x_dot, ref.y_dot, ref.r) - q_dot) +
                          kp.cwiseProduct(e);
      Eigen::Matrix3d J, Jd;
      J << c, -sn, 0, sn, c, 0, 0, 0, 1;
      Jd << -sn, -c, 0, c, -sn, 0, 0, 0, 0;
      Jd *= r;
      const Vector3 nu_dot_cmd = J.transpose() * (qdd - Jd * Vector3(u, v, r));
      const Vector3 acc = plant.accelerations(Vector3(u, v, r), ctrl.forces(s, ref));
      EXPECT_NEAR(acc[0], nu_dot_cmd[0], 1e-10 * (1 + qdd.norm())) << "t=" << ref.t;
      EXPECT_NEAR(acc[2], nu_dot_cmd[2], 1e-10 * (1 + qdd.norm())) << "t=" << ref.t;
    }
  }
}

TEST(Controllers, ModelParametersAreTheControllers) {
  // The controller's own parameters enter the forces: a heavier model asks for more.
  VehicleParams heavy = kPaper;
  heavy.m11 *= 2;
  heavy.m22 *= 2;
  const InverseDynamicsController a(kPaper, Vector2(25, 25), Vector2(5, 5));
  const InverseDynamicsController b(heavy, Vector2(25, 25), Vector2(5, 5));
  EXPECT_EQ(b.params(), heavy);
  ReferenceGenerator gen(kPaper, circle());
  const ReferencePoint ref = gen.at(0.0);
  const State s = on_reference(ref) + state(0.5, 1.0, 1.0, 0, 0, 0);
  EXPECT_GT(std::abs(b.forces(s, ref).F_u), 1.5 * std::abs(a.forces(s, ref).F_u));
}

TEST(Controllers, ActuatorLimitsClipSymmetrically) {
  ActuatorLimits lim;
  lim.F_u_max = 100.0;
  lim.F_r_max = 20.0;
  const InverseDynamicsController c(kPaper, Vector2(25, 25), Vector2(5, 5), 1.0, lim);
  ASSERT_TRUE(c.limits().F_u_max.has_value());
  EXPECT_EQ(*c.limits().F_u_max, 100.0);
  ReferenceGenerator gen(kPaper, circle());
  const ReferencePoint ref = gen.at(0.0);
  // The paper scenario's start asks for ~8.4 kN and ~2 kN m: clipped.
  const std::vector<double> start = checked_vector("paper_scenario", "initial_state");
  const State s =
      state(start.at(0), start.at(1), start.at(2), start.at(3), start.at(4), start.at(5));
  const Forces raw = c.unlimited_forces(s, ref);
  const Forces f = c.forces(s, ref);
  ASSERT_GT(std::abs(raw.F_u), 100.0);
  ASSERT_GT(std::abs(raw.F_r), 20.0);
  EXPECT_EQ(f.F_u, std::copysign(100.0, raw.F_u));
  EXPECT_EQ(f.F_r, std::copysign(20.0, raw.F_r));
  // Within limits nothing changes; only one limit given clips only that axis.
  EXPECT_EQ(lim.apply(Forces{-50, 5}).F_u, -50.0);
  EXPECT_EQ(lim.apply(Forces{-500, -50}).F_u, -100.0);
  EXPECT_EQ(lim.apply(Forces{-500, -50}).F_r, -20.0);
  ActuatorLimits only_u;
  only_u.F_u_max = 1.0;
  EXPECT_EQ(only_u.apply(Forces{5, 1e6}).F_r, 1e6);
  EXPECT_EQ(only_u.apply(Forces{5, 1e6}).F_u, 1.0);
  const ActuatorLimits none;
  EXPECT_EQ(none.apply(Forces{1e9, -1e9}).F_u, 1e9);
  // Paper-literal controller honours limits too.
  const PaperInverseDynamicsController p(kPaper, Vector3(25, 25, 25), Vector3(5, 5, 5), lim);
  EXPECT_LE(std::abs(p.forces(s, ref).F_u), 100.0);
  EXPECT_LE(std::abs(p.forces(s, ref).F_r), 20.0);
}

TEST(Controllers, ReprNamesClassAndParameters) {
  const InverseDynamicsController a(kPaper, Vector2(25, 16), Vector2(5, 4), 1.5);
  EXPECT_TRUE(contains(a.repr(), "InverseDynamicsController(")) << a.repr();
  EXPECT_TRUE(contains(a.repr(), "lookahead=1.5")) << a.repr();
  EXPECT_TRUE(contains(a.repr(), "16")) << a.repr();
  const PaperInverseDynamicsController b(kPaper, Vector3(1, 2, 3), Vector3(4, 5, 6));
  EXPECT_TRUE(contains(b.repr(), "PaperInverseDynamicsController(")) << b.repr();
}

TEST(Angles, WrapAngleToHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(wrap_angle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(wrap_angle(-M_PI), M_PI);  // (-pi, pi]
  EXPECT_NEAR(wrap_angle(3 * M_PI / 2), -M_PI / 2, 1e-15);
  EXPECT_NEAR(wrap_angle(-3 * M_PI / 2), M_PI / 2, 1e-15);
  EXPECT_NEAR(wrap_angle(4.0), 4.0 - 2 * M_PI, 1e-15);
  EXPECT_NEAR(wrap_angle(100.0), 100.0 - 32 * M_PI, 1e-13);
  EXPECT_NEAR(wrap_angle(-2 * M_PI + 0.1), 0.1, 1e-15);
  for (double a = -20.0; a <= 20.0; a += 0.37) {
    const double w = wrap_angle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    EXPECT_NEAR(std::remainder(w - a, 2 * M_PI), 0.0, 1e-13);
  }
}

// wrap_angle replaces the library remainder by exact steps for |a| < 3 pi: the values must
// be those of the full formula, bit for bit, on both sides of every boundary.
TEST(Angles, WrapAngleEqualsTheRemainderFormulaBitForBit) {
  const auto formula = [](double a) {
    double w = std::remainder(a, 2.0 * M_PI);
    if (w <= -M_PI) w += 2.0 * M_PI;
    return w;
  };
  std::vector<double> angles = {0.0, -0.0, 1e-300, -1e-300, 1e10, -1e10, 1e300};
  for (double b : {M_PI, 2 * M_PI, 3 * M_PI, 1001 * M_PI})
    for (double s : {1.0, -1.0}) {
      double a = s * b;
      for (int k = 0; k < 3; ++k) a = std::nextafter(a, 0.0);
      for (int k = 0; k < 7; ++k, a = std::nextafter(a, s * 1e308)) angles.push_back(a);
    }
  for (double b : {9.42, -9.42}) {  // where the exact +-2 pi step hands over to the library
    double a = b;
    for (int k = 0; k < 3; ++k) a = std::nextafter(a, 0.0);
    for (int k = 0; k < 7; ++k, a = std::nextafter(a, b * 1e300)) angles.push_back(a);
  }
  for (double a = -20.0; a <= 20.0; a += 0.013) angles.push_back(a);
  for (double a : angles) {
    const double w = wrap_angle(a), f = formula(a);
    EXPECT_EQ(std::memcmp(&w, &f, sizeof w), 0) << std::hexfloat << a << ": " << w << " vs " << f;
  }
}

TEST(Angles, TrackingErrorsWrapOnlyTheHeading) {
  ReferencePoint ref;
  ref.x = 1;
  ref.y = 2;
  ref.psi = -6.2;  // continuous, never wrapped
  ref.u = 0.1;
  ref.v = 0.01;
  ref.r = -0.01;
  const State s = state(1.5, 3.0, 0.2, 0.0, 0.0, 0.0);
  const State e = tracking_errors(s, ref);
  EXPECT_DOUBLE_EQ(e[0], 0.5);
  EXPECT_DOUBLE_EQ(e[1], 1.0);
  EXPECT_NEAR(e[2], 6.4 - 2 * M_PI, 1e-14);
  EXPECT_DOUBLE_EQ(e[3], -0.1);
  EXPECT_DOUBLE_EQ(e[4], -0.01);
  EXPECT_DOUBLE_EQ(e[5], 0.01);
}
