#include <auvtrack/controller.hpp>
#include <auvtrack/errors.hpp>

#include "angle.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace auvtrack {

namespace {
using detail::kPi;

template <int N>
void require_gains(const char* name, const Eigen::Matrix<double, N, 1>& g) {
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(g[i]) || !(g[i] > 0.0)) {
      std::ostringstream os;
      os << "every gain must be finite and > 0 (got " << g[i] << " at index " << i << ")";
      throw InvalidArgument(name, os.str());
    }
  }
}

template <int N>
std::string gains(const Eigen::Matrix<double, N, 1>& g) {
  std::ostringstream os;
  os.precision(17);
  os << "(";
  for (int i = 0; i < N; ++i) os << (i ? ", " : "") << g[i];
  os << ")";
  return os.str();
}
}  // namespace

namespace {
/// wrap_angle without the argument check (NaN in, NaN out): the callers check results.
double wrap(double a) { return detail::wrap_pi(a); }

/// The reference fields a controller or tracking_errors() reads, named for messages.
struct RefField {
  const char* name;
  double ReferencePoint::* member;
};
constexpr RefField kRefFields[] = {
    {"ref_point.x", &ReferencePoint::x},
    {"ref_point.y", &ReferencePoint::y},
    {"ref_point.x_dot", &ReferencePoint::x_dot},
    {"ref_point.y_dot", &ReferencePoint::y_dot},
    {"ref_point.x_ddot", &ReferencePoint::x_ddot},
    {"ref_point.y_ddot", &ReferencePoint::y_ddot},
    {"ref_point.psi", &ReferencePoint::psi},
    {"ref_point.u", &ReferencePoint::u},
    {"ref_point.v", &ReferencePoint::v},
    {"ref_point.r", &ReferencePoint::r},
    {"ref_point.r_dot", &ReferencePoint::r_dot},
    {"ref_point.V_cx", &ReferencePoint::V_cx},
    {"ref_point.V_cy", &ReferencePoint::V_cy},
    {"ref_point.V_cx_dot", &ReferencePoint::V_cx_dot},
    {"ref_point.V_cy_dot", &ReferencePoint::V_cy_dot},
};

/// Called when a result computed from (state, ref) is not finite: names the first
/// non-finite argument, else reports the overflow of `function`.
[[noreturn]] void diagnose(const char* function, const State& s, const ReferencePoint& ref) {
  detail::require_finite("state", s.data(), 6);
  for (const RefField& f : kRefFields) detail::require_finite(f.name, ref.*(f.member));
  detail::throw_non_finite_result(function);
}

/// Forces of a controller: finite, or the argument / overflow named.
Forces checked(const Forces& f, const char* function, const State& s, const ReferencePoint& ref) {
  if (!(std::isfinite(f.F_u) && std::isfinite(f.F_r))) diagnose(function, s, ref);
  return f;
}
using detail::BodyCurrent;
}  // namespace

void detail::diagnose_controller(const char* function, const State& s, const ReferencePoint& ref) {
  diagnose(function, s, ref);
}

detail::LookAheadPoint detail::look_ahead_point(const State& s, const ReferencePoint& ref, double L,
                                                double c, double sn) {
  const double u = s[3], v = s[4], r = s[5];
  const double cR = std::cos(ref.psi), sR = std::sin(ref.psi);
  LookAheadPoint P;
  // Look-ahead point of the vehicle and its velocity.
  P.p = Vector2(s[0] + L * c, s[1] + L * sn);
  const double bv = v + L * r;
  P.p_dot = Vector2(u * c - bv * sn, u * sn + bv * c);
  // The same point on the reference, with two derivatives.
  P.p_R = Vector2(ref.x + L * cR, ref.y + L * sR);
  P.p_R_dot = Vector2(ref.x_dot - L * ref.r * sR, ref.y_dot + L * ref.r * cR);
  P.p_R_ddot = Vector2(ref.x_ddot - L * ref.r_dot * sR - L * ref.r * ref.r * cR,
                       ref.y_ddot + L * ref.r_dot * cR - L * ref.r * ref.r * sR);
  return P;
}

double wrap_angle(double a) {
  detail::require_finite("angle", a);
  return wrap(a);
}

State tracking_errors(const State& s, const ReferencePoint& ref) {
  // u_e = (u - u_k) - u_R, v_e = (v - v_k) - v_R with (u_k, v_k) = R(psi)^T V_k (zero, and
  // no trigonometry, without a known current).
  double u_k = 0.0, v_k = 0.0;
  if (ref.V_cx != 0.0 || ref.V_cy != 0.0) {
    const double c = std::cos(s[2]), sn = std::sin(s[2]);
    u_k = c * ref.V_cx + sn * ref.V_cy;
    v_k = -sn * ref.V_cx + c * ref.V_cy;
  }
  State e;
  e << s[0] - ref.x, s[1] - ref.y, wrap(s[2] - ref.psi), (s[3] - u_k) - ref.u, (s[4] - v_k) - ref.v,
      s[5] - ref.r;
  if (!e.allFinite()) diagnose("tracking_errors", s, ref);
  return e;
}

void ActuatorLimits::validate() const {
  if (F_u_max) detail::require_positive("F_u_max", *F_u_max);
  if (F_r_max) detail::require_positive("F_r_max", *F_r_max);
}

Forces ActuatorLimits::apply(const Forces& f) const {
  Forces out = f;
  if (F_u_max) out.F_u = std::clamp(f.F_u, -*F_u_max, *F_u_max);
  if (F_r_max) out.F_r = std::clamp(f.F_r, -*F_r_max, *F_r_max);
  return out;
}

std::string ActuatorLimits::repr_arguments() const {
  std::ostringstream os;
  os.precision(17);
  os << ", F_u_max=";
  if (F_u_max)
    os << *F_u_max;
  else
    os << "None";
  os << ", F_r_max=";
  if (F_r_max)
    os << *F_r_max;
  else
    os << "None";
  return os.str();
}

Controller::Controller(const VehicleParams& params, const ActuatorLimits& limits)
    : vehicle_(params), limits_(limits) {
  params.validate_for_reference();
  limits.validate();
}

void Controller::initial_state(double, const State&, const ReferencePoint&, double*) const {}

void Controller::check_state(const double*, const std::string&) const {}

void Controller::state_derivatives(double, const State&, const ReferencePoint&, const double*,
                                   double*) const {}

Forces Controller::unlimited_forces(double, const State& s, const ReferencePoint& ref,
                                    const double*) const {
  return unlimited_forces(s, ref);
}

InverseDynamicsController::InverseDynamicsController(const VehicleParams& params, const Vector2& kp,
                                                     const Vector2& kd, double lookahead,
                                                     const ActuatorLimits& limits)
    : Controller(params, limits), kp_(kp), kd_(kd), L_(lookahead) {
  require_gains("kp", kp);
  require_gains("kd", kd);
  detail::require_positive("lookahead", lookahead);
}

Forces InverseDynamicsController::unlimited_forces(const State& s,
                                                   const ReferencePoint& ref) const {
  const double psi = s[2], u = s[3], v = s[4], r = s[5];
  const double c = std::cos(psi), sn = std::sin(psi);
  const double L = L_;
  const detail::LookAheadPoint P = detail::look_ahead_point(s, ref, L, c, sn);
  const double bv = v + L * r;
  const Vector2 a =
      P.p_R_ddot + kd_.cwiseProduct(P.p_R_dot - P.p_dot) + kp_.cwiseProduct(P.p_R - P.p);
  const double a1 = c * a[0] + sn * a[1];
  const double a2 = -sn * a[0] + c * a[1];
  // p'' = a needs the over-ground body accelerations u' = a1 + r (v + L r) and
  // v' + L r' + r u = a2. The model gives v' = v_r'(u_r, v_r, r) + v_k' (relative
  // kinetics plus the current's body rate); the surge command is u_r' = u' - u_k'.
  const BodyCurrent k(ref, c, sn, r);
  const double u_r = u - k.u_k, v_r = v - k.v_k;
  const double u_dot_cmd = a1 + r * bv - k.u_k_dot;
  const double r_dot_cmd =
      (a2 - vehicle_.raw_sway_acceleration(u_r, v_r, r) - k.v_k_dot - r * u) / L;
  return checked(vehicle_.raw_inverse_dynamics(u_r, v_r, r, u_dot_cmd, r_dot_cmd),
                 "InverseDynamicsController.forces", s, ref);
}

std::string InverseDynamicsController::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "InverseDynamicsController(" << params().repr() << ", kp=" << gains(kp_)
     << ", kd=" << gains(kd_) << ", lookahead=" << L_ << limits_.repr_arguments() << ")";
  return os.str();
}

PaperInverseDynamicsController::PaperInverseDynamicsController(const VehicleParams& params,
                                                               const Vector3& kp, const Vector3& kd,
                                                               const ActuatorLimits& limits)
    : Controller(params, limits), kp_(kp), kd_(kd) {
  require_gains("kp", kp);
  require_gains("kd", kd);
}

Forces PaperInverseDynamicsController::unlimited_forces(const State& s,
                                                        const ReferencePoint& ref) const {
  const double psi = s[2], u = s[3], v = s[4], r = s[5];
  const double c = std::cos(psi), sn = std::sin(psi);
  // q' = J(psi) nu
  const Vector3 q_dot(u * c - v * sn, u * sn + v * c, r);
  const Vector3 e(ref.x - s[0], ref.y - s[1], wrap(ref.psi - psi));
  const Vector3 qR_dot(ref.x_dot, ref.y_dot, ref.r);
  const Vector3 qR_ddot(ref.x_ddot, ref.y_ddot, ref.r_dot);
  const Vector3 q_ddot_cmd = qR_ddot + kd_.cwiseProduct(qR_dot - q_dot) + kp_.cwiseProduct(e);
  // J'(psi) nu = r (-u sin - v cos, u cos - v sin, 0)
  const Vector3 Jdot_nu(r * (-u * sn - v * c), r * (u * c - v * sn), 0.0);
  const Vector3 w = q_ddot_cmd - Jdot_nu;
  // nu'_cmd = J^T w (over ground); keep the surge and yaw rows. The surge command relative to
  // the water is u_r' = u' - u_k'; the inverse dynamics act on (u_r, v_r, r).
  const BodyCurrent k(ref, c, sn, r);
  const double u_dot_cmd = c * w[0] + sn * w[1] - k.u_k_dot;
  const double r_dot_cmd = w[2];
  return checked(vehicle_.raw_inverse_dynamics(u - k.u_k, v - k.v_k, r, u_dot_cmd, r_dot_cmd),
                 "PaperInverseDynamicsController.forces", s, ref);
}

std::string PaperInverseDynamicsController::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "PaperInverseDynamicsController(" << params().repr() << ", kp=" << gains(kp_)
     << ", kd=" << gains(kd_) << limits_.repr_arguments() << ")";
  return os.str();
}

}  // namespace auvtrack
