#pragma once
/// @file batch.hpp
/// Many closed-loop runs on a thread pool, each reduced to its metrics (docs/guidance.md#metrics)
/// while it integrates: the embedded counterpart of a Python campaign, for programs that
/// use the library without Python.
///
/// Every run is an independent simulate_metrics() call: its own steppers and solver, the
/// models, paths, controllers and currents shared read-only (they are immutable). A run's
/// metrics do not depend on the number of threads nor on the other runs: run_batch() with
/// any thread count gives, for run i, exactly the numbers of simulate_metrics() of run i
/// alone. A run that fails (an infeasible reference, a solver failure, a bad argument) is
/// reported as a status with the error's message; the other runs go on.
///
/// User code called from the workers (a DisturbanceFunction, a CustomCurrent's or a
/// FunctionPath's function, a user-written Controller) runs concurrently with itself when
/// several runs share it: it must be safe to call from several threads at once.

#include <auvtrack/metrics.hpp>
#include <auvtrack/simulator.hpp>

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace auvtrack {

/// One closed-loop run of a batch: the arguments of simulate_metrics().
struct BatchRun {
  VehicleParams plant{};     ///< the simulated vehicle
  PathPtr path;              ///< the path (non-null)
  ControllerPtr controller;  ///< the controller (non-null)
  double t_end = 0;          ///< end of the output grid [s] (> setup.t0)
  double dt = 0;             ///< output step [s], in (0, t_end - t0]
  InitialCondition initial = InitialCondition::on_reference();
  SimulationSetup setup{};
  Disturbance disturbance{};
  /// The metrics options; empty: MetricsOptions::for_controller(*controller, path) (the
  /// controller's lookahead and limits, path_error along the run's path).
  std::optional<MetricsOptions> metrics;
};

/// How a run of a batch ended.
enum class BatchStatus {
  Ok,               ///< finished: BatchOutcome::metrics holds its metrics
  Infeasible,       ///< InfeasibleReference: the reference generator could not continue
  SolverError,      ///< SolverError: CVODE failed
  InvalidArgument,  ///< InvalidArgument: a bad run description (or window outside the run)
  Error             ///< any other exception (a user callback's own error)
};
/// "ok", "infeasible", "solver_error", "invalid_argument", "error".
const char* to_string(BatchStatus s);

/// The outcome of one run, handed to the sink.
struct BatchOutcome {
  std::size_t index = 0;  ///< the run's position in the batch
  BatchStatus status = BatchStatus::Ok;
  /// Empty when Ok; else "<error class>: <what()>" (e.g. "InfeasibleReference: ...").
  std::string message;
  Metrics metrics;    ///< the run's metrics when Ok, else empty
  SolverStats stats;  ///< the run's solver statistics when Ok, else zero
};

/// Receives each outcome as its run finishes.
using BatchSink = std::function<void(const BatchOutcome&)>;

/// The metrics of one run, its failure caught as a status (what each worker of run_batch()
/// does). `index` is copied into the outcome.
BatchOutcome run_one(const BatchRun& run, std::size_t index = 0);

/// Runs every element of `runs` on `threads` worker threads (0: one per hardware thread,
/// std::thread::hardware_concurrency(); never more than there are runs), handing out the
/// runs in index order, and calls `sink` with each outcome as its run finishes: in
/// completion order, which is not the index order with more than one thread.
///
/// Thread safety of the sink: it is called from the worker threads (the calling thread
/// itself when threads == 1), one call at a time: the calls are serialized by a mutex of
/// run_batch(), so a sink may write to shared state without locking. A slow sink holds up
/// the workers that finish meanwhile. An exception thrown by the sink stops the batch: no
/// further run is started, the runs in progress finish (their outcomes are not handed to
/// the sink), and run_batch() rethrows the first such exception after joining the workers.
///
/// Failures of a run never abort the batch: they become its status and message. Returns
/// when every run has finished. Throws InvalidArgument("sink", ...) for an empty sink.
void run_batch(const std::vector<BatchRun>& runs, unsigned threads, const BatchSink& sink);

}  // namespace auvtrack
