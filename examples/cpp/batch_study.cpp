// A small Monte Carlo study from C++ with run_batch (batch.hpp): the paper's circle
// tracked by the look-ahead controller while the simulated vehicle's sway mass m22 is off
// by up to +-20 % and the start is up to 1 m and 0.5 rad off the reference; 200 runs of
// 120 s on every hardware thread, each reduced to its metrics while it integrates
// (docs/guidance.md#metrics). Prints the mean and worst RMS position error and the
// failures.
#include <auvtrack/auvtrack.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

int main() {
  using namespace auvtrack;
  const PaperScenario& paper = paper_scenario();
  const auto path = std::make_shared<Circle>(paper.radius, paper.rate);
  const auto controller = std::make_shared<InverseDynamicsController>(paper.params, paper.kp,
                                                                      paper.kd, paper.lookahead);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> m22_factor(0.8, 1.2), offset(-1.0, 1.0);

  std::vector<BatchRun> runs(200);
  for (BatchRun& run : runs) {
    run.plant = paper.params;
    run.plant.m22 *= m22_factor(rng);  // the controller keeps the nominal model
    run.path = path;
    run.controller = controller;
    run.t_end = 120.0;
    run.dt = 0.1;
    run.initial =
        InitialCondition::from_pose_error(Vector3(offset(rng), offset(rng), 0.5 * offset(rng)));
  }

  // The sink is called one outcome at a time (run_batch serializes it): no locking here.
  std::vector<double> rms(runs.size(), 0.0);
  std::size_t failures = 0;
  run_batch(runs, 0, [&](const BatchOutcome& o) {
    if (o.status != BatchStatus::Ok) {
      ++failures;
      std::fprintf(stderr, "run %zu: %s (%s)\n", o.index, to_string(o.status), o.message.c_str());
      return;
    }
    for (const auto& [key, value] : o.metrics)
      if (key == "e_p_rms") rms[o.index] = value;
  });

  double mean = 0.0;
  for (double v : rms) mean += v / static_cast<double>(rms.size());
  std::printf("auvtrack %s: %zu runs, %zu failed; e_p_rms mean %.4f m, worst %.4f m\n", version,
              runs.size(), failures, mean, *std::max_element(rms.begin(), rms.end()));
  return failures == 0 ? 0 : 1;
}
