#include <auvtrack/errors.hpp>
#include <auvtrack/path.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace auvtrack {

namespace {
void require_nonzero_rate(double rate) {
  detail::require_finite("rate", rate);
  if (rate == 0.0)
    throw InvalidArgument("rate", "must be non-zero (a negative rate reverses the direction)");
}
void require_finite_point(const char* name, const Eigen::Vector2d& p) {
  if (!p.allFinite()) throw InvalidArgument(name, "must be finite");
}
/// Largest entry of a derivative table the path kinematics can square: v_P^2 and the
/// curvature's products of two entries must not overflow (sqrt(DBL_MAX) ~ 1.3e154).
constexpr double kMaxPathScale = 1e150;

/// A periodic path's size times its rate's powers up to the third (its largest derivative
/// entry, up to a constant factor) must stay below kMaxPathScale.
void require_path_scale(const char* name, double size, double rate) {
  const double w = std::max(1.0, std::abs(rate));
  if (!(size * w * w * w <= kMaxPathScale)) {
    std::ostringstream os;
    os << "times max(1, |rate|)^3 must be <= " << kMaxPathScale
       << " (products of the path's derivatives would overflow), got " << name << " = " << size
       << ", rate = " << rate;
    throw InvalidArgument(name, os.str());
  }
}

/// theta = rate t + phase, with t checked and theta's precision checked.
double path_angle(double rate, double t, double phase) {
  detail::require_time("t", t);
  const double th = rate * t + phase;
  detail::require_resolved("theta = rate t + phase", th, detail::kMaxPhase, "rad");
  return th;
}

std::string vec(const Eigen::Vector2d& p) {
  std::ostringstream os;
  os.precision(17);
  os << "(" << p[0] << ", " << p[1] << ")";
  return os.str();
}
}  // namespace

Circle::Circle(double radius, double rate, const Eigen::Vector2d& center, double phase)
    : radius_(radius), rate_(rate), center_(center), phase_(phase) {
  detail::require_positive("radius", radius);
  require_nonzero_rate(rate);
  require_finite_point("center", center);
  detail::require_resolved("phase", phase, detail::kMaxPhase, "rad");
  require_path_scale("radius", radius, rate);
}

PathDerivatives Circle::evaluate(double t) const {
  const double th = path_angle(rate_, t, phase_), w = rate_, R = radius_;
  const double s = std::sin(th), c = std::cos(th);
  PathDerivatives d;
  d << center_[0] + R * s, R * w * c, -R * w * w * s, -R * w * w * w * c, center_[1] + R * c,
      -R * w * s, -R * w * w * c, R * w * w * w * s;
  detail::require_finite_result("Circle.evaluate", d.data(), 8);
  return d;
}

std::string Circle::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "Circle(radius=" << radius_ << ", rate=" << rate_ << ", center=" << vec(center_)
     << ", phase=" << phase_ << ")";
  return os.str();
}

FigureEight::FigureEight(double amplitude, double rate, const Eigen::Vector2d& center, double phase)
    : amplitude_(amplitude), rate_(rate), center_(center), phase_(phase) {
  detail::require_positive("amplitude", amplitude);
  require_nonzero_rate(rate);
  require_finite_point("center", center);
  detail::require_resolved("phase", phase, detail::kMaxPhase, "rad");
  require_path_scale("amplitude", 4.0 * amplitude, rate);
}

PathDerivatives FigureEight::evaluate(double t) const {
  // y = A sin(th) cos(th) = (A/2) sin(2 th)
  const double th = path_angle(rate_, t, phase_), w = rate_, A = amplitude_;
  const double s = std::sin(th), c = std::cos(th);
  const double s2 = std::sin(2 * th), c2 = std::cos(2 * th);
  PathDerivatives d;
  d << center_[0] + A * s, A * w * c, -A * w * w * s, -A * w * w * w * c, center_[1] + 0.5 * A * s2,
      A * w * c2, -2 * A * w * w * s2, -4 * A * w * w * w * c2;
  detail::require_finite_result("FigureEight.evaluate", d.data(), 8);
  return d;
}

std::string FigureEight::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "FigureEight(amplitude=" << amplitude_ << ", rate=" << rate_ << ", center=" << vec(center_)
     << ", phase=" << phase_ << ")";
  return os.str();
}

StraightLine::StraightLine(const Eigen::Vector2d& start, double heading, double speed)
    : start_(start), heading_(heading), speed_(speed) {
  require_finite_point("start", start);
  detail::require_resolved("heading", heading, detail::kMaxPhase, "rad");
  detail::require_positive("speed", speed);
  if (!(speed <= kMaxPathScale))
    throw InvalidArgument("speed", "must be <= " + detail::exact(kMaxPathScale) +
                                       " m/s (v_P^2 would overflow), got " + detail::exact(speed));
}

PathDerivatives StraightLine::evaluate(double t) const {
  detail::require_time("t", t);
  const double c = std::cos(heading_), s = std::sin(heading_);
  PathDerivatives d;
  d << start_[0] + speed_ * t * c, speed_ * c, 0, 0, start_[1] + speed_ * t * s, speed_ * s, 0, 0;
  detail::require_finite_result("StraightLine.evaluate", d.data(), 8);
  return d;
}

std::string StraightLine::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "StraightLine(start=" << vec(start_) << ", heading=" << heading_ << ", speed=" << speed_
     << ")";
  return os.str();
}

FunctionPath::FunctionPath(Function fn, std::string description)
    : fn_(std::move(fn)), description_(std::move(description)) {
  if (!fn_) throw InvalidArgument("fn", "must be callable");
}

PathDerivatives FunctionPath::evaluate(double t) const {
  detail::require_time("t", t);
  PathDerivatives d = fn_(t);
  if (!d.allFinite()) {
    std::ostringstream os;
    os << "returned non-finite values at t = " << t;
    throw InvalidArgument(description_, os.str());
  }
  return d;
}

PathKinematics PathKinematics::from(const PathDerivatives& d, double t) {
  const double xd = d(0, 1), xdd = d(0, 2), xddd = d(0, 3);
  const double yd = d(1, 1), ydd = d(1, 2), yddd = d(1, 3);
  const double v2 = xd * xd + yd * yd;
  const double v = std::sqrt(v2);
  if (!(v > 0.0))
    throw InfeasibleReference(t, "the path speed v_P is zero", InfeasibleReference::Cause::Path);
  PathKinematics k;
  k.v_P = v;
  k.v_P_dot = (xd * xdd + yd * ydd) / v;
  k.v_P_ddot = (xdd * xdd + ydd * ydd + xd * xddd + yd * yddd - k.v_P_dot * k.v_P_dot) / v;
  k.omega = (xd * ydd - yd * xdd) / v2;
  k.omega_dot = (xd * yddd - yd * xddd) / v2 - 2.0 * k.omega * k.v_P_dot / v;
  const double values[] = {k.v_P, k.v_P_dot, k.v_P_ddot, k.omega, k.omega_dot};
  if (!detail::all_finite(values, 5)) {
    std::ostringstream os;
    os << "its derivatives at t = " << t
       << " give non-finite kinematics (v_P, v_P', v_P'', omega, omega'): the entries of its "
          "derivative table are too large (products of two must not overflow) or its speed "
          "too small";
    // NonFiniteValue: inside a right-hand side CVODE retries with a smaller step and ends
    // with a SolverError if it cannot get past.
    throw NonFiniteValue("path", os.str());
  }
  return k;
}

}  // namespace auvtrack
