// simulate() on the paper scenario timed from C++ (best of N runs, wall clock): the whole
// run on the 6001-point grid, the same with the samples streamed to a sink instead of
// stored, and the integration alone (one output point at t_end). The difference between
// the last two is the cost of the grid output; the Python call adds its own on top.
#include <auvtrack/auvtrack.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>

namespace {
double best_of(int repeats, const std::function<void()>& run) {
  double best = 1e300;
  run();  // warm-up
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    run();
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace auvtrack;
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 40;
  const PaperScenario& paper = paper_scenario();
  const VehicleParams& params = paper.params;
  const auto path = std::make_shared<Circle>(paper.radius, paper.rate);
  const auto controller =
      std::make_shared<InverseDynamicsController>(params, paper.kp, paper.kd, paper.lookahead);
  const InitialCondition start = InitialCondition::from_pose_error(paper.initial_error);
  SolverStats grid_stats, single_stats;
  double checksum = 0.0;  // keeps the streamed samples observable

  const double stored = best_of(repeats, [&] {
    grid_stats = simulate(params, path, controller, 600.0, paper.dt, start).stats;
  });
  const double streamed = best_of(repeats, [&] {
    simulate([&](const Sample& s) { checksum += s.forces.F_u; }, params, path, controller, 600.0,
             paper.dt, start);
  });
  const double integration = best_of(repeats, [&] {
    single_stats = simulate([&](const Sample& s) { checksum += s.forces.F_u; }, params, path,
                            controller, 600.0, 600.0, start);
  });
  std::printf("paper scenario, 600 s, rtol 1e-8, best of %d runs\n", repeats);
  std::printf("  simulate, 6001 samples stored     %7.3f ms (%ld steps, %ld RHS evaluations)\n",
              stored * 1e3, grid_stats.steps, grid_stats.rhs_evaluations);
  std::printf("  simulate, 6001 samples streamed   %7.3f ms\n", streamed * 1e3);
  std::printf("  integration alone (1 output)      %7.3f ms (%ld steps, %.2f us per step)\n",
              integration * 1e3, single_stats.steps, integration * 1e6 / single_stats.steps);
  std::printf("  grid output                       %7.3f ms (%.2f us per point)\n",
              (streamed - integration) * 1e3, (streamed - integration) * 1e6 / 6000.0);
  return checksum == 0.0 ? 1 : 0;
}
