#pragma once
/// @file los.hpp
/// Line-of-sight path following: LOS, integral LOS and adaptive LOS guidance with a
/// heading autopilot and a surge-speed controller (docs/guidance.md#line-of-sight-guidance).
///
/// Internal states (Controller::state_names()), in order:
///   tau      [s]       path time of the closest point (the path's own parameter)
///   psi_f    [rad]     filtered desired heading (continuous, never wrapped)
///   r_f      [rad/s]   its rate
///   r_f_dot  [rad/s^2] its acceleration
///   z_psi    [rad s]   integral of the heading error wrap(psi - psi_f)
///   z_u      [m]       integral of the surge-speed error u_r - U_d
///   y_int    [s]       ILOS integral state (mode "ilos" only)
///   beta_hat [rad]     ALOS crab-angle estimate (mode "alos" only)
///
/// Closest point: with c, c', c'' the path point and its derivatives at tau and p the
/// vehicle position, f = (p - c).c' = 0 there; tau obeys
///     tau' = (p'.c' + k_tau f) / max(|c'|^2 - (p - c).c'', 0.1 |c'|^2)
/// so f' = -k_tau f (exactly while the denominator is not guarded), starting from the
/// global closest point (Path::closest_point) at t0. On an open WaypointPath, beyond its
/// ends (tau outside [0, duration()]) the path continues along its end tangent (c'' = 0),
/// so the vehicle holds the last leg's line after the last waypoint.
/// pi_p = atan2(c'_y, c'_x); y_e = (p - c).(-sin pi_p, cos pi_p), positive to the LEFT of
/// the direction of travel. Heading laws (this frame: x right, y up, psi counter-clockwise):
///   los:  psi_d = pi_p - atan(y_e / Delta)
///   ilos: psi_d = pi_p - atan((y_e + sigma y_int) / Delta),
///         y_int' = Delta y_e / (Delta^2 + (y_e + sigma y_int)^2)
///   alos: psi_d = pi_p - beta_hat - atan(y_e / Delta),
///         beta_hat' = gamma_a Delta y_e / sqrt(Delta^2 + y_e^2)
/// Reference filter (critically damped, third order): with e_d = wrap(psi_d - psi_f),
///   psi_f''' = omega_f^3 e_d - 3 omega_f^2 r_f - 3 omega_f r_f'
/// Heading autopilot (feedback linearization of the yaw row), e = wrap(psi - psi_f):
///   r'_cmd = r_f' - kd_psi (r - r_f) - kp_psi e - ki_psi z_psi,   z_psi' = e
///   F_r = m33 r'_cmd - (m11 - m22) u_r v_r + Nr r + Nrr r|r|
/// Surge controller, U_d the desired speed (default |c'(tau)|):
///   u'_cmd = U_d' - k_u (u_r - U_d) - ki_u z_u,   z_u' = u_r - U_d
///   F_u = m11 u'_cmd - m22 v_r r + Xu u_r + Xuu u_r|u_r|
/// (u_r, v_r) are relative to the known current (over ground when none is known). Anti-
/// windup: z_psi (z_u) stops integrating while F_r (F_u) is saturated and its error would
/// push it further into the limit.

#include <auvtrack/controller.hpp>
#include <auvtrack/path.hpp>

#include <optional>
#include <string>
#include <vector>

namespace auvtrack {

enum class LOSMode { LOS, ILOS, ALOS };
std::string to_string(LOSMode mode);
/// "los", "ilos" or "alos"; anything else: InvalidArgument("mode", ...).
LOSMode parse_los_mode(const std::string& mode);

/// Gains of LOSController; the defaults are documented in
/// docs/guidance.md#line-of-sight-guidance.
struct LOSGains {
  double omega_f = 0.5;    ///< reference-filter natural frequency [rad/s]
  double kp_psi = 1.92;    ///< heading proportional gain [1/s^2]
  double kd_psi = 2.4;     ///< heading derivative gain [1/s]
  double ki_psi = 0.512;   ///< heading integral gain [1/s^3]
  double k_u = 0.4;        ///< surge proportional gain [1/s]
  double ki_u = 0.04;      ///< surge integral gain [1/s^2]
  double sigma = 0.05;     ///< ILOS integral gain [m/s]
  double gamma_a = 0.005;  ///< ALOS adaptation gain [rad/(m s)]
  double k_tau = 0.5;      ///< closest-point correction gain [1/s]
  /// Every gain finite and > 0 (InvalidArgument naming it).
  void validate() const;
};

class LOSController final : public Controller {
 public:
  /// params: the controller's model (m11 < m22); path: any Path with closest_point;
  /// lookahead_distance Delta [m] > 0; U_d [m/s] > 0 or empty (the path speed).
  LOSController(const VehicleParams& params, PathPtr path, LOSMode mode = LOSMode::LOS,
                double lookahead_distance = 5.0, std::optional<double> U_d = std::nullopt,
                const LOSGains& gains = {}, const ActuatorLimits& limits = {});

  using Controller::unlimited_forces;
  /// Throws InvalidArgument: the forces need the internal states.
  Forces unlimited_forces(const State& s, const ReferencePoint& ref) const override;
  Forces unlimited_forces(double t, const State& s, const ReferencePoint& ref,
                          const double* xc) const override;
  int state_size() const override { return mode_ == LOSMode::LOS ? 6 : 7; }
  std::vector<std::string> state_names() const override;
  void initial_state(double t, const State& s, const ReferencePoint& ref,
                     double* xc) const override;
  void state_derivatives(double t, const State& s, const ReferencePoint& ref, const double* xc,
                         double* xc_dot) const override;
  std::string repr() const override;

  /// Guidance quantities at (s, xc): the path point and the desired heading.
  struct Guidance {
    double tau_dot = 0;  ///< [1/1] path time per time
    double pi_p = 0;     ///< path-tangential angle [rad], (-pi, pi]
    double y_e = 0;      ///< cross-track error [m], positive to the left
    double f = 0;        ///< closest-point residual (p - c).c' [m^2/s]
    double psi_d = 0;    ///< desired heading [rad], (-pi, pi] up to the ALOS term
    double U_d = 0;      ///< desired speed [m/s]
    double U_d_dot = 0;  ///< its rate [m/s^2]
    double xi_dot = 0;   ///< d/dt of y_int or beta_hat (0 for "los")
  };
  Guidance guidance(const State& s, const double* xc) const;

  const PathPtr& path() const noexcept { return path_; }
  LOSMode mode() const noexcept { return mode_; }
  double lookahead_distance() const noexcept { return Delta_; }
  const std::optional<double>& U_d() const noexcept { return U_d_; }
  const LOSGains& gains() const noexcept { return gains_; }

 private:
  /// Unlimited forces and the two speed/heading errors the anti-windup needs.
  struct Command {
    Forces f;
    double e_psi = 0, e_u = 0;
  };
  Command command(const State& s, const ReferencePoint& ref, const double* xc,
                  const Guidance& g) const;

  /// The path point and derivatives at tau, extended along the end tangents of an open
  /// WaypointPath.
  PathDerivatives path_at(double tau) const;

  PathPtr path_;
  std::optional<double> end_time_;  ///< duration() of an open WaypointPath
  LOSMode mode_;
  double Delta_;
  std::optional<double> U_d_;
  LOSGains gains_;
};

}  // namespace auvtrack
