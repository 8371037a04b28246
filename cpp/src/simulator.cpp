#include <auvtrack/errors.hpp>
#include <auvtrack/simulator.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace auvtrack {

// ---------------------------------------------------------------- time grid

namespace {
std::string number(double x) { return detail::format_number(x); }
}  // namespace

namespace {
/// The validated grid: the number of whole steps n (points t0 + i dt, i = 0..n) and
/// whether t_end is appended after them. The one checked conversion of every grid.
struct GridShape {
  std::size_t steps;
  bool append_end;
};

GridShape grid_shape(double t0, double t_end, double dt) {
  detail::require_time("t0", t0);
  detail::require_time("t_end", t_end);
  detail::require_positive("dt", dt);
  if (!(t_end > t0))
    throw InvalidArgument("t_end", "must be > t0 = " + number(t0) + " (got " + number(t_end) + ")");
  if (dt > t_end - t0)
    throw InvalidArgument(
        "dt", "must be <= t_end - t0 = " + number(t_end - t0) + " (got " + number(dt) + ")");
  const double span = t_end - t0;
  const double steps = std::floor(span / dt * (1.0 + 1e-12));  // >= 1, finite
  if (!(steps + 2.0 <= static_cast<double>(kMaxGridPoints)))
    throw InvalidArgument(
        "t_end, dt", "the grid t0, t0 + dt, ..., t_end would have about " + number(steps + 1.0) +
                         " points (t_end - t0 = " + number(span) + " s, dt = " + number(dt) +
                         " s); at most " + std::to_string(kMaxGridPoints) +
                         " are allowed: use a larger dt");
  const auto n = static_cast<std::size_t>(steps);
  const double last = t0 + static_cast<double>(n) * dt;
  return GridShape{n, !(std::abs(last - t_end) <= 1e-9 * dt)};
}
}  // namespace

std::size_t time_grid_size(double t0, double t_end, double dt) {
  const GridShape g = grid_shape(t0, t_end, dt);
  return g.steps + 1 + (g.append_end ? 1 : 0);
}

std::vector<double> time_grid(double t0, double t_end, double dt) {
  const GridShape g = grid_shape(t0, t_end, dt);
  std::vector<double> grid;
  grid.reserve(g.steps + 2);
  for (std::size_t i = 0; i <= g.steps; ++i) grid.push_back(t0 + static_cast<double>(i) * dt);
  // t_end is always the last point: replace a point within rounding of it, else append.
  if (g.append_end)
    grid.push_back(t_end);
  else
    grid.back() = t_end;
  return grid;
}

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
      if (!values.head<3>().allFinite()) throw InvalidArgument("initial_error", "must be finite");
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
  // On the reference over ground: (u_R, v_R) are relative to the known current, so the
  // over-ground body velocity adds its body components (nothing without a known current).
  State on_ref;
  on_ref << ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r;
  if (ref.V_cx != 0.0 || ref.V_cy != 0.0)
    on_ref.segment<2>(3) += body_current(ref.psi, Vector2(ref.V_cx, ref.V_cy));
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

Vector3 InertialForce::body(double psi) const {
  const double c = std::cos(psi), sn = std::sin(psi);
  return Vector3(c * X + sn * Y, -sn * X + c * Y, 0.0);
}

std::string InertialForce::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "InertialForce(X=" << X << ", Y=" << Y << ")";
  return os.str();
}

namespace {
const InertialForce& checked_inertial(const InertialForce& force) {
  detail::require_finite("disturbance.X", force.X);
  detail::require_finite("disturbance.Y", force.Y);
  return force;
}
}  // namespace

Disturbance::Disturbance(const InertialForce& force) : inertial_(checked_inertial(force)) {}

Disturbance::Disturbance(const Vector3& constant, const InertialForce& force)
    : Disturbance(constant) {
  inertial_ = checked_inertial(force);
}

Disturbance::Disturbance(DisturbanceFunction fn, const InertialForce& force)
    : Disturbance(std::move(fn)) {
  inertial_ = checked_inertial(force);
}

Disturbance Disturbance::with_inertial(const InertialForce& force) const {
  Disturbance d = *this;
  d.inertial_ = checked_inertial(force);
  return d;
}

Disturbance Disturbance::body_only() const {
  Disturbance d = *this;
  d.inertial_.reset();
  return d;
}

Disturbance Disturbance::with_constant(const Vector3& constant) const {
  Disturbance d(constant);
  d.inertial_ = inertial_;
  return d;
}

bool Disturbance::same_held(const Disturbance& o) const noexcept {
  return !fn_ && !o.fn_ && constant_ == o.constant_ && inertial_or_zero() == o.inertial_or_zero();
}

Vector3 Disturbance::at(double t, double psi) const {
  Vector3 d = constant_;
  if (fn_) {
    d = fn_(t);
    if (!d.allFinite())
      throw InvalidArgument("disturbance", "returned non-finite values at t = " + detail::exact(t));
  }
  if (inertial_) d += inertial_->body(psi);
  return d;
}

// ---------------------------------------------------------------- ClosedLoopStepper

namespace {
ControllerPtr require_controller(ControllerPtr c) {
  if (!c) throw InvalidArgument("controller", "must not be null");
  return c;
}

/// The controller's state count, checked against its names.
int controller_size(const Controller& c) {
  const int n = c.state_size();
  if (n < 0 || static_cast<std::size_t>(n) != c.state_names().size())
    throw InvalidArgument("controller", "state_size() must equal the number of state_names()");
  return n;
}

/// Checked initial controller states.
void controller_initial_state(const Controller& c, double t, const State& s,
                              const ReferencePoint& ref, double* xc) {
  const int n = c.state_size();
  if (n == 0) return;
  c.initial_state(t, s, ref, xc);
  detail::require_finite("controller initial_state", xc, static_cast<std::size_t>(n));
}

std::vector<double> as_vector(const Eigen::VectorXd& y, int offset) {
  return std::vector<double>(y.data() + offset, y.data() + y.size());
}

/// Checked controller states of a snapshot.
void require_controller_states(const std::vector<double>& xc, int n, const char* name) {
  if (xc.size() != static_cast<std::size_t>(n))
    throw InvalidArgument(name, "must hold the controller's " + std::to_string(n) +
                                    " internal states (got " + std::to_string(xc.size()) + ")");
  detail::require_finite(name, xc.data(), xc.size());
}

std::string joined(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t i = 0; i < names.size(); ++i) out += (i ? ", " : "") + names[i];
  return out + "]";
}

/// A snapshot's controller state names (empty: unknown) must be the controller's.
void require_same_controller(const std::vector<std::string>& saved, const Controller& c) {
  if (saved.empty()) return;
  const std::vector<std::string> mine = c.state_names();
  if (saved != mine)
    throw InvalidArgument("snapshot", "was saved by a stepper whose controller has the states " +
                                          joined(saved) + "; this stepper's controller has " +
                                          joined(mine) + " (another controller or mode)");
}
}  // namespace

namespace {
double path_end_time(const PathPtr& path);
}  // namespace

ClosedLoopStepper::ClosedLoopStepper(const VehicleParams& plant, PathPtr path,
                                     ControllerPtr controller, const InitialCondition& initial,
                                     const SimulationSetup& setup, const Disturbance& disturbance)
    : plant_(plant),
      controller_(require_controller(std::move(controller))),
      reference_(controller_->params(), std::move(path), setup.formulation, setup.known_current),
      disturbance_(disturbance),
      current_(setup.current) {
  setup.solver.validate();
  const int n_c = controller_size(*controller_);
  const ReferenceState z0 = reference_.initial_state(setup.t0, setup.reference_start);
  const ReferencePoint ref0 = reference_.evaluate(setup.t0, z0);
  // The initial condition is over ground; the integrated state is relative to the plant's
  // water at t0.
  const State s0 = initial.resolve(ref0);
  y_ = Eigen::VectorXd::Zero(kSize + n_c);
  y_.head<6>() = current_ ? auvtrack::relative_state(s0, current_->velocity(setup.t0)) : s0;
  y_.segment<2>(6) = z0;
  controller_initial_state(*controller_, setup.t0, s0, ref0, y_.data() + kSize);
  t_ = setup.t0;
  integrator_ = std::make_unique<Integrator>(
      kSize + n_c, [this](double t, const double* y, double* ydot) { rhs(t, y, ydot); },
      setup.solver);
  integrator_->reset(t_, y_.data());
  path_end_ = path_end_time(reference_.path());
  next_ = y_;
}

ClosedLoopStepper::~ClosedLoopStepper() = default;

void ClosedLoopStepper::rhs(double t, const double* y, double* ydot) const {
  const Eigen::Map<const Vector> Y(y);
  const double* xc = y + kSize;  // the controller's states (none when stateless)
  ReferenceState z_dot;
  const ReferencePoint ref = reference_.evaluate(t, Y.tail<2>(), &z_dot);
  Eigen::Map<Vector> D(ydot);
  if (!current_) {
    // Still water: the integrated state is over ground (the old path, bit for bit).
    const State s = Y.head<6>();
    const Forces f = controller_->forces(t, s, ref, xc);
    D.head<6>() = plant_.derivatives(s, f, disturbance_.at(t, s[2]));
    controller_->state_derivatives(t, s, ref, xc, ydot + kSize);
  } else {
    // The controller measures over ground; the plant integrates relative to the water.
    const State s_r = Y.head<6>();
    const Vector2 V_c = current_->velocity(t);
    const State s = over_ground_state(s_r, V_c);
    const Forces f = controller_->forces(t, s, ref, xc);
    D.head<6>() = plant_.derivatives_in_current(s_r, f, disturbance_.at(t, s_r[2]), V_c);
    controller_->state_derivatives(t, s, ref, xc, ydot + kSize);
  }
  D.tail<2>() = z_dot;
}

ClosedLoopStepper::Core ClosedLoopStepper::core_at(double t, const double* y) const {
  const Eigen::Map<const State> s_i(y);  // the integrated (x, y, psi, u_r, v_r, r)
  Core out;
  out.state = current_ ? over_ground_state(s_i, current_->velocity(t)) : State(s_i);
  out.reference = reference_.evaluate(t, Eigen::Map<const ReferenceState>(y + 6));
  out.forces = controller_->forces(t, out.state, out.reference, y + kSize);
  // tracking_errors()[2] without the other five errors: the same wrap of the same
  // difference (tracking_errors() kept for the error it raises on a non-finite state).
  out.psi_e = out.state.allFinite() && std::isfinite(out.reference.psi)
                  ? wrap_angle(out.state[2] - out.reference.psi)
                  : tracking_errors(out.state, out.reference)[2];
  return out;
}

Sample ClosedLoopStepper::sample_at(double t, const double* y) const {
  const Eigen::Map<const State> s_i(y);  // the integrated (x, y, psi, u_r, v_r, r)
  Sample out;
  out.t = t;
  out.relative_velocity = s_i.segment<2>(3);
  if (current_) out.current = current_->velocity(t);
  out.state = current_ ? over_ground_state(s_i, out.current) : State(s_i);
  out.reference = reference_.evaluate(t, Eigen::Map<const ReferenceState>(y + 6));
  out.controller_state.assign(y + kSize, y + y_.size());
  out.forces = controller_->forces(t, out.state, out.reference, y + kSize);
  out.errors = tracking_errors(out.state, out.reference);
  out.disturbance = disturbance_.at(t, out.state[2]);
  return out;
}

std::vector<double> ClosedLoopStepper::controller_state() const { return as_vector(y_, kSize); }

Sample ClosedLoopStepper::sample() const { return sample_at(t_, y_.data()); }

State ClosedLoopStepper::state() const {
  if (!current_) return y_.head<6>();
  return over_ground_state(y_.head<6>(), current_->velocity(t_));
}

namespace {
/// Integrates the reference alone from (t0, z0) to t1; throws InfeasibleReference if it
/// becomes infeasible on the way (any other failure of this check is ignored).
void throw_if_reference_infeasible(const ReferenceModel& ref, double t0, const ReferenceState& z0,
                                   double t1, const SolverOptions& options) {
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

/// The stop time t_stop [s] of a stepper at time `now`, validated.
double checked_stop_time(double t_stop, double now) {
  detail::require_finite("stop_time", t_stop);
  if (t_stop < now)
    throw InvalidArgument("stop_time", "must be >= the current time " + detail::exact(now));
  return t_stop;
}

/// The last time [s] at which `path` is defined: duration() of an open WaypointPath (it has
/// no point beyond its last waypoint; WaypointPath::evaluate accepts 1e-12 relative more
/// for rounding), else no limit. Every stepper integrates no further, whatever its stop
/// time: CVODE steps ahead of the requested output time.
double path_end_time(const PathPtr& path) {
  if (const auto* w = dynamic_cast<const WaypointPath*>(path.get()); w && !w->closed())
    return w->duration() + 1e-12 * w->duration();
  return Integrator::kNoStopTime;
}

/// InvalidArgument(name) when t [s] is past `end`, path_end_time(path) of an open
/// WaypointPath.
void require_before_end(const char* name, double t, double end, const PathPtr& path) {
  if (t > end)
    throw InvalidArgument(
        name, "must be <= " + detail::exact(dynamic_cast<const WaypointPath&>(*path).duration()) +
                  " s, the duration of the open WaypointPath (it ends at its last waypoint; got " +
                  detail::exact(t) + ")");
}

/// InvalidArgument(name) when t [s] is past the end of an open WaypointPath.
void require_within_path(const char* name, double t, const PathPtr& path) {
  require_before_end(name, t, path_end_time(path), path);
}

/// The reference part of a stepper's state: the ReferenceState at `offset` of y.
struct ReferencePart {
  const ReferenceModel* model = nullptr;  ///< null: no reference (PlantStepper)
  int offset = 0;
};

/// The one step of every stepper: integrate from the committed (time, y) to t, never
/// evaluating the right-hand side past stop_time, and commit t and the new state only
/// once CVODE has accepted it and the reference part (if any) has passed
/// ReferenceModel::check_solution. A SolverError raised while the reference alone
/// becomes infeasible is reported as that InfeasibleReference, with its time: approaching
/// an infeasible reference (u_R -> 0: r_R, r_R' and the forces grow without bound) the
/// integration can stall before the reference state reaches the infeasible set. On any
/// exception time and state stay as they were.
/// `scratch`, when given, holds the new state before the commit (no vector allocated per
/// call); it must be sized like y.
template <class V>
void advance_and_commit(Integrator& integrator, double t, double stop_time, double& time, V& y,
                        const ReferencePart& reference, V* scratch = nullptr) {
  if (t > stop_time)
    throw InvalidArgument("t", "must be <= the stop time " + detail::exact(stop_time) + " (got " +
                                   detail::exact(t) + ")");
  V local;
  if (!scratch) local = y;  // sized like y
  V& next = scratch ? *scratch : local;
  try {
    integrator.advance(t, next.data(), stop_time);
  } catch (const SolverError& e) {
    if (reference.model)
      throw_if_reference_infeasible(*reference.model, time, y.template segment<2>(reference.offset),
                                    e.time(), integrator.options());
    throw;
  }
  if (reference.model)
    reference.model->check_solution(t, next.template segment<2>(reference.offset));
  y = next;
  time = t;
}
}  // namespace

void ClosedLoopStepper::set_stop_time(double t_stop) { stop_time_ = checked_stop_time(t_stop, t_); }

void ClosedLoopStepper::advance_to(double t) {
  require_before_end("t", t, path_end_, reference_.path());
  advance_and_commit(*integrator_, t, std::min(stop_time_, path_end_), t_, y_,
                     ReferencePart{&reference_, 6}, &next_);
}

void ClosedLoopStepper::set_disturbance(const Disturbance& d) {
  if (d.same_held(disturbance_)) return;
  disturbance_ = d;
  integrator_->reset(t_, y_.data());
}

void ClosedLoopStepper::set_disturbance(const Vector3& d) { set_disturbance(Disturbance(d)); }

void ClosedLoopStepper::set_disturbance(DisturbanceFunction fn) {
  set_disturbance(Disturbance(std::move(fn)));
}

void ClosedLoopStepper::set_disturbance(const InertialForce& f) { set_disturbance(Disturbance(f)); }

ClosedLoopStepper::Snapshot ClosedLoopStepper::save() const {
  return Snapshot{t_,
                  y_.head<kSize>(),
                  disturbance_.constant(),
                  reference_.formulation(),
                  controller_state(),
                  controller_->state_names()};
}

void ClosedLoopStepper::restore(const Snapshot& s) {
  detail::require_time("snapshot.t", s.t);
  detail::require_finite("snapshot.y", s.y.data(), kSize);
  detail::require_finite("snapshot.disturbance", s.disturbance.data(), 3);
  const int n_c = static_cast<int>(y_.size()) - kSize;
  require_controller_states(s.controller, n_c, "snapshot.controller");
  require_same_controller(s.controller_names, *controller_);
  if (n_c > 0) controller_->check_state(s.controller.data(), "snapshot.controller");
  const Formulation mine = reference_.formulation();
  if (s.formulation && *s.formulation != mine)
    throw InvalidArgument("snapshot", "was saved by a stepper with the \"" +
                                          to_string(*s.formulation) +
                                          "\" reference formulation; this stepper uses \"" +
                                          to_string(mine) + "\" (its z1 is another quantity)");
  if (mine == Formulation::Sideslip && !(std::abs(s.y[6]) < 0.5 * 3.14159265358979323846))
    throw InvalidArgument("snapshot.y",
                          "z1 = gamma must satisfy |gamma| < pi/2 (got " + number(s.y[6]) + ")");
  if (mine == Formulation::Paper && !(s.y[6] > 0.0))
    throw InvalidArgument("snapshot.y", "z1 = u_R must be > 0 (got " + number(s.y[6]) + ")");
  if (s.t > stop_time_)
    throw InvalidArgument("snapshot.t", "must be <= the stop time " + number(stop_time_) +
                                            " (got " + number(s.t) + ")");
  if (!disturbance_.is_function()) disturbance_ = disturbance_.with_constant(s.disturbance);
  t_ = s.t;
  y_.head<kSize>() = s.y;
  std::copy(s.controller.begin(), s.controller.end(), y_.data() + kSize);
  integrator_->reset(t_, y_.data());
}

SolverStats ClosedLoopStepper::stats() const { return integrator_->stats(); }

std::unique_ptr<ClosedLoopStepper> simulate_grid(const StepperSink& sink,
                                                 const VehicleParams& plant, PathPtr path,
                                                 ControllerPtr controller, double t_end, double dt,
                                                 const InitialCondition& initial,
                                                 const SimulationSetup& setup,
                                                 const Disturbance& disturbance) {
  if (!sink) throw InvalidArgument("sink", "must be callable");
  const std::vector<double> grid = time_grid(setup.t0, t_end, dt);
  require_within_path("t_end", grid.back(), path);
  auto stepper = std::make_unique<ClosedLoopStepper>(plant, std::move(path), std::move(controller),
                                                     initial, setup, disturbance);
  stepper->set_stop_time(grid.back());  // the path need not be defined beyond t_end
  for (double t : grid) {
    stepper->advance_to(t);
    sink(*stepper);
  }
  return stepper;
}

SolverStats simulate(const SampleSink& sink, const VehicleParams& plant, PathPtr path,
                     ControllerPtr controller, double t_end, double dt,
                     const InitialCondition& initial, const SimulationSetup& setup,
                     const Disturbance& disturbance) {
  if (!sink) throw InvalidArgument("sink", "must be callable");
  return simulate_grid([&sink](const ClosedLoopStepper& st) { sink(st.sample()); }, plant,
                       std::move(path), std::move(controller), t_end, dt, initial, setup,
                       disturbance)
      ->stats();
}

SimulationResult simulate(const VehicleParams& plant, PathPtr path, ControllerPtr controller,
                          double t_end, double dt, const InitialCondition& initial,
                          const SimulationSetup& setup, const Disturbance& disturbance) {
  SimulationResult result;
  result.samples.reserve(time_grid_size(setup.t0, t_end, dt));
  result.stats =
      simulate([&result](const Sample& s) { result.samples.push_back(s); }, plant, std::move(path),
               std::move(controller), t_end, dt, initial, setup, disturbance);
  return result;
}

// ---------------------------------------------------------------- PlantStepper

PlantStepper::PlantStepper(const VehicleParams& params, const State& initial_state, double t0,
                           const SolverOptions& options)
    : vehicle_(params), t_(t0), state_(initial_state) {
  detail::require_time("t0", t0);
  if (!initial_state.allFinite()) throw InvalidArgument("initial_state", "must be finite");
  integrator_ = std::make_unique<Integrator>(
      6,
      [this](double t, const double* y, double* ydot) {
        Eigen::Map<State> out(ydot);
        out = relative_derivatives(t, Eigen::Map<const State>(y));
      },
      options);
  integrator_->reset(t_, state_.data());
  dirty_ = false;
}

PlantStepper::~PlantStepper() = default;

void PlantStepper::set_inputs(const Forces& f, const Vector3& d) {
  if (!d.allFinite()) throw InvalidArgument("disturbance", "must be finite");
  set_inputs(f, Disturbance(d));
}

void PlantStepper::set_inputs(const Forces& f, const Disturbance& d) {
  detail::require_finite("F_u", f.F_u);
  detail::require_finite("F_r", f.F_r);
  if (!force_function_ && f.F_u == forces_.F_u && f.F_r == forces_.F_r && d.same_held(disturbance_))
    return;
  forces_ = f;
  disturbance_ = d;
  force_function_ = nullptr;
  dirty_ = true;
}

void PlantStepper::set_disturbance(const Disturbance& d) {
  if (d.same_held(disturbance_)) return;
  disturbance_ = d;
  dirty_ = true;
}

void PlantStepper::set_input_functions(ForceFunction forces, DisturbanceFunction disturbance) {
  if (!forces) throw InvalidArgument("forces", "must be callable");
  force_function_ = std::move(forces);
  if (disturbance) {
    Disturbance d(std::move(disturbance));
    disturbance_ = disturbance_.inertial() ? d.with_inertial(*disturbance_.inertial()) : d;
  }
  dirty_ = true;
}

Forces PlantStepper::forces_at(double t) const {
  return force_function_ ? force_function_(t) : forces_;
}

Vector2 PlantStepper::current_at(double t) const {
  return current_ ? current_->velocity(t) : held_current_;
}

State PlantStepper::relative_derivatives(double t, const State& s_r) const {
  // Still water: the model of section "vehicle model", bit for bit.
  if (!current_ && held_current_.isZero(0.0))
    return vehicle_.derivatives(s_r, forces_at(t), disturbance_.at(t, s_r[2]));
  return vehicle_.derivatives_in_current(s_r, forces_at(t), disturbance_.at(t, s_r[2]),
                                         current_at(t));
}

void PlantStepper::set_current(const Vector2& V_c) {
  detail::require_finite("current", V_c.data(), 2);
  if (!current_ && V_c == held_current_) return;
  held_current_ = V_c;
  current_ = nullptr;
  dirty_ = true;
}

void PlantStepper::set_current(CurrentPtr current) {
  current_ = std::move(current);
  dirty_ = true;
}

Vector2 PlantStepper::current() const { return current_at(t_); }

State PlantStepper::state() const { return over_ground_state(state_, current_at(t_)); }

void PlantStepper::advance_to(double t, bool stop_exactly) {
  detail::require_time("t", t);  // the closed loop's times are checked by its path
  if (dirty_) {
    integrator_->reset(t_, state_.data());
    dirty_ = false;
  }
  advance_and_commit(*integrator_, t, stop_exactly ? t : Integrator::kNoStopTime, t_, state_,
                     ReferencePart{});
}

void PlantStepper::set_state(const State& s) {
  if (!s.allFinite()) throw InvalidArgument("state", "must be finite");
  state_ = auvtrack::relative_state(s, current_at(t_));
  dirty_ = true;
}

State PlantStepper::derivatives() const { return relative_derivatives(t_, state_); }

PlantStepper::Snapshot PlantStepper::save() const {
  return Snapshot{
      t_, state_, forces_, disturbance_.constant(), held_current_, disturbance_.inertial_or_zero()};
}

void PlantStepper::restore(const Snapshot& s) {
  detail::require_time("snapshot.t", s.t);
  if (!s.state.allFinite()) throw InvalidArgument("snapshot", "state must be finite");
  detail::require_finite("snapshot.current", s.current.data(), 2);
  detail::require_finite("snapshot.forces", s.forces.F_u);
  detail::require_finite("snapshot.forces", s.forces.F_r);
  detail::require_finite("snapshot.disturbance", s.disturbance.data(), 3);
  detail::require_finite("snapshot.inertial", s.inertial.X);
  detail::require_finite("snapshot.inertial", s.inertial.Y);
  // The held body part is the snapshot's unless a function is active (kept); an inertial
  // part of (0, 0) is none.
  Disturbance d =
      disturbance_.is_function() ? disturbance_.body_only() : Disturbance(s.disturbance);
  if (s.inertial != InertialForce{}) d = d.with_inertial(s.inertial);
  t_ = s.t;
  state_ = s.state;
  forces_ = s.forces;
  disturbance_ = std::move(d);
  held_current_ = s.current;
  integrator_->reset(t_, state_.data());
  dirty_ = false;
}

SolverStats PlantStepper::stats() const { return integrator_->stats(); }

// ---------------------------------------------------------------- open loop

Trajectory simulate_open_loop(const VehicleParams& params, const State& initial_state,
                              const std::vector<double>& t, const std::vector<double>& F_u,
                              const std::vector<double>& F_r,
                              const DisturbanceFunction& disturbance, const SolverOptions& options,
                              CurrentPtr current) {
  return simulate_open_loop(params, initial_state, t, F_u, F_r,
                            disturbance ? Disturbance(disturbance) : Disturbance(), options,
                            std::move(current));
}

Trajectory simulate_open_loop(const VehicleParams& params, const State& initial_state,
                              const std::vector<double>& t, const std::vector<double>& F_u,
                              const std::vector<double>& F_r, const Disturbance& disturbance,
                              const SolverOptions& options, CurrentPtr current) {
  params.validate();
  if (t.empty()) throw InvalidArgument("t", "must hold at least one time");
  if (F_u.size() != t.size())
    throw InvalidArgument("F_u", "must have one value per time in t (" + std::to_string(t.size()) +
                                     "), got " + std::to_string(F_u.size()));
  if (F_r.size() != t.size())
    throw InvalidArgument("F_r", "must have one value per time in t (" + std::to_string(t.size()) +
                                     "), got " + std::to_string(F_r.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    detail::require_time("t", t[i]);
    detail::require_finite("F_u", F_u[i]);
    detail::require_finite("F_r", F_r[i]);
    if (i > 0 && !(t[i] > t[i - 1])) throw InvalidArgument("t", "must be strictly increasing");
  }
  for (int i = 0; i < 6; ++i) detail::require_finite("initial_state", initial_state[i]);

  options.validate();
  Trajectory out;
  out.t = t;
  out.states.reserve(t.size());
  out.states.push_back(initial_state);
  if (t.size() < 2) return out;
  PlantStepper plant(params, initial_state, t[0], options);
  if (current) {
    // initial_state is over ground: start the relative state in the current at t[0].
    plant.set_current(std::move(current));
    plant.set_state(initial_state);
  }
  // Inputs are linear between grid points: the force function interpolates them on the
  // interval k being integrated, and CVODE is stopped exactly at every grid point.
  std::size_t k = 0;
  plant.set_disturbance(disturbance);
  plant.set_input_functions([&](double tt) {
    const std::size_t j = std::min(k, t.size() - 2);
    const double w = (tt - t[j]) / (t[j + 1] - t[j]);
    return Forces{F_u[j] + w * (F_u[j + 1] - F_u[j]), F_r[j] + w * (F_r[j + 1] - F_r[j])};
  });
  for (k = 0; k + 1 < t.size(); ++k) {
    plant.advance_to(t[k + 1], /*stop_exactly=*/true);
    out.states.push_back(plant.state());
  }
  const SolverStats st = plant.stats();
  out.steps = st.steps;
  out.rhs_evaluations = st.rhs_evaluations;
  return out;
}

// ---------------------------------------------------------------- TrackerStepper

TrackerStepper::TrackerStepper(PathPtr path, ControllerPtr controller, const SimulationSetup& setup)
    : controller_(require_controller(std::move(controller))),
      reference_(controller_->params(), std::move(path), setup.formulation, setup.known_current) {
  setup.solver.validate();
  const int n_c = controller_size(*controller_);
  t_ = setup.t0;
  z_ = Eigen::VectorXd::Zero(2 + n_c);
  z_.head<2>() = reference_.initial_state(setup.t0, setup.reference_start);
  Integrator::Rhs rhs;
  if (n_c == 0) {
    rhs = [this](double t, const double* y, double* ydot) {
      Eigen::Map<ReferenceState> out(ydot);
      out = reference_.derivatives(t, Eigen::Map<const ReferenceState>(y));
    };
  } else {
    // The controller's states, driven by the held measurement.
    rhs = [this](double t, const double* y, double* ydot) {
      ReferenceState z_dot;
      const ReferencePoint ref =
          reference_.evaluate(t, Eigen::Map<const ReferenceState>(y), &z_dot);
      ydot[0] = z_dot[0];
      ydot[1] = z_dot[1];
      controller_->state_derivatives(t, *measured_, ref, y + 2, ydot + 2);
    };
  }
  integrator_ = std::make_unique<Integrator>(2 + n_c, std::move(rhs), setup.solver);
  integrator_->reset(t_, z_.data());
}

void TrackerStepper::require_measured(const char* call) const {
  if (z_.size() > 2 && !measured_)
    throw InvalidArgument("measured state", std::string("the controller has internal states: call "
                                                        "set_measured_state() before ") +
                                                call);
}

void TrackerStepper::set_measured_state(const State& measured) {
  if (!measured.allFinite()) throw InvalidArgument("measured state", "must be finite");
  if (z_.size() == 2) return;  // a stateless controller needs no measurement
  if (measured_ && *measured_ == measured) return;
  if (!measured_) controller_initial_state(*controller_, t_, measured, reference(), z_.data() + 2);
  measured_ = measured;
  integrator_->reset(t_, z_.data());
}

std::vector<double> TrackerStepper::controller_state() const { return as_vector(z_, 2); }

TrackerStepper::~TrackerStepper() = default;

void TrackerStepper::advance_to(double t) {
  require_measured("advance_to()");
  require_within_path("t", t, reference_.path());
  advance_and_commit(*integrator_, t, std::min(stop_time_, path_end_time(reference_.path())), t_,
                     z_, ReferencePart{&reference_, 0});
}

void TrackerStepper::set_stop_time(double t_stop) { stop_time_ = checked_stop_time(t_stop, t_); }

ReferencePoint TrackerStepper::reference() const { return reference_.evaluate(t_, z_.head<2>()); }

Sample TrackerStepper::respond(const State& measured) const {
  if (!measured.allFinite()) throw InvalidArgument("measured state", "must be finite");
  require_measured("respond()");
  Sample out;
  out.t = t_;
  out.state = measured;
  out.reference = reference();
  out.controller_state = controller_state();
  out.forces = controller_->forces(t_, measured, out.reference, z_.data() + 2);
  out.errors = tracking_errors(measured, out.reference);
  // The tracker's water is the known current (zero when none is known).
  out.current = Vector2(out.reference.V_cx, out.reference.V_cy);
  out.relative_velocity = measured.segment<2>(3);
  if (reference_.known_current()) out.relative_velocity -= body_current(measured[2], out.current);
  return out;
}

TrackerStepper::Snapshot TrackerStepper::save() const {
  return Snapshot{t_, z_.head<2>(), controller_state(), measured_, controller_->state_names()};
}

void TrackerStepper::restore(const Snapshot& s) {
  detail::require_finite("snapshot.t", s.t);
  if (!s.z.allFinite()) throw InvalidArgument("snapshot", "state must be finite");
  const int n_c = static_cast<int>(z_.size()) - 2;
  if (n_c > 0) {
    require_controller_states(s.controller, n_c, "snapshot.controller");
    require_same_controller(s.controller_names, *controller_);
    controller_->check_state(s.controller.data(), "snapshot.controller");
    if (!s.measured || !s.measured->allFinite())
      throw InvalidArgument("snapshot.measured", "must hold the finite held measured state");
  }
  t_ = s.t;
  z_.head<2>() = s.z;
  if (n_c > 0) {
    std::copy(s.controller.begin(), s.controller.end(), z_.data() + 2);
    measured_ = s.measured;
  }
  integrator_->reset(t_, z_.data());
}

SolverStats TrackerStepper::stats() const { return integrator_->stats(); }

}  // namespace auvtrack
