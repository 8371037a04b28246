#include <auvtrack/current.hpp>
#include <auvtrack/errors.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace auvtrack {

// ---------------------------------------------------------------- ConstantCurrent

ConstantCurrent::ConstantCurrent(double speed, double direction)
    : speed_(speed), direction_(direction) {
  detail::require_non_negative("speed", speed);
  detail::require_resolved("direction", direction, detail::kMaxPhase, "rad");
  table_.setZero();
  table_(0, 0) = speed * std::cos(direction);
  table_(1, 0) = speed * std::sin(direction);
}

CurrentDerivatives ConstantCurrent::derivatives(double t) const {
  detail::require_finite("t", t);
  return table_;
}

std::string ConstantCurrent::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "ConstantCurrent(speed=" << speed_ << ", direction=" << direction_ << ")";
  return os.str();
}

// ---------------------------------------------------------------- GaussMarkovCurrent

namespace {

std::uint64_t splitmix64(std::uint64_t& z) {
  z += 0x9E3779B97F4A7C15ULL;
  std::uint64_t x = z;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

inline std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

std::uint64_t xoshiro256ss(std::uint64_t s[4]) {
  const std::uint64_t r = rotl(s[1] * 5, 7) * 9;
  const std::uint64_t w = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= w;
  s[3] = rotl(s[3], 45);
  return r;
}

constexpr double kTwoPi = 6.283185307179586;  // the double nearest 2 pi
constexpr double kTwoPow53 = 0x1p-53;

// The exact-discretization coefficients a = e^{-mu h}, b = sigma sqrt((1 - e^{-2 mu h}) / (2 mu)).
void ou_coefficients(double mu, double sigma, double h, double& a, double& b) {
  const double m = mu * h;
  a = std::exp(-m);
  b = sigma * std::sqrt(-std::expm1(-2.0 * m) / (2.0 * mu));
}

// The product rounded to double: the volatile store keeps a compiler from fusing it with a
// following addition (GCC contracts across statements by default in C++ where the target
// has FMA), so the documented operation sequence holds on every platform. Used only while
// generating samples, never on the evaluation path.
inline double rounded_product(double x, double y) {
  volatile double p = x * y;
  return p;
}

// One exact step, each operation rounded separately.
inline double ou_step(double x, double mean, double a, double b, double xi) {
  const double decayed = rounded_product(a, x - mean);
  const double drift = mean + decayed;
  const double noise = rounded_product(b, xi);
  return drift + noise;
}

std::string number(double x) { return detail::exact(x); }

}  // namespace

void GaussMarkovParams::validate() const {
  detail::require_non_negative("mean_speed", mean_speed);
  detail::require_resolved("mean_direction", mean_direction, detail::kMaxPhase, "rad");
  detail::require_positive("mu_speed", mu_speed);
  detail::require_non_negative("sigma_speed", sigma_speed);
  detail::require_positive("mu_direction", mu_direction);
  detail::require_non_negative("sigma_direction", sigma_direction);
  detail::require_positive("sample_interval", sample_interval);
  if (!std::isfinite(speed_min) || !(speed_min >= 0.0))
    throw InvalidArgument("speed_bounds", "the minimum speed_min must be finite and >= 0 (got " +
                                              number(speed_min) + " m/s)");
  if (std::isnan(speed_max) || !(speed_max >= speed_min))
    throw InvalidArgument("speed_bounds", "the maximum speed_max must be >= speed_min (got [" +
                                              number(speed_min) + ", " + number(speed_max) +
                                              "] m/s)");
  if (!(mean_speed >= speed_min && mean_speed <= speed_max))
    throw InvalidArgument("speed_bounds",
                          "[speed_min, speed_max] = [" + number(speed_min) + ", " +
                              number(speed_max) +
                              "] m/s must contain mean_speed = " + number(mean_speed) + " m/s");
}

GaussMarkovCurrent::GaussMarkovCurrent(const GaussMarkovParams& params) : p_(params) {
  p_.validate();
  const double h = p_.sample_interval;
  ou_coefficients(p_.mu_speed, p_.sigma_speed, h, a_speed_, b_speed_);
  ou_coefficients(p_.mu_direction, p_.sigma_direction, h, a_direction_, b_direction_);
  if (!std::isfinite(b_speed_) || !std::isfinite(b_direction_))
    detail::throw_non_finite_result("GaussMarkovCurrent");
  max_time_ = static_cast<double>(kMaxSamples - 3) * h;
  mean_table_.setZero();
  mean_table_(0, 0) = p_.mean_speed * std::cos(p_.mean_direction);
  mean_table_(1, 0) = p_.mean_speed * std::sin(p_.mean_direction);
  std::uint64_t z = p_.seed;
  for (std::uint64_t& word : rng_) word = splitmix64(z);
  samples_.emplace_back(p_.mean_speed, p_.mean_direction);
}

void GaussMarkovCurrent::generate(std::size_t n) const {
  // Grow in chunks (the values do not depend on the chunking): fewer, larger refills.
  constexpr std::size_t kChunk = 1024;
  n = std::min(kMaxSamples, (n + kChunk - 1) / kChunk * kChunk);
  if (n <= samples_.size()) return;
  samples_.reserve(std::max(n, std::min(kMaxSamples, 2 * samples_.capacity())));
  Eigen::Vector2d x = samples_.back();
  while (samples_.size() < n) {
    const std::uint64_t r1 = xoshiro256ss(rng_);
    const std::uint64_t r2 = xoshiro256ss(rng_);
    const double u1 = static_cast<double>((r1 >> 11) + 1) * kTwoPow53;
    const double u2 = static_cast<double>(r2 >> 11) * kTwoPow53;
    const double rho = std::sqrt(-2.0 * std::log(u1));
    const double theta = kTwoPi * u2;
    const double xi_speed = rho * std::cos(theta);
    const double xi_direction = rho * std::sin(theta);
    double speed = ou_step(x.x(), p_.mean_speed, a_speed_, b_speed_, xi_speed);
    speed = std::min(std::max(speed, p_.speed_min), p_.speed_max);
    const double direction =
        ou_step(x.y(), p_.mean_direction, a_direction_, b_direction_, xi_direction);
    x = Eigen::Vector2d(speed, direction);
    samples_.push_back(x);
  }
}

void GaussMarkovCurrent::control_points(long first, Eigen::Vector2d out[4]) const {
  const Eigen::Vector2d mean(p_.mean_speed, p_.mean_direction);
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t need = static_cast<std::size_t>(std::max(0L, first + 4));
  if (need > samples_.size()) generate(need);
  for (long i = 0; i < 4; ++i) {
    const long k = first + i;
    out[i] = k < 0 ? mean : samples_[static_cast<std::size_t>(k)];
  }
}

std::vector<Eigen::Vector2d> GaussMarkovCurrent::samples(std::size_t n) const {
  if (n > kMaxSamples)
    throw InvalidArgument("n", "at most kMaxSamples = " + std::to_string(kMaxSamples) +
                                   " samples (got " + std::to_string(n) + ")");
  std::lock_guard<std::mutex> lock(mutex_);
  if (n > samples_.size()) generate(n);
  return std::vector<Eigen::Vector2d>(samples_.begin(), samples_.begin() + n);
}

CurrentDerivatives GaussMarkovCurrent::derivatives(double t) const {
  detail::require_finite("t", t);
  if (t > max_time_)
    throw InvalidArgument("t", "t = " + number(t) + " s is beyond the last time of the current, " +
                                   "(kMaxSamples - 3) * sample_interval = " + number(max_time_) +
                                   " s (at most kMaxSamples = " + std::to_string(kMaxSamples) +
                                   " samples)");
  const double h = p_.sample_interval;
  const double s = t / h;
  const double j = std::floor(s);
  if (j < -1.0) return mean_table_;
  const double u = s - j;
  Eigen::Vector2d P[4];
  control_points(static_cast<long>(j) - 1, P);

  // Uniform cubic B-spline basis and its derivatives in u.
  const double v = 1.0 - u, u2 = u * u, u3 = u2 * u;
  const double b0 = v * v * v / 6.0, b1 = (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0,
               b2 = (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0, b3 = u3 / 6.0;
  const double d0 = -0.5 * v * v, d1 = 1.5 * u2 - 2.0 * u, d2 = -1.5 * u2 + u + 0.5, d3 = 0.5 * u2;
  const double e0 = v, e1 = 3.0 * u - 2.0, e2 = 1.0 - 3.0 * u, e3 = u;
  const Eigen::Vector2d X = b0 * P[0] + b1 * P[1] + b2 * P[2] + b3 * P[3];
  const Eigen::Vector2d X1 = (d0 * P[0] + d1 * P[1] + d2 * P[2] + d3 * P[3]) / h;
  const Eigen::Vector2d X2 = (e0 * P[0] + e1 * P[1] + e2 * P[2] + e3 * P[3]) / (h * h);

  // Rounding could put the convex combination an ulp outside the bounds.
  const double U = std::min(std::max(X.x(), p_.speed_min), p_.speed_max);
  const double Ud = X1.x(), Udd = X2.x();
  const double D = X.y(), Dd = X1.y(), Ddd = X2.y();
  const double c = std::cos(D), sn = std::sin(D);
  // V = U (c, s);  V' = U' (c, s) + U D' (-s, c);
  // V'' = (U'' - U D'^2) (c, s) + (2 U' D' + U D'') (-s, c).
  const double radial1 = Ud, tangential1 = U * Dd;
  const double radial2 = Udd - U * Dd * Dd, tangential2 = 2.0 * Ud * Dd + U * Ddd;
  CurrentDerivatives d;
  d(0, 0) = U * c;
  d(1, 0) = U * sn;
  d(0, 1) = radial1 * c - tangential1 * sn;
  d(1, 1) = radial1 * sn + tangential1 * c;
  d(0, 2) = radial2 * c - tangential2 * sn;
  d(1, 2) = radial2 * sn + tangential2 * c;
  detail::require_finite_result("GaussMarkovCurrent", d.data(), 6);
  return d;
}

std::string GaussMarkovCurrent::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "GaussMarkovCurrent(mean_speed=" << p_.mean_speed
     << ", mean_direction=" << p_.mean_direction << ", mu_speed=" << p_.mu_speed
     << ", sigma_speed=" << p_.sigma_speed << ", mu_direction=" << p_.mu_direction
     << ", sigma_direction=" << p_.sigma_direction << ", speed_bounds=(" << p_.speed_min << ", "
     << p_.speed_max << "), sample_interval=" << p_.sample_interval << ", seed=" << p_.seed << ")";
  return os.str();
}

// ---------------------------------------------------------------- TabulatedCurrent

namespace {

// Second derivatives M_i of the natural cubic spline through (t_i, y_i): M_0 = M_{n-1} = 0,
// and for 0 < i < n - 1
//   h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1}
//       = 6 ((y_{i+1} - y_i) / h_i - (y_i - y_{i-1}) / h_{i-1}),
// a strictly diagonally dominant tridiagonal system (Thomas algorithm, no pivoting needed).
std::vector<double> natural_spline(const std::vector<double>& t, const std::vector<double>& y) {
  const std::size_t n = t.size();
  std::vector<double> m(n, 0.0), c(n, 0.0);  // c: eliminated super-diagonal
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double hl = t[i] - t[i - 1], hr = t[i + 1] - t[i];
    const double rhs = 6.0 * ((y[i + 1] - y[i]) / hr - (y[i] - y[i - 1]) / hl);
    const double diag = 2.0 * (hl + hr) - hl * c[i - 1];
    c[i] = hr / diag;
    m[i] = (rhs - hl * m[i - 1]) / diag;
  }
  for (std::size_t i = n - 2; i >= 1; --i) m[i] -= c[i] * m[i + 1];
  return m;
}

void require_length(const char* name, const std::vector<double>& v, std::size_t n) {
  if (v.size() != n)
    throw InvalidArgument(name, "must have as many values as t (got " + std::to_string(v.size()) +
                                    ", t has " + std::to_string(n) + ")");
}

}  // namespace

TabulatedCurrent::TabulatedCurrent(std::vector<double> t, std::vector<double> V_cx,
                                   std::vector<double> V_cy)
    : t_(std::move(t)), vx_(std::move(V_cx)), vy_(std::move(V_cy)) {
  const std::size_t n = t_.size();
  if (n < 4) throw InvalidArgument("t", "needs at least 4 points (got " + std::to_string(n) + ")");
  require_length("V_cx", vx_, n);
  require_length("V_cy", vy_, n);
  detail::require_finite("t", t_.data(), n);
  detail::require_finite("V_cx", vx_.data(), n);
  detail::require_finite("V_cy", vy_.data(), n);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (!(t_[i + 1] > t_[i]))
      throw InvalidArgument("t", "must be strictly increasing (t[" + std::to_string(i) +
                                     "] = " + number(t_[i]) + " s, t[" + std::to_string(i + 1) +
                                     "] = " + number(t_[i + 1]) + " s)");
  }
  mx_ = natural_spline(t_, vx_);
  my_ = natural_spline(t_, vy_);
  detail::require_finite_result("TabulatedCurrent", mx_.data(), n);
  detail::require_finite_result("TabulatedCurrent", my_.data(), n);
}

CurrentDerivatives TabulatedCurrent::derivatives(double t) const {
  detail::require_finite("t", t);
  if (t < t_.front() || t > t_.back())
    throw InvalidArgument("t", "t = " + number(t) + " s is outside the table's time range [" +
                                   number(t_.front()) + ", " + number(t_.back()) + "] s");
  const std::size_t n = t_.size();
  std::size_t i = static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin());
  i = std::min(std::max<std::size_t>(i, 1), n - 1) - 1;  // t in [t_i, t_{i+1}]
  const double h = t_[i + 1] - t_[i];
  const double A = (t_[i + 1] - t) / h, B = (t - t_[i]) / h;
  const double ca = (A * A * A - A) * h * h / 6.0, cb = (B * B * B - B) * h * h / 6.0;
  const double da = -(3.0 * A * A - 1.0) * h / 6.0, db = (3.0 * B * B - 1.0) * h / 6.0;
  CurrentDerivatives d;
  const std::vector<double>* y[2] = {&vx_, &vy_};
  const std::vector<double>* m[2] = {&mx_, &my_};
  for (int row = 0; row < 2; ++row) {
    const double y0 = (*y[row])[i], y1 = (*y[row])[i + 1];
    const double m0 = (*m[row])[i], m1 = (*m[row])[i + 1];
    d(row, 0) = A * y0 + B * y1 + ca * m0 + cb * m1;
    d(row, 1) = (y1 - y0) / h + da * m0 + db * m1;
    d(row, 2) = A * m0 + B * m1;
  }
  detail::require_finite_result("TabulatedCurrent", d.data(), 6);
  return d;
}

std::string TabulatedCurrent::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "TabulatedCurrent(" << t_.size() << " points, t in [" << t_.front() << ", " << t_.back()
     << "] s)";
  return os.str();
}

// ---------------------------------------------------------------- FunctionCurrent

FunctionCurrent::FunctionCurrent(VelocityFunction v, TableFunction table, std::string description,
                                 double step)
    : velocity_fn_(std::move(v)),
      table_fn_(std::move(table)),
      description_(std::move(description)),
      step_(step) {}

std::shared_ptr<FunctionCurrent> FunctionCurrent::from_velocity(VelocityFunction fn,
                                                                std::string description,
                                                                double step) {
  if (!fn) throw InvalidArgument("fn", "must be callable");
  detail::require_positive("step", step);
  return std::shared_ptr<FunctionCurrent>(
      new FunctionCurrent(std::move(fn), nullptr, std::move(description), step));
}

std::shared_ptr<FunctionCurrent> FunctionCurrent::from_derivatives(TableFunction fn,
                                                                   std::string description) {
  if (!fn) throw InvalidArgument("fn", "must be callable");
  return std::shared_ptr<FunctionCurrent>(
      new FunctionCurrent(nullptr, std::move(fn), std::move(description), 0.0));
}

namespace {
[[noreturn]] void throw_function_non_finite(const std::string& description, double t) {
  throw InvalidArgument(description, "returned non-finite values at t = " + number(t) + " s");
}
}  // namespace

CurrentDerivatives FunctionCurrent::derivatives(double t) const {
  detail::require_finite("t", t);
  if (table_fn_) {
    const CurrentDerivatives d = table_fn_(t);
    if (!d.allFinite()) throw_function_non_finite(description_, t);
    return d;
  }
  const double h = step_;
  const double times[5] = {t - 2.0 * h, t - h, t, t + h, t + 2.0 * h};
  Eigen::Vector2d v[5];
  for (int i = 0; i < 5; ++i) {
    v[i] = velocity_fn_(times[i]);
    if (!v[i].allFinite()) throw_function_non_finite(description_, times[i]);
  }
  CurrentDerivatives d;
  d.col(0) = v[2];
  d.col(1) = (-v[4] + 8.0 * v[3] - 8.0 * v[1] + v[0]) / (12.0 * h);
  d.col(2) = (-v[4] + 16.0 * v[3] - 30.0 * v[2] + 16.0 * v[1] - v[0]) / (12.0 * h * h);
  if (!d.allFinite()) detail::throw_non_finite_result(description_.c_str());
  return d;
}

}  // namespace auvtrack
