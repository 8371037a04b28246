/// @file simulator.cpp
/// Python side of simulator.hpp: simulate(), Stepper (ClosedLoopStepper) and its snapshot.
///
/// The initial-condition and setup arguments are parsed here once, for both simulate() and
/// Stepper, so the two cannot disagree.
#include "common.hpp"

#include <mutex>
#include <sstream>

namespace auvtrack::python {
namespace {

// ------------------------------------------------------------------ argument parsing

bool is_rest(const py::object& velocity) {
  return py::isinstance<py::str>(velocity) && velocity.cast<std::string>() == "rest";
}

/// docs/theory.md#simulation: nothing (on the reference), initial_error of 3 values with
/// initial_velocity "rest" | "reference" | (u, v, r), initial_error of 6 values, or
/// initial_state; exactly one form.
InitialCondition parse_initial_condition(const py::object& initial_error,
                                         const py::object& initial_velocity,
                                         const py::object& initial_state) {
  if (!initial_error.is_none() && !initial_state.is_none())
    throw InvalidArgument("initial_state",
                          "cannot be combined with initial_error: give exactly one "
                          "initial-condition form (initial_error or initial_state)");
  if (initial_velocity.is_none())
    throw InvalidArgument("initial_velocity",
                          "must be \"rest\", \"reference\" or (u, v, r), got None");
  if (initial_error.is_none()) {
    if (!is_rest(initial_velocity))
      throw InvalidArgument("initial_velocity",
                            "only applies with a 3-value initial_error (x_e, y_e, psi_e)");
    if (initial_state.is_none()) return InitialCondition::on_reference();
    return InitialCondition::from_state(
        to_fixed<6>(initial_state, "initial_state", "(x, y, psi, u, v, r)"));
  }
  auto errors = as_float_array(initial_error, "initial_error");
  if (errors.ndim() != 1 || (errors.shape(0) != 3 && errors.shape(0) != 6))
    throw InvalidArgument("initial_error",
                          "must hold 3 values (x_e, y_e, psi_e) or 6 values (x_e, y_e, psi_e, "
                          "u_e, v_e, r_e), got shape " +
                              shape_string(errors));
  if (errors.shape(0) == 6) {
    if (!is_rest(initial_velocity))
      throw InvalidArgument("initial_velocity",
                            "cannot be combined with a 6-value initial_error (it already "
                            "holds the velocity errors)");
    return InitialCondition::from_errors(to_fixed<6>(errors, "initial_error", ""));
  }
  const Vector3 pose = to_fixed<3>(errors, "initial_error", "");
  if (py::isinstance<py::str>(initial_velocity)) {
    const auto v = initial_velocity.cast<std::string>();
    if (v == "rest") return InitialCondition::from_pose_error(pose);
    if (v == "reference")
      return InitialCondition::from_pose_error(pose, InitialCondition::Velocity::Reference);
    throw InvalidArgument("initial_velocity",
                          "must be \"rest\", \"reference\" or (u, v, r), got \"" + v + "\"");
  }
  return InitialCondition::from_pose_error(
      pose, InitialCondition::Velocity::Given,
      to_fixed<3>(initial_velocity, "initial_velocity", "(u, v, r) or \"rest\" / \"reference\""));
}

/// The plant's current and the known one as Python-visible objects (null: none).
struct Currents {
  std::shared_ptr<Current> plant, known;
};

Currents parse_currents(const py::object& current, const py::object& known_current) {
  Currents c;
  c.plant = to_current(current, "current");
  c.known = to_known_current(known_current, c.plant);
  return c;
}

SimulationSetup make_setup(double t0, const std::string& formulation, std::optional<double> gamma0,
                           std::optional<double> u_R0, double rtol, double atol,
                           const std::string& method, const Currents& currents) {
  detail::require_finite("t0", t0);
  SimulationSetup setup;
  setup.current = currents.plant;
  setup.known_current = currents.known;
  setup.t0 = t0;
  setup.formulation = parse_formulation(formulation);
  setup.reference_start = ReferenceStart{gamma0, u_R0};
  setup.solver = solver_options(rtol, atol, method);
  return setup;
}

ControllerPtr as_controller(const std::shared_ptr<Controller>& c) {
  if (!c)
    throw InvalidArgument("controller",
                          "must be a controller (InverseDynamicsController, ...), got None");
  return c;
}

/// The closed-loop arguments shared by simulate() and simulate_metrics(), parsed once.
struct ClosedLoopArgs {
  ClosedLoopArgs(const std::shared_ptr<Path>& path_arg,
                 const std::shared_ptr<Controller>& controller_arg, const py::object& initial_error,
                 const py::object& initial_velocity, const py::object& initial_state,
                 const py::object& disturbance_arg, double rtol, double atol,
                 const std::string& method, const std::string& formulation, double t0,
                 std::optional<double> gamma0, std::optional<double> u_R0,
                 const py::object& current, const py::object& known_current)
      : initial(parse_initial_condition(initial_error, initial_velocity, initial_state)),
        setup(make_setup(t0, formulation, gamma0, u_R0, rtol, atol, method,
                         parse_currents(current, known_current))),
        disturbance(to_disturbance(disturbance_arg, "disturbance")),
        path(as_path(path_arg)),
        controller(as_controller(controller_arg)) {}

  InitialCondition initial;
  SimulationSetup setup;
  Disturbance disturbance;
  PathPtr path;
  ControllerPtr controller;
};

/// m.def(name, f) with simulate()'s arguments, then `extra` (more keyword-only arguments)
/// and the docstring.
template <typename F, typename... Extra>
void def_closed_loop(py::module_& m, const char* name, F&& f, const char* doc, Extra&&... extra) {
  using namespace py::literals;
  m.def(name, std::forward<F>(f), "plant_params"_a, "path"_a, "controller"_a, "t_end"_a, "dt"_a,
        "initial_error"_a = py::none(), "initial_velocity"_a = "rest",
        "initial_state"_a = py::none(), "disturbance"_a = py::none(), "rtol"_a = 1e-8,
        "atol"_a = 1e-10, "method"_a = "adams", "formulation"_a = "sideslip", py::kw_only(),
        "t0"_a = 0.0, "gamma0"_a = py::none(), "u_R0"_a = py::none(), "current"_a = py::none(),
        "known_current"_a = py::none(), std::forward<Extra>(extra)..., doc);
}

/// L [m] of e_L for a controller without a look-ahead point (auvtrack.DEFAULT_LOOKAHEAD).
constexpr double kDefaultLookahead = 1.0;

// ------------------------------------------------------------------ output signals

/// `path` if it has a closest point (the built-in paths), else None (Path's default
/// closest_point throws InvalidArgument("path"), as for a CustomPath).
py::object metrics_path(const std::shared_ptr<Path>& path) {
  try {
    (void)path->closest_point(0.0, 0.0);
  } catch (const InvalidArgument& e) {
    if (e.parameter() != "path") throw;
    return py::none();
  }
  return py::cast(path);
}

/// The names of the controller's parameter estimates among its states (the adaptive
/// controller's theta entries; empty for the others): SimulationResult.theta_hat.
py::tuple theta_names(const Controller& c) {
  if (!dynamic_cast<const AdaptiveInverseDynamicsController*>(&c)) return py::tuple();
  const auto& names = AdaptiveInverseDynamicsController::theta_names();
  py::tuple t(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) t[i] = names[i];
  return t;
}

// The closed-loop signals of a SimulationResult, in order (auvtrack.SIGNALS): the signal
// table of signals.hpp.
const std::vector<SampleSignal>& kSampleFields = sample_signals();
const std::size_t kNumSampleFields = kSampleFields.size();

/// The closed-loop signals of a SimulationResult that the run stores as it integrates: the
/// time, the over-ground state and the velocities relative to the water. The others (the
/// forces, errors, disturbance, current and the reference) are derived from the stored
/// integrated vectors when first asked for (DerivedSignals).
bool is_state_signal(const SampleSignal& s) {
  using P = SampleSignal::Part;
  return s.part == P::Time || s.part == P::State || s.part == P::Relative;
}

std::vector<std::size_t> signal_rows(bool state) {
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < kNumSampleFields; ++k)
    if (is_state_signal(kSampleFields[k]) == state) rows.push_back(k);
  return rows;
}
const std::vector<std::size_t> kStateSignals = signal_rows(true);
const std::vector<std::size_t> kDerivedSignals = signal_rows(false);

/// The derived signals of one simulate() result, computed once, in one pass over the stored
/// integrated vectors (ClosedLoopStepper::sample_at, the numbers the run's own samples
/// had), the first time any of them is asked for. It keeps the run's stepper (its models)
/// and the Python objects of the run (a Python controller, path, disturbance or current is
/// called back during the pass, with the GIL). Thread-safe: a GuardedMutex makes the first
/// access compute and the others wait and share its arrays; an exception of the pass
/// propagates (as the run would have raised it) and a later access tries again.
class DerivedSignals {
 public:
  DerivedSignals(py::ssize_t n, int size, py::tuple keep)
      : n_(n), size_(size), keep_(std::move(keep)) {
    t_.reserve(std::size_t(n));
    y_.reserve(std::size_t(n) * std::size_t(size));
  }

  /// Stores the point of the stepper's time (while the run integrates, GIL released).
  void store(const ClosedLoopStepper& st) {
    t_.push_back(st.time());
    y_.insert(y_.end(), st.integrated(), st.integrated() + size_);
  }
  void set_stepper(std::unique_ptr<ClosedLoopStepper> stepper) { stepper_ = std::move(stepper); }

  /// {name: array} of the derived closed-loop signals and "reference": the
  /// ReferenceTrajectory; the same objects on every call.
  py::object signals() {
    GuardedMutex::Lock lock = mutex_.lock("SimulationResult", "SimulationResult signals");
    if (cache_) return cache_;
    // Not value-initialized: every element is written by compute().
    std::unique_ptr<double[]> block(new double[rows() * std::size_t(n_)]);
    {
      py::gil_scoped_release release;
      compute(block.get());
    }
    // The arrays' base owns the block; it is not this object: cache_ holds the arrays, so
    // a base of this object would be a reference cycle the garbage collector cannot see (a
    // result whose derived signals were read would never be freed).
    py::capsule owner(block.get(), [](void* p) { delete[] static_cast<double*>(p); });
    const double* data = block.release();
    py::dict out, reference;
    for (std::size_t j = 0; j < kDerivedSignals.size(); ++j)
      out[kSampleFields[kDerivedSignals[j]].name] = view(data, j, owner);
    const std::vector<ReferenceField>& fields = reference_fields();
    for (std::size_t k = 0; k < fields.size(); ++k)
      reference[fields[k].name] = view(data, kDerivedSignals.size() + k, owner);
    out["reference"] = result_class("ReferenceTrajectory")(**reference);
    cache_ = out;
    // The run's state and models are no longer needed (nor, through them, its callables).
    release_run();
    return cache_;
  }

 private:
  std::size_t rows() const { return kDerivedSignals.size() + reference_fields().size(); }

  void compute(double* block) const {
    const std::vector<ReferenceField>& fields = reference_fields();
    const std::size_t nd = kDerivedSignals.size();
    InterruptPoll interrupts;
    for (py::ssize_t i = 0; i < n_; ++i) {
      interrupts.point(i);
      const Sample s = stepper_->sample_at(t_[std::size_t(i)], &y_[std::size_t(i) * size_]);
      for (std::size_t j = 0; j < nd; ++j)
        block[j * n_ + i] = kSampleFields[kDerivedSignals[j]].of(s);
      for (std::size_t k = 0; k < fields.size(); ++k)
        block[(nd + k) * n_ + i] = s.reference.*(fields[k].member);
    }
  }

  py::array_t<double> view(const double* block, std::size_t row, const py::object& base) const {
    return py::array_t<double>({n_}, {py::ssize_t(sizeof(double))}, block + row * std::size_t(n_),
                               base);
  }

  void release_run() {
    stepper_.reset();
    std::vector<double>().swap(t_);
    std::vector<double>().swap(y_);
    keep_ = py::tuple();
  }

  py::ssize_t n_;
  std::size_t size_;
  py::tuple keep_;  ///< the Python objects of the run (path, controller, ...)
  std::unique_ptr<ClosedLoopStepper> stepper_;
  std::vector<double> t_, y_;  ///< the stored grid and integrated vectors (point by point)
  py::object cache_;           ///< the dict of signals(), once built (null before)
  GuardedMutex mutex_;
};

/// The stored signals of a SimulationResult, filled point by point while simulate() runs:
/// the state signals (kStateSignals) then the controller's internal states, one row each of
/// one SignalBlock.
class StateColumns {
 public:
  StateColumns(py::ssize_t n, std::vector<std::string> controller_states)
      : controller_states_(std::move(controller_states)),
        block_(kStateSignals.size() + controller_states_.size(), n, "simulate",
               kNumSampleFields + reference_fields().size() + controller_states_.size()) {}

  void write(const ClosedLoopStepper& st) {
    const py::ssize_t i = block_.next();
    const double* y = st.integrated();
    const double t = st.time();
    // The over-ground state (relative to the water while integrating).
    const State s = st.state();
    for (std::size_t j = 0; j < kStateSignals.size(); ++j) {
      const SampleSignal& f = kSampleFields[kStateSignals[j]];
      using P = SampleSignal::Part;
      block_.row(j)[i] = f.part == P::Time ? t : f.part == P::State ? s[f.index] : y[3 + f.index];
    }
    for (std::size_t k = 0; k < controller_states_.size(); ++k)
      block_.row(kStateSignals.size() + k)[i] = y[ClosedLoopStepper::kSize + k];
  }

  /// The SimulationResult; it keeps the controller's look-ahead distance and limits and the
  /// path (what its metrics need): only a path with a closest point, since path_error
  /// needs one; a CustomPath is not kept by the result (its derived signals hold it until
  /// they are computed).
  /// `models`: the run's Python objects; a run that called Python code (a controller,
  /// path, disturbance or current written in Python) gets its derived signals at once,
  /// since that code could behave differently later (SimulationResult._from_run).
  py::object result(const SolverStats& stats, const Controller& controller,
                    const std::shared_ptr<Path>& path, py::object derived,
                    const py::tuple& models) const {
    using namespace py::literals;
    block_.require_complete();
    py::dict signals, internal;
    for (std::size_t j = 0; j < kStateSignals.size(); ++j)
      signals[kSampleFields[kStateSignals[j]].name] = block_.view(j);
    for (std::size_t k = 0; k < controller_states_.size(); ++k)
      internal[py::str(controller_states_[k])] = block_.view(kStateSignals.size() + k);
    return result_class("SimulationResult")
        .attr("_from_run")(signals, std::move(derived), stats_dict(stats), internal,
                           "lookahead"_a = point_lookahead(controller),
                           "F_u_max"_a = controller.limits().F_u_max,
                           "F_r_max"_a = controller.limits().F_r_max, "path"_a = metrics_path(path),
                           "theta_names"_a = theta_names(controller), "models"_a = models);
  }

 private:
  std::vector<std::string> controller_states_;
  SignalBlock block_;
};

// ------------------------------------------------------------------ Stepper

/// A controller written in Python (a subclass of auvtrack.Controller): its Python object,
/// else None.
py::object python_controller(const std::shared_ptr<Controller>& c) {
  if (!dynamic_cast<const py::trampoline_self_life_support*>(c.get())) return py::none();
  return py::cast(c);
}

/// ClosedLoopStepper with the objects it was built from and a mutex (its methods release
/// the GIL, so two Python threads may call them; the mutex is taken after the GIL is
/// released, because a Python callback of the thread holding it re-takes the GIL).
///
/// A controller written in Python is kept alive by a Python reference the garbage
/// collector sees (the Stepper type's tp_traverse visits it), the C++ side only borrowing
/// it: a shared_ptr to it would hold its Python object invisibly, so a controller that
/// holds its own Stepper (a reference cycle) could never be collected.
class PyStepper {
 public:
  PyStepper(const VehicleParams& plant, std::shared_ptr<Path> path,
            std::shared_ptr<Controller> controller, const InitialCondition& initial,
            const SimulationSetup& setup, const Disturbance& disturbance, Currents currents)
      : path_(std::move(path)),
        controller_object_(python_controller(controller)),
        controller_(controller_object_.is_none()
                        ? std::move(controller)
                        : std::shared_ptr<Controller>(std::shared_ptr<void>(), controller.get())),
        currents_(std::move(currents)),
        setup_(setup),
        stepper_(plant, as_path(path_), as_controller(controller_), initial, setup, disturbance) {}

  /// f(stepper) with the GIL released, under the re-entrancy-guarded mutex; `call` names
  /// the method ("Stepper.advance_to").
  template <class F>
  auto locked(const char* call, F&& f) {
    return run_locked(mutex_, "Stepper", call, stepper_, std::forward<F>(f));
  }

  const std::shared_ptr<Path>& path() const { return path_; }
  const std::shared_ptr<Controller>& controller() const { return controller_; }
  const SimulationSetup& setup() const { return setup_; }
  const Currents& currents() const { return currents_; }
  const VehicleParams& plant_params() const { return stepper_.plant().params(); }
  const ClosedLoopStepper& stepper() const { return stepper_; }
  /// The Python controller's object (None for a compiled controller), for tp_traverse.
  const py::object& controller_object() const { return controller_object_; }

 private:
  std::shared_ptr<Path> path_;
  py::object controller_object_;
  std::shared_ptr<Controller> controller_;
  Currents currents_;
  SimulationSetup setup_;
  GuardedMutex mutex_;
  ClosedLoopStepper stepper_;
};

/// copy / deepcopy / pickle of a Stepper: a running solver is not copied.
[[noreturn]] void refuse_copy() {
  throw py::type_error(
      "a Stepper cannot be copied or pickled (it owns a running solver): save() gives a "
      "picklable StepperSnapshot, restore() continues from it on another Stepper");
}

using Snapshot = ClosedLoopStepper::Snapshot;

py::object formulation_name(const Snapshot& s) {
  return s.formulation ? py::object(py::str(to_string(*s.formulation))) : py::object(py::none());
}

py::tuple controller_names(const Snapshot& s) {
  py::tuple t(s.controller_names.size());
  for (std::size_t i = 0; i < s.controller_names.size(); ++i) t[i] = s.controller_names[i];
  return t;
}

py::tuple snapshot_state(const Snapshot& s) {
  return py::make_tuple(s.t, to_numpy(s.y), to_numpy(s.disturbance), formulation_name(s),
                        to_numpy(s.controller), controller_names(s));
}

Snapshot make_snapshot(double t, const py::object& y, const py::object& disturbance,
                       const std::optional<std::string>& formulation, const py::object& controller,
                       const py::object& controller_names) {
  Snapshot s;
  detail::require_finite("t", t);
  s.t = t;
  s.y = to_fixed<ClosedLoopStepper::kSize>(y, "y", "(x, y, psi, u, v, r, z1, beta)");
  s.disturbance = to_fixed<3>(disturbance, "disturbance", "(X_ext, Y_ext, N_ext)");
  if (formulation) s.formulation = parse_formulation(*formulation);
  if (!controller.is_none()) {
    const auto a = as_float_array(controller, "controller");
    if (a.ndim() != 1)
      throw InvalidArgument("controller", "must be a 1-D sequence of the controller's states");
    const Eigen::VectorXd v = to_vector(a, "controller", a.shape(0), "(the controller's states)");
    s.controller.assign(v.data(), v.data() + v.size());
  }
  if (!controller_names.is_none()) {
    for (const py::handle& name : controller_names) {
      if (!py::isinstance<py::str>(name))
        throw InvalidArgument("controller_names", "must be a sequence of str (the state names)");
      s.controller_names.push_back(name.cast<std::string>());
    }
    if (s.controller_names.size() != s.controller.size())
      throw InvalidArgument("controller_names",
                            "must name every controller state (" +
                                std::to_string(s.controller.size()) + " of them, got " +
                                std::to_string(s.controller_names.size()) + ")");
  }
  return s;
}

const char* kSimulateDoc =
    R"doc(Closed-loop simulation on the grid t0, t0 + dt, ..., t_end (docs/theory.md#simulation).

simulate(plant_params, path, controller, t_end, dt, initial_error=None,
         initial_velocity="rest", initial_state=None, disturbance=None, rtol=1e-8,
         atol=1e-10, method="adams", formulation="sideslip", *, t0=0.0, gamma0=None,
         u_R0=None, current=None, known_current=None) -> SimulationResult

plant_params: VehicleParams of the simulated vehicle (may differ from the controller's,
which build the reference). path: a Path. controller: InverseDynamicsController,
PaperInverseDynamicsController, LOSController or AdaptiveInverseDynamicsController (its
internal states are integrated with the vehicle and the reference; the result's
controller_state maps each of its state_names to an array on the grid, theta_hat the
adaptive controller's estimates). t_end [s] > t0 (always the last output point),
dt [s] in (0, t_end - t0].
Initial condition, at most one form (none: exactly on the reference):
  initial_error=(x_e, y_e, psi_e) [m, m, rad] with initial_velocity "rest" (u = v = r =
  0), "reference" or a given (u, v, r) [m/s, m/s, rad/s];
  initial_error=(x_e, y_e, psi_e, u_e, v_e, r_e);
  initial_state=(x, y, psi, u, v, r).
disturbance: None, (X_ext [N], Y_ext [N], N_ext [N m]) held constant, a callable of
t [s] returning those three (called with the GIL held), an InertialForce(X, Y) (a
constant force in the inertial frame; its body components turn with psi), or a
Disturbance(body, inertial) (a body-frame part plus an InertialForce, their sum;
docs/theory.md#disturbances).
rtol, atol: CVODE tolerances; method "adams" or "bdf"; formulation "sideslip" or
"paper" (reference generator, see ReferenceGenerator); t0 [s] start time; gamma0 [rad]
or u_R0 [m/s]: start of the reference (default: quasi-steady).
current: the ocean current the plant feels (docs/theory.md#ocean-current): None (still
water), a Current (ConstantCurrent, GaussMarkovCurrent, TabulatedCurrent, CustomCurrent)
or a callable t -> (V_cx, V_cy) [m/s]. The initial condition and the results' x, y, psi,
u, v, r are over ground; u_r, v_r are relative to the water, V_cx, V_cy the current.
known_current: the current the reference generator and the controller are told: None
(none), "exact" (the plant's current), or a current / callable (an estimate).
The result records the controller's lookahead and limits and the path (a path with a
closest point; None for a CustomPath), what its metrics() needs
(docs/guidance.md#metrics).
The GIL is released while the C++ core runs; Ctrl-C (KeyboardInterrupt) is honoured
every 2000 output points and at least every 0.1 s. Raises ValueError (bad argument),
auvtrack.InfeasibleReferenceError, auvtrack.SolverError.)doc";

const char* kSimulateMetricsDoc =
    R"doc(The tracking metrics of a closed-loop run, computed while it integrates (docs/guidance.md#metrics).

simulate_metrics(plant_params, path, controller, t_end, dt, ..., *, window=None,
                 band=0.01, lookahead=None) -> dict

The arguments of simulate() (the same run, the same grid), then those of
auvtrack.metrics(): window None (the whole run) or (t_a, t_b) [s] inside the run; band
the settling band [m or rad], one number or {signal: band}; lookahead L [m] of e_L
(None: the controller's look-ahead distance, else 1 m). The saturation level is the
controller's limits, path_error uses the path (NaN for a path without a closest point).
Each output sample goes straight into the C++ metrics accumulator, so no output arrays
are built: the dict (keys METRIC_UNITS, in order) equals, bit for bit,
auvtrack.metrics(simulate(...)) of the same arguments. The GIL is released; Ctrl-C is
honoured as in simulate(). Raises ValueError (bad argument, a window outside the run),
auvtrack.InfeasibleReferenceError, auvtrack.SolverError.)doc";

const char* kStepperDoc =
    R"doc(The closed loop of simulate() advanced piecewise (simulate() is a Stepper advanced over its grid).

Stepper(plant_params, path, controller, initial_error=None, initial_velocity="rest",
        initial_state=None, disturbance=None, rtol=1e-8, atol=1e-10, method="adams",
        formulation="sideslip", *, t0=0.0, gamma0=None, u_R0=None, stop_time=None,
        current=None, known_current=None)

Arguments as simulate() (without t_end and dt); stop_time [s]: see set_stop_time().
state is over ground (the solver integrates the velocities relative to the water).
advance_to(t) integrates to t >= time
(CVODE's interpolated output, no restart; the GIL is released); state, forces,
reference, errors and disturbance describe the current time; set_disturbance() changes
the disturbance from now on; save() / restore() roll back (restore reinitializes the
solver, so a re-run reproduces the original to the solver tolerance).)doc";

/// simulate_metrics()'s arguments, parsed and checked, as one run (simulate_metrics runs it
/// at once; _batch_run hands it to _run_batch, bindings/batch.cpp, to run with a chunk).
BatchRun metrics_run(const VehicleParams& plant, std::shared_ptr<Path> path,
                     std::shared_ptr<Controller> controller, double t_end, double dt,
                     const py::object& initial_error, const py::object& initial_velocity,
                     const py::object& initial_state, const py::object& disturbance, double rtol,
                     double atol, const std::string& method, const std::string& formulation,
                     double t0, std::optional<double> gamma0, std::optional<double> u_R0,
                     const py::object& current, const py::object& known_current,
                     const py::object& window, const py::object& band,
                     std::optional<double> lookahead) {
  const ClosedLoopArgs a(path, controller, initial_error, initial_velocity, initial_state,
                         disturbance, rtol, atol, method, formulation, t0, gamma0, u_R0, current,
                         known_current);
  const Controller& c = *a.controller;
  BatchRun run{plant, a.path, a.controller, t_end, dt, a.initial, a.setup, a.disturbance, {}};
  run.metrics = metrics_options(window, band,
                                lookahead.value_or(point_lookahead(c).value_or(kDefaultLookahead)),
                                c.limits(), a.path);
  return run;
}

}  // namespace

void bind_simulator(py::module_& m) {
  using namespace py::literals;

  py::class_<InertialForce> inertial(
      m, "InertialForce",
      R"doc(A constant force fixed in the inertial frame, as a disturbance (docs/theory.md#disturbances).

InertialForce(X, Y)

X, Y [N]: the force along the inertial x and y axes (finite). In body axes it turns with
the vehicle: (X_ext, Y_ext) = R(psi)^T (X, Y), N_ext = 0. Accepted as the disturbance
of simulate(), Stepper (and Stepper.set_disturbance), Scenario and Vehicle.simulate
beside the body-frame forms; Disturbance(body, inertial) adds a body-frame part.
Immutable, picklable, compared by value.)doc");
  const auto inertial_state = [](const InertialForce& f) { return py::make_tuple(f.X, f.Y); };
  const auto make_inertial = [](double X, double Y) {
    detail::require_finite("X", X);
    detail::require_finite("Y", Y);
    return InertialForce{X, Y};
  };
  inertial.def(py::init(make_inertial), "X"_a, "Y"_a)
      .def_property_readonly(
          "X", [](const InertialForce& f) { return f.X; }, "force along the inertial x axis [N]")
      .def_property_readonly(
          "Y", [](const InertialForce& f) { return f.Y; }, "force along the inertial y axis [N]")
      .def(
          "body", [](const InertialForce& f, double psi) { return to_numpy(f.body(psi)); }, "psi"_a,
          "The body-frame disturbance (X_ext [N], Y_ext [N], N_ext [N m]) at heading psi "
          "[rad], shape (3,).")
      .def("__repr__", &InertialForce::repr)
      .def(py::pickle(inertial_state, [make_inertial](const py::tuple& state) {
        const StateTuple t(state, 2, "InertialForce");
        return make_inertial(t.number(0, "X"), t.number(1, "Y"));
      }));
  value_semantics<InertialForce>(inertial, inertial_state);

  py::tuple names(kNumSampleFields);
  py::dict units, descriptions;
  for (std::size_t i = 0; i < kNumSampleFields; ++i) {
    names[i] = kSampleFields[i].name;
    units[kSampleFields[i].name] = kSampleFields[i].unit;
    descriptions[kSampleFields[i].name] = kSampleFields[i].description;
  }
  m.attr("SIGNALS") = names;
  m.attr("SIGNAL_UNITS") = units;
  m.attr("SIGNAL_DESCRIPTIONS") = descriptions;

  py::class_<DerivedSignals>(m, "_DerivedSignals",
                             "The derived signals of a SimulationResult, computed on first use "
                             "(internal: SimulationResult holds it until then).")
      .def("signals", &DerivedSignals::signals,
           "{name: array} of the derived closed-loop signals and 'reference' (the "
           "ReferenceTrajectory); computed once, the same objects on every call.")
      .def("__reduce_ex__", [](const DerivedSignals&, const py::object&) -> py::object {
        throw py::type_error(
            "_DerivedSignals cannot be pickled (SimulationResult pickles its "
            "computed arrays)");
      });

  def_closed_loop(
      m, "simulate",
      [](const VehicleParams& plant, std::shared_ptr<Path> path,
         std::shared_ptr<Controller> controller, double t_end, double dt,
         const py::object& initial_error, const py::object& initial_velocity,
         const py::object& initial_state, const py::object& disturbance, double rtol, double atol,
         const std::string& method, const std::string& formulation, double t0,
         std::optional<double> gamma0, std::optional<double> u_R0, const py::object& current,
         const py::object& known_current) {
        const ClosedLoopArgs a(path, controller, initial_error, initial_velocity, initial_state,
                               disturbance, rtol, atol, method, formulation, t0, gamma0, u_R0,
                               current, known_current);
        const py::ssize_t n = static_cast<py::ssize_t>(time_grid_size(a.setup.t0, t_end, dt));
        StateColumns columns(n, a.controller->state_names());
        const py::tuple models =
            py::make_tuple(path, controller, disturbance, current, known_current);
        auto derived = std::make_unique<DerivedSignals>(
            n, ClosedLoopStepper::kSize + a.controller->state_size(), models);
        std::unique_ptr<ClosedLoopStepper> stepper;
        {
          py::gil_scoped_release release;
          stepper = simulate_grid(
              [&columns, &derived](const ClosedLoopStepper& st) {
                columns.write(st);
                derived->store(st);
              },
              plant, a.path, a.controller, t_end, dt, a.initial, a.setup, a.disturbance);
        }
        const SolverStats stats = stepper->stats();
        derived->set_stepper(std::move(stepper));
        return columns.result(stats, *a.controller, path, py::cast(std::move(derived)), models);
      },
      kSimulateDoc);

  def_closed_loop(
      m, "simulate_metrics",
      [](const VehicleParams& plant, std::shared_ptr<Path> path,
         std::shared_ptr<Controller> controller, double t_end, double dt,
         const py::object& initial_error, const py::object& initial_velocity,
         const py::object& initial_state, const py::object& disturbance, double rtol, double atol,
         const std::string& method, const std::string& formulation, double t0,
         std::optional<double> gamma0, std::optional<double> u_R0, const py::object& current,
         const py::object& known_current, const py::object& window, const py::object& band,
         std::optional<double> lookahead) {
        const BatchRun r =
            metrics_run(plant, path, controller, t_end, dt, initial_error, initial_velocity,
                        initial_state, disturbance, rtol, atol, method, formulation, t0, gamma0,
                        u_R0, current, known_current, window, band, lookahead);
        MetricsRun run;
        {
          py::gil_scoped_release release;
          InterruptPoll interrupts;
          py::ssize_t i = 0;
          run = simulate_metrics(r.plant, r.path, r.controller, r.t_end, r.dt, *r.metrics,
                                 r.initial, r.setup, r.disturbance,
                                 [&interrupts, &i](double) { interrupts.point(i++); });
        }
        return metrics_dict(run.metrics);
      },
      kSimulateMetricsDoc, "window"_a = py::none(), "band"_a = 0.01, "lookahead"_a = py::none());

  // One run of a campaign chunk (bindings/batch.cpp runs a list of them with the GIL
  // released): simulate_metrics()'s arguments parsed as simulate_metrics() parses them.
  def_closed_loop(m, "_batch_run", metrics_run,
                  "_batch_run(...) -> _BatchRun: simulate_metrics()'s arguments as one run of "
                  "_run_batch() (parsed and checked now; t_end, dt and the window when it runs).",
                  "window"_a = py::none(), "band"_a = 0.01, "lookahead"_a = py::none());

  py::class_<Snapshot>(m, "StepperSnapshot",
                       "A saved Stepper state: time t [s], the stacked state y = (x, y, psi, u, "
                       "v, r, z1, beta) (z1 = gamma [rad] or u_R [m/s]), the held "
                       "disturbance (X_ext, Y_ext, N_ext) and the controller's internal states "
                       "(controller, empty when stateless) with their names "
                       "(controller_names). Picklable.")
      .def(py::init(&make_snapshot), "t"_a, "y"_a, "disturbance"_a, "formulation"_a = py::none(),
           "controller"_a = py::none(), "controller_names"_a = py::none())
      .def_property_readonly(
          "controller", [](const Snapshot& s) { return to_numpy(s.controller); },
          "the controller's internal states (Controller.state_names), shape (state_size,)")
      .def_property_readonly("controller_names", &controller_names,
                             "the names of those states in the stepper that saved it (restore() "
                             "rejects a controller with other states), or () (unknown); not "
                             "compared by ==")
      .def_property_readonly(
          "formulation", &formulation_name,
          "\"sideslip\" or \"paper\": the formulation of the stepper that "
          "saved it (restore() rejects the other), or None (unknown); not compared by ==")
      .def_readonly("t", &Snapshot::t, "time [s]")
      .def_property_readonly(
          "y", [](const Snapshot& s) { return to_numpy(s.y); },
          "(x, y, psi, u, v, r, z1, beta), z1 = gamma [rad] or u_R [m/s]")
      .def_property_readonly(
          "disturbance", [](const Snapshot& s) { return to_numpy(s.disturbance); },
          "held disturbance (X_ext [N], Y_ext [N], N_ext [N m])")
      .def("__repr__",
           [](const Snapshot& s) {
             std::ostringstream os;
             os.precision(17);
             os << "StepperSnapshot(t=" << s.t << ", y=[";
             for (int i = 0; i < ClosedLoopStepper::kSize; ++i) os << (i ? ", " : "") << s.y[i];
             os << "], disturbance=[" << s.disturbance[0] << ", " << s.disturbance[1] << ", "
                << s.disturbance[2] << "]";
             if (!s.controller.empty()) {
               os << ", controller=[";
               for (std::size_t i = 0; i < s.controller.size(); ++i)
                 os << (i ? ", " : "") << s.controller[i];
               os << "]";
             }
             os << ", formulation="
                << (s.formulation ? "'" + to_string(*s.formulation) + "'" : std::string("None"))
                << ")";
             return os.str();
           })
      .def(
          "__eq__",
          [](const Snapshot& a, const Snapshot& b) {
            // The formulation is provenance (checked by restore), not part of the value.
            return a.t == b.t && a.y == b.y && a.disturbance == b.disturbance &&
                   a.controller == b.controller;
          },
          py::is_operator())
      .def(py::pickle(&snapshot_state, [](const py::tuple& state) {
        // 4 items: a snapshot pickled before controllers had internal states; 5: before
        // the state names were recorded.
        const std::size_t n = state.size() == 4 ? 4 : state.size() == 5 ? 5 : 6;
        const StateTuple t(state, n, "StepperSnapshot");
        std::optional<std::string> formulation;
        if (!t[3].is_none()) formulation = t.text(3, "formulation");
        return make_snapshot(t.number(0, "t"), py::reinterpret_borrow<py::object>(t[1]),
                             py::reinterpret_borrow<py::object>(t[2]), formulation,
                             n == 4 ? py::none() : py::reinterpret_borrow<py::object>(t[4]),
                             n < 6 ? py::none() : py::reinterpret_borrow<py::object>(t[5]));
      }));

  py::class_<PyStepper>(m, "Stepper", kStepperDoc,
                        py::custom_type_setup([](PyHeapTypeObject* heap_type) {
                          // The garbage collector sees the Python controller a Stepper holds
                          // (see PyStepper); no tp_clear: clearing the controller's side of a
                          // cycle frees the Stepper, which never holds a dangling pointer.
                          PyTypeObject* type = &heap_type->ht_type;
                          type->tp_flags |= Py_TPFLAGS_HAVE_GC;
                          type->tp_traverse = [](PyObject* self, visitproc visit, void* arg) {
                            Py_VISIT(Py_TYPE(self));
                            if (py::detail::is_holder_constructed(self)) {
                              const auto& s = py::cast<const PyStepper&>(py::handle(self));
                              Py_VISIT(s.controller_object().ptr());
                            }
                            return 0;
                          };
                        }))
      .def(py::init([](const VehicleParams& plant, std::shared_ptr<Path> path,
                       std::shared_ptr<Controller> controller, const py::object& initial_error,
                       const py::object& initial_velocity, const py::object& initial_state,
                       const py::object& disturbance, double rtol, double atol,
                       const std::string& method, const std::string& formulation, double t0,
                       std::optional<double> gamma0, std::optional<double> u_R0,
                       std::optional<double> stop_time, const py::object& current,
                       const py::object& known_current) {
             const InitialCondition ic =
                 parse_initial_condition(initial_error, initial_velocity, initial_state);
             Currents currents = parse_currents(current, known_current);
             const SimulationSetup setup =
                 make_setup(t0, formulation, gamma0, u_R0, rtol, atol, method, currents);
             auto st = std::make_unique<PyStepper>(
                 plant, std::move(path), std::move(controller), ic, setup,
                 to_disturbance(disturbance, "disturbance"), std::move(currents));
             if (stop_time)
               st->locked("Stepper()", [&](ClosedLoopStepper& c) { c.set_stop_time(*stop_time); });
             return st;
           }),
           "plant_params"_a, "path"_a, "controller"_a, "initial_error"_a = py::none(),
           "initial_velocity"_a = "rest", "initial_state"_a = py::none(),
           "disturbance"_a = py::none(), "rtol"_a = 1e-8, "atol"_a = 1e-10, "method"_a = "adams",
           "formulation"_a = "sideslip", py::kw_only(), "t0"_a = 0.0, "gamma0"_a = py::none(),
           "u_R0"_a = py::none(), "stop_time"_a = py::none(), "current"_a = py::none(),
           "known_current"_a = py::none())
      .def(
          "set_stop_time",
          [](PyStepper& s, double t) {
            s.locked("Stepper.set_stop_time", [t](ClosedLoopStepper& st) { st.set_stop_time(t); });
          },
          "t"_a,
          "Never integrate (nor evaluate the path, controller, disturbance or current) beyond "
          "t [s]; advance_to() past it raises ValueError. simulate() stops at its t_end, so a "
          "Stepper with stop_time=t_end advanced over the same grid gives identical numbers. "
          "Without a stop time the solver steps ahead of advance_to()'s target: set it to "
          "advance up to the end of a current with a limited time range (TabulatedCurrent, "
          "GaussMarkovCurrent.max_time).")
      .def(
          "advance_to",
          [](PyStepper& s, double t) {
            s.locked("Stepper.advance_to", [t](ClosedLoopStepper& st) { st.advance_to(t); });
          },
          "t"_a, "Integrate to time t [s] >= time (GIL released).")
      .def_property_readonly(
          "time",
          [](PyStepper& s) {
            return s.locked("Stepper.time", [](ClosedLoopStepper& st) { return st.time(); });
          },
          "current time [s]")
      .def_property_readonly(
          "state",
          [](PyStepper& s) {
            return to_numpy(
                s.locked("Stepper.state", [](ClosedLoopStepper& st) { return st.state(); }));
          },
          "vehicle state (x, y, psi, u, v, r) [m, m, rad, m/s, m/s, rad/s], shape (6,)")
      .def_property_readonly(
          "forces",
          [](PyStepper& s) {
            const Forces f =
                s.locked("Stepper.forces", [](ClosedLoopStepper& st) { return st.forces(); });
            return py::make_tuple(f.F_u, f.F_r);
          },
          "controller output (F_u [N], F_r [N m]) at the current time")
      .def_property_readonly(
          "reference",
          [](PyStepper& s) {
            return s.locked("Stepper.reference",
                            [](ClosedLoopStepper& st) { return st.sample().reference; });
          },
          "the ReferencePoint at the current time")
      .def_property_readonly(
          "errors",
          [](PyStepper& s) {
            return to_numpy(s.locked("Stepper.errors",
                                     [](ClosedLoopStepper& st) { return st.sample().errors; }));
          },
          "tracking errors (x_e, y_e, psi_e, u_e, v_e, r_e), psi_e wrapped, shape (6,)")
      .def_property_readonly(
          "disturbance",
          [](PyStepper& s) {
            return to_numpy(s.locked("Stepper.disturbance", [](ClosedLoopStepper& st) {
              return st.sample().disturbance;
            }));
          },
          "disturbance (X_ext [N], Y_ext [N], N_ext [N m]) at the current time, shape (3,)")
      .def_property_readonly(
          "controller_state",
          [](PyStepper& s) {
            const ClosedLoopStepper& st = s.stepper();
            const std::vector<double> xc =
                s.locked("Stepper.controller_state",
                         [](ClosedLoopStepper& c) { return c.controller_state(); });
            py::dict out;
            const auto names = st.controller()->state_names();
            for (std::size_t i = 0; i < names.size(); ++i) out[py::str(names[i])] = xc[i];
            return out;
          },
          "the controller's internal states at the current time, {name: value} (empty when "
          "the controller is stateless)")
      .def_property_readonly(
          "stats",
          [](PyStepper& s) {
            return stats_dict(
                s.locked("Stepper.stats", [](ClosedLoopStepper& st) { return st.stats(); }));
          },
          "solver counters (steps, rhs_evaluations, ..., restarts) so far")
      .def(
          "set_disturbance",
          [](PyStepper& s, const py::object& X, const py::object& Y, const py::object& N) {
            // One object: any disturbance form (a callable of t, an InertialForce, a
            // Disturbance, (X, Y, N) as one sequence).
            const bool number = py::isinstance<py::float_>(X) || py::isinstance<py::int_>(X);
            if (Y.is_none() && N.is_none() && !number) {
              const Disturbance d = to_disturbance(X, "disturbance");
              s.locked("Stepper.set_disturbance",
                       [&d](ClosedLoopStepper& st) { st.set_disturbance(d); });
              return;
            }
            if (PyCallable_Check(X.ptr()) || Y.is_none() || N.is_none())
              throw InvalidArgument("set_disturbance",
                                    "takes (X, Y, N) numbers or a single callable of t, "
                                    "InertialForce or Disturbance");
            const Vector3 d =
                to_fixed<3>(py::make_tuple(X, Y, N), "disturbance", "(X [N], Y [N], N [N m])");
            s.locked("Stepper.set_disturbance",
                     [&d](ClosedLoopStepper& st) { st.set_disturbance(d); });
          },
          "X"_a, "Y"_a = py::none(), "N"_a = py::none(),
          "Hold the disturbance (X_ext [N], Y_ext [N], N_ext [N m]) from now on (the solver "
          "is reinitialized only if it changes), or pass one callable of t [s] returning "
          "those three, one InertialForce (held in the inertial frame) or one Disturbance "
          "(body part plus InertialForce). It replaces the whole previous disturbance.")
      .def(
          "save",
          [](PyStepper& s) {
            return s.locked("Stepper.save", [](ClosedLoopStepper& st) { return st.save(); });
          },
          "A StepperSnapshot of the current time, state and held disturbance.")
      .def(
          "restore",
          [](PyStepper& s, const Snapshot& snap) {
            s.locked("Stepper.restore", [&snap](ClosedLoopStepper& st) { st.restore(snap); });
          },
          "snapshot"_a,
          "Continue from a StepperSnapshot (reinitializes the solver). The disturbance's "
          "held body-frame part becomes the snapshot's; a callable body part and the "
          "InertialForce are kept (the snapshot does not hold them).")
      .def("__reduce_ex__",
           [](const PyStepper&, const py::object&) -> py::object { refuse_copy(); })
      .def("__copy__", [](const PyStepper&) -> py::object { refuse_copy(); })
      .def("__deepcopy__", [](const PyStepper&, const py::object&) -> py::object { refuse_copy(); })
      .def_property_readonly("plant_params", &PyStepper::plant_params, "the plant's VehicleParams")
      .def_property_readonly("path", &PyStepper::path, "the Path")
      .def_property_readonly("controller", &PyStepper::controller, "the controller")
      .def_property_readonly(
          "current", [](const PyStepper& s) { return s.currents().plant; },
          "the current the plant feels (a Current; None: still water)")
      .def_property_readonly(
          "known_current", [](const PyStepper& s) { return s.currents().known; },
          "the current the reference and the controller are told (None: none; the same "
          "object as current for \"exact\")")
      .def_property_readonly(
          "formulation", [](const PyStepper& s) { return to_string(s.setup().formulation); },
          "\"sideslip\" or \"paper\"")
      .def("__repr__", [](PyStepper& s) {
        std::ostringstream os;
        os.precision(17);
        const SimulationSetup& setup = s.setup();
        const double t =
            s.locked("Stepper.__repr__", [](ClosedLoopStepper& st) { return st.time(); });
        os << "Stepper(" << s.plant_params().repr() << ", " << s.path()->repr() << ", "
           << s.controller()->repr() << ", formulation='" << to_string(setup.formulation)
           << "', t0=" << setup.t0 << ", gamma0=" << optional_repr(setup.reference_start.gamma0)
           << ", u_R0=" << optional_repr(setup.reference_start.u_R0)
           << ", rtol=" << setup.solver.rtol << ", atol=" << setup.solver.atol << ", method='"
           << to_string(setup.solver.method) << "'";
        if (s.currents().plant) os << ", current=" << s.currents().plant->repr();
        if (s.currents().known) os << ", known_current=" << s.currents().known->repr();
        os << "; time=" << t << ")";
        return os.str();
      });
}

}  // namespace auvtrack::python
