#pragma once
/// @file reference.hpp
/// The reference generator (paper eq. 10-21, corrected; docs/theory.md#reference-generator).
///
/// The side-slip angle gamma (body x axis to velocity vector) makes the path feasible for
/// the unactuated sway equation:
///
///     u_R = v_P cos(gamma),  v_R = v_P sin(gamma),  psi_R = beta - gamma,
///     r_R = omega - gamma'
///     gamma' = [ m11 v_P cos(g) omega + m22 v_P' sin(g) + Yv v_P sin(g)
///                + Yvv v_P^2 sin(g)|sin(g)| ] / ( (m11 - m22) v_P cos(g) )
///
/// Formulation::Sideslip integrates gamma (smooth through curvature sign changes).
/// Formulation::Paper integrates u_R, as the paper does, with sigma = +1 for omega <= 0,
/// -1 for omega > 0, s = sqrt(max(v_P^2 - u_R^2, 0)), v_R = sigma s:
///
///     u_R' = [ -m22 v_P v_P' - sigma m11 u_R omega s + m11 u_R^2 v_P'/v_P
///              - Yv s^2 - Yvv s^3 ] / ( (m11 - m22) u_R )
///
/// and derives gamma = atan2(v_R, u_R) from it. In both, beta (the path direction) is a
/// state with beta' = omega, beta(t0) = atan2(y_R', x_R'), so psi_R never wraps.
/// Derived signals (gamma'' by differentiating the gamma' expression):
///
///     u_R' = v_P' cos g - v_P sin g gamma',   v_R' = v_P' sin g + v_P cos g gamma'
///     r_R' = omega' - gamma''
///     F_uR = m11 u_R' - m22 v_R r_R + Xu u_R + Xuu u_R|u_R|
///     F_rR = m33 r_R' - (m11 - m22) u_R v_R + Nr r_R + Nrr r_R|r_R|
///
/// With a known current V_k(t) (current.hpp; an estimate of the plant's, or the plant's own)
/// the generator works on the path velocity over the water, w = (x_R', y_R') - V_k: v_P,
/// v_P', v_P'', omega, omega' and beta are those of w (and the path's own without a known
/// current), so u_R, v_R are velocities relative to the water, psi_R = beta - gamma points
/// the vehicle along w minus its side-slip, and F_uR, F_rR use them. |w| reaching 0 (a
/// current as fast as the path, along it) is infeasible. The known current at t is part of
/// the reference point (V_cx, V_cy, V_cx_dot, V_cy_dot) for the controllers and the errors
/// (docs/theory.md#ocean-current).
///
/// The generator requires m11 < m22 (for m11 == m22 the ODE is singular, for m11 > m22
/// unstable forward in time). It is infeasible when cos(gamma) <= 0 (u_R <= 0) or v_P <= 0.

#include <auvtrack/current.hpp>
#include <auvtrack/integrator.hpp>
#include <auvtrack/path.hpp>
#include <auvtrack/vehicle.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace auvtrack {

enum class Formulation { Sideslip, Paper };

/// "sideslip" / "paper"; throws InvalidArgument("formulation", ...) otherwise.
Formulation parse_formulation(const std::string& name);
std::string to_string(Formulation f);

/// Everything the reference gives at one time. Units SI; angles in rad, continuous.
struct ReferencePoint {
  double t = 0;
  double x = 0, y = 0, x_dot = 0, y_dot = 0, x_ddot = 0, y_ddot = 0;
  double psi = 0, u = 0, v = 0, r = 0;
  double u_dot = 0, v_dot = 0, r_dot = 0;
  double gamma = 0, gamma_dot = 0, beta = 0;
  double v_P = 0, v_P_dot = 0, omega = 0, omega_dot = 0;
  double F_u = 0, F_r = 0;
  /// The known current (inertial, zero when none is known) and its rate: [m/s], [m/s^2].
  double V_cx = 0, V_cy = 0, V_cx_dot = 0, V_cy_dot = 0;
};

/// State of the reference ODE: (gamma or u_R, beta).
using ReferenceState = Eigen::Vector2d;

/// How the reference starts: at most one of gamma0 [rad] and u_R0 [m/s]; neither means the
/// quasi-steady root of gamma' = 0 at t0.
struct ReferenceStart {
  std::optional<double> gamma0;
  std::optional<double> u_R0;
};

/// The pure reference model: no state, only functions of (t, reference state).
class ReferenceModel {
 public:
  /// Validates params (including m11 < m22).
  /// known_current: the current the generator is told (null: none).
  ReferenceModel(const VehicleParams& params, PathPtr path,
                 Formulation formulation = Formulation::Sideslip,
                 CurrentPtr known_current = nullptr);

  const VehicleParams& params() const noexcept { return vehicle_.params(); }
  const PathPtr& path() const noexcept { return path_; }
  const CurrentPtr& known_current() const noexcept { return current_; }
  /// The path kinematics the generator works on at t: those of the path velocity over the
  /// water (x_R' - V_cx, y_R' - V_cy) with a known current, of the path itself without.
  /// Throws InfeasibleReference when that speed is not > 0.
  PathKinematics kinematics(double t, const PathDerivatives& D) const;
  Formulation formulation() const noexcept { return formulation_; }

  /// Initial reference state at t0 (validates the start; see docs/theory.md#reference-generator).
  ReferenceState initial_state(double t0, const ReferenceStart& start = {}) const;
  /// Checks an accepted solution (t, z) of the reference ODE: throws InfeasibleReference
  /// if the paper formulation sits on its spurious branch u_R = v_P while omega != 0
  /// (the steppers and the generator call it after each advance). No-op for sideslip.
  void check_solution(double t, const ReferenceState& z) const;
  /// d/dt of the reference state. Throws InfeasibleReference.
  ReferenceState derivatives(double t, const ReferenceState& z) const;
  /// All reference signals at (t, z); optionally also d/dt of the reference state.
  ReferencePoint evaluate(double t, const ReferenceState& z, ReferenceState* rate = nullptr) const;

  /// Side-slip rate gamma' and (if gamma_ddot is given) its derivative gamma'' for a
  /// given gamma; both formulations use it. Throws InfeasibleReference when cos(gamma) <= 0.
  double gamma_rate(double t, double gamma, const PathKinematics& k,
                    double* gamma_ddot = nullptr) const;
  /// The paper's u_R' (its printed equation, corrected) for u_R at the path state k.
  double paper_u_R_rate(double t, double u_R, const PathKinematics& k) const;
  /// Quasi-steady root of gamma' = 0 at t on (-pi/2, pi/2) (safeguarded Newton).
  double quasi_steady_gamma(double t) const;

 private:
  double gamma_of(double t, const ReferenceState& z, const PathKinematics& k) const;
  /// With a known current (current_ not null): the path table D with the current's table
  /// C = V_k, V_k', V_k'' (returned too) subtracted from its velocity columns, i.e. the
  /// derivatives of w = p_R' - V_k in columns 1..3. Throws InfeasibleReference when |w| = 0.
  PathDerivatives over_water(double t, const PathDerivatives& D, CurrentDerivatives& C) const;
  /// gamma_rate with cos(gamma), sin(gamma) already computed by the caller.
  double gamma_rate(double t, double gamma, double cos_gamma, double sin_gamma,
                    const PathKinematics& k, double* gamma_ddot) const;

  Vehicle vehicle_;
  PathPtr path_;
  Formulation formulation_;
  CurrentPtr current_;
};

/// A reference generator answering at(t) for any t >= t0 in any order: it owns an
/// integrator of the reference ODE and restarts it from t0 when asked for an earlier time.
class ReferenceGenerator {
 public:
  ReferenceGenerator(const VehicleParams& params, PathPtr path,
                     Formulation formulation = Formulation::Sideslip,
                     const ReferenceStart& start = {}, double t0 = 0.0,
                     const SolverOptions& options = {}, CurrentPtr known_current = nullptr);
  ReferenceGenerator(const ReferenceGenerator&) = delete;
  ReferenceGenerator& operator=(const ReferenceGenerator&) = delete;
  ~ReferenceGenerator();

  const ReferenceModel& model() const noexcept { return model_; }
  double t0() const noexcept { return t0_; }
  /// The reference at t >= t0; the path is not evaluated beyond t.
  ReferencePoint at(double t);
  /// Points at t0, t0 + dt, ..., t_end (t_end itself last: time_grid() of simulator.hpp);
  /// the path is not evaluated beyond t_end.
  std::vector<ReferencePoint> sample(double t_end, double dt);
  /// The same points handed to `sink` in time order instead of stored (an exception
  /// thrown by the sink ends the run).
  void sample(double t_end, double dt, const std::function<void(const ReferencePoint&)>& sink);

 private:
  ReferencePoint at(double t, double stop_time);

  ReferenceModel model_;
  double t0_;
  ReferenceState z0_;
  std::unique_ptr<Integrator> integrator_;
};

}  // namespace auvtrack
