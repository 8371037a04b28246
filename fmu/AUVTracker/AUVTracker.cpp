/// @file AUVTracker.cpp
/// AUVTracker (co-simulation): reference generator + controller fed with a measured
/// vehicle state, a thin adapter over auvtrack::TrackerStepper. Pair it with AUVPlant
/// (or your own vehicle model) to close the loop in a co-simulation master.
///
///   parameters  vehicle (Table 1: the controller's model, it builds the reference),
///               rtol/atol, path, controller
///   inputs      x, y, psi, u, v, r (measured state; default the paper scenario's initial
///               state)
///   outputs     F_u, F_r, x_R ... r_R, x_e ... r_e, controller_tau ... controller_beta_hat
///               (the line-of-sight controller's internal states), theta_hat_m11 ...
///               theta_hat_k_Y_I (the adaptive controller's estimates); 0 for the others
///               <- TrackerStepper::respond(measured):
///               direct feedthrough, fmi2GetReal after fmi2SetReal answers for the new
///               inputs at the current time. The reference state is integrated
///               internally by fmi2DoStep (it does not depend on the inputs).
///               A controller with internal states (line-of-sight, adaptive) integrates
///               them with the reference, driven by the inputs held over the step
///               (TrackerStepper::set_measured_state, called with the inputs before each
///               step and each response); they start from the inputs at the start time,
///               and follow the inputs set there until the first step.
///   FMU state   TrackerStepper::Snapshot (t, reference state; with internal controller
///               states also those and the held measured state)
#include "../common/signals.hpp"

namespace {

using namespace auvtrack;
using namespace auvtrack::fmu;
using fmi::Interface;

ModelInfo table() {
  ModelInfo m =
      common_table("AUVTracker",
                   "Trajectory-tracking controller for a planar underactuated AUV: reference "
                   "generator and inverse-dynamics controller, measured state in, forces out");
  add_path_parameters(m);
  add_controller_parameters(m);
  const State s0 = paper_initial_state();
  const auto words =
      std::array<const char*, 6>{"Measured inertial x position",  "Measured inertial y position",
                                 "Measured heading (continuous)", "Measured surge velocity",
                                 "Measured sway velocity",        "Measured yaw rate"};
  for (std::size_t i = 0; i < 6; ++i)
    m.add(real_input(kStateNames[i], s0[static_cast<int>(i)], kStateUnits[i], words[i]));
  add_force_outputs(m, {kStateNames.begin(), kStateNames.end()});
  add_reference_outputs(m);
  add_error_outputs(m, true);
  // At the start time the internal states follow the inputs (before the first step).
  add_controller_state_outputs(m, {kStateNames.begin(), kStateNames.end()});
  depend_initially_on_parameters(m);
  return m;
}

class Tracker final : public fmi::Model {
 public:
  Tracker(const Values& v, const Experiment& ex, Interface)
      : writer_(v.info(), false, true, true, true),
        path_(make_path(v)),
        controller_(make_controller(v, vehicle_params(v), path_)),
        n_c_(static_cast<std::size_t>(controller_->state_size())),
        t0_(ex.start_time),
        states_(v.info(), *controller_),
        stepper_(path_, controller_, simulation_setup(v, ex)) {
    // As AUVClosedLoop: never integrate the reference past the experiment's stopTime.
    if (ex.stop_time_defined) stepper_.set_stop_time(ex.stop_time);
    stepper_.set_measured_state(read_state(v));  // the internal states' start (if any)
  }

  double time() const override { return stepper_.time(); }
  void update(Values& v) const override {
    const State measured = read_state(v);
    hold(measured);
    const Sample s = stepper_.respond(measured);
    writer_.write(s, v);
    states_.write(s.controller_state, v);
  }
  void do_step(const Values& v, double t) override {
    hold(read_state(v));
    stepper_.advance_to(t);
  }
  std::vector<double> save() const override {
    const auto s = stepper_.save();
    std::vector<double> n{s.t};
    append(n, s.z);
    if (n_c_ > 0) {
      n.insert(n.end(), s.controller.begin(), s.controller.end());
      append(n, *s.measured);  // held since construction
    }
    return n;
  }
  void restore(const std::vector<double>& n) override {
    require_size(n, 3 + (n_c_ > 0 ? n_c_ + 6 : 0), "AUVTracker");
    TrackerStepper::Snapshot s;
    std::size_t pos = 0;
    s.t = n[pos++];
    take(n, pos, s.z);
    if (n_c_ > 0) {
      s.controller.assign(n.begin() + static_cast<long>(pos),
                          n.begin() + static_cast<long>(pos + n_c_));
      pos += n_c_;
      State measured;
      take(n, pos, measured);
      s.measured = measured;
    }
    stepper_.restore(s);
  }

 private:
  /// Hold the measured state (the inputs) for the controller's internal states. At the
  /// start time, before the first step, a new measurement also restarts them from it, as
  /// a tracker started with that measurement would.
  void hold(const State& measured) const {
    if (n_c_ == 0) return;  // stateless: nothing is held
    const TrackerStepper::Snapshot s = stepper_.save();
    if (s.t == t0_ && s.measured && *s.measured != measured) {
      TrackerStepper::Snapshot start = s;
      start.controller.assign(n_c_, 0.0);
      controller_->initial_state(s.t, measured, stepper_.reference(), start.controller.data());
      start.measured = measured;
      stepper_.restore(start);
    } else {
      stepper_.set_measured_state(measured);  // reinitializes the solver only on a change
    }
  }

  SampleWriter writer_;
  PathPtr path_;  ///< the reference's path, also the one a line-of-sight controller follows
  ControllerPtr controller_;
  std::size_t n_c_;  ///< the controller's internal states (0: stateless)
  double t0_;        ///< the experiment's start time
  ControllerStateWriter states_;
  /// mutable: update() holds the inputs as the measured state before responding (the
  /// outputs stay a function of the time, the internal state and the inputs).
  mutable TrackerStepper stepper_;
};

}  // namespace

const auvtrack::fmi::Definition& fmu_definition() {
  static const auto d = auvtrack::fmu::definition<Tracker>(table());
  return d;
}
