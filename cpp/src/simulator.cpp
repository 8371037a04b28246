#include <auvtrack/errors.hpp>
#include <auvtrack/simulator.hpp>

#include <cmath>

namespace auvtrack {

// ---------------------------------------------------------------- InitialCondition

InitialCondition InitialCondition::on_reference() { return InitialCondition{}; }

InitialCondition InitialCondition::from_pose_error(const Vector3& pose_error, Velocity velocity,
                                                   const Vector3& given) {
  InitialCondition ic;
  ic.kind = Kind::PoseError;
  ic.values.head<3>() = pose_error;
  ic.velocity = velocity;
  ic.given_velocity = given;
  ic.validate();
  return ic;
}

InitialCondition InitialCondition::from_errors(const State& errors) {
  InitialCondition ic;
  ic.kind = Kind::FullError;
  ic.values = errors;
  ic.validate();
  return ic;
}

InitialCondition InitialCondition::from_state(const State& state) {
  InitialCondition ic;
  ic.kind = Kind::AbsoluteState;
  ic.values = state;
  ic.validate();
  return ic;
}

void InitialCondition::validate() const {
  switch (kind) {
    case Kind::OnReference:
      return;
    case Kind::PoseError:
      if (!values.head<3>().allFinite())
        throw InvalidArgument("initial_error", "must be finite");
      if (velocity == Velocity::Given && !given_velocity.allFinite())
        throw InvalidArgument("initial_velocity", "must be finite");
      return;
    case Kind::FullError:
      if (!values.allFinite()) throw InvalidArgument("initial_error", "must be finite");
      return;
    case Kind::AbsoluteState:
      if (!values.allFinite()) throw InvalidArgument("initial_state", "must be finite");
      return;
  }
}

State InitialCondition::resolve(const ReferencePoint& ref) const {
  validate();
  State on_ref;
  on_ref << ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r;
  switch (kind) {
    case Kind::OnReference:
      return on_ref;
    case Kind::PoseError: {
      State s = on_ref;
      s.head<3>() += values.head<3>();
      if (velocity == Velocity::Rest) s.tail<3>().setZero();
      if (velocity == Velocity::Given) s.tail<3>() = given_velocity;
      return s;
    }
    case Kind::FullError:
      return on_ref + values;
    case Kind::AbsoluteState:
      return values;
  }
  return on_ref;
}

// ---------------------------------------------------------------- Disturbance

Disturbance::Disturbance(const Vector3& constant) : constant_(constant) {
  if (!constant.allFinite()) throw InvalidArgument("disturbance", "must be finite");
}

Disturbance::Disturbance(DisturbanceFunction fn) : fn_(std::move(fn)) {
  if (!fn_) throw InvalidArgument("disturbance", "must be callable");
}

Vector3 Disturbance::at(double t) const {
  if (!fn_) return constant_;
  const Vector3 d = fn_(t);
  if (!d.allFinite())
    throw InvalidArgument("disturbance", "returned non-finite values at t = " + detail::exact(t));
  return d;
}

// ---------------------------------------------------------------- ClosedLoopStepper

namespace {
ControllerPtr require_controller(ControllerPtr c) {
  if (!c) throw InvalidArgument("controller", "must not be null");
  return c;
}
}  // namespace

ClosedLoopStepper::ClosedLoopStepper(const VehicleParams& plant, PathPtr path,
                                     ControllerPtr controller, const InitialCondition& initial,
                                     const SimulationSetup& setup, const Disturbance& disturbance)
    : plant_(plant),
      controller_(require_controller(std::move(controller))),
      reference_(controller_->params(), std::move(path), setup.formulation),
      disturbance_(disturbance) {
  setup.solver.validate();
  const ReferenceState z0 = reference_.initial_state(setup.t0, setup.reference_start);
  const ReferencePoint ref0 = reference_.evaluate(setup.t0, z0);
  y_.head<6>() = initial.resolve(ref0);
  y_.tail<2>() = z0;
  t_ = setup.t0;
  integrator_ = std::make_unique<Integrator>(
      kSize, [this](double t, const double* y, double* ydot) { rhs(t, y, ydot); }, setup.solver);
  integrator_->reset(t_, y_.data());
}

ClosedLoopStepper::~ClosedLoopStepper() = default;

void ClosedLoopStepper::rhs(double t, const double* y, double* ydot) const {
  const Eigen::Map<const Vector> Y(y);
  const State s = Y.head<6>();
  ReferenceState z_dot;
  const ReferencePoint ref = reference_.evaluate(t, Y.tail<2>(), &z_dot);
  const Forces f = controller_->forces(s, ref);
  Eigen::Map<Vector> D(ydot);
  D.head<6>() = plant_.derivatives(s, f, disturbance_.at(t));
  D.tail<2>() = z_dot;
}

Sample ClosedLoopStepper::sample_at(double t, const Vector& y) const {
  Sample out;
  out.t = t;
  out.state = y.head<6>();
  out.reference = reference_.evaluate(t, y.tail<2>());
  out.forces = controller_->forces(out.state, out.reference);
  out.errors = tracking_errors(out.state, out.reference);
  out.disturbance = disturbance_.at(t);
  return out;
}

Sample ClosedLoopStepper::sample() const { return sample_at(t_, y_); }

namespace {
/// Integrates the reference alone from (t0, z0) to t1; throws InfeasibleReference if it
/// becomes infeasible on the way (any other failure of this check is ignored).
void throw_if_reference_infeasible(const ReferenceModel& ref, double t0,
                                   const ReferenceState& z0, double t1,
                                   const SolverOptions& options) {
  if (!(t1 > t0)) return;
  Integrator integ(
      2,
      [&ref](double t, const double* y, double* ydot) {
        Eigen::Map<ReferenceState> out(ydot);
        out = ref.derivatives(t, Eigen::Map<const ReferenceState>(y));
      },
      options);
  integ.reset(t0, z0.data());
  ReferenceState z;
  try {
    integ.advance(t1, z.data());
  } catch (const SolverError&) {
    return;
  }
  ref.evaluate(t1, z);
}
}  // namespace

void ClosedLoopStepper::set_stop_time(double t_stop) {
  detail::require_finite("stop_time", t_stop);
  if (t_stop < t_)
    throw InvalidArgument("stop_time", "must be >= the current time " + detail::exact(t_));
  stop_time_ = t_stop;
}

void ClosedLoopStepper::advance_to(double t) {
  if (t > stop_time_)
    throw InvalidArgument("t", "must be <= the stop time " + detail::exact(stop_time_) +
                                   " (got " + detail::exact(t) + ")");
  Vector y;  // committed to y_ and t_ only once accepted and checked
  try {
    integrator_->advance(t, y.data(), stop_time_);
  } catch (const SolverError& e) {
    // Approaching an infeasible reference (u_R -> 0: r_R, r_R' and the forces grow without
    // bound) the closed loop can stall before its reference state reaches the infeasible
    // set. If the reference alone becomes infeasible by the time CVODE gave up, that is the
    // error to report (InfeasibleReference with its time), not the solver's.
    throw_if_reference_infeasible(reference_, t_, y_.tail<2>(), e.time(),
                                  integrator_->options());
    throw;
  }
  reference_.check_solution(t, y.tail<2>());
  y_ = y;
  t_ = t;
}

void ClosedLoopStepper::set_disturbance(const Vector3& d) {
  if (!disturbance_.is_function() && d == disturbance_.constant()) return;
  disturbance_ = Disturbance(d);
  integrator_->reset(t_, y_.data());
}

void ClosedLoopStepper::set_disturbance(DisturbanceFunction fn) {
  disturbance_ = Disturbance(std::move(fn));
  integrator_->reset(t_, y_.data());
}

ClosedLoopStepper::Snapshot ClosedLoopStepper::save() const {
  return Snapshot{t_, y_, disturbance_.constant()};
}

void ClosedLoopStepper::restore(const Snapshot& s) {
  detail::require_finite("snapshot.t", s.t);
  if (!s.y.allFinite()) throw InvalidArgument("snapshot", "state must be finite");
  if (!disturbance_.is_function()) disturbance_ = Disturbance(s.disturbance);
  t_ = s.t;
  y_ = s.y;
  integrator_->reset(t_, y_.data());
}

SolverStats ClosedLoopStepper::stats() const { return integrator_->stats(); }

SolverStats simulate(const SampleSink& sink, const VehicleParams& plant, PathPtr path,
                     ControllerPtr controller, double t_end, double dt,
                     const InitialCondition& initial, const SimulationSetup& setup,
                     const Disturbance& disturbance) {
  if (!sink) throw InvalidArgument("sink", "must be callable");
  const std::vector<double> grid = time_grid(setup.t0, t_end, dt);
  ClosedLoopStepper stepper(plant, std::move(path), std::move(controller), initial, setup,
                            disturbance);
  stepper.set_stop_time(grid.back());  // the path need not be defined beyond t_end
  for (double t : grid) {
    stepper.advance_to(t);
    sink(stepper.sample());
  }
  return stepper.stats();
}

SimulationResult simulate(const VehicleParams& plant, PathPtr path, ControllerPtr controller,
                          double t_end, double dt, const InitialCondition& initial,
                          const SimulationSetup& setup, const Disturbance& disturbance) {
  SimulationResult result;
  result.samples.reserve(time_grid(setup.t0, t_end, dt).size());
  result.stats = simulate([&result](const Sample& s) { result.samples.push_back(s); }, plant,
                          std::move(path), std::move(controller), t_end, dt, initial, setup,
                          disturbance);
  return result;
}

// ---------------------------------------------------------------- PlantStepper

PlantStepper::PlantStepper(const VehicleParams& params, const State& initial_state, double t0,
                           const SolverOptions& options)
    : vehicle_(params), t_(t0), state_(initial_state) {
  detail::require_finite("t0", t0);
  if (!initial_state.allFinite()) throw InvalidArgument("initial_state", "must be finite");
  integrator_ = std::make_unique<Integrator>(
      6,
      [this](double, const double* y, double* ydot) {
        Eigen::Map<State> out(ydot);
        out = vehicle_.derivatives(Eigen::Map<const State>(y), forces_, disturbance_);
      },
      options);
  integrator_->reset(t_, state_.data());
  dirty_ = false;
}

PlantStepper::~PlantStepper() = default;

void PlantStepper::set_inputs(const Forces& f, const Vector3& d) {
  detail::require_finite("F_u", f.F_u);
  detail::require_finite("F_r", f.F_r);
  if (!d.allFinite()) throw InvalidArgument("disturbance", "must be finite");
  if (f.F_u == forces_.F_u && f.F_r == forces_.F_r && d == disturbance_) return;
  forces_ = f;
  disturbance_ = d;
  dirty_ = true;
}

void PlantStepper::advance_to(double t, bool stop_exactly) {
  if (dirty_) {
    integrator_->reset(t_, state_.data());
    dirty_ = false;
  }
  integrator_->advance(t, state_.data(), stop_exactly);
  t_ = t;
}

void PlantStepper::set_state(const State& s) {
  if (!s.allFinite()) throw InvalidArgument("state", "must be finite");
  state_ = s;
  dirty_ = true;
}

State PlantStepper::derivatives() const { return vehicle_.derivatives(state_, forces_, disturbance_); }

PlantStepper::Snapshot PlantStepper::save() const { return Snapshot{t_, state_, forces_, disturbance_}; }

void PlantStepper::restore(const Snapshot& s) {
  detail::require_finite("snapshot.t", s.t);
  if (!s.state.allFinite()) throw InvalidArgument("snapshot", "state must be finite");
  t_ = s.t;
  state_ = s.state;
  forces_ = s.forces;
  disturbance_ = s.disturbance;
  integrator_->reset(t_, state_.data());
  dirty_ = false;
}

SolverStats PlantStepper::stats() const { return integrator_->stats(); }

// ---------------------------------------------------------------- TrackerStepper

TrackerStepper::TrackerStepper(PathPtr path, ControllerPtr controller, const SimulationSetup& setup)
    : controller_(require_controller(std::move(controller))),
      reference_(controller_->params(), std::move(path), setup.formulation) {
  setup.solver.validate();
  t_ = setup.t0;
  z_ = reference_.initial_state(setup.t0, setup.reference_start);
  integrator_ = std::make_unique<Integrator>(
      2,
      [this](double t, const double* y, double* ydot) {
        Eigen::Map<ReferenceState> out(ydot);
        out = reference_.derivatives(t, Eigen::Map<const ReferenceState>(y));
      },
      setup.solver);
  integrator_->reset(t_, z_.data());
}

TrackerStepper::~TrackerStepper() = default;

void TrackerStepper::advance_to(double t) {
  ReferenceState z;  // committed only once accepted and checked
  integrator_->advance(t, z.data());
  reference_.check_solution(t, z);
  z_ = z;
  t_ = t;
}

ReferencePoint TrackerStepper::reference() const { return reference_.evaluate(t_, z_); }

Sample TrackerStepper::respond(const State& measured) const {
  if (!measured.allFinite()) throw InvalidArgument("measured state", "must be finite");
  Sample out;
  out.t = t_;
  out.state = measured;
  out.reference = reference();
  out.forces = controller_->forces(measured, out.reference);
  out.errors = tracking_errors(measured, out.reference);
  return out;
}

TrackerStepper::Snapshot TrackerStepper::save() const { return Snapshot{t_, z_}; }

void TrackerStepper::restore(const Snapshot& s) {
  detail::require_finite("snapshot.t", s.t);
  if (!s.z.allFinite()) throw InvalidArgument("snapshot", "state must be finite");
  t_ = s.t;
  z_ = s.z;
  integrator_->reset(t_, z_.data());
}

SolverStats TrackerStepper::stats() const { return integrator_->stats(); }

}  // namespace auvtrack
