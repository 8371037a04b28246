/// @file module.cpp
/// The compiled module `auvtrack._core` (re-exported by python/auvtrack/__init__.py) and
/// the helpers of common.hpp.
#include "common.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace auvtrack::python {

PyCallable::PyCallable(py::object fn, std::string what)
    : fn_(std::move(fn)), what_(std::move(what)), repr_(py::repr(fn_).cast<std::string>()) {}

PyCallable::~PyCallable() {
  // Interpreter gone or shutting down (a C++ object outliving Python): leak the reference.
#if PY_VERSION_HEX >= 0x030D0000
  const bool finalizing = Py_IsFinalizing();
#else
  const bool finalizing = _Py_IsFinalizing();
#endif
  if (!Py_IsInitialized() || finalizing) {
    fn_.release();
    return;
  }
  py::gil_scoped_acquire gil;
  fn_ = py::object();
}

std::string shape_string(const py::array& a) {
  std::ostringstream s;
  s << '(';
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i) s << ", ";
    s << a.shape(i);
  }
  if (a.ndim() == 1) s << ',';
  s << ')';
  return s.str();
}

py::array_t<double, py::array::c_style | py::array::forcecast> as_float_array(
    py::handle obj, const std::string& name) {
  using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
  // Python sees ValueError (InvalidArgument) naming the argument for any value that is no
  // real number or array of them; complex values would lose their imaginary part.
  const auto not_numeric = [&](const std::string& what) {
    return InvalidArgument(name, "must be " + what + ", got " + py::repr(obj).cast<std::string>());
  };
  if (obj.is_none() || py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj))
    throw not_numeric("numeric");
  const py::array as_array = py::array::ensure(obj);
  if (as_array && as_array.dtype().kind() == 'c') throw not_numeric("real (not complex)");
  // numpy would parse strings ("1.5", ("1", "2")) as numbers
  if (as_array && (as_array.dtype().kind() == 'U' || as_array.dtype().kind() == 'S'))
    throw not_numeric("numeric");
  Array a = Array::ensure(obj);  // clears the Python error on failure
  if (!a) throw not_numeric("numeric (convertible to a float array)");
  return a;
}

Eigen::VectorXd to_vector(py::handle obj, const std::string& name, Eigen::Index n,
                          const char* entries) {
  auto a = as_float_array(obj, name);
  if (a.ndim() != 1 || a.shape(0) != n)
    throw InvalidArgument(name, "must be a sequence of " + std::to_string(n) + " numbers " +
                                    entries + ", got shape " + shape_string(a));
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = a.at(i);
  if (!v.allFinite())
    throw InvalidArgument(
        name,
        "must be finite, got " +
            py::repr(py::cast(std::vector<double>(v.data(), v.data() + n))).cast<std::string>());
  return v;
}

py::array_t<double> to_numpy(const double* data, py::ssize_t n) {
  py::array_t<double> a(n);
  std::copy(data, data + n, a.mutable_data());
  return a;
}

py::object result_class(const char* name) {
  return py::module_::import("auvtrack.result").attr(name);
}

std::string optional_repr(const std::optional<double>& v) {
  if (!v) return "None";
  std::ostringstream os;
  os.precision(17);
  os << *v;
  return os.str();
}

py::array_t<double> SignalBlock::allocate(std::size_t rows, py::ssize_t n, const char* producer,
                                          std::size_t result_rows) {
  const std::size_t checked = std::max(rows, result_rows);
  const double bytes = static_cast<double>(checked) * static_cast<double>(n) * sizeof(double);
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page_size > 0) {
    const double memory = static_cast<double>(pages) * static_cast<double>(page_size);
    if (bytes > memory) {
      std::ostringstream os;
      os.precision(3);
      os << "the result of " << producer << " would take " << bytes / (1 << 30) << " GiB ("
         << checked << " signals x " << n << " points x 8 bytes), more than this machine's "
         << memory / (1 << 30) << " GiB of memory: use a larger dt or a shorter t_end";
      throw InvalidArgument("t_end, dt", os.str());
    }
  }
  return py::array_t<double>({static_cast<py::ssize_t>(rows), n});
}

void check_interrupt() {
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
}

py::dict stats_dict(const SolverStats& s) {
  py::dict d;
  d["steps"] = s.steps;
  d["rhs_evaluations"] = s.rhs_evaluations;
  d["error_test_failures"] = s.error_test_failures;
  d["nonlinear_iterations"] = s.nonlinear_iterations;
  d["nonlinear_failures"] = s.nonlinear_failures;
  d["jacobian_evaluations"] = s.jacobian_evaluations;
  d["linear_solver_setups"] = s.linear_solver_setups;
  d["restarts"] = s.restarts;
  d["last_step"] = s.last_step;
  return d;
}

PathPtr as_path(const std::shared_ptr<Path>& path, const char* name) {
  if (!path) throw InvalidArgument(name, "must be a path (Circle, FigureEight, ...), got None");
  return path;
}

namespace {
void* refuse_allocation(std::size_t) {
  throw py::type_error(
      "this auvtrack object is not initialised: it was created by cls.__new__(cls) without "
      "__init__ (or its __setstate__ failed); build it by calling the class");
}
}  // namespace

void refuse_uninitialised(py::module_& m) {
  for (auto item : m.attr("__dict__").cast<py::dict>()) {
    if (!PyType_Check(item.second.ptr())) continue;
    if (py::detail::type_info* info =
            py::detail::get_type_info(reinterpret_cast<PyTypeObject*>(item.second.ptr())))
      info->operator_new = &refuse_allocation;
  }
}

StateTuple::StateTuple(const py::tuple& t, std::size_t n, const char* cls) : t_(t), cls_(cls) {
  if (t_.size() != n)
    throw py::type_error(std::string(cls_) + ".__setstate__: the state must be a tuple of " +
                         std::to_string(n) + " items, got " + std::to_string(t_.size()));
}

py::type_error StateTuple::type_error(const char* name, const char* what) const {
  return py::type_error(std::string(cls_) + ".__setstate__: " + name + " is " + what);
}

double to_number(py::handle obj, const std::string& name) {
  const bool text = py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj);
  const double v = text ? -1.0 : PyFloat_AsDouble(obj.ptr());
  if (text || (v == -1.0 && PyErr_Occurred())) {
    PyErr_Clear();
    throw py::type_error(name + " must be a number, got " + py::repr(obj).cast<std::string>());
  }
  return v;
}

double StateTuple::number(std::size_t i, const char* name) const {
  return to_number(t_[i], std::string(cls_) + ".__setstate__: " + name);
}

std::optional<double> StateTuple::optional_number(std::size_t i, const char* name) const {
  if (t_[i].is_none()) return std::nullopt;
  return number(i, name);
}

std::string StateTuple::text(std::size_t i, const char* name) const {
  if (!py::isinstance<py::str>(t_[i]))
    throw py::type_error(std::string(cls_) + ".__setstate__: " + name + " must be a str, got " +
                         py::repr(t_[i]).cast<std::string>());
  return t_[i].cast<std::string>();
}

GuardedMutex::Lock GuardedMutex::lock(const char* object, const char* call) {
  const std::thread::id me = std::this_thread::get_id();
  if (owner_.load() == me)
    throw Error(std::string(call) +
                " was called re-entrantly, from a Python callback (path, "
                "disturbance, current) running inside " +
                owner_call_ + " of the same " + object +
                ": a callback must not use the object that is calling it");
  if (!mutex_.try_lock()) {
    // Another thread holds it: wait without the GIL, interruptible by Ctrl-C.
    for (;;) {
      bool got;
      {
        py::gil_scoped_release release;
        got = mutex_.try_lock_for(std::chrono::milliseconds(50));
      }
      if (got) break;
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    }
  }
  owner_.store(me);
  owner_call_ = call;
  return Lock(this);
}

void GuardedMutex::unlock() {
  owner_.store(std::thread::id());
  mutex_.unlock();
}

}  // namespace auvtrack::python

PYBIND11_MODULE(_core, m) {
  namespace ap = auvtrack::python;
  m.doc() =
      "Compiled core of auvtrack (private: import auvtrack instead). SI units throughout: "
      "m, s, rad, kg, N, N m.";
  m.attr("__version__") = auvtrack::version;
  ap::bind_errors(m);
  ap::bind_vehicle(m);
  ap::bind_path(m);
  ap::bind_current(m);
  ap::bind_reference(m);
  ap::bind_controller(m);
  ap::bind_adaptive(m);
  ap::bind_simulator(m);
  ap::bind_metrics(m);
  ap::bind_batch(m);
  ap::refuse_uninitialised(m);
  ap::bind_scenario(m);
}
