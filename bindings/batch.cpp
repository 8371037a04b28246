/// @file batch.cpp
/// Python side of batch.hpp, private to the campaigns (python/auvtrack/campaign): a chunk of
/// metrics-only runs (_core._batch_run(...) each, parsed in simulator.cpp) run by
/// run_batch() in one call with the GIL released for the whole chunk, the outcomes
/// returned as arrays (one table row per run).
#include "common.hpp"

#include <cstring>
#include <limits>
#include <unordered_map>

namespace auvtrack::python {
namespace {

/// The message a Python caller of simulate_metrics() would have formatted for this
/// failure, "<exception class>: <message>": run_one()'s "<C++ error class>: <what()>" with
/// the Python class name of the two failures that are table rows (the others are returned
/// as run_one() wrote them).
std::string python_message(const BatchOutcome& o) {
  const char* kind = nullptr;
  const char* python = nullptr;
  if (o.status == BatchStatus::Infeasible) {
    kind = "InfeasibleReference: ";
    python = "InfeasibleReferenceError: ";
  } else if (o.status == BatchStatus::SolverError) {
    kind = "SolverError: ";
    python = "SolverError: ";
  }
  if (kind == nullptr || o.message.rfind(kind, 0) != 0) return o.message;
  return python + o.message.substr(std::strlen(kind));
}

py::tuple run_chunk(const py::list& items, unsigned threads, bool interruptible) {
  std::vector<BatchRun> runs;
  runs.reserve(items.size());
  for (const py::handle item : items) runs.push_back(item.cast<const BatchRun&>());

  std::vector<BatchOutcome> outcomes(runs.size());
  {
    py::gil_scoped_release release;
    run_batch(runs, threads, [&outcomes, interruptible](const BatchOutcome& o) {
      outcomes[o.index] = o;
      if (interruptible) check_interrupt();  // KeyboardInterrupt stops the batch
    });
  }

  const auto& units = metric_units();
  std::unordered_map<std::string, py::ssize_t> column;
  for (std::size_t k = 0; k < units.size(); ++k) column[units[k].first] = py::ssize_t(k);
  const auto n = py::ssize_t(outcomes.size());
  const auto width = py::ssize_t(units.size());
  py::array_t<double> values({n, width});
  auto v = values.mutable_unchecked<2>();
  py::list status(n), message(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const BatchOutcome& o = outcomes[std::size_t(i)];
    for (py::ssize_t k = 0; k < width; ++k) v(i, k) = std::numeric_limits<double>::quiet_NaN();
    for (const auto& [key, value] : o.metrics) {
      const auto at = column.find(key);
      if (at != column.end()) v(i, at->second) = value;
    }
    status[i] = to_string(o.status);
    message[i] = python_message(o);
  }
  return py::make_tuple(values, status, message);
}

}  // namespace

void bind_batch(py::module_& m) {
  using namespace py::literals;
  py::class_<BatchRun>(m, "_BatchRun",
                       "One metrics-only run of _run_batch() (made by _batch_run(...)).");
  m.def("_run_batch", &run_chunk, "runs"_a, "threads"_a = 1, "interruptible"_a = false,
        "_run_batch(runs, threads=1, interruptible=False) -> (values, status, message): "
        "the _BatchRun list run by the C++ batch runner on `threads` threads with the GIL "
        "released for the whole list. values: float64 array (runs x METRIC_UNITS keys, in "
        "order; NaN for a failed run); status: 'ok', 'infeasible', 'solver_error', "
        "'invalid_argument' or 'error' per run; message: '' or '<error class>: <message>' "
        "(the Python class for the infeasible and solver errors). interruptible: check for "
        "Ctrl-C after each run (from the main thread only), a KeyboardInterrupt stopping "
        "the list.");
}

}  // namespace auvtrack::python
