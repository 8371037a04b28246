// run_batch() scaling from C++ (docs/performance.md, "Campaigns"): the same metrics-only
// runs of the paper scenario (600 s, dt 0.1 s) on 1 and on N threads, and, as the control
// with nothing shared, N processes (fork) of one thread each running their share at the
// same time. For each: the wall time, the process CPU time (children's for the
// processes) and the CPU time per run. When the CPU time per run grows with the number
// of workers by the same amount for threads and for separate processes, the cost comes
// from the cores (two vCPUs that are hyper-threads of one physical core, a shared cache),
// not from state the threads share.
//   ./bench_batch [runs per worker] [workers]
#include <auvtrack/auvtrack.hpp>

#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {
double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double cpu_seconds(int who) {
  rusage u{};
  getrusage(who, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::vector<auvtrack::BatchRun> paper_runs(std::size_t n) {
  using namespace auvtrack;
  const PaperScenario& paper = paper_scenario();
  BatchRun run;
  run.plant = paper.params;
  run.path = std::make_shared<Circle>(paper.radius, paper.rate);
  run.controller = std::make_shared<InverseDynamicsController>(paper.params, paper.kp, paper.kd,
                                                               paper.lookahead);
  run.t_end = 600.0;
  run.dt = paper.dt;
  run.initial = InitialCondition::from_pose_error(paper.initial_error);
  return std::vector<BatchRun>(n, run);
}

/// Runs `runs` on `threads` threads; the number of failed runs.
int batch(const std::vector<auvtrack::BatchRun>& runs, unsigned threads) {
  int failed = 0;
  auvtrack::run_batch(runs, threads, [&failed](const auvtrack::BatchOutcome& o) {
    failed += o.status == auvtrack::BatchStatus::Ok ? 0 : 1;
  });
  return failed;
}

void report(const char* what, std::size_t runs, double wall, double cpu, double wall_1) {
  std::printf("  %-26s %5zu runs  wall %7.3f s  CPU %7.3f s  CPU/run %6.2f ms  speed-up %.2f\n",
              what, runs, wall, cpu, 1e3 * cpu / double(runs),
              wall_1 > 0 ? wall_1 * double(runs) / wall : 1.0);
}

double load_average() {
  double load[1] = {0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}
}  // namespace

int main(int argc, char** argv) {
  const std::size_t per_worker = argc > 1 ? std::size_t(std::max(1, std::atoi(argv[1]))) : 100;
  const unsigned workers = argc > 2 ? unsigned(std::max(2, std::atoi(argv[2]))) : 2;
  std::printf("run_batch, paper scenario 600 s / dt 0.1 s metrics-only; load average %.2f\n",
              load_average());
  batch(paper_runs(4), 1);  // warm-up

  const std::vector<auvtrack::BatchRun> one = paper_runs(per_worker);
  double c0 = cpu_seconds(RUSAGE_SELF), w0 = wall_seconds();
  int failed = batch(one, 1);
  const double wall_1 = (wall_seconds() - w0) / double(per_worker);
  report("1 thread", per_worker, wall_1 * double(per_worker), cpu_seconds(RUSAGE_SELF) - c0, 0);

  const std::vector<auvtrack::BatchRun> many = paper_runs(per_worker * workers);
  c0 = cpu_seconds(RUSAGE_SELF);
  w0 = wall_seconds();
  failed += batch(many, workers);
  char label[64];
  std::snprintf(label, sizeof label, "%u threads", workers);
  report(label, many.size(), wall_seconds() - w0, cpu_seconds(RUSAGE_SELF) - c0, wall_1);

  c0 = cpu_seconds(RUSAGE_CHILDREN);
  w0 = wall_seconds();
  for (unsigned k = 0; k < workers; ++k)
    if (fork() == 0) _exit(batch(one, 1) == 0 ? 0 : 1);
  for (unsigned k = 0; k < workers; ++k) {
    int status = 0;
    wait(&status);
    failed += WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : 1;
  }
  std::snprintf(label, sizeof label, "%u processes x 1 thread", workers);
  report(label, many.size(), wall_seconds() - w0, cpu_seconds(RUSAGE_CHILDREN) - c0, wall_1);
  std::printf("load average after: %.2f\n", load_average());
  return failed == 0 ? 0 : 1;
}
