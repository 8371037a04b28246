#include <auvtrack/errors.hpp>
#include <auvtrack/scenario.hpp>
#include <auvtrack/vehicle.hpp>

#include <cmath>
#include <sstream>

namespace auvtrack {

VehicleParams VehicleParams::paper() { return paper_scenario().params; }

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
  return m11 == o.m11 && m22 == o.m22 && m33 == o.m33 && Xu == o.Xu && Xuu == o.Xuu && Yv == o.Yv &&
         Yvv == o.Yvv && Nr == o.Nr && Nrr == o.Nrr;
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

namespace {
/// Non-finite arguments of the vehicle's pure functions, named; nothing when all are finite.
void require_finite_motion(const double* nu_or_state, std::size_t n, const char* name,
                           const Forces& f, const Vector3& d) {
  detail::require_finite(name, nu_or_state, n);
  detail::require_finite("F_u", f.F_u);
  detail::require_finite("F_r", f.F_r);
  detail::require_finite("disturbance", d.data(), 3);
}
}  // namespace

namespace {
/// The body equations (u', v', r'), unchecked: accelerations() and derivatives() check.
Vector3 body_accelerations(const VehicleParams& p_, const Vector3& nu, const Forces& f,
                           const Vector3& d) {
  const double u = nu[0], v = nu[1], r = nu[2];
  return Vector3(
      (p_.m22 * v * r - p_.Xu * u - p_.Xuu * u * std::abs(u) + f.F_u + d[0]) / p_.m11,
      (-p_.m11 * u * r - p_.Yv * v - p_.Yvv * v * std::abs(v) + d[1]) / p_.m22,
      ((p_.m11 - p_.m22) * u * v - p_.Nr * r - p_.Nrr * r * std::abs(r) + f.F_r + d[2]) / p_.m33);
}
}  // namespace

Vector3 Vehicle::accelerations(const Vector3& nu, const Forces& f, const Vector3& d) const {
  const Vector3 a = body_accelerations(p_, nu, f, d);
  // One check of the result on the fast path; the arguments are named only when it fails.
  if (!a.allFinite()) {
    require_finite_motion(nu.data(), 3, "nu", f, d);
    detail::throw_non_finite_result("Vehicle.accelerations");
  }
  return a;
}

State Vehicle::derivatives(const State& s, const Forces& f, const Vector3& d) const {
  const double psi = s[2], u = s[3], v = s[4], r = s[5];
  const double c = std::cos(psi), sn = std::sin(psi);
  State ds;
  ds[0] = u * c - v * sn;
  ds[1] = u * sn + v * c;
  ds[2] = r;
  ds.tail<3>() = body_accelerations(p_, s.tail<3>(), f, d);
  // x and y do not enter ds/dt: checked explicitly; the rest through the result.
  if (!(std::isfinite(s[0]) && std::isfinite(s[1]) && ds.allFinite())) {
    require_finite_motion(s.data(), 6, "state", f, d);
    detail::throw_non_finite_result("Vehicle.derivatives");
  }
  return ds;
}

Vector2 body_current(double psi, const Vector2& V_c) {
  const double c = std::cos(psi), sn = std::sin(psi);
  return Vector2(c * V_c[0] + sn * V_c[1], -sn * V_c[0] + c * V_c[1]);
}

State over_ground_state(const State& s_r, const Vector2& V_c) {
  const Vector2 uc = body_current(s_r[2], V_c);
  State s = s_r;
  s[3] += uc[0];
  s[4] += uc[1];
  return s;
}

State relative_state(const State& s, const Vector2& V_c) {
  const Vector2 uc = body_current(s[2], V_c);
  State s_r = s;
  s_r[3] -= uc[0];
  s_r[4] -= uc[1];
  return s_r;
}

State Vehicle::derivatives_in_current(const State& s_r, const Forces& f, const Vector3& d,
                                      const Vector2& V_c) const {
  const double psi = s_r[2], u_r = s_r[3], v_r = s_r[4], r = s_r[5];
  const double c = std::cos(psi), sn = std::sin(psi);
  State ds;
  ds[0] = u_r * c - v_r * sn + V_c[0];
  ds[1] = u_r * sn + v_r * c + V_c[1];
  ds[2] = r;
  ds.tail<3>() = body_accelerations(p_, s_r.tail<3>(), f, d);
  if (!(std::isfinite(s_r[0]) && std::isfinite(s_r[1]) && ds.allFinite())) {
    require_finite_motion(s_r.data(), 6, "state", f, d);
    detail::require_finite("current", V_c.data(), 2);
    detail::throw_non_finite_result("Vehicle.derivatives_in_current");
  }
  return ds;
}

double Vehicle::raw_sway_acceleration(double u, double v, double r) const {
  return (-p_.m11 * u * r - p_.Yv * v - p_.Yvv * v * std::abs(v)) / p_.m22;
}

double Vehicle::sway_acceleration(double u, double v, double r) const {
  const double a = raw_sway_acceleration(u, v, r);
  if (!std::isfinite(a)) {
    detail::require_finite("u", u);
    detail::require_finite("v", v);
    detail::require_finite("r", r);
    detail::throw_non_finite_result("Vehicle.sway_acceleration");
  }
  return a;
}

Forces Vehicle::raw_inverse_dynamics(double u, double v, double r, double u_dot,
                                     double r_dot) const {
  return Forces{p_.m11 * u_dot - p_.m22 * v * r + p_.Xu * u + p_.Xuu * u * std::abs(u),
                p_.m33 * r_dot - (p_.m11 - p_.m22) * u * v + p_.Nr * r + p_.Nrr * r * std::abs(r)};
}

Forces Vehicle::inverse_dynamics(double u, double v, double r, double u_dot, double r_dot) const {
  const Forces f = raw_inverse_dynamics(u, v, r, u_dot, r_dot);
  if (!(std::isfinite(f.F_u) && std::isfinite(f.F_r))) {
    detail::require_finite("u", u);
    detail::require_finite("v", v);
    detail::require_finite("r", r);
    detail::require_finite("u_dot", u_dot);
    detail::require_finite("r_dot", r_dot);
    detail::throw_non_finite_result("Vehicle.inverse_dynamics");
  }
  return f;
}

}  // namespace auvtrack
