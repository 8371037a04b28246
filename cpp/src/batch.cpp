#include <auvtrack/batch.hpp>
#include <auvtrack/errors.hpp>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

namespace auvtrack {

const char* to_string(BatchStatus s) {
  switch (s) {
    case BatchStatus::Ok:
      return "ok";
    case BatchStatus::Infeasible:
      return "infeasible";
    case BatchStatus::SolverError:
      return "solver_error";
    case BatchStatus::InvalidArgument:
      return "invalid_argument";
    case BatchStatus::Error:
      return "error";
  }
  return "";
}

namespace {

BatchOutcome failed(std::size_t index, BatchStatus status, const char* kind, const char* what) {
  BatchOutcome o;
  o.index = index;
  o.status = status;
  o.message = std::string(kind) + ": " + what;
  return o;
}

}  // namespace

BatchOutcome run_one(const BatchRun& run, std::size_t index) {
  try {
    if (!run.controller) throw InvalidArgument("controller", "must be a controller, got null");
    if (!run.path) throw InvalidArgument("path", "must be a path, got null");
    const MetricsOptions options =
        run.metrics ? *run.metrics : MetricsOptions::for_controller(*run.controller, run.path);
    MetricsRun r = simulate_metrics(run.plant, run.path, run.controller, run.t_end, run.dt, options,
                                    run.initial, run.setup, run.disturbance);
    BatchOutcome o;
    o.index = index;
    o.metrics = std::move(r.metrics);
    o.stats = r.stats;
    return o;
  } catch (const InfeasibleReference& e) {
    return failed(index, BatchStatus::Infeasible, "InfeasibleReference", e.what());
  } catch (const auvtrack::SolverError& e) {
    return failed(index, BatchStatus::SolverError, "SolverError", e.what());
  } catch (const auvtrack::InvalidArgument& e) {
    return failed(index, BatchStatus::InvalidArgument, "InvalidArgument", e.what());
  } catch (const std::exception& e) {
    return failed(index, BatchStatus::Error, "Error", e.what());
  } catch (...) {
    return failed(index, BatchStatus::Error, "Error",
                  "an exception not derived from std::exception");
  }
}

void run_batch(const std::vector<BatchRun>& runs, unsigned threads, const BatchSink& sink) {
  if (!sink) throw InvalidArgument("sink", "must be a callable, got an empty function");
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t workers = std::min<std::size_t>(threads, runs.size());

  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex sink_mutex;
  std::exception_ptr sink_error;

  const auto work = [&] {
    for (;;) {
      if (stop.load()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= runs.size()) return;
      const BatchOutcome outcome = run_one(runs[i], i);
      const std::lock_guard<std::mutex> lock(sink_mutex);
      if (stop.load()) return;
      try {
        sink(outcome);
      } catch (...) {
        sink_error = std::current_exception();
        stop.store(true);
        return;
      }
    }
  };

  if (workers <= 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(workers);
    try {
      for (std::size_t k = 0; k < workers; ++k) pool.emplace_back(work);
    } catch (...) {
      if (pool.empty()) throw;  // no worker could start: nothing ran
      // fewer workers than asked for: those started finish the batch
    }
    for (std::thread& t : pool) t.join();
  }
  if (sink_error) std::rethrow_exception(sink_error);
}

}  // namespace auvtrack
