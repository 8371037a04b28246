#pragma once
/// @file adaptive.hpp
/// Adaptive inverse dynamics on the look-ahead point: Slotine-Li certainty equivalence
/// with gradient adaptation and projection onto box bounds
/// (docs/theory.md#adaptive-inverse-dynamics).
///
/// Point dynamics. With p = (x, y) + L (cos psi, sin psi), (a1, a2) = R(psi)^T p'' and a
/// constant inertial force F_I = (X_I, Y_I) (body components (X_b, Y_b) = R^T F_I), the
/// model of vehicle.hpp gives
///     m11 a1       = F_u + m22 v r - Xu u - Xuu u|u| - m11 r (v + L r) + X_b
///     (m33 / L) a2 = F_r + (m11 - m22) u v - Nr r - Nrr r|r| + (m33 / L)(v' + r u)
///     v' = (-m11 u r - Yv v - Yvv v|v| + Y_b) / m22,
/// i.e. M_p(psi) p'' = R(psi) (F_u + h1, F_r + h2) with the point's mass matrix
///     M_p = R diag(m11, m33/L) R^T,   M_p' = r (m11 - m33/L) R J R^T,   J = [[0,1],[1,0]].
/// (With a known current, u, v in the drag and Coriolis terms become u_r, v_r and the
/// current's body rate (u_k', v_k') enters as in InverseDynamicsController.)
///
/// Control law. e_L = p - p_R, s = e_L' + Lambda e_L, the reference velocity
/// p_r' = p_R' - Lambda e_L and p_r'' = p_R'' - Lambda e_L'. In body axes, with
/// b = R^T p_r'' and sigma = R^T s,
///     (F_u, F_r) = Y(state, ref) theta_hat - R^T K_s s,
///     theta_hat' = Proj(-Gamma Y^T sigma),
/// where Y theta = diag(m11, m33/L) b - 1/2 r (m11 - m33/L) J sigma - (h1, h2): the body
/// components of M_p p_r'' - 1/2 M_p' s - R h. Y is linear in the 15 entries of theta
/// (k = m33 / m22 [m^2]):
///     m11, m22, Xu, Xuu, m33, k_m11 = k m11, k_Yv = k Yv, k_Yvv = k Yvv,
///     m11_minus_m22 = m11 - m22, Nr, Nrr, X_I, Y_I, k_X_I = k X_I, k_Y_I = k Y_I.
/// Row F_u:  m11 (b1 - r sigma2 / 2 + r (v + L r) - u_k') - m22 v_r r + Xu u_r
///           + Xuu u_r|u_r| + m33 r sigma2 / (2 L) - X_I cos psi - Y_I sin psi
/// Row F_r:  m33 (b2 + r sigma1 / 2 - r u - v_k') / L - m11 r sigma1 / 2
///           - (m11 - m22) u_r v_r + Nr r + Nrr r|r| + k_m11 u_r r / L + k_Yv v_r / L
///           + k_Yvv v_r|v_r| / L + k_X_I sin psi / L - k_Y_I cos psi / L.
/// With the true theta, V = 1/2 s^T M_p s + 1/2 theta~^T Gamma^-1 theta~ (theta~ = theta_hat
/// - theta) obeys V' = -s^T K_s s + theta~^T Gamma^-1 (Proj(w) - w) <= -s^T K_s s.
///
/// Gains. Per axis (x, y): Lambda = diag(lambda), lambda = kd/2 - sqrt(max(kd^2/4 - kp, 0)),
/// k = kd - lambda (lambda computed as kp / (kd/2 + sqrt(kd^2/4 - kp)), free of cancellation;
/// so lambda + k = kd and, when kd^2 >= 4 kp, lambda k = kp: the nominal
/// error polynomial z^2 + kd z + kp of InverseDynamicsController; an underdamped pair
/// becomes the double root kd/2, the same decay rate). K_s = Kh M_p0(psi) Kh with
/// Kh = diag(sqrt(k)) and M_p0 the point mass matrix of the nominal parameters. (The
/// polynomial holds for equal gains on both axes: with unequal ones M_p^-1 K_s is not
/// diag(k), since M_p turns with the vehicle; V still does not increase.)
///
/// Projection (smooth). Each estimate has a box [lo_i, hi_i] and a boundary layer
/// eps_i = 0.1 (hi_i - lo_i). With w = -Gamma Y^T sigma, an outward component (w_i > 0
/// above hi_i - eps_i, w_i < 0 below lo_i + eps_i) is scaled by 1 - g_i,
/// g_i = (theta_hat_i - (hi_i - eps_i)) / eps'_i (resp. ((lo_i + eps_i) - theta_hat_i) /
/// eps'_i) with eps'_i = (1 - 1e-3) eps_i, not clipped: the outward rate is zero 1e-4 of
/// the box width inside the bound and beyond that it points back, so the estimates stay
/// in the box (the margin is far larger than the solver's error). The right-hand side is
/// Lipschitz (no switching for CVODE) and, for a true theta inside the inner box
/// [lo + eps, hi - eps], each change has the sign that keeps V' <= -s^T K_s s.
///
/// Defaults from the nominal parameters theta0 = theta(params) (force entries 0):
///   bounds: positive entries [theta0/3, 3 theta0]; m11_minus_m22 [3 theta0, theta0/3]
///   (negative: m11 < m22 throughout); the force entries +-F0 with F0 = m11 * 1 m/s^2 and
///   +-k F0 for the k-scaled twins; a zero nominal drag has no default (give bounds);
///   Gamma_i = g0 c_i^2 / E0 with c_i = |theta0_i| (F0, k F0 for the forces),
///   E0 = m11 * (1 m/s)^2 and g0 = kDefaultAdaptationRate.
/// Requirements: gamma finite and > 0; lo < hi finite, lo <= theta0 <= hi; lo > 0 for
/// m11, m22, m33, k_m11; hi < 0 for m11_minus_m22 (m11 < m22 for every estimate).
///
/// Internal states (state_names() = theta_names()): the estimates theta_hat, starting at
/// theta0 (the controller's nominal parameters, no force bias).

#include <auvtrack/controller.hpp>

#include <optional>
#include <string>
#include <vector>

namespace auvtrack {

class AdaptiveInverseDynamicsController final : public Controller {
 public:
  static constexpr int kThetaSize = 15;
  using Theta = Eigen::Matrix<double, kThetaSize, 1>;
  /// Regressor in body axes: rows (F_u [N], F_r [N m]), one column per theta entry.
  using Regressor = Eigen::Matrix<double, 2, kThetaSize>;
  /// Dimensionless g0 of the default Gamma (see above).
  static constexpr double kDefaultAdaptationRate = 30.0;
  /// Boundary layer of the projection as a fraction of the box width.
  static constexpr double kBoundaryLayer = 0.1;
  /// Where in the layer the outward rate vanishes, as a fraction of the layer from the
  /// bound (1e-4 of the box width inside it: a margin for the solver's error).
  static constexpr double kBoundaryMargin = 1e-3;

  struct Bounds {
    Theta lower = Theta::Zero();
    Theta upper = Theta::Zero();
  };

  /// params: the nominal model (m11 < m22); kp [1/s^2], kd [1/s] > 0 per axis (x, y);
  /// lookahead L [m] > 0; gamma: the diagonal of Gamma (empty: the default); bounds (empty:
  /// the default). Throws InvalidArgument naming "kp", "kd", "lookahead", "gamma" or
  /// "bounds".
  AdaptiveInverseDynamicsController(const VehicleParams& params, const Vector2& kp,
                                    const Vector2& kd, double lookahead = 1.0,
                                    const std::optional<Theta>& gamma = std::nullopt,
                                    const std::optional<Bounds>& bounds = std::nullopt,
                                    const ActuatorLimits& limits = {});

  /// The names of the theta entries, in order.
  static const std::vector<std::string>& theta_names();
  /// theta of a model and a constant inertial force (X_I [N], Y_I [N]).
  static Theta theta(const VehicleParams& params, const Vector2& inertial_force = Vector2::Zero());
  /// The default bounds and Gamma of a nominal model (see above).
  static Bounds default_bounds(const VehicleParams& params);
  static Theta default_gamma(const VehicleParams& params);

  /// What the law computes from (state, reference): the body-axes regressor Y, the sliding
  /// variable s = e_L' + Lambda e_L (inertial) and the body damping term R^T K_s s.
  struct Regression {
    Regressor Y = Regressor::Zero();
    Vector2 s = Vector2::Zero();
    Vector2 e_L = Vector2::Zero();      ///< p - p_R [m]
    Vector2 e_L_dot = Vector2::Zero();  ///< p' - p_R' [m/s]
    Vector2 damping = Vector2::Zero();  ///< R^T K_s s [N, N m]
    Vector2 sigma = Vector2::Zero();    ///< R^T s [m/s]
  };
  Regression regression(const State& s, const ReferencePoint& ref) const;
  /// The point mass matrix M_p(psi) of a model and its rate M_p' at yaw rate r.
  static Eigen::Matrix2d point_mass(const VehicleParams& params, double L, double psi);
  static Eigen::Matrix2d point_mass_rate(const VehicleParams& params, double L, double psi,
                                         double r);

  using Controller::unlimited_forces;
  /// Throws InvalidArgument: the forces need the estimates.
  Forces unlimited_forces(const State& s, const ReferencePoint& ref) const override;
  Forces unlimited_forces(double t, const State& s, const ReferencePoint& ref,
                          const double* xc) const override;
  int state_size() const override { return kThetaSize; }
  std::vector<std::string> state_names() const override { return theta_names(); }
  void initial_state(double t, const State& s, const ReferencePoint& ref,
                     double* xc) const override;
  void state_derivatives(double t, const State& s, const ReferencePoint& ref, const double* xc,
                         double* xc_dot) const override;
  /// Every estimate within its bounds [lo_i, hi_i] (where the projection keeps it).
  void check_state(const double* xc, const std::string& name) const override;
  std::string repr() const override;

  const Vector2& kp() const noexcept { return kp_; }
  const Vector2& kd() const noexcept { return kd_; }
  double lookahead() const noexcept { return L_; }
  const Theta& gamma() const noexcept { return gamma_; }
  const Bounds& bounds() const noexcept { return bounds_; }
  /// Lambda's diagonal [1/s] and the rates k [1/s] of K_s (per axis x, y).
  const Vector2& lambda() const noexcept { return lambda_; }
  const Vector2& k_s() const noexcept { return k_; }

 private:
  Vector2 kp_, kd_;
  double L_;
  Theta gamma_;
  Bounds bounds_;
  Vector2 lambda_, k_;
};

}  // namespace auvtrack
