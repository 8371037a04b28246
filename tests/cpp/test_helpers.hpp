#pragma once
/// Small helpers shared by the C++ tests: finite differences, relative comparisons and
/// checks on thrown exceptions. No model equations live here (they live once, in cpp/).

#include <auvtrack/auvtrack.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace auvtrack_test {

/// True in the AddressSanitizer + UBSan build (unoptimized, ~10-50x slower), where the
/// brute-force reference searches check fewer random cases: the same code paths, fewer
/// repetitions. Every check runs with its full count in the regular build.
#ifdef AUVTRACK_TEST_SANITIZED
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif

inline auvtrack::PathPtr circle() { return std::make_shared<auvtrack::Circle>(); }
inline auvtrack::PathPtr figure_eight(double phase = 0.0) {
  return std::make_shared<auvtrack::FigureEight>(20.0, 0.01, Eigen::Vector2d::Zero(), phase);
}

/// Fourth-order central difference of samples f (uniform step h) at interior index i:
///   f'(t) = [f(t-2h) - 8 f(t-h) + 8 f(t+h) - f(t+2h)] / (12 h) - h^4 f^(5)(xi) / 30.
/// An error delta on each sample contributes at most (1 + 8 + 8 + 1) delta / (12 h)
/// = 1.5 delta / h.
inline double fd4(const std::vector<double>& f, std::size_t i, double h) {
  return (f[i - 2] - 8.0 * f[i - 1] + 8.0 * f[i + 1] - f[i + 2]) / (12.0 * h);
}

/// Same stencil on a function of t.
inline double fd4(const std::function<double(double)>& f, double t, double h) {
  return (f(t - 2 * h) - 8.0 * f(t - h) + 8.0 * f(t + h) - f(t + 2 * h)) / (12.0 * h);
}

inline double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

/// |a - b| <= rel * max(|a|, |b|) (exactly equal values always pass).
inline ::testing::AssertionResult near_rel(double a, double b, double rel) {
  const double d = std::abs(a - b), s = std::max(std::abs(a), std::abs(b));
  if (d <= rel * s) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << a << " vs " << b << ": relative difference " << (s > 0 ? d / s : d) << " > " << rel;
}

inline bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

/// Straight line with speed 0.2 exp(-t / tau): v_P' = -v_P / tau. For tau < m22 / Yv
/// (2.65 s) the sway damping cannot hold the side-slip: gamma' ~ (Yv - m22/tau) tan(gamma)
/// / (m11 - m22) > 0 grows, u_R = v_P cos(gamma) reaches zero in finite time.
inline auvtrack::PathPtr decaying_line(double tau) {
  return std::make_shared<auvtrack::FunctionPath>(
      [tau](double t) {
        auvtrack::PathDerivatives d = auvtrack::PathDerivatives::Zero();
        const double e = std::exp(-t / tau);
        d(0, 0) = 0.2 * tau * (1 - e);
        d(0, 1) = 0.2 * e;
        d(0, 2) = -0.2 * e / tau;
        d(0, 3) = 0.2 * e / (tau * tau);
        return d;
      },
      "decaying line");
}

/// Runs f, expects InvalidArgument whose parameter() and message both name `param`.
template <class F>
::testing::AssertionResult throws_invalid(F&& f, const std::string& param) {
  try {
    f();
  } catch (const auvtrack::InvalidArgument& e) {
    if (!contains(e.parameter(), param))
      return ::testing::AssertionFailure()
             << "InvalidArgument names parameter '" << e.parameter() << "', expected '" << param
             << "' (message: " << e.what() << ")";
    if (!contains(e.what(), param))
      return ::testing::AssertionFailure()
             << "message does not name '" << param << "': " << e.what();
    return ::testing::AssertionSuccess();
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure()
           << "expected InvalidArgument(" << param << "), got another exception: " << e.what();
  }
  return ::testing::AssertionFailure()
         << "expected InvalidArgument(" << param << "), nothing thrown";
}

/// State from six numbers.
inline auvtrack::State state(double x, double y, double psi, double u, double v, double r) {
  auvtrack::State s;
  s << x, y, psi, u, v, r;
  return s;
}

/// The vehicle exactly on the reference point.
inline auvtrack::State on_reference(const auvtrack::ReferencePoint& p) {
  return state(p.x, p.y, p.psi, p.u, p.v, p.r);
}

/// Position error |(x_e, y_e)| of a sample.
inline double position_error(const auvtrack::Sample& s) {
  return std::hypot(s.errors[0], s.errors[1]);
}

/// The sample closest to time t on a result grid.
inline const auvtrack::Sample& sample_at(const auvtrack::SimulationResult& r, double t) {
  const auvtrack::Sample* best = &r.samples.front();
  for (const auto& s : r.samples)
    if (std::abs(s.t - t) < std::abs(best->t - t)) best = &s;
  return *best;
}

}  // namespace auvtrack_test
