#include <auvtrack/errors.hpp>

#include <cmath>
#include <sstream>

namespace auvtrack {

InvalidArgument::InvalidArgument(std::string parameter, const std::string& constraint)
    : Error(parameter + ": " + constraint), parameter_(std::move(parameter)) {}

InfeasibleReference::InfeasibleReference(double time, const std::string& reason, Cause cause)
    : Error("infeasible reference at t = " + detail::format_number(time, 10) + " s: " + reason),
      time_(time),
      reason_(reason),
      cause_(cause) {}

SolverError::SolverError(int flag, std::string flag_name, double time, const std::string& detail)
    : Error("CVODE failed with " + flag_name + " (flag " + std::to_string(flag) +
            ") at t = " + detail::format_number(time, 10) + " s" +
            (detail.empty() ? std::string() : ": " + detail)),
      flag_(flag),
      flag_name_(std::move(flag_name)),
      time_(time) {}

namespace detail {

std::string format_number(double x, int digits) {
  std::ostringstream os;
  os.precision(digits);
  os << x;
  return os.str();
}

std::string exact(double x) { return format_number(x, 17); }

void throw_non_finite(const char* name, double value) {
  std::ostringstream os;
  os << "must be finite (got " << value << ")";
  throw NonFiniteValue(name, os.str());
}

void throw_non_finite(const char* name, const double* values, std::size_t n) {
  std::size_t i = 0;
  while (i < n && std::isfinite(values[i])) ++i;
  std::ostringstream os;
  os << "must be finite (got " << (i < n ? values[i] : 0.0) << " at index " << i << ")";
  throw NonFiniteValue(name, os.str());
}

void throw_non_finite_result(const char* function) {
  throw NonFiniteValue(function,
                       "the result is not finite although every argument is (overflow of "
                       "double precision): the arguments or parameters are too extreme (too large, "
                       "or a divisor such as a mass or the look-ahead distance too small)");
}

void throw_unresolved(const char* name, double value, double limit, const char* unit) {
  std::ostringstream os;
  os.precision(6);
  os << "lost double precision: |" << name << "| must be < " << limit << " " << unit << " (got "
     << value << " " << unit << "; beyond that, neighbouring doubles are more than "
     << limit * 0x1p-52 << " " << unit << " apart)";
  throw InvalidArgument(name, os.str());
}

void require_positive(const char* name, double value) {
  if (!std::isfinite(value) || !(value > 0.0)) {
    std::ostringstream os;
    os << "must be finite and > 0 (got " << value << ")";
    throw InvalidArgument(name, os.str());
  }
}

void require_non_negative(const char* name, double value) {
  if (!std::isfinite(value) || !(value >= 0.0)) {
    std::ostringstream os;
    os << "must be finite and >= 0 (got " << value << ")";
    throw InvalidArgument(name, os.str());
  }
}

}  // namespace detail
}  // namespace auvtrack
