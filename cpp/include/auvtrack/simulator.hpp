#pragma once
/// @file simulator.hpp
/// Closed-loop and open-loop simulation, the output grid, and the steppers every front end
/// uses (docs/theory.md#simulation).
///
/// The closed loop is one ODE over y = (x, y, psi, u_r, v_r, r, z1, beta, xc) (u_r, v_r the
/// velocities relative to the water: u, v without a current) with z1 = gamma
/// ("sideslip") or u_R ("paper") and xc the controller's internal states
/// (Controller::state_size() of them, none for the inverse-dynamics controllers); at each
/// right-hand-side evaluation the reference point is computed from (t, z), the controller
/// maps (state, reference, xc) to forces and gives xc', and the plant (its own
/// parameters) gives the state derivative. The state lives in the
/// steppers; models, paths and controllers are immutable and shared.
///
/// simulate() is a ClosedLoopStepper advanced over the output grid, simulate_open_loop()
/// a PlantStepper. The FMUs use ClosedLoopStepper (AUVClosedLoop), PlantStepper (AUVPlant)
/// and TrackerStepper (AUVTracker), so the same settings give the same numbers everywhere.
/// All three steppers advance the same way: integrate (CV_NORMAL, interpolated output,
/// CVODE never evaluating past the stop time), check the accepted reference solution
/// (ReferenceModel::check_solution), and only then commit time and state; a solver
/// failure while the reference alone becomes infeasible is reported as that
/// InfeasibleReference, with its time.

#include <auvtrack/controller.hpp>
#include <auvtrack/current.hpp>
#include <auvtrack/integrator.hpp>
#include <auvtrack/path.hpp>
#include <auvtrack/reference.hpp>
#include <auvtrack/vehicle.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace auvtrack {

/// How the vehicle starts: exactly one form (docs/theory.md#simulation).
struct InitialCondition {
  enum class Kind { OnReference, PoseError, FullError, AbsoluteState };
  enum class Velocity { Rest, Reference, Given };

  Kind kind = Kind::OnReference;
  State values = State::Zero();              ///< errors (3 or 6 used) or the absolute state
  Velocity velocity = Velocity::Rest;        ///< for PoseError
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
  /// The absolute (over-ground) initial state for the reference point at t0. On the
  /// reference, the velocities are (u_R, v_R, r_R) plus the body components of the
  /// reference point's known current (u_R, v_R are relative to it); the errors are those of
  /// tracking_errors().
  State resolve(const ReferencePoint& ref) const;
};

/// Time origin, reference formulation and start, solver settings, and the water.
struct SimulationSetup {
  double t0 = 0.0;
  Formulation formulation = Formulation::Sideslip;
  ReferenceStart reference_start{};
  SolverOptions solver{};
  /// The current the plant feels (null: still water). TrackerStepper ignores it.
  CurrentPtr current;
  /// The current the reference generator and the controller are told (null: none; the
  /// same pointer as `current` for the exact one).
  CurrentPtr known_current;
};

/// Everything at one time: state, forces, reference, errors, disturbance.
struct Sample {
  double t = 0;
  State state = State::Zero();
  Forces forces{};
  ReferencePoint reference{};
  State errors = State::Zero();  ///< (x_e, y_e, psi_e, u_e, v_e, r_e)
  Vector3 disturbance = Vector3::Zero();
  Vector2 relative_velocity = Vector2::Zero();  ///< (u_r, v_r) [m/s], relative to the water
  /// (V_cx, V_cy) [m/s] the plant feels (TrackerStepper: the known current).
  Vector2 current = Vector2::Zero();
  /// The controller's internal states (Controller::state_names(); empty when stateless).
  std::vector<double> controller_state;
};

struct SimulationResult {
  std::vector<Sample> samples;
  SolverStats stats;
};

/// The output grid t0, t0 + dt, ..., t_end [s]: t_end itself is the last point, also when
/// t_end - t0 is not a multiple of dt (a grid point within 1e-9 dt of t_end is replaced by
/// it). Throws InvalidArgument unless t0, t_end are finite, dt > 0, t_end > t0 and
/// dt <= t_end - t0.
/// Throws InvalidArgument naming t0 / t_end / dt: non-finite, |t| >= 2^33 s (lost
/// precision, see detail::kMaxTime), t_end <= t0, dt not in (0, t_end - t0], or more than
/// kMaxGridPoints points.
std::vector<double> time_grid(double t0, double t_end, double dt);
/// The number of points of time_grid(t0, t_end, dt), with the same checks, without
/// building it.
std::size_t time_grid_size(double t0, double t_end, double dt);
/// Largest output grid: 10^8 points (a stored closed-loop result of that length holds
/// about 33 GB); a grid size is always a checked integer below it.
constexpr std::size_t kMaxGridPoints = 100000000;

/// Sampled open-loop trajectory (simulate_open_loop).
struct Trajectory {
  std::vector<double> t;      ///< the grid [s]
  std::vector<State> states;  ///< (x, y, psi, u, v, r) at every grid point
  long steps = 0;             ///< CVODE steps
  long rhs_evaluations = 0;   ///< right-hand-side evaluations
};

/// A constant force (X [N], Y [N]) fixed in the inertial frame (a steady push of wind or
/// waves, a towed load): in body axes it turns with the vehicle,
/// (X_ext, Y_ext) = R(psi)^T (X, Y), N_ext = 0.
struct InertialForce {
  double X = 0.0;  ///< [N] along the inertial x axis
  double Y = 0.0;  ///< [N] along the inertial y axis
  /// The body-frame disturbance (X_ext, Y_ext, N_ext) at heading psi [rad].
  Vector3 body(double psi) const;
  bool operator==(const InertialForce& o) const { return X == o.X && Y == o.Y; }
  bool operator!=(const InertialForce& o) const { return !(*this == o); }
  std::string repr() const;
};

/// The disturbance the plant feels (docs/theory.md#disturbances): a body-frame part, held
/// constant or a function of t, plus an optional InertialForce,
///   (X_ext, Y_ext, N_ext)(t, psi) = body(t) + R(psi)^T (X, Y, 0).
/// Either part may be absent (the default is no disturbance). A value: the steppers copy it.
class Disturbance {
 public:
  Disturbance() = default;
  /// A held body-frame (X_ext [N], Y_ext [N], N_ext [N m]), finite.
  explicit Disturbance(const Vector3& constant);
  /// A body-frame function of t (callable; its values are checked when evaluated).
  explicit Disturbance(DisturbanceFunction fn);
  /// An inertial-frame force alone (finite X, Y).
  explicit Disturbance(const InertialForce& force);
  /// A held body-frame part plus an inertial-frame force.
  Disturbance(const Vector3& constant, const InertialForce& force);
  /// A body-frame function of t plus an inertial-frame force.
  Disturbance(DisturbanceFunction fn, const InertialForce& force);
  /// This disturbance with its inertial part replaced by `force` (the body part kept).
  Disturbance with_inertial(const InertialForce& force) const;
  /// This disturbance without its inertial part.
  Disturbance body_only() const;
  /// This disturbance with its body part replaced by the held `constant` (the inertial
  /// part kept).
  Disturbance with_constant(const Vector3& constant) const;
  /// The body-frame (X_ext, Y_ext, N_ext) at time t [s] and heading psi [rad]: the body
  /// part plus R(psi)^T (X, Y, 0). Throws InvalidArgument("disturbance") when a function
  /// returns non-finite values.
  Vector3 at(double t, double psi) const;
  /// The body part is a function of t (else it is held).
  bool is_function() const noexcept { return static_cast<bool>(fn_); }
  /// There is an inertial-frame part.
  bool is_inertial() const noexcept { return inertial_.has_value(); }
  /// The held body-frame part (zero for a function).
  const Vector3& constant() const noexcept { return constant_; }
  const std::optional<InertialForce>& inertial() const noexcept { return inertial_; }
  /// The inertial part, (0, 0) when there is none.
  InertialForce inertial_or_zero() const noexcept { return inertial_.value_or(InertialForce{}); }
  /// Both are held (no function) and act the same (an absent inertial part equals (0, 0)):
  /// a stepper given an equal disturbance does not restart its solver.
  bool same_held(const Disturbance& o) const noexcept;

 private:
  Vector3 constant_ = Vector3::Zero();
  DisturbanceFunction fn_;
  std::optional<InertialForce> inertial_;
};

/// Open loop: the vehicle `params` from initial_state on the grid t [s] (strictly
/// increasing), with surge force F_u [N] and yaw torque F_r [N m] given at the grid points
/// and linear in between, and an optional disturbance: a body-frame function of t (X_ext [N], Y_ext
/// [N], N_ext [N m]) or, in the second form, any Disturbance (e.g. with an InertialForce). A
/// PlantStepper stopped exactly at every grid point (the inputs have kinks there). Returns the
/// state at every grid point. An optional current (null: still water) is felt by the vehicle;
/// initial_state and the returned states are over ground.
Trajectory simulate_open_loop(const VehicleParams& params, const State& initial_state,
                              const std::vector<double>& t, const std::vector<double>& F_u,
                              const std::vector<double>& F_r,
                              const DisturbanceFunction& disturbance = nullptr,
                              const SolverOptions& options = {}, CurrentPtr current = nullptr);

Trajectory simulate_open_loop(const VehicleParams& params, const State& initial_state,
                              const std::vector<double>& t, const std::vector<double>& F_u,
                              const std::vector<double>& F_r, const Disturbance& disturbance,
                              const SolverOptions& options = {}, CurrentPtr current = nullptr);

/// The closed loop advanced piecewise.
class ClosedLoopStepper {
 public:
  /// The vehicle and reference part of the integrated vector (the controller's internal
  /// states follow it).
  static constexpr int kSize = 8;
  using Vector = Eigen::Matrix<double, kSize, 1>;

  /// Snapshot of the stepper: no pointers, only numbers (FMU state serialization).
  struct Snapshot {
    double t = 0;
    Vector y = Vector::Zero();  ///< the integrated vector (relative velocities u_r, v_r)
    Vector3 disturbance = Vector3::Zero();
    /// The reference formulation of the stepper that saved it (z1 = gamma or u_R); empty
    /// when unknown (a snapshot built by hand). restore() rejects another formulation.
    std::optional<Formulation> formulation;
    /// The controller's internal states (Controller::state_size() of them).
    std::vector<double> controller;
    /// Their names (Controller::state_names() of the stepper that saved it); empty when
    /// unknown. restore() rejects a snapshot of a controller with other states.
    std::vector<std::string> controller_names;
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
  /// The over-ground state (x, y, psi, u, v, r).
  State state() const;
  ReferenceState reference_state() const { return y_.segment<2>(6); }
  /// The controller's internal states (Controller::state_names()).
  std::vector<double> controller_state() const;
  /// All signals at the current time.
  Sample sample() const;
  Forces forces() const { return sample().forces; }
  /// The number of integrated values: kSize plus the controller's internal states.
  int size() const noexcept { return static_cast<int>(y_.size()); }
  /// The integrated vector (x, y, psi, u_r, v_r, r, z1, beta, xc) at time() (size() values).
  const double* integrated() const noexcept { return y_.data(); }
  /// All signals at time t [s] for the integrated vector y (size() values, the layout of
  /// integrated()), from the stepper's models alone: sample() is sample_at(time(),
  /// integrated()), so a point stored during a run gives the same numbers later (the
  /// derived signals of a stored run). Evaluates the path, the controller, a disturbance
  /// function and the current at t.
  Sample sample_at(double t, const double* y) const;

  /// The part of a Sample a metrics accumulator reads (MetricsInput): the over-ground state,
  /// the reference point, the forces and the wrapped heading error psi_e.
  struct Core {
    State state = State::Zero();
    ReferencePoint reference{};
    Forces forces{};
    double psi_e = 0;
  };
  /// The same numbers as sample_at(t, y) gives for these fields, without the other errors,
  /// the disturbance, the controller states and the current of the sample.
  Core core_at(double t, const double* y) const;

  /// The disturbance from now on, replacing the whole previous one (both parts);
  /// reinitializes unless both are held and equal (Disturbance::same_held).
  void set_disturbance(const Disturbance& d);
  /// set_disturbance(Disturbance(d)): a held body-frame disturbance alone.
  void set_disturbance(const Vector3& d);
  /// set_disturbance(Disturbance(fn)): a time-varying body-frame disturbance alone.
  void set_disturbance(DisturbanceFunction fn);
  /// set_disturbance(Disturbance(f)): a constant inertial-frame force alone.
  void set_disturbance(const InertialForce& f);
  const Disturbance& disturbance() const noexcept { return disturbance_; }

  /// A snapshot holds the held body-frame part of the disturbance (zero when it is a
  /// function), not the inertial part.
  Snapshot save() const;
  /// Continue from a snapshot (reinitializes the solver). The disturbance's held
  /// body-frame part becomes the snapshot's; a body function and the inertial part are
  /// kept.
  /// Its y is the integrated vector: with a current, (u_r, v_r) relative to the plant's
  /// water, not the over-ground (u, v) of state().
  /// Throws InvalidArgument for a snapshot of the other reference formulation, or whose
  /// values are not finite or out of range (|gamma| < pi/2, u_R > 0), whose controller
  /// states are not state_size() finite values, or t beyond the stop time.
  void restore(const Snapshot& s);
  SolverStats stats() const;

  const Vehicle& plant() const noexcept { return plant_; }
  const ReferenceModel& reference_model() const noexcept { return reference_; }
  const ControllerPtr& controller() const noexcept { return controller_; }

 private:
  void rhs(double t, const double* y, double* ydot) const;

  Vehicle plant_;
  ControllerPtr controller_;
  ReferenceModel reference_;
  Disturbance disturbance_;
  CurrentPtr current_;
  std::unique_ptr<Integrator> integrator_;
  double t_ = 0;
  double stop_time_ = Integrator::kNoStopTime;
  Eigen::VectorXd y_;  ///< (x, y, psi, u_r, v_r, r, z1, beta, xc)
  /// The path's end time [s] (an open WaypointPath's; else no end): fixed with the path.
  double path_end_ = Integrator::kNoStopTime;
  Eigen::VectorXd next_;  ///< advance_to's scratch vector (sized like y_)
};

/// Batch simulation on the grid t0, t0 + dt, ..., t_end (time_grid()).
SimulationResult simulate(const VehicleParams& plant, PathPtr path, ControllerPtr controller,
                          double t_end, double dt,
                          const InitialCondition& initial = InitialCondition::on_reference(),
                          const SimulationSetup& setup = {}, const Disturbance& disturbance = {});

/// Receives the samples of a streaming simulate(), in time order.
using SampleSink = std::function<void(const Sample&)>;

/// Sees the stepper of a run at each output point (its time() the grid time).
using StepperSink = std::function<void(const ClosedLoopStepper&)>;

/// The run every simulate() form is made of: a ClosedLoopStepper with its stop time at
/// t_end advanced over the grid time_grid(setup.t0, t_end, dt), `sink` called at every grid
/// point. Returns the stepper after the run: it keeps the models, so sample_at() of the
/// integrated vectors a sink stored gives every signal of the run afterwards (the derived
/// signals of a stored result computed when first asked for). Throws what simulate() throws.
std::unique_ptr<ClosedLoopStepper> simulate_grid(
    const StepperSink& sink, const VehicleParams& plant, PathPtr path, ControllerPtr controller,
    double t_end, double dt, const InitialCondition& initial = InitialCondition::on_reference(),
    const SimulationSetup& setup = {}, const Disturbance& disturbance = {});

/// The same simulation without storing it: each grid sample is handed to `sink` as soon
/// as it is computed (e.g. written straight into the caller's arrays, one per signal).
/// Returns the solver statistics. An exception thrown by the sink ends the run.
SolverStats simulate(const SampleSink& sink, const VehicleParams& plant, PathPtr path,
                     ControllerPtr controller, double t_end, double dt,
                     const InitialCondition& initial = InitialCondition::on_reference(),
                     const SimulationSetup& setup = {}, const Disturbance& disturbance = {});

/// (F_u [N], F_r [N m]) as a function of time (PlantStepper's time-varying inputs).
using ForceFunction = std::function<Forces(double t)>;

/// The vehicle alone with held or time-varying inputs (AUVPlant, simulate_open_loop).
class PlantStepper {
 public:
  struct Snapshot {
    double t = 0;
    State state = State::Zero();  ///< the relative state (x, y, psi, u_r, v_r, r)
    Forces forces{};
    Vector3 disturbance = Vector3::Zero();  ///< the held body-frame part
    Vector2 current = Vector2::Zero();      ///< the held current (V_cx, V_cy) [m/s]
    InertialForce inertial{};               ///< the inertial part ((0, 0): none)
  };

  /// initial_state over ground (x, y, psi, u, v, r), in still water until a current is set.
  /// t0, like every time given to advance_to() and a restored snapshot's, must be finite
  /// with |t| < detail::kMaxTime (2^33 s), else InvalidArgument.
  PlantStepper(const VehicleParams& params, const State& initial_state, double t0 = 0.0,
               const SolverOptions& options = {});
  ~PlantStepper();
  PlantStepper(const PlantStepper&) = delete;
  PlantStepper& operator=(const PlantStepper&) = delete;

  /// Hold (F_u, F_r) and the body-frame disturbance alone from now on; reinitializes only
  /// on a change.
  void set_inputs(const Forces& f, const Vector3& disturbance = Vector3::Zero());
  /// Hold (F_u, F_r) with the disturbance `d` (any kind, replacing the previous one);
  /// reinitializes unless the forces are equal and both disturbances held and equal.
  void set_inputs(const Forces& f, const Disturbance& d);
  /// The disturbance from now on (replacing the previous one; the force inputs are kept);
  /// reinitializes unless both are held and equal.
  void set_disturbance(const Disturbance& d);
  const Disturbance& disturbance() const noexcept { return disturbance_; }
  /// Inputs as functions of time from now on (reinitializes): the forces, and the
  /// disturbance's body part unless it is null (then the disturbance is unchanged; its
  /// inertial part is kept either way). set_inputs() holds values again.
  void set_input_functions(ForceFunction forces, DisturbanceFunction disturbance = nullptr);
  /// Hold the current V_c = (V_cx, V_cy) [m/s] from now on (the FMU's inputs; V_c' = 0 over
  /// the step). The integrated relative velocities are continuous, so the over-ground ones
  /// jump by the change of (u_c, v_c). Reinitializes only on a change.
  void set_current(const Vector2& V_c);
  /// A current model from now on (null: the held value again). Reinitializes.
  void set_current(CurrentPtr current);
  /// Integrate to t >= time(); CVODE is stopped exactly at t when `stop_exactly` (where the
  /// inputs have a kink), else it steps past t and interpolates.
  void advance_to(double t, bool stop_exactly = false);
  double time() const noexcept { return t_; }
  /// The over-ground state (x, y, psi, u, v, r).
  State state() const;
  /// The integrated relative state (x, y, psi, u_r, v_r, r).
  const State& relative_state() const noexcept { return state_; }
  /// (V_cx, V_cy) [m/s] at the current time.
  Vector2 current() const;
  /// Replace the over-ground state at the current time (reinitializes).
  void set_state(const State& s);
  /// d/dt of the integrated relative state at the current time with the current inputs
  /// (Vehicle::derivatives_in_current; the model-exchange FMU's continuous states).
  State derivatives() const;
  /// A snapshot holds the held inputs (forces, the held body-frame disturbance, the
  /// inertial force, the current); input functions are kept across restore().
  Snapshot save() const;
  void restore(const Snapshot& s);
  SolverStats stats() const;
  const Vehicle& vehicle() const noexcept { return vehicle_; }

 private:
  Forces forces_at(double t) const;
  Vector2 current_at(double t) const;
  State relative_derivatives(double t, const State& s_r) const;

  Vehicle vehicle_;
  std::unique_ptr<Integrator> integrator_;
  double t_ = 0;
  State state_ = State::Zero();
  Forces forces_{};
  Disturbance disturbance_;
  ForceFunction force_function_;
  Vector2 held_current_ = Vector2::Zero();
  CurrentPtr current_;
  bool dirty_ = true;
};

/// Reference + controller, fed with a measured (over-ground) state (AUVTracker). The
/// reference state is integrated internally; outputs depend directly on the measured
/// state. It uses setup.known_current (the plant's current is not its business).
/// A controller with internal states has them integrated with the reference, driven by
/// the measured state held from set_measured_state() (the first call initializes them);
/// advance_to() and respond() need that call first.
class TrackerStepper {
 public:
  struct Snapshot {
    double t = 0;
    ReferenceState z = ReferenceState::Zero();
    std::vector<double> controller;  ///< the controller's internal states
    std::optional<State> measured;   ///< the held measured state (empty: none yet)
    /// The controller's state names (empty: unknown); restore() rejects other ones.
    std::vector<std::string> controller_names;
  };

  TrackerStepper(PathPtr path, ControllerPtr controller, const SimulationSetup& setup = {});
  ~TrackerStepper();
  TrackerStepper(const TrackerStepper&) = delete;
  TrackerStepper& operator=(const TrackerStepper&) = delete;

  /// Integrate the reference to t >= time() (no later than the stop time).
  void advance_to(double t);
  /// Never integrate (nor evaluate the path) beyond t_stop [s]; advance_to() past it is an
  /// error. The AUVTracker FMU sets it to the experiment's stop time.
  void set_stop_time(double t_stop);
  double time() const noexcept { return t_; }
  ReferencePoint reference() const;
  /// Controller output, reference and errors for the measured (over-ground) state at the
  /// current time. The sample's current is the known one (zero when none is known) and its
  /// relative velocity (u_r, v_r) is relative to that current.
  Sample respond(const State& measured) const;
  /// Hold the measured (over-ground) state that drives the controller's internal states
  /// from now on (reinitializes the solver when the controller has states and the value
  /// changed; nothing else for a stateless controller).
  void set_measured_state(const State& measured);
  /// The controller's internal states.
  std::vector<double> controller_state() const;
  Snapshot save() const;
  void restore(const Snapshot& s);
  SolverStats stats() const;

 private:
  void require_measured(const char* call) const;

  ControllerPtr controller_;
  ReferenceModel reference_;
  std::unique_ptr<Integrator> integrator_;
  double t_ = 0;
  double stop_time_ = Integrator::kNoStopTime;
  Eigen::VectorXd z_;  ///< (z1, beta, xc)
  std::optional<State> measured_;
};

}  // namespace auvtrack
