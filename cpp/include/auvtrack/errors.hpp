#pragma once
/// @file errors.hpp
/// The exception hierarchy of auvtrack.
///
///   Error                  base of everything the library throws
///   ├── InvalidArgument    a parameter violates its constraint (Python: ValueError)
///   ├── InfeasibleReference the reference cannot be continued (u_R <= 0, v_P <= 0),
///   │                      carries the time (Python: auvtrack.InfeasibleReferenceError)
///   └── SolverError        CVODE failed, carries the flag name and the time
///                          (Python: auvtrack.SolverError)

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
/// x with all 17 significant digits (messages comparing nearby times).
std::string exact(double x);
/// Throws InvalidArgument(name, "must be finite") unless `value` is finite.
void require_finite(const char* name, double value);
/// Throws unless value is finite and > 0.
void require_positive(const char* name, double value);
/// Throws unless value is finite and >= 0.
void require_non_negative(const char* name, double value);
}  // namespace detail

}  // namespace auvtrack
