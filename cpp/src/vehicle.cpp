#include <auvtrack/errors.hpp>
#include <auvtrack/integrator.hpp>
#include <auvtrack/vehicle.hpp>

#include <cmath>
#include <sstream>

namespace auvtrack {

VehicleParams VehicleParams::paper() { return VehicleParams{}; }

VehicleParams VehicleParams::from_rigid_body(double m, double Iz, double X_udot, double Y_vdot,
                                             double N_rdot, double Xu, double Xuu, double Yv,
                                             double Yvv, double Nr, double Nrr) {
  detail::require_positive("m", m);
  detail::require_positive("Iz", Iz);
  detail::require_finite("X_udot", X_udot);
  detail::require_finite("Y_vdot", Y_vdot);
  detail::require_finite("N_rdot", N_rdot);
  VehicleParams p{m - X_udot, m - Y_vdot, Iz - N_rdot, Xu, Xuu, Yv, Yvv, Nr, Nrr};
  p.validate();
  return p;
}

void VehicleParams::validate() const {
  detail::require_positive("m11", m11);
  detail::require_positive("m22", m22);
  detail::require_positive("m33", m33);
  detail::require_non_negative("Xu", Xu);
  detail::require_non_negative("Xuu", Xuu);
  detail::require_non_negative("Yv", Yv);
  detail::require_non_negative("Yvv", Yvv);
  detail::require_non_negative("Nr", Nr);
  detail::require_non_negative("Nrr", Nrr);
}

void VehicleParams::validate_for_reference() const {
  validate();
  if (!(m11 < m22)) {
    std::ostringstream os;
    os << "the reference generator needs m11 < m22 (got m11 = " << m11 << ", m22 = " << m22
       << "): for m11 == m22 the side-slip equation is singular, for m11 > m22 it is "
          "unstable forward in time";
    throw InvalidArgument("m11, m22", os.str());
  }
}

bool VehicleParams::operator==(const VehicleParams& o) const {
  return m11 == o.m11 && m22 == o.m22 && m33 == o.m33 && Xu == o.Xu && Xuu == o.Xuu &&
         Yv == o.Yv && Yvv == o.Yvv && Nr == o.Nr && Nrr == o.Nrr;
}

std::string VehicleParams::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "VehicleParams(m11=" << m11 << ", m22=" << m22 << ", m33=" << m33 << ", Xu=" << Xu
     << ", Xuu=" << Xuu << ", Yv=" << Yv << ", Yvv=" << Yvv << ", Nr=" << Nr << ", Nrr=" << Nrr
     << ")";
  return os.str();
}

Vehicle::Vehicle(const VehicleParams& params) : p_(params) { p_.validate(); }

Vector3 Vehicle::accelerations(const Vector3& nu, const Forces& f,
                               const Vector3& d) const {
  const double u = nu[0], v = nu[1], r = nu[2];
  return Vector3((p_.m22 * v * r - p_.Xu * u - p_.Xuu * u * std::abs(u) + f.F_u + d[0]) / p_.m11,
                 (-p_.m11 * u * r - p_.Yv * v - p_.Yvv * v * std::abs(v) + d[1]) / p_.m22,
                 ((p_.m11 - p_.m22) * u * v - p_.Nr * r - p_.Nrr * r * std::abs(r) + f.F_r + d[2]) /
                     p_.m33);
}

State Vehicle::derivatives(const State& s, const Forces& f, const Vector3& d) const {
  const double psi = s[2], u = s[3], v = s[4], r = s[5];
  const double c = std::cos(psi), sn = std::sin(psi);
  State ds;
  ds[0] = u * c - v * sn;
  ds[1] = u * sn + v * c;
  ds[2] = r;
  ds.tail<3>() = accelerations(s.tail<3>(), f, d);
  return ds;
}

double Vehicle::sway_acceleration(double u, double v, double r) const {
  return (-p_.m11 * u * r - p_.Yv * v - p_.Yvv * v * std::abs(v)) / p_.m22;
}

Forces Vehicle::inverse_dynamics(double u, double v, double r, double u_dot,
                                 double r_dot) const {
  return Forces{p_.m11 * u_dot - p_.m22 * v * r + p_.Xu * u + p_.Xuu * u * std::abs(u),
                p_.m33 * r_dot - (p_.m11 - p_.m22) * u * v + p_.Nr * r + p_.Nrr * r * std::abs(r)};
}

Trajectory Vehicle::simulate(const State& initial_state, const std::vector<double>& t,
                             const std::vector<double>& F_u, const std::vector<double>& F_r,
                             const DisturbanceFunction& disturbance, double rtol,
                             double atol) const {
  if (t.empty()) throw InvalidArgument("t", "must hold at least one time");
  if (F_u.size() != t.size())
    throw InvalidArgument("F_u", "must have one value per time in t (" +
                                     std::to_string(t.size()) + "), got " +
                                     std::to_string(F_u.size()));
  if (F_r.size() != t.size())
    throw InvalidArgument("F_r", "must have one value per time in t (" +
                                     std::to_string(t.size()) + "), got " +
                                     std::to_string(F_r.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    detail::require_finite("t", t[i]);
    detail::require_finite("F_u", F_u[i]);
    detail::require_finite("F_r", F_r[i]);
    if (i > 0 && !(t[i] > t[i - 1]))
      throw InvalidArgument("t", "must be strictly increasing");
  }
  for (int i = 0; i < 6; ++i) detail::require_finite("initial_state", initial_state[i]);

  SolverOptions options;
  options.rtol = rtol;
  options.atol = atol;
  options.validate();
  // Inputs are linear between grid points: the right-hand side interpolates them on the
  // interval being integrated, and CVODE is stopped exactly at every grid point.
  std::size_t k = 0;
  auto rhs = [&](double tt, const double* y, double* ydot) {
    const std::size_t j = std::min(k, t.size() - 2);
    const double w = (tt - t[j]) / (t[j + 1] - t[j]);
    const Forces f{F_u[j] + w * (F_u[j + 1] - F_u[j]), F_r[j] + w * (F_r[j + 1] - F_r[j])};
    const Vector3 d = disturbance ? disturbance(tt) : Vector3::Zero();
    Eigen::Map<const State> s(y);
    Eigen::Map<State> out(ydot);
        out = derivatives(s, f, d);
  };
  Trajectory out;
  out.t = t;
  out.states.reserve(t.size());
  out.states.push_back(initial_state);
  if (t.size() > 1) {
    Integrator integrator(6, rhs, options);
    integrator.reset(t[0], initial_state.data());
    State s;
    for (k = 0; k + 1 < t.size(); ++k) {
      integrator.advance(t[k + 1], s.data(), /*stop_exactly=*/true);
      out.states.push_back(s);
    }
    const SolverStats st = integrator.stats();
    out.steps = st.steps;
    out.rhs_evaluations = st.rhs_evaluations;
  }
  return out;
}

}  // namespace auvtrack
