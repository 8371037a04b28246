#include <auvtrack/adaptive.hpp>
#include <auvtrack/errors.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace auvtrack {

namespace {
using Adaptive = AdaptiveInverseDynamicsController;
using Theta = Adaptive::Theta;

/// Entry indices of theta (the order of theta_names()).
enum Entry {
  kM11,
  kM22,
  kXu,
  kXuu,
  kM33,
  kKm11,
  kKYv,
  kKYvv,
  kM11MinusM22,
  kNr,
  kNrr,
  kXI,
  kYI,
  kKXI,
  kKYI
};

/// Entries that must stay positive (masses) and the drags (non-negative, no default when
/// zero).
constexpr Entry kMasses[] = {kM11, kM22, kM33, kKm11};
constexpr Entry kDrags[] = {kXu, kXuu, kKYv, kKYvv, kNr, kNrr};

/// The force scale F0 = m11 * 1 m/s^2 [N] and the energy scale E0 = m11 * (1 m/s)^2 [J] of
/// the defaults.
double force_scale(const VehicleParams& p) { return p.m11 * 1.0; }
double energy_scale(const VehicleParams& p) { return p.m11 * 1.0; }

std::string vector_repr(const double* v, int n) {
  std::ostringstream os;
  os.precision(17);
  os << "(";
  for (int i = 0; i < n; ++i) os << (i ? ", " : "") << v[i];
  os << ")";
  return os.str();
}

void require_axis_gains(const char* name, const Vector2& g) {
  for (int i = 0; i < 2; ++i)
    if (!std::isfinite(g[i]) || !(g[i] > 0.0))
      throw InvalidArgument(name, "every gain must be finite and > 0 (got " +
                                      detail::format_number(g[i]) + " at index " +
                                      std::to_string(i) + ")");
}

std::string entry_message(int i, const std::string& what) {
  return "entry " + std::to_string(i) + " (" +
         Adaptive::theta_names()[static_cast<std::size_t>(i)] + ") " + what;
}
}  // namespace

const std::vector<std::string>& Adaptive::theta_names() {
  static const std::vector<std::string> names{"m11",   "m22",  "Xu",    "Xuu",           "m33",
                                              "k_m11", "k_Yv", "k_Yvv", "m11_minus_m22", "Nr",
                                              "Nrr",   "X_I",  "Y_I",   "k_X_I",         "k_Y_I"};
  return names;
}

Theta Adaptive::theta(const VehicleParams& p, const Vector2& F) {
  const double k = p.m33 / p.m22;
  Theta th;
  th << p.m11, p.m22, p.Xu, p.Xuu, p.m33, k * p.m11, k * p.Yv, k * p.Yvv, p.m11 - p.m22, p.Nr,
      p.Nrr, F[0], F[1], k * F[0], k * F[1];
  return th;
}

Adaptive::Bounds Adaptive::default_bounds(const VehicleParams& p) {
  const Theta th0 = theta(p);
  Bounds b;
  for (int i = 0; i < kThetaSize; ++i) {
    b.lower[i] = th0[i] / 3.0;
    b.upper[i] = th0[i] * 3.0;
  }
  std::swap(b.lower[kM11MinusM22], b.upper[kM11MinusM22]);  // negative
  const double F0 = force_scale(p), kF0 = p.m33 / p.m22 * F0;
  b.lower[kXI] = b.lower[kYI] = -F0;
  b.upper[kXI] = b.upper[kYI] = F0;
  b.lower[kKXI] = b.lower[kKYI] = -kF0;
  b.upper[kKXI] = b.upper[kKYI] = kF0;
  for (Entry i : kDrags)
    if (!(th0[i] > 0.0))
      throw InvalidArgument("bounds", entry_message(i,
                                                    "has a zero nominal value and so no default "
                                                    "range: give bounds"));
  return b;
}

Theta Adaptive::default_gamma(const VehicleParams& p) {
  const Theta th0 = theta(p);
  const double F0 = force_scale(p), kF0 = p.m33 / p.m22 * F0;
  Theta c = th0.cwiseAbs();
  c[kXI] = c[kYI] = F0;
  c[kKXI] = c[kKYI] = kF0;
  Theta g;
  for (int i = 0; i < kThetaSize; ++i) {
    // A zero nominal drag: the scale of its row's mass per second (never used by a default
    // box, which then does not exist; an explicit box may be given with the default Gamma).
    const double ci = c[i] > 0.0 ? c[i] : (i == kNr || i == kNrr ? p.m33 : p.m11);
    g[i] = kDefaultAdaptationRate * ci * ci / energy_scale(p);
  }
  return g;
}

Adaptive::AdaptiveInverseDynamicsController(const VehicleParams& params, const Vector2& kp,
                                            const Vector2& kd, double lookahead,
                                            const std::optional<Theta>& gamma,
                                            const std::optional<Bounds>& bounds,
                                            const ActuatorLimits& limits)
    : Controller(params, limits), kp_(kp), kd_(kd), L_(lookahead) {
  require_axis_gains("kp", kp);
  require_axis_gains("kd", kd);
  detail::require_positive("lookahead", lookahead);
  gamma_ = gamma ? *gamma : default_gamma(params);
  for (int i = 0; i < kThetaSize; ++i)
    if (!std::isfinite(gamma_[i]) || !(gamma_[i] > 0.0))
      throw InvalidArgument("gamma", entry_message(i, "must be finite and > 0 (got " +
                                                          detail::format_number(gamma_[i]) + ")"));
  bounds_ = bounds ? *bounds : default_bounds(params);
  const Theta th0 = theta(params);
  for (int i = 0; i < kThetaSize; ++i) {
    const double lo = bounds_.lower[i], hi = bounds_.upper[i];
    const std::string range =
        "[" + detail::format_number(lo) + ", " + detail::format_number(hi) + "]";
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
      throw InvalidArgument(
          "bounds", entry_message(i, "must be finite with lower < upper (got " + range + ")"));
    if (!(lo <= th0[i] && th0[i] <= hi))
      throw InvalidArgument("bounds", entry_message(i, range + " must contain the nominal value " +
                                                           detail::format_number(th0[i])));
  }
  for (Entry i : kMasses)
    if (!(bounds_.lower[i] > 0.0))
      throw InvalidArgument("bounds",
                            entry_message(i,
                                          "is a mass: its lower bound must be > 0 "
                                          "(got " +
                                              detail::format_number(bounds_.lower[i]) + ")"));
  if (!(bounds_.upper[kM11MinusM22] < 0.0))
    throw InvalidArgument(
        "bounds", entry_message(kM11MinusM22,
                                "must stay negative (m11 < m22): its upper "
                                "bound must be < 0 (got " +
                                    detail::format_number(bounds_.upper[kM11MinusM22]) + ")"));
  for (int i = 0; i < 2; ++i) {
    // lambda = h - sqrt(h^2 - kp), h = kd/2, as kp / (h (1 + sqrt(1 - q))), q = kp / h^2:
    // the difference loses every digit once h^2 dwarfs kp, and h^2 overflows past 1e154.
    const double h = 0.5 * kd[i], q = kp[i] / h / h;
    lambda_[i] = q < 1.0 ? kp[i] / h / (1.0 + std::sqrt(1.0 - q)) : h;
    k_[i] = kd[i] - lambda_[i];
    if (!(lambda_[i] > 0.0))
      throw InvalidArgument("kd", "with kp = " + detail::format_number(kp[i]) +
                                      " and kd = " + detail::format_number(kd[i]) + " at index " +
                                      std::to_string(i) +
                                      " the rate lambda ~ kp / kd underflows to 0 (no "
                                      "position feedback): the gains are too far apart");
  }
}

Eigen::Matrix2d Adaptive::point_mass(const VehicleParams& p, double L, double psi) {
  detail::require_positive("lookahead", L);
  detail::require_finite("psi", psi);
  const double c = std::cos(psi), sn = std::sin(psi);
  Eigen::Matrix2d R;
  R << c, -sn, sn, c;
  return R * Eigen::Vector2d(p.m11, p.m33 / L).asDiagonal() * R.transpose();
}

Eigen::Matrix2d Adaptive::point_mass_rate(const VehicleParams& p, double L, double psi, double r) {
  detail::require_positive("lookahead", L);
  detail::require_finite("psi", psi);
  detail::require_finite("r", r);
  const double c = std::cos(psi), sn = std::sin(psi);
  Eigen::Matrix2d R, J;
  R << c, -sn, sn, c;
  J << 0.0, 1.0, 1.0, 0.0;
  return r * (p.m11 - p.m33 / L) * R * J * R.transpose();
}

Adaptive::Regression Adaptive::regression(const State& s, const ReferencePoint& ref) const {
  const double psi = s[2], u = s[3], v = s[4], r = s[5];
  const double c = std::cos(psi), sn = std::sin(psi);
  const double L = L_;
  const detail::LookAheadPoint P = detail::look_ahead_point(s, ref, L, c, sn);
  Regression out;
  out.e_L = P.p - P.p_R;
  out.e_L_dot = P.p_dot - P.p_R_dot;
  out.s = out.e_L_dot + lambda_.cwiseProduct(out.e_L);
  const Vector2 pr_ddot = P.p_R_ddot - lambda_.cwiseProduct(out.e_L_dot);
  // Body components b = R^T p_r'' and sigma = R^T s.
  const double b1 = c * pr_ddot[0] + sn * pr_ddot[1], b2 = -sn * pr_ddot[0] + c * pr_ddot[1];
  const double s1 = c * out.s[0] + sn * out.s[1], s2 = -sn * out.s[0] + c * out.s[1];
  out.sigma = Vector2(s1, s2);
  // Velocities relative to the known current and its body rate (zero without one).
  const detail::BodyCurrent k(ref, c, sn, r);
  const double ur = u - k.u_k, vr = v - k.v_k;
  Regressor& Y = out.Y;
  Y.setZero();
  Y(0, kM11) = b1 - 0.5 * r * s2 + r * (v + L * r) - k.u_k_dot;
  Y(0, kM22) = -vr * r;
  Y(0, kXu) = ur;
  Y(0, kXuu) = ur * std::abs(ur);
  Y(0, kM33) = r * s2 / (2.0 * L);
  Y(0, kXI) = -c;
  Y(0, kYI) = -sn;
  Y(1, kM33) = (b2 + 0.5 * r * s1 - r * u - k.v_k_dot) / L;
  Y(1, kM11) = -0.5 * r * s1;
  Y(1, kM11MinusM22) = -ur * vr;
  Y(1, kNr) = r;
  Y(1, kNrr) = r * std::abs(r);
  Y(1, kKm11) = ur * r / L;
  Y(1, kKYv) = vr / L;
  Y(1, kKYvv) = vr * std::abs(vr) / L;
  Y(1, kKXI) = sn / L;
  Y(1, kKYI) = -c / L;
  // R^T K_s s with K_s = Kh M_p0 Kh: Kh s (inertial), to body, diag(m11, m33/L), back.
  const VehicleParams& p = params();
  const Vector2 ks(std::sqrt(k_[0]) * out.s[0], std::sqrt(k_[1]) * out.s[1]);
  const double q1 = p.m11 * (c * ks[0] + sn * ks[1]), q2 = p.m33 / L * (-sn * ks[0] + c * ks[1]);
  const Vector2 Ks(std::sqrt(k_[0]) * (c * q1 - sn * q2), std::sqrt(k_[1]) * (sn * q1 + c * q2));
  out.damping = Vector2(c * Ks[0] + sn * Ks[1], -sn * Ks[0] + c * Ks[1]);
  if (!(Y.allFinite() && out.s.allFinite() && out.damping.allFinite()))
    detail::diagnose_controller("AdaptiveInverseDynamicsController.regression", s, ref);
  return out;
}

Forces Adaptive::unlimited_forces(const State&, const ReferencePoint&) const {
  throw InvalidArgument("controller",
                        "AdaptiveInverseDynamicsController has internal states (the parameter "
                        "estimates): its forces need the time and the controller state "
                        "(forces(t, state, ref, controller_state))");
}

Forces Adaptive::unlimited_forces(double, const State& s, const ReferencePoint& ref,
                                  const double* xc) const {
  if (!xc)
    throw InvalidArgument("controller_state",
                          "AdaptiveInverseDynamicsController needs its parameter estimates");
  const Regression g = regression(s, ref);
  const Eigen::Map<const Theta> th(xc);
  const Vector2 tau = g.Y * th - g.damping;
  const double f[2] = {tau[0], tau[1]};
  detail::require_finite_result("AdaptiveInverseDynamicsController.forces", f, 2);
  return Forces{tau[0], tau[1]};
}

void Adaptive::initial_state(double, const State&, const ReferencePoint&, double* xc) const {
  const Theta th0 = theta(params());
  std::copy(th0.data(), th0.data() + kThetaSize, xc);
}

void Adaptive::check_state(const double* xc, const std::string& name) const {
  for (int i = 0; i < kThetaSize; ++i) {
    const double lo = bounds_.lower[i], hi = bounds_.upper[i];
    if (!(xc[i] >= lo && xc[i] <= hi))
      throw InvalidArgument(
          name, "estimate " + theta_names()[i] + " = " + detail::format_number(xc[i]) +
                    " is outside this controller's bounds [" + detail::format_number(lo) + ", " +
                    detail::format_number(hi) + "]");
  }
}

void Adaptive::state_derivatives(double, const State& s, const ReferencePoint& ref,
                                 const double* xc, double* xc_dot) const {
  const Regression g = regression(s, ref);
  const Theta w = -gamma_.cwiseProduct(g.Y.transpose() * g.sigma);
  for (int i = 0; i < kThetaSize; ++i) {
    const double lo = bounds_.lower[i], hi = bounds_.upper[i];
    // The layer [hi - eps, hi]; the outward rate vanishes at depth (1 - kBoundaryMargin) eps.
    const double eps = kBoundaryLayer * (hi - lo), ramp = (1.0 - kBoundaryMargin) * eps;
    double scale = 1.0;
    if (w[i] > 0.0 && xc[i] > hi - eps) scale = 1.0 - (xc[i] - (hi - eps)) / ramp;
    if (w[i] < 0.0 && xc[i] < lo + eps) scale = 1.0 - ((lo + eps) - xc[i]) / ramp;
    xc_dot[i] = scale * w[i];
  }
}

std::string Adaptive::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "AdaptiveInverseDynamicsController(" << params().repr()
     << ", kp=" << vector_repr(kp_.data(), 2) << ", kd=" << vector_repr(kd_.data(), 2)
     << ", lookahead=" << L_ << ", gamma=" << vector_repr(gamma_.data(), kThetaSize) << ", bounds=("
     << vector_repr(bounds_.lower.data(), kThetaSize) << ", "
     << vector_repr(bounds_.upper.data(), kThetaSize) << ")" << limits_.repr_arguments() << ")";
  return os.str();
}

}  // namespace auvtrack
