/// @file AUVClosedLoop.cpp
/// AUVClosedLoop (co-simulation): reference + controller + vehicle in one FMU, a thin
/// adapter over auvtrack::ClosedLoopStepper (the stepper simulate() is built on), so with
/// the same settings it gives the same numbers as auvtrack.simulate / Scenario.run.
///
///   parameters  vehicle (Table 1), rtol/atol, path, controller, initial condition
///               x_e0, y_e0, psi_e0 (pose error) and u0, v0, r0 (absolute velocities),
///               the ocean current current_* -> SimulationSetup::current (and
///               known_current, the same pointer, when current_known)
///   inputs      X_ext, Y_ext, N_ext (body frame) plus X_I, Y_I (inertial frame, an
///               InertialForce; the two add) -> ClosedLoopStepper::set_disturbance (held
///               over a step; the solver restarts only when a value changes)
///   outputs     x ... r, F_u, F_r, x_R ... r_R, x_e ... r_e, u_r, v_r, V_cx, V_cy
///               <- ClosedLoopStepper::sample(); controller_tau ... controller_beta_hat,
///               the line-of-sight controller's internal states, theta_hat_m11 ...
///               theta_hat_k_Y_I, the adaptive controller's estimates (0 for the others)
///               (functions of the state: no direct feedthrough from the inputs)
///   FMU state   ClosedLoopStepper::Snapshot (t, 8 states, disturbance, then the
///               controller's internal states: none for controllers 0 and 1, the 15
///               estimates for controller 5); the current
///               is a function of t and the parameters (a Gauss-Markov one of its seed)
#include "../common/signals.hpp"

namespace {

using namespace auvtrack;
using namespace auvtrack::fmu;
using fmi::Interface;

ModelInfo table() {
  ModelInfo m =
      common_table("AUVClosedLoop",
                   "Planar underactuated AUV tracking a reference path: reference generator, "
                   "inverse-dynamics controller and vehicle in closed loop");
  add_path_parameters(m);
  add_controller_parameters(m);
  const Vector3 e0 = paper_initial_error();
  m.add(real_parameter("x_e0", e0[0], "m", "Initial position error x - x_R"));
  m.add(real_parameter("y_e0", e0[1], "m", "Initial position error y - y_R"));
  m.add(real_parameter("psi_e0", e0[2], "rad", "Initial heading error psi - psi_R"));
  m.add(real_parameter("u0", 0.0, "m/s", "Initial surge velocity (0, 0, 0: at rest)"));
  m.add(real_parameter("v0", 0.0, "m/s", "Initial sway velocity"));
  m.add(real_parameter("r0", 0.0, "rad/s", "Initial yaw rate"));
  add_current_parameters(m);
  add_disturbance_inputs(m);
  add_inertial_force_inputs(m);
  add_state_outputs(m, "vehicle ");
  add_force_outputs(m, {});
  add_reference_outputs(m);
  add_error_outputs(m, false);
  add_water_outputs(m, true);
  add_controller_state_outputs(m, {});
  depend_initially_on_parameters(m);
  return m;
}

class ClosedLoop final : public fmi::Model {
 public:
  ClosedLoop(const Values& v, const Experiment& ex, Interface)
      : writer_(v.info(), true, true, true, true, true),
        path_(make_path(v)),
        stepper_(vehicle_params(v), path_, make_controller(v, vehicle_params(v), path_),
                 InitialCondition::from_pose_error(
                     Vector3(v.real("x_e0"), v.real("y_e0"), v.real("psi_e0")),
                     InitialCondition::Velocity::Given,
                     Vector3(v.real("u0"), v.real("v0"), v.real("r0"))),
                 setup(v, ex), read_disturbance_inputs(v)),
        states_(v.info(), *stepper_.controller()) {
    // As simulate() stops at t_end: never integrate past the experiment's stopTime.
    if (ex.stop_time_defined) stepper_.set_stop_time(ex.stop_time);
  }

  static SimulationSetup setup(const Values& v, const Experiment& ex) {
    SimulationSetup s = simulation_setup(v, ex);
    const Currents c = make_currents(v);
    s.current = c.plant;
    s.known_current = c.known;
    return s;
  }

  double time() const override { return stepper_.time(); }
  void update(Values& v) const override {
    const Sample s = stepper_.sample();
    writer_.write(s, v);
    states_.write(s.controller_state, v);
  }
  void do_step(const Values& v, double t) override {
    stepper_.set_disturbance(read_disturbance_inputs(v));  // restarts only on a change
    stepper_.advance_to(t);
  }
  std::vector<double> save() const override {
    const auto s = stepper_.save();
    std::vector<double> n{s.t};
    append(n, s.y);
    append(n, s.disturbance);
    n.insert(n.end(), s.controller.begin(), s.controller.end());
    return n;
  }
  void restore(const std::vector<double>& n) override {
    const auto n_c = static_cast<std::size_t>(stepper_.controller()->state_size());
    require_size(n, 1 + ClosedLoopStepper::kSize + 3 + n_c, "AUVClosedLoop");
    ClosedLoopStepper::Snapshot s;
    std::size_t pos = 0;
    s.t = n[pos++];
    take(n, pos, s.y);
    take(n, pos, s.disturbance);
    s.controller.assign(n.begin() + static_cast<long>(pos), n.end());
    stepper_.restore(s);
  }

 private:
  SampleWriter writer_;
  PathPtr path_;  ///< the reference's path, also the one a line-of-sight controller follows
  ClosedLoopStepper stepper_;
  ControllerStateWriter states_;
};

}  // namespace

const auvtrack::fmi::Definition& fmu_definition() {
  static const auto d = auvtrack::fmu::definition<ClosedLoop>(table());
  return d;
}
