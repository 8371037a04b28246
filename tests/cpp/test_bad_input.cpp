// Bad input never crashes and never gives silent NaN: every bad argument is an
// InvalidArgument naming the parameter; an infeasible reference is an InfeasibleReference
// carrying the time; a CVODE failure is a SolverError with the flag name and the time; an
// exception thrown inside the right-hand side reaches the caller with its own type.
#include "test_helpers.hpp"

#include <limits>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

const VehicleParams kPaper = VehicleParams::paper();
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

std::shared_ptr<const InverseDynamicsController> look_ahead(const VehicleParams& p = kPaper) {
  return std::make_shared<InverseDynamicsController>(p, Vector2(25, 25), Vector2(5, 5), 1.0);
}

/// Straight line along x slowing down at a [m/s^2] from 0.2 m/s: x' = 0.2 - a t, zero at
/// t = 0.2 / a, reversing afterwards.
PathPtr slowing_line(double a) {
  return std::make_shared<FunctionPath>(
      [a](double t) {
        PathDerivatives d = PathDerivatives::Zero();
        d(0, 0) = 0.2 * t - 0.5 * a * t * t;
        d(0, 1) = 0.2 - a * t;
        d(0, 2) = -a;
        return d;
      },
      "slowing line");
}

struct PathBoom : std::logic_error {
  using std::logic_error::logic_error;
};

/// A circle whose evaluation throws a user exception after t_fail.
PathPtr throwing_circle(double t_fail) {
  return std::make_shared<FunctionPath>(
      [t_fail](double t) {
        if (t > t_fail) throw PathBoom("path data ends");
        return Circle().evaluate(t);
      },
      "throwing circle");
}

/// A user path (not FunctionPath, so unchecked) whose acceleration turns NaN after 5 s:
/// the reference's omega and the right-hand side become NaN.
class NaNAfterFive final : public Path {
 public:
  PathDerivatives evaluate(double t) const override {
    PathDerivatives d = Circle().evaluate(t);
    if (t > 5.0) d(1, 2) = std::nan("");
    return d;
  }
  std::string repr() const override { return "NaNAfterFive"; }
};

}  // namespace

// ------------------------------------------------------------------ vehicle parameters

TEST(BadInput, VehicleParamsMassesMustBePositiveAndFinite) {
  for (const char* name : {"m11", "m22", "m33"}) {
    for (double bad : {0.0, -1.0, kNaN, kInf, -kInf}) {
      VehicleParams p = kPaper;
      double VehicleParams::* field = std::string(name) == "m11"   ? &VehicleParams::m11
                                      : std::string(name) == "m22" ? &VehicleParams::m22
                                                                   : &VehicleParams::m33;
      p.*field = bad;
      EXPECT_TRUE(throws_invalid([&] { p.validate(); }, name)) << name << " = " << bad;
      EXPECT_TRUE(throws_invalid([&] { Vehicle v(p); }, name)) << name << " = " << bad;
    }
  }
}

TEST(BadInput, VehicleParamsDragsMustBeNonNegativeAndFinite) {
  const std::pair<const char*, double VehicleParams::*> drags[] = {
      {"Xu", &VehicleParams::Xu},   {"Xuu", &VehicleParams::Xuu}, {"Yv", &VehicleParams::Yv},
      {"Yvv", &VehicleParams::Yvv}, {"Nr", &VehicleParams::Nr},   {"Nrr", &VehicleParams::Nrr}};
  for (const auto& [name, field] : drags) {
    for (double bad : {-1e-9, -5.0, kNaN, kInf}) {
      VehicleParams p = kPaper;
      p.*field = bad;
      EXPECT_TRUE(throws_invalid([&] { p.validate(); }, name)) << name << " = " << bad;
    }
    VehicleParams zero = kPaper;
    zero.*field = 0.0;
    EXPECT_NO_THROW(zero.validate()) << name;
  }
}

TEST(BadInput, RigidBodyForm) {
  EXPECT_TRUE(throws_invalid(
      [] { VehicleParams::from_rigid_body(0, 50, -30, -80, -30, 70, 100, 100, 200, 50, 100); },
      "m"));
  EXPECT_TRUE(throws_invalid(
      [] { VehicleParams::from_rigid_body(185, kNaN, -30, -80, -30, 70, 100, 100, 200, 50, 100); },
      "Iz"));
  EXPECT_TRUE(throws_invalid(
      [] { VehicleParams::from_rigid_body(185, 50, kInf, -80, -30, 70, 100, 100, 200, 50, 100); },
      "X_udot"));
  // m - X_udot <= 0: the resulting m11 is rejected by name.
  EXPECT_TRUE(throws_invalid(
      [] { VehicleParams::from_rigid_body(185, 50, 200, -80, -30, 70, 100, 100, 200, 50, 100); },
      "m11"));
  EXPECT_TRUE(throws_invalid(
      [] { VehicleParams::from_rigid_body(185, 50, -30, -80, -30, 70, 100, -1, 200, 50, 100); },
      "Yv"));
}

TEST(BadInput, ReferenceAndControllersNeedM11BelowM22) {
  for (double m11 : {265.0, 300.0}) {  // equal (singular) and larger (unstable)
    VehicleParams p = kPaper;
    p.m11 = m11;
    EXPECT_NO_THROW(Vehicle{p});  // a valid plant
    for (const char* name : {"m11", "m22"}) {
      EXPECT_TRUE(throws_invalid([&] { ReferenceModel m(p, circle()); }, name));
      EXPECT_TRUE(throws_invalid([&] { ReferenceGenerator g(p, circle()); }, name));
      EXPECT_TRUE(throws_invalid(
          [&] { InverseDynamicsController c(p, Vector2(25, 25), Vector2(5, 5)); }, name));
      EXPECT_TRUE(throws_invalid(
          [&] { PaperInverseDynamicsController c(p, Vector3(1, 1, 1), Vector3(1, 1, 1)); }, name));
    }
    // ... while such a plant under a valid controller simulates fine.
    EXPECT_NO_THROW(simulate(p, circle(), look_ahead(), 10.0, 1.0));
  }
}

TEST(BadInput, OpenLoopSimulateArguments) {
  SolverOptions zero_rtol, negative_atol;
  zero_rtol.rtol = 0.0;
  negative_atol.atol = -1.0;
  const std::vector<double> t = {0, 1, 2}, f = {0, 0, 0};
  EXPECT_TRUE(throws_invalid([&] { simulate_open_loop(kPaper, State::Zero(), {}, {}, {}); }, "t"));
  EXPECT_TRUE(
      throws_invalid([&] { simulate_open_loop(kPaper, State::Zero(), t, {0, 0}, f); }, "F_u"));
  EXPECT_TRUE(throws_invalid([&] { simulate_open_loop(kPaper, State::Zero(), t, f, {0}); }, "F_r"));
  EXPECT_TRUE(
      throws_invalid([&] { simulate_open_loop(kPaper, State::Zero(), {0, 2, 1}, f, f); }, "t"));
  EXPECT_TRUE(
      throws_invalid([&] { simulate_open_loop(kPaper, State::Zero(), {0, 1, 1}, f, f); }, "t"));
  EXPECT_TRUE(
      throws_invalid([&] { simulate_open_loop(kPaper, State::Zero(), {0, kNaN, 2}, f, f); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { simulate_open_loop(kPaper, State::Zero(), t, {0, kInf, 0}, f); },
                             "F_u"));
  EXPECT_TRUE(throws_invalid([&] { simulate_open_loop(kPaper, State::Zero(), t, f, {kNaN, 0, 0}); },
                             "F_r"));
  State bad = State::Zero();
  bad[4] = kNaN;
  EXPECT_TRUE(throws_invalid([&] { simulate_open_loop(kPaper, bad, t, f, f); }, "initial_state"));
  EXPECT_TRUE(throws_invalid(
      [&] { simulate_open_loop(kPaper, State::Zero(), t, f, f, nullptr, zero_rtol); }, "rtol"));
  EXPECT_TRUE(throws_invalid(
      [&] { simulate_open_loop(kPaper, State::Zero(), t, f, f, nullptr, negative_atol); }, "atol"));
}

// ------------------------------------------------------------------ paths

TEST(BadInput, PathParameters) {
  for (double bad : {0.0, -1.0, kNaN, kInf}) {
    EXPECT_TRUE(throws_invalid([&] { Circle c(bad); }, "radius")) << bad;
    EXPECT_TRUE(throws_invalid([&] { FigureEight f(bad); }, "amplitude")) << bad;
    EXPECT_TRUE(throws_invalid([&] { StraightLine s(Eigen::Vector2d::Zero(), 0.0, bad); }, "speed"))
        << bad;
  }
  for (double bad : {0.0, kNaN, kInf, -kInf}) {  // zero rate: the path stands still
    EXPECT_TRUE(throws_invalid([&] { Circle c(10.0, bad); }, "rate")) << bad;
    EXPECT_TRUE(throws_invalid([&] { FigureEight f(20.0, bad); }, "rate")) << bad;
  }
  for (double bad : {kNaN, kInf}) {
    EXPECT_TRUE(throws_invalid([&] { Circle c(10.0, 0.01, Eigen::Vector2d(bad, 0.0)); }, "center"));
    EXPECT_TRUE(
        throws_invalid([&] { FigureEight f(20.0, 0.01, Eigen::Vector2d(0.0, bad)); }, "center"));
    EXPECT_TRUE(
        throws_invalid([&] { Circle c(10.0, 0.01, Eigen::Vector2d::Zero(), bad); }, "phase"));
    EXPECT_TRUE(
        throws_invalid([&] { FigureEight f(20.0, 0.01, Eigen::Vector2d::Zero(), bad); }, "phase"));
    EXPECT_TRUE(throws_invalid([&] { StraightLine s(Eigen::Vector2d(bad, 0.0)); }, "start"));
    EXPECT_TRUE(throws_invalid([&] { StraightLine s(Eigen::Vector2d::Zero(), bad); }, "heading"));
  }
  // A negative rate is valid and reverses the direction (tested in test_path / _reference).
  EXPECT_NO_THROW(Circle(10.0, -0.01));
  EXPECT_NO_THROW(FigureEight(20.0, -0.01));
  EXPECT_TRUE(throws_invalid([] { FunctionPath p(nullptr); }, "fn"));
}

TEST(BadInput, FunctionPathWithNonFiniteValuesNamesItself) {
  const auto p = std::make_shared<FunctionPath>(
      [](double t) {
        PathDerivatives d = Circle().evaluate(t);
        if (t > 5.0) d(0, 3) = kInf;
        return d;
      },
      "mypath");
  EXPECT_TRUE(throws_invalid([&] { p->evaluate(6.0); }, "mypath"));
  // Inside the reference ODE and the closed loop it surfaces as the same error, not NaN.
  // (CV_NORMAL evaluates the path up to one internal step beyond the requested time: the
  // circle's smooth reference takes steps of many seconds, so max_step 0.5 s here makes
  // "before the bad data" well defined.)
  SolverOptions opt;
  opt.max_step = 0.5;
  ReferenceGenerator gen(kPaper, p, Formulation::Sideslip, {}, 0.0, opt);
  EXPECT_NO_THROW(gen.at(4.0));
  EXPECT_TRUE(throws_invalid([&] { gen.at(10.0); }, "mypath"));
  EXPECT_NO_THROW(gen.at(4.2));  // usable after the error
  EXPECT_TRUE(throws_invalid([&] { simulate(kPaper, p, look_ahead(), 10.0, 0.1); }, "mypath"));
}

// ------------------------------------------------------------------ reference start

TEST(BadInput, ReferenceStartArguments) {
  EXPECT_TRUE(throws_invalid([] { ReferenceModel m(kPaper, nullptr); }, "path"));
  const ReferenceStart both{0.01, 0.05};
  for (const char* name : {"gamma0", "u_R0"}) {
    EXPECT_TRUE(throws_invalid(
        [&] { ReferenceGenerator g(kPaper, circle(), Formulation::Sideslip, both); }, name));
    EXPECT_TRUE(throws_invalid(
        [&] { ReferenceGenerator g(kPaper, circle(), Formulation::Paper, both); }, name));
  }
  for (double g0 : {kNaN, kInf, M_PI / 2, -2.0})
    EXPECT_TRUE(throws_invalid(
        [&] {
          ReferenceGenerator g(kPaper, circle(), Formulation::Sideslip,
                               ReferenceStart{g0, std::nullopt});
        },
        "gamma0"))
        << g0;
  for (double u0 : {kNaN, 0.0, -0.01, 0.2 /* > v_P = 0.1 */})
    EXPECT_TRUE(throws_invalid(
        [&] {
          ReferenceGenerator g(kPaper, circle(), Formulation::Paper,
                               ReferenceStart{std::nullopt, u0});
        },
        "u_R0"))
        << u0;
  EXPECT_TRUE(throws_invalid(
      [] { ReferenceGenerator g(kPaper, circle(), Formulation::Sideslip, {}, kNaN); }, "t0"));
}

TEST(BadInput, PaperFormulationStartedWithSZero) {
  // omega(t0) = 0 (figure-eight at phase 0), or u_R0 = v_P: s = 0, the spurious branch.
  try {
    ReferenceGenerator g(kPaper, figure_eight(0.0), Formulation::Paper);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(contains(e.what(), "sideslip")) << e.what();
    EXPECT_TRUE(contains(e.what(), "u_R = v_P")) << e.what();
  }
  SimulationSetup setup;
  setup.formulation = Formulation::Paper;
  EXPECT_THROW(simulate(kPaper, figure_eight(0.0), look_ahead(), 10.0, 1.0,
                        InitialCondition::on_reference(), setup),
               InvalidArgument);
  // The same path from a phase away from the sign change is fine.
  EXPECT_NO_THROW(ReferenceGenerator(kPaper, figure_eight(0.3), Formulation::Paper));
}

// ------------------------------------------------------------------ solver options, grid

TEST(BadInput, SolverOptions) {
  auto with = [](auto set) {
    SolverOptions o;
    set(o);
    return o;
  };
  const std::pair<const char*, SolverOptions> bad[] = {
      {"rtol", with([](SolverOptions& o) { o.rtol = 0.0; })},
      {"rtol", with([](SolverOptions& o) { o.rtol = kNaN; })},
      {"atol", with([](SolverOptions& o) { o.atol = -1e-10; })},
      {"atol", with([](SolverOptions& o) { o.atol = kInf; })},
      {"max_steps", with([](SolverOptions& o) { o.max_steps = 0; })},
      {"max_step", with([](SolverOptions& o) { o.max_step = -1.0; })},
      {"max_step", with([](SolverOptions& o) { o.max_step = kNaN; })},
  };
  for (const auto& [name, opt] : bad) {
    EXPECT_TRUE(throws_invalid([&] { opt.validate(); }, name));
    EXPECT_TRUE(throws_invalid(
        [&] { ReferenceGenerator g(kPaper, circle(), Formulation::Sideslip, {}, 0.0, opt); },
        name));
    SimulationSetup setup;
    setup.solver = opt;
    EXPECT_TRUE(throws_invalid(
        [&] {
          simulate(kPaper, circle(), look_ahead(), 10.0, 1.0, InitialCondition::on_reference(),
                   setup);
        },
        name));
    EXPECT_TRUE(throws_invalid([&] { PlantStepper p(kPaper, State::Zero(), 0.0, opt); }, name));
  }
}

TEST(BadInput, TimeGridAndHorizon) {
  for (double bad : {0.0, -1.0, kNaN, kInf}) {
    EXPECT_TRUE(
        throws_invalid([&] { simulate(kPaper, circle(), look_ahead(), bad, 0.1); }, "t_end"))
        << bad;
    EXPECT_TRUE(throws_invalid([&] { simulate(kPaper, circle(), look_ahead(), 10.0, bad); }, "dt"))
        << bad;
    ReferenceGenerator g(kPaper, circle());
    EXPECT_TRUE(throws_invalid([&] { g.sample(10.0, bad); }, "dt")) << bad;
  }
  // dt > t_end - t0
  EXPECT_TRUE(throws_invalid([] { simulate(kPaper, circle(), look_ahead(), 1.0, 2.0); }, "dt"));
  EXPECT_TRUE(throws_invalid([] { time_grid(0.0, 1.0, 1.5); }, "dt"));
  // t_end <= t0
  SimulationSetup late;
  late.t0 = 10.0;
  EXPECT_TRUE(throws_invalid(
      [&] {
        simulate(kPaper, circle(), look_ahead(), 5.0, 0.1, InitialCondition::on_reference(), late);
      },
      "t_end"));
  late.t0 = kNaN;
  EXPECT_TRUE(throws_invalid(
      [&] {
        simulate(kPaper, circle(), look_ahead(), 5.0, 0.1, InitialCondition::on_reference(), late);
      },
      "t0"));
}

// ------------------------------------------------------------------ controllers

TEST(BadInput, ControllerGainsLookaheadAndLimits) {
  for (double bad : {0.0, -1.0, kNaN, kInf}) {
    for (int axis = 0; axis < 2; ++axis) {
      Vector2 g(25, 25);
      g[axis] = bad;
      EXPECT_TRUE(
          throws_invalid([&] { InverseDynamicsController c(kPaper, g, Vector2(5, 5)); }, "kp"));
      EXPECT_TRUE(
          throws_invalid([&] { InverseDynamicsController c(kPaper, Vector2(25, 25), g); }, "kd"));
    }
    for (int axis = 0; axis < 3; ++axis) {
      Vector3 g(25, 25, 25);
      g[axis] = bad;
      EXPECT_TRUE(throws_invalid(
          [&] { PaperInverseDynamicsController c(kPaper, g, Vector3(5, 5, 5)); }, "kp"));
      EXPECT_TRUE(throws_invalid(
          [&] { PaperInverseDynamicsController c(kPaper, Vector3(25, 25, 25), g); }, "kd"));
    }
    EXPECT_TRUE(throws_invalid(
        [&] { InverseDynamicsController c(kPaper, Vector2(25, 25), Vector2(5, 5), bad); },
        "lookahead"));
    ActuatorLimits lu;
    lu.F_u_max = bad;
    EXPECT_TRUE(throws_invalid([&] { lu.validate(); }, "F_u_max"));
    EXPECT_TRUE(throws_invalid(
        [&] { InverseDynamicsController c(kPaper, Vector2(25, 25), Vector2(5, 5), 1.0, lu); },
        "F_u_max"));
    ActuatorLimits lr;
    lr.F_r_max = bad;
    EXPECT_TRUE(throws_invalid(
        [&] { PaperInverseDynamicsController c(kPaper, Vector3(1, 1, 1), Vector3(1, 1, 1), lr); },
        "F_r_max"));
  }
  EXPECT_TRUE(throws_invalid([] { simulate(kPaper, circle(), nullptr, 10.0, 1.0); }, "controller"));
  EXPECT_TRUE(throws_invalid([] { TrackerStepper t(circle(), nullptr); }, "controller"));
}

// ------------------------------------------------------------------ initial conditions

TEST(BadInput, InitialConditionsAndDisturbances) {
  State s = State::Zero();
  s[2] = kNaN;
  EXPECT_TRUE(throws_invalid([&] { InitialCondition::from_state(s); }, "initial_state"));
  EXPECT_TRUE(throws_invalid([&] { InitialCondition::from_errors(s); }, "initial_error"));
  EXPECT_TRUE(throws_invalid([] { InitialCondition::from_pose_error(Vector3(0, kInf, 0)); },
                             "initial_error"));
  EXPECT_TRUE(throws_invalid(
      [] {
        InitialCondition::from_pose_error(Vector3(0, 0, 0), InitialCondition::Velocity::Given,
                                          Vector3(kNaN, 0, 0));
      },
      "initial_velocity"));
  // A hand-built condition is validated when used.
  InitialCondition ic;
  ic.kind = InitialCondition::Kind::AbsoluteState;
  ic.values = s;
  EXPECT_TRUE(throws_invalid([&] { simulate(kPaper, circle(), look_ahead(), 10.0, 1.0, ic); },
                             "initial_state"));
  EXPECT_TRUE(throws_invalid([] { Disturbance d(Vector3(0, kNaN, 0)); }, "disturbance"));
  EXPECT_TRUE(throws_invalid([] { Disturbance d(DisturbanceFunction{}); }, "disturbance"));
  // A disturbance function that turns non-finite mid-run: named, not NaN.
  const Disturbance bad_fn(
      DisturbanceFunction([](double t) { return Vector3(t > 3.0 ? kNaN : 0.0, 0.0, 0.0); }));
  EXPECT_TRUE(throws_invalid(
      [&] {
        simulate(kPaper, circle(), look_ahead(), 10.0, 1.0, InitialCondition::on_reference(),
                 SimulationSetup{}, bad_fn);
      },
      "disturbance"));
}

TEST(BadInput, SteppersRejectNonFiniteValues) {
  State bad = State::Zero();
  bad[0] = kNaN;
  EXPECT_TRUE(throws_invalid([&] { PlantStepper p(kPaper, bad); }, "initial_state"));
  EXPECT_TRUE(throws_invalid([&] { PlantStepper p(kPaper, State::Zero(), kNaN); }, "t0"));
  PlantStepper p(kPaper, State::Zero());
  EXPECT_TRUE(throws_invalid([&] { p.set_inputs(Forces{kNaN, 0}); }, "F_u"));
  EXPECT_TRUE(throws_invalid([&] { p.set_inputs(Forces{0, kInf}); }, "F_r"));
  EXPECT_TRUE(
      throws_invalid([&] { p.set_inputs(Forces{0, 0}, Vector3(0, 0, kNaN)); }, "disturbance"));
  EXPECT_TRUE(throws_invalid([&] { p.set_state(bad); }, "state"));
  PlantStepper::Snapshot ps = p.save();
  ps.state = bad;
  EXPECT_TRUE(throws_invalid([&] { p.restore(ps); }, "snapshot"));
  EXPECT_TRUE(throws_invalid([&] { p.advance_to(kNaN); }, "t"));
  // Times whose doubles are too coarse to integrate on (more than 1.9 us apart), as for
  // the closed loop: a start, an output, a restored snapshot.
  EXPECT_TRUE(throws_invalid([&] { PlantStepper q(kPaper, State::Zero(), 1e15); }, "t0"));
  EXPECT_TRUE(throws_invalid([&] { PlantStepper q(kPaper, State::Zero(), -1e10); }, "t0"));
  EXPECT_TRUE(throws_invalid([&] { p.advance_to(1e10); }, "t"));
  ps = p.save();
  ps.t = 1e15;
  EXPECT_TRUE(throws_invalid([&] { p.restore(ps); }, "snapshot.t"));
  PlantStepper near_limit(kPaper, State::Zero(), 8e9);  // within it: fine
  near_limit.advance_to(8e9 + 1.0);
  EXPECT_EQ(near_limit.time(), 8e9 + 1.0);

  TrackerStepper tr(circle(), look_ahead());
  EXPECT_TRUE(throws_invalid([&] { tr.respond(bad); }, "measured"));
  TrackerStepper::Snapshot ts = tr.save();
  ts.z[0] = kNaN;
  EXPECT_TRUE(throws_invalid([&] { tr.restore(ts); }, "snapshot"));

  ClosedLoopStepper cl(kPaper, circle(), look_ahead());
  ClosedLoopStepper::Snapshot cs = cl.save();
  cs.y[3] = kInf;
  EXPECT_TRUE(throws_invalid([&] { cl.restore(cs); }, "snapshot"));
  cs = cl.save();
  cs.t = kNaN;
  EXPECT_TRUE(throws_invalid([&] { cl.restore(cs); }, "snapshot.t"));
  EXPECT_TRUE(throws_invalid([&] { cl.set_disturbance(Vector3(kNaN, 0, 0)); }, "disturbance"));
  EXPECT_TRUE(throws_invalid([&] { cl.advance_to(kInf); }, "t"));
  // Nothing was corrupted by the rejected calls.
  cl.advance_to(10.0);
  EXPECT_TRUE(cl.state().allFinite());
  EXPECT_LT(position_error(cl.sample()), 1e-6);
}

// ------------------------------------------------------------------ infeasible references

TEST(Infeasible, PathSlowingToAStopNamesTheTime) {
  // x' = 0.2 - 0.013 t reaches zero at t* = 15.385 s and reverses: infeasible
  // (docs/theory.md#paths). The generator notices at its first evaluation after t*; with
  // max_step 0.5 s that is within 0.5 s of t* (CVODE may not evaluate at t* itself).
  SolverOptions opt;
  opt.max_step = 0.5;
  const double t_star = 0.2 / 0.013;
  for (Formulation f : {Formulation::Sideslip}) {  // paper: s = 0 start on a straight line
    ReferenceGenerator gen(kPaper, slowing_line(0.013), f, {}, 0.0, opt);
    EXPECT_NO_THROW(gen.at(15.0));
    try {
      gen.sample(30.0, 0.1);
      FAIL() << "expected InfeasibleReference";
    } catch (const InfeasibleReference& e) {
      EXPECT_GE(e.time(), t_star - 1e-9);
      EXPECT_LE(e.time(), t_star + 0.5);
      std::ostringstream t;
      t.precision(10);
      t << e.time();
      EXPECT_TRUE(contains(e.what(), t.str())) << e.what();
      EXPECT_TRUE(contains(e.what(), "v_P")) << e.what();
    }
  }
  // ... and in the closed loop, as InfeasibleReference too (not a solver error).
  SimulationSetup setup;
  setup.solver.max_step = 0.5;
  try {
    simulate(kPaper, slowing_line(0.013), look_ahead(), 30.0, 0.1, InitialCondition::on_reference(),
             setup);
    FAIL() << "expected InfeasibleReference";
  } catch (const InfeasibleReference& e) {
    EXPECT_GE(e.time(), t_star - 1e-9);
    EXPECT_LE(e.time(), t_star + 0.5);
  }
  // Without max_step the error still comes (at CVODE's first evaluation past t*).
  ReferenceGenerator free_gen(kPaper, slowing_line(0.013));
  EXPECT_THROW(free_gen.sample(60.0, 0.1), InfeasibleReference);
}

TEST(Infeasible, SideSlipRunningAwayNamesTheTime) {
  // decaying_line(1): v_P' = -v_P / (1 s), far beyond what sway damping holds
  // (m22 v_P' + Yv v_P < 0). No quasi-steady side-slip exists at t0...
  try {
    ReferenceGenerator g(kPaper, decaying_line(1.0));
    FAIL() << "expected InfeasibleReference";
  } catch (const InfeasibleReference& e) {
    EXPECT_EQ(e.time(), 0.0);
  }
  // ...and from a given gamma0 = 0.1 it runs away: d(sin gamma)/dt ~ 3.3 sin(gamma), so
  // u_R = v_P cos(gamma) reaches zero at t ~ ln(1 / sin 0.1) / 3.3 ~ 0.7 s (measured
  // 0.742 s, both formulations).
  for (Formulation f : {Formulation::Sideslip, Formulation::Paper}) {
    ReferenceGenerator g(kPaper, decaying_line(1.0), f, ReferenceStart{0.1, std::nullopt});
    try {
      g.sample(5.0, 0.01);
      FAIL() << "expected InfeasibleReference";
    } catch (const InfeasibleReference& e) {
      EXPECT_GT(e.time(), 0.6);
      EXPECT_LT(e.time(), 0.8);
      EXPECT_TRUE(contains(e.what(), "u_R")) << e.what();
      EXPECT_TRUE(contains(e.what(), "reached zero")) << e.what();
    }
  }
  // A slower deceleration (tau = 2 s < 2.65 s) takes longer: measured 4.12 s.
  ReferenceGenerator slow(kPaper, decaying_line(2.0), Formulation::Sideslip,
                          ReferenceStart{0.1, std::nullopt});
  try {
    slow.sample(10.0, 0.01);
    FAIL() << "expected InfeasibleReference";
  } catch (const InfeasibleReference& e) {
    EXPECT_GT(e.time(), 3.5);
    EXPECT_LT(e.time(), 4.5);
  }
  // In the closed loop it is the same InfeasibleReference, both formulations. (With the
  // side-slip formulation the loop itself stalls just before the reference reaches
  // cos(gamma) = 0 -- r_R' and the forces grow without bound -- so CVODE gives up first;
  // the stepper then checks the reference alone and reports its infeasibility.)
  for (Formulation f : {Formulation::Sideslip, Formulation::Paper}) {
    SimulationSetup setup;
    setup.formulation = f;
    setup.reference_start.gamma0 = 0.1;
    try {
      simulate(kPaper, decaying_line(1.0), look_ahead(), 5.0, 0.01,
               InitialCondition::on_reference(), setup);
      FAIL() << "expected InfeasibleReference";
    } catch (const InfeasibleReference& e) {
      EXPECT_GT(e.time(), 0.6);
      EXPECT_LT(e.time(), 0.8);
      EXPECT_TRUE(contains(e.what(), "reached zero")) << e.what();
    }
  }
}

TEST(Infeasible, ZeroSpeedPathAtTheStart) {
  const auto still = std::make_shared<FunctionPath>(
      [](double) { return PathDerivatives(PathDerivatives::Zero()); }, "still");
  try {
    ReferenceGenerator g(kPaper, still, Formulation::Sideslip, {}, 3.0);
    FAIL() << "expected InfeasibleReference";
  } catch (const InfeasibleReference& e) {
    EXPECT_EQ(e.time(), 3.0);
  }
  EXPECT_THROW(simulate(kPaper, still, look_ahead(), 10.0, 1.0), InfeasibleReference);
}

// ------------------------------------------------------------------ solver failures

TEST(SolverFailure, TooMuchWorkNamesFlagAndTime) {
  SimulationSetup setup;
  setup.solver.max_steps = 1;
  try {
    simulate(kPaper, circle(), look_ahead(), 600.0, 600.0, InitialCondition::on_reference(), setup);
    FAIL() << "expected SolverError";
  } catch (const SolverError& e) {
    EXPECT_EQ(e.flag_name(), "CV_TOO_MUCH_WORK");
    EXPECT_TRUE(contains(e.what(), "CV_TOO_MUCH_WORK")) << e.what();
    EXPECT_GT(e.time(), 0.0);
    EXPECT_LT(e.time(), 600.0);
    std::ostringstream t;
    t.precision(10);
    t << e.time();
    EXPECT_TRUE(contains(e.what(), "t = " + t.str())) << e.what();
  }
  SolverOptions opt;
  opt.max_steps = 1;
  ReferenceGenerator g(kPaper, figure_eight(0.3), Formulation::Sideslip, {}, 0.0, opt);
  EXPECT_THROW(g.at(600.0), SolverError);
}

TEST(SolverFailure, NonFiniteRightHandSideIsASolverErrorNotNaN) {
  // An unchecked user path whose acceleration is NaN after 5 s: CVODE cannot step on; the
  // run ends with a SolverError (flag and time), never with NaN in the output.
  try {
    const SimulationResult r =
        simulate(kPaper, std::make_shared<NaNAfterFive>(), look_ahead(), 20.0, 0.1);
    for (const Sample& s : r.samples) ASSERT_TRUE(s.state.allFinite()) << s.t;
    FAIL() << "expected an error";
  } catch (const SolverError& e) {
    EXPECT_FALSE(e.flag_name().empty());
    EXPECT_GE(e.time(), 4.0);
    EXPECT_LE(e.time(), 6.0);
  }
}

TEST(SolverFailure, ExceptionInTheRightHandSideKeepsItsType) {
  // A user path throwing its own exception type after 7 s, inside CVODE's right-hand side:
  // caught in the C trampoline, rethrown after CVODE returns, original type.
  // (max_step 0.5 s: see FunctionPathWithNonFiniteValuesNamesItself.)
  SolverOptions opt;
  opt.max_step = 0.5;
  ReferenceGenerator gen(kPaper, throwing_circle(7.0), Formulation::Sideslip, {}, 0.0, opt);
  EXPECT_NO_THROW(gen.at(5.0));
  EXPECT_THROW(gen.at(20.0), PathBoom);
  EXPECT_NO_THROW(gen.at(6.0));  // still usable: continues from its last good output
  EXPECT_NO_THROW(gen.at(1.0));  // or restarts from t0
  EXPECT_THROW(simulate(kPaper, throwing_circle(7.0), look_ahead(), 20.0, 0.1), PathBoom);
  SimulationSetup setup;
  setup.solver.max_step = 0.5;
  ClosedLoopStepper st(kPaper, throwing_circle(7.0), look_ahead(), InitialCondition::on_reference(),
                       setup);
  st.advance_to(6.0);
  const State at6 = st.state();
  EXPECT_THROW(st.advance_to(20.0), PathBoom);
  EXPECT_EQ(st.time(), 6.0);  // the stepper kept its last good state
  EXPECT_EQ(st.state(), at6);
  EXPECT_NO_THROW(st.advance_to(6.2));
  // A disturbance function throwing: the same.
  const Disturbance boom(DisturbanceFunction([](double t) -> Vector3 {
    if (t > 2.0) throw PathBoom("disturbance data ends");
    return Vector3::Zero();
  }));
  EXPECT_THROW(simulate(kPaper, circle(), look_ahead(), 10.0, 0.1, InitialCondition::on_reference(),
                        SimulationSetup{}, boom),
               PathBoom);
}

// ---------------------------------------------------------------- non-finite arguments
// The pure functions of the C++ API: a NaN or infinite argument is an InvalidArgument
// naming it; finite arguments whose result overflows name the function; precision lost in
// t is named as such.

TEST(NonFinite, PathsEvaluateNameTheTime) {
  EXPECT_TRUE(throws_invalid([] { Circle().evaluate(kNaN); }, "t"));
  EXPECT_TRUE(throws_invalid([] { FigureEight().evaluate(kInf); }, "t"));
  EXPECT_TRUE(throws_invalid([] { StraightLine().evaluate(-kInf); }, "t"));
  EXPECT_TRUE(throws_invalid([] { Circle(10.0, 1e3).evaluate(1e7); }, "theta"));
  EXPECT_TRUE(throws_invalid([] { Circle(1e308); }, "radius"));
  EXPECT_TRUE(throws_invalid([] { FigureEight(1.0, 1e60); }, "amplitude"));
  EXPECT_TRUE(throws_invalid([] { StraightLine(Vector2::Zero(), 0.0, 1e300); }, "speed"));
  EXPECT_TRUE(throws_invalid([] { Circle(10.0, 0.01, Vector2::Zero(), 1e300); }, "phase"));
}

TEST(NonFinite, VehicleFunctionsNameTheArgument) {
  const Vehicle v(kPaper);
  const State s = State::Zero();
  EXPECT_TRUE(throws_invalid([&] { v.derivatives(s, Forces{kNaN, 0.0}); }, "F_u"));
  EXPECT_TRUE(throws_invalid([&] { v.derivatives(s, Forces{0.0, kInf}); }, "F_r"));
  State bad = s;
  bad[0] = kNaN;  // x does not enter ds/dt, and is still rejected
  EXPECT_TRUE(throws_invalid([&] { v.derivatives(bad, Forces{}); }, "state"));
  EXPECT_TRUE(
      throws_invalid([&] { v.derivatives(s, Forces{}, Vector3(0, kNaN, 0)); }, "disturbance"));
  EXPECT_TRUE(throws_invalid([&] { v.accelerations(Vector3(kInf, 0, 0), Forces{}); }, "nu"));
  EXPECT_TRUE(throws_invalid([&] { v.inverse_dynamics(0, 0, kNaN, 0, 0); }, "r"));
  EXPECT_TRUE(throws_invalid([&] { v.inverse_dynamics(0, 0, 0, 0, kInf); }, "r_dot"));
  EXPECT_TRUE(throws_invalid([&] { v.sway_acceleration(kNaN, 0, 0); }, "u"));
  // Finite arguments, overflowing result: named by the function.
  EXPECT_TRUE(
      throws_invalid([&] { v.inverse_dynamics(1e300, 0, 0, 0, 0); }, "Vehicle.inverse_dynamics"));
  EXPECT_TRUE(throws_invalid([&] { v.derivatives(s, Forces{1e308, 0.0}, Vector3(1e308, 0, 0)); },
                             "Vehicle.derivatives"));
}

TEST(NonFinite, ControllersAndErrorsNameTheArgument) {
  ReferenceGenerator g(kPaper, std::make_shared<Circle>());
  const ReferencePoint ref = g.at(0.0);
  State s;
  s << 1, 11, 0.5, 0, 0, 0;
  const auto c = look_ahead();
  const PaperInverseDynamicsController paper(kPaper, Vector3(25, 25, 25), Vector3(5, 5, 5));
  State bad = s;
  bad[5] = kNaN;
  EXPECT_TRUE(throws_invalid([&] { c->forces(bad, ref); }, "state"));
  EXPECT_TRUE(throws_invalid([&] { paper.forces(bad, ref); }, "state"));
  ReferencePoint bad_ref = ref;
  bad_ref.x_ddot = kInf;
  EXPECT_TRUE(throws_invalid([&] { c->forces(s, bad_ref); }, "ref_point.x_ddot"));
  bad_ref = ref;
  bad_ref.psi = kNaN;
  EXPECT_TRUE(throws_invalid([&] { tracking_errors(s, bad_ref); }, "ref_point.psi"));
  EXPECT_TRUE(throws_invalid([&] { wrap_angle(kInf); }, "angle"));
  // Extreme but finite gains / look-ahead: the overflow is an error, not inf forces.
  const InverseDynamicsController huge(kPaper, Vector2(1e308, 1e308), Vector2(1e308, 1e308));
  EXPECT_TRUE(throws_invalid([&] { huge.forces(s, ref); }, "InverseDynamicsController.forces"));
  const InverseDynamicsController tiny(kPaper, Vector2(25, 25), Vector2(5, 5), 1e-308);
  EXPECT_TRUE(throws_invalid([&] { tiny.forces(s, ref); }, "InverseDynamicsController.forces"));
}

TEST(NonFinite, ReferenceAndGridsDiagnoseLostPrecision) {
  ReferenceGenerator eight(kPaper, std::make_shared<FigureEight>());
  EXPECT_TRUE(throws_invalid([&] { eight.at(kNaN); }, "t"));
  try {
    eight.at(1e15);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.parameter(), "t");
    EXPECT_NE(std::string(e.what()).find("precision"), std::string::npos) << e.what();
  }
  ReferenceGenerator line(kPaper, std::make_shared<StraightLine>());
  EXPECT_TRUE(throws_invalid([&] { line.at(1e300); }, "t"));
  EXPECT_TRUE(throws_invalid([] { time_grid(0.0, 1e19, 1.0); }, "t_end"));
  EXPECT_TRUE(throws_invalid([] { time_grid(0.0, 1e7, 1e-6); }, "t_end, dt"));
  EXPECT_EQ(time_grid_size(0.0, 1.0, 0.3), time_grid(0.0, 1.0, 0.3).size());
  EXPECT_EQ(time_grid_size(0.0, 1.0, 0.25), 5u);
}

TEST(NonFinite, RestoreRejectsTheOtherFormulation) {
  SimulationSetup paper_setup;
  paper_setup.formulation = Formulation::Paper;
  ClosedLoopStepper paper(kPaper, std::make_shared<Circle>(), look_ahead(),
                          InitialCondition::on_reference(), paper_setup);
  paper.advance_to(1.0);
  ClosedLoopStepper sideslip(kPaper, std::make_shared<Circle>(), look_ahead());
  EXPECT_TRUE(throws_invalid([&] { sideslip.restore(paper.save()); }, "snapshot"));
  ClosedLoopStepper::Snapshot hand = sideslip.save();
  hand.formulation.reset();
  hand.y[6] = 2.0;  // |gamma| >= pi/2
  EXPECT_TRUE(throws_invalid([&] { sideslip.restore(hand); }, "snapshot.y"));
  hand.y[6] = kNaN;
  EXPECT_TRUE(throws_invalid([&] { sideslip.restore(hand); }, "snapshot.y"));
  sideslip.restore(sideslip.save());  // its own snapshot is accepted
  EXPECT_EQ(sideslip.time(), 0.0);
}
