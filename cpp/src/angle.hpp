#pragma once
/// @file angle.hpp
/// Private angle arithmetic of the models (controller.cpp, los.cpp, reference.cpp).

#include <cmath>

namespace auvtrack::detail {

constexpr double kPi = 3.14159265358979323846;

/// std::remainder(a, 2 pi): a - n 2 pi with n the integer nearest a / (2 pi), in
/// [-pi, pi]. For |a| <= pi that n is 0 (ties go to the even 0), so a itself is the exact
/// result: the library call, far dearer than a comparison, is made only for larger
/// angles. NaN in, NaN out.
inline double remainder_2pi(double a) {
  return std::abs(a) <= kPi ? a : std::remainder(a, 2.0 * kPi);
}

/// An angle wrapped to (-pi, pi], without an argument check (NaN in, NaN out).
inline double wrap_pi(double a) {
  double w = remainder_2pi(a);
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

}  // namespace auvtrack::detail
