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
  InfeasibleReference(double time, const std::string& reason);
  double time() const noexcept { return time_; }

 private:
  double time_;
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
/// Throws InvalidArgument(name, "must be finite") unless `value` is finite.
void require_finite(const char* name, double value);
/// Throws unless value is finite and > 0.
void require_positive(const char* name, double value);
/// Throws unless value is finite and >= 0.
void require_non_negative(const char* name, double value);
}  // namespace detail

}  // namespace auvtrack
