#pragma once
/// @file path.hpp
/// Reference paths (paper eq. 3-8; docs/theory.md#paths).
///
/// A path gives (x_R(t), y_R(t)) and its time derivatives up to third order as a 2x4
/// table D = [[x, x', x'', x'''], [y, y', y'', y''']]. From it, PathKinematics computes
///
///     v_P    = |(x', y')|
///     v_P'   = (x' x'' + y' y'') / v_P
///     v_P''  = (x''^2 + y''^2 + x' x''' + y' y''' - v_P'^2) / v_P
///     omega  = (x' y'' - y' x'') / v_P^2
///     omega' = (x' y''' - y' x''') / v_P^2 - 2 omega v_P' / v_P
///
/// Built-in families, theta = rate t + phase:
///   Circle:      x = cx + R sin(theta),  y = cy + R cos(theta)   (clockwise for rate > 0)
///   FigureEight: x = cx + A sin(theta),  y = cy + A sin(theta) cos(theta)
///   StraightLine: (x, y) = start + speed t (cos heading, sin heading)
///   WaypointPath: an interpolating spline through waypoints, travelled at constant speed
///
/// Closest point (Path::closest_point): s is the arc length [m] from the path point at
/// t = 0, increasing in the direction of travel; cross_track is positive to the LEFT of
/// the direction of travel, (p - p_path) . (-sin a, cos a) with a the tangent angle.

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace auvtrack {

/// [[x, x', x'', x'''], [y, y', y'', y''']] in m, m/s, m/s^2, m/s^3.
using PathDerivatives = Eigen::Matrix<double, 2, 4>;

/// The point of a path closest to a query point (x, y).
struct ClosestPoint {
  double s = 0;              ///< arc length [m] from the point at t = 0, along the travel
  double t = 0;              ///< the path time [s] of that point
  double cross_track = 0;    ///< signed distance [m], positive to the left of the travel
  double x_p = 0, y_p = 0;   ///< the point [m]
  double tangent_angle = 0;  ///< atan2(y', x') there [rad], in (-pi, pi]
};

/// A smooth (at least C^3) planar path, immutable.
class Path {
 public:
  virtual ~Path() = default;
  /// The derivative table at time t [s].
  virtual PathDerivatives evaluate(double t) const = 0;
  virtual std::string repr() const = 0;
  /// The point of the path closest to (x, y) [m]. Without s_guess: the global closest
  /// point (periodic paths: s in [0, one period's length)). With s_guess [m]: the local
  /// minimum of the distance nearest to the arc length s_guess (safeguarded Newton on the
  /// distance's derivative; periodic paths: s not wrapped, on the branch of the guess),
  /// as a guidance law following a moving point needs (Circle, FigureEight: |s_guess|
  /// below 2^32 radius or amplitude, where double precision still resolves the point,
  /// else InvalidArgument("s_guess", ...)). The default throws
  /// InvalidArgument("path", ...): a path without closest_point.
  virtual ClosestPoint closest_point(double x, double y,
                                     std::optional<double> s_guess = std::nullopt) const;
};

using PathPtr = std::shared_ptr<const Path>;

class Circle final : public Path {
 public:
  /// radius [m] > 0, rate [rad/s] != 0 (negative: counter-clockwise), center [m], phase [rad].
  explicit Circle(double radius = 10.0, double rate = 0.01,
                  const Eigen::Vector2d& center = Eigen::Vector2d::Zero(), double phase = 0.0);
  PathDerivatives evaluate(double t) const override;
  std::string repr() const override;
  ClosestPoint closest_point(double x, double y,
                             std::optional<double> s_guess = std::nullopt) const override;
  double radius() const { return radius_; }
  double rate() const { return rate_; }
  Eigen::Vector2d center() const { return center_; }
  double phase() const { return phase_; }

 private:
  double radius_, rate_;
  Eigen::Vector2d center_;
  double phase_;
};

class FigureEight final : public Path {
 public:
  /// amplitude [m] > 0, rate [rad/s] != 0, center [m], phase [rad].
  explicit FigureEight(double amplitude = 20.0, double rate = 0.01,
                       const Eigen::Vector2d& center = Eigen::Vector2d::Zero(), double phase = 0.0);
  PathDerivatives evaluate(double t) const override;
  std::string repr() const override;
  ClosestPoint closest_point(double x, double y,
                             std::optional<double> s_guess = std::nullopt) const override;
  double amplitude() const { return amplitude_; }
  double rate() const { return rate_; }
  Eigen::Vector2d center() const { return center_; }
  double phase() const { return phase_; }

 private:
  double amplitude_, rate_;
  Eigen::Vector2d center_;
  double phase_;
};

class StraightLine final : public Path {
 public:
  /// start [m], heading [rad], speed [m/s] > 0.
  explicit StraightLine(const Eigen::Vector2d& start = Eigen::Vector2d::Zero(),
                        double heading = 0.0, double speed = 0.2);
  PathDerivatives evaluate(double t) const override;
  std::string repr() const override;
  ClosestPoint closest_point(double x, double y,
                             std::optional<double> s_guess = std::nullopt) const override;
  Eigen::Vector2d start() const { return start_; }
  double heading() const { return heading_; }
  double speed() const { return speed_; }

 private:
  Eigen::Vector2d start_;
  double heading_, speed_;
};

/// A path given by a function (used for Python's CustomPath). The function's result is
/// checked: every entry must be finite.
class FunctionPath final : public Path {
 public:
  using Function = std::function<PathDerivatives(double)>;
  explicit FunctionPath(Function fn, std::string description = "FunctionPath");
  PathDerivatives evaluate(double t) const override;
  std::string repr() const override { return description_; }

 private:
  Function fn_;
  std::string description_;
};

namespace detail {
class WaypointSpline;
}

/// A path through waypoints (docs/theory.md#paths): the interpolating spline X(theta) of
/// odd degree p >= 5 (C^(p-1)) with chord-length knots (theta advances by the distance
/// between consecutive waypoints), travelled at the constant speed `speed` by arc length:
/// s = speed t, theta(s) by Gauss-Legendre quadrature of |X'| (1e-12 relative) and
/// safeguarded Newton, and the time derivatives up to third order by the chain rule
/// through dtheta/ds = 1 / |X'(theta)|.
///
/// Open (closed = false): at each end X' is the unit direction of the end chord and the
/// derivatives of order 2 .. (p - 1) / 2 are zero. The path is defined for t in
/// [0, duration()] (to 1e-12 relative); evaluate throws InvalidArgument("t") outside
/// (the reference would stop; extending along the end tangent would not be C^3).
///
/// Closed: periodic, C^(p-1) through the first waypoint, and periodic in t (period
/// duration()). Each point is given once; a last point equal to the first is accepted and
/// dropped (waypoints() keeps the input as given).
///
/// closest_point: as Path's; on an open path the closest point may be an end, where
/// cross_track is the offset normal to the end tangent, not the distance.
class WaypointPath final : public Path {
 public:
  using Waypoints = Eigen::Matrix<double, Eigen::Dynamic, 2>;
  /// waypoints: N x 2 [m], N >= 2 (closed: >= 3 distinct), finite, no two consecutive
  /// equal; speed [m/s] > 0; degree odd, 5 <= degree <= 15.
  WaypointPath(const Waypoints& waypoints, double speed, bool closed = false, int degree = 5);
  PathDerivatives evaluate(double t) const override;
  std::string repr() const override;
  ClosestPoint closest_point(double x, double y,
                             std::optional<double> s_guess = std::nullopt) const override;

  const Waypoints& waypoints() const { return waypoints_; }
  double speed() const { return speed_; }
  bool closed() const { return closed_; }
  int degree() const { return degree_; }
  /// Arc length [m] (closed: of one loop).
  double length() const;
  /// length() / speed() [s].
  double duration() const { return length() / speed_; }
  /// Signed curvature [1/m] at arc length s [m] (positive turning left); open paths: s in
  /// [0, length()], closed: any s (periodic).
  double curvature(double s) const;
  /// max |curvature| [1/m] over the path (sampling and golden-section refinement).
  double max_curvature() const;
  /// Arc length [m] of each (distinct) waypoint: 0 for the first.
  const std::vector<double>& waypoint_arc_lengths() const;

 private:
  Waypoints waypoints_;
  double speed_;
  bool closed_;
  int degree_;
  std::shared_ptr<const detail::WaypointSpline> spline_;
};

/// Speed and turn rate of the path point and their derivatives.
struct PathKinematics {
  double v_P = 0, v_P_dot = 0, v_P_ddot = 0;  ///< [m/s], [m/s^2], [m/s^3]
  double omega = 0, omega_dot = 0;            ///< [rad/s], [rad/s^2]
  /// Throws InfeasibleReference(t) when v_P <= 0.
  static PathKinematics from(const PathDerivatives& d, double t);
};

}  // namespace auvtrack
