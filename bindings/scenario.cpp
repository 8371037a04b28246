/// @file scenario.cpp
/// Python side of scenario.hpp: the paper scenario as read-only numbers
/// (auvtrack.Scenario.paper() builds itself from them).
#include "common.hpp"

namespace auvtrack::python {

void bind_scenario(py::module_& m) {
  using S = PaperScenario;
  py::class_<S>(m, "PaperScenario",
                R"doc(Every number of the paper scenario (docs/paper.md#paper-scenario).

Read-only: params (VehicleParams, Table 1), rigid_body (the same vehicle as a dict
{m [kg], Iz [kg m^2], X_udot [kg], Y_vdot [kg], N_rdot [kg m^2]}), radius [m] and
rate [rad/s] of the circle, kp [1/s^2] and kd [1/s] (x, y), lookahead L [m],
initial_error (x_e [m], y_e [m], psi_e [rad]) with the vehicle at rest, t_end [s],
dt [s], rtol, atol. Get it with paper_scenario().)doc")
      .def_property_readonly(
          "params", [](const S& s) { return s.params; }, "VehicleParams of Table 1")
      .def_property_readonly(
          "rigid_body",
          [](const S& s) {
            py::dict d;
            d["m"] = s.rigid_body.m;
            d["Iz"] = s.rigid_body.Iz;
            d["X_udot"] = s.rigid_body.X_udot;
            d["Y_vdot"] = s.rigid_body.Y_vdot;
            d["N_rdot"] = s.rigid_body.N_rdot;
            return d;
          },
          "the vehicle's masses in the rigid-body form {m, Iz, X_udot, Y_vdot, N_rdot}")
      .def_readonly("radius", &S::radius, "circle radius [m]")
      .def_readonly("rate", &S::rate, "circle rate [rad/s]")
      .def_property_readonly(
          "kp", [](const S& s) { return py::make_tuple(s.kp[0], s.kp[1]); },
          "position gains K_P (x, y) [1/s^2]")
      .def_property_readonly(
          "kd", [](const S& s) { return py::make_tuple(s.kd[0], s.kd[1]); },
          "velocity gains K_D (x, y) [1/s]")
      .def_readonly("lookahead", &S::lookahead, "look-ahead distance L [m]")
      .def_property_readonly(
          "initial_error",
          [](const S& s) {
            return py::make_tuple(s.initial_error[0], s.initial_error[1], s.initial_error[2]);
          },
          "(x_e [m], y_e [m], psi_e [rad]), the vehicle at rest")
      .def_readonly("t_end", &S::t_end, "horizon 2 pi / rate [s]")
      .def_readonly("dt", &S::dt, "output step [s]")
      .def_readonly("rtol", &S::rtol, "CVODE relative tolerance")
      .def_readonly("atol", &S::atol, "CVODE absolute tolerance")
      .def("__repr__", [](const S& s) {
        return "PaperScenario(radius=" + optional_repr(s.radius) +
               ", rate=" + optional_repr(s.rate) + ", t_end=" + optional_repr(s.t_end) +
               ", dt=" + optional_repr(s.dt) + ")";
      });
  m.def(
      "paper_scenario", []() { return paper_scenario(); },
      "The paper scenario's numbers (a PaperScenario), defined once in the C++ core.");
}

}  // namespace auvtrack::python
