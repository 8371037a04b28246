#pragma once
/// @file simulator.hpp
/// Closed-loop simulation (SPEC section 7) and the steppers every front end uses.
///
/// The closed loop is one ODE over y = (x, y, psi, u, v, r, z1, beta) with z1 = gamma
/// ("sideslip") or u_R ("paper"); at each right-hand-side evaluation the reference point
/// is computed from (t, z), the controller maps (state, reference) to forces, and the
/// plant (its own parameters) gives the state derivative. The state lives in the
/// steppers; models, paths and controllers are immutable and shared.
///
/// simulate() is a ClosedLoopStepper advanced over the output grid. The FMUs use
/// ClosedLoopStepper (AUVClosedLoop), PlantStepper (AUVPlant) and TrackerStepper
/// (AUVTracker), so the same settings give the same numbers everywhere.

#include <auvtrack/controller.hpp>
#include <auvtrack/integrator.hpp>
#include <auvtrack/path.hpp>
#include <auvtrack/reference.hpp>
#include <auvtrack/vehicle.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <vector>

namespace auvtrack {

/// How the vehicle starts (SPEC section 7): exactly one form.
struct InitialCondition {
  enum class Kind { OnReference, PoseError, FullError, AbsoluteState };
  enum class Velocity { Rest, Reference, Given };

  Kind kind = Kind::OnReference;
  State values = State::Zero();     ///< errors (3 or 6 used) or the absolute state
  Velocity velocity = Velocity::Rest;  ///< for PoseError
  Vector3 given_velocity = Vector3::Zero();  ///< (u, v, r) for Velocity::Given

  static InitialCondition on_reference();
  /// (x_e, y_e, psi_e) with velocities at rest, on the reference, or given.
  static InitialCondition from_pose_error(const Vector3& pose_error,
                                          Velocity velocity = Velocity::Rest,
                                          const Vector3& given = Vector3::Zero());
  /// All six errors (x_e, y_e, psi_e, u_e, v_e, r_e).
  static InitialCondition from_errors(const State& errors);
  static InitialCondition from_state(const State& state);

  void validate() const;
  /// The absolute initial state for the reference point at t0.
  State resolve(const ReferencePoint& ref) const;
};

/// Time origin, reference formulation and start, solver settings.
struct SimulationSetup {
  double t0 = 0.0;
  Formulation formulation = Formulation::Sideslip;
  ReferenceStart reference_start{};
  SolverOptions solver{};
};

/// Everything at one time: state, forces, reference, errors, disturbance.
struct Sample {
  double t = 0;
  State state = State::Zero();
  Forces forces{};
  ReferencePoint reference{};
  State errors = State::Zero();  ///< (x_e, y_e, psi_e, u_e, v_e, r_e)
  Vector3 disturbance = Vector3::Zero();
};

struct SimulationResult {
  std::vector<Sample> samples;
  SolverStats stats;
};

/// Disturbance: constant (held; a change reinitializes the solver) or a function of t.
class Disturbance {
 public:
  Disturbance() = default;
  explicit Disturbance(const Vector3& constant);
  explicit Disturbance(DisturbanceFunction fn);
  Vector3 at(double t) const;
  bool is_function() const noexcept { return static_cast<bool>(fn_); }
  const Vector3& constant() const noexcept { return constant_; }

 private:
  Vector3 constant_ = Vector3::Zero();
  DisturbanceFunction fn_;
};

/// The closed loop advanced piecewise.
class ClosedLoopStepper {
 public:
  static constexpr int kSize = 8;
  using Vector = Eigen::Matrix<double, kSize, 1>;

  /// Snapshot of the stepper: no pointers, only numbers (FMU state serialization).
  struct Snapshot {
    double t = 0;
    Vector y = Vector::Zero();
    Vector3 disturbance = Vector3::Zero();
  };

  ClosedLoopStepper(const VehicleParams& plant, PathPtr path, ControllerPtr controller,
                    const InitialCondition& initial = InitialCondition::on_reference(),
                    const SimulationSetup& setup = {}, const Disturbance& disturbance = {});
  ~ClosedLoopStepper();
  ClosedLoopStepper(const ClosedLoopStepper&) = delete;
  ClosedLoopStepper& operator=(const ClosedLoopStepper&) = delete;

  /// Integrate to t >= time() (CV_NORMAL, interpolated output; no restart).
  void advance_to(double t);
  /// Never integrate (nor evaluate the path, the controller or a disturbance function)
  /// beyond t_stop [s]; advance_to() past it is an error. simulate() sets it to t_end.
  void set_stop_time(double t_stop);
  double time() const noexcept { return t_; }
  State state() const { return y_.head<6>(); }
  ReferenceState reference_state() const { return y_.tail<2>(); }
  /// All signals at the current time.
  Sample sample() const;
  Forces forces() const { return sample().forces; }

  /// Hold a constant disturbance from now on; reinitializes only if it changed.
  void set_disturbance(const Vector3& d);
  /// A time-varying disturbance from now on (reinitializes).
  void set_disturbance(DisturbanceFunction fn);

  Snapshot save() const;
  /// Continue from a snapshot (reinitializes the solver; a function disturbance is kept).
  void restore(const Snapshot& s);
  SolverStats stats() const;

  const Vehicle& plant() const noexcept { return plant_; }
  const ReferenceModel& reference_model() const noexcept { return reference_; }
  const ControllerPtr& controller() const noexcept { return controller_; }

 private:
  void rhs(double t, const double* y, double* ydot) const;
  Sample sample_at(double t, const Vector& y) const;

  Vehicle plant_;
  ControllerPtr controller_;
  ReferenceModel reference_;
  Disturbance disturbance_;
  std::unique_ptr<Integrator> integrator_;
  double t_ = 0;
  double stop_time_ = Integrator::kNoStopTime;
  Vector y_ = Vector::Zero();
};

/// Batch simulation on the grid t0, t0 + dt, ..., t_end (time_grid()).
SimulationResult simulate(const VehicleParams& plant, PathPtr path, ControllerPtr controller,
                          double t_end, double dt,
                          const InitialCondition& initial = InitialCondition::on_reference(),
                          const SimulationSetup& setup = {},
                          const Disturbance& disturbance = {});

/// Receives the samples of a streaming simulate(), in time order.
using SampleSink = std::function<void(const Sample&)>;

/// The same simulation without storing it: each grid sample is handed to `sink` as soon
/// as it is computed (e.g. written straight into the caller's arrays, one per signal).
/// Returns the solver statistics. An exception thrown by the sink ends the run.
SolverStats simulate(const SampleSink& sink, const VehicleParams& plant, PathPtr path,
                     ControllerPtr controller, double t_end, double dt,
                     const InitialCondition& initial = InitialCondition::on_reference(),
                     const SimulationSetup& setup = {}, const Disturbance& disturbance = {});

/// The vehicle alone with held inputs (AUVPlant, Vehicle::simulate).
class PlantStepper {
 public:
  struct Snapshot {
    double t = 0;
    State state = State::Zero();
    Forces forces{};
    Vector3 disturbance = Vector3::Zero();
  };

  PlantStepper(const VehicleParams& params, const State& initial_state, double t0 = 0.0,
               const SolverOptions& options = {});
  ~PlantStepper();
  PlantStepper(const PlantStepper&) = delete;
  PlantStepper& operator=(const PlantStepper&) = delete;

  /// Hold (F_u, F_r) and the disturbance from now on; reinitializes only on a change.
  void set_inputs(const Forces& f, const Vector3& disturbance = Vector3::Zero());
  void advance_to(double t, bool stop_exactly = false);
  double time() const noexcept { return t_; }
  const State& state() const noexcept { return state_; }
  /// Replace the state at the current time (reinitializes).
  void set_state(const State& s);
  State derivatives() const;
  Snapshot save() const;
  void restore(const Snapshot& s);
  SolverStats stats() const;
  const Vehicle& vehicle() const noexcept { return vehicle_; }

 private:
  Vehicle vehicle_;
  std::unique_ptr<Integrator> integrator_;
  double t_ = 0;
  State state_ = State::Zero();
  Forces forces_{};
  Vector3 disturbance_ = Vector3::Zero();
  bool dirty_ = true;
};

/// Reference + controller, fed with a measured state (AUVTracker). The reference state
/// is integrated internally; outputs depend directly on the measured state.
class TrackerStepper {
 public:
  struct Snapshot {
    double t = 0;
    ReferenceState z = ReferenceState::Zero();
  };

  TrackerStepper(PathPtr path, ControllerPtr controller, const SimulationSetup& setup = {});
  ~TrackerStepper();
  TrackerStepper(const TrackerStepper&) = delete;
  TrackerStepper& operator=(const TrackerStepper&) = delete;

  void advance_to(double t);
  double time() const noexcept { return t_; }
  ReferencePoint reference() const;
  /// Controller output, reference and errors for the measured state at the current time.
  Sample respond(const State& measured) const;
  Snapshot save() const;
  void restore(const Snapshot& s);
  SolverStats stats() const;

 private:
  ControllerPtr controller_;
  ReferenceModel reference_;
  std::unique_ptr<Integrator> integrator_;
  double t_ = 0;
  ReferenceState z_ = ReferenceState::Zero();
};

}  // namespace auvtrack
