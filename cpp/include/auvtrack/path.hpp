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

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <string>

namespace auvtrack {

/// [[x, x', x'', x'''], [y, y', y'', y''']] in m, m/s, m/s^2, m/s^3.
using PathDerivatives = Eigen::Matrix<double, 2, 4>;

/// A smooth (at least C^3) planar path, immutable.
class Path {
 public:
  virtual ~Path() = default;
  /// The derivative table at time t [s].
  virtual PathDerivatives evaluate(double t) const = 0;
  virtual std::string repr() const = 0;
};

using PathPtr = std::shared_ptr<const Path>;

class Circle final : public Path {
 public:
  /// radius [m] > 0, rate [rad/s] != 0 (negative: counter-clockwise), center [m], phase [rad].
  explicit Circle(double radius = 10.0, double rate = 0.01,
                  const Eigen::Vector2d& center = Eigen::Vector2d::Zero(), double phase = 0.0);
  PathDerivatives evaluate(double t) const override;
  std::string repr() const override;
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

/// Speed and turn rate of the path point and their derivatives.
struct PathKinematics {
  double v_P = 0, v_P_dot = 0, v_P_ddot = 0;  ///< [m/s], [m/s^2], [m/s^3]
  double omega = 0, omega_dot = 0;            ///< [rad/s], [rad/s^2]
  /// Throws InfeasibleReference(t) when v_P <= 0.
  static PathKinematics from(const PathDerivatives& d, double t);
};

}  // namespace auvtrack
