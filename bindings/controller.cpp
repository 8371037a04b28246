/// @file controller.cpp
/// Python side of controller.hpp and los.hpp: the two inverse-dynamics tracking controllers,
/// the line-of-sight controller, and the internal-state interface (the adaptive controller
/// is in adaptive.cpp).
#include "common.hpp"

namespace auvtrack::python {

ActuatorLimits limits_arg(std::optional<double> F_u_max, std::optional<double> F_r_max) {
  ActuatorLimits l{F_u_max, F_r_max};
  l.validate();
  return l;
}

namespace {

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

/// A controller's internal states from Python: exactly state_size() finite numbers.
std::vector<double> controller_state_arg(const Controller& c, py::handle obj) {
  const Eigen::VectorXd v =
      to_vector(obj, "controller_state", c.state_size(), "(one per name in state_names)");
  return std::vector<double>(v.data(), v.data() + v.size());
}

/// Forces of any controller: stateless ones from (state, ref), stateful ones need the
/// controller state too (the time is the reference point's).
Forces forces_of(const Controller& c, const py::object& state, const ReferencePoint& ref,
                 const py::object& controller_state, bool limited) {
  const State s = state_arg(state);
  if (controller_state.is_none() && c.state_size() > 0)
    throw InvalidArgument("controller_state",
                          "is required: this controller has internal states (state_names)");
  const std::vector<double> xc = controller_state.is_none()
                                     ? std::vector<double>{}
                                     : controller_state_arg(c, controller_state);
  const double* x = xc.empty() ? nullptr : xc.data();
  return limited ? c.forces(ref.t, s, ref, x) : c.unlimited_forces(ref.t, s, ref, x);
}

std::shared_ptr<LOSController> make_los(const VehicleParams& params,
                                        const std::shared_ptr<Path>& path, const std::string& mode,
                                        double lookahead_distance, std::optional<double> U_d,
                                        const LOSGains& gains, std::optional<double> F_u_max,
                                        std::optional<double> F_r_max) {
  return std::make_shared<LOSController>(params, as_path(path), parse_los_mode(mode),
                                         lookahead_distance, U_d, gains,
                                         limits_arg(F_u_max, F_r_max));
}

py::tuple los_gains_tuple(const LOSGains& g) {
  return py::make_tuple(g.omega_f, g.kp_psi, g.kd_psi, g.ki_psi, g.k_u, g.ki_u, g.sigma, g.gamma_a,
                        g.k_tau);
}

py::tuple los_state(const LOSController& c) {
  return py::make_tuple(c.params(), std::const_pointer_cast<Path>(c.path()), to_string(c.mode()),
                        c.lookahead_distance(), c.U_d(), los_gains_tuple(c.gains()),
                        c.limits().F_u_max, c.limits().F_r_max);
}

/// The gain members in constructor order (names for Python keywords and messages).
constexpr std::pair<const char*, double LOSGains::*> kLOSGains[] = {
    {"omega_f", &LOSGains::omega_f}, {"kp_psi", &LOSGains::kp_psi},   {"kd_psi", &LOSGains::kd_psi},
    {"ki_psi", &LOSGains::ki_psi},   {"k_u", &LOSGains::k_u},         {"ki_u", &LOSGains::ki_u},
    {"sigma", &LOSGains::sigma},     {"gamma_a", &LOSGains::gamma_a}, {"k_tau", &LOSGains::k_tau}};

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
          [](const Controller& c, const py::object& state, const ReferencePoint& ref,
             const py::object& controller_state) {
            return forces_tuple(forces_of(c, state, ref, controller_state, true));
          },
          "state"_a, "ref_point"_a, "controller_state"_a = py::none(),
          "(F_u [N], F_r [N m]) for the measured state (x, y, psi, u, v, r) and a "
          "ReferencePoint (e.g. ReferenceGenerator.at(t)), after the actuator limits. "
          "controller_state: the internal states (state_names), required when state_size > 0; "
          "the time is ref_point.t.")
      .def(
          "unlimited_forces",
          [](const Controller& c, const py::object& state, const ReferencePoint& ref,
             const py::object& controller_state) {
            return forces_tuple(forces_of(c, state, ref, controller_state, false));
          },
          "state"_a, "ref_point"_a, "controller_state"_a = py::none(),
          "The forces before the actuator limits.")
      .def_property_readonly("state_size", &Controller::state_size,
                             "number of internal states (0: stateless)")
      .def_property_readonly(
          "state_names",
          [](const Controller& c) {
            const auto names = c.state_names();
            py::tuple t(names.size());
            for (std::size_t i = 0; i < names.size(); ++i) t[i] = names[i];
            return t;
          },
          "names of the internal states, in order (a tuple; empty when stateless)")
      .def(
          "initial_state",
          [](const Controller& c, const py::object& state, const ReferencePoint& ref) {
            std::vector<double> xc(static_cast<std::size_t>(c.state_size()));
            if (!xc.empty()) c.initial_state(ref.t, state_arg(state), ref, xc.data());
            return to_numpy(xc);
          },
          "state"_a, "ref_point"_a,
          "The internal states at the start time ref_point.t for the measured state, "
          "shape (state_size,).")
      .def(
          "state_derivatives",
          [](const Controller& c, const py::object& state, const ReferencePoint& ref,
             const py::object& controller_state) {
            const State s = state_arg(state);
            const std::vector<double> xc = controller_state_arg(c, controller_state);
            std::vector<double> out(xc.size());
            if (!xc.empty()) c.state_derivatives(ref.t, s, ref, xc.data(), out.data());
            return to_numpy(out);
          },
          "state"_a, "ref_point"_a, "controller_state"_a,
          "d/dt of the internal states at time ref_point.t, shape (state_size,).")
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

  py::class_<LOSController, Controller, std::shared_ptr<LOSController>> los(
      m, "LOSController",
      R"doc(Line-of-sight path following: LOS, integral LOS or adaptive LOS guidance with a heading autopilot and a surge-speed controller (docs/guidance.md#line-of-sight-guidance).

LOSController(params, path, mode="los", lookahead_distance=5.0, U_d=None, *,
              omega_f=0.5, kp_psi=1.92, kd_psi=2.4, ki_psi=0.512, k_u=0.4, ki_u=0.04,
              sigma=0.05, gamma_a=0.005, k_tau=0.5, F_u_max=None, F_r_max=None)

params: the controller's VehicleParams (m11 < m22). path: a Path with closest_point
(Circle, FigureEight, StraightLine, WaypointPath), normally the path given to simulate().
mode: "los" (psi_d = pi_p - atan(y_e / Delta)), "ilos" (integral state y_int, gain
sigma [m/s]) or "alos" (crab-angle estimate beta_hat, gain gamma_a [rad/(m s)]); y_e is
the cross-track error, positive to the left of the path. lookahead_distance Delta [m] > 0.
U_d [m/s] > 0: desired surge speed through the water the controller knows (None: the
path speed at the closest point). omega_f [rad/s]: third-order reference filter;
kp_psi [1/s^2], kd_psi [1/s], ki_psi [1/s^3]: heading PID; k_u [1/s], ki_u [1/s^2]:
surge PI; k_tau [1/s]: closest-point correction. Internal states (state_names):
tau [s] (path time of the closest point), psi_f, r_f, r_f_dot, z_psi, z_u, and y_int or
beta_hat. F_u_max [N], F_r_max [N m]: actuator limits > 0 or None (anti-windup of the
integrals while saturated).)doc");
  los.def(py::init([](const VehicleParams& params, const std::shared_ptr<Path>& path,
                      const std::string& mode, double lookahead_distance, std::optional<double> U_d,
                      double omega_f, double kp_psi, double kd_psi, double ki_psi, double k_u,
                      double ki_u, double sigma, double gamma_a, double k_tau,
                      std::optional<double> F_u_max, std::optional<double> F_r_max) {
            return make_los(
                params, path, mode, lookahead_distance, U_d,
                LOSGains{omega_f, kp_psi, kd_psi, ki_psi, k_u, ki_u, sigma, gamma_a, k_tau},
                F_u_max, F_r_max);
          }),
          "params"_a, "path"_a, "mode"_a = "los", "lookahead_distance"_a = 5.0,
          "U_d"_a = py::none(), py::kw_only(), "omega_f"_a = LOSGains{}.omega_f,
          "kp_psi"_a = LOSGains{}.kp_psi, "kd_psi"_a = LOSGains{}.kd_psi,
          "ki_psi"_a = LOSGains{}.ki_psi, "k_u"_a = LOSGains{}.k_u, "ki_u"_a = LOSGains{}.ki_u,
          "sigma"_a = LOSGains{}.sigma, "gamma_a"_a = LOSGains{}.gamma_a,
          "k_tau"_a = LOSGains{}.k_tau, "F_u_max"_a = py::none(), "F_r_max"_a = py::none())
      .def_property_readonly(
          "path", [](const LOSController& c) { return std::const_pointer_cast<Path>(c.path()); },
          "the Path followed")
      .def_property_readonly(
          "mode", [](const LOSController& c) { return to_string(c.mode()); },
          "\"los\", \"ilos\" or \"alos\"")
      .def_property_readonly("lookahead_distance", &LOSController::lookahead_distance,
                             "look-ahead distance Delta [m]")
      .def_property_readonly(
          "U_d", [](const LOSController& c) { return c.U_d(); },
          "desired surge speed [m/s], or None (the path speed)")
      .def_property_readonly(
          "gains",
          [](const LOSController& c) {
            py::dict d;
            for (const auto& [name, member] : kLOSGains) d[name] = c.gains().*member;
            return d;
          },
          "the gains as a dict (omega_f, kp_psi, kd_psi, ki_psi, k_u, ki_u, sigma, gamma_a, "
          "k_tau)")
      .def(py::pickle(&los_state, [](const py::tuple& state) {
        const StateTuple t(state, 8, "LOSController");
        const py::tuple g = py::reinterpret_borrow<py::object>(t[5]).cast<py::tuple>();
        if (g.size() != std::size(kLOSGains))
          throw py::type_error("LOSController.__setstate__: gains must be a tuple of 9 items");
        LOSGains gains;
        for (std::size_t i = 0; i < std::size(kLOSGains); ++i)
          gains.*(kLOSGains[i].second) = g[i].cast<double>();
        return make_los(t.as<VehicleParams>(0, "params"), t.as<std::shared_ptr<Path>>(1, "path"),
                        t.text(2, "mode"), t.number(3, "lookahead_distance"),
                        t.optional_number(4, "U_d"), gains, t.optional_number(6, "F_u_max"),
                        t.optional_number(7, "F_r_max"));
      }));
  value_semantics<LOSController>(los, &los_state);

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
