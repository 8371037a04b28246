#include <auvtrack/errors.hpp>
#include <auvtrack/path.hpp>

#include "curve_search.hpp"

#include <algorithm>
#include <array>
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

/// x in [0, period).
double wrap_positive(double x, double period) {
  double r = std::fmod(x, period);
  if (r < 0) r += period;
  return r >= period ? 0.0 : r;
}

/// F(theta) = int_0^theta sqrt(cos^2 u + cos^2 2u) du, the figure eight's arc length per
/// unit amplitude (its speed never vanishes: the integrand is >= sqrt(7/16)). A table of F
/// at 64 equal pieces of [0, 2 pi], each by the 16-point Gauss-Legendre rule (the integrand
/// is analytic with harmonics up to 4: on a piece of 0.098 rad the rule is exact to
/// rounding), and the same rule from the piece's start for a value in between.
class EightArc {
 public:
  static const EightArc& get() {
    static const EightArc arc;
    return arc;
  }
  static double speed(double th) {
    const double c = std::cos(th), c2 = std::cos(2 * th);
    return std::sqrt(c * c + c2 * c2);
  }
  double period() const { return table_[kPieces]; }
  double operator()(double th) const {
    const double k = std::floor(th / (2 * M_PI));
    const double r = th - k * 2 * M_PI;
    const int j = std::clamp(int(r / kWidth), 0, kPieces - 1);
    return k * period() + table_[j] + detail::integrate16(speed, j * kWidth, r);
  }
  /// The theta with F(theta) = f (F is increasing): safeguarded Newton in its piece.
  double inverse(double f) const {
    const double k = std::floor(f / period());
    const double r = f - k * period();
    const int j =
        std::clamp(int(std::upper_bound(table_.begin(), table_.end(), r) - table_.begin()) - 1, 0,
                   kPieces - 1);
    double a = j * kWidth, b = (j + 1) * kWidth;
    double th = a + (r - table_[j]) / (table_[j + 1] - table_[j]) * kWidth;
    for (int it = 0; it < 60; ++it) {
      const double g = table_[j] + detail::integrate16(speed, j * kWidth, th) - r;
      if (g > 0)
        b = th;
      else
        a = th;
      double next = th - g / speed(th);
      if (!(next >= a && next <= b)) next = 0.5 * (a + b);
      const bool done = std::abs(next - th) <= 1e-15 * kWidth;
      th = next;
      if (done) break;
    }
    return k * 2 * M_PI + th;
  }

 private:
  static constexpr int kPieces = 64;
  static constexpr double kWidth = 2 * M_PI / kPieces;
  EightArc() {
    table_[0] = 0.0;
    for (int j = 0; j < kPieces; ++j)
      table_[j + 1] = table_[j] + detail::integrate16(speed, j * kWidth, (j + 1) * kWidth);
  }
  std::array<double, kPieces + 1> table_{};
};

/// The figure eight as a curve of theta for the closest-point search.
struct EightCurve {
  double A;
  Eigen::Vector2d center;
  double sign;   // sign of the rate: the direction of travel in theta
  double phase;  // theta at t = 0
  detail::CurvePoint at(double th) const {
    const double s = std::sin(th), c = std::cos(th), s2 = std::sin(2 * th), c2 = std::cos(2 * th);
    return {center + Eigen::Vector2d(A * s, 0.5 * A * s2), Eigen::Vector2d(A * c, A * c2),
            Eigen::Vector2d(-A * s, -2 * A * s2)};
  }
  static double step(double) { return 2 * M_PI / 128; }
  static bool periodic() { return true; }
  static double lo() { return 0.0; }
  static double hi() { return 2 * M_PI; }
  static std::size_t samples() { return 256; }
  static double sample(std::size_t k) { return 2 * M_PI * double(k) / 256; }
  /// s [m] from the point at t = 0, along the travel.
  double arc(double th) const {
    const EightArc& F = EightArc::get();
    return sign * A * (F(th) - F(phase));
  }
};

std::string vec(const Eigen::Vector2d& p) {
  std::ostringstream os;
  os.precision(17);
  os << "(" << p[0] << ", " << p[1] << ")";
  return os.str();
}
}  // namespace

ClosestPoint Path::closest_point(double, double, std::optional<double>) const {
  throw InvalidArgument("path", repr() + " has no closest_point (only the built-in paths have)");
}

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

ClosestPoint Circle::closest_point(double x, double y, std::optional<double> s_guess) const {
  const Eigen::Vector2d q = detail::query_point(x, y, s_guess);
  const double sign = rate_ > 0 ? 1.0 : -1.0, R = radius_;
  // as evaluate() refuses path angles beyond kMaxPhase: a guess that far along is not
  // resolved to a point of the circle
  if (s_guess) detail::require_resolved("s_guess", *s_guess, detail::kMaxPhase * R, "m");
  const Eigen::Vector2d r = q - center_;
  // x - cx = R sin(theta), y - cy = R cos(theta); at the center every point is closest:
  // the guess's point, else the point at t = 0.
  const bool at_center = r[0] == 0.0 && r[1] == 0.0;
  double s;
  if (!s_guess) {
    const double th = at_center ? phase_ : std::atan2(r[0], r[1]);
    s = R * wrap_positive(sign * (th - phase_), 2 * M_PI);
  } else if (at_center) {
    s = *s_guess;
  } else {  // the copy of the closest point nearest to the guess
    const double th = std::atan2(r[0], r[1]);
    const double d = wrap_positive(sign * (th - phase_) - *s_guess / R + M_PI, 2 * M_PI) - M_PI;
    s = *s_guess + R * d;
  }
  const double th = phase_ + sign * s / R;
  const Eigen::Vector2d p = center_ + R * Eigen::Vector2d(std::sin(th), std::cos(th));
  const Eigen::Vector2d tangent = sign * Eigen::Vector2d(std::cos(th), -std::sin(th));
  return detail::closest_at(q, s, s / (R * std::abs(rate_)), p, tangent);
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

ClosestPoint FigureEight::closest_point(double x, double y, std::optional<double> s_guess) const {
  const Eigen::Vector2d q = detail::query_point(x, y, s_guess);
  const double sign = rate_ > 0 ? 1.0 : -1.0, A = amplitude_;
  if (s_guess) detail::require_resolved("s_guess", *s_guess, detail::kMaxPhase * A, "m");
  const EightCurve curve{A, center_, sign, phase_};
  const detail::ClosestSearch<EightCurve> search(curve, q);
  const EightArc& F = EightArc::get();
  double th;
  if (!s_guess) {
    // the copy of the global minimum one travel period or less after the point at t = 0
    th = search.global();
    th = phase_ + sign * wrap_positive(sign * (th - phase_), 2 * M_PI);
  } else {
    th = search.local(F.inverse(F(phase_) + sign * *s_guess / A));
  }
  double s = curve.arc(th);
  if (!s_guess && !(s < A * F.period())) s = 0.0;  // rounding at the end of the period
  const detail::CurvePoint cp = curve.at(th);
  return detail::closest_at(q, s, (th - phase_) / rate_, cp.p, sign * cp.d1);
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

ClosestPoint StraightLine::closest_point(double x, double y, std::optional<double> s_guess) const {
  const Eigen::Vector2d q = detail::query_point(x, y, s_guess);
  const Eigen::Vector2d dir(std::cos(heading_), std::sin(heading_));
  const double s = (q - start_).dot(dir);  // one minimum: the guess does not matter
  return detail::closest_at(q, s, s / speed_, start_ + s * dir, dir);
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
