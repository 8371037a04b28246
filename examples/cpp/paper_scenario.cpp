// The paper's section 6 scenario from C++ (docs/paper.md#paper-scenario), with the numbers
// of paper_scenario(): a vehicle at rest, 0.5 m, 1 m and 1 rad off the circle
// x = 10 sin(0.01 t), y = 10 cos(0.01 t), tracked by the look-ahead inverse-dynamics
// controller (K_P = 25, K_D = 5, L = 1 m) over one full circle.
#include <auvtrack/auvtrack.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

int main() {
  using namespace auvtrack;
  const PaperScenario& paper = paper_scenario();
  const VehicleParams& params = paper.params;
  const auto path = std::make_shared<Circle>(paper.radius, paper.rate);
  const auto controller =
      std::make_shared<InverseDynamicsController>(params, paper.kp, paper.kd, paper.lookahead);
  SimulationSetup setup;
  setup.solver.rtol = paper.rtol;
  setup.solver.atol = paper.atol;

  try {
    const SimulationResult result =
        simulate(params, path, controller, paper.t_end, paper.dt,
                 InitialCondition::from_pose_error(paper.initial_error), setup);
    const Sample& last = result.samples.back();
    std::printf("auvtrack %s: paper scenario, %zu samples, %ld steps, %ld RHS evaluations\n",
                version, result.samples.size(), result.stats.steps, result.stats.rhs_evaluations);
    std::printf("final errors at t = %.4f s:\n", last.t);
    const char* names[] = {"x_e [m]",   "y_e [m]",   "psi_e [rad]",
                           "u_e [m/s]", "v_e [m/s]", "r_e [rad/s]"};
    for (int i = 0; i < 6; ++i) std::printf("  %-12s % .3e\n", names[i], last.errors[i]);
    std::printf("forces: F_u = %.6f N (reference %.6f), F_r = %.6f N m (reference %.6f)\n",
                last.forces.F_u, last.reference.F_u, last.forces.F_r, last.reference.F_r);
    // Exit status tells CI whether the loop converged (every error below 1e-4).
    return last.errors.cwiseAbs().maxCoeff() < 1e-4 ? 0 : 1;
  } catch (const Error& e) {
    std::fprintf(stderr, "auvtrack error: %s\n", e.what());
    return 2;
  }
}
