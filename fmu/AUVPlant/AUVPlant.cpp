/// @file AUVPlant.cpp
/// AUVPlant (co-simulation and model exchange): the vehicle alone (docs/theory.md#vehicle-model),
/// for coupling with your own controller, in an optional current
/// (docs/theory.md#ocean-current). Co-simulation is a thin adapter over
/// auvtrack::PlantStepper; model exchange hands Vehicle::derivatives_in_current to the
/// importer's integrator. Any positive masses and non-negative drags are valid (m11 == m22
/// too).
///
///   parameters  vehicle (Table 1), rtol/atol (co-simulation), initial state x0 ... r0 over
///               ground (default: the paper scenario's, docs/paper.md#paper-scenario)
///   inputs      F_u, F_r, X_ext, Y_ext, N_ext, X_I, Y_I, V_cx, V_cy (held over a
///               co-simulation step; the body-frame disturbance plus the inertial-frame
///               force (X_I, Y_I) -> PlantStepper::set_inputs, the current
///               V_c = (V_cx, V_cy) -> PlantStepper::set_current)
///   states      the relative state x, y, psi, u_r, v_r, r (the integrated one), derivatives
///               der(x) ... der(r); outputs x, y, psi, u, v, r over ground and u_r, v_r
///   FMU state   co-simulation: PlantStepper::Snapshot (with the held current and
///               inertial force); model
///               exchange: (t, relative state)
#include "../common/signals.hpp"

#include <auvtrack/errors.hpp>

namespace {

using namespace auvtrack;
using namespace auvtrack::fmu;
using fmi::Interface;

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
  add_inertial_force_inputs(m);
  add_current_inputs(m);
  // Outputs over ground: x, y, psi, r are states; u, v = (u_r, v_r) + R(psi)^T V_c.
  const std::vector<std::string> over_ground = {"psi", "u_r", "v_r", "V_cx", "V_cy"};
  add_state_outputs(m, "",
                    {{"x", {"x"}},
                     {"y", {"y"}},
                     {"psi", {"psi"}},
                     {"u", over_ground},
                     {"v", over_ground},
                     {"r", {"r"}}});
  add_water_outputs(m, false, {{"u_r", {"u_r"}}, {"v_r", {"v_r"}}});
  // The derivatives of the relative state (docs/theory.md#ocean-current) and their
  // dependencies.
  const std::array<const char*, 6> states = {"x", "y", "psi", "u_r", "v_r", "r"};
  const std::array<std::vector<std::string>, 6> deps = {
      {{"psi", "u_r", "v_r", "V_cx"},
       {"psi", "u_r", "v_r", "V_cy"},
       {"r"},
       {"psi", "u_r", "v_r", "r", "F_u", "X_ext", "X_I", "Y_I"},
       {"psi", "u_r", "v_r", "r", "Y_ext", "X_I", "Y_I"},
       {"u_r", "v_r", "r", "F_r", "N_ext"}}};
  const std::array<const char*, 6> der_units = {"m/s", "m/s", "rad/s", "m/s2", "m/s2", "rad/s2"};
  for (std::size_t i = 0; i < 6; ++i) {
    fmi::Variable d;
    d.name = std::string("der(") + states[i] + ")";
    d.causality = fmi::Causality::Local;
    d.variability = fmi::Variability::Continuous;
    d.initial = fmi::Initial::Calculated;
    d.unit = der_units[i];
    d.description = std::string("Time derivative of ") + states[i];
    d.dependencies = deps[i];
    d.derivative_of = states[i];
    // At the start time: the states' start values (below) and the vehicle parameters.
    d.initial_dependencies = {"m11", "m22", "m33", "Xu", "Xuu", "Yv", "Yvv", "Nr", "Nrr"};
    m.add(d);
  }
  // The integrated relative state starts from x0 ... r0 over ground less the current.
  m.set_initial_dependencies("x", {"x0"});
  m.set_initial_dependencies("y", {"y0"});
  m.set_initial_dependencies("psi", {"psi0"});
  m.set_initial_dependencies("u_r", {"u0", "psi0", "V_cx", "V_cy"});
  m.set_initial_dependencies("v_r", {"v0", "psi0", "V_cx", "V_cy"});
  m.set_initial_dependencies("r", {"r0"});
  return m;
}

class Plant final : public fmi::Model {
 public:
  Plant(const Values& v, const Experiment& ex, Interface kind)
      : vehicle_(vehicle_params(v)), t_(ex.start_time) {
    detail::require_finite("startTime", t_);
    const State s0 = read_state(v, "0");  // over ground
    const Vector2 V_c = read_current_input(v);
    const auto& info = v.info();
    for (const char* n : kStateNames) state_vr_.push_back(info.vr(n));
    for (const char* n : {"u_r", "v_r"}) relative_vr_.push_back(info.vr(n));
    for (unsigned d : info.derivatives()) der_vr_.push_back(d);
    if (kind == Interface::CoSimulation) {
      stepper_ = std::make_unique<PlantStepper>(vehicle_.params(), s0, t_, solver_options(v, ex));
      stepper_->set_inputs(forces(v), read_disturbance_inputs(v));
      stepper_->set_current(V_c);
      stepper_->set_state(s0);  // over ground in the current: u_r(0) = u0 - u_c(0)
    } else {
      x_ = relative_state(s0, V_c);
    }
  }

  double time() const override { return stepper_ ? stepper_->time() : t_; }
  /// The integrated relative state (x, y, psi, u_r, v_r, r).
  const State& relative() const { return stepper_ ? stepper_->relative_state() : x_; }

  void update(Values& v) const override {
    // With the inputs in `v` (a current set since the last step acts on u, v at once: the
    // relative velocities are the continuous states).
    const State& s_r = relative();
    const State s = over_ground_state(s_r, read_current_input(v));
    const State ds = relative_derivatives(s_r, v);
    for (int i = 0; i < 6; ++i) {
      v[state_vr_[static_cast<std::size_t>(i)]] = s[i];
      v[der_vr_[static_cast<std::size_t>(i)]] = ds[i];
    }
    v[relative_vr_[0]] = s_r[3];
    v[relative_vr_[1]] = s_r[4];
  }

  void do_step(const Values& v, double t) override {
    // Each restarts the solver only on a change.
    stepper_->set_inputs(forces(v), read_disturbance_inputs(v));
    stepper_->set_current(read_current_input(v));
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
      append(n, s.current);
      n.push_back(s.inertial.X);
      n.push_back(s.inertial.Y);
    } else {
      n.push_back(t_);
      append(n, x_);
    }
    return n;
  }

  void restore(const std::vector<double>& n) override {
    std::size_t pos = 0;
    if (stepper_) {
      require_size(n, 16, "AUVPlant (co-simulation)");
      PlantStepper::Snapshot s;
      s.t = n[pos++];
      take(n, pos, s.state);
      s.forces.F_u = n[pos++];
      s.forces.F_r = n[pos++];
      take(n, pos, s.disturbance);
      take(n, pos, s.current);
      s.inertial.X = n[pos++];
      s.inertial.Y = n[pos++];
      stepper_->restore(s);
    } else {
      require_size(n, 7, "AUVPlant (model exchange)");
      t_ = n[pos++];
      take(n, pos, x_);
    }
  }

  // Model exchange: the importer integrates the relative state; we evaluate its equations.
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
    out = relative_derivatives(x_, v);
  }

 private:
  static Forces forces(const Values& v) { return Forces{v.real("F_u"), v.real("F_r")}; }
  /// d/dt of the relative state with the inputs in `v` (the held current: V_c' = 0).
  State relative_derivatives(const State& s_r, const Values& v) const {
    return vehicle_.derivatives_in_current(
        s_r, forces(v), read_disturbance_inputs(v).at(t_, s_r[2]), read_current_input(v));
  }

  Vehicle vehicle_;
  double t_;
  State x_ = State::Zero();  ///< model exchange: the relative state
  std::unique_ptr<PlantStepper> stepper_;
  std::vector<unsigned> state_vr_, relative_vr_, der_vr_;
};

}  // namespace

const auvtrack::fmi::Definition& fmu_definition() {
  static const auto d = auvtrack::fmu::definition<Plant>(table());
  return d;
}
