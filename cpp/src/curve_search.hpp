#pragma once
/// @file curve_search.hpp
/// Private numerics of the paths (path.cpp, waypoint_path.cpp): Gauss-Legendre quadrature
/// and the closest point of a parameterized planar curve X(theta) to a query point q.
///
/// A Curve (template argument) provides
///   CurvePoint at(double theta)   X, X' and X'' with respect to theta;
///   double step(double theta)     a sampling step near theta: no two stationary points
///                                 of |X - q| closer than this are resolved;
///   bool periodic(), double lo(), double hi()
///                                 the parameter interval (periodic: any theta is valid,
///                                 period hi - lo; open: theta in [lo, hi]);
///   std::size_t samples(), double sample(std::size_t k)
///                                 the grid of the global search, increasing, covering
///                                 [lo, hi) (periodic) or [lo, hi] (open, both ends);
///   double arc(double theta)      the arc length at theta (any monotone function of it).

#include <auvtrack/errors.hpp>
#include <auvtrack/path.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

namespace auvtrack::detail {

/// The n-point Gauss-Legendre rule on [-1, 1]: nodes by Newton's method on the Legendre
/// polynomial P_n (to rounding), weights 2 / ((1 - x^2) P_n'(x)^2). Exact for polynomials
/// of degree <= 2n - 1.
template <int N>
struct GaussLegendreRule {
  std::array<double, N> x{}, w{};
  GaussLegendreRule() {
    for (int i = 0; i < N; ++i) {
      double z = std::cos(M_PI * (i + 0.75) / (N + 0.5)), dp = 1.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = z;  // P_0, P_1
        for (int k = 2; k <= N; ++k) {
          const double pk = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = pk;
        }
        dp = N * (z * p1 - p0) / (z * z - 1.0);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) <= 1e-17) break;
      }
      x[i] = z;
      w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
  }
};

/// The 16-point rule (exact to degree 31), built once.
inline const GaussLegendreRule<16>& gauss_legendre16() {
  static const GaussLegendreRule<16> rule;
  return rule;
}

/// The integral of f over [a, b] by the 16-point Gauss-Legendre rule.
template <class F>
double integrate16(const F& f, double a, double b) {
  const auto& g = gauss_legendre16();
  const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
  double sum = 0.0;
  for (int i = 0; i < 16; ++i) sum += g.w[i] * f(mid + half * g.x[i]);
  return sum * half;
}

/// The query point of closest_point, checked (x, y and s_guess finite).
inline Eigen::Vector2d query_point(double x, double y, const std::optional<double>& s_guess) {
  require_finite("x", x);
  require_finite("y", y);
  if (s_guess) require_finite("s_guess", *s_guess);
  return {x, y};
}

/// The ClosestPoint of query q at the path point p (arc length s, time t) whose direction
/// of travel is `tangent` (any length).
inline ClosestPoint closest_at(const Eigen::Vector2d& q, double s, double t,
                               const Eigen::Vector2d& p, const Eigen::Vector2d& tangent) {
  ClosestPoint c;
  c.s = s;
  c.t = t;
  c.x_p = p[0];
  c.y_p = p[1];
  c.tangent_angle = std::atan2(tangent[1], tangent[0]);
  const Eigen::Vector2d r = q - p;
  c.cross_track = (tangent[0] * r[1] - tangent[1] * r[0]) / tangent.norm();
  return c;
}

/// Golden-section search for the minimum of f on [a, b] until the bracket is below tol;
/// returns the bracket's best point and leaves the final bracket in a, b.
template <class F>
double golden_section_min(const F& f, double& a, double& b, double tol, int max_iterations = 100) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < max_iterations && b - a > tol; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = f(x2);
    }
  }
  return f1 < f2 ? x1 : x2;
}

/// X, X', X'' of a curve at one parameter value.
struct CurvePoint {
  Eigen::Vector2d p, d1, d2;
};

/// The closest-point search of one query point q on one curve.
template <class Curve>
class ClosestSearch {
 public:
  ClosestSearch(const Curve& curve, const Eigen::Vector2d& q) : c_(curve), q_(q) {}

  /// The parameter of the global closest point (periodic curves: in [lo, hi)). Every
  /// local minimum of the sampled squared distance is refined in its two neighbouring
  /// sample intervals; the smallest wins.
  double global() const {
    const std::size_t n = c_.samples();
    const bool per = c_.periodic();
    auto theta = [&](std::ptrdiff_t k) {  // periodic: k may step past either end
      const std::ptrdiff_t nn = std::ptrdiff_t(n);
      if (!per) return c_.sample(std::size_t(std::clamp<std::ptrdiff_t>(k, 0, nn - 1)));
      const std::ptrdiff_t wrapped = ((k % nn) + nn) % nn;
      const double shift = double((k - wrapped) / nn) * (c_.hi() - c_.lo());
      return c_.sample(std::size_t(wrapped)) + shift;
    };
    double best_theta = c_.sample(0), best_d2 = std::numeric_limits<double>::infinity();
    double prev = dist2(theta(per ? -1 : 0)), cur = dist2(theta(0));
    for (std::size_t k = 0; k < n; ++k) {
      const bool last = k + 1 == n;
      const double next = (!per && last) ? std::numeric_limits<double>::infinity()
                                         : dist2(theta(std::ptrdiff_t(k) + 1));
      const bool first_open = !per && k == 0;
      if (cur <= next && (first_open || cur <= prev)) {
        const double a = theta(std::ptrdiff_t(k) - 1), b = theta(std::ptrdiff_t(k) + 1);
        const double th = minimize_on(a, b);
        const double d2 = dist2(th);
        if (d2 < best_d2) {
          best_d2 = d2;
          best_theta = th;
        }
      }
      prev = cur;
      cur = next;
    }
    if (per) return wrap(best_theta);
    // An open curve's end as such (the refinement stops within rounding of it).
    for (double end : {c_.lo(), c_.hi()})
      if (dist2(end) <= best_d2 * (1 + 1e-14)) {
        best_d2 = dist2(end);
        best_theta = end;
      }
    return best_theta;
  }

  /// The parameter of the local minimum of the distance nearest (in arc length) to the
  /// parameter guess: downhill from the guess to the first stationary point, then uphill
  /// no further than that, in case a minimum beyond a maximum is nearer. Periodic curves:
  /// theta is not wrapped (the branch of the guess).
  double local(double guess) const {
    if (!c_.periodic()) guess = std::clamp(guess, c_.lo(), c_.hi());
    const double f0 = slope(guess);
    if (f0 == 0.0) return guess;
    const double dir = f0 < 0.0 ? 1.0 : -1.0;  // downhill
    // Downhill over at most one period (or the whole open interval) always meets a minimum.
    const double down = scan(guess, dir, f0, c_.hi() - c_.lo(), /*stationary_points=*/1);
    const double limit = std::abs(down - guess);
    const double up = scan(guess, -dir, f0, limit, /*stationary_points=*/2);
    if (std::isnan(up)) return down;
    const double sg = c_.arc(guess);
    return std::abs(c_.arc(up) - sg) < std::abs(c_.arc(down) - sg) ? up : down;
  }

  double dist2(double th) const { return (c_.at(th).p - q_).squaredNorm(); }

 private:
  /// d/dtheta of |X - q|^2 / 2, and its derivative.
  double slope(double th) const {
    const CurvePoint cp = c_.at(th);
    return (cp.p - q_).dot(cp.d1);
  }

  double wrap(double th) const {
    const double period = c_.hi() - c_.lo();
    double r = std::fmod(th - c_.lo(), period);
    if (r < 0) r += period;
    if (r >= period) r = 0.0;
    return c_.lo() + r;
  }

  /// From `from` in direction dir, the `stationary_points`-th sign change of the slope
  /// (1: the first, the minimum when going downhill; 2: past the maximum, the minimum
  /// beyond it) within `reach` in theta, refined; an open end reached while going downhill
  /// counts as a minimum. NaN if none.
  double scan(double from, double dir, double f_from, double reach, int stationary_points) const {
    const bool per = c_.periodic();
    double a = from, fa = f_from;
    int changes = 0;
    for (int it = 0; it < 1000000; ++it) {
      const double moved = std::abs(a - from);
      if (moved >= reach) return std::numeric_limits<double>::quiet_NaN();
      double b = a + dir * std::min(c_.step(a), reach - moved);
      bool at_end = false;
      if (!per && (b <= c_.lo() || b >= c_.hi())) {
        b = std::clamp(b, c_.lo(), c_.hi());
        at_end = true;
      }
      if (b == a) {  // sitting on an open end
        return (changes + 1 == stationary_points && fa * dir < 0)
                   ? a
                   : std::numeric_limits<double>::quiet_NaN();
      }
      const double fb = slope(b);
      if ((fa < 0) != (fb < 0) || fb == 0.0) {
        ++changes;
        if (changes == stationary_points) {
          // a minimum: the slope goes from negative to positive in increasing theta
          return root(std::min(a, b), std::max(a, b));
        }
      }
      if (at_end) {
        // The open end: a minimum if the distance still decreases towards it.
        if (changes + 1 == stationary_points && fb * dir < 0) return b;
        return std::numeric_limits<double>::quiet_NaN();
      }
      a = b;
      fa = fb;
    }
    return std::numeric_limits<double>::quiet_NaN();
  }

  /// The zero of the slope in [a, b] (slope(a) <= 0 <= slope(b)): Newton, with bisection
  /// whenever Newton leaves the bracket or does not halve it.
  double root(double a, double b) const {
    double fa = slope(a);
    if (fa == 0.0) return a;
    double th = 0.5 * (a + b);
    for (int it = 0; it < 200; ++it) {
      const CurvePoint cp = c_.at(th);
      const Eigen::Vector2d r = cp.p - q_;
      const double f = r.dot(cp.d1), df = cp.d1.squaredNorm() + r.dot(cp.d2);
      if (f == 0.0) return th;
      if ((f < 0) == (fa < 0)) {
        a = th;
        fa = f;
      } else {
        b = th;
      }
      double next = th - f / df;
      if (!(df > 0) || !(next > a && next < b)) next = 0.5 * (a + b);
      const double tol = 4 * std::numeric_limits<double>::epsilon() *
                         std::max({std::abs(th), b - a, std::abs(c_.hi() - c_.lo())});
      if (std::abs(next - th) <= tol || b - a <= tol) return next;
      th = next;
    }
    return th;
  }

  /// The minimum of the squared distance on [a, b]: bracketed Newton when the slope
  /// changes sign from negative to positive, else golden-section search polished by
  /// Newton steps that stay inside [a, b] (a minimum at an open end, or a degenerate one).
  double minimize_on(double a, double b) const {
    const double fa = slope(a), fb = slope(b);
    if (fa <= 0 && fb >= 0) return root(a, b);
    double th = golden_section_min([this](double x) { return dist2(x); }, a, b,
                                   1e-15 * std::max(1.0, std::abs(a)));
    const double lo = a - 4 * (b - a), hi = b + 4 * (b - a);
    for (int it = 0; it < 5; ++it) {
      const CurvePoint cp = c_.at(th);
      const Eigen::Vector2d r = cp.p - q_;
      const double df = cp.d1.squaredNorm() + r.dot(cp.d2);
      if (!(df > 0)) break;
      const double next = th - r.dot(cp.d1) / df;
      if (!(next >= lo && next <= hi) || (!c_.periodic() && (next < c_.lo() || next > c_.hi())))
        break;
      th = next;
    }
    return th;
  }

  const Curve& c_;
  Eigen::Vector2d q_;
};

}  // namespace auvtrack::detail
