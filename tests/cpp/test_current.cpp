// Ocean-current models (current.hpp, docs/theory.md#ocean-current): one generic battery over
// every model (value column, derivatives against finite differences, C^2 continuity across
// knots, finiteness, thread safety), then the properties of each model: the Gauss-Markov
// generator re-implemented here from its documented recipe, its statistics, its bounds,
// the tabulated spline's interpolation and end conditions, the function current's
// difference formulas, and every bad input.
#include "test_helpers.hpp"

#include <auvtrack/current.hpp>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>
#include <random>
#include <thread>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------- the battery

// A constructed current and what the battery needs to know about it.
struct NamedCurrent {
  std::string name;
  CurrentPtr current;
  double t_lo, t_hi;  // the time range to test [s]
  // Scales: |V^(n)(t)| <= speed / time_scale^n for n = 0 .. 6 on [t_lo, t_hi] (away from
  // knots for n >= 3); checked below for n = 0, 1, 2 at every sampled time.
  double speed;       // [m/s]
  double time_scale;  // [s]
  // Absolute rounding errors of the model's V, V', V'' values (what the finite-difference
  // tolerances divide by the step).
  double rounding[3];
  std::vector<double> knots;  // where the model joins pieces (V''' may jump there)
};

// Rounding of an analytic table: a few tens of operations on values of size
// speed / T^n, each with relative error eps/2; 32 eps covers them.
void analytic_rounding(NamedCurrent& c) {
  for (int n = 0; n < 3; ++n) c.rounding[n] = 32 * kEps * c.speed / std::pow(c.time_scale, n);
}

GaussMarkovParams battery_gm_params() {
  GaussMarkovParams p;
  p.mean_speed = 0.5;
  p.mean_direction = 0.7;
  p.mu_speed = 0.1;
  p.sigma_speed = 0.05;  // stationary std 0.05 / sqrt(0.2) = 0.11 m/s
  p.mu_direction = 0.05;
  p.sigma_direction = 0.05;  // stationary std 0.16 rad, steps of about 0.05 rad
  p.sample_interval = 2.0;
  p.seed = 12345;
  return p;
}

// V(t) = (0.3 sin(0.2 t) + 0.1, 0.2 cos(0.15 t + 0.4)): smooth, |V^(n)| <= 0.3 * 0.2^n.
Eigen::Vector2d smooth_velocity(double t) {
  return Eigen::Vector2d(0.3 * std::sin(0.2 * t) + 0.1, 0.2 * std::cos(0.15 * t + 0.4));
}
CurrentDerivatives smooth_table(double t) {
  CurrentDerivatives d;
  const double s = std::sin(0.2 * t), c = std::cos(0.2 * t);
  const double sy = std::sin(0.15 * t + 0.4), cy = std::cos(0.15 * t + 0.4);
  d << 0.3 * s + 0.1, 0.3 * 0.2 * c, -0.3 * 0.04 * s,  //
      0.2 * cy, -0.2 * 0.15 * sy, -0.2 * 0.0225 * cy;
  return d;
}

// Every current type, freshly constructed at each call (a fresh Gauss-Markov cache).
std::vector<NamedCurrent> all_currents() {
  std::vector<NamedCurrent> list;
  {
    NamedCurrent c{"ConstantCurrent",
                   std::make_shared<ConstantCurrent>(0.4, -2.0),
                   -50.0,
                   50.0,
                   0.4,
                   1.0,
                   {},
                   {}};
    analytic_rounding(c);
    list.push_back(c);
  }
  {
    // Knots every h = 2 s, including those near t = 0 where the mean joins the samples.
    // Per step the samples move by about sigma sqrt(h) = 0.07 (m/s, rad): the derivatives
    // are of order 0.07 / h^n, far within speed / T^n with T = h / 2.
    const GaussMarkovParams p = battery_gm_params();
    NamedCurrent c{"GaussMarkovCurrent",
                   std::make_shared<GaussMarkovCurrent>(p),
                   -7.0,
                   120.0,
                   1.0,
                   0.5 * p.sample_interval,
                   {},
                   {}};
    for (double t = -6.0; t <= 120.0; t += p.sample_interval) c.knots.push_back(t);
    analytic_rounding(c);
    list.push_back(c);
  }
  {
    // Samples of the smooth function at uneven times: a cubic between knots; its
    // derivatives are those of the data to O(spacing^2), within speed / T^n with T = 5 s.
    std::vector<double> t, vx, vy;
    for (int i = 0; i <= 40; ++i) {
      const double ti = 2.5 * i + 0.6 * std::sin(1.3 * i);
      t.push_back(ti);
      const Eigen::Vector2d v = smooth_velocity(ti);
      vx.push_back(v.x());
      vy.push_back(v.y());
    }
    NamedCurrent c{"TabulatedCurrent",
                   std::make_shared<TabulatedCurrent>(t, vx, vy),
                   t.front(),
                   t.back(),
                   0.5,
                   5.0,
                   {},
                   t};
    analytic_rounding(c);
    list.push_back(c);
  }
  {
    NamedCurrent c{"FunctionCurrent::from_derivatives",
                   FunctionCurrent::from_derivatives(smooth_table, "smooth table"),
                   -30.0,
                   60.0,
                   0.5,
                   5.0,
                   {},
                   {}};
    analytic_rounding(c);
    list.push_back(c);
  }
  {
    auto f = FunctionCurrent::from_velocity(smooth_velocity, "smooth velocity");
    NamedCurrent c{"FunctionCurrent::from_velocity", f, -30.0, 60.0, 0.5, 5.0, {}, {}};
    analytic_rounding(c);
    // Its derivatives are differences of values with step h: an error 32 eps speed on each
    // value gives (1 + 8 + 8 + 1) / (12 h) and (1 + 16 + 30 + 16 + 1) / (12 h^2) times it.
    const double h = f->step(), e = 32 * kEps * c.speed;
    c.rounding[1] += 1.5 * e / h;
    c.rounding[2] += 64.0 / 12.0 * e / (h * h);
    list.push_back(c);
  }
  return list;
}

double distance_to_knots(const NamedCurrent& c, double t) {
  double d = std::numeric_limits<double>::infinity();
  for (double k : c.knots) d = std::min(d, std::abs(t - k));
  return d;
}

// n random times in [lo, hi] at least `gap` from every knot (reproducible).
std::vector<double> random_times(const NamedCurrent& c, std::size_t n, double gap,
                                 unsigned seed = 1) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> uniform(c.t_lo + gap, c.t_hi - gap);
  std::vector<double> times;
  while (times.size() < n) {
    const double t = uniform(gen);
    if (distance_to_knots(c, t) >= gap) times.push_back(t);
  }
  return times;
}

TEST(CurrentBattery, VelocityIsTheValueColumnAndEverythingIsFinite) {
  for (const auto& c : all_currents()) {
    SCOPED_TRACE(c.name);
    EXPECT_FALSE(c.current->repr().empty());
    for (double t : random_times(c, 200, 0.0)) {
      const CurrentDerivatives d = c.current->derivatives(t);
      ASSERT_TRUE(d.allFinite()) << "t = " << t;
      const Eigen::Vector2d v = c.current->velocity(t);
      EXPECT_EQ(v.x(), d(0, 0));
      EXPECT_EQ(v.y(), d(1, 0));
      // The scales the other tolerances rely on.
      for (int n = 0; n < 3; ++n)
        EXPECT_LE(d.col(n).cwiseAbs().maxCoeff(), c.speed / std::pow(c.time_scale, n))
            << "column " << n << " at t = " << t;
    }
  }
}

// V' against the fourth-order central difference of V, V'' against that of V', with step
// s = 1e-3 T, at times at least 3 s from every knot (so the stencil sees one polynomial
// piece). Error of the difference (test_helpers.hpp fd4): truncation s^4 |f^(5)| / 30 <=
// (1e-3)^4 / 30 speed / T^(n) (f = V^(n-1), with |V^(n+4)| <= speed / T^(n+4)), plus
// 1.5 delta / s from an error delta on each value. The tolerance is 4 times their sum.
TEST(CurrentBattery, DerivativesMatchFiniteDifferencesOfTheModel) {
  for (const auto& c : all_currents()) {
    SCOPED_TRACE(c.name);
    const double T = c.time_scale, s = 1e-3 * T;
    for (double t : random_times(c, 100, 3 * s)) {
      for (int n = 1; n <= 2; ++n) {
        const double truncation = std::pow(1e-3, 4) / 30.0 * c.speed / std::pow(T, n);
        const double tol = 4.0 * (truncation + 1.5 * c.rounding[n - 1] / s);
        for (int row = 0; row < 2; ++row) {
          const auto f = [&](double tt) { return c.current->derivatives(tt)(row, n - 1); };
          EXPECT_NEAR(c.current->derivatives(t)(row, n), fd4(f, t, s), tol)
              << "t = " << t << ", row " << row << ", column " << n;
        }
      }
    }
  }
}

// C^2: the left and right limits of V, V', V'' agree at every knot (and at arbitrary times
// for the smooth models). Each limit is estimated by linear extrapolation from its side,
// L = 2 f(t - e) - f(t - 2e) = f(t-) - e^2 f''(xi), so |L - R| <= 2 e^2 max|f''| + 6 delta
// (delta the rounding of one value), with f'' = V^(n+2) bounded by speed / T^(n+2) on each
// side. With e = 1e-4 T a jump larger than ~2e-8 speed / T^n fails.
TEST(CurrentBattery, ValueAndTwoDerivativesAreContinuousAcrossKnots) {
  for (const auto& c : all_currents()) {
    SCOPED_TRACE(c.name);
    const double T = c.time_scale, e = 1e-4 * T;
    std::vector<double> points = c.knots;
    for (double t : random_times(c, 5, 3 * e, 7)) points.push_back(t);
    for (double t : points) {
      if (t - 2 * e < c.t_lo || t + 2 * e > c.t_hi) continue;
      const CurrentDerivatives l1 = c.current->derivatives(t - e),
                               l2 = c.current->derivatives(t - 2 * e),
                               r1 = c.current->derivatives(t + e),
                               r2 = c.current->derivatives(t + 2 * e);
      const CurrentDerivatives left = 2 * l1 - l2, right = 2 * r1 - r2;
      for (int n = 0; n < 3; ++n) {
        const double tol = 2 * e * e * c.speed / std::pow(T, n + 2) + 6 * c.rounding[n];
        for (int row = 0; row < 2; ++row)
          EXPECT_NEAR(left(row, n), right(row, n), tol)
              << "t = " << t << ", row " << row << ", column " << n;
      }
    }
  }
}

// Several threads evaluating one current at random times (each its own order) give the
// values of a single thread on another instance, bit for bit. For the Gauss-Markov current
// the threads grow its sample cache concurrently.
TEST(CurrentBattery, ConcurrentEvaluationEqualsSerial) {
  const auto serial = all_currents(), shared = all_currents();
  for (std::size_t i = 0; i < serial.size(); ++i) {
    SCOPED_TRACE(serial[i].name);
    const std::vector<double> times = random_times(serial[i], 2000, 0.0, 3);
    std::vector<CurrentDerivatives> expected;
    for (double t : times) expected.push_back(serial[i].current->derivatives(t));

    constexpr int kThreads = 4;
    std::atomic<int> mismatches{0};
    std::vector<std::thread> threads;
    for (int k = 0; k < kThreads; ++k) {
      threads.emplace_back([&, k] {
        std::vector<std::size_t> order(times.size());
        for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
        std::shuffle(order.begin(), order.end(), std::mt19937_64(100 + k));
        for (std::size_t j : order)
          if (!(shared[i].current->derivatives(times[j]).array() == expected[j].array()).all())
            ++mismatches;
      });
    }
    for (auto& th : threads) th.join();
    EXPECT_EQ(mismatches.load(), 0);
  }
}

// ---------------------------------------------------------------- ConstantCurrent

TEST(ConstantCurrent, TableAndProperties) {
  const ConstantCurrent c(0.3, 1.0);
  EXPECT_EQ(c.speed(), 0.3);
  EXPECT_EQ(c.direction(), 1.0);
  for (double t : {-100.0, 0.0, 37.5}) {
    const CurrentDerivatives d = c.derivatives(t);
    EXPECT_DOUBLE_EQ(d(0, 0), 0.3 * std::cos(1.0));
    EXPECT_DOUBLE_EQ(d(1, 0), 0.3 * std::sin(1.0));
    EXPECT_EQ(d.rightCols<2>().cwiseAbs().maxCoeff(), 0.0);
  }
  EXPECT_TRUE(contains(c.repr(), "ConstantCurrent(speed=0.29999999999999999"));
}

TEST(ConstantCurrent, BadInput) {
  EXPECT_TRUE(throws_invalid([] { ConstantCurrent(-0.1, 0.0); }, "speed"));
  EXPECT_TRUE(throws_invalid([] { ConstantCurrent(std::nan(""), 0.0); }, "speed"));
  EXPECT_TRUE(throws_invalid([] { ConstantCurrent(0.1, kInf); }, "direction"));
  EXPECT_TRUE(throws_invalid([] { ConstantCurrent(0.1, 0.0).derivatives(kNaN); }, "t"));
}

// ---------------------------------------------------------------- GaussMarkovCurrent

// The generator of current.hpp, re-implemented from its documented recipe.
struct ReferenceGenerator {
  std::uint64_t s[4];

  static std::uint64_t splitmix(std::uint64_t& z) {
    z = z + 0x9E3779B97F4A7C15ULL;
    std::uint64_t x = z;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
    return x ^ (x >> 31);
  }
  static std::uint64_t rotate_left(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  explicit ReferenceGenerator(std::uint64_t seed) {
    std::uint64_t z = seed;
    for (auto& w : s) w = splitmix(z);
  }
  std::uint64_t next() {
    const std::uint64_t r = rotate_left(s[1] * 5, 7) * 9, w = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= w;
    s[3] = rotate_left(s[3], 45);
    return r;
  }
  // (xi_speed, xi_direction) of one step.
  std::pair<double, double> normal_pair() {
    const std::uint64_t r1 = next(), r2 = next();
    const double u1 = static_cast<double>((r1 >> 11) + 1) * 0x1p-53;
    const double u2 = static_cast<double>(r2 >> 11) * 0x1p-53;
    const double rho = std::sqrt(-2.0 * std::log(u1));
    const double theta = 6.283185307179586 * u2;
    const double xi_speed = rho * std::cos(theta);
    const double xi_direction = rho * std::sin(theta);
    return {xi_speed, xi_direction};
  }
};

// The samples of the recipe: exact OU steps, speed clipped.
std::vector<Eigen::Vector2d> reference_samples(const GaussMarkovParams& p, std::size_t n) {
  ReferenceGenerator gen(p.seed);
  const double h = p.sample_interval;
  double a[2], b[2];
  const double mu[2] = {p.mu_speed, p.mu_direction}, sigma[2] = {p.sigma_speed, p.sigma_direction},
               mean[2] = {p.mean_speed, p.mean_direction};
  for (int i = 0; i < 2; ++i) {
    const double m = mu[i] * h;
    a[i] = std::exp(-m);
    b[i] = sigma[i] * std::sqrt(-std::expm1(-2.0 * m) / (2.0 * mu[i]));
  }
  std::vector<Eigen::Vector2d> out{Eigen::Vector2d(mean[0], mean[1])};
  while (out.size() < n) {
    const auto xi = gen.normal_pair();
    const double xis[2] = {xi.first, xi.second};
    Eigen::Vector2d x;
    for (int i = 0; i < 2; ++i) {
      // volatile: each product rounded before the addition (no fused multiply-add).
      const volatile double decayed = a[i] * (out.back()[i] - mean[i]);
      const double drift = mean[i] + decayed;
      const volatile double noise = b[i] * xis[i];
      x[i] = drift + noise;
    }
    x[0] = std::min(std::max(x[0], p.speed_min), p.speed_max);
    out.push_back(x);
  }
  return out;
}

TEST(GaussMarkovCurrent, ReferenceGeneratorMatchesThePublishedSplitmix64Values) {
  // The first outputs of splitmix64 from state 0 (Vigna's reference implementation).
  std::uint64_t z = 0;
  EXPECT_EQ(ReferenceGenerator::splitmix(z), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(ReferenceGenerator::splitmix(z), 0x6E789E6AA1B965F4ULL);
  EXPECT_EQ(ReferenceGenerator::splitmix(z), 0x06C45D188009454FULL);
  EXPECT_EQ(ReferenceGenerator::splitmix(z), 0xF88BB8A8724C81ECULL);
}

TEST(GaussMarkovCurrent, SamplesFollowTheDocumentedRecipeBitForBit) {
  GaussMarkovParams p = battery_gm_params();
  // Bounds active: the speed hits them (checked), so the clipping is covered too.
  p.mean_speed = 0.3;
  p.sigma_speed = 0.1;  // stationary std 0.22 m/s
  p.speed_min = 0.2;
  p.speed_max = 0.45;
  p.seed = 0xDEADBEEFCAFEF00DULL;
  constexpr std::size_t n = 2000;
  const auto expected = reference_samples(p, n);
  const auto got = GaussMarkovCurrent(p).samples(n);
  ASSERT_EQ(got.size(), n);
  std::size_t clipped = 0;
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(got[k].x(), expected[k].x()) << "speed sample " << k;
    ASSERT_EQ(got[k].y(), expected[k].y()) << "direction sample " << k;
    clipped += got[k].x() == p.speed_min || got[k].x() == p.speed_max;
  }
  EXPECT_GT(clipped, n / 10);
  // Unbounded, default seed 0.
  GaussMarkovParams q = battery_gm_params();
  q.seed = 0;
  EXPECT_EQ(GaussMarkovCurrent(q).samples(50), reference_samples(q, 50));
}

TEST(GaussMarkovCurrent, SameSeedSameCurrentDifferentSeedDifferent) {
  const GaussMarkovParams p = battery_gm_params();
  const GaussMarkovCurrent a(p), b(p);
  // Different query orders: b grows its cache to t = 500 s first.
  const CurrentDerivatives far = b.derivatives(500.0);
  EXPECT_TRUE((far.array() == a.derivatives(500.0).array()).all());
  for (double t = -5.0; t < 200.0; t += 0.37)
    ASSERT_TRUE((a.derivatives(t).array() == b.derivatives(t).array()).all()) << t;
  EXPECT_EQ(a.samples(300), b.samples(300));
  EXPECT_EQ(a.samples(300), GaussMarkovCurrent(p).samples(300));

  GaussMarkovParams q = p;
  q.seed = p.seed + 1;
  const auto sa = a.samples(100), sq = GaussMarkovCurrent(q).samples(100);
  EXPECT_EQ(sa[0], sq[0]);  // both start at the mean
  for (std::size_t k = 1; k < 100; ++k) {
    EXPECT_NE(sa[k].x(), sq[k].x()) << k;
    EXPECT_NE(sa[k].y(), sq[k].y()) << k;
  }
}

// At a knot the spline is (X_{k-1} + 4 X_k + X_{k+1}) / 6 of the samples; before -h it is
// the mean with zero derivatives; V = U (cos D, sin D).
TEST(GaussMarkovCurrent, SplineOfTheSamples) {
  const GaussMarkovParams p = battery_gm_params();
  const GaussMarkovCurrent c(p);
  const double h = p.sample_interval;
  const auto X = c.samples(60);
  for (int k = 0; k < 58; ++k) {
    const Eigen::Vector2d prev = k == 0 ? X[0] : X[k - 1];  // X_{-1} = mean = X_0
    const Eigen::Vector2d x = (prev + 4 * X[k] + X[k + 1]) / 6;
    const Eigen::Vector2d v = c.velocity(k * h);
    EXPECT_NEAR(v.x(), x.x() * std::cos(x.y()), 1e-15) << k;
    EXPECT_NEAR(v.y(), x.x() * std::sin(x.y()), 1e-15) << k;
  }
  for (double t : {-1e6, -10.0, -h * 1.0001}) {
    const CurrentDerivatives d = c.derivatives(t);
    EXPECT_EQ(d(0, 0), p.mean_speed * std::cos(p.mean_direction));
    EXPECT_EQ(d(1, 0), p.mean_speed * std::sin(p.mean_direction));
    EXPECT_EQ(d.rightCols<2>().cwiseAbs().maxCoeff(), 0.0);
  }
  // Between -h and 0 the spline already leans towards X_1.
  EXPECT_NE(c.velocity(-0.5 * h), c.velocity(-2 * h));
}

// Statistics of the unclipped processes over N = 200000 steps (after a burn-in of 200
// steps, where the variance deficit e^{-2 mu h k} of the start at the mean is < e^{-40}).
// With a = e^{-mu h}, the samples are a stationary AR(1) process of variance
// s2 = sigma^2 / (2 mu). Standard errors (large N, Gaussian AR(1)):
//   sample mean:        sqrt(s2 / N (1 + a) / (1 - a))
//   sample variance:    s2 sqrt(2 / N (1 + a^2) / (1 - a^2))
//   lag-1 autocorr.:    sqrt((1 - a^2) / N)          (Bartlett)
//   cross-correlation of the two independent processes (same a):
//                       sqrt((1 + a^2) / ((1 - a^2) N))
// Each estimate must be within 5 standard errors (a chance of 6e-7 per check for a random
// seed; here the seed is fixed, so the result is reproducible).
TEST(GaussMarkovCurrent, LongSampleMatchesTheProcessStatistics) {
  GaussMarkovParams p;
  p.mean_speed = 2.0;
  p.mean_direction = -1.0;
  p.mu_speed = 0.1;
  p.sigma_speed = 0.1;  // s2 = 0.05, std 0.22 m/s: 2 m/s is 9 std above the bound 0
  p.mu_direction = 0.1;
  p.sigma_direction = 0.2;
  p.sample_interval = 1.0;
  p.seed = 2024;
  constexpr std::size_t burn = 200, N = 200000;
  const auto all = GaussMarkovCurrent(p).samples(burn + N);
  const double a = std::exp(-0.1);
  const double mean[2] = {p.mean_speed, p.mean_direction};
  const double sigma[2] = {p.sigma_speed, p.sigma_direction};
  std::vector<double> centred[2];
  for (int i = 0; i < 2; ++i) {
    SCOPED_TRACE(i == 0 ? "speed" : "direction");
    const double s2 = sigma[i] * sigma[i] / (2 * 0.1);
    std::vector<double> x(N);
    for (std::size_t k = 0; k < N; ++k) x[k] = all[burn + k][i];
    if (i == 0) {
      EXPECT_GT(*std::min_element(x.begin(), x.end()), 0.0);  // never clipped
    }
    double m = 0;
    for (double v : x) m += v;
    m /= N;
    double var = 0, lag1 = 0;
    for (std::size_t k = 0; k < N; ++k) var += (x[k] - m) * (x[k] - m);
    for (std::size_t k = 0; k + 1 < N; ++k) lag1 += (x[k] - m) * (x[k + 1] - m);
    var /= N;
    lag1 /= N * var;
    EXPECT_NEAR(m, mean[i], 5 * std::sqrt(s2 / N * (1 + a) / (1 - a)));
    EXPECT_NEAR(var, s2, 5 * s2 * std::sqrt(2.0 / N * (1 + a * a) / (1 - a * a)));
    EXPECT_NEAR(lag1, a, 5 * std::sqrt((1 - a * a) / N));
    centred[i].resize(N);
    for (std::size_t k = 0; k < N; ++k) centred[i][k] = (x[k] - m) / std::sqrt(var);
  }
  double cross = 0;
  for (std::size_t k = 0; k < N; ++k) cross += centred[0][k] * centred[1][k];
  EXPECT_NEAR(cross / N, 0.0, 5 * std::sqrt((1 + a * a) / ((1 - a * a) * N)));
}

// With the bounds active (a stationary std 0.45 m/s against a band of 0.2 m/s, so most
// samples are clipped) the spline's speed |V| stays within them at every time: it is a
// convex combination of samples. |V| = hypot(U cos D, U sin D) carries a few ulps of
// rounding, hence the 4 eps relative margin.
TEST(GaussMarkovCurrent, SpeedBoundsHoldForTheSpline) {
  GaussMarkovParams p = battery_gm_params();
  p.mean_speed = 0.5;
  p.speed_min = 0.4;
  p.speed_max = 0.6;
  p.sigma_speed = 0.2;
  p.mu_speed = 0.1;
  p.sample_interval = 0.5;
  const GaussMarkovCurrent c(p);
  const auto X = c.samples(4000);
  std::size_t at_min = 0, at_max = 0;
  for (const auto& x : X) {
    at_min += x.x() == p.speed_min;
    at_max += x.x() == p.speed_max;
  }
  EXPECT_GT(at_min, X.size() / 10);
  EXPECT_GT(at_max, X.size() / 10);
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1990.0);
  double lowest = kInf, highest = 0;
  for (int i = 0; i < 20000; ++i) {
    const double speed = c.velocity(uniform(gen)).norm();
    lowest = std::min(lowest, speed);
    highest = std::max(highest, speed);
  }
  EXPECT_GE(lowest, p.speed_min * (1 - 4 * kEps));
  EXPECT_LE(highest, p.speed_max * (1 + 4 * kEps));
  // The bounds are reached closely where runs of samples sit on them.
  EXPECT_LT(lowest, p.speed_min + 0.01);
  EXPECT_GT(highest, p.speed_max - 0.01);
}

TEST(GaussMarkovCurrent, SampleCapAndBadTimes) {
  GaussMarkovParams p = battery_gm_params();
  const GaussMarkovCurrent c(p);
  const double h = p.sample_interval;
  EXPECT_EQ(c.max_time(), static_cast<double>(GaussMarkovCurrent::kMaxSamples - 3) * h);
  EXPECT_TRUE(throws_invalid([&] { c.derivatives(c.max_time() + h); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { c.derivatives(1e300); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { c.derivatives(kNaN); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { c.derivatives(kInf); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { c.samples(GaussMarkovCurrent::kMaxSamples + 1); }, "n"));
  try {
    c.derivatives(c.max_time() * 2);
    ADD_FAILURE() << "nothing thrown";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(contains(e.what(), "kMaxSamples")) << e.what();
  }
}

TEST(GaussMarkovCurrent, ReprNamesEveryParameter) {
  const std::string r = GaussMarkovCurrent(battery_gm_params()).repr();
  for (const char* name : {"GaussMarkovCurrent(", "mean_speed=0.5", "mean_direction=", "mu_speed=",
                           "sigma_speed=", "mu_direction=", "sigma_direction=",
                           "speed_bounds=(0, inf)", "sample_interval=2", "seed=12345"})
    EXPECT_TRUE(contains(r, name)) << name << " in " << r;
}

TEST(GaussMarkovCurrent, BadParameters) {
  const auto bad = [](auto change, const std::string& name) {
    GaussMarkovParams p = battery_gm_params();
    change(p);
    return throws_invalid([&] { GaussMarkovCurrent c(p); }, name) &&
           throws_invalid([&] { p.validate(); }, name);
  };
  using P = GaussMarkovParams;
  EXPECT_TRUE(bad([](P& p) { p.mean_speed = -0.1; }, "mean_speed"));
  EXPECT_TRUE(bad([](P& p) { p.mean_speed = kNaN; }, "mean_speed"));
  EXPECT_TRUE(bad([](P& p) { p.mean_direction = kInf; }, "mean_direction"));
  EXPECT_TRUE(bad([](P& p) { p.mu_speed = 0.0; }, "mu_speed"));
  EXPECT_TRUE(bad([](P& p) { p.mu_speed = -1.0; }, "mu_speed"));
  EXPECT_TRUE(bad([](P& p) { p.mu_speed = kInf; }, "mu_speed"));
  EXPECT_TRUE(bad([](P& p) { p.sigma_speed = -0.01; }, "sigma_speed"));
  EXPECT_TRUE(bad([](P& p) { p.sigma_speed = kNaN; }, "sigma_speed"));
  EXPECT_TRUE(bad([](P& p) { p.mu_direction = 0.0; }, "mu_direction"));
  EXPECT_TRUE(bad([](P& p) { p.sigma_direction = -1.0; }, "sigma_direction"));
  EXPECT_TRUE(bad([](P& p) { p.sigma_direction = kInf; }, "sigma_direction"));
  EXPECT_TRUE(bad([](P& p) { p.sample_interval = 0.0; }, "sample_interval"));
  EXPECT_TRUE(bad([](P& p) { p.sample_interval = -1.0; }, "sample_interval"));
  EXPECT_TRUE(bad([](P& p) { p.sample_interval = kNaN; }, "sample_interval"));
  EXPECT_TRUE(bad([](P& p) { p.speed_min = -0.1; }, "speed_bounds"));
  EXPECT_TRUE(bad([](P& p) { p.speed_min = kInf; }, "speed_bounds"));
  EXPECT_TRUE(bad([](P& p) { p.speed_max = kNaN; }, "speed_bounds"));
  EXPECT_TRUE(bad(
      [](P& p) {
        p.speed_min = 0.4;
        p.speed_max = 0.3;
      },
      "speed_bounds"));
  EXPECT_TRUE(bad([](P& p) { p.speed_min = 0.6; }, "speed_bounds"));  // mean 0.5 below it
  EXPECT_TRUE(bad([](P& p) { p.speed_max = 0.4; }, "speed_bounds"));  // mean 0.5 above it
  // Accepted edge cases: the mean on a bound, zero sigmas, an infinite maximum.
  GaussMarkovParams ok = battery_gm_params();
  ok.speed_min = ok.speed_max = ok.mean_speed;
  ok.sigma_speed = ok.sigma_direction = 0.0;
  EXPECT_NO_THROW(ok.validate());
  const GaussMarkovCurrent still(ok);
  for (const auto& x : still.samples(20)) EXPECT_EQ(x, still.samples(1)[0]);
}

// ---------------------------------------------------------------- TabulatedCurrent

TEST(TabulatedCurrent, PassesThroughThePointsWithNaturalEnds) {
  const std::vector<double> t{0.0, 1.0, 2.5, 3.0, 5.0, 6.0}, vx{0.1, 0.3, -0.2, 0.0, 0.4, 0.1},
      vy{1.0, 0.5, 0.7, 0.2, -0.1, 0.0};
  const TabulatedCurrent c(t, vx, vy);
  EXPECT_EQ(c.t(), t);
  EXPECT_EQ(c.V_cx(), vx);
  EXPECT_EQ(c.V_cy(), vy);
  for (std::size_t i = 0; i < t.size(); ++i) {
    const Eigen::Vector2d v = c.velocity(t[i]);
    EXPECT_DOUBLE_EQ(v.x(), vx[i]) << i;
    EXPECT_DOUBLE_EQ(v.y(), vy[i]) << i;
  }
  // Natural spline: zero second derivative at both ends (the curvature of these data is of
  // order 1 m/s^3, rounding 1e-15 of it).
  for (double te : {t.front(), t.back()}) {
    const CurrentDerivatives d = c.derivatives(te);
    EXPECT_NEAR(d(0, 2), 0.0, 1e-14);
    EXPECT_NEAR(d(1, 2), 0.0, 1e-14);
  }
  // Not the trivial piecewise-linear interpolant: the curvature inside is nonzero.
  EXPECT_GT(std::abs(c.derivatives(2.5)(0, 2)), 0.1);
  EXPECT_TRUE(contains(c.repr(), "TabulatedCurrent(6 points"));
}

// Data from a smooth function: away from the ends (where the natural condition is an O(h^2)
// error that decays by 2 - sqrt(3) = 0.27 per interval) the cubic spline's error is at most
// 5 h^4 / 384 max|f''''| (Hall's bound for the spline with exact end slopes, which the
// natural one matches there) and O(h^4), so halving h divides it by 16. The middle third of
// [0, 20] is >= 33 intervals from the ends for h = 0.2: the end error there is < 1e-18.
TEST(TabulatedCurrent, FourthOrderAccurateInTheInterior) {
  const auto f = [](double t) { return std::sin(0.8 * t) + 0.3 * std::cos(0.5 * t); };
  const auto max_error = [&](double h) {
    std::vector<double> t, vx, vy;
    for (int i = 0; i * h <= 20.0 + 1e-12; ++i) {
      t.push_back(i * h);
      vx.push_back(f(i * h));
      vy.push_back(-f(i * h));
    }
    const TabulatedCurrent c(t, vx, vy);
    double e = 0;
    for (std::size_t i = 0; i + 1 < t.size(); ++i) {
      const double tm = 0.5 * (t[i] + t[i + 1]);
      if (tm < 20.0 / 3 || tm > 40.0 / 3) continue;
      const Eigen::Vector2d v = c.velocity(tm);
      e = std::max({e, std::abs(v.x() - f(tm)), std::abs(v.y() + f(tm))});
    }
    return e;
  };
  const double e1 = max_error(0.2), e2 = max_error(0.1);
  // |f''''| <= 0.8^4 + 0.3 * 0.5^4 = 0.43.
  EXPECT_LT(e1, 5 * std::pow(0.2, 4) / 384 * 0.43);
  const double order = std::log2(e1 / e2);
  EXPECT_NEAR(order, 4.0, 0.3) << e1 << " " << e2;
}

TEST(TabulatedCurrent, OutsideTheTimeRange) {
  const TabulatedCurrent c({1.0, 2.0, 3.0, 4.0}, {0, 0, 0, 0}, {1, 1, 1, 1});
  EXPECT_NO_THROW(c.derivatives(1.0));
  EXPECT_NO_THROW(c.derivatives(4.0));
  for (double t : {0.999, 4.001, -1e9, kNaN}) {
    EXPECT_TRUE(throws_invalid([&] { c.derivatives(t); }, "t")) << t;
  }
  try {
    c.derivatives(5.0);
    ADD_FAILURE() << "nothing thrown";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(contains(e.what(), "outside the table's time range [1, 4] s")) << e.what();
  }
  // Constant data: a constant current with zero derivatives inside.
  const CurrentDerivatives d = c.derivatives(2.7);
  EXPECT_NEAR(d(1, 0), 1.0, 1e-15);
  EXPECT_NEAR(d.rightCols<2>().cwiseAbs().maxCoeff(), 0.0, 1e-15);
}

TEST(TabulatedCurrent, BadInput) {
  using V = std::vector<double>;
  const V t4{0, 1, 2, 3}, z4{0, 0, 0, 0};
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent({0, 1, 2}, {0, 0, 0}, {0, 0, 0}); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent({}, {}, {}); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent(t4, {0, 0, 0}, z4); }, "V_cx"));
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent(t4, z4, {0, 0, 0, 0, 0}); }, "V_cy"));
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent({0, 1, kNaN, 3}, z4, z4); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent(t4, {0, kInf, 0, 0}, z4); }, "V_cx"));
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent(t4, z4, {0, 0, 0, kNaN}); }, "V_cy"));
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent({0, 1, 1, 3}, z4, z4); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { TabulatedCurrent({0, 2, 1, 3}, z4, z4); }, "t"));
  try {
    TabulatedCurrent({0, 1, 1, 3}, z4, z4);
    ADD_FAILURE() << "nothing thrown";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(contains(e.what(), "strictly increasing")) << e.what();
  }
}

// ---------------------------------------------------------------- FunctionCurrent

// The fourth-order differences are exact (to rounding) for polynomials of degree <= 4 (V')
// and <= 5 (V''): V = (t^4, t^5 / 20) at t = 1.5, h = 0.1. Rounding: values of size 8,
// differences of 1e-15 * 8 / h and / h^2.
TEST(FunctionCurrent, CentralDifferencesExactForLowDegreePolynomials) {
  const auto f = FunctionCurrent::from_velocity(
      [](double t) { return Eigen::Vector2d(t * t * t * t, std::pow(t, 5) / 20); }, "poly", 0.1);
  EXPECT_EQ(f->step(), 0.1);
  const double t = 1.5;
  const CurrentDerivatives d = f->derivatives(t);
  EXPECT_EQ(d(0, 0), std::pow(t, 4));
  EXPECT_NEAR(d(0, 1), 4 * t * t * t, 1e-12);
  EXPECT_NEAR(d(0, 2), 12 * t * t, 1e-11);
  EXPECT_NEAR(d(1, 2), std::pow(t, 3), 1e-11);
  // V_cy' of t^5/20 has the truncation error: by Taylor expansion the stencil is
  // f' - h^4 f^(5) / 30, here f^(5) = 6.
  EXPECT_NEAR(d(1, 1), std::pow(t, 4) / 4 - 1e-4 * 6 / 30, 1e-12);
  EXPECT_EQ(f->repr(), "poly");
  EXPECT_EQ(FunctionCurrent::from_velocity(smooth_velocity)->step(), FunctionCurrent::kDefaultStep);
}

TEST(FunctionCurrent, FromDerivativesReturnsTheTable) {
  const auto f = FunctionCurrent::from_derivatives(smooth_table);
  EXPECT_EQ(f->step(), 0.0);
  EXPECT_EQ(f->repr(), "FunctionCurrent");
  for (double t : {-3.0, 0.0, 11.0}) EXPECT_EQ(f->derivatives(t), smooth_table(t));
}

TEST(FunctionCurrent, BadInput) {
  EXPECT_TRUE(throws_invalid([] { FunctionCurrent::from_velocity(nullptr); }, "fn"));
  EXPECT_TRUE(throws_invalid([] { FunctionCurrent::from_derivatives(nullptr); }, "fn"));
  for (double step : {0.0, -0.01, kNaN, kInf})
    EXPECT_TRUE(
        throws_invalid([&] { FunctionCurrent::from_velocity(smooth_velocity, "v", step); }, "step"))
        << step;
  // Non-finite results name the function; the differences see t + 2h as well.
  const auto v = FunctionCurrent::from_velocity(
      [](double t) { return Eigen::Vector2d(t > 1.0 ? kNaN : 0.0, 0.0); }, "my velocity", 0.1);
  EXPECT_NO_THROW(v->derivatives(0.0));
  EXPECT_TRUE(throws_invalid([&] { v->derivatives(0.9); }, "my velocity"));
  const auto table = FunctionCurrent::from_derivatives(
      [](double t) {
        CurrentDerivatives d = CurrentDerivatives::Zero();
        d(1, 2) = t > 0 ? kInf : 0.0;
        return d;
      },
      "my table");
  EXPECT_NO_THROW(table->derivatives(-1.0));
  EXPECT_TRUE(throws_invalid([&] { table->derivatives(1.0); }, "my table"));
  EXPECT_TRUE(throws_invalid([&] { table->derivatives(kNaN); }, "t"));
}

}  // namespace
