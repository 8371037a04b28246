// simulate() on the paper scenario timed from C++ (best of N runs), the figures
// of docs/performance.md ("Where the time goes", "Scaling"):
//   - the stored SimulationResult (every signal of every point built during the run), and
//     the same streamed to a sink;
//   - the states only: the integrated vectors stored at each grid point (what the Python
//     simulate() keeps while it integrates), then the derived signals of those stored
//     points in one pass (ClosedLoopStepper::sample_at, what the first read of a derived
//     signal computes);
//   - the metrics-only run (simulate_metrics) and the integration alone (one output point);
//   - the scaling table: the states-only run for t_end 60/600/6000 s and dt 1/0.1/0.01 s.
// Times are the thread's CPU time (CLOCK_THREAD_CPUTIME_ID), best of N: on a shared,
// loaded machine the wall clock also counts the time the process waits for a core.
#include <auvtrack/auvtrack.hpp>

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <vector>

namespace {
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double best_of(int repeats, const std::function<void()>& run) {
  double best = 1e300;
  run();  // warm-up
  for (int i = 0; i < repeats; ++i) {
    const double t0 = cpu_seconds();
    run();
    best = std::min(best, cpu_seconds() - t0);
  }
  return best;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace auvtrack;
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 40;
  const bool scaling = !(argc > 2 && std::atoi(argv[2]) == 0);
  const PaperScenario& paper = paper_scenario();
  const VehicleParams& params = paper.params;
  const auto path = std::make_shared<Circle>(paper.radius, paper.rate);
  const auto controller =
      std::make_shared<InverseDynamicsController>(params, paper.kp, paper.kd, paper.lookahead);
  const InitialCondition start = InitialCondition::from_pose_error(paper.initial_error);
  SolverStats grid_stats, single_stats;
  double checksum = 0.0;  // keeps the outputs observable

  // The states-only run: t and the integrated vector of every grid point, point by point.
  std::vector<double> t_store, y_store;
  std::unique_ptr<ClosedLoopStepper> run;
  const auto states_only = [&](double t_end, double dt) {
    const std::size_t n = time_grid_size(0.0, t_end, dt);
    t_store.clear();
    y_store.clear();
    t_store.reserve(n);
    y_store.reserve(n * ClosedLoopStepper::kSize);
    run = simulate_grid(
        [&](const ClosedLoopStepper& st) {
          t_store.push_back(st.time());
          y_store.insert(y_store.end(), st.integrated(), st.integrated() + st.size());
        },
        params, path, controller, t_end, dt, start);
  };
  // The derived pass over the stored points (into one row-major block, as the result).
  std::vector<double> derived;
  const auto derive = [&] {
    const std::size_t n = t_store.size();
    derived.assign(n * 44, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const Sample s = run->sample_at(t_store[i], &y_store[i * ClosedLoopStepper::kSize]);
      derived[i] = s.forces.F_u;
      derived[n + i] = s.forces.F_r;
      for (int k = 0; k < 6; ++k) derived[(2 + k) * n + i] = s.errors[k];
      for (int k = 0; k < 3; ++k) derived[(8 + k) * n + i] = s.disturbance[k];
      derived[11 * n + i] = s.reference.x;
      derived[12 * n + i] = s.reference.y;
      derived[13 * n + i] = s.reference.psi;
    }
    checksum += derived[n];
  };

  const double stored = best_of(repeats, [&] {
    grid_stats = simulate(params, path, controller, 600.0, paper.dt, start).stats;
  });
  const double streamed = best_of(repeats, [&] {
    simulate([&](const Sample& s) { checksum += s.forces.F_u; }, params, path, controller, 600.0,
             paper.dt, start);
  });
  const double states = best_of(repeats, [&] { states_only(600.0, paper.dt); });
  const double derive_pass = best_of(repeats, derive);
  const MetricsOptions mo = MetricsOptions::for_controller(*controller, path);
  const double metrics_only = best_of(repeats, [&] {
    checksum += simulate_metrics(params, path, controller, 600.0, paper.dt, mo, start)
                    .metrics.front()
                    .second;
  });
  // The same metrics from the full sample of every point (how simulate_metrics worked before
  // it evaluated only what the accumulator reads).
  const double metrics_full = best_of(repeats, [&] {
    MetricsAccumulator acc(mo);
    simulate([&](const Sample& s) { acc.add(s); }, params, path, controller, 600.0, paper.dt,
             start);
    checksum += acc.result().front().second;
  });
  const double integration = best_of(repeats, [&] {
    single_stats = simulate([&](const Sample& s) { checksum += s.forces.F_u; }, params, path,
                            controller, 600.0, 600.0, start);
  });
  std::printf("paper scenario, 600 s, dt 0.1 s, rtol 1e-8, best of %d runs (thread CPU time)\n",
              repeats);
  std::printf("  simulate, 6001 samples stored     %7.3f ms (%ld steps, %ld RHS evaluations)\n",
              stored * 1e3, grid_stats.steps, grid_stats.rhs_evaluations);
  std::printf("  simulate, 6001 samples streamed   %7.3f ms\n", streamed * 1e3);
  std::printf("  states only (integrated vectors)  %7.3f ms\n", states * 1e3);
  std::printf("  derived pass over stored points   %7.3f ms (%.3f us per point)\n",
              derive_pass * 1e3, derive_pass * 1e6 / 6001.0);
  std::printf("  metrics only (simulate_metrics)   %7.3f ms (%.2fx the integration)\n",
              metrics_only * 1e3, metrics_only / integration);
  std::printf("  metrics from full samples          %7.3f ms (%.2fx the integration)\n",
              metrics_full * 1e3, metrics_full / integration);
  std::printf("  integration alone (1 output)      %7.3f ms (%ld steps, %.3f us per step)\n",
              integration * 1e3, single_stats.steps, integration * 1e6 / single_stats.steps);
  std::printf("  states-only grid output           %7.3f ms (%.3f us per point)\n",
              (states - integration) * 1e3, (states - integration) * 1e6 / 6000.0);
  std::printf("  full-sample grid output           %7.3f ms (%.3f us per point)\n",
              (streamed - integration) * 1e3, (streamed - integration) * 1e6 / 6000.0);

  if (!scaling) return checksum == 0.0 ? 1 : 0;
  // Scaling: the states-only run, and the derived pass, over t_end x dt.
  std::printf("\nscaling (states only; derived pass separately), best of runs\n");
  std::printf(
      "  t_end [s]  dt [s]   points   steps  states [ms]  per step [us]  per point [us]"
      "  derived [ms]  per point [us]\n");
  for (double t_end : {60.0, 600.0, 6000.0}) {
    // The integration alone at this t_end (one output point) gives the per-step cost.
    long steps = 0;
    const int reps = std::max(1, repeats / static_cast<int>(t_end / 60.0));
    const double integ = best_of(reps, [&] {
      steps = simulate([&](const Sample& s) { checksum += s.forces.F_u; }, params, path, controller,
                       t_end, t_end, start)
                  .steps;
    });
    for (double dt : {1.0, 0.1, 0.01}) {
      const std::size_t n = time_grid_size(0.0, t_end, dt);
      const int r = std::max(1, static_cast<int>(reps * 6000 / std::max<std::size_t>(n, 6000)));
      const double s = best_of(r, [&] { states_only(t_end, dt); });
      const double d = best_of(r, derive);
      std::printf("  %9.0f  %6.2f  %7zu  %6ld  %11.3f  %13.3f  %14.3f  %12.3f  %14.3f\n", t_end, dt,
                  n, run->stats().steps, s * 1e3, integ * 1e6 / steps,
                  (s - integ) * 1e6 / double(n - 1), d * 1e3, d * 1e6 / double(n));
    }
  }
  return checksum == 0.0 ? 1 : 0;
}
