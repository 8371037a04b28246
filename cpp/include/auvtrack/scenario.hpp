#pragma once
/// @file scenario.hpp
/// The paper scenario (docs/paper.md#paper-scenario), defined once for every front end:
/// the Python Scenario.paper(), the command-line tool, the report and the FMU defaults
/// all read paper_scenario().
///
/// Vehicle: Table 1 of the paper, m = 185 kg, Iz = 50 kg m^2, X_udot = -30 kg,
/// Y_vdot = -80 kg, N_rdot = -30 kg m^2, i.e. m11 = m - X_udot = 215 kg,
/// m22 = m - Y_vdot = 265 kg, m33 = Iz - N_rdot = 80 kg m^2, with the drags Xu = 70 kg/s,
/// Xuu = 100 kg/m, Yv = 100 kg/s, Yvv = 200 kg/m, Nr = 50 kg m^2/s, Nrr = 100 kg m^2.
/// Path: the circle of radius 10 m centred at the origin, theta = 0.01 t (Circle's
/// defaults). Controller: the look-ahead inverse-dynamics controller with K_P = 25 /s^2,
/// K_D = 5 /s on both axes and L = 1 m. Start: the vehicle at rest with the pose error
/// (x_e, y_e, psi_e) = (0.5 m, 1 m, 1 rad). Horizon one full circle, t_end = 2 pi / 0.01
/// = 628.3185 s, output step dt = 0.1 s; CVODE tolerances rtol = 1e-8, atol = 1e-10
/// (SolverOptions' defaults).

#include <auvtrack/vehicle.hpp>

namespace auvtrack {

/// A vehicle in the rigid-body form: m11 = m - X_udot, m22 = m - Y_vdot, m33 = Iz - N_rdot.
struct RigidBodyParams {
  double m;       ///< rigid-body mass [kg]
  double Iz;      ///< yaw moment of inertia [kg m^2]
  double X_udot;  ///< surge added-mass derivative [kg]
  double Y_vdot;  ///< sway added-mass derivative [kg]
  double N_rdot;  ///< yaw added-inertia derivative [kg m^2]
};

/// Every number of the paper scenario.
struct PaperScenario {
  VehicleParams params;        ///< Table 1 in the m11 form (equal to VehicleParams::paper())
  RigidBodyParams rigid_body;  ///< the same vehicle's masses in the rigid-body form
  double radius;               ///< circle radius [m]
  double rate;                 ///< circle rate [rad/s] (theta = rate t)
  Vector2 kp;                  ///< K_P (along-track, cross-track) [1/s^2]
  Vector2 kd;                  ///< K_D [1/s]
  double lookahead;            ///< look-ahead distance L [m]
  Vector3 initial_error;       ///< (x_e [m], y_e [m], psi_e [rad]), vehicle at rest
  double t_end;                ///< horizon 2 pi / rate [s]
  double dt;                   ///< output step [s]
  double rtol;                 ///< CVODE relative tolerance
  double atol;                 ///< CVODE absolute tolerance
};

/// The paper scenario (one immutable instance).
const PaperScenario& paper_scenario();

}  // namespace auvtrack
