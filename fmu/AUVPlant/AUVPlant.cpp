/// @file AUVPlant.cpp
/// AUVPlant (co-simulation and model exchange): the vehicle alone (docs/theory.md#vehicle-model),
/// for coupling with your own controller. Co-simulation is a thin adapter over
/// auvtrack::PlantStepper; model exchange hands Vehicle::derivatives to the importer's
/// integrator. Any positive masses and non-negative drags are valid (m11 == m22 too).
///
///   parameters  vehicle (Table 1), rtol/atol (co-simulation), initial state x0 ... r0
///               (default: the paper scenario's, docs/paper.md#paper-scenario)
///   inputs      F_u, F_r, X_ext, Y_ext, N_ext (held over a co-simulation step)
///   states      x, y, psi, u, v, r (outputs), derivatives der(x) ... der(r)
///   FMU state   co-simulation: PlantStepper::Snapshot; model exchange: (t, state)
#include "../common/signals.hpp"

#include <auvtrack/errors.hpp>

namespace {

using namespace auvtrack;
using namespace auvtrack::fmu;
using fmi2::Interface;

ModelInfo table() {
  ModelInfo m = common_table("AUVPlant",
                             "Planar 3-DOF underactuated AUV (surge force and yaw torque in, "
                             "position, heading and body velocities out)",
                             true);
  const State s0 = paper_initial_state();
  const auto words = std::array<const char*, 6>{
      "Initial inertial x position", "Initial inertial y position", "Initial heading",
      "Initial surge velocity",      "Initial sway velocity",       "Initial yaw rate"};
  for (std::size_t i = 0; i < 6; ++i)
    m.add(real_parameter(std::string(kStateNames[i]) + "0", s0[static_cast<int>(i)], kStateUnits[i],
                         words[i]));
  m.add(real_input("F_u", 0.0, "N", "Surge force"));
  m.add(real_input("F_r", 0.0, "N.m", "Yaw torque"));
  add_disturbance_inputs(m);
  add_state_outputs(m, "", true);
  // The state derivatives (paper eq. 1-2) and what each one depends on.
  const std::array<std::vector<std::string>, 6> deps = {{{"psi", "u", "v"},
                                                         {"psi", "u", "v"},
                                                         {"r"},
                                                         {"u", "v", "r", "F_u", "X_ext"},
                                                         {"u", "v", "r", "Y_ext"},
                                                         {"u", "v", "r", "F_r", "N_ext"}}};
  const std::array<const char*, 6> der_units = {"m/s", "m/s", "rad/s", "m/s2", "m/s2", "rad/s2"};
  for (std::size_t i = 0; i < 6; ++i) {
    fmi2::Variable d;
    d.name = std::string("der(") + kStateNames[i] + ")";
    d.causality = fmi2::Causality::Local;
    d.variability = fmi2::Variability::Continuous;
    d.initial = fmi2::Initial::Calculated;
    d.unit = der_units[i];
    d.description = std::string("Time derivative of ") + kStateNames[i];
    d.dependencies = deps[i];
    d.derivative_of = kStateNames[i];
    m.add(d);
  }
  return m;
}

class Plant final : public fmi2::Model {
 public:
  Plant(const Values& v, const Experiment& ex, Interface kind)
      : vehicle_(vehicle_params(v)), t_(ex.start_time), x_(read_state(v, "0")) {
    detail::require_finite("startTime", t_);
    const auto& info = v.info();
    for (const char* n : kStateNames) state_vr_.push_back(info.vr(n));
    for (const char* n : kStateNames) der_vr_.push_back(info.vr(std::string("der(") + n + ")"));
    if (kind == Interface::CoSimulation) {
      stepper_ = std::make_unique<PlantStepper>(vehicle_.params(), x_, t_, solver_options(v, ex));
      stepper_->set_inputs(forces(v), read_disturbance(v));
    }
  }

  double time() const override { return stepper_ ? stepper_->time() : t_; }
  State state() const { return stepper_ ? stepper_->state() : x_; }

  void update(Values& v) const override {
    const State s = state();
    const State ds = vehicle_.derivatives(s, forces(v), read_disturbance(v));
    for (int i = 0; i < 6; ++i) {
      v[state_vr_[static_cast<std::size_t>(i)]] = s[i];
      v[der_vr_[static_cast<std::size_t>(i)]] = ds[i];
    }
  }

  void do_step(const Values& v, double t) override {
    stepper_->set_inputs(forces(v), read_disturbance(v));  // restarts only on a change
    stepper_->advance_to(t);
  }

  std::vector<double> save() const override {
    std::vector<double> n;
    if (stepper_) {
      const auto s = stepper_->save();
      n.push_back(s.t);
      append(n, s.state);
      n.push_back(s.forces.F_u);
      n.push_back(s.forces.F_r);
      append(n, s.disturbance);
    } else {
      n.push_back(t_);
      append(n, x_);
    }
    return n;
  }

  void restore(const std::vector<double>& n) override {
    std::size_t pos = 0;
    if (stepper_) {
      require_size(n, 12, "AUVPlant (co-simulation)");
      PlantStepper::Snapshot s;
      s.t = n[pos++];
      take(n, pos, s.state);
      s.forces.F_u = n[pos++];
      s.forces.F_r = n[pos++];
      take(n, pos, s.disturbance);
      stepper_->restore(s);
    } else {
      require_size(n, 7, "AUVPlant (model exchange)");
      t_ = n[pos++];
      take(n, pos, x_);
    }
  }

  // Model exchange: the importer integrates; we evaluate the vehicle equations.
  void set_time(double t) override { t_ = t; }
  void set_continuous_states(const double* x, std::size_t) override {
    x_ = Eigen::Map<const State>(x);
  }
  void get_continuous_states(double* x, std::size_t) const override {
    Eigen::Map<State> out(x);
    out = x_;
  }
  void get_derivatives(const Values& v, double* dx, std::size_t) const override {
    Eigen::Map<State> out(dx);
    out = vehicle_.derivatives(x_, forces(v), read_disturbance(v));
  }

 private:
  static Forces forces(const Values& v) { return Forces{v.real("F_u"), v.real("F_r")}; }

  Vehicle vehicle_;
  double t_;
  State x_;
  std::unique_ptr<PlantStepper> stepper_;
  std::vector<unsigned> state_vr_, der_vr_;
};

}  // namespace

const auvtrack::fmi2::Definition& fmu_definition() {
  static const auto d = auvtrack::fmu::definition<Plant>(table());
  return d;
}
