// The vehicle model (vehicle.hpp, docs/theory.md#vehicle-model): parameters, equations of
// motion against values computed by hand, inverse dynamics, the open-loop simulation
// (simulate_open_loop of simulator.hpp) against closed-form solutions.
#include "test_helpers.hpp"

using namespace auvtrack;
using namespace auvtrack_test;

namespace {
SolverOptions tolerances(double rtol, double atol) {
  SolverOptions o;
  o.rtol = rtol;
  o.atol = atol;
  return o;
}
}  // namespace

TEST(VehicleParams, PaperTableAndRigidBodyForm) {
  const VehicleParams p = VehicleParams::paper();
  EXPECT_EQ(p.m11, 215.0);
  EXPECT_EQ(p.m22, 265.0);
  EXPECT_EQ(p.m33, 80.0);
  EXPECT_EQ(p.Xu, 70.0);
  EXPECT_EQ(p.Xuu, 100.0);
  EXPECT_EQ(p.Yv, 100.0);
  EXPECT_EQ(p.Yvv, 200.0);
  EXPECT_EQ(p.Nr, 50.0);
  EXPECT_EQ(p.Nrr, 100.0);
  // Table 1: m = 185, Iz = 50, X_udot = -30, Y_vdot = -80, N_rdot = -30.
  const VehicleParams q =
      VehicleParams::from_rigid_body(185, 50, -30, -80, -30, 70, 100, 100, 200, 50, 100);
  EXPECT_EQ(q, p);
  EXPECT_FALSE(q != p);
  VehicleParams other = p;
  other.Nrr = 101.0;
  EXPECT_NE(other, p);
  EXPECT_TRUE(contains(p.repr(), "m11=215")) << p.repr();
  EXPECT_TRUE(contains(p.repr(), "Nrr=100")) << p.repr();
}

TEST(VehicleParams, EqualMassesAreAValidPlantButNotAReferenceModel) {
  VehicleParams p = VehicleParams::paper();
  p.m22 = p.m11;
  EXPECT_NO_THROW(p.validate());
  EXPECT_NO_THROW(Vehicle{p});
  EXPECT_TRUE(throws_invalid([&] { p.validate_for_reference(); }, "m11"));
  EXPECT_TRUE(throws_invalid([&] { p.validate_for_reference(); }, "m22"));
  // Zero drags are allowed (non-negative).
  VehicleParams z{100, 150, 10, 0, 0, 0, 0, 0, 0};
  EXPECT_NO_THROW(z.validate());
  EXPECT_NO_THROW(z.validate_for_reference());
}

TEST(Vehicle, DerivativesMatchHandComputedValues) {
  const Vehicle veh(VehicleParams::paper());
  // s = (1, 2, 0.5, u=1, v=0.5, r=0.2), F = (200, 10), disturbance (3, -4, 2):
  //   m11 u' = 265*0.5*0.2 - 70*1 - 100*1*1 + 200 + 3 = 59.5      -> u' = 59.5/215
  //   m22 v' = -215*1*0.2 - 100*0.5 - 200*0.5*0.5 - 4 = -147      -> v' = -147/265
  //   m33 r' = (215-265)*1*0.5 - 50*0.2 - 100*0.2*0.2 + 10 + 2 = -27 -> r' = -27/80
  //   x' = cos 0.5 - 0.5 sin 0.5, y' = sin 0.5 + 0.5 cos 0.5, psi' = 0.2
  const State ds =
      veh.derivatives(state(1, 2, 0.5, 1.0, 0.5, 0.2), Forces{200, 10}, Vector3(3, -4, 2));
  EXPECT_NEAR(ds[0], 0.6378697925882713, 1e-15);
  EXPECT_NEAR(ds[1], 0.9182168195493894, 1e-15);
  EXPECT_DOUBLE_EQ(ds[2], 0.2);
  EXPECT_DOUBLE_EQ(ds[3], 59.5 / 215);
  EXPECT_DOUBLE_EQ(ds[4], -147.0 / 265);
  EXPECT_DOUBLE_EQ(ds[5], -27.0 / 80);

  // Negative velocities (the |.| terms keep drag opposing motion), no forces:
  //   m11 u' = 265*(-0.5)*(-0.2) + 70 + 100 = 196.5
  //   m22 v' = -215*(-1)*(-0.2) + 50 + 200*0.25 = 57
  //   m33 r' = (-50)*(-1)*(-0.5) + 10 + 100*0.04 = -11
  const Vector3 a = veh.accelerations(Vector3(-1.0, -0.5, -0.2), Forces{0, 0});
  EXPECT_DOUBLE_EQ(a[0], 196.5 / 215);
  EXPECT_DOUBLE_EQ(a[1], 57.0 / 265);
  EXPECT_DOUBLE_EQ(a[2], -11.0 / 80);
  EXPECT_DOUBLE_EQ(veh.sway_acceleration(-1.0, -0.5, -0.2), 57.0 / 265);
  // Heading pi/2: body surge is inertial +y.
  const State dn = veh.derivatives(state(0, 0, M_PI / 2, 2.0, 0.0, 0.0), Forces{});
  EXPECT_NEAR(dn[0], 0.0, 1e-15);
  EXPECT_NEAR(dn[1], 2.0, 1e-15);
}

TEST(Vehicle, DisturbanceEntersEachRowDividedByItsMass) {
  const Vehicle veh(VehicleParams::paper());
  const Vector3 nu(0.3, -0.1, 0.05);
  const Vector3 a0 = veh.accelerations(nu, Forces{5, 1});
  const Vector3 a1 = veh.accelerations(nu, Forces{5, 1}, Vector3(21.5, -26.5, 8));
  EXPECT_NEAR(a1[0] - a0[0], 0.1, 1e-14);
  EXPECT_NEAR(a1[1] - a0[1], -0.1, 1e-14);
  EXPECT_NEAR(a1[2] - a0[2], 0.1, 1e-14);
}

TEST(Vehicle, InverseDynamicsIsTheInverseOfAccelerations) {
  for (const VehicleParams& p :
       {VehicleParams::paper(), VehicleParams{100, 100, 30, 1, 2, 3, 4, 5, 6},
        VehicleParams{300, 120, 45, 0, 0, 0, 0, 0, 0}}) {
    const Vehicle veh(p);
    for (const Vector3& nu : {Vector3(0.1, 0.002, -0.01), Vector3(-1.2, 0.4, 0.7),
                              Vector3(0.0, 0.0, 0.0), Vector3(2.0, -0.3, -0.4)}) {
      const double u_dot = 0.37, r_dot = -0.11;
      const Forces f = veh.inverse_dynamics(nu[0], nu[1], nu[2], u_dot, r_dot);
      const Vector3 acc = veh.accelerations(nu, f);
      EXPECT_NEAR(acc[0], u_dot, 1e-13 * (1 + std::abs(f.F_u) / p.m11));
      EXPECT_NEAR(acc[2], r_dot, 1e-13 * (1 + std::abs(f.F_r) / p.m33));
      EXPECT_DOUBLE_EQ(acc[1], veh.sway_acceleration(nu[0], nu[1], nu[2]));
      // And the other way round: the forces that produced some accelerations.
      const Forces g{12.5, -3.25};
      const Vector3 b = veh.accelerations(nu, g);
      const Forces back = veh.inverse_dynamics(nu[0], nu[1], nu[2], b[0], b[2]);
      EXPECT_NEAR(back.F_u, g.F_u, 1e-12 * (1 + std::abs(p.m11 * b[0])));
      EXPECT_NEAR(back.F_r, g.F_r, 1e-12 * (1 + std::abs(p.m33 * b[2])));
    }
  }
}

TEST(Vehicle, SimulateConstantSurgeForceMatchesClosedForm) {
  // From rest with F_u = 170 N = Xu*1 + Xuu*1^2 and F_r = 0, the vehicle accelerates along
  // x with m11 u' = 170 - 70 u - 100 u^2 = -100 (u - 1)(u + 1.7), v = r = psi = 0:
  //   u(t) = -1.7 + 2.7 / (1 + a e^{-k t}),  k = 270/215, a = 1/1.7,
  //   x(t) = -1.7 t + 2.7 [t + ln((1 + a e^{-k t}) / (1 + a)) / k].
  const Vehicle veh(VehicleParams::paper());
  std::vector<double> t, Fu, Fr;
  for (int i = 0; i <= 100; ++i) {
    t.push_back(0.1 * i);
    Fu.push_back(170.0);
    Fr.push_back(0.0);
  }
  const Trajectory tr =
      simulate_open_loop(veh.params(), State::Zero(), t, Fu, Fr, nullptr, tolerances(1e-10, 1e-12));
  ASSERT_EQ(tr.states.size(), t.size());
  EXPECT_EQ(tr.t, t);
  EXPECT_GT(tr.steps, 0);
  EXPECT_GT(tr.rhs_evaluations, 0);
  const double k = 270.0 / 215.0, a = 1.0 / 1.7;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double q = a * std::exp(-k * t[i]);
    const double u = -1.7 + 2.7 / (1 + q);
    const double x = -1.7 * t[i] + 2.7 * (t[i] + std::log((1 + q) / (1 + a)) / k);
    // rtol 1e-10 on O(1) values: global errors ~1e-9; 1e-8 is a decade of margin.
    EXPECT_NEAR(tr.states[i][3], u, 1e-8) << t[i];
    EXPECT_NEAR(tr.states[i][0], x, 1e-8) << t[i];
    EXPECT_EQ(tr.states[i][1], 0.0);
    EXPECT_EQ(tr.states[i][2], 0.0);
    EXPECT_EQ(tr.states[i][4], 0.0);
    EXPECT_EQ(tr.states[i][5], 0.0);
  }
}

TEST(Vehicle, SimulateInterpolatesInputsLinearlyOnTheGrid) {
  // Pure yaw with linear drag only (Nrr = 0): m33 r' = -Nr r + F_r, F_r = c t on a
  // non-uniform grid (exactly linear, so the piecewise-linear interpolation is exact):
  //   r(t) = (c / Nr) [t - tau (1 - e^{-t/tau})],  tau = m33 / Nr,
  //   psi(t) = (c / Nr) [t^2/2 - tau t + tau^2 (1 - e^{-t/tau})].
  const VehicleParams p{215, 265, 80, 70, 100, 100, 200, 50, 0};
  const Vehicle veh(p);
  const double c = 2.0, tau = 80.0 / 50.0;
  const std::vector<double> t = {0.0, 0.3, 1.0, 1.1, 2.5, 4.0, 4.2, 7.0};
  std::vector<double> Fu(t.size(), 0.0), Fr;
  for (double ti : t) Fr.push_back(c * ti);
  const Trajectory tr =
      simulate_open_loop(veh.params(), State::Zero(), t, Fu, Fr, nullptr, tolerances(1e-10, 1e-12));
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double e = std::exp(-t[i] / tau);
    const double r = c / 50.0 * (t[i] - tau * (1 - e));
    const double psi = c / 50.0 * (t[i] * t[i] / 2 - tau * t[i] + tau * tau * (1 - e));
    EXPECT_NEAR(tr.states[i][5], r, 1e-9) << t[i];
    EXPECT_NEAR(tr.states[i][2], psi, 1e-9) << t[i];
    EXPECT_EQ(tr.states[i][3], 0.0);
  }
  // A step in the input between two grid points is a ramp over that interval: the
  // result differs from holding the first value, which proves the interpolation is used.
  const std::vector<double> t2 = {0.0, 1.0, 2.0};
  const Trajectory ramp =
      simulate_open_loop(veh.params(), State::Zero(), t2, {0, 0, 0}, {0, 10, 10});
  // Over [0, 1] F_r = 10 t: r(1) = (10/50)[1 - tau (1 - e^{-1/tau})].
  EXPECT_NEAR(ramp.states[1][5], 0.2 * (1 - tau * (1 - std::exp(-1 / tau))), 1e-7);
}

TEST(Vehicle, SimulateWithDisturbanceFunction) {
  // A constant surge disturbance of 170 N acts like F_u = 170 N.
  const Vehicle veh(VehicleParams::paper());
  const std::vector<double> t = {0.0, 1.0, 2.0, 5.0};
  const std::vector<double> zero(t.size(), 0.0), f170(t.size(), 170.0);
  const Trajectory a = simulate_open_loop(veh.params(), State::Zero(), t, f170, zero);
  const Trajectory b = simulate_open_loop(veh.params(), State::Zero(), t, zero, zero,
                                          [](double) { return Vector3(170.0, 0.0, 0.0); });
  for (std::size_t i = 0; i < t.size(); ++i)
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(a.states[i][j], b.states[i][j], 1e-7);
}
