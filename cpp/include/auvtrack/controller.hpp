#pragma once
/// @file controller.hpp
/// Tracking controllers (paper eq. 28-31; docs/theory.md#controllers).
///
/// Each controller carries its own vehicle parameters (they build its reference; the plant
/// may differ) and maps (measured state, reference point) to (F_u, F_r). Both give the
/// open-loop forces (F_uR, F_rR) at zero error.
///
/// InverseDynamicsController ("look-ahead"): exact inverse dynamics of the point
/// p = (x, y) + L (cos psi, sin psi), L > 0:
///
///     p'  = R(psi) (u, v + L r)
///     p'' = R(psi) (u' - r (v + L r),  v' + L r' + r u)
///     a   = p_R'' + K_D (p_R' - p') + K_P (p_R - p),   (a1, a2) = R(psi)^T a
///     u'_cmd = a1 + r (v + L r),   r'_cmd = (a2 - v'_model - r u) / L
///
/// with p_R = (x_R, y_R) + L (cos psi_R, sin psi_R) and
///     p_R'  = (x_R', y_R') + L r_R (-sin psi_R, cos psi_R)
///     p_R'' = (x_R'', y_R'') + L r_R' (-sin psi_R, cos psi_R) - L r_R^2 (cos psi_R, sin psi_R).
/// Without mismatch the point error obeys e'' + K_D e' + K_P e = 0.
///
/// PaperInverseDynamicsController ("paper-literal"): q = (x, y, psi),
///     q''_cmd = q_R'' + K_D (q_R' - q') + K_P (q_R - q)   (heading error wrap(psi_R - psi))
///     nu'_cmd = J(psi)^T (q''_cmd - J'(psi) nu),
/// keeping the surge and yaw rows (sway is unactuated). Its position error does not converge.
///
/// Forces from the commanded accelerations (Vehicle::inverse_dynamics):
///     F_u = m11 u'_cmd - m22 v r + Xu u + Xuu u|u|
///     F_r = m33 r'_cmd - (m11 - m22) u v + Nr r + Nrr r|r|
/// then optionally clipped to |F_u| <= F_u_max, |F_r| <= F_r_max.
///
/// Known current (the reference point's V_cx, V_cy, V_cx_dot, V_cy_dot; zero when none):
/// the measured (over-ground) velocities become relative ones, u_r = u - u_k, v_r = v - v_k
/// with (u_k, v_k) = R(psi)^T V_k, in every model term (v'_model, the inverse dynamics),
/// and the commanded over-ground accelerations become relative ones by subtracting the
/// current's body rate (u_k, v_k)' = (r v_k, -r u_k) + R(psi)^T V_k'. With the exact
/// current known the look-ahead law again cancels the dynamics exactly
/// (docs/theory.md#ocean-current).
///
/// Internal states: a controller may integrate states of its own (integrators, filters,
/// estimates; LOSController in los.hpp). state_size() of them, named by state_names(),
/// start at initial_state() and obey state_derivatives(); the closed loop integrates them
/// with the vehicle and the reference in its one ODE, after (x, y, psi, u_r, v_r, r, z1,
/// beta). forces(t, s, ref, xc) gives the forces with them. A stateless controller
/// (state_size() == 0, the inverse-dynamics controllers) ignores t and xc: its forces are
/// those of forces(s, ref), bit for bit.

#include <auvtrack/reference.hpp>
#include <auvtrack/vehicle.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace auvtrack {

/// Optional actuator limits; empty = unlimited; a given limit must be > 0.
struct ActuatorLimits {
  std::optional<double> F_u_max;  ///< [N]
  std::optional<double> F_r_max;  ///< [N m]
  void validate() const;
  Forces apply(const Forces& f) const;
  /// ", F_u_max=..., F_r_max=..." (None when unlimited): the tail of a controller's repr.
  std::string repr_arguments() const;
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// The controller's model (it builds the reference).
  const VehicleParams& params() const noexcept { return vehicle_.params(); }
  const ActuatorLimits& limits() const noexcept { return limits_; }
  /// Forces for the measured state s = (x, y, psi, u, v, r) and the reference point.
  Forces forces(const State& s, const ReferencePoint& ref) const {
    return limits_.apply(unlimited_forces(s, ref));
  }
  /// The forces before the actuator limits (stateless controllers; a controller with
  /// internal states throws InvalidArgument: use the overload with the state).
  virtual Forces unlimited_forces(const State& s, const ReferencePoint& ref) const = 0;
  virtual std::string repr() const = 0;

  /// Number of internal states (0: stateless).
  virtual int state_size() const { return 0; }
  /// One name per internal state (state_size() of them), e.g. "tau".
  virtual std::vector<std::string> state_names() const { return {}; }
  /// Writes the internal states at the start time t [s] for the measured (over-ground)
  /// state s and the reference point to xc[0 .. state_size()).
  virtual void initial_state(double t, const State& s, const ReferencePoint& ref, double* xc) const;
  /// Throws InvalidArgument(name, ...) when xc[0 .. state_size()) (finite, checked by the
  /// caller) are not states this controller can reach, e.g. estimates outside their
  /// bounds; steppers call it on restore(). Default: every finite value is one.
  virtual void check_state(const double* xc, const std::string& name) const;
  /// Writes d/dt of the internal states xc to xc_dot: a pure function of its arguments.
  virtual void state_derivatives(double t, const State& s, const ReferencePoint& ref,
                                 const double* xc, double* xc_dot) const;
  /// Forces at time t [s] with the internal states xc (null when state_size() == 0),
  /// after the actuator limits.
  Forces forces(double t, const State& s, const ReferencePoint& ref, const double* xc) const {
    return limits_.apply(unlimited_forces(t, s, ref, xc));
  }
  /// The same before the limits; stateless controllers: unlimited_forces(s, ref).
  virtual Forces unlimited_forces(double t, const State& s, const ReferencePoint& ref,
                                  const double* xc) const;

 protected:
  Controller(const VehicleParams& params, const ActuatorLimits& limits);
  Vehicle vehicle_;
  ActuatorLimits limits_;
};

using ControllerPtr = std::shared_ptr<const Controller>;

class InverseDynamicsController final : public Controller {
 public:
  /// kp [1/s^2], kd [1/s] > 0 per axis (x, y); lookahead L [m] > 0. Requires m11 < m22.
  InverseDynamicsController(const VehicleParams& params, const Vector2& kp, const Vector2& kd,
                            double lookahead = 1.0, const ActuatorLimits& limits = {});
  using Controller::unlimited_forces;
  Forces unlimited_forces(const State& s, const ReferencePoint& ref) const override;
  std::string repr() const override;
  const Vector2& kp() const noexcept { return kp_; }
  const Vector2& kd() const noexcept { return kd_; }
  double lookahead() const noexcept { return L_; }

 private:
  Vector2 kp_, kd_;
  double L_;
};

class PaperInverseDynamicsController final : public Controller {
 public:
  /// kp [1/s^2], kd [1/s] > 0 per axis (x, y, psi). Requires m11 < m22.
  PaperInverseDynamicsController(const VehicleParams& params, const Vector3& kp, const Vector3& kd,
                                 const ActuatorLimits& limits = {});
  using Controller::unlimited_forces;
  Forces unlimited_forces(const State& s, const ReferencePoint& ref) const override;
  std::string repr() const override;
  const Vector3& kp() const noexcept { return kp_; }
  const Vector3& kd() const noexcept { return kd_; }

 private:
  Vector3 kp_, kd_;
};

/// Angle wrapped to (-pi, pi].
double wrap_angle(double a);

namespace detail {
/// The look-ahead point of the vehicle at heading psi (c = cos psi, sn = sin psi) and of
/// the reference, with the derivatives the point laws use (formulas above):
/// p, p' and p_R, p_R', p_R''.
struct LookAheadPoint {
  Vector2 p, p_dot, p_R, p_R_dot, p_R_ddot;
};
LookAheadPoint look_ahead_point(const State& s, const ReferencePoint& ref, double L, double c,
                                double sn);

/// The known current of a reference point seen from the body at heading psi (cos c, sin sn):
/// (u_k, v_k) = R(psi)^T V_k and the commanded body rate (u_k, v_k)' = (r v_k, -r u_k) +
/// R(psi)^T V_k'. Without a known current (all four fields zero) every member is +0, so that
/// subtracting them leaves the still-water arithmetic bit for bit.
struct BodyCurrent {
  double u_k = 0.0, v_k = 0.0, u_k_dot = 0.0, v_k_dot = 0.0;
  BodyCurrent(const ReferencePoint& ref, double c, double sn, double r) {
    if (ref.V_cx == 0.0 && ref.V_cy == 0.0 && ref.V_cx_dot == 0.0 && ref.V_cy_dot == 0.0) return;
    u_k = c * ref.V_cx + sn * ref.V_cy;
    v_k = -sn * ref.V_cx + c * ref.V_cy;
    u_k_dot = r * v_k + (c * ref.V_cx_dot + sn * ref.V_cy_dot);
    v_k_dot = -r * u_k + (-sn * ref.V_cx_dot + c * ref.V_cy_dot);
  }
};

/// Throws NonFiniteValue naming the first non-finite argument of (state, ref), else
/// reporting the overflow of `function`: for a controller whose result is not finite.
[[noreturn]] void diagnose_controller(const char* function, const State& s,
                                      const ReferencePoint& ref);
}  // namespace detail

/// Tracking errors (paper eq. 25): (x_e, y_e, psi_e, u_e, v_e, r_e), psi_e wrapped; with a
/// known current in the reference point u_e = (u - u_k) - u_R, v_e = (v - v_k) - v_R.
State tracking_errors(const State& s, const ReferencePoint& ref);

}  // namespace auvtrack
