#pragma once
/// @file current.hpp
/// Ocean currents (docs/theory.md#ocean-current).
///
/// A current is a water velocity V_c(t) = (V_cx, V_cy) [m/s] in the inertial frame,
/// uniform in space and irrotational. Its direction is where the water flows toward:
/// V_c = speed (cos(direction), sin(direction)), direction counter-clockwise from the x axis.
/// Every model is an immutable, pure function of t that is twice continuously
/// differentiable, and gives V_c, V_c' and V_c'' as a 2x3 table
///
///     [[V_cx, V_cx', V_cx''], [V_cy, V_cy', V_cy'']]   in m/s, m/s^2, m/s^3.
///
/// Models: ConstantCurrent; GaussMarkovCurrent (speed and direction first-order
/// Gauss-Markov processes sampled exactly on a grid and joined by a uniform cubic
/// B-spline, from a generator implemented here so that every platform draws the same
/// numbers); TabulatedCurrent (natural cubic spline through data); FunctionCurrent (a
/// user function, derivatives by central differences unless it gives them).

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace auvtrack {

/// [[V_cx, V_cx', V_cx''], [V_cy, V_cy', V_cy'']] in m/s, m/s^2, m/s^3 (inertial frame).
using CurrentDerivatives = Eigen::Matrix<double, 2, 3>;

/// A spatially uniform current, immutable.
class Current {
 public:
  virtual ~Current() = default;
  /// The table at t [s]. Throws InvalidArgument naming "t" outside the model's domain
  /// (TabulatedCurrent outside its time range, GaussMarkovCurrent beyond its sample cap);
  /// the result is always finite.
  virtual CurrentDerivatives derivatives(double t) const = 0;
  /// (V_cx, V_cy) at t [s].
  Eigen::Vector2d velocity(double t) const { return derivatives(t).col(0); }
  virtual std::string repr() const = 0;
};

using CurrentPtr = std::shared_ptr<const Current>;

/// V_c = speed (cos(direction), sin(direction)), constant.
class ConstantCurrent final : public Current {
 public:
  /// speed [m/s] finite and >= 0; direction [rad] finite (where the water flows toward).
  ConstantCurrent(double speed, double direction);
  CurrentDerivatives derivatives(double t) const override;
  std::string repr() const override;
  double speed() const noexcept { return speed_; }
  double direction() const noexcept { return direction_; }

 private:
  double speed_, direction_;
  CurrentDerivatives table_;
};

/// Parameters of GaussMarkovCurrent. Units: speeds m/s, directions rad, mu 1/s, sigma of
/// the speed m/s^1.5 (m/s per sqrt(s)), sigma of the direction rad/s^0.5, sample_interval s.
struct GaussMarkovParams {
  double mean_speed = 0.0;       ///< >= 0, within [speed_min, speed_max]
  double mean_direction = 0.0;   ///< finite
  double mu_speed = 0.0;         ///< > 0 (1 / correlation time of the speed)
  double sigma_speed = 0.0;      ///< >= 0
  double mu_direction = 0.0;     ///< > 0
  double sigma_direction = 0.0;  ///< >= 0
  double speed_min = 0.0;        ///< >= 0
  double speed_max = std::numeric_limits<double>::infinity();  ///< >= speed_min (inf allowed)
  double sample_interval = 1.0;                                ///< > 0
  std::uint64_t seed = 0;
  /// Throws InvalidArgument naming the parameter.
  void validate() const;
};

/// Speed U and direction D as first-order Gauss-Markov (Ornstein-Uhlenbeck) processes,
/// sampled exactly on t_k = k h (h = sample_interval, k = 0, 1, ...):
///
///     X_{k+1} = Xbar + e^{-mu h} (X_k - Xbar) + sigma sqrt((1 - e^{-2 mu h}) / (2 mu)) xi_k
///
/// with X_0 = Xbar (the process starts at its mean; X_k = Xbar for k < 0 as well) and the
/// speed clipped to [speed_min, speed_max] after each step. xi_k are standard normals:
/// xoshiro256** seeded with four successive splitmix64 outputs of `seed`, two uniforms
/// per step turned into the pair (xi for the speed, xi for the direction) by Box-Muller.
/// U(t), D(t) are the uniform cubic B-splines whose control points are the samples (C^2,
/// and a convex combination of samples, so the speed bounds hold); V_c = U (cos D, sin D).
/// Samples are generated on demand and cached (thread-safe): at most kMaxSamples.
class GaussMarkovCurrent final : public Current {
 public:
  /// Largest number of samples (t up to kMaxSamples * sample_interval).
  static constexpr std::size_t kMaxSamples = 10000000;

  explicit GaussMarkovCurrent(const GaussMarkovParams& params);  ///< validates
  CurrentDerivatives derivatives(double t) const override;
  std::string repr() const override;
  const GaussMarkovParams& params() const noexcept { return p_; }
  /// The samples (U_k, D_k), k = 0 .. n - 1 (speed [m/s], direction [rad]).
  std::vector<Eigen::Vector2d> samples(std::size_t n) const;

 private:
  /// Makes sure samples 0 .. n - 1 exist; copies samples first .. first + 3 into out.
  void control_points(long first, Eigen::Vector2d out[4]) const;

  GaussMarkovParams p_;
  mutable std::mutex mutex_;
  mutable std::vector<Eigen::Vector2d> samples_;
  mutable std::uint64_t rng_[4] = {0, 0, 0, 0};  ///< generator state after the last sample
};

/// Natural cubic spline through (t_i, V_cx_i, V_cy_i) of each component (C^2). Defined on
/// [t.front(), t.back()] only: outside, derivatives() throws InvalidArgument("t", ...).
class TabulatedCurrent final : public Current {
 public:
  /// t [s] strictly increasing, at least 4 points; V_cx, V_cy [m/s] the same length; all
  /// finite. Throws InvalidArgument naming "t", "V_cx" or "V_cy".
  TabulatedCurrent(std::vector<double> t, std::vector<double> V_cx, std::vector<double> V_cy);
  CurrentDerivatives derivatives(double t) const override;
  std::string repr() const override;
  const std::vector<double>& t() const noexcept { return t_; }
  const std::vector<double>& V_cx() const noexcept { return vx_; }
  const std::vector<double>& V_cy() const noexcept { return vy_; }

 private:
  std::vector<double> t_, vx_, vy_;
  std::vector<double> mx_, my_;  ///< second derivatives at the knots
};

/// A current given by a function (Python callables). Its results are checked finite.
class FunctionCurrent final : public Current {
 public:
  using VelocityFunction = std::function<Eigen::Vector2d(double)>;
  using TableFunction = std::function<CurrentDerivatives(double)>;

  /// Velocity only: V_c' and V_c'' by fourth-order central differences with step h [s]
  /// (the function is called at t, t +- h, t +- 2h):
  ///     V'  = (-V(t+2h) + 8 V(t+h) - 8 V(t-h) + V(t-2h)) / (12 h)
  ///     V'' = (-V(t+2h) + 16 V(t+h) - 30 V(t) + 16 V(t-h) - V(t-2h)) / (12 h^2)
  static std::shared_ptr<FunctionCurrent> from_velocity(VelocityFunction fn,
                                                        std::string description = "FunctionCurrent",
                                                        double step = kDefaultStep);
  /// The function gives the whole table (exact derivatives).
  static std::shared_ptr<FunctionCurrent> from_derivatives(
      TableFunction fn, std::string description = "FunctionCurrent");

  /// Default difference step h [s].
  static constexpr double kDefaultStep = 1e-2;

  CurrentDerivatives derivatives(double t) const override;
  std::string repr() const override { return description_; }
  double step() const noexcept { return step_; }  ///< 0 when the function gives the table

 private:
  FunctionCurrent(VelocityFunction v, TableFunction table, std::string description, double step);
  VelocityFunction velocity_fn_;
  TableFunction table_fn_;
  std::string description_;
  double step_;
};

}  // namespace auvtrack
