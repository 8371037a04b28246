/// @file vehicle.cpp
/// Python side of vehicle.hpp: VehicleParams, Vehicle, and the disturbance arguments.
#include "common.hpp"

#include <cmath>

namespace auvtrack::python {
namespace {

struct ParamField {
  const char* name;
  double VehicleParams::* member;
  const char* doc;
};

// The nine model coefficients, in constructor and pickle order.
const ParamField kParamFields[] = {
    {"m11", &VehicleParams::m11, "surge mass m11 = m - X_udot [kg], > 0"},
    {"m22", &VehicleParams::m22, "sway mass m22 = m - Y_vdot [kg], > 0"},
    {"m33", &VehicleParams::m33, "yaw inertia m33 = Iz - N_rdot [kg m^2], > 0"},
    {"Xu", &VehicleParams::Xu, "linear surge drag Xu [kg/s], >= 0"},
    {"Xuu", &VehicleParams::Xuu, "quadratic surge drag X_u|u| [kg/m], >= 0"},
    {"Yv", &VehicleParams::Yv, "linear sway drag Yv [kg/s], >= 0"},
    {"Yvv", &VehicleParams::Yvv, "quadratic sway drag Y_v|v| [kg/m], >= 0"},
    {"Nr", &VehicleParams::Nr, "linear yaw drag Nr [kg m^2/s], >= 0"},
    {"Nrr", &VehicleParams::Nrr, "quadratic yaw drag N_r|r| [kg m^2], >= 0"},
};

py::tuple params_tuple(const VehicleParams& p) {
  py::tuple t(std::size(kParamFields));
  for (std::size_t i = 0; i < std::size(kParamFields); ++i) t[i] = p.*(kParamFields[i].member);
  return t;
}

VehicleParams params_from_tuple(const py::tuple& state) {
  const StateTuple t(state, std::size(kParamFields), "VehicleParams");
  VehicleParams p;
  for (std::size_t i = 0; i < std::size(kParamFields); ++i)
    p.*(kParamFields[i].member) = t.number(i, kParamFields[i].name);
  p.validate();
  return p;
}

State state_arg(py::handle obj, const char* name) {
  return to_fixed<6>(obj, name, "(x, y, psi, u, v, r)");
}

/// Per-grid-point input: a scalar (held) or one value per time point.
std::vector<double> input_arg(py::handle obj, const char* name, std::size_t n) {
  auto a = as_float_array(obj, name);
  if (a.ndim() == 0) return std::vector<double>(n, *a.data());
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n)
    throw InvalidArgument(name, "must be a number or one value per time point (" +
                                    std::to_string(n) + "), got shape " + shape_string(a));
  return std::vector<double>(a.data(), a.data() + n);
}

const char* kParamsDoc =
    R"doc(Mass and drag coefficients of the 3-DOF model (docs/theory.md#vehicle-model).

VehicleParams(*, m11=215, m22=265, m33=80, Xu=70, Xuu=100, Yv=100, Yvv=200, Nr=50, Nrr=100)

All keyword-only; the defaults are the paper's Table 1 (corrected):
    m11, m22 [kg] and m33 [kg m^2]: masses, finite and > 0;
    Xu, Yv [kg/s]; Xuu, Yvv [kg/m]; Nr [kg m^2/s]; Nrr [kg m^2]: drags, finite and >= 0.
Any positive masses make a valid plant (m11 == m22 too); the reference generator and
the controllers additionally need m11 < m22. Immutable; use replace() for a variant.
Invalid values raise ValueError naming the parameter.)doc";

/// auvtrack.Disturbance: a body-frame part (None, held, or a callable of t) plus an optional
/// InertialForce, as the Python objects it was built from and the core's value.
struct PyDisturbance {
  py::object body;      ///< None, a tuple of 3 floats, or the callable
  py::object inertial;  ///< None or an InertialForce
  Disturbance value;
};

py::object body_part(const Disturbance& d, py::object body) {
  if (body.is_none() || PyCallable_Check(body.ptr())) return body;
  return py::make_tuple(d.constant()[0], d.constant()[1], d.constant()[2]);
}

PyDisturbance make_disturbance(const py::object& body, const py::object& inertial) {
  if (!inertial.is_none() && !py::isinstance<InertialForce>(inertial))
    throw InvalidArgument("inertial", "must be None or an InertialForce(X, Y), got " +
                                          py::repr(inertial).cast<std::string>());
  if (py::isinstance<InertialForce>(body) || py::isinstance<PyDisturbance>(body))
    throw InvalidArgument("body",
                          "must be None, (X_ext, Y_ext, N_ext) or a callable of t (an "
                          "InertialForce goes in inertial=)");
  Disturbance d;
  if (PyCallable_Check(body.ptr()))
    d = Disturbance(disturbance_function(body, "disturbance.body"));
  else if (!body.is_none())
    d = Disturbance(to_fixed<3>(body, "body", "(X_ext, Y_ext, N_ext) or a callable of t"));
  if (!inertial.is_none()) d = d.with_inertial(inertial.cast<InertialForce>());
  return PyDisturbance{body_part(d, body), inertial, d};
}

py::tuple disturbance_state(const PyDisturbance& d) { return py::make_tuple(d.body, d.inertial); }

const char* kDisturbanceDoc =
    R"doc(A disturbance with a body-frame part and an inertial-frame force (docs/theory.md#disturbances).

Disturbance(body=None, inertial=None)

body: None, (X_ext [N], Y_ext [N], N_ext [N m]) held constant, or a callable of t [s]
returning those three (called with the GIL held). inertial: None or an
InertialForce(X, Y). The plant feels their sum,
(X_ext, Y_ext, N_ext)(t, psi) = body(t) + R(psi)^T (X, Y, 0). Accepted wherever a
disturbance is (simulate, Stepper and Stepper.set_disturbance, Scenario,
Vehicle.simulate) beside the single forms. Immutable, compared by value (a callable by
identity), picklable when its callable is.)doc";

}  // namespace

DisturbanceFunction disturbance_function(const py::object& obj, const std::string& name) {
  if (obj.is_none()) return nullptr;
  if (PyCallable_Check(obj.ptr())) {
    auto fn = std::make_shared<PyCallable>(obj, name);
    return [fn](double t) -> Vector3 {
      py::gil_scoped_acquire gil;
      py::object value = fn->object()(t);
      const std::string what =
          fn->what() + "(t) at t = " + py::repr(py::float_(t)).cast<std::string>();
      return to_fixed<3>(value, what, "(X_ext, Y_ext, N_ext)");
    };
  }
  const Vector3 d = to_fixed<3>(obj, name, "(X_ext, Y_ext, N_ext) or a callable of t");
  return [d](double) { return d; };
}

Disturbance to_disturbance(const py::object& obj, const std::string& name) {
  if (obj.is_none()) return Disturbance();
  if (py::isinstance<InertialForce>(obj)) return Disturbance(obj.cast<InertialForce>());
  if (py::isinstance<PyDisturbance>(obj)) return obj.cast<const PyDisturbance&>().value;
  if (PyCallable_Check(obj.ptr())) return Disturbance(disturbance_function(obj, name));
  return Disturbance(to_fixed<3>(
      obj, name, "(X_ext, Y_ext, N_ext), a callable of t, an InertialForce or a Disturbance"));
}

void bind_vehicle(py::module_& m) {
  using namespace py::literals;
  // The keyword defaults: the paper's vehicle (scenario.hpp).
  const VehicleParams& kTable1 = paper_scenario().params;
  const RigidBodyParams& kRigidBody = paper_scenario().rigid_body;

  py::class_<PyDisturbance> disturbance_class(m, "Disturbance", kDisturbanceDoc);
  disturbance_class
      .def(py::init(&make_disturbance), "body"_a = py::none(), "inertial"_a = py::none())
      .def_readonly("body", &PyDisturbance::body,
                    "the body-frame part: None, (X_ext, Y_ext, N_ext) [N, N, N m] or the "
                    "callable of t")
      .def_readonly("inertial", &PyDisturbance::inertial, "the InertialForce, or None")
      .def(
          "at",
          [](const PyDisturbance& d, double t, double psi) { return to_numpy(d.value.at(t, psi)); },
          "t"_a, "psi"_a,
          "The body-frame (X_ext [N], Y_ext [N], N_ext [N m]) at time t [s] and heading psi "
          "[rad], shape (3,).")
      .def("__repr__",
           [](const PyDisturbance& d) {
             return "Disturbance(body=" + py::repr(d.body).cast<std::string>() +
                    ", inertial=" + py::repr(d.inertial).cast<std::string>() + ")";
           })
      .def(py::pickle(&disturbance_state, [](const py::tuple& state) {
        const StateTuple t(state, 2, "Disturbance");
        return make_disturbance(py::reinterpret_borrow<py::object>(t[0]),
                                py::reinterpret_borrow<py::object>(t[1]));
      }));
  value_semantics<PyDisturbance>(disturbance_class, &disturbance_state);

  py::class_<VehicleParams> params(m, "VehicleParams", kParamsDoc);
  params.def(py::init([](double m11, double m22, double m33, double Xu, double Xuu, double Yv,
                         double Yvv, double Nr, double Nrr) {
               VehicleParams p;
               p.m11 = m11, p.m22 = m22, p.m33 = m33, p.Xu = Xu, p.Xuu = Xuu, p.Yv = Yv;
               p.Yvv = Yvv, p.Nr = Nr, p.Nrr = Nrr;
               p.validate();
               return p;
             }),
             py::kw_only(), "m11"_a = kTable1.m11, "m22"_a = kTable1.m22, "m33"_a = kTable1.m33,
             "Xu"_a = kTable1.Xu, "Xuu"_a = kTable1.Xuu, "Yv"_a = kTable1.Yv, "Yvv"_a = kTable1.Yvv,
             "Nr"_a = kTable1.Nr, "Nrr"_a = kTable1.Nrr);
  for (const ParamField& f : kParamFields) {
    auto member = f.member;
    params.def_property_readonly(
        f.name, [member](const VehicleParams& p) { return p.*member; }, f.doc);
  }
  params
      .def_static("paper", &VehicleParams::paper,
                  "The paper's Table 1 (corrected names and units, docs/theory.md#vehicle-model): "
                  "m11 = 215 "
                  "kg, m22 = 265 kg, m33 = 80 kg m^2, Xu = 70 kg/s, Xuu = 100 kg/m, Yv = 100 "
                  "kg/s, Yvv = 200 kg/m, Nr = 50 kg m^2/s, Nrr = 100 kg m^2.")
      .def_static(
          "from_rigid_body",
          [](double m_, double Iz, double X_udot, double Y_vdot, double N_rdot, double Xu,
             double Xuu, double Yv, double Yvv, double Nr, double Nrr) {
            return VehicleParams::from_rigid_body(m_, Iz, X_udot, Y_vdot, N_rdot, Xu, Xuu, Yv, Yvv,
                                                  Nr, Nrr);
          },
          py::kw_only(), "m"_a = kRigidBody.m, "Iz"_a = kRigidBody.Iz,
          "X_udot"_a = kRigidBody.X_udot, "Y_vdot"_a = kRigidBody.Y_vdot,
          "N_rdot"_a = kRigidBody.N_rdot, "Xu"_a = kTable1.Xu, "Xuu"_a = kTable1.Xuu,
          "Yv"_a = kTable1.Yv, "Yvv"_a = kTable1.Yvv, "Nr"_a = kTable1.Nr, "Nrr"_a = kTable1.Nrr,
          "Parameters from rigid-body mass m [kg], inertia Iz [kg m^2] and added-mass "
          "derivatives X_udot, Y_vdot [kg], N_rdot [kg m^2] (usually negative): m11 = m - "
          "X_udot, m22 = m - Y_vdot, m33 = Iz - N_rdot; drags as in VehicleParams. Defaults: "
          "the paper's Table 1 (m = 185, Iz = 50, X_udot = -30, Y_vdot = -80, N_rdot = -30).")
      .def(
          "replace",
          [](const VehicleParams& p, const py::kwargs& changes) {
            VehicleParams q = p;
            for (auto item : changes) {
              const auto key = item.first.cast<std::string>();
              bool found = false;
              for (const ParamField& f : kParamFields)
                if (key == f.name) {
                  q.*(f.member) = to_number(item.second, f.name);
                  found = true;
                }
              if (!found)
                throw InvalidArgument(key,
                                      "is not a VehicleParams field (m11, m22, m33, Xu, "
                                      "Xuu, Yv, Yvv, Nr, Nrr)");
            }
            q.validate();
            return q;
          },
          "A copy with some coefficients changed, e.g. p.replace(m22=1.1 * p.m22).")
      .def(
          "to_dict",
          [](const VehicleParams& p) {
            py::dict d;
            for (const ParamField& f : kParamFields) d[f.name] = p.*(f.member);
            return d;
          },
          "The nine coefficients as a dict {name: value}.")
      .def("__repr__", &VehicleParams::repr)
      .def(py::pickle([](const VehicleParams& p) { return params_tuple(p); },
                      [](const py::tuple& t) { return params_from_tuple(t); }));
  value_semantics<VehicleParams>(params, &params_tuple);

  py::class_<Vehicle>(m, "Vehicle",
                      R"doc(The planar 3-DOF underactuated AUV (docs/theory.md#vehicle-model).

Vehicle(params)

State (x, y, psi, u, v, r): inertial position [m], heading [rad] (counter-clockwise from
the x axis), surge and sway velocity [m/s], yaw rate [rad/s]. Inputs: surge force
F_u [N], yaw torque F_r [N m]; optional body-frame disturbance (X_ext [N], Y_ext [N],
N_ext [N m]). Immutable.)doc")
      .def(py::init<const VehicleParams&>(), "params"_a)
      .def_property_readonly("params", &Vehicle::params, "The VehicleParams.")
      .def(
          "derivatives",
          [](const Vehicle& v, const py::object& state, double F_u, double F_r,
             const py::object& disturbance) {
            const State s = state_arg(state, "state");
            const Vector3 d = to_fixed<3>(disturbance, "disturbance", "(X_ext, Y_ext, N_ext)");
            return to_numpy(State(v.derivatives(s, Forces{F_u, F_r}, d)));
          },
          "state"_a, "F_u"_a, "F_r"_a, "disturbance"_a = py::make_tuple(0.0, 0.0, 0.0),
          "ds/dt (shape (6,)) at state (x, y, psi, u, v, r) with surge force F_u [N], yaw "
          "torque F_r [N m] and disturbance (X_ext [N], Y_ext [N], N_ext [N m]).")
      .def(
          "inverse_dynamics",
          [](const Vehicle& v, double u, double vv, double r, double u_dot, double r_dot) {
            const Forces f = v.inverse_dynamics(u, vv, r, u_dot, r_dot);
            return py::make_tuple(f.F_u, f.F_r);
          },
          "u"_a, "v"_a, "r"_a, "u_dot"_a, "r_dot"_a,
          "(F_u [N], F_r [N m]) that give accelerations u_dot [m/s^2], r_dot [rad/s^2] at "
          "velocities u, v [m/s], r [rad/s] (the actuated rows of the model).")
      .def(
          "simulate",
          [](const Vehicle& v, const py::object& initial_state, const py::object& t,
             const py::object& F_u, const py::object& F_r, const py::object& disturbance,
             double rtol, double atol, const py::object& current) {
            const State s0 = state_arg(initial_state, "initial_state");
            auto ta = as_float_array(t, "t");
            if (ta.ndim() != 1)
              throw InvalidArgument("t", "must be a 1-D time grid, got shape " + shape_string(ta));
            const std::vector<double> grid(ta.data(), ta.data() + ta.shape(0));
            const auto fu = input_arg(F_u, "F_u", grid.size());
            const auto fr = input_arg(F_r, "F_r", grid.size());
            const Disturbance dist = to_disturbance(disturbance, "disturbance");
            const CurrentPtr water = to_current(current, "current");
            Trajectory traj;
            {
              py::gil_scoped_release release;
              SolverOptions options;
              options.rtol = rtol;
              options.atol = atol;
              traj = simulate_open_loop(v.params(), s0, grid, fu, fr, dist, options, water);
            }
            const auto n = static_cast<py::ssize_t>(traj.states.size());
            py::array_t<double> states({n, py::ssize_t{6}});
            auto w = states.mutable_unchecked<2>();
            for (py::ssize_t i = 0; i < n; ++i)
              for (py::ssize_t j = 0; j < 6; ++j) w(i, j) = traj.states[i][j];
            py::dict stats;
            stats["steps"] = traj.steps;
            stats["rhs_evaluations"] = traj.rhs_evaluations;
            return result_class("Trajectory")(to_numpy(traj.t), states, stats);
          },
          "initial_state"_a, "t"_a, "F_u"_a, "F_r"_a, "disturbance"_a = py::none(), py::kw_only(),
          "rtol"_a = 1e-8, "atol"_a = 1e-10, "current"_a = py::none(),
          R"doc(Open-loop simulation from initial_state (x, y, psi, u, v, r) on the grid t [s].

F_u [N] and F_r [N m] are numbers (held) or one value per grid point (piecewise linear
in between; CVODE is stopped at every grid point). disturbance: None, (X_ext, Y_ext,
N_ext) [N, N, N m] held, a callable of t returning those three, an InertialForce(X, Y)
(fixed in the inertial frame) or a Disturbance(body, inertial) (their sum;
docs/theory.md#disturbances). current: None (still
water), a Current or a callable t -> (V_cx, V_cy) [m/s] felt by the vehicle
(docs/theory.md#ocean-current); initial_state and the returned states are then over
ground. Returns an
auvtrack.Trajectory (t, x, y, psi, u, v, r, state of shape (N, 6), stats). The GIL
is released while CVODE runs.)doc")
      .def(
          "__eq__", [](const Vehicle& a, const Vehicle& b) { return a.params() == b.params(); },
          py::is_operator())
      .def("__repr__", [](const Vehicle& v) { return "Vehicle(" + v.params().repr() + ")"; })
      .def(py::pickle([](const Vehicle& v) { return py::make_tuple(v.params()); },
                      [](const py::tuple& t) {
                        return Vehicle(StateTuple(t, 1, "Vehicle").as<VehicleParams>(0, "params"));
                      }));
}

}  // namespace auvtrack::python
