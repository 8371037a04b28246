#include <auvtrack/integrator.hpp>
#include <auvtrack/path.hpp>
#include <auvtrack/scenario.hpp>

#include <cmath>

namespace auvtrack {

namespace {
PaperScenario make_paper_scenario() {
  PaperScenario s{};
  // Table 1: VehicleParams' defaults are its m11 form; m and Iz give the rigid-body form.
  s.params = VehicleParams{};
  const double m = 185.0, Iz = 50.0;
  s.rigid_body = RigidBodyParams{m, Iz, m - s.params.m11, m - s.params.m22, Iz - s.params.m33};
  const Circle circle;  // its defaults are the paper's circle
  s.radius = circle.radius();
  s.rate = circle.rate();
  s.kp = Vector2::Constant(25.0);
  s.kd = Vector2::Constant(5.0);
  s.lookahead = 1.0;
  s.initial_error = Vector3(0.5, 1.0, 1.0);
  s.t_end = 2.0 * M_PI / s.rate;
  s.dt = 0.1;
  const SolverOptions solver;
  s.rtol = solver.rtol;
  s.atol = solver.atol;
  return s;
}
}  // namespace

const PaperScenario& paper_scenario() {
  static const PaperScenario scenario = make_paper_scenario();
  return scenario;
}

}  // namespace auvtrack
