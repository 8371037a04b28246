/// @file adaptive.cpp
/// Python side of adaptive.hpp: AdaptiveInverseDynamicsController.
#include "common.hpp"

namespace auvtrack::python {
namespace {

using Adaptive = AdaptiveInverseDynamicsController;
using Theta = Adaptive::Theta;

const std::string& entries_text() {
  static const std::string text = [] {
    std::string s = "(one per theta entry: ";
    const auto& names = Adaptive::theta_names();
    for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
    return s + ")";
  }();
  return text;
}

Theta theta_arg(py::handle obj, const std::string& name) {
  return to_fixed<Adaptive::kThetaSize>(obj, name, entries_text().c_str());
}

/// bounds: None or (lower, upper), each one value per theta entry.
std::optional<Adaptive::Bounds> bounds_arg(const py::object& obj) {
  if (obj.is_none()) return std::nullopt;
  const auto a = as_float_array(obj, "bounds");
  if (a.ndim() != 2 || a.shape(0) != 2 || a.shape(1) != Adaptive::kThetaSize)
    throw InvalidArgument("bounds", "must be (lower, upper) with " +
                                        std::to_string(Adaptive::kThetaSize) + " values each " +
                                        entries_text() + ", got shape " + shape_string(a));
  Adaptive::Bounds b;
  for (int i = 0; i < Adaptive::kThetaSize; ++i) {
    b.lower[i] = a.at(0, i);
    b.upper[i] = a.at(1, i);
  }
  return b;
}

std::optional<Theta> gamma_arg(const py::object& obj) {
  if (obj.is_none()) return std::nullopt;
  return theta_arg(obj, "gamma");
}

py::array_t<double> matrix_array(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) a.mutable_at(i, j) = m(i, j);
  return a;
}

py::array_t<double> bounds_array(const Adaptive::Bounds& b) {
  Eigen::Matrix<double, 2, Adaptive::kThetaSize> m;
  m.row(0) = b.lower.transpose();
  m.row(1) = b.upper.transpose();
  return matrix_array(m);
}

std::shared_ptr<Adaptive> make_adaptive(const VehicleParams& params, py::handle kp, py::handle kd,
                                        double lookahead, const py::object& gamma,
                                        const py::object& bounds, std::optional<double> F_u_max,
                                        std::optional<double> F_r_max) {
  return std::make_shared<Adaptive>(params, gains_arg<2>(kp, "kp", "(x, y)"),
                                    gains_arg<2>(kd, "kd", "(x, y)"), lookahead, gamma_arg(gamma),
                                    bounds_arg(bounds), limits_arg(F_u_max, F_r_max));
}

py::tuple adaptive_state(const Adaptive& c) {
  return py::make_tuple(
      c.params(), vector_tuple(c.kp()), vector_tuple(c.kd()), c.lookahead(),
      vector_tuple(c.gamma()),
      py::make_tuple(vector_tuple(c.bounds().lower), vector_tuple(c.bounds().upper)),
      c.limits().F_u_max, c.limits().F_r_max);
}

py::tuple names_tuple() {
  const auto& names = Adaptive::theta_names();
  py::tuple t(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) t[i] = names[i];
  return t;
}

const char* kAdaptiveDoc =
    R"doc(Adaptive inverse dynamics on the look-ahead point: Slotine-Li certainty equivalence with gradient adaptation and projection onto box bounds (docs/theory.md#adaptive-inverse-dynamics).

AdaptiveInverseDynamicsController(params, kp, kd, lookahead=1.0, gamma=None, bounds=None,
                                  F_u_max=None, F_r_max=None)

With e_L = p - p_R the look-ahead-point error, s = e_L' + Lambda e_L and Y the
regressor linear in the 15 parameters theta (theta_names):
    (F_u, F_r) = Y theta_hat - R(psi)^T K_s s,   theta_hat' = Proj(-Gamma Y^T R^T s).
The estimates theta_hat are the controller's internal states (state_names ==
theta_names), starting at theta_of(params) (the nominal parameters, no force bias);
simulate() reports them as result.theta_hat.
params: the nominal VehicleParams (m11 < m22; they build the reference).
kp [1/s^2], kd [1/s]: a number or per-axis (x, y) values > 0; per axis
lambda = kd/2 - sqrt(max(kd^2/4 - kp, 0)), k = kd - lambda, K_s = Kh M_p0 Kh with
Kh = diag(sqrt(k)) and M_p0 the nominal point mass matrix.
lookahead L [m] > 0. gamma: None (default_gamma(params)) or the 15 diagonal entries
of Gamma, each > 0. bounds: None (default_bounds(params)) or (lower, upper), 15 values
each, containing the nominal values, lower > 0 for the masses m11, m22, m33, k_m11 and
upper < 0 for m11_minus_m22 (m11 < m22). F_u_max [N], F_r_max [N m]: actuator limits > 0
or None.)doc";

}  // namespace

void bind_adaptive(py::module_& m) {
  using namespace py::literals;
  py::class_<Adaptive, Controller, py::smart_holder> cls(m, "AdaptiveInverseDynamicsController",
                                                         kAdaptiveDoc);
  cls.def(py::init(&make_adaptive), "params"_a, "kp"_a, "kd"_a, "lookahead"_a = 1.0,
          "gamma"_a = py::none(), "bounds"_a = py::none(), "F_u_max"_a = py::none(),
          "F_r_max"_a = py::none())
      .def_property_readonly(
          "theta_names", [](const Adaptive&) { return names_tuple(); },
          "names of the 15 parameter entries theta, in order (a tuple)")
      .def_static(
          "theta_of",
          [](const VehicleParams& p, const py::object& inertial_force) {
            return to_numpy(Adaptive::theta(
                p, to_fixed<2>(inertial_force, "inertial_force", "(X_I [N], Y_I [N])")));
          },
          "params"_a, "inertial_force"_a = py::make_tuple(0.0, 0.0),
          "theta of a model and a constant inertial force (X_I, Y_I) [N], shape (15,).")
      .def_static(
          "default_gamma",
          [](const VehicleParams& p) { return to_numpy(Adaptive::default_gamma(p)); }, "params"_a,
          "The default diagonal of Gamma for nominal params, shape (15,).")
      .def_static(
          "default_bounds",
          [](const VehicleParams& p) { return bounds_array(Adaptive::default_bounds(p)); },
          "params"_a, "The default (lower, upper) bounds for nominal params, shape (2, 15).")
      .def_static(
          "point_mass",
          [](const VehicleParams& p, double L, double psi) {
            return matrix_array(Adaptive::point_mass(p, L, psi));
          },
          "params"_a, "lookahead"_a, "psi"_a,
          "The point mass matrix M_p = R(psi) diag(m11, m33/L) R(psi)^T, shape (2, 2).")
      .def_static(
          "point_mass_rate",
          [](const VehicleParams& p, double L, double psi, double r) {
            return matrix_array(Adaptive::point_mass_rate(p, L, psi, r));
          },
          "params"_a, "lookahead"_a, "psi"_a, "r"_a,
          "M_p' = r (m11 - m33/L) R [[0, 1], [1, 0]] R^T at yaw rate r [rad/s], shape (2, 2).")
      .def(
          "regression",
          [](const Adaptive& c, const py::object& state, const ReferencePoint& ref) {
            const Adaptive::Regression g =
                c.regression(to_fixed<6>(state, "state", "(x, y, psi, u, v, r)"), ref);
            py::dict d;
            d["Y"] = matrix_array(g.Y);
            d["s"] = to_numpy(g.s);
            d["sigma"] = to_numpy(g.sigma);
            d["e_L"] = to_numpy(g.e_L);
            d["e_L_dot"] = to_numpy(g.e_L_dot);
            d["damping"] = to_numpy(g.damping);
            return d;
          },
          "state"_a, "ref_point"_a,
          "What the law computes at (state, ref_point): a dict with Y (2, 15) (the body-axes "
          "regressor, rows F_u [N] and F_r [N m]), s = e_L' + Lambda e_L [m/s] (inertial), "
          "sigma = R^T s, e_L [m], e_L_dot [m/s] and damping = R^T K_s s; the forces are "
          "Y @ theta_hat - damping.")
      .def_property_readonly(
          "kp", [](const Adaptive& c) { return vector_tuple(c.kp()); },
          "position gains (x, y) [1/s^2]")
      .def_property_readonly(
          "kd", [](const Adaptive& c) { return vector_tuple(c.kd()); },
          "velocity gains (x, y) [1/s]")
      .def_property_readonly("lookahead", &Adaptive::lookahead, "look-ahead distance L [m]")
      .def_property_readonly(
          "gamma", [](const Adaptive& c) { return to_numpy(c.gamma()); },
          "the diagonal of Gamma, shape (15,)")
      .def_property_readonly(
          "bounds", [](const Adaptive& c) { return bounds_array(c.bounds()); },
          "the (lower, upper) bounds of the estimates, shape (2, 15)")
      .def_property_readonly(
          "lambda_", [](const Adaptive& c) { return vector_tuple(c.lambda()); },
          "Lambda's diagonal (x, y) [1/s]")
      .def_property_readonly(
          "k_s", [](const Adaptive& c) { return vector_tuple(c.k_s()); },
          "the rates k (x, y) [1/s] of K_s = Kh M_p0 Kh")
      .def(py::pickle(&adaptive_state, [](const py::tuple& state) {
        const StateTuple t(state, 8, "AdaptiveInverseDynamicsController");
        return make_adaptive(t.as<VehicleParams>(0, "params"), t[1], t[2], t.number(3, "lookahead"),
                             py::reinterpret_borrow<py::object>(t[4]),
                             py::reinterpret_borrow<py::object>(t[5]),
                             t.optional_number(6, "F_u_max"), t.optional_number(7, "F_r_max"));
      }));
  value_semantics<Adaptive>(cls, &adaptive_state);
}

}  // namespace auvtrack::python
