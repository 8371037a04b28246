#include <auvtrack/errors.hpp>
#include <auvtrack/reference.hpp>
#include <auvtrack/simulator.hpp>  // time_grid

#include "angle.hpp"

#include <cmath>
#include <sstream>
#include <type_traits>

namespace auvtrack {

namespace {
using detail::kPi;

/// sigma of the paper formulation: +1 for omega <= 0 (clockwise, v_R > 0), -1 for omega > 0.
double sigma_of(double omega) { return omega > 0.0 ? -1.0 : 1.0; }

/// s = |v_R| = sqrt(max(v_P^2 - u_R^2, 0)) of the paper formulation.
double paper_s(double v_P, double u_R) { return std::sqrt(std::max(v_P * v_P - u_R * u_R, 0.0)); }

std::string num(double x) {
  std::ostringstream os;
  os.precision(12);
  os << x;
  return os.str();
}

/// The path direction atan2(y', x') of the table W the generator works on (the path's, or
/// that of the path velocity over the water), unwrapped onto the integrated beta (which only
/// selects the branch). A direction more than pi/2 away from beta means the path reversed:
/// its speed v_P passed through zero since the last evaluation (v_P = |(x', y')| never shows
/// the zero itself unless it is hit exactly).
double path_direction(const PathDerivatives& W, double beta, double t, bool over_water) {
  const double d = detail::remainder_2pi(std::atan2(W(1, 1), W(0, 1)) - beta);
  if (!(std::abs(d) < 0.5 * kPi))
    throw InfeasibleReference(t,
                              over_water ? "the path velocity over the water (x_R', y_R') - V_c "
                                           "reverses its direction: its speed reached zero at "
                                           "or before this time (the known current is as fast "
                                           "as the path, along it)"
                                         : "the path reverses its direction: its speed v_P "
                                           "reached zero at or before this time",
                              InfeasibleReference::Cause::Path);
  return beta + d;
}
}  // namespace

Formulation parse_formulation(const std::string& name) {
  if (name == "sideslip") return Formulation::Sideslip;
  if (name == "paper") return Formulation::Paper;
  throw InvalidArgument("formulation", "must be \"sideslip\" or \"paper\" (got \"" + name + "\")");
}

std::string to_string(Formulation f) { return f == Formulation::Sideslip ? "sideslip" : "paper"; }

ReferenceModel::ReferenceModel(const VehicleParams& params, PathPtr path, Formulation formulation,
                               CurrentPtr known_current)
    : vehicle_(params),
      path_(std::move(path)),
      formulation_(formulation),
      current_(std::move(known_current)) {
  params.validate_for_reference();
  if (!path_) throw InvalidArgument("path", "must not be null");
}

PathDerivatives ReferenceModel::over_water(double t, const PathDerivatives& D,
                                           CurrentDerivatives& C) const {
  // The path velocity over the water w = p_R' - V_k and its two derivatives, in the
  // columns 1..3 of a derivative table (column 0, the position, is not used).
  C = current_->derivatives(t);
  PathDerivatives W = D;
  W.rightCols<3>() -= C;
  if (!(W(0, 1) * W(0, 1) + W(1, 1) * W(1, 1) > 0.0))
    throw InfeasibleReference(t,
                              "the path speed over the water |(x_R', y_R') - V_c| is zero: the "
                              "known current is as fast as the path, along it",
                              InfeasibleReference::Cause::Path);
  return W;
}

PathKinematics ReferenceModel::kinematics(double t, const PathDerivatives& D) const {
  if (!current_) return PathKinematics::from(D, t);
  CurrentDerivatives C;
  return PathKinematics::from(over_water(t, D, C), t);
}

double ReferenceModel::gamma_rate(double t, double g, const PathKinematics& k,
                                  double* gamma_ddot) const {
  return gamma_rate(t, g, std::cos(g), std::sin(g), k, gamma_ddot);
}

double ReferenceModel::gamma_rate(double t, double g, double cg, double sg, const PathKinematics& k,
                                  double* gamma_ddot) const {
  const VehicleParams& p = vehicle_.params();
  if (!(cg > 0.0))
    throw InfeasibleReference(t, "u_R = v_P cos(gamma) reached zero (gamma = " + num(g) +
                                     " rad): the vehicle cannot move forward along the path");
  const double v = k.v_P, vd = k.v_P_dot, w = k.omega;
  const double dm = p.m11 - p.m22;
  const double num_ =
      p.m11 * v * cg * w + p.m22 * vd * sg + p.Yv * v * sg + p.Yvv * v * v * sg * std::abs(sg);
  const double den = dm * v * cg;
  const double gd = num_ / den;
  if (gamma_ddot) {
    const double vdd = k.v_P_ddot, wd = k.omega_dot;
    const double num_dot =
        p.m11 * (vd * cg * w - v * sg * gd * w + v * cg * wd) + p.m22 * (vdd * sg + vd * cg * gd) +
        p.Yv * (vd * sg + v * cg * gd) +
        p.Yvv * (2.0 * v * vd * sg * std::abs(sg) + 2.0 * v * v * std::abs(sg) * cg * gd);
    const double den_dot = dm * (vd * cg - v * sg * gd);
    *gamma_ddot = (num_dot - gd * den_dot) / den;
  }
  return gd;
}

namespace {
/// The paper formulation's integrated u_R must stay > 0.
void require_forward_surge(double t, double u) {
  if (!(u > 0.0))
    throw InfeasibleReference(t, "u_R reached zero (u_R = " + num(u) +
                                     " m/s): the vehicle cannot move forward along the path");
}
}  // namespace

double ReferenceModel::paper_u_R_rate(double t, double u, const PathKinematics& k) const {
  const VehicleParams& p = vehicle_.params();
  require_forward_surge(t, u);
  const double v = k.v_P, vd = k.v_P_dot, w = k.omega;
  const double sigma = sigma_of(w);
  const double s = paper_s(v, u);
  return (-p.m22 * v * vd - sigma * p.m11 * u * w * s + p.m11 * u * u * vd / v - p.Yv * s * s -
          p.Yvv * s * s * s) /
         ((p.m11 - p.m22) * u);
}

double ReferenceModel::gamma_of(double t, const ReferenceState& z, const PathKinematics& k) const {
  if (formulation_ == Formulation::Sideslip) return z[0];
  const double u = z[0];
  require_forward_surge(t, u);
  return std::atan2(sigma_of(k.omega) * paper_s(k.v_P, u), u);
}

double ReferenceModel::quasi_steady_gamma(double t) const {
  const VehicleParams& p = vehicle_.params();
  const PathKinematics k = kinematics(t, path_->evaluate(t));
  const double v = k.v_P, vd = k.v_P_dot, w = k.omega;
  // f(g) = numerator of gamma'(g); f(+-pi/2) = +-C.
  auto f = [&](double g) {
    const double sg = std::sin(g);
    return p.m11 * v * std::cos(g) * w + (p.m22 * vd + p.Yv * v) * sg +
           p.Yvv * v * v * sg * std::abs(sg);
  };
  auto df = [&](double g) {
    const double sg = std::sin(g), cg = std::cos(g);
    return -p.m11 * v * sg * w + (p.m22 * vd + p.Yv * v) * cg +
           2.0 * p.Yvv * v * v * std::abs(sg) * cg;
  };
  const double C = p.m22 * vd + p.Yv * v + p.Yvv * v * v;
  if (!(C > 0.0))
    throw InfeasibleReference(t,
                              "no quasi-steady side-slip angle on (-pi/2, pi/2): the path "
                              "decelerates too fast (v_P' = " +
                                  num(vd) + " m/s^2)");
  double lo = -kPi / 2, hi = kPi / 2;  // f(lo) < 0 < f(hi)
  double g = 0.0;
  for (int it = 0; it < 200; ++it) {
    const double fg = f(g);
    if (fg == 0.0) break;
    if (fg < 0.0)
      lo = g;
    else
      hi = g;
    const double d = df(g);
    double next = (d != 0.0) ? g - fg / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - g) <= 1e-16 * (1.0 + std::abs(g)) || hi - lo <= 1e-16) {
      g = next;
      break;
    }
    g = next;
  }
  if (!(std::cos(g) > 0.0))
    throw InfeasibleReference(t, "the quasi-steady side-slip angle is not in (-pi/2, pi/2)");
  return g;
}

ReferenceState ReferenceModel::initial_state(double t0, const ReferenceStart& start) const {
  detail::require_time("t0", t0);
  if (start.gamma0 && start.u_R0)
    throw InvalidArgument("gamma0, u_R0", "give at most one of gamma0 and u_R0");
  CurrentDerivatives C;
  const PathDerivatives D = path_->evaluate(t0);
  const PathDerivatives W = current_ ? over_water(t0, D, C) : D;
  const PathKinematics k = PathKinematics::from(W, t0);
  const double beta0 = std::atan2(W(1, 1), W(0, 1));
  const double v = k.v_P;
  if (start.gamma0) {
    detail::require_finite("gamma0", *start.gamma0);
    if (!(std::abs(*start.gamma0) < kPi / 2))
      throw InvalidArgument("gamma0",
                            "must satisfy |gamma0| < pi/2 (u_R > 0), got " + num(*start.gamma0));
  }
  if (start.u_R0) {
    detail::require_finite("u_R0", *start.u_R0);
    if (!(*start.u_R0 > 0.0 && *start.u_R0 <= v))
      throw InvalidArgument(
          "u_R0", "must satisfy 0 < u_R0 <= v_P(t0) = " + num(v) + " m/s, got " + num(*start.u_R0));
  }
  if (formulation_ == Formulation::Sideslip) {
    double g;
    if (start.gamma0)
      g = *start.gamma0;
    else if (start.u_R0)
      g = sigma_of(k.omega) * std::acos(*start.u_R0 / v);
    else
      g = quasi_steady_gamma(t0);
    return ReferenceState(g, beta0);
  }
  double u;
  if (start.u_R0)
    u = *start.u_R0;
  else if (start.gamma0)
    u = v * std::cos(*start.gamma0);
  else
    u = v * std::cos(quasi_steady_gamma(t0));
  const double s = paper_s(v, u);
  if (!(s > 1e-12 * v))
    throw InvalidArgument("formulation",
                          "the \"paper\" formulation cannot start with u_R = v_P (s = 0, e.g. "
                          "omega(t0) = 0): u_R = v_P is a spurious invariant solution of its u_R "
                          "equation; use formulation=\"sideslip\"");
  return ReferenceState(u, beta0);
}

void ReferenceModel::check_solution(double t, const ReferenceState& z) const {
  if (formulation_ != Formulation::Paper) return;
  const PathKinematics k = kinematics(t, path_->evaluate(t));
  // u_R = v_P (s = 0) is an invariant of the paper's u_R equation but, while omega != 0,
  // not the solution: there ds/dt = m11 u_R |omega| / (m22 - m11) > 0, the true s leaves
  // zero at once. Near a curvature sign change the true u_R comes within ~6e-9 relative
  // (1.8e-9 m/s on the figure-eight) of v_P, below the default tolerance; a solution
  // that lands on u_R >= v_P stays there (gamma = v_R = 0 from then on). Checked on accepted
  // solutions only: trial states of the solver (Newton iterates, Jacobian perturbations) may cross
  // u_R = v_P harmlessly.
  if (z[0] >= k.v_P && k.omega != 0.0)
    throw InfeasibleReference(t,
                              "the \"paper\" formulation is on its spurious branch u_R = "
                              "v_P (s = 0) while the path turns (omega = " +
                                  num(k.omega) +
                                  " rad/s): it cannot leave it; use formulation=\"sideslip\" "
                                  "(or a much tighter rtol)");
}

ReferenceState ReferenceModel::derivatives(double t, const ReferenceState& z) const {
  CurrentDerivatives C;
  const PathDerivatives D = path_->evaluate(t);
  const PathDerivatives W = current_ ? over_water(t, D, C) : D;
  const PathKinematics k = PathKinematics::from(W, t);
  path_direction(W, z[1], t, current_ != nullptr);  // throws if the path reversed
  if (formulation_ == Formulation::Sideslip) return ReferenceState(gamma_rate(t, z[0], k), k.omega);
  return ReferenceState(paper_u_R_rate(t, z[0], k), k.omega);
}

ReferencePoint ReferenceModel::evaluate(double t, const ReferenceState& z,
                                        ReferenceState* rate) const {
  CurrentDerivatives C;
  const PathDerivatives D = path_->evaluate(t);
  const PathDerivatives W = current_ ? over_water(t, D, C) : D;
  const PathKinematics k = PathKinematics::from(W, t);
  const double g = gamma_of(t, z, k);
  const double cg = std::cos(g), sg = std::sin(g);
  double gdd = 0.0;
  const double gd = gamma_rate(t, g, cg, sg, k, &gdd);
  ReferencePoint p;
  p.t = t;
  p.x = D(0, 0);
  p.y = D(1, 0);
  p.x_dot = D(0, 1);
  p.y_dot = D(1, 1);
  p.x_ddot = D(0, 2);
  p.y_ddot = D(1, 2);
  p.gamma = g;
  p.gamma_dot = gd;
  // The integrated beta only selects the branch (continuous, never wrapped); its value is
  // the exact path direction, so that psi_R = beta - gamma is consistent with (x_R', y_R')
  // to rounding (else the controllers see a spurious error of the solver's size in beta
  // and miss the open-loop forces at zero error by ~1e-6 relative).
  p.beta = path_direction(W, z[1], t, current_ != nullptr);
  p.psi = p.beta - g;
  p.v_P = k.v_P;
  p.v_P_dot = k.v_P_dot;
  p.omega = k.omega;
  p.omega_dot = k.omega_dot;
  if (formulation_ == Formulation::Sideslip) {
    p.u = k.v_P * cg;
    p.v = k.v_P * sg;
  } else {
    // The integrated u_R, capped at v_P: an overshoot by the solver's error reads as
    // u_R = v_P, v_R = 0, so that |(u_R, v_R)| = v_P (to rounding) in every case.
    p.u = std::min(z[0], k.v_P);
    p.v = sigma_of(k.omega) * paper_s(k.v_P, z[0]);
  }
  p.r = k.omega - gd;
  p.u_dot = k.v_P_dot * cg - k.v_P * sg * gd;
  p.v_dot = k.v_P_dot * sg + k.v_P * cg * gd;
  p.r_dot = k.omega_dot - gdd;
  const Forces f = vehicle_.raw_inverse_dynamics(p.u, p.v, p.r, p.u_dot, p.r_dot);
  p.F_u = f.F_u;
  p.F_r = f.F_r;
  if (current_) {
    p.V_cx = C(0, 0);
    p.V_cy = C(1, 0);
    p.V_cx_dot = C(0, 1);
    p.V_cy_dot = C(1, 1);
  }
  if (rate) {
    (*rate)[0] = formulation_ == Formulation::Sideslip ? gd : paper_u_R_rate(t, z[0], k);
    (*rate)[1] = k.omega;
  }
  return p;
}

ReferenceGenerator::ReferenceGenerator(const VehicleParams& params, PathPtr path,
                                       Formulation formulation, const ReferenceStart& start,
                                       double t0, const SolverOptions& options,
                                       CurrentPtr known_current)
    : model_(params, std::move(path), formulation, std::move(known_current)), t0_(t0) {
  z0_ = model_.initial_state(t0, start);
  integrator_ = std::make_unique<Integrator>(
      2,
      [this](double t, const double* y, double* ydot) {
        Eigen::Map<ReferenceState> out(ydot);
        out = model_.derivatives(t, Eigen::Map<const ReferenceState>(y));
      },
      options);
  integrator_->reset(t0_, z0_.data());
}

ReferenceGenerator::~ReferenceGenerator() = default;

ReferencePoint ReferenceGenerator::at(double t) { return at(t, t); }

ReferencePoint ReferenceGenerator::at(double t, double stop_time) {
  detail::require_time("t", t);
  if (t < t0_) throw InvalidArgument("t", "must be >= t0 = " + num(t0_) + " (got " + num(t) + ")");
  if (t < integrator_->time()) integrator_->reset(t0_, z0_.data());
  ReferenceState z;
  integrator_->advance(t, z.data(), stop_time);
  model_.check_solution(t, z);
  const ReferencePoint p = model_.evaluate(t, z);
  // Every field is a double (checked below): the point is finite or an error, never a result.
  static_assert(std::is_standard_layout_v<ReferencePoint> &&
                sizeof(ReferencePoint) % sizeof(double) == 0);
  detail::require_finite_result("ReferenceGenerator.at", &p.t,
                                sizeof(ReferencePoint) / sizeof(double));
  return p;
}

void ReferenceGenerator::sample(double t_end, double dt,
                                const std::function<void(const ReferencePoint&)>& sink) {
  if (!sink) throw InvalidArgument("sink", "must be callable");
  const std::vector<double> grid = time_grid(t0_, t_end, dt);
  for (double t : grid) sink(at(t, grid.back()));
}

std::vector<ReferencePoint> ReferenceGenerator::sample(double t_end, double dt) {
  std::vector<ReferencePoint> out;
  out.reserve(time_grid_size(t0_, t_end, dt));
  sample(t_end, dt, [&out](const ReferencePoint& p) { out.push_back(p); });
  return out;
}

}  // namespace auvtrack
