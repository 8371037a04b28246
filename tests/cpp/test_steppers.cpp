// The steppers (simulator.hpp) that simulate() and the FMUs are built on: the same calls
// give the same numbers, snapshots re-run to the solver tolerance, restarts only when a
// value changes; the plant and tracker halves on their own and co-simulated.
#include "checked_values.hpp"

#include <limits>
#include "test_helpers.hpp"

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

const VehicleParams kPaper = VehicleParams::paper();

std::shared_ptr<const InverseDynamicsController> look_ahead() {
  return std::make_shared<InverseDynamicsController>(kPaper, Vector2(25, 25), Vector2(5, 5), 1.0);
}
/// The paper scenario's start (docs/paper.md#paper-scenario): at rest, 0.5 m, 1 m, 1 rad off.
InitialCondition paper_start() {
  const std::vector<double> e = auvtrack_test::checked_vector("paper_scenario", "initial_error");
  return InitialCondition::from_pose_error(Vector3(e.at(0), e.at(1), e.at(2)));
}

void expect_same_sample(const Sample& a, const Sample& b) {
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.state, b.state) << "t = " << a.t;
  EXPECT_EQ(a.errors, b.errors) << "t = " << a.t;
  EXPECT_EQ(a.forces.F_u, b.forces.F_u) << "t = " << a.t;
  EXPECT_EQ(a.forces.F_r, b.forces.F_r) << "t = " << a.t;
  EXPECT_EQ(a.reference.psi, b.reference.psi) << "t = " << a.t;
  EXPECT_EQ(a.reference.F_u, b.reference.F_u) << "t = " << a.t;
}

/// Tolerance for two runs of the same problem that differ by a solver restart: each has a
/// global error of at most ~100 local tolerances (rtol |y| + atol), |y| <= 12 (positions
/// on the 10 m circle), rtol 1e-8, atol 1e-10.
constexpr double kRerunTol = 100 * (1e-8 * 12 + 1e-10);

}  // namespace

TEST(ClosedLoopStepper, AdvancingOverTheGridIsSimulate) {
  const double t_end = 60.05, dt = 0.1;  // t_end not a multiple of dt: last point t_end
  const SimulationResult r = simulate(kPaper, circle(), look_ahead(), t_end, dt, paper_start());
  ClosedLoopStepper st(kPaper, circle(), look_ahead(), paper_start());
  st.set_stop_time(t_end);  // as simulate() does: nothing is evaluated beyond t_end
  const std::vector<double> grid = time_grid(0.0, t_end, dt);
  ASSERT_EQ(grid.size(), r.samples.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    st.advance_to(grid[i]);
    EXPECT_EQ(st.time(), grid[i]);
    expect_same_sample(st.sample(), r.samples[i]);
    EXPECT_EQ(st.state(), r.samples[i].state);
  }
  EXPECT_EQ(st.stats().steps, r.stats.steps);
  EXPECT_EQ(st.stats().rhs_evaluations, r.stats.rhs_evaluations);
  EXPECT_EQ(st.stats().restarts, 0);
  EXPECT_EQ(st.forces().F_u, r.samples.back().forces.F_u);
  // A coarser output grid does not change the solution beyond the solver tolerance
  // (interpolated output: the step sequence is nearly independent of the grid).
  ClosedLoopStepper coarse(kPaper, circle(), look_ahead(), paper_start());
  coarse.advance_to(t_end);
  EXPECT_LT((coarse.state() - r.samples.back().state).cwiseAbs().maxCoeff(), kRerunTol);
}

TEST(ClosedLoopStepper, SaveRestoreRerunsToSolverTolerance) {
  ClosedLoopStepper st(kPaper, figure_eight(0.3), look_ahead(), paper_start());
  st.advance_to(20.0);
  const ClosedLoopStepper::Snapshot snap = st.save();
  EXPECT_EQ(snap.t, 20.0);
  EXPECT_EQ(snap.y.head<6>(), st.state());
  EXPECT_EQ(snap.y.tail<2>(), st.reference_state());
  std::vector<Sample> first;
  for (double t = 21.0; t <= 60.0; t += 1.0) {
    st.advance_to(t);
    first.push_back(st.sample());
  }
  const long restarts = st.stats().restarts;
  st.restore(snap);
  EXPECT_EQ(st.time(), 20.0);
  EXPECT_EQ(st.state(), snap.y.head<6>());
  EXPECT_EQ(st.stats().restarts, restarts + 1);  // restore reinitializes the solver
  std::size_t k = 0;
  double worst = 0;
  for (double t = 21.0; t <= 60.0; t += 1.0, ++k) {
    st.advance_to(t);
    const Sample s = st.sample();
    worst = std::max(worst, (s.state - first[k].state).cwiseAbs().maxCoeff());
    EXPECT_LT((s.state - first[k].state).cwiseAbs().maxCoeff(), kRerunTol) << "t = " << t;
    EXPECT_NEAR(s.forces.F_u, first[k].forces.F_u, 1e-6 * (1 + std::abs(s.forces.F_u)));
  }
  // It is a re-run, not a copy: the restart changes the step sequence slightly.
  EXPECT_GT(worst, 0.0);
  // Restoring into a different stepper of the same set-up, then the same calls: identical
  // (CVODE's first step after a (re)start depends on the first output time, so the calls
  // must be the same).
  ClosedLoopStepper other(kPaper, figure_eight(0.3), look_ahead(), paper_start());
  other.restore(snap);
  for (double t = 21.0; t <= 60.0; t += 1.0) other.advance_to(t);
  EXPECT_EQ(other.state(), st.state());
}

// CVODE steps past the last output; a stop time set between that output and CVODE's own
// time (which CVODE itself refuses) is reached from the output, after a restart there.
TEST(ClosedLoopStepper, StopTimeBehindTheSolversOwnTimeRestartsAtTheLastOutput) {
  ClosedLoopStepper st(kPaper, circle(), look_ahead(), paper_start());
  st.advance_to(100.0);  // steps of about 0.3 s here
  const long restarts = st.stats().restarts;
  st.set_stop_time(100.01);
  st.advance_to(100.005);
  st.advance_to(100.01);
  EXPECT_EQ(st.time(), 100.01);
  EXPECT_EQ(st.stats().restarts, restarts + 1);
  EXPECT_TRUE(throws_invalid([&] { st.advance_to(100.02); }, "t"));
  // The same motion as without the stop time, to the solver tolerance.
  ClosedLoopStepper free_run(kPaper, circle(), look_ahead(), paper_start());
  free_run.advance_to(100.0);
  free_run.advance_to(100.01);
  EXPECT_LT((st.state() - free_run.state()).cwiseAbs().maxCoeff(), kRerunTol);
  // A stop time ahead of CVODE's own time needs no restart.
  st.set_stop_time(130.0);
  st.advance_to(101.0);
  EXPECT_EQ(st.stats().restarts, restarts + 1);
}

TEST(ClosedLoopStepper, SetDisturbanceRestartsOnlyOnAChange) {
  ClosedLoopStepper st(kPaper, circle(), look_ahead(), paper_start());
  st.advance_to(10.0);
  const long r0 = st.stats().restarts;
  // (Vector3::Zero() itself is an Eigen expression: ambiguous between the overloads)
  st.set_disturbance(Vector3(0.0, 0.0, 0.0));  // the current value: no restart
  EXPECT_EQ(st.stats().restarts, r0);
  st.advance_to(20.0);
  st.set_disturbance(Vector3(10.0, 0.0, 0.0));  // a new value: restart
  EXPECT_EQ(st.stats().restarts, r0 + 1);
  EXPECT_EQ(st.sample().disturbance, Vector3(10.0, 0.0, 0.0));
  st.set_disturbance(Vector3(10.0, 0.0, 0.0));  // same again: no restart
  EXPECT_EQ(st.stats().restarts, r0 + 1);
  st.advance_to(30.0);
  // The disturbance acts: compare with an undisturbed twin.
  ClosedLoopStepper twin(kPaper, circle(), look_ahead(), paper_start());
  twin.advance_to(10.0);
  twin.advance_to(30.0);
  EXPECT_GT((st.state() - twin.state()).head<2>().norm(), 1e-4);
  // A function disturbance always reinitializes.
  st.set_disturbance(DisturbanceFunction([](double) { return Vector3(1.0, 0.0, 0.0); }));
  EXPECT_EQ(st.stats().restarts, r0 + 2);
  st.advance_to(31.0);
  EXPECT_EQ(st.sample().disturbance, Vector3(1.0, 0.0, 0.0));
}

TEST(ClosedLoopStepper, DisturbanceSetThroughTheStepperEqualsOneGivenUpFront) {
  // Given from t0 in the constructor or set at t0 before the first step: the same problem.
  const Vector3 d(10.0, 5.0, 2.0);
  ClosedLoopStepper a(kPaper, circle(), look_ahead(), paper_start(), SimulationSetup{},
                      Disturbance(d));
  ClosedLoopStepper b(kPaper, circle(), look_ahead(), paper_start());
  b.set_disturbance(d);
  a.advance_to(50.0);
  b.advance_to(50.0);
  EXPECT_EQ(a.state(), b.state());
}

TEST(ClosedLoopStepper, SnapshotRestoresTheHeldDisturbance) {
  ClosedLoopStepper st(kPaper, circle(), look_ahead(), paper_start());
  st.advance_to(5.0);
  const auto snap = st.save();  // disturbance zero
  st.set_disturbance(Vector3(20.0, 0.0, 0.0));
  st.advance_to(10.0);
  const State disturbed = st.state();
  st.restore(snap);
  EXPECT_EQ(st.sample().disturbance, Vector3::Zero());
  st.advance_to(10.0);
  ClosedLoopStepper clean(kPaper, circle(), look_ahead(), paper_start());
  clean.advance_to(10.0);
  EXPECT_LT((st.state() - clean.state()).cwiseAbs().maxCoeff(), kRerunTol);
  EXPECT_GT((st.state() - disturbed).head<2>().norm(), 1e-4);
}

TEST(ClosedLoopStepper, AdvancingBackwardsIsAnError) {
  ClosedLoopStepper st(kPaper, circle(), look_ahead());
  st.advance_to(5.0);
  EXPECT_TRUE(throws_invalid([&] { st.advance_to(4.0); }, "t"));
  st.advance_to(5.0);  // same time: fine
  EXPECT_EQ(st.time(), 5.0);
}

TEST(PlantStepper, HeldOpenLoopForcesKeepTheVehicleOnTheReference) {
  // On the circle the open-loop forces are constant; from a state on the reference the
  // plant alone follows it. Open loop the position is neutrally stable (errors are not
  // damped), so the solver's error accumulates: rtol 1e-10 keeps it ~1e-8 m over 100 s;
  // bound 1e-6 m, against a 1 N force error giving ~1 m.
  SolverOptions opt;
  opt.rtol = 1e-10;
  opt.atol = 1e-12;
  ReferenceGenerator gen(kPaper, circle(), Formulation::Sideslip, {}, 0.0, opt);
  const ReferencePoint r0 = gen.at(0.0);
  PlantStepper plant(kPaper, on_reference(r0), 0.0, opt);
  plant.set_inputs(Forces{r0.F_u, r0.F_r});
  for (double t = 10.0; t <= 100.0; t += 10.0) {
    plant.advance_to(t);
    EXPECT_EQ(plant.time(), t);
    const ReferencePoint rt = gen.at(t);
    const State e = tracking_errors(plant.state(), rt);
    EXPECT_LT(std::hypot(e[0], e[1]), 1e-6) << t;
    EXPECT_LT(std::abs(e[2]), 1e-7) << t;
    EXPECT_LT(e.tail<3>().cwiseAbs().maxCoeff(), 1e-9) << t;
  }
  // The same with F_u 1 N too large drifts visibly (the test can fail).
  PlantStepper off(kPaper, on_reference(r0), 0.0, opt);
  off.set_inputs(Forces{r0.F_u + 1.0, r0.F_r});
  off.advance_to(100.0);
  const State e = tracking_errors(off.state(), gen.at(100.0));
  EXPECT_GT(std::hypot(e[0], e[1]), 0.1);
}

TEST(PlantStepper, DerivativesInputsRestartsAndSnapshots) {
  const State s0 = state(1.0, 2.0, 0.3, 0.5, -0.1, 0.05);
  PlantStepper p(kPaper, s0, 5.0);
  EXPECT_EQ(p.time(), 5.0);
  EXPECT_EQ(p.state(), s0);
  const Forces f{40.0, -3.0};
  const Vector3 d(1.0, 2.0, -0.5);
  p.set_inputs(f, d);
  EXPECT_EQ(p.derivatives(), Vehicle(kPaper).derivatives(s0, f, d));
  p.advance_to(6.0);
  const long r1 = p.stats().restarts;
  p.set_inputs(f, d);  // unchanged: no restart
  p.advance_to(7.0);
  EXPECT_EQ(p.stats().restarts, r1);
  const PlantStepper::Snapshot snap = p.save();
  EXPECT_EQ(snap.t, 7.0);
  EXPECT_EQ(snap.forces.F_u, 40.0);
  EXPECT_EQ(snap.disturbance, d);
  p.set_inputs(Forces{0.0, 0.0}, d);  // changed: restart at the next advance
  p.advance_to(8.0);
  EXPECT_EQ(p.stats().restarts, r1 + 1);
  const State unforced = p.state();
  p.restore(snap);
  EXPECT_EQ(p.time(), 7.0);
  p.advance_to(8.0);
  EXPECT_GT((p.state() - unforced).cwiseAbs().maxCoeff(), 1e-3);  // the inputs came back
  // Held inputs equal simulate_open_loop with constant inputs, to the solver tolerance.
  PlantStepper q(kPaper, s0, 0.0);
  q.set_inputs(f, d);
  const std::vector<double> t = {0.0, 1.0, 2.0, 3.0};
  const Trajectory tr =
      simulate_open_loop(kPaper, s0, t, std::vector<double>(4, f.F_u),
                         std::vector<double>(4, f.F_r), [d](double) { return d; });
  for (std::size_t i = 1; i < t.size(); ++i) {
    q.advance_to(t[i], /*stop_exactly=*/true);
    EXPECT_LT((q.state() - tr.states[i]).cwiseAbs().maxCoeff(), 1e-6) << t[i];
  }
  // set_state replaces the state at the current time.
  q.set_state(s0);
  EXPECT_EQ(q.state(), s0);
  EXPECT_EQ(q.time(), 3.0);
  q.advance_to(4.0);
  EXPECT_LT((q.state() - tr.states[1]).cwiseAbs().maxCoeff(), 1e-6);  // autonomous: shift
}

TEST(TrackerStepper, RespondsWithOpenLoopForcesAtZeroError) {
  TrackerStepper tr(figure_eight(0.3), look_ahead());
  ReferenceGenerator gen(kPaper, figure_eight(0.3));
  for (double t : {0.0, 10.0, 50.5, 200.0}) {
    tr.advance_to(t);
    gen.at(t);
    const ReferencePoint ref = tr.reference();
    // Same ODE, same options; at(t) stops CVODE at t while the stepper steps past and
    // interpolates, so they agree to the solver tolerance: each has a global error of at
    // most ~100 local tolerances (rtol |psi| + atol, |psi| <= ~3 rad here).
    const ReferencePoint g = gen.at(t);
    EXPECT_NEAR(ref.psi, g.psi, 100 * (1e-8 * 3 + 1e-10)) << t;
    EXPECT_NEAR(ref.F_u, g.F_u, 1e-6 * std::abs(g.F_u)) << t;
    const Sample s = tr.respond(on_reference(ref));
    EXPECT_EQ(s.t, t);
    EXPECT_TRUE(near_rel(s.forces.F_u, ref.F_u, 1e-9)) << t;
    EXPECT_TRUE(near_rel(s.forces.F_r, ref.F_r, 1e-9)) << t;
    EXPECT_EQ(s.errors, State::Zero());
    // Away from the reference it is the controller's output for that state.
    const State m = on_reference(ref) + state(0.2, -0.1, 0.05, 0.0, 0.01, 0.0);
    const Sample sm = tr.respond(m);
    const Forces f = look_ahead()->forces(m, ref);
    EXPECT_EQ(sm.forces.F_u, f.F_u);
    EXPECT_EQ(sm.forces.F_r, f.F_r);
    EXPECT_NEAR(sm.errors[0], 0.2, 1e-12);
  }
  const TrackerStepper::Snapshot snap = tr.save();
  tr.advance_to(300.0);
  const double psi300 = tr.reference().psi;
  tr.restore(snap);
  EXPECT_EQ(tr.time(), 200.0);
  tr.advance_to(300.0);
  EXPECT_NEAR(tr.reference().psi, psi300, kRerunTol);
}

TEST(TrackerStepper, CoSimulatedWithThePlantConverges) {
  // AUVPlant + AUVTracker as an importer would couple them: forces held over each
  // communication step of 0.01 s. The zero-order hold is a small perturbation of the
  // continuous loop (K_D dt = 0.05), so the loop still converges to the reference: the
  // held forces are then constant (circle) and the steady error vanishes.
  TrackerStepper tr(circle(), look_ahead());
  const ReferencePoint r0 = tr.reference();
  PlantStepper plant(kPaper, paper_start().resolve(r0), 0.0);
  const double h = 0.01;
  for (int k = 0; k < 15000; ++k) {
    const Sample out = tr.respond(plant.state());
    plant.set_inputs(out.forces);
    const double t = (k + 1) * h;
    plant.advance_to(t);
    tr.advance_to(t);
  }
  const Sample end = tr.respond(plant.state());
  EXPECT_NEAR(end.t, 150.0, 1e-9);
  EXPECT_LT(position_error(end), 1e-4);
  EXPECT_LT(std::abs(end.errors[2]), 1e-4);
  EXPECT_NEAR(end.forces.F_u, end.reference.F_u, 1e-3);
}

TEST(TrackerStepper, AFailedAdvanceLeavesTimeAndStateTogether) {
  // A path straight for t < 30 s, then turning (y = c (t - 30)^4 beyond: C^3). On the
  // straight part the paper formulation's s decays at Yv / (m22 - m11) = 2 /s, so by
  // t = 30 s its integrated u_R equals v_P to the last bit: its spurious branch. When the
  // path turns, check_solution() rejects the accepted solution. The stepper must then
  // still report the last accepted time together with the state of that time (it is what
  // an FMU state saved now holds). ClosedLoopStepper::advance_to commits the same way.
  // (In the closed loop the same path happens to stop u_R one rounding unit below v_P,
  // and the reference escapes the branch: no deterministic failure to test there.)
  const double v = 0.2, T = 30.0, c = 1e-4;
  auto path = std::make_shared<FunctionPath>([=](double t) {
    const double d = std::max(t - T, 0.0);
    PathDerivatives D;
    D << v * t, v, 0.0, 0.0, c * d * d * d * d, 4 * c * d * d * d, 12 * c * d * d, 24 * c * d;
    return D;
  });
  SimulationSetup setup;
  setup.formulation = Formulation::Paper;
  setup.reference_start = ReferenceStart{std::nullopt, 0.19};
  TrackerStepper st(path, look_ahead(), setup);
  TrackerStepper twin(path, look_ahead(), setup);
  double last_good = 0.0;
  bool failed = false;
  for (int k = 1; k <= 600 && !failed; ++k) {
    const double t = 0.1 * k;
    try {
      st.advance_to(t);
      twin.advance_to(t);
      last_good = t;
    } catch (const InfeasibleReference& e) {
      EXPECT_NE(std::string(e.what()).find("spurious branch"), std::string::npos) << e.what();
      EXPECT_GT(e.time(), T);
      EXPECT_LT(e.time(), T + 5.0);
      failed = true;
    }
  }
  ASSERT_TRUE(failed);
  EXPECT_EQ(st.time(), last_good);
  EXPECT_EQ(st.save().t, last_good);
  EXPECT_EQ(st.save().z, twin.save().z);  // the twin stopped at last_good, same steps
  EXPECT_EQ(st.reference().u, v);         // on the branch, as the premise says
}

TEST(TrackerStepper, StopTimeKeepsThePathUnevaluatedBeyondIt) {
  // The circle, recording the latest time at which it was evaluated. CV_NORMAL steps past
  // each output time and interpolates, so without a stop time the reference ODE evaluates
  // the path beyond the last output (its smooth solution takes steps of many seconds);
  // with one it never does.
  auto latest = std::make_shared<double>(-1.0);
  const auto path = std::make_shared<FunctionPath>([latest](double t) {
    *latest = std::max(*latest, t);
    return Circle().evaluate(t);
  });
  const double t_stop = 20.0;
  TrackerStepper free_run(path, look_ahead());
  for (int k = 1; k <= 40; ++k) free_run.advance_to(0.5 * k);
  ASSERT_GT(*latest, t_stop);  // the premise: without a stop time CVODE steps past it

  *latest = -1.0;
  TrackerStepper st(path, look_ahead());
  st.set_stop_time(t_stop);
  for (int k = 1; k <= 40; ++k) {
    st.advance_to(0.5 * k);
    EXPECT_LE(*latest, t_stop) << "t = " << 0.5 * k;
  }
  EXPECT_EQ(st.time(), t_stop);
  // The same reference as without the stop time, to the solver tolerance.
  EXPECT_LT((st.save().z - free_run.save().z).cwiseAbs().maxCoeff(), kRerunTol);
  // Past the stop time is an error that changes nothing; a stop time behind the current
  // time is rejected.
  EXPECT_TRUE(throws_invalid([&] { st.advance_to(t_stop + 0.1); }, "t"));
  EXPECT_EQ(st.time(), t_stop);
  EXPECT_TRUE(throws_invalid([&] { st.set_stop_time(t_stop - 1.0); }, "stop_time"));
  EXPECT_TRUE(throws_invalid([&] { st.set_stop_time(std::nan("")); }, "stop_time"));
  st.set_stop_time(30.0);
  st.advance_to(30.0);
  EXPECT_EQ(st.time(), 30.0);
}

TEST(TrackerStepper, InfeasibleReferenceIsReportedWithItsTime) {
  // decaying_line(1) from gamma0 = 0.1: u_R = v_P cos(gamma) reaches zero at about 0.742 s
  // (both formulations; measured with the reference generator). The tracker reports it as
  // InfeasibleReference with that time, as the closed loop does, and keeps the last
  // accepted time and state.
  for (Formulation f : {Formulation::Sideslip, Formulation::Paper}) {
    SimulationSetup setup;
    setup.formulation = f;
    setup.reference_start.gamma0 = 0.1;
    TrackerStepper st(decaying_line(1.0), look_ahead(), setup);
    st.set_stop_time(5.0);
    double last_good = 0.0;
    bool failed = false;
    for (int k = 1; k <= 500 && !failed; ++k) {
      try {
        st.advance_to(0.01 * k);
        last_good = 0.01 * k;
      } catch (const InfeasibleReference& e) {
        EXPECT_GT(e.time(), 0.6) << to_string(f);
        EXPECT_LT(e.time(), 0.8) << to_string(f);
        EXPECT_TRUE(contains(e.what(), "reached zero")) << e.what();
        failed = true;
      }
    }
    EXPECT_TRUE(failed) << to_string(f);
    EXPECT_EQ(st.time(), last_good);
    EXPECT_GT(last_good, 0.5);
  }
}

TEST(Steppers, ASolverFailureWithAFeasibleReferenceStaysASolverError) {
  // Too little work allowed (max_steps = 1) on the feasible circle: the reference check
  // finds nothing infeasible, so the solver's own error is reported by every stepper.
  SimulationSetup setup;
  setup.solver.max_steps = 1;
  TrackerStepper tr(circle(), look_ahead(), setup);
  EXPECT_THROW(tr.advance_to(300.0), SolverError);
  EXPECT_EQ(tr.time(), 0.0);
  ClosedLoopStepper cl(kPaper, circle(), look_ahead(), paper_start(), setup);
  EXPECT_THROW(cl.advance_to(300.0), SolverError);
  EXPECT_EQ(cl.time(), 0.0);
  PlantStepper pl(kPaper, State::Zero(), 0.0, setup.solver);
  pl.set_inputs(Forces{170.0, 10.0});
  EXPECT_THROW(pl.advance_to(300.0), SolverError);
  EXPECT_EQ(pl.time(), 0.0);
}

// ------------------------------------------------------------------ combined disturbances

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST(Disturbance, BodyPartPlusTheInertialForceTurnedIntoBodyAxes) {
  const InertialForce F{3.0, -2.0};
  const Vector3 body(1.0, 0.5, -0.25);
  for (double psi : {0.0, 0.7, -2.5}) {
    const double c = std::cos(psi), s = std::sin(psi);
    const Vector3 turned(c * 3.0 - s * 2.0, -s * 3.0 - c * 2.0, 0.0);
    EXPECT_EQ(Disturbance(F).at(1.0, psi), F.body(psi));
    EXPECT_LT((Disturbance(body, F).at(1.0, psi) - (body + turned)).cwiseAbs().maxCoeff(), 1e-15);
    const Disturbance fn([](double t) { return Vector3(t, 0.0, 0.0); }, F);
    EXPECT_EQ(fn.at(2.0, psi), Vector3(2.0, 0.0, 0.0) + F.body(psi));
  }
  EXPECT_TRUE(Disturbance(body).with_inertial(F).same_held(Disturbance(body, F)));
  EXPECT_TRUE(Disturbance(body).same_held(Disturbance(body, InertialForce{})));
  EXPECT_FALSE(Disturbance(body).same_held(Disturbance(body, F)));
  EXPECT_FALSE(Disturbance(body, F).body_only().is_inertial());
  EXPECT_TRUE(
      throws_invalid([&] { Disturbance(body, InertialForce{kNaN, 0.0}); }, "disturbance.X"));
  EXPECT_TRUE(throws_invalid([&] { Disturbance(body).with_inertial(InertialForce{0.0, kInf}); },
                             "disturbance.Y"));
  EXPECT_TRUE(throws_invalid([&] { Disturbance(Vector3(kNaN, 0, 0), F); }, "disturbance"));
}

TEST(PlantStepper, InertialForceSetMidRunAndHeldInTheSnapshot) {
  const State s0 = state(1.0, 2.0, 0.3, 0.5, -0.1, 0.05);
  const Forces f{40.0, -3.0};
  const Disturbance d(Vector3(1.0, 2.0, -0.5), InertialForce{20.0, -12.0});
  PlantStepper p(kPaper, s0, 0.0);
  p.set_inputs(f);
  p.advance_to(5.0);
  const State at5 = p.state();
  p.set_disturbance(d);
  // The derivatives are the model's with the body part plus R(psi)^T (X, Y).
  EXPECT_EQ(p.derivatives(), Vehicle(kPaper).derivatives(at5, f, d.at(5.0, at5[2])));
  p.advance_to(10.0);
  // The same as a stepper started at 5 s with that state and disturbance (both restart
  // CVODE at 5 s from the same state: the same numbers).
  PlantStepper q(kPaper, at5, 5.0);
  q.set_inputs(f, d);
  q.advance_to(10.0);
  EXPECT_EQ(p.state(), q.state());
  // ... and as simulate_open_loop over the two segments.
  const Trajectory tr =
      simulate_open_loop(kPaper, at5, {5.0, 10.0}, {f.F_u, f.F_u}, {f.F_r, f.F_r}, d);
  EXPECT_LT((tr.states.back() - p.state()).cwiseAbs().maxCoeff(), 1e-6);
  const long restarts = p.stats().restarts;
  p.set_disturbance(d);  // unchanged: no restart
  p.set_inputs(f, d);
  p.advance_to(11.0);
  EXPECT_EQ(p.stats().restarts, restarts);
  // The snapshot holds the inertial force: restored into a stepper without one, the run
  // continues with it.
  const PlantStepper::Snapshot snap = p.save();
  EXPECT_EQ(snap.inertial, (InertialForce{20.0, -12.0}));
  EXPECT_EQ(snap.disturbance, Vector3(1.0, 2.0, -0.5));
  p.advance_to(12.0);
  PlantStepper r(kPaper, s0, 0.0);
  r.restore(snap);
  EXPECT_TRUE(r.disturbance().same_held(d));
  r.advance_to(12.0);
  EXPECT_LT((r.state() - p.state()).cwiseAbs().maxCoeff(), 1e-6);
  // An InertialForce makes a difference.
  PlantStepper w(kPaper, at5, 5.0);
  w.set_inputs(f, Vector3(1.0, 2.0, -0.5));
  w.advance_to(10.0);
  EXPECT_GT((w.state() - q.state()).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(ClosedLoopStepper, BodyAndInertialPartsAndTheSnapshot) {
  const Disturbance both(Vector3(2.0, -1.0, 0.5), InertialForce{3.0, 4.0});
  ClosedLoopStepper cl(kPaper, std::make_shared<Circle>(), look_ahead(),
                       InitialCondition::on_reference(), {}, both);
  cl.advance_to(5.0);
  Sample s = cl.sample();
  EXPECT_EQ(s.disturbance, both.at(5.0, s.state[2]));
  const ClosedLoopStepper::Snapshot snap = cl.save();
  EXPECT_EQ(snap.disturbance, Vector3(2.0, -1.0, 0.5));  // the held body part only
  cl.set_disturbance(InertialForce{-1.0, 1.0});          // replaces both parts
  EXPECT_FALSE(cl.disturbance().same_held(both));
  EXPECT_EQ(cl.disturbance().constant(), Vector3::Zero());
  cl.advance_to(6.0);
  cl.restore(snap);  // the held body part comes back, the inertial force is kept
  EXPECT_TRUE(
      cl.disturbance().same_held(Disturbance(Vector3(2.0, -1.0, 0.5), InertialForce{-1.0, 1.0})));
}
