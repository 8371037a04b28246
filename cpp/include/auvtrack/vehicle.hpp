#pragma once
/// @file vehicle.hpp
/// The planar 3-DOF underactuated AUV (paper eq. 1-2, corrected; docs/theory.md#vehicle-model).
///
/// State s = (x, y, psi, u, v, r): inertial position [m], heading [rad] (counter-clockwise
/// from the x axis), surge and sway velocity [m/s], yaw rate [rad/s]. Inputs: surge force
/// F_u [N] and yaw torque F_r [N m]; sway is unactuated. Optional body-frame disturbance
/// (X_ext [N], Y_ext [N], N_ext [N m]).
///
///     x'   = u cos(psi) - v sin(psi)
///     y'   = u sin(psi) + v cos(psi)
///     psi' = r
///     m11 u' =  m22 v r - Xu u - Xuu u|u| + F_u + X_ext
///     m22 v' = -m11 u r - Yv v - Yvv v|v|       + Y_ext
///     m33 r' = (m11 - m22) u v - Nr r - Nrr r|r| + F_r + N_ext
///
/// In a current V_c = (V_cx, V_cy) [m/s] (inertial; current.hpp) the hydrodynamic and
/// Coriolis terms act on the velocities relative to the water (docs/theory.md#ocean-current):
/// with (u_c, v_c) = R(psi)^T V_c the body components of the current, u_r = u - u_c and
/// v_r = v - v_c,
///
///     m11 u_r' =  m22 v_r r - Xu u_r - Xuu u_r|u_r| + F_u + X_ext
///     m22 v_r' = -m11 u_r r - Yv v_r - Yvv v_r|v_r|       + Y_ext
///     m33 r'   = (m11 - m22) u_r v_r - Nr r - Nrr r|r| + F_r + N_ext
///     x' = u_r cos(psi) - v_r sin(psi) + V_cx,   y' = u_r sin(psi) + v_r cos(psi) + V_cy
///
/// integrated in the relative state s_r = (x, y, psi, u_r, v_r, r); over ground
/// u = u_r + u_c, v = v_r + v_c. With V_c = 0 it is the model above.
///
/// These equations live here once; the reference generator, the controllers, the
/// simulator and the FMUs all call them.

#include <Eigen/Core>

#include <functional>
#include <string>

namespace auvtrack {

using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;
/// (x, y, psi, u, v, r)
using State = Eigen::Matrix<double, 6, 1>;

/// Surge force and yaw torque.
struct Forces {
  double F_u = 0.0;  ///< [N]
  double F_r = 0.0;  ///< [N m]
};

/// Mass and drag coefficients of the model. Units: m11, m22 [kg]; m33 [kg m^2];
/// Xu, Yv [kg/s]; Xuu, Yvv [kg/m]; Nr [kg m^2/s]; Nrr [kg m^2]. The defaults are the
/// paper's Table 1 (the vehicle of paper_scenario(), scenario.hpp).
struct VehicleParams {
  double m11 = 215.0;
  double m22 = 265.0;
  double m33 = 80.0;
  double Xu = 70.0;
  double Xuu = 100.0;
  double Yv = 100.0;
  double Yvv = 200.0;
  double Nr = 50.0;
  double Nrr = 100.0;

  /// Table 1 of the paper (corrected names and units): paper_scenario().params.
  static VehicleParams paper();
  /// m11 = m - X_udot, m22 = m - Y_vdot, m33 = Iz - N_rdot.
  static VehicleParams from_rigid_body(double m, double Iz, double X_udot, double Y_vdot,
                                       double N_rdot, double Xu, double Xuu, double Yv, double Yvv,
                                       double Nr, double Nrr);
  /// Throws InvalidArgument unless masses are finite and > 0, drags finite and >= 0.
  void validate() const;
  /// Additionally requires m11 < m22 (the reference generator and the controllers).
  void validate_for_reference() const;
  bool operator==(const VehicleParams& o) const;
  bool operator!=(const VehicleParams& o) const { return !(*this == o); }
  std::string repr() const;
};

/// Body components (u_c, v_c) = R(psi)^T V_c of an inertial current V_c [m/s] at heading psi.
Vector2 body_current(double psi, const Vector2& V_c);
/// The over-ground state (x, y, psi, u, v, r) of a relative state s_r = (x, y, psi, u_r,
/// v_r, r) in the current V_c, and back.
State over_ground_state(const State& s_r, const Vector2& V_c);
State relative_state(const State& s, const Vector2& V_c);

/// Constant or time-varying body-frame disturbance (X_ext, Y_ext, N_ext).
using DisturbanceFunction = std::function<Vector3(double t)>;

/// The vehicle: an immutable description of the dynamics (the equations only; open-loop
/// simulation is simulate_open_loop() of simulator.hpp).
class Vehicle {
 public:
  explicit Vehicle(const VehicleParams& params);  ///< validates
  const VehicleParams& params() const noexcept { return p_; }

  /// Body accelerations (u', v', r') at velocities nu = (u, v, r).
  /// The four functions below throw NonFiniteValue naming the argument when one is NaN or
  /// infinite, and naming the function when finite arguments overflow: their results are
  /// always finite. The check is one test of the result (the arguments are examined only
  /// when it fails), so right-hand sides use them as they are.
  Vector3 accelerations(const Vector3& nu, const Forces& f,
                        const Vector3& disturbance = Vector3::Zero()) const;
  /// Full state derivative ds/dt.
  State derivatives(const State& s, const Forces& f,
                    const Vector3& disturbance = Vector3::Zero()) const;
  /// d/dt of the relative state s_r = (x, y, psi, u_r, v_r, r) in the current V_c [m/s]
  /// (inertial): the relative-motion model above. Same checks as derivatives(); with
  /// V_c = 0 the result equals derivatives(s_r, f, disturbance).
  State derivatives_in_current(const State& s_r, const Forces& f, const Vector3& disturbance,
                               const Vector2& V_c) const;
  /// Sway acceleration v' of the unactuated sway equation (no disturbance).
  double sway_acceleration(double u, double v, double r) const;
  /// Inverse dynamics of the actuated rows: the forces that give (u', r') at (u, v, r).
  Forces inverse_dynamics(double u, double v, double r, double u_dot, double r_dot) const;
  /// The same two without any check (NaN in, NaN out), for callers that check their own
  /// results and name their own arguments (the controllers, the reference model).
  double raw_sway_acceleration(double u, double v, double r) const;
  Forces raw_inverse_dynamics(double u, double v, double r, double u_dot, double r_dot) const;

 private:
  VehicleParams p_;
};

}  // namespace auvtrack
