// Ocean current physics (vehicle.hpp, reference.hpp, controller.hpp, simulator.hpp;
// docs/theory.md#ocean-current): the relative-motion plant against over-ground kinematics,
// the current-aware reference on a straight line (the checked identity), the closed loop
// with the exact current known (convergence, the look-ahead point error's linear dynamics)
// and unknown (a bounded steady error), zero current against still water, the infeasible
// |w| = 0, the tracker and the plant stepper in a current.
#include "test_helpers.hpp"

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

const VehicleParams kPaper = VehicleParams::paper();
constexpr double kKp = 25.0, kKd = 5.0, kL = 1.0;  // the paper gains

std::shared_ptr<const InverseDynamicsController> look_ahead() {
  return std::make_shared<InverseDynamicsController>(kPaper, Vector2(kKp, kKp), Vector2(kKd, kKd),
                                                     kL);
}
std::shared_ptr<const PaperInverseDynamicsController> paper_literal() {
  return std::make_shared<PaperInverseDynamicsController>(kPaper, Vector3(25, 25, 25),
                                                          Vector3(5, 5, 5));
}

/// V_c(t) = (a sin(w t) + c t, b cos(w t)) with its exact derivatives (test-local model).
class WavyCurrent final : public Current {
 public:
  WavyCurrent(double a, double b, double w, double c = 0.0) : a_(a), b_(b), w_(w), c_(c) {}
  CurrentDerivatives derivatives(double t) const override {
    const double s = std::sin(w_ * t), co = std::cos(w_ * t);
    CurrentDerivatives C;
    C << a_ * s + c_ * t, a_ * w_ * co + c_, -a_ * w_ * w_ * s,  //
        b_ * co, -b_ * w_ * s, -b_ * w_ * w_ * co;
    return C;
  }
  std::string repr() const override { return "WavyCurrent"; }

 private:
  double a_, b_, w_, c_;
};

/// A current that is exactly the velocity of StraightLine(0, 0, 0.2) at t = t_star:
/// V_c = (0.2 t / t_star, 0), so |w| = 0.2 |1 - t / t_star| reaches zero there.
CurrentPtr catching_up(double t_star) {
  return std::make_shared<WavyCurrent>(0, 0, 0, 0.2 / t_star);
}

SimulationSetup with_current(CurrentPtr plant, CurrentPtr known) {
  SimulationSetup s;
  s.current = std::move(plant);
  s.known_current = std::move(known);
  return s;
}

double max_error_after(const SimulationResult& r, double t_from) {
  double m = 0;
  for (const Sample& s : r.samples)
    if (s.t >= t_from) m = std::max(m, s.errors.cwiseAbs().maxCoeff());
  return m;
}

Eigen::Matrix2d rot(double a) {
  Eigen::Matrix2d R;
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return R;
}

/// Look-ahead point error p - p_R of a sample (L = kL) and its rate, from over-ground
/// state and reference: p' = R(psi) (u, v + L r), p_R' = (x_R', y_R') + L r_R (-sin, cos).
Vector2 point_error(const Sample& s) {
  const Vector2 p = s.state.head<2>() + kL * Vector2(std::cos(s.state[2]), std::sin(s.state[2]));
  const ReferencePoint& R = s.reference;
  return p - (Vector2(R.x, R.y) + kL * Vector2(std::cos(R.psi), std::sin(R.psi)));
}
Vector2 point_error_rate(const Sample& s) {
  const double u = s.state[3], v = s.state[4], r = s.state[5];
  const Vector2 p_dot = rot(s.state[2]) * Vector2(u, v + kL * r);
  const ReferencePoint& R = s.reference;
  return p_dot -
         (Vector2(R.x_dot, R.y_dot) + kL * R.r * Vector2(-std::sin(R.psi), std::cos(R.psi)));
}

/// Largest deviation of the sampled point error from the solution of
/// e'' + K_D e' + K_P e = 0 with the sampled e(t0), e'(t0), over t in [t0, t0 + span].
double deviation_from_linear_error_dynamics(const SimulationResult& res, double span) {
  // Roots -K_D/2 +- i wd of s^2 + K_D s + K_P (underdamped for the paper gains).
  const double sigma = 0.5 * kKd, wd = std::sqrt(kKp - sigma * sigma);
  const Sample& first = res.samples.front();
  const Vector2 A = point_error(first);
  const Vector2 B = (point_error_rate(first) + sigma * A) / wd;
  double dev = 0.0;
  for (const Sample& s : res.samples) {
    const double tau = s.t - first.t;
    if (tau > span) break;
    const Vector2 e = std::exp(-sigma * tau) * (A * std::cos(wd * tau) + B * std::sin(wd * tau));
    dev = std::max(dev, (point_error(s) - e).cwiseAbs().maxCoeff());
  }
  return dev;
}

}  // namespace

// ------------------------------------------------------------------ the plant

TEST(CurrentPlant, DerivativesAreTheOverGroundKinematicsAndRelativeKinetics) {
  const Vehicle veh(kPaper);
  const WavyCurrent current(0.07, -0.04, 0.3);
  const State s_r = state(1.5, -2.0, 0.8, 0.4, -0.1, 0.05);
  const Forces f{30.0, -4.0};
  const Vector3 d(2.0, -1.0, 0.5);
  const double t0 = 3.0;
  const Vector2 V = current.velocity(t0);
  const State ds = veh.derivatives_in_current(s_r, f, d, V);
  // x', y' are the over-ground velocity rotated into the inertial frame; psi' = r.
  const State s = over_ground_state(s_r, V);
  const Vector2 p_dot = rot(s[2]) * Vector2(s[3], s[4]);
  EXPECT_TRUE(near_rel(ds[0], p_dot[0], 1e-14));
  EXPECT_TRUE(near_rel(ds[1], p_dot[1], 1e-14));
  EXPECT_EQ(ds[2], s_r[5]);
  // The kinetics act on the relative velocities (the still-water equations of them).
  const Vector3 acc = veh.accelerations(s_r.tail<3>(), f, d);
  EXPECT_EQ(ds[3], acc[0]);
  EXPECT_EQ(ds[4], acc[1]);
  EXPECT_EQ(ds[5], acc[2]);
  // Over ground, u = u_r + u_c(psi, V_c(t)) changes by u_r' + (r v_c + (R^T V_c')_1) (and v
  // likewise): check against a fourth-order central difference of the over-ground state
  // along the flow s_r + tau ds at t0 + tau (error O(h^4) ~ 1e-12 of second derivatives
  // of order 1).
  const double h = 1e-3;
  for (int i : {3, 4}) {
    auto along = [&](double tau) {
      return over_ground_state(s_r + tau * ds, current.velocity(t0 + tau))[i];
    };
    const Vector2 uc = body_current(s[2], V);
    const Vector2 rate = rot(s[2]).transpose() * current.derivatives(t0).col(1);
    const double expected = i == 3 ? ds[3] + s_r[5] * uc[1] + rate[0]   // u' = u_r' + r v_c + ..
                                   : ds[4] - s_r[5] * uc[0] + rate[1];  // v' = v_r' - r u_c + ..
    EXPECT_NEAR(fd4(along, 0.0, h), expected, 1e-10) << "component " << i;
  }
  // With V_c = 0 it is the still-water model.
  EXPECT_EQ(veh.derivatives_in_current(s_r, f, d, Vector2::Zero()), veh.derivatives(s_r, f, d));
}

TEST(CurrentPlant, OverGroundAndRelativeStatesRoundTrip) {
  const Vector2 V(0.3, -0.2);
  const State s = state(1, 2, -2.4, 0.5, 0.1, -0.2);
  const State s_r = relative_state(s, V);
  const Vector2 uc = body_current(s[2], V);
  EXPECT_TRUE(near_rel(uc.norm(), V.norm(), 1e-15));  // a rotation
  EXPECT_EQ(s_r.head<3>(), s.head<3>());
  EXPECT_EQ(s_r[5], s[5]);
  EXPECT_NEAR(s_r[3], s[3] - uc[0], 1e-16);
  EXPECT_NEAR(s_r[4], s[4] - uc[1], 1e-16);
  EXPECT_LE((over_ground_state(s_r, V) - s).cwiseAbs().maxCoeff(), 1e-16);
}

TEST(CurrentPlant, PlantStepperAtRestInTheWaterDriftsWithTheCurrent) {
  const Vector2 V(0.03, -0.04);
  const double psi = 0.4;
  const Vector2 uc = body_current(psi, V);
  PlantStepper plant(kPaper, state(1, 2, psi, 0, 0, 0));
  plant.set_current(V);
  plant.set_state(state(1, 2, psi, uc[0], uc[1], 0));  // over ground: at rest in the water
  EXPECT_LE(plant.relative_state().tail<3>().cwiseAbs().maxCoeff(), 1e-18);
  const State ds = plant.derivatives();
  EXPECT_NEAR(ds[0], V[0], 1e-17);
  EXPECT_NEAR(ds[1], V[1], 1e-17);
  plant.advance_to(10.0);
  // No force, no relative motion: nothing accelerates; the vehicle drifts 10 s V_c.
  const State s = plant.state();
  EXPECT_NEAR(s[0], 1 + 10 * V[0], 1e-12);
  EXPECT_NEAR(s[1], 2 + 10 * V[1], 1e-12);
  EXPECT_NEAR(s[2], psi, 1e-15);
  EXPECT_NEAR(s[3], uc[0], 1e-15);
  EXPECT_NEAR(s[4], uc[1], 1e-15);
  EXPECT_NEAR(s[5], 0.0, 1e-15);
  EXPECT_EQ(plant.current(), V);
  // The same with the current as a model.
  PlantStepper model(kPaper, state(1, 2, psi, 0, 0, 0));
  model.set_current(std::make_shared<ConstantCurrent>(V.norm(), std::atan2(V[1], V[0])));
  model.set_state(state(1, 2, psi, uc[0], uc[1], 0));
  model.advance_to(10.0);
  EXPECT_LE((model.state() - s).cwiseAbs().maxCoeff(), 1e-12);
}

// ------------------------------------------------------------------ the reference

TEST(CurrentReference, ConstantCurrentOnAStraightLineIsTheCheckedIdentity) {
  // docs/theory.md#ocean-current: gamma = 0, psi_R = atan2(w_y, w_x), v_R = 0, F_rR = 0,
  // F_uR = Xu |w| + Xuu |w|^2, with w = p_R' - V_c.
  const double heading = 0.3, speed = 0.2;
  const auto line = std::make_shared<StraightLine>(Vector2(1, -1), heading, speed);
  const auto current = std::make_shared<ConstantCurrent>(0.05, 2.0);
  const Vector2 w = speed * Vector2(std::cos(heading), std::sin(heading)) - current->velocity(0);
  for (Formulation f : {Formulation::Sideslip}) {  // paper: s = 0 start on a straight line
    ReferenceGenerator gen(kPaper, line, f, {}, 0.0, {}, current);
    for (double t : {0.0, 7.5, 60.0}) {
      const ReferencePoint p = gen.at(t);
      EXPECT_EQ(p.gamma, 0.0);
      EXPECT_EQ(p.v, 0.0);
      EXPECT_EQ(p.r, 0.0);
      EXPECT_EQ(p.F_r, 0.0);
      EXPECT_TRUE(near_rel(p.psi, std::atan2(w[1], w[0]), 1e-15));
      EXPECT_TRUE(near_rel(p.u, w.norm(), 1e-15));
      EXPECT_TRUE(near_rel(p.v_P, w.norm(), 1e-15));
      EXPECT_TRUE(near_rel(p.F_u, kPaper.Xu * w.norm() + kPaper.Xuu * w.squaredNorm(), 1e-14));
      // The point carries the known current; the path fields stay the path's own.
      EXPECT_EQ(p.V_cx, current->velocity(t)[0]);
      EXPECT_EQ(p.V_cy, current->velocity(t)[1]);
      EXPECT_EQ(p.V_cx_dot, 0.0);
      EXPECT_EQ(p.V_cy_dot, 0.0);
      EXPECT_TRUE(near_rel(p.x_dot, speed * std::cos(heading), 1e-15));
      EXPECT_TRUE(near_rel(p.y_dot, speed * std::sin(heading), 1e-15));
    }
  }
  // Without a known current the fields are zero and the reference is the path's.
  ReferenceGenerator still(kPaper, line);
  const ReferencePoint q = still.at(7.5);
  EXPECT_EQ(q.V_cx, 0.0);
  EXPECT_EQ(q.V_cy, 0.0);
  EXPECT_TRUE(near_rel(q.psi, heading, 1e-15));
  EXPECT_TRUE(near_rel(q.F_u, kPaper.Xu * speed + kPaper.Xuu * speed * speed, 1e-14));
}

TEST(CurrentReference, RunsOnTheWaterRelativeVelocityOfATimeVaryingCurrent) {
  // The generator's v_P, omega, beta are those of w = p_R' - V_k (reference.hpp), and
  // R(psi_R) (u_R, v_R) = w: over ground the reference moves with the path.
  const auto current = std::make_shared<WavyCurrent>(0.03, 0.02, 0.05);
  ReferenceGenerator gen(kPaper, circle(), Formulation::Sideslip, {}, 0.0, {}, current);
  for (double t : {0.0, 13.0, 80.0, 200.0}) {
    const ReferencePoint p = gen.at(t);
    const Vector2 w = Vector2(p.x_dot, p.y_dot) - current->velocity(t);
    EXPECT_TRUE(near_rel(p.v_P, w.norm(), 1e-15));
    EXPECT_NEAR(std::remainder(p.beta - std::atan2(w[1], w[0]), 2 * M_PI), 0.0, 1e-15);
    const Vector2 rel = rot(p.psi) * Vector2(p.u, p.v);
    EXPECT_NEAR(rel[0], w[0], 1e-15);
    EXPECT_NEAR(rel[1], w[1], 1e-15);
    EXPECT_EQ(p.V_cx_dot, current->derivatives(t)(0, 1));
    EXPECT_EQ(p.V_cy_dot, current->derivatives(t)(1, 1));
    // The model's kinematics at t are those of w (the point's omega is theirs).
    const ReferenceModel& m = gen.model();
    const PathKinematics k = m.kinematics(t, m.path()->evaluate(t));
    EXPECT_EQ(k.omega, p.omega);
  }
}

TEST(CurrentReference, ACurrentAsFastAsThePathIsInfeasibleWithItsTime) {
  const auto line = std::make_shared<StraightLine>(Vector2::Zero(), 0.0, 0.2);
  // At t0 already: the model refuses to start.
  const ReferenceModel same(kPaper, line, Formulation::Sideslip,
                            std::make_shared<ConstantCurrent>(0.2, 0.0));
  try {
    same.initial_state(2.0);
    FAIL() << "expected InfeasibleReference";
  } catch (const InfeasibleReference& e) {
    EXPECT_EQ(e.time(), 2.0);
    EXPECT_TRUE(contains(e.what(), "over the water")) << e.what();
  }
  // Later: a current that catches up with the path at t* = 10 s. The generator notices at
  // its first evaluation at or after t* (w reverses); with max_step 0.5 s within 0.5 s.
  const double t_star = 10.0;
  SimulationSetup setup = with_current(catching_up(t_star), nullptr);
  setup.known_current = setup.current;
  setup.solver.max_step = 0.5;
  ReferenceGenerator gen(kPaper, line, Formulation::Sideslip, {}, 0.0, setup.solver,
                         setup.known_current);
  EXPECT_NO_THROW(gen.at(9.0));
  try {
    gen.sample(20.0, 0.1);
    FAIL() << "expected InfeasibleReference";
  } catch (const InfeasibleReference& e) {
    EXPECT_GE(e.time(), t_star - 1e-9);
    EXPECT_LE(e.time(), t_star + 0.5);
    EXPECT_TRUE(contains(e.what(), "over the water")) << e.what();
  }
  // ... and in the closed loop, as InfeasibleReference too (not a solver error).
  try {
    simulate(kPaper, line, look_ahead(), 20.0, 0.1, InitialCondition::on_reference(), setup);
    FAIL() << "expected InfeasibleReference";
  } catch (const InfeasibleReference& e) {
    EXPECT_GE(e.time(), t_star - 1e-9);
    EXPECT_LE(e.time(), t_star + 0.5);
  }
}

// ------------------------------------------------------------------ controllers

TEST(CurrentControllers, GiveTheOpenLoopForcesOnTheReference) {
  // On the reference over ground (u = u_R + u_k, ...), both controllers give (F_uR, F_rR)
  // to 1e-9 relative (docs/theory.md#controllers), the errors are zero.
  const auto current = std::make_shared<WavyCurrent>(0.03, 0.02, 0.05);
  ReferenceGenerator gen(kPaper, circle(), Formulation::Sideslip, {}, 0.0, {}, current);
  for (double t : {0.0, 40.0, 150.0}) {
    const ReferencePoint p = gen.at(t);
    const State s = InitialCondition::on_reference().resolve(p);
    const Vector2 uk = body_current(p.psi, Vector2(p.V_cx, p.V_cy));
    EXPECT_NEAR(s[3], p.u + uk[0], 1e-17);
    EXPECT_NEAR(s[4], p.v + uk[1], 1e-17);
    EXPECT_LE(tracking_errors(s, p).cwiseAbs().maxCoeff(), 1e-17);
    for (const ControllerPtr& c : {ControllerPtr(look_ahead()), ControllerPtr(paper_literal())}) {
      const Forces f = c->forces(s, p);
      EXPECT_TRUE(near_rel(f.F_u, p.F_u, 1e-9)) << c->repr() << " t = " << t;
      EXPECT_TRUE(near_rel(f.F_r, p.F_r, 1e-9)) << c->repr() << " t = " << t;
    }
  }
}

TEST(CurrentControllers, TrackerWithAKnownCurrentGivesTheClosedLoopsForces) {
  const auto current = std::make_shared<ConstantCurrent>(0.05, 1.0);
  const SimulationSetup setup = with_current(current, current);
  const InitialCondition start = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 0.3));
  ClosedLoopStepper loop(kPaper, circle(), look_ahead(), start, setup);
  TrackerStepper tracker(circle(), look_ahead(), setup);
  // At t0 both hold the same reference state: the same numbers exactly.
  Sample a = loop.sample(), b = tracker.respond(loop.state());
  EXPECT_EQ(a.forces.F_u, b.forces.F_u);
  EXPECT_EQ(a.forces.F_r, b.forces.F_r);
  EXPECT_EQ(a.errors, b.errors);
  EXPECT_EQ(b.current, current->velocity(0.0));
  EXPECT_EQ(a.current, current->velocity(0.0));
  EXPECT_LE((b.relative_velocity - a.relative_velocity).cwiseAbs().maxCoeff(), 1e-16);
  // Later each has integrated its own reference (to the solver tolerance, rtol 1e-8 of the
  // reference state): the forces agree to that relative size.
  loop.advance_to(20.0);
  tracker.advance_to(20.0);
  a = loop.sample();
  b = tracker.respond(loop.state());
  EXPECT_TRUE(near_rel(a.forces.F_u, b.forces.F_u, 1e-6));
  EXPECT_TRUE(near_rel(a.forces.F_r, b.forces.F_r, 1e-6));
  // The tracker without the known current gives other forces for the same state.
  TrackerStepper blind(circle(), look_ahead());
  blind.advance_to(20.0);
  EXPECT_FALSE(near_rel(blind.respond(loop.state()).forces.F_u, a.forces.F_u, 1e-3));
}

// ------------------------------------------------------------------ the closed loop

TEST(CurrentClosedLoop, ZeroCurrentKnownExactlyIsStillWaterNumberForNumber) {
  const auto zero = std::make_shared<ConstantCurrent>(0.0, 0.7);
  const InitialCondition start = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 1.0));
  const SimulationResult still = simulate(kPaper, circle(), look_ahead(), 60.0, 0.1, start);
  const SimulationResult water =
      simulate(kPaper, circle(), look_ahead(), 60.0, 0.1, start, with_current(zero, zero));
  ASSERT_EQ(still.samples.size(), water.samples.size());
  EXPECT_EQ(still.stats.steps, water.stats.steps);
  EXPECT_EQ(still.stats.rhs_evaluations, water.stats.rhs_evaluations);
  for (std::size_t i = 0; i < still.samples.size(); ++i) {
    const Sample &a = still.samples[i], &b = water.samples[i];
    ASSERT_EQ(a.t, b.t);
    ASSERT_EQ(a.state, b.state) << "t = " << a.t;
    ASSERT_EQ(a.forces.F_u, b.forces.F_u);
    ASSERT_EQ(a.forces.F_r, b.forces.F_r);
    ASSERT_EQ(a.errors, b.errors);
    ASSERT_EQ(a.relative_velocity, b.relative_velocity);
    ASSERT_EQ(b.current, Vector2::Zero());
    const double* ra = &a.reference.t;
    const double* rb = &b.reference.t;
    for (std::size_t j = 0; j < sizeof(ReferencePoint) / sizeof(double); ++j)
      ASSERT_EQ(ra[j], rb[j]) << "reference field " << j << " at t = " << a.t;
  }
  // Still water: the relative velocities are the over-ground ones.
  EXPECT_EQ(still.samples.back().relative_velocity, still.samples.back().state.segment<2>(3));
}

TEST(CurrentClosedLoop, StraightLineWithTheExactCurrentConvergesAsInStillWater) {
  // Started at rest off the path, pose error (0.5 m, 1 m, 0.3 rad): every error below 1e-6
  // after 100 s, with and without the current.
  const auto line = std::make_shared<StraightLine>(Vector2::Zero(), 0.3, 0.2);
  const auto current = std::make_shared<ConstantCurrent>(0.05, 2.0);
  const InitialCondition start = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 0.3));
  const SimulationResult still = simulate(kPaper, line, look_ahead(), 150.0, 0.1, start);
  const SimulationResult known =
      simulate(kPaper, line, look_ahead(), 150.0, 0.1, start, with_current(current, current));
  EXPECT_LT(max_error_after(still, 100.0), 1e-6);
  EXPECT_LT(max_error_after(known, 100.0), 1e-6);
  // At rest over ground at t0: u_r = -u_c.
  const Sample& s0 = known.samples.front();
  EXPECT_EQ(s0.state[3], 0.0);
  EXPECT_EQ(s0.state[4], 0.0);
  const Vector2 uc = body_current(s0.state[2], current->velocity(0));
  EXPECT_NEAR(s0.relative_velocity[0], -uc[0], 1e-17);
  EXPECT_NEAR(s0.relative_velocity[1], -uc[1], 1e-17);
  // The vehicle ends crabbing: heading along w, not along the path.
  const Sample& end = known.samples.back();
  const Vector2 w = 0.2 * Vector2(std::cos(0.3), std::sin(0.3)) - current->velocity(0);
  EXPECT_NEAR(end.state[2], std::atan2(w[1], w[0]), 1e-6);
  EXPECT_GT(std::abs(end.state[2] - 0.3), 0.1);
}

TEST(CurrentClosedLoop, PaperCircleKnownConvergesUnknownKeepsABoundedError) {
  const auto current = std::make_shared<ConstantCurrent>(0.05, 0.5);
  const InitialCondition start = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 1.0));
  const double t_end = 2 * M_PI / 0.01;
  const SimulationResult still = simulate(kPaper, circle(), look_ahead(), t_end, 0.1, start);
  const SimulationResult known =
      simulate(kPaper, circle(), look_ahead(), t_end, 0.1, start, with_current(current, current));
  const SimulationResult unknown =
      simulate(kPaper, circle(), look_ahead(), t_end, 0.1, start, with_current(current, nullptr));
  // Known: the paper scenario's convergence, every error below 1e-4 from 100 s on
  // (docs/theory.md#controllers), as in still water.
  EXPECT_LT(max_error_after(still, 100.0), 1e-4);
  EXPECT_LT(max_error_after(known, 100.0), 1e-4);
  // Unknown: the look-ahead point is held near p_R, off by the unmodelled drag of the
  // current, a force of the order of dF = (Xu + Yv) |V_c| = 8.5 N against the stiffness
  // m22 K_P = 6625 N/m: dF / (m22 K_P) = 1.3e-3 m; it never converges (bounded below).
  // The heading settles where the water-relative motion puts it, off psi_R by up to the
  // angle asin(|V_c| / v_P) = 0.52 rad between p_R' and w, which turns with the circle, so
  // the vehicle's position, L behind the point, is off by about L times that angle.
  const double point_scale = (kPaper.Xu + kPaper.Yv) * 0.05 / (kPaper.m22 * kKp);
  const double crab = std::asin(0.05 / 0.1);
  double point_lo = 1e300, point_hi = 0, position_hi = 0;
  for (const Sample& s : unknown.samples) {
    if (s.t < 100.0) continue;
    const double e = point_error(s).norm();
    point_lo = std::min(point_lo, e);
    point_hi = std::max(point_hi, e);
    position_hi = std::max(position_hi, position_error(s));
  }
  EXPECT_GT(point_lo, 0.1 * point_scale);
  EXPECT_LT(point_hi, 10.0 * point_scale);
  EXPECT_GT(position_hi, 0.5 * kL * crab);  // a clear steady error, not a transient
  EXPECT_LT(position_hi, 2.0 * kL * crab);
  // Known: the point error vanishes (below 1e-4 with every other error, above).
  double known_point = 0;
  for (const Sample& s : known.samples)
    if (s.t >= 100.0) known_point = std::max(known_point, point_error(s).norm());
  EXPECT_LT(known_point, 1e-4);
}

TEST(CurrentClosedLoop, LookAheadPointErrorIsLinearWithTheExactCurrentKnown) {
  // With the exact (time-varying) current known the look-ahead point error obeys
  // e'' + K_D e' + K_P e = 0: its samples follow the homogeneous solution from the sampled
  // e(0), e'(0) to the solver's accuracy (rtol 1e-8 of states of ~10 m: 1e-7 m, allowed
  // to accumulate tenfold over 10 s). Unknown, it does not.
  const auto current = std::make_shared<WavyCurrent>(0.03, 0.02, 0.05);
  const InitialCondition start = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 1.0));
  for (Formulation f : {Formulation::Sideslip, Formulation::Paper}) {
    SimulationSetup setup = with_current(current, current);
    setup.formulation = f;
    const SimulationResult known =
        simulate(kPaper, circle(), look_ahead(), 10.0, 0.05, start, setup);
    EXPECT_LT(deviation_from_linear_error_dynamics(known, 10.0), 1e-6) << to_string(f);
    EXPECT_LT(max_error_after(known, 10.0), 1.0);
  }
  const SimulationResult still = simulate(kPaper, circle(), look_ahead(), 10.0, 0.05, start);
  EXPECT_LT(deviation_from_linear_error_dynamics(still, 10.0), 1e-6);
  const SimulationResult unknown =
      simulate(kPaper, circle(), look_ahead(), 10.0, 0.05, start, with_current(current, nullptr));
  EXPECT_GT(deviation_from_linear_error_dynamics(unknown, 10.0), 1e-4);
}

TEST(CurrentClosedLoop, SamplesReportBothVelocitiesAndTheCurrent) {
  const auto current = std::make_shared<WavyCurrent>(0.03, 0.02, 0.05);
  const InitialCondition start = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 1.0));
  ClosedLoopStepper loop(kPaper, circle(), look_ahead(), start, with_current(current, current));
  loop.advance_to(30.0);
  const Sample s = loop.sample();
  EXPECT_EQ(s.current, current->velocity(30.0));
  EXPECT_EQ(s.state, loop.state());
  const Vector2 uc = body_current(s.state[2], s.current);
  EXPECT_NEAR(s.relative_velocity[0], s.state[3] - uc[0], 1e-16);
  EXPECT_NEAR(s.relative_velocity[1], s.state[4] - uc[1], 1e-16);
  // The snapshot holds the integrated relative state; restoring it continues the same.
  const ClosedLoopStepper::Snapshot snap = loop.save();
  EXPECT_EQ(snap.y.segment<2>(3), s.relative_velocity);
  loop.advance_to(40.0);
  const State at40 = loop.state();
  loop.restore(snap);
  EXPECT_EQ(loop.state(), s.state);
  loop.advance_to(40.0);
  EXPECT_LE((loop.state() - at40).cwiseAbs().maxCoeff(), 1e-7);
  // Errors with the exact current are water-relative: u_e = (u - u_k) - u_R.
  EXPECT_NEAR(s.errors[3], (s.state[3] - uc[0]) - s.reference.u, 1e-16);
  EXPECT_NEAR(s.errors[4], (s.state[4] - uc[1]) - s.reference.v, 1e-16);
}
