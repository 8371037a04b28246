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
/// The stationary standard deviation of a process is sigma / sqrt(2 mu), its correlation
/// time 1 / mu.
struct GaussMarkovParams {
  double mean_speed = 0.0;       ///< finite, >= 0, within [speed_min, speed_max]
  double mean_direction = 0.0;   ///< finite (|.| < 2^32 rad)
  double mu_speed = 0.0;         ///< finite, > 0 (1 / correlation time of the speed)
  double sigma_speed = 0.0;      ///< finite, >= 0
  double mu_direction = 0.0;     ///< finite, > 0
  double sigma_direction = 0.0;  ///< finite, >= 0
  double speed_min = 0.0;        ///< finite, >= 0
  double speed_max = std::numeric_limits<double>::infinity();  ///< >= speed_min (inf allowed)
  double sample_interval = 1.0;                                ///< finite, > 0
  std::uint64_t seed = 0;
  /// Throws InvalidArgument naming the parameter ("mean_speed", "mean_direction",
  /// "mu_speed", "sigma_speed", "mu_direction", "sigma_direction", "sample_interval"; the
  /// bounds as "speed_bounds", whose message names speed_min / speed_max).
  void validate() const;
};

/// Speed U and direction D as first-order Gauss-Markov (Ornstein-Uhlenbeck) processes
///     dX = -mu (X - Xbar) dt + sigma dW,
/// sampled exactly on t_k = k h (h = sample_interval, k = 0, 1, ...) and joined by a uniform
/// cubic B-spline; V_c = U (cos D, sin D).
///
/// Samples X_k = (U_k, D_k), bit for bit (every operation below is one IEEE-754 double or
/// unsigned 64-bit operation, rounded to nearest, evaluated in the order written, without
/// fused multiply-add; exp, expm1, log, cos, sin are the C library's, sqrt is exact):
///  1. Seeding: splitmix64 with the 64-bit state z = seed gives four successive outputs,
///     each (arithmetic modulo 2^64)
///         z = z + 0x9E3779B97F4A7C15;  x = z;
///         x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9;
///         x = (x ^ (x >> 27)) * 0x94D049BB133111EB;
///         output x ^ (x >> 31);
///     they are the xoshiro256** state s[0], s[1], s[2], s[3] in that order.
///  2. xoshiro256** output (rotl = rotate left of 64 bits):
///         r = rotl(s[1] * 5, 7) * 9;  w = s[1] << 17;
///         s[2] ^= s[0];  s[3] ^= s[1];  s[1] ^= s[2];  s[0] ^= s[3];  s[2] ^= w;
///         s[3] = rotl(s[3], 45);  output r.
///  3. Step k -> k + 1 (k = 0, 1, 2, ...) takes two successive outputs r1, r2 and makes the
///     normal pair by Box-Muller:
///         u1 = double((r1 >> 11) + 1) * 2^-53   (in (0, 1], so log(u1) is finite)
///         u2 = double(r2 >> 11) * 2^-53         (in [0, 1))
///         rho = sqrt(-2.0 * log(u1));  theta = 6.283185307179586 * u2  (the double nearest
///         2 pi);  xi_speed = rho * cos(theta);  xi_direction = rho * sin(theta).
///  4. Exact discretization, per process with its (Xbar, mu, sigma), coefficients computed
///     once as  m = mu * h;  a = exp(-m);  b = sigma * sqrt(-expm1(-2.0 * m) / (2.0 * mu)):
///         X_0 = Xbar;   X_{k+1} = (Xbar + a * (X_k - Xbar)) + b * xi_k,
///     i.e. X_{k+1} - Xbar = e^{-mu h} (X_k - Xbar) + sigma sqrt((1 - e^{-2 mu h}) / (2 mu)) xi;
///     then the speed is clipped: U_{k+1} = min(max(U_{k+1}, speed_min), speed_max) (the
///     clipped value is the next step's U_k). The direction is not wrapped.
///  The process is at its mean before the grid as well: X_k = Xbar for k < 0.
///
/// Spline: for t in [j h, (j + 1) h), j = floor(t / h), u = t / h - j in [0, 1),
///     X(t) = b0(u) X_{j-1} + b1(u) X_j + b2(u) X_{j+1} + b3(u) X_{j+2},
///     b0 = (1 - u)^3 / 6, b1 = (3u^3 - 6u^2 + 4) / 6, b2 = (-3u^3 + 3u^2 + 3u + 1) / 6,
///     b3 = u^3 / 6,
/// (so X(k h) = (X_{k-1} + 4 X_k + X_{k+1}) / 6), with X' and X'' from the derivatives of
/// the b_i divided by h and h^2. The b_i are >= 0 and sum to 1, so U(t) is a convex
/// combination of samples and stays within [speed_min, speed_max]; the spline is C^2 with
/// knots at k h. For t < -h, X(t) = Xbar. V_c, V_c', V_c'' follow by the chain rule from
/// (U, U', U'') and (D, D', D'').
///
/// Samples are generated on demand and cached under a mutex (thread-safe; the values do
/// not depend on the order or the threads of the calls). At most kMaxSamples samples:
/// derivatives(t) requires t <= max_time() = (kMaxSamples - 3) h, else it throws
/// InvalidArgument("t").
class GaussMarkovCurrent final : public Current {
 public:
  /// Largest number of samples (16 bytes each).
  static constexpr std::size_t kMaxSamples = 10000000;

  explicit GaussMarkovCurrent(const GaussMarkovParams& params);  ///< validates
  CurrentDerivatives derivatives(double t) const override;
  std::string repr() const override;
  const GaussMarkovParams& params() const noexcept { return p_; }
  /// The samples (U_k, D_k), k = 0 .. n - 1 (speed [m/s], direction [rad]); n <=
  /// kMaxSamples, else InvalidArgument("n").
  std::vector<Eigen::Vector2d> samples(std::size_t n) const;
  /// The last time [s] derivatives() accepts: (kMaxSamples - 3) * sample_interval.
  double max_time() const noexcept { return max_time_; }

 private:
  /// Makes sure samples first .. first + 3 exist (first >= -2); copies them into out
  /// (the mean for negative indices).
  void control_points(long first, Eigen::Vector2d out[4]) const;
  /// Extends the cache to at least n samples (caller holds mutex_).
  void generate(std::size_t n) const;

  GaussMarkovParams p_;
  double a_speed_, b_speed_, a_direction_, b_direction_;  ///< the coefficients a, b above
  double max_time_;
  CurrentDerivatives mean_table_;  ///< the table for t < -h
  mutable std::mutex mutex_;
  mutable std::vector<Eigen::Vector2d> samples_;
  mutable std::uint64_t rng_[4] = {0, 0, 0, 0};  ///< generator state after the last sample
};

/// Natural cubic spline through (t_i, V_cx_i, V_cy_i) of each component (C^2; the second
/// derivative is zero at both ends; values, first and second derivatives of the spline).
/// Defined on [t.front(), t.back()] only: outside, derivatives() throws
/// InvalidArgument("t", "... outside the table's time range [t0, tn] s").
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

/// A current given by a function (Python callables). Its results are checked finite (a
/// non-finite one throws InvalidArgument naming the description). A null function throws
/// InvalidArgument("fn"), a step that is not finite and > 0 InvalidArgument("step").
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
