#pragma once
/// @file signals.hpp
/// The signal table: every closed-loop signal of a Sample and every field of a
/// ReferencePoint, with its name, SI unit and a one-line description. The Python results
/// (auvtrack.SIGNALS, REFERENCE_SIGNALS, their units and descriptions, the CSV and pandas
/// columns) and the FMU output variables take them from here.

#include <auvtrack/reference.hpp>
#include <auvtrack/simulator.hpp>

#include <string>
#include <vector>

namespace auvtrack {

/// One closed-loop signal: a number of a Sample.
struct SampleSignal {
  enum class Part { Time, State, Forces, Errors, Disturbance, Relative, Current };
  const char* name;         ///< e.g. "psi_e"
  const char* unit;         ///< SI unit, e.g. "rad", "N m"
  const char* description;  ///< one line, lower case
  Part part;                ///< where in the Sample it lives
  int index;                ///< index within that part

  /// The signal's value in s.
  double of(const Sample& s) const noexcept {
    switch (part) {
      case Part::Time:
        return s.t;
      case Part::State:
        return s.state[index];
      case Part::Forces:
        return index == 0 ? s.forces.F_u : s.forces.F_r;
      case Part::Errors:
        return s.errors[index];
      case Part::Disturbance:
        return s.disturbance[index];
      case Part::Relative:
        return s.relative_velocity[index];
      case Part::Current:
        return s.current[index];
    }
    return 0.0;
  }
};

/// One reference signal: a field of a ReferencePoint.
struct ReferenceSignal {
  const char* name;         ///< the field name, e.g. "gamma"
  const char* unit;         ///< SI unit
  const char* description;  ///< one line, lower case
  double ReferencePoint::* member;
};

/// The closed-loop signals in order: t; the state x, y, psi, u, v, r; the forces F_u, F_r;
/// the errors x_e, y_e, psi_e, u_e, v_e, r_e; the disturbance X_ext, Y_ext, N_ext; the
/// velocities relative to the water u_r, v_r; the current V_cx, V_cy.
const std::vector<SampleSignal>& sample_signals();
/// The ReferencePoint fields in declaration order (t, x, y, x_dot, ..., F_u, F_r).
const std::vector<ReferenceSignal>& reference_signals();
/// The entry named `name`; throws InvalidArgument("signal", ...) if there is none.
const SampleSignal& sample_signal(const std::string& name);
const ReferenceSignal& reference_signal(const std::string& name);

}  // namespace auvtrack
