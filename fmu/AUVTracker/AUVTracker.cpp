/// @file AUVTracker.cpp
/// AUVTracker (co-simulation): reference generator + controller fed with a measured
/// vehicle state, a thin adapter over auvtrack::TrackerStepper. Pair it with AUVPlant
/// (or your own vehicle model) to close the loop in a co-simulation master.
///
///   parameters  vehicle (Table 1: the controller's model, it builds the reference),
///               rtol/atol, path, controller
///   inputs      x, y, psi, u, v, r (measured state; default the paper scenario's initial
///               state)
///   outputs     F_u, F_r, x_R ... r_R, x_e ... r_e <- TrackerStepper::respond(measured):
///               direct feedthrough, fmi2GetReal after fmi2SetReal answers for the new
///               inputs at the current time. The reference state is integrated
///               internally by fmi2DoStep (it does not depend on the inputs).
///   FMU state   TrackerStepper::Snapshot (t, reference state)
#include "../common/signals.hpp"

namespace {

using namespace auvtrack;
using namespace auvtrack::fmu;
using fmi2::Interface;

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
  return m;
}

class Tracker final : public fmi2::Model {
 public:
  Tracker(const Values& v, const Experiment& ex, Interface)
      : writer_(v.info(), false, true, true, true),
        stepper_(make_path(v), make_controller(v, vehicle_params(v)), simulation_setup(v, ex)) {
    // As AUVClosedLoop: never integrate the reference past the experiment's stopTime.
    if (ex.stop_time_defined) stepper_.set_stop_time(ex.stop_time);
  }

  double time() const override { return stepper_.time(); }
  void update(Values& v) const override { writer_.write(stepper_.respond(read_state(v)), v); }
  void do_step(const Values&, double t) override { stepper_.advance_to(t); }
  std::vector<double> save() const override {
    const auto s = stepper_.save();
    std::vector<double> n{s.t};
    append(n, s.z);
    return n;
  }
  void restore(const std::vector<double>& n) override {
    require_size(n, 3, "AUVTracker");
    TrackerStepper::Snapshot s;
    std::size_t pos = 0;
    s.t = n[pos++];
    take(n, pos, s.z);
    stepper_.restore(s);
  }

 private:
  SampleWriter writer_;
  TrackerStepper stepper_;
};

}  // namespace

const auvtrack::fmi2::Definition& fmu_definition() {
  static const auto d = auvtrack::fmu::definition<Tracker>(table());
  return d;
}
