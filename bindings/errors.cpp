/// @file errors.cpp
/// Python side of errors.hpp: the exception classes and the translation of C++ errors.
///
///   auvtrack::InvalidArgument     -> ValueError (message names the parameter and constraint)
///   auvtrack::InfeasibleReference -> auvtrack.InfeasibleReferenceError(RuntimeError), .time
///   auvtrack::SolverError         -> auvtrack.SolverError(RuntimeError), .time, .flag,
///                                    .flag_name
///   any other auvtrack::Error     -> RuntimeError
#include "common.hpp"

#include <pybind11/gil_safe_call_once.h>

namespace auvtrack::python {
namespace {

py::object new_exception(const char* qualified_name, const char* doc, py::dict attrs) {
  PyObject* type = PyErr_NewExceptionWithDoc(qualified_name, doc, PyExc_RuntimeError, attrs.ptr());
  if (!type) throw py::error_already_set();
  return py::reinterpret_steal<py::object>(type);
}

const py::object& infeasible_type() {
  PYBIND11_CONSTINIT static py::gil_safe_call_once_and_store<py::object> storage;
  return storage
      .call_once_and_store_result([] {
        py::dict attrs;
        attrs["time"] = py::none();
        return new_exception(
            "auvtrack.InfeasibleReferenceError",
            "The reference cannot be continued: u_R reaches 0 (cos(gamma) <= 0), the path "
            "speed v_P reaches 0, no quasi-steady start exists, or the paper formulation sits "
            "on its spurious branch u_R = v_P while the path turns. (Starting the paper "
            "formulation with s = 0 is a ValueError.)\n\n"
            "Attributes:\n    time: the time [s] at which it happened.",
            attrs);
      })
      .get_stored();
}

const py::object& solver_error_type() {
  PYBIND11_CONSTINIT static py::gil_safe_call_once_and_store<py::object> storage;
  return storage
      .call_once_and_store_result([] {
        py::dict attrs;
        attrs["time"] = py::none();
        attrs["flag"] = py::none();
        attrs["flag_name"] = py::none();
        return new_exception("auvtrack.SolverError",
                             "CVODE failed.\n\n"
                             "Attributes:\n    time: the time [s] of the failure.\n"
                             "    flag: the CVODE return flag (int).\n"
                             "    flag_name: its name, e.g. 'CV_TOO_MUCH_WORK'.",
                             attrs);
      })
      .get_stored();
}

void raise(const py::object& type, const char* message, const py::dict& attrs) {
  py::object exc = type(message);
  for (auto item : attrs) exc.attr(item.first) = item.second;
  PyErr_SetObject(type.ptr(), exc.ptr());
}

}  // namespace

void bind_errors(py::module_& m) {
  m.attr("InfeasibleReferenceError") = infeasible_type();
  m.attr("SolverError") = solver_error_type();

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InvalidArgument& e) {
      py::set_error(PyExc_ValueError, e.what());
    } catch (const InfeasibleReference& e) {
      py::dict attrs;
      attrs["time"] = e.time();
      raise(infeasible_type(), e.what(), attrs);
    } catch (const SolverError& e) {
      py::dict attrs;
      attrs["time"] = e.time();
      attrs["flag"] = e.flag();
      attrs["flag_name"] = e.flag_name();
      raise(solver_error_type(), e.what(), attrs);
    } catch (const Error& e) {
      py::set_error(PyExc_RuntimeError, e.what());
    }
  });
}

}  // namespace auvtrack::python
