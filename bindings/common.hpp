#pragma once
/// @file common.hpp
/// Private helpers shared by the pybind11 binding files (one binding file per public C++
/// header: errors.cpp, vehicle.cpp, path.cpp, current.cpp, reference.cpp, controller.cpp,
/// adaptive.cpp, simulator.cpp, metrics.cpp, batch.cpp; module.cpp assembles the
/// `auvtrack._core` module).
///
/// Conventions:
/// - Arguments that are vectors (center, state, disturbance, ...) are taken as Python
///   objects and converted here, so a wrong length is a ValueError naming the parameter
///   (auvtrack::InvalidArgument, translated in errors.cpp), not a pybind11 TypeError.
/// - Long C++ work runs with the GIL released; Python callables called from C++ re-take
///   it (PyCallable) and are released with the GIL held.
/// - Results with many signals are built as instances of the pure-Python classes in
///   python/auvtrack/result.py (result_class()).

#include <auvtrack/auvtrack.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace auvtrack::python {

namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_vehicle(py::module_& m);
void bind_path(py::module_& m);
void bind_current(py::module_& m);
void bind_reference(py::module_& m);
void bind_controller(py::module_& m);
void bind_adaptive(py::module_& m);
void bind_simulator(py::module_& m);
void bind_scenario(py::module_& m);
void bind_metrics(py::module_& m);
void bind_batch(py::module_& m);

/// A Python callable owned by C++ objects (std::function closures share it through a
/// shared_ptr). Calls re-take the GIL; the last owner drops the Python reference with
/// the GIL held, whichever thread it runs on.
class PyCallable {
 public:
  /// Needs the GIL. `what` names the callable in error messages (e.g. "CustomPath fn").
  PyCallable(py::object fn, std::string what);
  ~PyCallable();
  PyCallable(const PyCallable&) = delete;
  PyCallable& operator=(const PyCallable&) = delete;

  /// Needs the GIL: the wrapped object.
  const py::object& object() const noexcept { return fn_; }
  const std::string& what() const noexcept { return what_; }
  /// repr() of the callable, computed at construction.
  const std::string& repr() const noexcept { return repr_; }

 private:
  py::object fn_;
  std::string what_;
  std::string repr_;
};
using PyCallablePtr = std::shared_ptr<PyCallable>;

/// Shape of an array as "(2, 4)".
std::string shape_string(const py::array& a);

/// `obj` as a C-contiguous float64 array; InvalidArgument(name, ...) if not numeric.
py::array_t<double, py::array::c_style | py::array::forcecast> as_float_array(
    py::handle obj, const std::string& name);

/// A sequence of exactly n finite numbers (any 1-D array-like); InvalidArgument naming
/// `name` and the expected meaning of the entries (`entries`, e.g. "(x, y)") otherwise.
Eigen::VectorXd to_vector(py::handle obj, const std::string& name, Eigen::Index n,
                          const char* entries);

template <int N>
Eigen::Matrix<double, N, 1> to_fixed(py::handle obj, const std::string& name, const char* entries) {
  return to_vector(obj, name, N, entries);
}

/// A 1-D array of doubles (copy) from an Eigen vector or a std::vector.
py::array_t<double> to_numpy(const double* data, py::ssize_t n);
template <class V>
py::array_t<double> to_numpy(const V& v) {
  return to_numpy(v.data(), static_cast<py::ssize_t>(v.size()));
}

/// Controller gains: a number (the same on every axis) or one value per axis `axes`.
template <int N>
Eigen::Matrix<double, N, 1> gains_arg(py::handle obj, const char* name, const char* axes) {
  auto a = as_float_array(obj, name);
  if (a.ndim() == 0) return Eigen::Matrix<double, N, 1>::Constant(*a.data());
  const std::string entries = std::string("(one per axis ") + axes + ") or a single number";
  return to_fixed<N>(obj, name, entries.c_str());
}

/// The entries of an Eigen vector as a Python tuple.
template <class V>
py::tuple vector_tuple(const V& v) {
  py::tuple t(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) t[i] = v[i];
  return t;
}

/// Validated actuator limits (None: unlimited); controller.cpp.
ActuatorLimits limits_arg(std::optional<double> F_u_max, std::optional<double> F_r_max);

/// __eq__ (same type and equal state) and __hash__ of an immutable value class, from a
/// function giving its state as a tuple (the pickle state).
template <class T, class Class, class StateFn>
void value_semantics(Class& cls, StateFn state) {
  cls.def(
         "__eq__", [state](const T& a, const T& b) { return state(a).equal(state(b)); },
         py::is_operator())
      .def("__hash__", [state](const T& a) { return py::hash(state(a)); });
}

/// The class `name` of the pure-Python module auvtrack.result.
py::object result_class(const char* name);

/// Validated CVODE options (reference.cpp); method "adams" or "bdf".
SolverOptions solver_options(double rtol, double atol, const std::string& method);

/// "None" or the value with 17 digits (reprs).
std::string optional_repr(const std::optional<double>& v);

/// Solver counters as a Python dict (counts as int, last_step [s] as float).
py::dict stats_dict(const SolverStats& stats);

/// The name, unit and meaning of one ReferencePoint field: the signal table of
/// signals.hpp (ReferencePoint properties, ReferenceGenerator.sample() and simulate() all
/// use it).
using ReferenceField = ReferenceSignal;
inline const std::vector<ReferenceField>& reference_fields() { return reference_signals(); }
/// Ctrl-C in long loops that run with the GIL released: every kInterruptCheckInterval
/// output points, and whenever kInterruptCheckPeriod has passed since the last check (the
/// clock is read every kClockInterval points, so slow points, e.g. in a finely sampled
/// current, do not delay Ctrl-C by seconds), check_interrupt() takes the GIL for a moment
/// and runs Python's signal handlers; a KeyboardInterrupt (or any exception a handler
/// raises) is thrown as py::error_already_set and ends the loop. About 1 us per check.
constexpr std::size_t kInterruptCheckInterval = 2000;
constexpr std::size_t kClockInterval = 64;
constexpr std::chrono::milliseconds kInterruptCheckPeriod{100};
void check_interrupt();

/// The Ctrl-C cadence above for a loop over output points 0, 1, 2, ... (GIL released):
/// point(i) at each of them calls check_interrupt() when it is due.
class InterruptPoll {
 public:
  void point(py::ssize_t i) {
    if (i > 0 && std::size_t(i) % kClockInterval == 0) {
      const auto now = std::chrono::steady_clock::now();
      if (std::size_t(i - last_check_) >= kInterruptCheckInterval ||
          now - last_check_time_ >= kInterruptCheckPeriod) {
        check_interrupt();
        last_check_ = i;
        last_check_time_ = now;
      }
    }
  }

 private:
  py::ssize_t last_check_ = 0;  ///< the point of the last interrupt check
  std::chrono::steady_clock::time_point last_check_time_ = std::chrono::steady_clock::now();
};

/// Output signals of a long C++ run, filled point by point while the GIL is released: the
/// rows of one (rows x n) numpy block, one allocation per call instead of one per signal
/// (separate ~50 kB arrays were returned to the OS and page-faulted in again on every
/// call). Python sees each signal as a view of its row. next() needs no GIL, except for
/// its Ctrl-C check (check_interrupt) every kInterruptCheckInterval points.
class SignalBlock {
 public:
  /// `result_rows` (>= rows): the rows of the whole result this block is part of, for the
  /// memory check (simulate() stores the states now and derives the other signals later).
  SignalBlock(std::size_t rows, py::ssize_t n, const char* producer, std::size_t result_rows = 0)
      : n_(n), producer_(producer), block_(allocate(rows, n, producer, result_rows)) {}

  /// The column of the next output point (0, 1, ..., n - 1).
  py::ssize_t next() {
    if (i_ >= n_)
      throw Error(std::string(producer_) + " produced more points than its time grid has");
    interrupts_.point(i_);
    return i_++;
  }
  /// Throws unless every column was written.
  void require_complete() const {
    if (i_ != n_)
      throw Error(std::string(producer_) + " produced fewer points than its time grid has");
  }
  double* row(std::size_t k) { return block_.mutable_data() + py::ssize_t(k) * n_; }
  py::object view(std::size_t k) const { return block_[py::int_(k)]; }

  /// The ReferencePoint fields of p into rows first, first + 1, ... at column i.
  void write_reference(std::size_t first, py::ssize_t i, const ReferencePoint& p) {
    const std::vector<ReferenceField>& fields = reference_fields();
    for (std::size_t k = 0; k < fields.size(); ++k) row(first + k)[i] = p.*(fields[k].member);
  }
  /// {field name: view} of the ReferencePoint fields stored from row first on.
  py::dict reference_views(std::size_t first) const {
    py::dict out;
    const std::vector<ReferenceField>& fields = reference_fields();
    for (std::size_t k = 0; k < fields.size(); ++k) out[fields[k].name] = view(first + k);
    return out;
  }

 private:
  /// The (rows x n) block, refused up front (InvalidArgument naming t_end and dt) when it
  /// would not fit in the machine's physical memory: a result larger than the memory would
  /// fail to allocate, or be paged out and killed half-way.
  static py::array_t<double> allocate(std::size_t rows, py::ssize_t n, const char* producer,
                                      std::size_t result_rows);
  py::ssize_t n_;
  const char* producer_;
  py::array_t<double> block_;
  py::ssize_t i_ = 0;
  InterruptPoll interrupts_;
};

/// Every class of the module refuses use before __init__ (an instance made by
/// cls.__new__(cls) alone, or whose __setstate__ failed): pybind11 would otherwise allocate
/// an uninitialised C++ value for it on first use. The one place pybind11 does that
/// allocation calls the type's operator_new hook; refuse_uninitialised(m) sets that hook,
/// on every class m holds, to a function raising TypeError. Call it last in the module.
void refuse_uninitialised(py::module_& m);

/// obj as a float; TypeError naming `name` unless it is a real number (int, float, numpy
/// scalar; not str). The value is validated by whoever uses it (ValueError).
double to_number(py::handle obj, const std::string& name);

/// The state tuple of a __setstate__: a tuple of exactly `n` items, else TypeError naming
/// the class. number(i, name) is item i as a float (TypeError if it is not a number; the
/// value itself is validated by the constructor, ValueError).
class StateTuple {
 public:
  StateTuple(const py::tuple& t, std::size_t n, const char* cls);
  py::handle operator[](std::size_t i) const { return t_[i]; }
  double number(std::size_t i, const char* name) const;
  std::optional<double> optional_number(std::size_t i, const char* name) const;
  std::string text(std::size_t i, const char* name) const;
  /// Item i as a bound C++ type T (TypeError naming `name` if it is not one).
  template <class T>
  T as(std::size_t i, const char* name) const {
    try {
      return t_[i].cast<T>();
    } catch (const py::cast_error&) {
      throw type_error(name, "of the wrong type");
    }
  }

 private:
  py::type_error type_error(const char* name, const char* what) const;
  py::tuple t_;
  const char* cls_;
};

/// A mutex for a Python object whose methods release the GIL, with a re-entrancy guard.
/// Python callbacks (paths, disturbances) run while the mutex is held by their thread; a
/// callback that calls back into the same object would wait for itself forever. lock()
/// is taken with the GIL held and:
///  - from the thread that owns the mutex: raises RuntimeError naming the re-entrant call;
///  - from another thread: releases the GIL and waits, checking for Ctrl-C every 50 ms
///    (a KeyboardInterrupt ends the wait).
/// Usage: `auto guard = mutex.lock("Stepper.time");` then release the GIL and work.
class GuardedMutex {
 public:
  class Lock {
   public:
    explicit Lock(GuardedMutex* m) : m_(m) {}
    Lock(Lock&& o) noexcept : m_(o.m_) { o.m_ = nullptr; }
    Lock(const Lock&) = delete;
    Lock& operator=(const Lock&) = delete;
    Lock& operator=(Lock&&) = delete;
    ~Lock() {
      if (m_) m_->unlock();
    }

   private:
    GuardedMutex* m_;
  };

  /// Needs the GIL. `call` names the method for the re-entrancy error ("Stepper.time").
  Lock lock(const char* object, const char* call);

 private:
  void unlock();
  std::timed_mutex mutex_;
  std::atomic<std::thread::id> owner_{};
  const char* owner_call_ = "";
};

/// Runs f(object) under `mutex` with the GIL released (the re-entrancy-guarded pattern of
/// the Stepper and ReferenceGenerator wrappers).
template <class T, class F>
auto run_locked(GuardedMutex& mutex, const char* object, const char* call, T& target, F&& f) {
  GuardedMutex::Lock lock = mutex.lock(object, call);
  py::gil_scoped_release release;
  return f(target);
}

/// Disturbance arguments (X_ext [N], Y_ext [N], N_ext [N m]): None, three numbers, or a
/// callable of t returning three numbers. `name` is the parameter name for messages.
DisturbanceFunction disturbance_function(const py::object& obj, const std::string& name);
Disturbance to_disturbance(const py::object& obj, const std::string& name);

/// Current arguments (current.cpp): None (no current), a Current, or a Python callable
/// t -> (V_cx, V_cy) (wrapped as CustomCurrent(fn)); InvalidArgument naming `name` otherwise.
/// The holder is non-const so that the Python object can be handed back (properties).
std::shared_ptr<Current> to_current(const py::object& obj, const char* name);
/// A known_current argument: None, "exact" (the plant's current `plant`, possibly null), or
/// what to_current() accepts; InvalidArgument naming known_current otherwise.
std::shared_ptr<Current> to_known_current(const py::object& obj,
                                          const std::shared_ptr<Current>& plant);

/// The metrics options of Python arguments (metrics.cpp): window None or (t_a, t_b) [s],
/// band one number or {signal: band}, lookahead L [m], the limits, the path; validated
/// (InvalidArgument naming the bad one).
MetricsOptions metrics_options(const py::object& window, const py::object& band, double lookahead,
                               const ActuatorLimits& limits, PathPtr path);
/// {key: value} of metrics, in key order.
py::dict metrics_dict(const Metrics& m);

/// VehicleParams (vehicle.cpp) and path (path.cpp) helpers used by other files.
PathPtr as_path(const std::shared_ptr<Path>& path, const char* name = "path");

}  // namespace auvtrack::python
