/// @file controller.cpp
/// Python side of controller.hpp: the two inverse-dynamics tracking controllers.
#include "common.hpp"

namespace auvtrack::python {
namespace {

/// Gains: a number (the same on every axis) or one value per axis.
template <int N>
Eigen::Matrix<double, N, 1> gains_arg(py::handle obj, const char* name, const char* axes) {
  auto a = as_float_array(obj, name);
  if (a.ndim() == 0) return Eigen::Matrix<double, N, 1>::Constant(*a.data());
  const std::string entries = std::string("(one per axis ") + axes + ") or a single number";
  return to_fixed<N>(obj, name, entries.c_str());
}

template <class V>
py::tuple vector_tuple(const V& v) {
  py::tuple t(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) t[i] = v[i];
  return t;
}

ActuatorLimits limits_arg(std::optional<double> F_u_max, std::optional<double> F_r_max) {
  ActuatorLimits l{F_u_max, F_r_max};
  l.validate();
  return l;
}

State state_arg(py::handle obj) { return to_fixed<6>(obj, "state", "(x, y, psi, u, v, r)"); }

py::tuple forces_tuple(const Forces& f) { return py::make_tuple(f.F_u, f.F_r); }

py::tuple look_ahead_state(const InverseDynamicsController& c) {
  return py::make_tuple(c.params(), vector_tuple(c.kp()), vector_tuple(c.kd()), c.lookahead(),
                        c.limits().F_u_max, c.limits().F_r_max);
}

py::tuple paper_state(const PaperInverseDynamicsController& c) {
  return py::make_tuple(c.params(), vector_tuple(c.kp()), vector_tuple(c.kd()), c.limits().F_u_max,
                        c.limits().F_r_max);
}

std::shared_ptr<InverseDynamicsController> make_look_ahead(const VehicleParams& params,
                                                           py::handle kp, py::handle kd,
                                                           double lookahead,
                                                           std::optional<double> F_u_max,
                                                           std::optional<double> F_r_max) {
  return std::make_shared<InverseDynamicsController>(params, gains_arg<2>(kp, "kp", "(x, y)"),
                                                     gains_arg<2>(kd, "kd", "(x, y)"), lookahead,
                                                     limits_arg(F_u_max, F_r_max));
}

std::shared_ptr<PaperInverseDynamicsController> make_paper(const VehicleParams& params,
                                                           py::handle kp, py::handle kd,
                                                           std::optional<double> F_u_max,
                                                           std::optional<double> F_r_max) {
  return std::make_shared<PaperInverseDynamicsController>(
      params, gains_arg<3>(kp, "kp", "(x, y, psi)"), gains_arg<3>(kd, "kd", "(x, y, psi)"),
      limits_arg(F_u_max, F_r_max));
}

}  // namespace

void bind_controller(py::module_& m) {
  using namespace py::literals;

  py::class_<Controller, std::shared_ptr<Controller>>(
      m, "Controller", R"doc(Base class of the tracking controllers (docs/theory.md#controllers).

A controller carries its own VehicleParams (they build its reference; the plant may
differ) and maps (measured state, ReferencePoint) to (F_u [N], F_r [N m]). At zero
error it outputs the open-loop forces (F_uR, F_rR).)doc")
      .def(
          "forces",
          [](const Controller& c, const py::object& state, const ReferencePoint& ref) {
            return forces_tuple(c.forces(state_arg(state), ref));
          },
          "state"_a, "ref_point"_a,
          "(F_u [N], F_r [N m]) for the measured state (x, y, psi, u, v, r) and a "
          "ReferencePoint (e.g. ReferenceGenerator.at(t)), after the actuator limits.")
      .def(
          "unlimited_forces",
          [](const Controller& c, const py::object& state, const ReferencePoint& ref) {
            return forces_tuple(c.unlimited_forces(state_arg(state), ref));
          },
          "state"_a, "ref_point"_a, "The forces before the actuator limits.")
      .def_property_readonly("params", &Controller::params,
                             "The controller's VehicleParams (they build the reference).")
      .def_property_readonly(
          "F_u_max", [](const Controller& c) { return c.limits().F_u_max; },
          "surge force limit |F_u| <= F_u_max [N], or None (unlimited)")
      .def_property_readonly(
          "F_r_max", [](const Controller& c) { return c.limits().F_r_max; },
          "yaw torque limit |F_r| <= F_r_max [N m], or None (unlimited)")
      .def("__repr__", &Controller::repr);

  py::class_<InverseDynamicsController, Controller, std::shared_ptr<InverseDynamicsController>>
      look_ahead(
          m, "InverseDynamicsController",
          R"doc(Exact inverse dynamics of a look-ahead point (the default controller, docs/theory.md#controllers).

InverseDynamicsController(params, kp, kd, lookahead=1.0, F_u_max=None, F_r_max=None)

The point p = (x, y) + L (cos psi, sin psi) follows its reference with
e'' + kd e' + kp e = 0 (no model mismatch, disturbance or saturation); the heading
converges through the internal dynamics. params: VehicleParams with m11 < m22.
kp [1/s^2] and kd [1/s]: a number or per-axis (x, y) values, all > 0.
lookahead L [m] > 0. F_u_max [N], F_r_max [N m]: actuator limits > 0, None = unlimited.)doc");
  look_ahead
      .def(py::init(&make_look_ahead), "params"_a, "kp"_a, "kd"_a, "lookahead"_a = 1.0,
           "F_u_max"_a = py::none(), "F_r_max"_a = py::none())
      .def_property_readonly(
          "kp", [](const InverseDynamicsController& c) { return vector_tuple(c.kp()); },
          "position gains (x, y) [1/s^2]")
      .def_property_readonly(
          "kd", [](const InverseDynamicsController& c) { return vector_tuple(c.kd()); },
          "velocity gains (x, y) [1/s]")
      .def_property_readonly("lookahead", &InverseDynamicsController::lookahead,
                             "look-ahead distance L [m]")
      .def(py::pickle(&look_ahead_state, [](const py::tuple& state) {
        const StateTuple t(state, 6, "InverseDynamicsController");
        return make_look_ahead(t.as<VehicleParams>(0, "params"), t[1], t[2],
                               t.number(3, "lookahead"), t.optional_number(4, "F_u_max"),
                               t.optional_number(5, "F_r_max"));
      }));
  value_semantics<InverseDynamicsController>(look_ahead, &look_ahead_state);

  py::class_<PaperInverseDynamicsController, Controller,
             std::shared_ptr<PaperInverseDynamicsController>>
      paper(
          m, "PaperInverseDynamicsController",
          R"doc(The paper's 3-DOF inverse-dynamics law as printed (eq. 28-31; docs/theory.md#controllers).

PaperInverseDynamicsController(params, kp, kd, F_u_max=None, F_r_max=None)

q'' = q_R'' + kd (q_R' - q') + kp (q_R - q) on q = (x, y, psi) (heading error wrapped),
nu'_cmd = J(psi)^T (q''_cmd - J'(psi) nu), keeping the surge and yaw rows (sway is
unactuated). Kept for reproduction: in the paper scenario its position error does not
converge. params: VehicleParams with m11 < m22. kp [1/s^2], kd [1/s]: a number or
per-axis (x, y, psi) values, all > 0. F_u_max [N], F_r_max [N m]: limits > 0 or None.)doc");
  paper
      .def(py::init(&make_paper), "params"_a, "kp"_a, "kd"_a, "F_u_max"_a = py::none(),
           "F_r_max"_a = py::none())
      .def_property_readonly(
          "kp", [](const PaperInverseDynamicsController& c) { return vector_tuple(c.kp()); },
          "gains (x, y, psi) [1/s^2]")
      .def_property_readonly(
          "kd", [](const PaperInverseDynamicsController& c) { return vector_tuple(c.kd()); },
          "gains (x, y, psi) [1/s]")
      .def(py::pickle(&paper_state, [](const py::tuple& state) {
        const StateTuple t(state, 5, "PaperInverseDynamicsController");
        return make_paper(t.as<VehicleParams>(0, "params"), t[1], t[2],
                          t.optional_number(3, "F_u_max"), t.optional_number(4, "F_r_max"));
      }));
  value_semantics<PaperInverseDynamicsController>(paper, &paper_state);

  m.def("wrap_angle", &wrap_angle, "angle"_a, "The angle [rad] wrapped to (-pi, pi].");
  m.def(
      "tracking_errors",
      [](const py::object& state, const ReferencePoint& ref) {
        return to_numpy(State(tracking_errors(state_arg(state), ref)));
      },
      "state"_a, "ref_point"_a,
      "Tracking errors (x_e, y_e, psi_e, u_e, v_e, r_e) = state - reference (paper eq. 25), "
      "psi_e wrapped to (-pi, pi]; shape (6,).");
}

}  // namespace auvtrack::python
