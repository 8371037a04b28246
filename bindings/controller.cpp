/// @file controller.cpp
/// Python side of controller.hpp and los.hpp: the two inverse-dynamics tracking controllers,
/// the line-of-sight controller, and the internal-state interface (the adaptive controller
/// is in adaptive.cpp).
#include "common.hpp"

#include <algorithm>
#include <cmath>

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

// ------------------------------------------------------------------ Python controllers

/// The state names of a Python controller: a sequence (not a str) of non-empty, unique str.
std::vector<std::string> state_names_arg(const py::object& obj) {
  // A sequence: a set (or dict) would give an order that changes between processes.
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj) ||
      !py::isinstance<py::sequence>(obj))
    throw InvalidArgument("state_names",
                          "must be a sequence of str (one name per internal "
                          "state), got " +
                              py::repr(obj).cast<std::string>());
  std::vector<std::string> names;
  for (const py::handle& item : obj) {
    if (!py::isinstance<py::str>(item))
      throw InvalidArgument("state_names",
                            "every name must be a str, got " + py::repr(item).cast<std::string>());
    std::string name = item.cast<std::string>();
    if (name.empty()) throw InvalidArgument("state_names", "every name must be non-empty");
    if (std::find(names.begin(), names.end(), name) != names.end())
      throw InvalidArgument("state_names", "the names must be unique, '" + name + "' repeats");
    names.push_back(std::move(name));
  }
  return names;
}

/// The trampoline of auvtrack.Controller: a controller whose law is written in Python
/// (unlimited_forces, and initial_state / state_derivatives when it has internal states).
/// Every call takes the GIL (the simulator runs without it), hands Python copies (state as
/// an array of 6, the internal states as an array or None) and checks what Python returns;
/// an exception raised by the Python method propagates unchanged (py::error_already_set
/// passes through the integrator). smart_holder with trampoline_self_life_support keeps the
/// Python object, and so its overrides, alive while C++ holds the controller.
class PyController final : public Controller, public py::trampoline_self_life_support {
 public:
  PyController(const VehicleParams& params, const ActuatorLimits& limits,
               std::vector<std::string> names)
      : Controller(params, limits), names_(std::move(names)) {}

  int state_size() const override { return static_cast<int>(names_.size()); }
  std::vector<std::string> state_names() const override { return names_; }

  Forces unlimited_forces(const State& s, const ReferencePoint& ref) const override {
    if (!names_.empty())
      throw InvalidArgument("controller_state",
                            "is required: this controller has internal states (state_names)");
    return unlimited_forces(ref.t, s, ref, nullptr);
  }

  Forces unlimited_forces(double t, const State& s, const ReferencePoint& ref,
                          const double* xc) const override {
    if (!names_.empty() && !xc)
      throw InvalidArgument("controller_state",
                            "is required: this controller has internal states (state_names)");
    py::gil_scoped_acquire gil;
    const py::function f = override_of("unlimited_forces", true);
    // Stateless controllers are called with (state, ref_point), so that an override
    // without the controller_state parameter works too.
    const py::object out =
        names_.empty() ? f(to_numpy(s), ref) : f(to_numpy(s), ref, to_numpy(xc, state_size()));
    const std::vector<double> v =
        returned(out, "unlimited_forces", 2, "(F_u [N], F_r [N m])", t, s, ref, xc);
    return Forces{v[0], v[1]};
  }

  void initial_state(double t, const State& s, const ReferencePoint& ref,
                     double* xc) const override {
    if (names_.empty()) return;
    py::gil_scoped_acquire gil;
    const py::function f = override_of("initial_state", false);
    if (!f) {  // default: every internal state starts at zero
      std::fill(xc, xc + names_.size(), 0.0);
      return;
    }
    const std::vector<double> v = returned(f(to_numpy(s), ref), "initial_state", names_.size(),
                                           "(one per name in state_names)", t, s, ref, nullptr);
    std::copy(v.begin(), v.end(), xc);
  }

  void state_derivatives(double t, const State& s, const ReferencePoint& ref, const double* xc,
                         double* xc_dot) const override {
    if (names_.empty()) return;
    py::gil_scoped_acquire gil;
    const py::function f = override_of("state_derivatives", true);
    const std::vector<double> v =
        returned(f(to_numpy(s), ref, to_numpy(xc, state_size())), "state_derivatives",
                 names_.size(), "(one per name in state_names)", t, s, ref, xc);
    std::copy(v.begin(), v.end(), xc_dot);
  }

  /// A Python check_state(self, controller_state) (optional) refuses a restored snapshot's
  /// states by raising; without it every finite value is accepted.
  void check_state(const double* xc, const std::string&) const override {
    if (names_.empty()) return;
    py::gil_scoped_acquire gil;
    const py::function f = override_of("check_state", false);
    if (f) f(to_numpy(xc, state_size()));
  }

  /// "ClassName(VehicleParams(...), F_u_max=..., F_r_max=..., state_names=(...))";
  /// a subclass may define __repr__ instead.
  std::string repr() const override {
    py::gil_scoped_acquire gil;
    std::string out = class_name() + "(" + params().repr() + limits_.repr_arguments();
    return out + ", state_names=" + py::repr(names_tuple()).cast<std::string>() + ")";
  }

  /// Needs the GIL.
  py::tuple names_tuple() const {
    py::tuple t(names_.size());
    for (std::size_t i = 0; i < names_.size(); ++i) t[i] = names_[i];
    return t;
  }

 private:
  /// Needs the GIL: the Python class's name (the instance is alive while C++ calls it).
  std::string class_name() const {
    const py::object self =
        py::cast(static_cast<const Controller*>(this), py::return_value_policy::reference);
    return py::str(py::type::handle_of(self).attr("__name__")).cast<std::string>();
  }

  /// Needs the GIL: the Python override of `method`, or null; NotImplementedError for a
  /// missing `required` one.
  py::function override_of(const char* method, bool required) const {
    py::function f = py::get_override(static_cast<const Controller*>(this), method);
    if (!f && required) {
      const std::string name = class_name();
      const std::string signature =
          std::string(method) == "unlimited_forces"
              ? "unlimited_forces(self, state, ref_point, controller_state=None)"
              : "state_derivatives(self, state, ref_point, controller_state)";
      PyErr_SetString(PyExc_NotImplementedError,
                      (name + "." + method +
                       " is not defined: a controller written in Python "
                       "(a subclass of auvtrack.Controller) must define " +
                       signature)
                          .c_str());
      throw py::error_already_set();
    }
    return f;
  }

  /// Needs the GIL: what `method` returned as exactly n finite numbers, else
  /// InvalidArgument naming "<Class>.<method>" with the time. A non-finite result from a
  /// non-finite state (a solver's trial step) is reported as for the built-in controllers
  /// (NonFiniteValue: the solver retries with a smaller step).
  std::vector<double> returned(const py::object& out, const char* method, std::size_t n,
                               const char* entries, double t, const State& s,
                               const ReferencePoint& ref, const double* xc) const {
    const std::string name = class_name() + "." + method;
    const std::string at = " at t = " + detail::format_number(t, 10) + " s";
    const std::string expected =
        "must return " + std::to_string(n) + " finite numbers " + entries + ", got ";
    py::array_t<double, py::array::c_style | py::array::forcecast> a;
    try {
      a = as_float_array(out, name);
    } catch (const InvalidArgument&) {
      throw InvalidArgument(name, expected + py::repr(out).cast<std::string>() + at);
    }
    if (a.ndim() != 1 || a.shape(0) != static_cast<py::ssize_t>(n))
      throw InvalidArgument(name, expected + "shape " + shape_string(a) + at);
    std::vector<double> v(a.data(), a.data() + n);
    if (!std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); })) {
      if (!s.allFinite()) detail::diagnose_controller(name.c_str(), s, ref);
      if (xc) detail::require_finite("controller_state", xc, names_.size());
      throw InvalidArgument(name, expected + py::repr(py::cast(v)).cast<std::string>() + at);
    }
    return v;
  }

  std::vector<std::string> names_;
};

std::unique_ptr<PyController> make_python_controller(const VehicleParams& params,
                                                     std::optional<double> F_u_max,
                                                     std::optional<double> F_r_max,
                                                     const py::object& state_names) {
  return std::make_unique<PyController>(params, limits_arg(F_u_max, F_r_max),
                                        state_names_arg(state_names));
}

/// The pickle state of a Python controller: (params, F_u_max, F_r_max, state_names,
/// instance __dict__); the subclass is recorded by pickle itself (it must be importable).
py::tuple python_controller_state(const py::object& self) {
  const auto* c = dynamic_cast<const PyController*>(&self.cast<const Controller&>());
  if (!c)
    throw py::type_error(py::repr(self).cast<std::string>() +
                         " cannot be pickled: its class defines no pickling");
  // Attributes in __slots__ are not in __dict__: pickling without them would give an
  // object that lacks them (an AttributeError at its first use, far from the cause).
  const py::list slots = py::module_::import("copyreg").attr("_slotnames")(py::type::of(self));
  py::list set_slots;
  for (const py::handle& name : slots)
    if (py::hasattr(self, name)) set_slots.append(name);
  if (!set_slots.empty())
    throw py::type_error(py::type::of(self).attr("__name__").cast<std::string>() +
                         " cannot be pickled or copied: its attributes in __slots__ " +
                         py::repr(py::tuple(set_slots)).cast<std::string>() +
                         " are not saved; keep them in the instance __dict__ (no __slots__) "
                         "or define __reduce__");
  const py::object dict = py::getattr(self, "__dict__", py::dict());
  return py::make_tuple(c->params(), c->limits().F_u_max, c->limits().F_r_max, c->names_tuple(),
                        dict);
}

std::pair<std::unique_ptr<PyController>, py::dict> restore_python_controller(
    const py::tuple& state) {
  const StateTuple t(state, 5, "Controller");
  py::object dict = py::reinterpret_borrow<py::object>(t[4]);
  if (!py::isinstance<py::dict>(dict))
    throw py::type_error("Controller.__setstate__: the instance dict must be a dict");
  return {make_python_controller(t.as<VehicleParams>(0, "params"), t.optional_number(1, "F_u_max"),
                                 t.optional_number(2, "F_r_max"),
                                 py::reinterpret_borrow<py::object>(t[3])),
          dict.cast<py::dict>()};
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

  py::class_<Controller, PyController, py::smart_holder>(
      m, "Controller", R"doc(Base class of the tracking controllers (docs/theory.md#controllers).

A controller carries its own VehicleParams (they build its reference; the plant may
differ) and maps (measured state, ReferencePoint) to (F_u [N], F_r [N m]). At zero
error the built-in ones output the open-loop forces (F_uR, F_rR).

Controller(params, F_u_max=None, F_r_max=None, state_names=()): a controller written in
Python is a subclass that calls this and defines
    unlimited_forces(self, state, ref_point, controller_state=None) -> (F_u, F_r)
(the time is ref_point.t; a stateless controller is called with (state, ref_point)) and,
when state_names (non-empty, unique str, fixed at construction) name internal states,
    state_derivatives(self, state, ref_point, controller_state) -> d/dt of the states
    initial_state(self, state, ref_point) -> the states at the start (default: zeros)
    check_state(self, controller_state) -> None, raising ValueError for states a
        restored snapshot must not hold (optional; called by the steppers' restore).
state is an array (x, y, psi, u, v, r), controller_state an array of state_size.
forces() applies the limits F_u_max [N], F_r_max [N m] (> 0 or None). Every simulate,
Scenario, Stepper and compare accepts it (docs/python.md#controllers-written-in-python);
it pickles when its class is importable and its instance attributes pickle.
Controller itself is abstract.)doc")
      .def(py::init(
               [](const VehicleParams&, std::optional<double>, std::optional<double>,
                  const py::object&) -> std::unique_ptr<Controller> {
                 throw py::type_error(
                     "Controller is abstract: subclass it and define unlimited_forces(self, "
                     "state, ref_point, controller_state=None) (or use "
                     "auvtrack.CustomController)");
               },
               &make_python_controller),
           "params"_a, "F_u_max"_a = py::none(), "F_r_max"_a = py::none(),
           "state_names"_a = py::tuple())
      .def(py::pickle(&python_controller_state, &restore_python_controller))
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

  py::class_<InverseDynamicsController, Controller, py::smart_holder> look_ahead(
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

  py::class_<PaperInverseDynamicsController, Controller, py::smart_holder> paper(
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

  py::class_<LOSController, Controller, py::smart_holder> los(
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
