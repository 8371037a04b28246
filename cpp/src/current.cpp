#include <auvtrack/current.hpp>
#include <auvtrack/errors.hpp>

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

// TEMPORARY (replaced by the models branch): GaussMarkovCurrent, TabulatedCurrent and
// FunctionCurrent are declared in current.hpp and implemented there.

}  // namespace auvtrack
