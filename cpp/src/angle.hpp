#pragma once
/// @file angle.hpp
/// Private angle arithmetic of the models (controller.cpp, los.cpp, reference.cpp).

#include <cmath>

namespace auvtrack::detail {

constexpr double kPi = 3.14159265358979323846;

/// std::remainder(a, 2 pi), bit for bit: a - n 2 pi with n the integer nearest a / (2 pi)
/// (ties to even), in [-pi, pi]; it is exact. For |a| <= pi, n = 0 and the result is a.
/// For pi < |a| < 9.42 (below 3 pi), n = +-1 and a -+ 2 pi is exact in floating point
/// (the operands are within a factor of 2 of each other), hence the same number. Only
/// larger angles take the library call, far dearer than these. NaN in, NaN out.
inline double remainder_2pi(double a) {
  const double m = std::abs(a);
  if (m <= kPi) return a;
  if (m < 9.42) {
    const double r = a > 0.0 ? a - 2.0 * kPi : a + 2.0 * kPi;
    return r == 0.0 ? std::copysign(0.0, a) : r;  // a zero remainder has the sign of a
  }
  return std::remainder(a, 2.0 * kPi);
}

/// An angle wrapped to (-pi, pi], without an argument check (NaN in, NaN out).
inline double wrap_pi(double a) {
  double w = remainder_2pi(a);
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

}  // namespace auvtrack::detail
