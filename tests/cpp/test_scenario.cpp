// The paper scenario (scenario.hpp) and the signal table (signals.hpp): each defined once,
// the numbers of docs/paper.md#paper-scenario, and a table that covers every signal.
#include "test_helpers.hpp"

#include <set>

using namespace auvtrack;
using namespace auvtrack_test;

TEST(PaperScenarioNumbers, AreThePapers) {
  const PaperScenario& s = paper_scenario();
  EXPECT_EQ(&s, &paper_scenario());  // one instance
  EXPECT_EQ(s.params, VehicleParams::paper());
  EXPECT_EQ(s.params.m11, 215.0);
  EXPECT_EQ(s.params.m22, 265.0);
  EXPECT_EQ(s.params.m33, 80.0);
  EXPECT_EQ(s.rigid_body.m, 185.0);
  EXPECT_EQ(s.rigid_body.Iz, 50.0);
  EXPECT_EQ(s.rigid_body.X_udot, -30.0);
  EXPECT_EQ(s.rigid_body.Y_vdot, -80.0);
  EXPECT_EQ(s.rigid_body.N_rdot, -30.0);
  // Both forms describe the same vehicle.
  const VehicleParams& p = s.params;
  const RigidBodyParams& rb = s.rigid_body;
  EXPECT_EQ(VehicleParams::from_rigid_body(rb.m, rb.Iz, rb.X_udot, rb.Y_vdot, rb.N_rdot, p.Xu,
                                           p.Xuu, p.Yv, p.Yvv, p.Nr, p.Nrr),
            p);
  EXPECT_EQ(s.radius, 10.0);
  EXPECT_EQ(s.rate, 0.01);
  EXPECT_EQ(s.kp, Vector2(25.0, 25.0));
  EXPECT_EQ(s.kd, Vector2(5.0, 5.0));
  EXPECT_EQ(s.lookahead, 1.0);
  EXPECT_EQ(s.initial_error, Vector3(0.5, 1.0, 1.0));
  EXPECT_EQ(s.t_end, 2 * M_PI / 0.01);
  EXPECT_EQ(s.dt, 0.1);
  EXPECT_EQ(s.rtol, 1e-8);
  EXPECT_EQ(s.atol, 1e-10);
  // The vehicle at rest with that error on the circle: (0.5, 11, 1 - gamma0, 0, 0, 0);
  // gamma0 = 0.0214050877335 rad is the quasi-steady side-slip (docs/paper.md).
  const ReferenceModel ref(p, std::make_shared<Circle>(s.radius, s.rate));
  const State s0 = InitialCondition::from_pose_error(s.initial_error)
                       .resolve(ref.evaluate(0.0, ref.initial_state(0.0)));
  EXPECT_NEAR(s0[0], 0.5, 1e-12);
  EXPECT_NEAR(s0[1], 11.0, 1e-12);
  EXPECT_NEAR(s0[2], 0.9785949122665, 1e-12);
  EXPECT_EQ(s0.tail<3>(), Vector3::Zero());
}

TEST(SignalTable, ClosedLoopSignalsInOrderWithUnits) {
  const std::vector<std::string> expected = {
      "t",     "x",   "y",   "psi", "u",     "v",     "r",     "F_u", "F_r", "x_e",  "y_e",
      "psi_e", "u_e", "v_e", "r_e", "X_ext", "Y_ext", "N_ext", "u_r", "v_r", "V_cx", "V_cy"};
  const auto& table = sample_signals();
  ASSERT_EQ(table.size(), expected.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    EXPECT_EQ(table[i].name, expected[i]);
    EXPECT_GT(std::string(table[i].description).size(), 3u) << table[i].name;
  }
  EXPECT_EQ(std::string(sample_signal("F_r").unit), "N m");
  EXPECT_EQ(std::string(sample_signal("psi_e").unit), "rad");
  EXPECT_EQ(std::string(sample_signal("r").unit), "rad/s");
  EXPECT_EQ(std::string(sample_signal("N_ext").unit), "N m");
  EXPECT_TRUE(throws_invalid([] { sample_signal("nope"); }, "signal"));
  // Each entry reads its own number of a Sample.
  Sample s;
  s.t = 1.0;
  s.state = state(2, 3, 4, 5, 6, 7);
  s.forces = Forces{8, 9};
  s.errors = state(10, 11, 12, 13, 14, 15);
  s.disturbance = Vector3(16, 17, 18);
  s.relative_velocity = Vector2(19, 20);
  s.current = Vector2(21, 22);
  for (std::size_t i = 0; i < table.size(); ++i) EXPECT_EQ(table[i].of(s), double(i + 1));
}

TEST(SignalTable, ReferenceSignalsCoverEveryReferencePointField) {
  const auto& table = reference_signals();
  // ReferencePoint holds only doubles: the table has one entry per field, each distinct.
  ASSERT_EQ(table.size(), sizeof(ReferencePoint) / sizeof(double));
  ReferencePoint p;
  for (std::size_t i = 0; i < table.size(); ++i) p.*(table[i].member) = double(i);
  std::set<std::string> names;
  for (std::size_t i = 0; i < table.size(); ++i) {
    EXPECT_EQ(p.*(table[i].member), double(i)) << table[i].name;  // no two share a field
    names.insert(table[i].name);
  }
  EXPECT_EQ(names.size(), table.size());
  EXPECT_EQ(reference_signal("gamma").member, &ReferencePoint::gamma);
  EXPECT_EQ(std::string(reference_signal("r_dot").unit), "rad/s^2");
  EXPECT_TRUE(throws_invalid([] { reference_signal("nope"); }, "signal"));
}
