// Adaptive inverse dynamics on the look-ahead point (adaptive.hpp) and the inertial-frame
// force disturbance (simulator.hpp): the regressor is exact, M_p' is the derivative of
// M_p, the Lyapunov function of docs/theory.md#adaptive-inverse-dynamics never increases
// along a run with exact model structure, the paper-circle goal against the fixed
// look-ahead controller, bad inputs, InertialForce's body components, snapshots.
#include "test_helpers.hpp"

#include <random>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

using Adaptive = AdaptiveInverseDynamicsController;
const VehicleParams kPaper = VehicleParams::paper();

/// Every parameter of p times f.
VehicleParams scaled(const VehicleParams& p, double f) {
  VehicleParams q = p;
  for (double* x : {&q.m11, &q.m22, &q.m33, &q.Xu, &q.Xuu, &q.Yv, &q.Yvv, &q.Nr, &q.Nrr}) *x *= f;
  return q;
}

std::shared_ptr<const Adaptive> adaptive(double kp, double kd, double L = 1.0) {
  return std::make_shared<Adaptive>(kPaper, Vector2(kp, kp), Vector2(kd, kd), L);
}

Eigen::Matrix2d rotation(double psi) {
  Eigen::Matrix2d R;
  R << std::cos(psi), -std::sin(psi), std::sin(psi), std::cos(psi);
  return R;
}

/// V = 1/2 s^T M_p s + 1/2 theta~^T Gamma^-1 theta~ with the true parameters.
double lyapunov(const Adaptive& c, const Sample& smp, const VehicleParams& truth,
                const Adaptive::Theta& theta_true) {
  const Vector2 s = c.regression(smp.state, smp.reference).s;
  const Eigen::Matrix2d M = Adaptive::point_mass(truth, c.lookahead(), smp.state[2]);
  const Adaptive::Theta e =
      Eigen::Map<const Adaptive::Theta>(smp.controller_state.data()) - theta_true;
  return 0.5 * s.dot(M * s) + 0.5 * e.cwiseProduct(c.gamma().cwiseInverse()).dot(e);
}

/// Every estimate inside its box. The projection stops an outward motion 1e-4 of the box
/// width inside a bound; the solver's error (~rtol |theta|, 1e-8 relative) is far smaller,
/// so no tolerance is needed.
bool inside_bounds(const Adaptive& c, const std::vector<double>& theta_hat) {
  for (int i = 0; i < Adaptive::kThetaSize; ++i)
    if (!(theta_hat[i] >= c.bounds().lower[i] && theta_hat[i] <= c.bounds().upper[i])) return false;
  return true;
}

/// Whether an estimate came within the boundary layer of a bound somewhere in the run
/// (the projection acted).
bool projection_acted(const Adaptive& c, const SimulationResult& res) {
  for (const Sample& smp : res.samples)
    for (int i = 0; i < Adaptive::kThetaSize; ++i) {
      const double lo = c.bounds().lower[i], hi = c.bounds().upper[i];
      const double eps = Adaptive::kBoundaryLayer * (hi - lo);
      if (smp.controller_state[i] < lo + eps || smp.controller_state[i] > hi - eps) return true;
    }
  return false;
}

}  // namespace

TEST(AdaptiveController, RegressorTimesTheTrueParametersIsThePointDynamics) {
  // Forces F = Y theta (no damping term) applied to a plant with the parameters theta and
  // the inertial force in it give M_p (p'' - p_r'') = -1/2 M_p' s: the regressor is the
  // model, exactly. The test builds p'', p_r'' and s from the plant's derivatives and the
  // reference fields itself.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double L = 1.3;
  const Adaptive c(kPaper, Vector2(0.8, 1.1), Vector2(2.0, 3.0), L);
  for (int trial = 0; trial < 200; ++trial) {
    VehicleParams truth = kPaper;
    for (double* x : {&truth.m11, &truth.m22, &truth.m33, &truth.Xu, &truth.Xuu, &truth.Yv,
                      &truth.Yvv, &truth.Nr, &truth.Nrr})
      *x *= 1.0 + 0.5 * U(rng);
    const InertialForce F{20.0 * U(rng), 20.0 * U(rng)};
    State s;
    s << 10 * U(rng), 10 * U(rng), 3 * U(rng), U(rng), 0.3 * U(rng), 0.5 * U(rng);
    ReferencePoint ref;
    ref.x = 10 * U(rng), ref.y = 10 * U(rng), ref.psi = 3 * U(rng);
    ref.x_dot = U(rng), ref.y_dot = U(rng), ref.x_ddot = 0.1 * U(rng), ref.y_ddot = 0.1 * U(rng);
    ref.r = 0.3 * U(rng), ref.r_dot = 0.1 * U(rng);
    const Adaptive::Regression g = c.regression(s, ref);
    const Vector2 tau = g.Y * Adaptive::theta(truth, Vector2(F.X, F.Y));
    const State d = Vehicle(truth).derivatives(s, Forces{tau[0], tau[1]}, F.body(s[2]));
    const double psi = s[2], u = s[3], v = s[4], r = s[5];
    const Eigen::Matrix2d R = rotation(psi);
    const Vector2 p_ddot = R * Vector2(d[3] - r * (v + L * r), d[4] + L * d[5] + r * u);
    // The look-ahead point kinematics of the vehicle and of the reference.
    const Vector2 e_L = Vector2(s[0], s[1]) + L * R.col(0) - Vector2(ref.x, ref.y) -
                        L * Vector2(std::cos(ref.psi), std::sin(ref.psi));
    const Vector2 p_dot = R * Vector2(u, v + L * r);
    const Vector2 tR(-std::sin(ref.psi), std::cos(ref.psi)),
        nR(std::cos(ref.psi), std::sin(ref.psi));
    const Vector2 pR_dot = Vector2(ref.x_dot, ref.y_dot) + L * ref.r * tR;
    const Vector2 pR_ddot =
        Vector2(ref.x_ddot, ref.y_ddot) + L * ref.r_dot * tR - L * ref.r * ref.r * nR;
    const Vector2 lambda = c.lambda();
    const Vector2 e_dot = p_dot - pR_dot;
    const Vector2 sl = e_dot + lambda.cwiseProduct(e_L);
    const Vector2 pr_ddot = pR_ddot - lambda.cwiseProduct(e_dot);
    EXPECT_LT((g.s - sl).norm(), 1e-13 * (1.0 + sl.norm()));
    EXPECT_LT((g.e_L - e_L).norm(), 1e-13 * 20.0);
    const Vector2 lhs = Adaptive::point_mass(truth, L, psi) * (p_ddot - pr_ddot);
    const Vector2 rhs = -0.5 * Adaptive::point_mass_rate(truth, L, psi, r) * sl;
    // Rounding: the terms are forces of up to ~|tau| + 1000 N; 1e-12 of that.
    const double scale = tau.cwiseAbs().maxCoeff() + 1000.0;
    EXPECT_LT((lhs - rhs).norm(), 1e-12 * scale) << "trial " << trial;
  }
}

TEST(AdaptiveController, PointMassRateIsTheDerivativeOfThePointMass) {
  // Central difference along psi(t) = psi0 + r t: error h^2 r^3 |M_p'''| / 6 ~ 1e-8 here.
  for (double L : {0.5, 1.0, 2.0}) {
    for (double psi : {-2.0, 0.3, 1.4}) {
      const double r = 0.7, h = 1e-5;
      const Eigen::Matrix2d fd = (Adaptive::point_mass(kPaper, L, psi + r * h) -
                                  Adaptive::point_mass(kPaper, L, psi - r * h)) /
                                 (2 * h);
      const Eigen::Matrix2d an = Adaptive::point_mass_rate(kPaper, L, psi, r);
      EXPECT_LT((fd - an).norm(), 1e-6 * (1.0 + an.norm())) << L << " " << psi;
      EXPECT_GT(an.norm(), 10.0);  // not trivially zero (m11 != m33 / L)
    }
  }
}

TEST(AdaptiveController, LyapunovFunctionNeverIncreases) {
  // Exact model structure: parameters 30 % off and a constant inertial force, no current,
  // no limits. Then V' = -s^T K_s s + (projection terms <= 0) <= 0.
  const auto c = adaptive(1.0, 2.0);
  const VehicleParams truth = scaled(kPaper, 1.3);
  const InertialForce F{2.0, -1.0};
  const Adaptive::Theta theta_true = Adaptive::theta(truth, Vector2(F.X, F.Y));
  SimulationSetup setup;
  setup.solver.rtol = 1e-10;
  setup.solver.atol = 1e-12;
  const SimulationResult res =
      simulate(truth, circle(), c, 400.0, 0.5,
               InitialCondition::from_pose_error(Vector3(0.5, 1, 1)), setup, Disturbance(F));
  double V_prev = lyapunov(*c, res.samples.front(), truth, theta_true);
  const double V0 = V_prev;
  // V sums products of states with a relative global error of a few hundred rtol (400 s of
  // integration); V itself is O(V0): 1e-6 V0 is 1e4 rtol.
  const double tol = 1e-6 * V0;
  double max_increase = -1e300;
  for (std::size_t k = 1; k < res.samples.size(); ++k) {
    const Sample& smp = res.samples[k];
    const double V = lyapunov(*c, smp, truth, theta_true);
    max_increase = std::max(max_increase, V - V_prev);
    EXPECT_LE(V, V_prev + tol) << "t = " << smp.t;
    EXPECT_TRUE(inside_bounds(*c, smp.controller_state)) << "t = " << smp.t;
    V_prev = V;
  }
  // The run dissipates: V falls well below its start (s and the mismatch decay); the
  // projection took part (the start-up transient drives estimates into the layer).
  EXPECT_LT(V_prev, 0.9 * V0);
  EXPECT_TRUE(projection_acted(*c, res));
  std::printf("Lyapunov: V0 = %.6g, V(400) = %.6g, largest step change %.3g\n", V0, V_prev,
              max_increase);
}

TEST(AdaptiveController, PaperCircleBeatsTheFixedLookAheadController) {
  const VehicleParams truth = scaled(kPaper, 1.3);
  const InertialForce F{2.0, -1.0};
  const auto fixed =
      std::make_shared<InverseDynamicsController>(kPaper, Vector2(1, 1), Vector2(2, 2), 1.0);
  const auto adapt = adaptive(1.0, 2.0);
  const InitialCondition ic = InitialCondition::from_pose_error(Vector3(0.5, 1, 1));
  MetricsOptions opt;
  opt.window = std::make_pair(300.0, 600.0);
  const auto rms = [&](ControllerPtr c, SimulationResult* out) {
    *out = simulate(truth, circle(), c, 600.0, 0.1, ic, {}, Disturbance(F));
    for (const auto& [k, v] : compute_metrics(out->samples, opt))
      if (k == "e_L_rms") return v;
    return std::nan("");
  };
  SimulationResult rf, ra;
  const double e_fixed = rms(fixed, &rf), e_adapt = rms(adapt, &ra);
  std::printf("e_L RMS 300-600 s: fixed %.6g m, adaptive %.6g m, ratio %.4g\n", e_fixed, e_adapt,
              e_adapt / e_fixed);
  EXPECT_GT(e_fixed, 1e-3);  // the mismatch and the force leave a real error
  EXPECT_LE(e_adapt, e_fixed / 5.0);
  for (const Sample& smp : ra.samples) ASSERT_TRUE(inside_bounds(*adapt, smp.controller_state));
}

TEST(AdaptiveController, BadInputsNameTheArgument) {
  const Vector2 g(1.0, 1.0);
  EXPECT_TRUE(throws_invalid([&] { Adaptive(kPaper, Vector2(0, 1), g); }, "kp"));
  EXPECT_TRUE(throws_invalid([&] { Adaptive(kPaper, g, Vector2(1, -1)); }, "kd"));
  EXPECT_TRUE(throws_invalid([&] { Adaptive(kPaper, g, g, 0.0); }, "lookahead"));
  Adaptive::Theta gamma = Adaptive::default_gamma(kPaper);
  gamma[3] = 0.0;
  EXPECT_TRUE(throws_invalid([&] { Adaptive(kPaper, g, g, 1.0, gamma); }, "gamma"));
  gamma[3] = -1.0;
  EXPECT_TRUE(throws_invalid([&] { Adaptive(kPaper, g, g, 1.0, gamma); }, "gamma"));
  const Adaptive::Bounds ok = Adaptive::default_bounds(kPaper);
  const auto bad_bounds = [&](int i, double lo, double hi) {
    Adaptive::Bounds b = ok;
    b.lower[i] = lo;
    b.upper[i] = hi;
    return throws_invalid([&] { Adaptive(kPaper, g, g, 1.0, std::nullopt, b); }, "bounds");
  };
  EXPECT_TRUE(bad_bounds(0, 300.0, 400.0));  // m11's box misses the nominal 215
  EXPECT_TRUE(bad_bounds(0, -10.0, 400.0));  // a mass that may become negative
  EXPECT_TRUE(bad_bounds(4, 0.0, 400.0));    // m33 may reach zero
  EXPECT_TRUE(bad_bounds(8, -100.0, 10.0));  // m11 - m22 may reach >= 0
  EXPECT_TRUE(bad_bounds(2, 80.0, 60.0));    // lower > upper
  EXPECT_NO_THROW(Adaptive(kPaper, g, g, 1.0, std::nullopt, ok));
  VehicleParams no_drag = kPaper;
  no_drag.Nrr = 0.0;
  EXPECT_TRUE(throws_invalid([&] { Adaptive(no_drag, g, g); }, "bounds"));
  EXPECT_TRUE(
      throws_invalid([] { Disturbance d(InertialForce{std::nan(""), 0.0}); }, "disturbance.X"));
  const Adaptive c(kPaper, g, g);
  EXPECT_TRUE(throws_invalid([&] { c.forces(State::Zero(), ReferencePoint{}); }, "controller"));
}

TEST(InertialForce, BodyComponentsTurnWithTheHeading) {
  const InertialForce F{2.0, -1.0};
  const auto c =
      std::make_shared<InverseDynamicsController>(kPaper, Vector2(1, 1), Vector2(2, 2), 1.0);
  const SimulationResult res =
      simulate(kPaper, circle(), c, 300.0, 1.0,
               InitialCondition::from_pose_error(Vector3(0.5, 1, 1)), {}, Disturbance(F));
  double psi_range = 0.0;
  for (const Sample& smp : res.samples) {
    const Vector2 body = rotation(smp.state[2]).transpose() * Vector2(F.X, F.Y);
    EXPECT_NEAR(smp.disturbance[0], body[0], 1e-14 * 3);
    EXPECT_NEAR(smp.disturbance[1], body[1], 1e-14 * 3);
    EXPECT_EQ(smp.disturbance[2], 0.0);
    psi_range = std::max(psi_range, std::abs(smp.state[2] - res.samples.front().state[2]));
  }
  EXPECT_GT(psi_range, 1.0);  // the vehicle turned: the body components changed
  // The stepper's set_disturbance: the same force again keeps the solver running.
  ClosedLoopStepper st(kPaper, circle(), c);
  st.set_disturbance(F);
  const long restarts = st.stats().restarts;
  st.set_disturbance(F);
  EXPECT_EQ(st.stats().restarts, restarts);
  st.advance_to(10.0);
  const Vector2 body = rotation(st.state()[2]).transpose() * Vector2(F.X, F.Y);
  EXPECT_NEAR(st.sample().disturbance[0], body[0], 1e-14 * 3);
}

TEST(AdaptiveController, SnapshotRestoreContinuesIdentically) {
  const auto c = adaptive(1.0, 2.0);
  const VehicleParams truth = scaled(kPaper, 1.3);
  const InertialForce F{2.0, -1.0};
  const InitialCondition ic = InitialCondition::from_pose_error(Vector3(0.5, 1, 1));
  ClosedLoopStepper a(truth, circle(), c, ic, {}, Disturbance(F));
  a.advance_to(100.0);
  const ClosedLoopStepper::Snapshot snap = a.save();
  ASSERT_EQ(snap.controller.size(), 15u);
  a.restore(snap);  // both continue from a fresh solver at the snapshot
  a.advance_to(250.0);
  ClosedLoopStepper b(truth, circle(), c, InitialCondition::on_reference(), {}, Disturbance(F));
  b.restore(snap);
  EXPECT_EQ(b.controller_state(), snap.controller);
  b.advance_to(250.0);
  EXPECT_EQ(a.controller_state(), b.controller_state());
  EXPECT_EQ(a.state(), b.state());
  // The estimates moved: the snapshot carried something.
  EXPECT_NE(a.controller_state(), snap.controller);
  // Estimates outside the controller's bounds are no state it can reach: refused.
  ClosedLoopStepper::Snapshot outside = snap;
  outside.controller[0] = c->bounds().upper[0] * (1.0 + 1e-12);
  EXPECT_TRUE(throws_invalid([&] { b.restore(outside); }, "snapshot.controller"));
  outside.controller[0] = -1.0;  // a negative mass
  EXPECT_TRUE(throws_invalid([&] { b.restore(outside); }, "snapshot.controller"));
  EXPECT_EQ(b.controller_state(), a.controller_state());  // a refused restore changes nothing
}

TEST(AdaptiveController, ExactModelAndKnownCurrentStayOnTheReference) {
  // Started on the reference with the exact parameters and the exact current known, the
  // regressor (with the current's relative velocities and body rate) cancels the dynamics:
  // s stays at the solver's error and the estimates do not move. Bounds: positions ~10 m
  // with rtol 1e-8 give ~1e-7 m per step; 1e-6 m and 1e-6 relative leave room for the
  // accumulated error of 600 s and nothing for a wrong current term (which would leave
  // errors of order V_c / kp ~ 1e-2 m).
  const auto c = adaptive(1.0, 2.0);
  SimulationSetup setup;
  setup.current = std::make_shared<ConstantCurrent>(0.05, 1.0);
  setup.known_current = setup.current;
  const SimulationResult res =
      simulate(kPaper, circle(), c, 600.0, 1.0, InitialCondition::on_reference(), setup);
  const Adaptive::Theta th0 = Adaptive::theta(kPaper);
  const Adaptive::Bounds box = Adaptive::default_bounds(kPaper);
  for (const Sample& smp : res.samples) {
    EXPECT_LT(c->regression(smp.state, smp.reference).e_L.norm(), 1e-6) << "t = " << smp.t;
    for (int i = 0; i < Adaptive::kThetaSize; ++i) {
      const double scale = i >= 11 ? box.upper[i] : th0[i];  // the force entries start at 0
      EXPECT_NEAR(smp.controller_state[i], th0[i], 1e-6 * std::abs(scale)) << i;
    }
  }
}

TEST(AdaptiveController, GainsMapWithoutCancellation) {
  // lambda k = kp and lambda + k = kd for an overdamped pair, to a few roundings, however far
  // apart kp and kd are (the difference kd/2 - sqrt(kd^2/4 - kp) gave lambda = 0 at kd = 1e9
  // and -inf past kd = 1e154); gains whose lambda underflows are refused.
  for (double kd : {3.0, 1e3, 1e8, 1e12, 1e200, 1e300}) {
    const Adaptive c(kPaper, Vector2(1.0, 2.0), Vector2(kd, kd));
    for (int i = 0; i < 2; ++i) {
      const double kp = i + 1.0, lam = c.lambda()[i], k = c.k_s()[i];
      EXPECT_GT(lam, 0.0) << kd;
      EXPECT_NEAR(lam * k, kp, 4e-16 * 2 * kp) << kd;
      EXPECT_NEAR(lam + k, kd, 4e-16 * 2 * kd) << kd;
    }
  }
  EXPECT_TRUE(throws_invalid(
      [] { Adaptive(kPaper, Vector2(1e-308, 1e-308), Vector2(1e308, 1e308)); }, "kd"));
}
