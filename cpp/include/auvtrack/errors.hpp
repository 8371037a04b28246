#pragma once
/// @file errors.hpp
/// The exception hierarchy of auvtrack.
///
///   Error                  base of everything the library throws
///   ├── InvalidArgument    a parameter violates its constraint (Python: ValueError)
///   │   └── NonFiniteValue an argument or a computed result is NaN or infinite
///   ├── InfeasibleReference the reference cannot be continued (u_R <= 0, v_P <= 0),
///   │                      carries the time (Python: auvtrack.InfeasibleReferenceError)
///   └── SolverError        CVODE failed, carries the flag name and the time
///                          (Python: auvtrack.SolverError)

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace auvtrack {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A bad argument. The message names the parameter and the violated constraint.
class InvalidArgument : public Error {
 public:
  InvalidArgument(std::string parameter, const std::string& constraint);
  const std::string& parameter() const noexcept { return parameter_; }

 private:
  std::string parameter_;
};

/// A NaN or infinite argument, or a non-finite result computed from finite arguments
/// (overflow). Thrown by the detail::require_finite family. Inside an integrator's
/// right-hand side it counts as a non-finite derivative: CVODE retries with a smaller step
/// (a trial state may overflow where the solution does not), and fails with a SolverError
/// if it cannot get past.
class NonFiniteValue : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

/// The reference generator cannot continue at time `time()` [s].
class InfeasibleReference : public Error {
 public:
  /// What makes it infeasible. Path: a property of the path at that time alone (its speed
  /// v_P reaches zero); the integrator then retries with smaller steps and so locates the
  /// time. Reference: the integrated reference state (u_R reaching zero).
  enum class Cause { Path, Reference };

  InfeasibleReference(double time, const std::string& reason, Cause cause = Cause::Reference);
  double time() const noexcept { return time_; }
  const std::string& reason() const noexcept { return reason_; }
  Cause cause() const noexcept { return cause_; }

 private:
  double time_;
  std::string reason_;
  Cause cause_;
};

/// CVODE returned a failure flag (`flag_name()`, e.g. "CV_TOO_MUCH_WORK") at `time()` [s].
class SolverError : public Error {
 public:
  SolverError(int flag, std::string flag_name, double time, const std::string& detail = "");
  int flag() const noexcept { return flag_; }
  const std::string& flag_name() const noexcept { return flag_name_; }
  double time() const noexcept { return time_; }

 private:
  int flag_;
  std::string flag_name_;
  double time_;
};

namespace detail {
/// x with `digits` significant digits (the one number formatter of every message).
std::string format_number(double x, int digits = 12);
/// x with all 17 significant digits (messages comparing nearby times).
std::string exact(double x);
/// The one validation path for numeric arguments and results. Each check is inline and
/// branch-light (cheap enough for a right-hand side); the message is built out of line.
[[noreturn]] void throw_non_finite(const char* name, double value);
[[noreturn]] void throw_non_finite(const char* name, const double* values, std::size_t n);
[[noreturn]] void throw_non_finite_result(const char* function);

/// Throws NonFiniteValue(name, "must be finite (got ...)") unless `value` is finite.
inline void require_finite(const char* name, double value) {
  if (!std::isfinite(value)) throw_non_finite(name, value);
}
/// The same for n values (a vector argument); the message gives the first bad entry.
inline bool all_finite(const double* values, std::size_t n) {
  bool ok = true;
  for (std::size_t i = 0; i < n; ++i) ok &= std::isfinite(values[i]);
  return ok;
}
inline void require_finite(const char* name, const double* values, std::size_t n) {
  if (!all_finite(values, n)) throw_non_finite(name, values, n);
}
/// A result computed from finite arguments: throws NonFiniteValue(function, "overflows
/// ...") unless every value is finite. Call after the arguments were checked.
inline void require_finite_result(const char* function, const double* values, std::size_t n) {
  if (!all_finite(values, n)) throw_non_finite_result(function);
}
/// Lost precision: beyond |value| = limit, neighbouring doubles are more than
/// limit * 2^-52 apart. kMaxTime = 2^33 s (about 272 years): below it times are resolved to
/// better than 1 us; kMaxPhase = 2^32 rad: below it a path's angle rate t + phase is
/// resolved to better than 1e-6 rad.
constexpr double kMaxTime = 8589934592.0;   // 2^33 s
constexpr double kMaxPhase = 4294967296.0;  // 2^32 rad
[[noreturn]] void throw_unresolved(const char* name, double value, double limit, const char* unit);
/// Throws NonFiniteValue unless finite, InvalidArgument(name, "... double precision ...")
/// unless |value| < limit.
inline void require_resolved(const char* name, double value, double limit, const char* unit) {
  if (!(std::abs(value) < limit)) {
    if (!std::isfinite(value)) throw_non_finite(name, value);
    throw_unresolved(name, value, limit, unit);
  }
}
/// A time [s]: finite and |t| < kMaxTime.
inline void require_time(const char* name, double t) { require_resolved(name, t, kMaxTime, "s"); }
/// Throws unless value is finite and > 0.
void require_positive(const char* name, double value);
/// Throws unless value is finite and >= 0.
void require_non_negative(const char* name, double value);
}  // namespace detail

}  // namespace auvtrack
