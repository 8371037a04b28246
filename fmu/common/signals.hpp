#pragma once
/// @file signals.hpp
/// The variable blocks the three auvtrack FMUs share (docs/theory.md#fmus), each
/// defined once: table rows (names, defaults, units, descriptions) and how their values
/// become core objects (VehicleParams, Path, Controller, SolverOptions) or are filled from
/// a core Sample. Defaults come from the core where it has them (VehicleParams::paper(),
/// the Circle/FigureEight/StraightLine default arguments).

#include "model.hpp"

#include <auvtrack/controller.hpp>
#include <auvtrack/current.hpp>
#include <auvtrack/path.hpp>
#include <auvtrack/simulator.hpp>
#include <auvtrack/vehicle.hpp>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace auvtrack::fmu {

using fmi::Experiment;
using fmi::ModelInfo;
using fmi::Values;

/// The six state signals in order: x, y, psi, u, v, r, and their units in FMI form.
extern const std::array<const char*, 6> kStateNames;
extern const std::array<const char*, 6> kStateUnits;
/// A unit of the signal table (signals.hpp) in the FMI unit syntax: "N m" -> "N.m",
/// "m/s^2" -> "m/s2".
std::string fmi_unit(const std::string& unit);
/// "x_R" ... "r_R" and "x_e" ... "r_e".
std::array<std::string, 6> suffixed(const char* suffix);

/// The paper scenario's initial error (x_e, y_e, psi_e) = (0.5 m, 1 m, 1 rad), vehicle at rest.
Vector3 paper_initial_error();
/// Its absolute initial state on the default circle: (0.5, 11, 0.9785949122665, 0, 0, 0).
State paper_initial_state();

/// A table with the head every auvtrack FMU shares: name, description, version,
/// co-simulation (plus model exchange if asked), the vehicle and the solver parameters.
ModelInfo common_table(std::string name, std::string description, bool model_exchange = false);

/// The Definition of an FMU whose Model class is built as M(values, experiment, kind).
template <class M>
fmi::Definition definition(ModelInfo info) {
  return {std::move(info), [](const Values& v, const Experiment& ex, fmi::Interface kind) {
            return std::unique_ptr<fmi::Model>(std::make_unique<M>(v, ex, kind));
          }};
}

/// Direct dependencies by variable name (ModelStructure).
using Dependencies = std::map<std::string, std::vector<std::string>>;

// ---- table rows
fmi::Variable real_parameter(std::string name, double start, std::string unit,
                             std::string description);
fmi::Variable integer_parameter(std::string name, int start, std::string description);
/// A choice among the items of the enumeration type `type` (enumeration_types()).
fmi::Variable enumeration_parameter(std::string name, std::string type, int start,
                                    std::string description);
/// `v` with min = `min` (the core checks >= min).
fmi::Variable at_least(fmi::Variable v, double min);
/// The min of a value the core requires > 0: FMI bounds are inclusive, so the smallest
/// normal double stands for "> 0".
constexpr double kPositiveMin = 2.2250738585072014e-308;
/// `v` with min = kPositiveMin (the core checks > 0).
fmi::Variable positive(fmi::Variable v);
/// PathType, Controller, Formulation, Method, CurrentModel: the choices of the FMUs.
const std::vector<fmi::EnumerationType>& enumeration_types();
fmi::Variable boolean_parameter(std::string name, bool start, std::string description);
fmi::Variable string_parameter(std::string name, std::string start, std::string description);
fmi::Variable real_input(std::string name, double start, std::string unit, std::string description);
fmi::Variable real_output(std::string name, std::string unit, std::string description,
                          std::vector<std::string> dependencies);

/// m11, m22, m33, Xu, Xuu, Yv, Yvv, Nr, Nrr (Table 1) and rtol, atol.
void add_vehicle_parameters(ModelInfo& info);
void add_solver_parameters(ModelInfo& info);
/// path_type, path_radius, path_rate, path_amplitude, path_phase, path_speed, path_heading,
/// path_x0, path_y0, waypoints, waypoint_closed, waypoint_degree.
void add_path_parameters(ModelInfo& info);
/// controller, kp, kd, lookahead, F_u_max, F_r_max, the line-of-sight controllers'
/// lookahead_distance, U_d and gains (LOSGains: omega_f ... k_tau), and the adaptive
/// controller's adaptive_gamma_scale, theta_min_<name>, theta_max_<name>.
void add_controller_parameters(ModelInfo& info);
/// X_ext, Y_ext, N_ext (body-frame disturbance inputs, default 0).
void add_disturbance_inputs(ModelInfo& info);
/// X_I, Y_I (a force fixed in the inertial frame, InertialForce; default 0), added to the
/// body-frame inputs (read_disturbance_inputs).
void add_inertial_force_inputs(ModelInfo& info);
/// current_model, current_speed, current_direction, current_gm_mu_speed,
/// current_gm_sigma_speed, current_gm_mu_direction, current_gm_sigma_direction,
/// current_gm_speed_min, current_gm_speed_max, current_gm_sample_interval, current_seed,
/// current_known (docs/theory.md#ocean-current).
void add_current_parameters(ModelInfo& info);
/// V_cx, V_cy (the current felt by the vehicle, inputs held over a step, default 0).
void add_current_inputs(ModelInfo& info);
/// Outputs u_r, v_r (velocities relative to the water) and V_cx, V_cy (the current felt),
/// from the signal table, with their direct dependencies by name.
void add_water_outputs(ModelInfo& info, bool with_current, const Dependencies& dependencies = {});
/// Outputs x, y, psi, u, v, r (descriptions prefixed with `prefix`, e.g. "vehicle "; their
/// direct dependencies by name in `dependencies`, none where it has no entry);
/// F_u, F_r; x_R ... r_R; x_e ... r_e: units and descriptions from the signal table. `dependencies`
/// lists the direct dependencies of F_u, F_r; the errors x_e ... r_e depend on x ... r when
/// `errors_depend_on_state`.
void add_state_outputs(ModelInfo& info, const std::string& prefix,
                       const Dependencies& dependencies = {});
void add_force_outputs(ModelInfo& info, const std::vector<std::string>& dependencies);
/// Outputs for every controller's internal states, one family per controller kind:
/// controller_<name> for the line-of-sight controllers (the union of
/// LOSController::state_names() over the modes: tau, psi_f, r_f, r_f_dot, z_psi, z_u,
/// y_int, beta_hat) and theta_hat_<name> for the adaptive inverse-dynamics estimates
/// (AdaptiveInverseDynamicsController::theta_names()); 0 where the selected controller has
/// no such state.
void add_controller_state_outputs(ModelInfo& info, const std::vector<std::string>& dependencies);
void add_reference_outputs(ModelInfo& info);
/// psi_e is wrapped to (-pi, pi]: declared discrete (docs/fmu.md#modeldescription).
void add_error_outputs(ModelInfo& info, bool errors_depend_on_state);
/// Every output depends at the start time (InitialUnknowns) on the parameters other than
/// the solver's (rtol, atol, method), besides the inputs among its dependencies; the
/// reference outputs x_R ... r_R not on the controller's parameters nor on the initial
/// condition (x_e0 ... r0).
void depend_initially_on_parameters(ModelInfo& info);

// ---- values -> core objects (throw InvalidArgument naming the FMU parameter)
VehicleParams vehicle_params(const Values& v);
SolverOptions solver_options(const Values& v, const Experiment& ex);
SimulationSetup simulation_setup(const Values& v, const Experiment& ex);
PathPtr make_path(const Values& v);
/// The points of a `waypoints` string "x1,y1;x2,y2;..." (blanks around the numbers are
/// allowed); throws InvalidArgument("waypoints", ...) naming the offending item.
WaypointPath::Waypoints parse_waypoints(const std::string& text);
/// The controller of the controller_* parameters; a line-of-sight one follows `path`.
/// Parameters of the controllers not selected are neither used nor checked.
ControllerPtr make_controller(const Values& v, const VehicleParams& params, const PathPtr& path);
/// The six values named x, y, psi, u, v, r (+ suffix, e.g. "0" for x0 ... r0).
State read_state(const Values& v, const std::string& suffix = "");
Vector3 read_disturbance(const Values& v);
/// The disturbance of the inputs: the held body-frame (X_ext, Y_ext, N_ext) plus the
/// InertialForce (X_I, Y_I) when that is non-zero (docs/theory.md#disturbances).
Disturbance read_disturbance_inputs(const Values& v);
/// The inputs V_cx, V_cy [m/s].
Vector2 read_current_input(const Values& v);
/// The plant's current and the known one (SimulationSetup::current / known_current) of
/// the current_* parameters: null for current_model 0; for current_known the same pointer.
/// Throws InvalidArgument naming the FMU parameter.
struct Currents {
  CurrentPtr plant, known;
};
Currents make_currents(const Values& v);

/// Writes the parts of a core Sample that a table declares as outputs.
class SampleWriter {
 public:
  /// `water`: the outputs u_r, v_r, V_cx, V_cy (Sample::relative_velocity, current).
  SampleWriter(const ModelInfo& info, bool state, bool forces, bool reference, bool errors,
               bool water = false);
  void write(const Sample& s, Values& v) const;

 private:
  std::vector<unsigned> state_, forces_, reference_, errors_, water_;
};

/// Writes a controller's internal states to the outputs controller_<name>.
class ControllerStateWriter {
 public:
  ControllerStateWriter(const ModelInfo& info, const Controller& controller);
  /// `states`: Controller::state_names() order (Sample::controller_state).
  void write(const std::vector<double>& states, Values& v) const;

 private:
  std::vector<unsigned> all_, mine_;  ///< every such output; the controller's, in order
};

/// Flatten / unflatten fixed-size Eigen vectors into FMU-state numbers.
template <class Vec>
void append(std::vector<double>& out, const Vec& v) {
  for (int i = 0; i < v.size(); ++i) out.push_back(v[i]);
}
template <class Vec>
void take(const std::vector<double>& in, std::size_t& pos, Vec& v) {
  for (int i = 0; i < v.size(); ++i) v[i] = in.at(pos++);
}
/// Throws CallError-like std::invalid_argument unless `n` numbers were given.
void require_size(const std::vector<double>& numbers, std::size_t n, const char* model);

}  // namespace auvtrack::fmu
