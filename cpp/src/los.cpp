#include <auvtrack/errors.hpp>
#include <auvtrack/los.hpp>

#include "angle.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace auvtrack {

namespace {
using detail::kPi;

/// Angle to (-pi, pi] (the arguments here are finite).
double wrap(double a) { return detail::wrap_pi(a); }

/// The smallest guarded closest-point denominator, as a fraction of |c'|^2.
constexpr double kMinDenominator = 0.1;

/// Denominator of the closest-point dynamics, |c'|^2 - (p - c).c'', guarded.
double closest_point_denominator(const Eigen::Vector2d& d, const PathDerivatives& D) {
  const double sp2 = D.col(1).squaredNorm();
  return std::max(sp2 - d.dot(D.col(2)), kMinDenominator * sp2);
}
}  // namespace

std::string to_string(LOSMode mode) {
  switch (mode) {
    case LOSMode::LOS:
      return "los";
    case LOSMode::ILOS:
      return "ilos";
    case LOSMode::ALOS:
      return "alos";
  }
  return "los";
}

LOSMode parse_los_mode(const std::string& mode) {
  if (mode == "los") return LOSMode::LOS;
  if (mode == "ilos") return LOSMode::ILOS;
  if (mode == "alos") return LOSMode::ALOS;
  throw InvalidArgument("mode", "must be \"los\", \"ilos\" or \"alos\" (got \"" + mode + "\")");
}

void LOSGains::validate() const {
  const std::pair<const char*, double> all[] = {
      {"omega_f", omega_f}, {"kp_psi", kp_psi},   {"kd_psi", kd_psi},
      {"ki_psi", ki_psi},   {"k_u", k_u},         {"ki_u", ki_u},
      {"sigma", sigma},     {"gamma_a", gamma_a}, {"k_tau", k_tau}};
  for (const auto& [name, value] : all) detail::require_positive(name, value);
}

LOSController::LOSController(const VehicleParams& params, PathPtr path, LOSMode mode,
                             double lookahead_distance, std::optional<double> U_d,
                             const LOSGains& gains, const ActuatorLimits& limits)
    : Controller(params, limits),
      path_(std::move(path)),
      mode_(mode),
      Delta_(lookahead_distance),
      U_d_(U_d),
      gains_(gains) {
  if (!path_) throw InvalidArgument("path", "must not be null");
  if (const auto* w = dynamic_cast<const WaypointPath*>(path_.get()); w && !w->closed())
    end_time_ = w->duration();
  detail::require_positive("lookahead_distance", lookahead_distance);
  if (U_d_) detail::require_positive("U_d", *U_d_);
  gains_.validate();
  // The guidance starts from a global closest-point search: reject a path without one now.
  (void)path_->closest_point(0.0, 0.0);
}

std::vector<std::string> LOSController::state_names() const {
  std::vector<std::string> names{"tau", "psi_f", "r_f", "r_f_dot", "z_psi", "z_u"};
  if (mode_ == LOSMode::ILOS) names.emplace_back("y_int");
  if (mode_ == LOSMode::ALOS) names.emplace_back("beta_hat");
  return names;
}

PathDerivatives LOSController::path_at(double tau) const {
  if (!end_time_ || (tau >= 0.0 && tau <= *end_time_)) return path_->evaluate(tau);
  const double end = tau < 0.0 ? 0.0 : *end_time_;
  PathDerivatives D = path_->evaluate(end);
  D.col(0) += D.col(1) * (tau - end);
  D.col(2).setZero();
  D.col(3).setZero();
  return D;
}

LOSController::Guidance LOSController::guidance(const State& s, const double* xc) const {
  const PathDerivatives D = path_at(xc[0]);
  const Eigen::Vector2d c = D.col(0), c1 = D.col(1), c2 = D.col(2);
  const double cs = std::cos(s[2]), sn = std::sin(s[2]);
  const Eigen::Vector2d p(s[0], s[1]);
  const Eigen::Vector2d p_dot(s[3] * cs - s[4] * sn, s[3] * sn + s[4] * cs);
  const Eigen::Vector2d d = p - c;
  const double speed = c1.norm();
  if (!(speed > 0.0))
    throw InfeasibleReference(xc[0],
                              "the path speed is zero at the closest point (path time " +
                                  detail::format_number(xc[0]) + " s)",
                              InfeasibleReference::Cause::Path);
  Guidance g;
  g.f = d.dot(c1);
  g.tau_dot = (p_dot.dot(c1) + gains_.k_tau * g.f) / closest_point_denominator(d, D);
  g.pi_p = std::atan2(c1[1], c1[0]);
  g.y_e = (-c1[1] * d[0] + c1[0] * d[1]) / speed;
  if (U_d_) {
    g.U_d = *U_d_;
  } else {
    g.U_d = speed;
    g.U_d_dot = c1.dot(c2) / speed * g.tau_dot;
  }
  const double D2 = Delta_ * Delta_;
  switch (mode_) {
    case LOSMode::LOS:
      g.psi_d = g.pi_p - std::atan(g.y_e / Delta_);
      break;
    case LOSMode::ILOS: {
      const double a = g.y_e + gains_.sigma * xc[6];
      g.psi_d = g.pi_p - std::atan(a / Delta_);
      g.xi_dot = Delta_ * g.y_e / (D2 + a * a);
      break;
    }
    case LOSMode::ALOS:
      g.psi_d = g.pi_p - xc[6] - std::atan(g.y_e / Delta_);
      g.xi_dot = gains_.gamma_a * Delta_ * g.y_e / std::sqrt(D2 + g.y_e * g.y_e);
      break;
  }
  return g;
}

LOSController::Command LOSController::command(const State& s, const ReferencePoint& ref,
                                              const double* xc, const Guidance& g) const {
  // Velocities relative to the known current (over ground when none is known).
  double u_r = s[3], v_r = s[4];
  if (ref.V_cx != 0.0 || ref.V_cy != 0.0) {
    const Vector2 k = body_current(s[2], Vector2(ref.V_cx, ref.V_cy));
    u_r -= k[0];
    v_r -= k[1];
  }
  const double r = s[5];
  const double psi_f = xc[1], r_f = xc[2], r_f_dot = xc[3], z_psi = xc[4], z_u = xc[5];
  Command out;
  out.e_psi = wrap(s[2] - psi_f);
  out.e_u = u_r - g.U_d;
  const double r_dot_cmd =
      r_f_dot - gains_.kd_psi * (r - r_f) - gains_.kp_psi * out.e_psi - gains_.ki_psi * z_psi;
  const double u_dot_cmd = g.U_d_dot - gains_.k_u * out.e_u - gains_.ki_u * z_u;
  out.f = vehicle_.raw_inverse_dynamics(u_r, v_r, r, u_dot_cmd, r_dot_cmd);
  return out;
}

Forces LOSController::unlimited_forces(const State&, const ReferencePoint&) const {
  throw InvalidArgument("controller",
                        "LOSController has internal states: its forces need the time and the "
                        "controller state (forces(t, state, ref, controller_state))");
}

Forces LOSController::unlimited_forces(double, const State& s, const ReferencePoint& ref,
                                       const double* xc) const {
  if (!xc) throw InvalidArgument("controller_state", "LOSController needs its internal states");
  const Forces f = command(s, ref, xc, guidance(s, xc)).f;
  const double v[2] = {f.F_u, f.F_r};
  detail::require_finite_result("LOSController.forces", v, 2);
  return f;
}

void LOSController::initial_state(double, const State& s, const ReferencePoint&, double* xc) const {
  // Global search, then Newton on f(tau) = (p - c).c' = 0 with the same guarded
  // denominator as the dynamics, so that the state starts on f = 0 to rounding.
  double tau = path_->closest_point(s[0], s[1]).t;
  for (int i = 0; i < 4; ++i) {
    const PathDerivatives D = path_at(tau);
    const Eigen::Vector2d d = Eigen::Vector2d(s[0], s[1]) - D.col(0);
    tau += d.dot(D.col(1)) / closest_point_denominator(d, D);
  }
  const int n = state_size();
  std::fill(xc, xc + n, 0.0);
  xc[0] = tau;
  xc[1] = s[2];  // the filter starts at the vehicle's heading and yaw rate, at rest
  xc[2] = s[5];
}

void LOSController::state_derivatives(double, const State& s, const ReferencePoint& ref,
                                      const double* xc, double* xc_dot) const {
  const Guidance g = guidance(s, xc);
  const Command cmd = command(s, ref, xc, g);
  const double w = gains_.omega_f;
  xc_dot[0] = g.tau_dot;
  xc_dot[1] = xc[2];
  xc_dot[2] = xc[3];
  // The filter input is the desired heading nearest psi_f: continuous across +-pi.
  xc_dot[3] = w * w * w * wrap(g.psi_d - xc[1]) - 3.0 * w * w * xc[2] - 3.0 * w * xc[3];
  // Anti-windup: hold an integral while its force is saturated and the error would drive
  // it further into the limit (the integral term of the command is -k_i z).
  const auto winding = [](const std::optional<double>& limit, double force, double error) {
    return limit && ((force > *limit && error < 0.0) || (force < -*limit && error > 0.0));
  };
  xc_dot[4] = winding(limits_.F_r_max, cmd.f.F_r, cmd.e_psi) ? 0.0 : cmd.e_psi;
  xc_dot[5] = winding(limits_.F_u_max, cmd.f.F_u, cmd.e_u) ? 0.0 : cmd.e_u;
  if (mode_ != LOSMode::LOS) xc_dot[6] = g.xi_dot;
}

std::string LOSController::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "LOSController(" << params().repr() << ", " << path_->repr() << ", mode='"
     << to_string(mode_) << "', lookahead_distance=" << Delta_ << ", U_d=";
  if (U_d_)
    os << *U_d_;
  else
    os << "None";
  os << ", omega_f=" << gains_.omega_f << ", kp_psi=" << gains_.kp_psi
     << ", kd_psi=" << gains_.kd_psi << ", ki_psi=" << gains_.ki_psi << ", k_u=" << gains_.k_u
     << ", ki_u=" << gains_.ki_u << ", sigma=" << gains_.sigma << ", gamma_a=" << gains_.gamma_a
     << ", k_tau=" << gains_.k_tau << limits_.repr_arguments() << ")";
  return os.str();
}

}  // namespace auvtrack
