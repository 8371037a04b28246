/// @file signals.cpp
/// Shared variable blocks of the auvtrack FMUs and their mapping onto the core.
#include "signals.hpp"

#include <auvtrack/adaptive.hpp>
#include <auvtrack/errors.hpp>
#include <auvtrack/los.hpp>
#include <auvtrack/reference.hpp>
#include <auvtrack/scenario.hpp>
#include <auvtrack/signals.hpp>
#include <auvtrack/version.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>

namespace auvtrack::fmu {

using fmi::Causality;
using fmi::Initial;
using fmi::Type;
using fmi::Variability;
using fmi::Variable;

const std::array<const char*, 6> kStateNames = {"x", "y", "psi", "u", "v", "r"};
const std::array<const char*, 6> kStateUnits = [] {
  std::array<const char*, 6> units{};
  for (std::size_t i = 0; i < 6; ++i) units[i] = sample_signal(kStateNames[i]).unit;
  return units;
}();

std::string fmi_unit(const std::string& unit) {
  std::string out;
  for (char c : unit) {
    if (c == ' ')
      out += '.';  // "N m" -> "N.m"
    else if (c != '^')
      out += c;  // "m/s^2" -> "m/s2"
  }
  return out;
}

namespace {
/// A table description as an FMU description: first letter upper case.
std::string sentence(std::string text) {
  if (!text.empty() && text[0] >= 'a' && text[0] <= 'z') text[0] = char(text[0] - 'a' + 'A');
  return text;
}

/// An output taking its unit and description from the signal table.
Variable table_output(const std::string& name, const char* unit, const char* description,
                      std::vector<std::string> dependencies, const std::string& prefix = "") {
  return real_output(name, fmi_unit(unit), sentence(prefix + description), std::move(dependencies));
}
}  // namespace

std::array<std::string, 6> suffixed(const char* suffix) {
  std::array<std::string, 6> out;
  for (std::size_t i = 0; i < 6; ++i) out[i] = std::string(kStateNames[i]) + suffix;
  return out;
}

Vector3 paper_initial_error() { return paper_scenario().initial_error; }

State paper_initial_state() {
  const ReferenceModel reference(VehicleParams::paper(), std::make_shared<Circle>());
  const ReferencePoint p = reference.evaluate(0.0, reference.initial_state(0.0));
  return InitialCondition::from_pose_error(paper_initial_error()).resolve(p);
}

namespace {
Variable make(std::string name, Causality causality, Initial initial, std::optional<double> start,
              std::string unit, std::string description) {
  Variable v;
  v.name = std::move(name);
  v.causality = causality;
  v.variability = causality == Causality::Parameter ? Variability::Fixed : Variability::Continuous;
  v.initial = initial;
  v.start = start;
  v.unit = std::move(unit);
  v.description = std::move(description);
  return v;
}
}  // namespace

Variable real_parameter(std::string name, double start, std::string unit, std::string description) {
  return make(std::move(name), Causality::Parameter, Initial::Exact, start, std::move(unit),
              std::move(description));
}

Variable enumeration_parameter(std::string name, std::string type, int start,
                               std::string description) {
  Variable v = real_parameter(std::move(name), start, "", std::move(description));
  v.type = Type::Enumeration;
  v.declared_type = std::move(type);
  return v;
}

Variable at_least(Variable v, double min) {
  v.min = min;
  return v;
}

Variable positive(Variable v) { return at_least(std::move(v), kPositiveMin); }

Variable integer_parameter(std::string name, int start, std::string description) {
  Variable v = real_parameter(std::move(name), start, "", std::move(description));
  v.type = Type::Integer;
  return v;
}

Variable boolean_parameter(std::string name, bool start, std::string description) {
  Variable v = real_parameter(std::move(name), start ? 1.0 : 0.0, "", std::move(description));
  v.type = Type::Boolean;
  return v;
}

Variable string_parameter(std::string name, std::string start, std::string description) {
  Variable v = make(std::move(name), Causality::Parameter, Initial::Exact, std::nullopt, "",
                    std::move(description));
  v.type = Type::String;
  v.string_start = std::move(start);
  return v;
}

Variable real_input(std::string name, double start, std::string unit, std::string description) {
  return make(std::move(name), Causality::Input, Initial::None, start, std::move(unit),
              std::move(description));
}

Variable real_output(std::string name, std::string unit, std::string description,
                     std::vector<std::string> dependencies) {
  Variable v = make(std::move(name), Causality::Output, Initial::Calculated, std::nullopt,
                    std::move(unit), std::move(description));
  v.dependencies = std::move(dependencies);
  return v;
}

const std::vector<fmi::EnumerationType>& enumeration_types() {
  static const std::vector<fmi::EnumerationType> types = {
      {"PathType",
       "The reference path",
       {{"circle", "Circle (path_radius, path_rate, path_phase, centre path_x0, path_y0)"},
        {"straight_line", "Straight line (path_heading, path_speed, start path_x0, path_y0)"},
        {"figure_eight", "Figure-eight (path_amplitude, path_rate, path_phase)"},
        {"waypoints",
         "Spline through the waypoints (path_speed, waypoint_closed, waypoint_degree)"}}},
      {"Controller",
       "The trajectory-tracking controller",
       {{"look_ahead", "Look-ahead inverse dynamics"},
        {"paper", "Paper-literal inverse dynamics"},
        {"los", "Line-of-sight guidance"},
        {"integral_los", "Integral line-of-sight guidance"},
        {"adaptive_los", "Adaptive line-of-sight guidance"},
        {"adaptive", "Adaptive inverse dynamics"}}},
      {"Formulation",
       "The reference generator's formulation (docs/theory.md#reference-generator)",
       {{"sideslip", "Side-slip formulation (the default of simulate)"},
        {"paper", "The paper's literal formulation"}}},
      {"Method",
       "The CVODE linear multistep method",
       {{"adams", "Adams-Moulton (non-stiff)"},
        {"bdf", "Backward differentiation formulas (stiff)"}}},
      {"CurrentModel",
       "The ocean current",
       {{"none", "Still water"},
        {"constant", "Constant current (current_speed, current_direction)"},
        {"gauss_markov", "Gauss-Markov current (current_gm_*, current_seed)"}}},
  };
  return types;
}

ModelInfo common_table(std::string name, std::string description, bool model_exchange) {
  ModelInfo m;
  m.enumerations = enumeration_types();
  m.model_name = std::move(name);
  m.description = std::move(description);
  m.version = auvtrack::version;
  m.co_simulation = true;
  m.model_exchange = model_exchange;
  m.default_experiment.step_size = paper_scenario().dt;
  m.default_experiment.tolerance = paper_scenario().rtol;
  add_vehicle_parameters(m);
  add_solver_parameters(m);
  return m;
}

void add_vehicle_parameters(ModelInfo& info) {
  const VehicleParams p = VehicleParams::paper();
  info.add(positive(real_parameter("m11", p.m11, "kg", "Surge mass m - X_udot")));
  info.add(positive(real_parameter("m22", p.m22, "kg", "Sway mass m - Y_vdot")));
  info.add(positive(real_parameter("m33", p.m33, "kg.m2", "Yaw inertia Iz - N_rdot")));
  info.add(at_least(real_parameter("Xu", p.Xu, "kg/s", "Linear surge drag X_u"), 0.0));
  info.add(at_least(real_parameter("Xuu", p.Xuu, "kg/m", "Quadratic surge drag X_u|u|"), 0.0));
  info.add(at_least(real_parameter("Yv", p.Yv, "kg/s", "Linear sway drag Y_v"), 0.0));
  info.add(at_least(real_parameter("Yvv", p.Yvv, "kg/m", "Quadratic sway drag Y_v|v|"), 0.0));
  info.add(at_least(real_parameter("Nr", p.Nr, "kg.m2/s", "Linear yaw drag N_r"), 0.0));
  info.add(at_least(real_parameter("Nrr", p.Nrr, "kg.m2", "Quadratic yaw drag N_r|r|"), 0.0));
}

void add_solver_parameters(ModelInfo& info) {
  const PaperScenario& o = paper_scenario();
  info.add(positive(real_parameter("rtol", o.rtol, "",
                                   "CVODE relative tolerance (used unless fmi2SetupExperiment "
                                   "or fmi3EnterInitializationMode defines a tolerance)")));
  info.add(positive(real_parameter("atol", o.atol, "", "CVODE absolute tolerance")));
  info.add(enumeration_parameter("method", "Method", 0,
                                 "CVODE method: 0 adams (Adams-Moulton), 1 bdf (co-simulation)"));
}

namespace {
/// A lawnmower survey of five legs, 40 m long and 20 m apart.
constexpr const char* kDefaultWaypoints = "0,0;40,0;40,20;0,20;0,40;40,40";
}  // namespace

void add_path_parameters(ModelInfo& info) {
  const Circle circle;
  const FigureEight eight;
  const StraightLine line;
  info.add(enumeration_parameter("path_type", "PathType", 0,
                                 "Path: 0 circle, 1 straight line, 2 figure-eight, 3 waypoints"));
  info.add(positive(real_parameter("path_radius", circle.radius(), "m", "Circle radius")));
  info.add(real_parameter("path_rate", circle.rate(), "rad/s",
                          "Circle / figure-eight rate, theta = rate t + phase (negative "
                          "reverses the direction; 0 is invalid)"));
  info.add(
      positive(real_parameter("path_amplitude", eight.amplitude(), "m", "Figure-eight amplitude")));
  info.add(real_parameter("path_phase", circle.phase(), "rad", "Circle / figure-eight phase"));
  info.add(positive(real_parameter("path_speed", line.speed(), "m/s",
                                   "Speed along the path (straight line, waypoints)")));
  info.add(real_parameter("path_heading", line.heading(), "rad", "Straight-line heading"));
  info.add(real_parameter("path_x0", circle.center().x(), "m",
                          "Centre (circle, figure-eight) or start (line), x"));
  info.add(real_parameter("path_y0", circle.center().y(), "m",
                          "Centre (circle, figure-eight) or start (line), y"));
  info.add(string_parameter("waypoints", kDefaultWaypoints,
                            "Waypoints \"x1,y1;x2,y2;...\" [m] (path_type 3; at least 2 points, "
                            "3 when closed)"));
  info.add(boolean_parameter("waypoint_closed", false,
                             "Waypoint path closed (periodic through the first point)"));
  Variable degree = integer_parameter(
      "waypoint_degree", 5, "Waypoint spline degree, odd, 5 to 15 (5: C4 in its parameter)");
  degree.min = 5;
  degree.max = 15;
  info.add(degree);
  info.add(enumeration_parameter("formulation", "Formulation", 0,
                                 "Reference generator formulation: 0 sideslip, 1 paper"));
}

namespace {
void add_adaptive_parameters(ModelInfo& info);
}  // namespace

void add_controller_parameters(ModelInfo& info) {
  info.add(enumeration_parameter(
      "controller", "Controller", 0,
      "Controller: 0 look-ahead inverse dynamics, 1 paper-literal, 2 LOS, 3 integral LOS, "
      "4 adaptive LOS, 5 adaptive inverse dynamics"));
  const PaperScenario& paper = paper_scenario();
  info.add(
      positive(real_parameter("kp", paper.kp[0], "1/s2", "Proportional gain K_P (every axis)")));
  info.add(positive(real_parameter("kd", paper.kd[0], "1/s", "Derivative gain K_D (every axis)")));
  info.add(positive(real_parameter("lookahead", paper.lookahead, "m",
                                   "Look-ahead distance L (controllers 0, 5)")));
  info.add(at_least(real_parameter("F_u_max", 0.0, "N", "Surge force limit |F_u| (0 = unlimited)"),
                    0.0));
  info.add(at_least(real_parameter("F_r_max", 0.0, "N.m", "Yaw torque limit |F_r| (0 = unlimited)"),
                    0.0));
  const LOSGains g;
  const char* los = " (controllers 2-4)";
  info.add(positive(real_parameter("lookahead_distance", 5.0, "m",
                                   std::string("Line-of-sight look-ahead distance Delta") + los)));
  info.add(at_least(real_parameter("U_d", 0.0, "m/s",
                                   std::string("Desired speed U_d (0 = the path speed)") + los),
                    0.0));
  const struct {
    const char* name;
    double value;
    const char* unit;
    const char* description;
  } gains[] = {
      {"omega_f", g.omega_f, "rad/s", "Heading reference-filter natural frequency"},
      {"kp_psi", g.kp_psi, "1/s2", "Heading proportional gain"},
      {"kd_psi", g.kd_psi, "1/s", "Heading derivative gain"},
      {"ki_psi", g.ki_psi, "1/s3", "Heading integral gain"},
      {"k_u", g.k_u, "1/s", "Surge-speed proportional gain"},
      {"ki_u", g.ki_u, "1/s2", "Surge-speed integral gain"},
      {"sigma", g.sigma, "m/s", "Integral LOS gain (controller 3)"},
      {"gamma_a", g.gamma_a, "rad/(m.s)", "Adaptive LOS adaptation gain (controller 4)"},
      {"k_tau", g.k_tau, "1/s", "Closest-point correction gain"},
  };
  for (const auto& x : gains) {
    std::string d = x.description;
    if (d.find("(controller") == std::string::npos) d += los;
    info.add(positive(real_parameter(x.name, x.value, x.unit, d)));
  }
  add_adaptive_parameters(info);
}

void add_disturbance_inputs(ModelInfo& info) {
  info.add(real_input("X_ext", 0.0, "N", "Body-frame disturbance force, surge"));
  info.add(real_input("Y_ext", 0.0, "N", "Body-frame disturbance force, sway"));
  info.add(real_input("N_ext", 0.0, "N.m", "Body-frame disturbance torque, yaw"));
}

void add_inertial_force_inputs(ModelInfo& info) {
  info.add(real_input("X_I", 0.0, "N",
                      "Constant inertial-frame disturbance force, x (turns with the vehicle in "
                      "body axes; adds to X_ext, Y_ext, N_ext)"));
  info.add(real_input("Y_I", 0.0, "N", "Constant inertial-frame disturbance force, y"));
}

void add_current_parameters(ModelInfo& info) {
  const GaussMarkovParams gm;  // speed bounds and sample interval: the core's defaults
  info.add(
      enumeration_parameter("current_model", "CurrentModel", 0,
                            "Ocean current: 0 none (still water), 1 constant, 2 Gauss-Markov"));
  info.add(at_least(
      real_parameter("current_speed", 0.0, "m/s",
                     "Current speed (constant current; the mean speed of the Gauss-Markov one)"),
      0.0));
  info.add(real_parameter("current_direction", 0.0, "rad",
                          "Current direction, where the water flows toward, counter-clockwise "
                          "from the x axis (constant current; the mean of the Gauss-Markov one)"));
  info.add(positive(real_parameter("current_gm_mu_speed", 0.01, "1/s",
                                   "Gauss-Markov speed: rate mu = 1 / correlation time (> 0)")));
  info.add(at_least(real_parameter("current_gm_sigma_speed", 0.005, "m/s1.5",
                                   "Gauss-Markov speed: noise intensity sigma (>= 0)"),
                    0.0));
  info.add(
      positive(real_parameter("current_gm_mu_direction", 0.01, "1/s",
                              "Gauss-Markov direction: rate mu = 1 / correlation time (> 0)")));
  info.add(at_least(real_parameter("current_gm_sigma_direction", 0.01, "rad/s0.5",
                                   "Gauss-Markov direction: noise intensity sigma (>= 0)"),
                    0.0));
  info.add(at_least(real_parameter("current_gm_speed_min", gm.speed_min, "m/s",
                                   "Gauss-Markov speed lower bound (>= 0, at most current_speed)"),
                    0.0));
  info.add(at_least(
      real_parameter("current_gm_speed_max", 0.0, "m/s",
                     "Gauss-Markov speed upper bound (at least current_speed; 0 = unbounded)"),
      0.0));
  info.add(positive(
      real_parameter("current_gm_sample_interval", gm.sample_interval, "s",
                     "Gauss-Markov sample interval h (samples joined by a cubic B-spline, > 0)")));
  Variable seed = integer_parameter("current_seed", 0,
                                    "Gauss-Markov seed, 0 to 2147483647: the same current as the "
                                    "Python GaussMarkovCurrent(seed=) of that value");
  seed.min = 0;
  seed.max = 2147483647;
  info.add(seed);
  info.add(boolean_parameter("current_known", false,
                             "The reference generator and the controller know the exact current "
                             "(false: they assume still water)"));
}

void add_current_inputs(ModelInfo& info) {
  info.add(real_input("V_cx", 0.0, "m/s",
                      "Current (water velocity), inertial x component, held over a step"));
  info.add(real_input("V_cy", 0.0, "m/s",
                      "Current (water velocity), inertial y component, held over a step"));
}

namespace {
std::vector<std::string> dependencies_of(const Dependencies& dependencies,
                                         const std::string& name) {
  const auto it = dependencies.find(name);
  return it == dependencies.end() ? std::vector<std::string>{} : it->second;
}
}  // namespace

void add_water_outputs(ModelInfo& info, bool with_current, const Dependencies& dependencies) {
  std::vector<const char*> names = {"u_r", "v_r"};
  if (with_current) names.insert(names.end(), {"V_cx", "V_cy"});
  for (const char* name : names) {
    const SampleSignal& s = sample_signal(name);
    info.add(table_output(name, s.unit, s.description, dependencies_of(dependencies, name)));
  }
}

void add_state_outputs(ModelInfo& info, const std::string& prefix,
                       const Dependencies& dependencies) {
  for (const char* name : kStateNames) {
    const SampleSignal& s = sample_signal(name);
    info.add(
        table_output(name, s.unit, s.description, dependencies_of(dependencies, name), prefix));
  }
}

void add_force_outputs(ModelInfo& info, const std::vector<std::string>& dependencies) {
  for (const char* name : {"F_u", "F_r"}) {
    const SampleSignal& s = sample_signal(name);
    info.add(table_output(name, s.unit, s.description, dependencies));
  }
}

namespace {
/// Unit and description of a controller's internal state.
struct StateSignal {
  const char* name;
  const char* unit;
  const char* description;
};

/// The line-of-sight controllers' internal states (docs/guidance.md#line-of-sight-guidance).
constexpr StateSignal kLOSStates[] = {
    {"tau", "s", "path time of the closest point"},
    {"psi_f", "rad", "filtered desired heading (continuous)"},
    {"r_f", "rad/s", "filtered desired yaw rate"},
    {"r_f_dot", "rad/s2", "filtered desired yaw acceleration"},
    {"z_psi", "rad.s", "integral of the heading error"},
    {"z_u", "m", "integral of the surge-speed error"},
    {"y_int", "s", "integral LOS state (controller 3)"},
    {"beta_hat", "rad", "adaptive LOS crab-angle estimate (controller 4)"},
};

/// The adaptive inverse-dynamics controller's estimates theta_hat (adaptive.hpp,
/// docs/theory.md#adaptive-inverse-dynamics; k = m33 / m22 [m^2]).
constexpr StateSignal kThetaStates[] = {
    {"m11", "kg", "surge mass m11"},
    {"m22", "kg", "sway mass m22"},
    {"Xu", "kg/s", "linear surge drag X_u"},
    {"Xuu", "kg/m", "quadratic surge drag X_u|u|"},
    {"m33", "kg.m2", "yaw inertia m33"},
    {"k_m11", "kg.m2", "k m11 (k = m33 / m22)"},
    {"k_Yv", "kg.m2/s", "k Y_v (k = m33 / m22)"},
    {"k_Yvv", "kg.m", "k Y_v|v| (k = m33 / m22)"},
    {"m11_minus_m22", "kg", "m11 - m22"},
    {"Nr", "kg.m2/s", "linear yaw drag N_r"},
    {"Nrr", "kg.m2", "quadratic yaw drag N_r|r|"},
    {"X_I", "N", "constant inertial-frame force, x"},
    {"Y_I", "N", "constant inertial-frame force, y"},
    {"k_X_I", "N.m2", "k X_I (k = m33 / m22)"},
    {"k_Y_I", "N.m2", "k Y_I (k = m33 / m22)"},
};

/// The union of LOSController::state_names() over the modes, in first-seen order.
std::vector<std::string> los_state_names() {
  std::vector<std::string> names;
  for (LOSMode mode : {LOSMode::LOS, LOSMode::ILOS, LOSMode::ALOS}) {
    const LOSController c(VehicleParams::paper(), std::make_shared<StraightLine>(), mode);
    for (const auto& n : c.state_names())
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  }
  return names;
}

/// The outputs of one family of controller states: prefix + state name, in the core's
/// order, with the unit and description of each.
struct StateOutputs {
  std::string prefix;
  std::string description;  ///< before the state's description
  std::string absent;       ///< after it: which controllers output 0
  std::vector<std::string> names;
  std::vector<const StateSignal*> signals;  ///< per name
};

template <std::size_t N>
StateOutputs state_outputs(std::string prefix, std::string description, std::string absent,
                           std::vector<std::string> names, const StateSignal (&table)[N]) {
  StateOutputs out{
      std::move(prefix), std::move(description), std::move(absent), std::move(names), {}};
  for (const auto& name : out.names) {
    const auto* s = std::find_if(std::begin(table), std::end(table),
                                 [&](const StateSignal& x) { return name == x.name; });
    if (s == std::end(table))
      throw std::logic_error("no unit and description for the controller state " + name);
    out.signals.push_back(s);
  }
  return out;
}

/// Every family: the line-of-sight states (controller_*), the adaptive estimates
/// (theta_hat_*).
const std::vector<StateOutputs>& state_output_families() {
  static const std::vector<StateOutputs> families = {
      state_outputs("controller_", "LOS controller state: ", " (0 for controllers 0, 1, 5)",
                    los_state_names(), kLOSStates),
      state_outputs("theta_hat_", "adaptive inverse-dynamics estimate of ",
                    " (controller 5; 0 for the others)",
                    AdaptiveInverseDynamicsController::theta_names(), kThetaStates)};
  return families;
}

void add_adaptive_parameters(ModelInfo& info) {
  info.add(positive(real_parameter("adaptive_gamma_scale", 1.0, "",
                                   "Adaptation gains: Gamma = adaptive_gamma_scale times the "
                                   "default Gamma of the vehicle parameters (> 0; controller 5)")));
  const StateOutputs& theta = state_output_families().at(1);
  for (std::size_t i = 0; i < theta.names.size(); ++i) {
    const StateSignal& s = *theta.signals[i];
    for (const char* side : {"min", "max"})
      info.add(real_parameter(std::string("theta_") + side + "_" + s.name, 0.0, s.unit,
                              sentence(std::string(side[1] == 'i' ? "lower" : "upper") +
                                       " bound of the estimate of " + s.description +
                                       " (controller 5; theta_min and theta_max both 0: the "
                                       "default box of the vehicle parameters)")));
  }
}
}  // namespace

void add_controller_state_outputs(ModelInfo& info, const std::vector<std::string>& dependencies) {
  for (const StateOutputs& family : state_output_families())
    for (std::size_t i = 0; i < family.names.size(); ++i) {
      const StateSignal& s = *family.signals[i];
      info.add(real_output(family.prefix + s.name, s.unit,
                           sentence(family.description + s.description + family.absent),
                           dependencies));
    }
}

ControllerStateWriter::ControllerStateWriter(const ModelInfo& info, const Controller& controller) {
  const std::vector<std::string> states = controller.state_names();
  for (const StateOutputs& family : state_output_families()) {
    for (const auto& name : family.names) all_.push_back(info.vr(family.prefix + name));
    const bool mine =
        !states.empty() && std::all_of(states.begin(), states.end(), [&](const auto& n) {
          return std::find(family.names.begin(), family.names.end(), n) != family.names.end();
        });
    if (mine && mine_.empty())
      for (const auto& name : states) mine_.push_back(info.vr(family.prefix + name));
  }
  if (mine_.size() != states.size())
    throw std::logic_error("no FMU outputs for the internal states of " + controller.repr());
}

void ControllerStateWriter::write(const std::vector<double>& states, Values& v) const {
  for (unsigned vr : all_) v[vr] = 0.0;
  for (std::size_t i = 0; i < mine_.size() && i < states.size(); ++i) v[mine_[i]] = states[i];
}

void add_reference_outputs(ModelInfo& info) {
  const auto names = suffixed("_R");
  for (std::size_t i = 0; i < 6; ++i) {
    const ReferenceSignal& s = reference_signal(kStateNames[i]);
    info.add(table_output(names[i], s.unit, s.description, {}));
  }
}

void add_error_outputs(ModelInfo& info, bool errors_depend_on_state) {
  const auto names = suffixed("_e");
  for (std::size_t i = 0; i < 6; ++i) {
    const SampleSignal& s = sample_signal(names[i]);
    Variable v = table_output(names[i], s.unit, s.description,
                              errors_depend_on_state ? std::vector<std::string>{kStateNames[i]}
                                                     : std::vector<std::string>{});
    if (names[i] == "psi_e") {
      // Wrapped: it jumps by 2 pi where psi - psi_R crosses +-pi, so it is not a continuous
      // signal; psi - psi_R (the outputs psi and psi_R) is the continuous heading error.
      v.variability = fmi::Variability::Discrete;
      v.description += " (jumps by 2 pi: declared discrete; psi - psi_R is continuous)";
    }
    info.add(v);
  }
}

void depend_initially_on_parameters(ModelInfo& info) {
  // The reference (x_R ... r_R) is the generator's: neither the controller's parameters
  // nor the vehicle's initial condition reach it.
  ModelInfo controller;
  add_controller_parameters(controller);
  std::set<std::string> not_in_reference = {"x_e0", "y_e0", "psi_e0", "u0", "v0", "r0"};
  for (const auto& v : controller.variables()) not_in_reference.insert(v.name);
  const auto is_reference = [](const std::string& name) {
    return name.size() > 2 && name.compare(name.size() - 2, 2, "_R") == 0;
  };
  for (const auto& out : info.variables()) {
    if (out.causality != Causality::Output) continue;
    std::vector<std::string> parameters;
    for (const auto& v : info.variables())
      if (v.causality == Causality::Parameter && v.name != "rtol" && v.name != "atol" &&
          v.name != "method" && !(is_reference(out.name) && not_in_reference.count(v.name)))
        parameters.push_back(v.name);
    info.set_initial_dependencies(out.name, parameters);
  }
}

// ---------------------------------------------------------------- values -> core

namespace {

bool is_word_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

/// `text` with every whole-word core name of `names` that maps to one FMU variable
/// replaced by that variable's name ("|rate|" -> "|path_rate|").
std::string with_fmu_names(const std::string& text,
                           const std::map<std::string, std::string>& names) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (is_word_char(text[i]) && (i == 0 || !is_word_char(text[i - 1]))) {
      std::size_t j = i;
      while (j < text.size() && is_word_char(text[j])) ++j;
      const std::string word = text.substr(i, j - i);
      const auto it = names.find(word);
      const bool single = it != names.end() && it->second.find(',') == std::string::npos;
      out += single ? it->second : word;
      i = j;
    } else {
      out += text[i++];
    }
  }
  return out;
}

/// Rename the core parameter names in an InvalidArgument (its parameter and every mention
/// in its constraint) to the FMU variable names.
[[noreturn]] void rethrow_renamed(const Values& v, const InvalidArgument& e,
                                  const std::map<std::string, std::string>& names) {
  const std::string core = e.parameter();
  std::string fmu = core;
  if (const auto it = names.find(core); it != names.end()) fmu = it->second;
  if (fmu == core || v.info().has(core)) throw e;
  const std::string what = e.what();
  const std::string prefix = core + ": ";
  const std::string constraint = what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
  throw InvalidArgument(fmu, with_fmu_names(constraint, names));
}

}  // namespace

VehicleParams vehicle_params(const Values& v) {
  VehicleParams p;
  p.m11 = v.real("m11");
  p.m22 = v.real("m22");
  p.m33 = v.real("m33");
  p.Xu = v.real("Xu");
  p.Xuu = v.real("Xuu");
  p.Yv = v.real("Yv");
  p.Yvv = v.real("Yvv");
  p.Nr = v.real("Nr");
  p.Nrr = v.real("Nrr");
  p.validate();
  return p;
}

SolverOptions solver_options(const Values& v, const Experiment& ex) {
  SolverOptions o;
  o.rtol = ex.tolerance_defined ? ex.tolerance : v.real("rtol");
  o.atol = v.real("atol");
  if (v.info().has("method")) {
    const int method = v.integer("method");
    if (method != 0 && method != 1)
      throw InvalidArgument("method",
                            "must be 0 (adams) or 1 (bdf), got " + std::to_string(method));
    o.method = method == 0 ? Method::Adams : Method::BDF;
  }
  if (!ex.tolerance_defined) detail::require_positive("rtol", o.rtol);
  detail::require_positive("atol", o.atol);
  o.validate();
  return o;
}

SimulationSetup simulation_setup(const Values& v, const Experiment& ex) {
  SimulationSetup s;
  s.t0 = ex.start_time;
  s.solver = solver_options(v, ex);
  if (v.info().has("formulation")) {
    const int formulation = v.integer("formulation");
    if (formulation != 0 && formulation != 1)
      throw InvalidArgument(
          "formulation", "must be 0 (sideslip) or 1 (paper), got " + std::to_string(formulation));
    s.formulation = formulation == 0 ? Formulation::Sideslip : Formulation::Paper;
  }
  return s;
}

PathPtr make_path(const Values& v) {
  const Eigen::Vector2d origin(v.real("path_x0"), v.real("path_y0"));
  const std::map<std::string, std::string> names = {
      {"radius", "path_radius"},       {"rate", "path_rate"},
      {"amplitude", "path_amplitude"}, {"phase", "path_phase"},
      {"speed", "path_speed"},         {"heading", "path_heading"},
      {"center", "path_x0, path_y0"},  {"start", "path_x0, path_y0"},
      {"degree", "waypoint_degree"},   {"closed", "waypoint_closed"}};
  const int type = v.integer("path_type");
  try {
    if (type == 3) {
      const WaypointPath::Waypoints points = parse_waypoints(v.string("waypoints"));
      return std::make_shared<WaypointPath>(
          points, v.real("path_speed"), v.boolean("waypoint_closed"), v.integer("waypoint_degree"));
    }
    switch (type) {
      case 0:
        return std::make_shared<Circle>(v.real("path_radius"), v.real("path_rate"), origin,
                                        v.real("path_phase"));
      case 1:
        return std::make_shared<StraightLine>(origin, v.real("path_heading"), v.real("path_speed"));
      case 2:
        return std::make_shared<FigureEight>(v.real("path_amplitude"), v.real("path_rate"), origin,
                                             v.real("path_phase"));
      default:
        throw InvalidArgument("path_type",
                              "must be 0 (circle), 1 (straight line), 2 (figure-eight) or 3 "
                              "(waypoints), got " +
                                  std::to_string(type));
    }
  } catch (const InvalidArgument& e) {
    rethrow_renamed(v, e, names);
  }
}

namespace {
std::string trimmed(const std::string& s) {
  const auto blank = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  std::size_t a = 0, b = s.size();
  while (a < b && blank(s[a])) ++a;
  while (b > a && blank(s[b - 1])) --b;
  return s.substr(a, b - a);
}

/// The finite number that is all of `text`, or nothing.
std::optional<double> finite_number(const std::string& text) {
  double x = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, x);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(x)) return {};
  return x;
}
}  // namespace

WaypointPath::Waypoints parse_waypoints(const std::string& text) {
  std::vector<std::string> items;
  for (std::size_t a = 0;;) {
    const std::size_t b = text.find(';', a);
    items.push_back(text.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  WaypointPath::Waypoints points(static_cast<Eigen::Index>(items.size()), 2);
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string& item = items[i];
    const std::size_t comma = item.find(',');
    std::optional<double> x, y;
    if (comma != std::string::npos) {
      x = finite_number(trimmed(item.substr(0, comma)));
      y = finite_number(trimmed(item.substr(comma + 1)));
    }
    if (!x || !y)
      throw InvalidArgument("waypoints", "row " + std::to_string(i) + " \"" + item +
                                             "\" is not \"x,y\" with two finite numbers (rows "
                                             "counted from 0; the syntax is "
                                             "\"x1,y1;x2,y2;...\")");
    points(static_cast<Eigen::Index>(i), 0) = *x;
    points(static_cast<Eigen::Index>(i), 1) = *y;
  }
  return points;
}

namespace {
/// Controller 5: Gamma = adaptive_gamma_scale x the default; each estimate's box is
/// theta_min_<name>, theta_max_<name>, or the core's default box when both are 0.
ControllerPtr make_adaptive_controller(const Values& v, const VehicleParams& params, double kp,
                                       double kd, const ActuatorLimits& limits) {
  using Adaptive = AdaptiveInverseDynamicsController;
  const double scale = v.real("adaptive_gamma_scale");
  if (!(std::isfinite(scale) && scale > 0.0))
    throw InvalidArgument("adaptive_gamma_scale",
                          "must be finite and > 0 (got " + fmi::format_real(scale) + ")");
  const auto& names = Adaptive::theta_names();
  const Adaptive::Theta theta0 = Adaptive::theta(params);
  // The default box needs every nominal drag > 0; an entry with an explicit box does not.
  VehicleParams positive = params;
  for (double* d :
       {&positive.Xu, &positive.Xuu, &positive.Yv, &positive.Yvv, &positive.Nr, &positive.Nrr})
    if (!(*d > 0.0)) *d = 1.0;
  const Adaptive::Bounds defaults = Adaptive::default_bounds(positive);
  const Adaptive::Theta theta_positive = Adaptive::theta(positive);
  Adaptive::Bounds bounds;
  for (int i = 0; i < Adaptive::kThetaSize; ++i) {
    const std::string& n = names[static_cast<std::size_t>(i)];
    double& lo = bounds.lower[i];
    double& hi = bounds.upper[i];
    lo = v.real("theta_min_" + n);
    hi = v.real("theta_max_" + n);
    if (lo != 0.0 || hi != 0.0) continue;
    if (theta_positive[i] != theta0[i])
      throw InvalidArgument("theta_min_" + n,
                            "the estimate " + n +
                                " has a zero nominal value and so no default box: give "
                                "theta_min_" +
                                n + " < theta_max_" + n);
    lo = defaults.lower[i];
    hi = defaults.upper[i];
  }
  const Adaptive::Theta gamma = scale * Adaptive::default_gamma(params);
  for (int i = 0; i < Adaptive::kThetaSize; ++i)
    if (!std::isfinite(gamma[i]))
      throw InvalidArgument("adaptive_gamma_scale",
                            "Gamma_" + names[static_cast<std::size_t>(i)] + " = " +
                                fmi::format_real(scale) + " x the default " +
                                fmi::format_real(Adaptive::default_gamma(params)[i]) +
                                " must be finite");
  try {
    return std::make_shared<Adaptive>(params, Vector2::Constant(kp), Vector2::Constant(kd),
                                      v.real("lookahead"), gamma, bounds, limits);
  } catch (const InvalidArgument& e) {
    if (e.parameter() != "bounds") throw;
    // "entry i (name) constraint": name the bound that breaks it.
    const std::string what = e.what();
    for (int i = 0; i < Adaptive::kThetaSize; ++i) {
      const std::string& n = names[static_cast<std::size_t>(i)];
      const std::string entry = "entry " + std::to_string(i) + " (" + n + ") ";
      const std::size_t at = what.find(entry);
      if (at == std::string::npos) continue;
      const double lo = bounds.lower[i], hi = bounds.upper[i];
      const bool lower = !std::isfinite(lo) ||
                         (std::isfinite(hi) && (!(lo < hi) || lo > theta0[i] ||
                                                what.find("lower bound") != std::string::npos));
      throw InvalidArgument(std::string(lower ? "theta_min_" : "theta_max_") + n,
                            "the box [theta_min_" + n + ", theta_max_" + n + "] of the estimate " +
                                n + ": " + what.substr(at + entry.size()));
    }
    throw;
  }
}
}  // namespace

ControllerPtr make_controller(const Values& v, const VehicleParams& params, const PathPtr& path) {
  ActuatorLimits limits;  // 0 = unlimited
  for (const char* name : {"F_u_max", "F_r_max"}) {
    const double f = v.real(name);
    if (f == 0.0) continue;
    if (!(std::isfinite(f) && f > 0.0))
      throw InvalidArgument(name,
                            "must be > 0, or 0 for unlimited (got " + fmi::format_real(f) + ")");
    (name[2] == 'u' ? limits.F_u_max : limits.F_r_max) = f;
  }
  const double kp = v.real("kp"), kd = v.real("kd");
  const int type = v.integer("controller");
  switch (type) {
    case 0:
      return std::make_shared<InverseDynamicsController>(
          params, Vector2::Constant(kp), Vector2::Constant(kd), v.real("lookahead"), limits);
    case 1:
      return std::make_shared<PaperInverseDynamicsController>(params, Vector3::Constant(kp),
                                                              Vector3::Constant(kd), limits);
    case 2:
    case 3:
    case 4: {
      const LOSMode mode = type == 2 ? LOSMode::LOS : type == 3 ? LOSMode::ILOS : LOSMode::ALOS;
      const double U_d = v.real("U_d");
      if (!(std::isfinite(U_d) && U_d >= 0.0))
        throw InvalidArgument(
            "U_d", "must be > 0, or 0 for the path speed (got " + fmi::format_real(U_d) + ")");
      LOSGains g;
      g.omega_f = v.real("omega_f");
      g.kp_psi = v.real("kp_psi");
      g.kd_psi = v.real("kd_psi");
      g.ki_psi = v.real("ki_psi");
      g.k_u = v.real("k_u");
      g.ki_u = v.real("ki_u");
      g.sigma = v.real("sigma");
      g.gamma_a = v.real("gamma_a");
      g.k_tau = v.real("k_tau");
      return std::make_shared<LOSController>(params, path, mode, v.real("lookahead_distance"),
                                             U_d == 0.0 ? std::nullopt : std::optional<double>(U_d),
                                             g, limits);
    }
    case 5:
      return make_adaptive_controller(v, params, kp, kd, limits);
    default:
      throw InvalidArgument("controller",
                            "must be 0 (look-ahead inverse dynamics), 1 (paper-literal), 2 (LOS), "
                            "3 (integral LOS), 4 (adaptive LOS) or 5 (adaptive inverse "
                            "dynamics), got " +
                                std::to_string(type));
  }
}

State read_state(const Values& v, const std::string& suffix) {
  State s;
  for (int i = 0; i < 6; ++i) {
    const std::string name = kStateNames[static_cast<std::size_t>(i)] + suffix;
    s[i] = v.real(name);
    detail::require_finite(name.c_str(), s[i]);
  }
  return s;
}

Vector3 read_disturbance(const Values& v) {
  return Vector3(v.real("X_ext"), v.real("Y_ext"), v.real("N_ext"));
}

Disturbance read_disturbance_inputs(const Values& v) {
  const Disturbance body(read_disturbance(v));
  const InertialForce inertial{v.real("X_I"), v.real("Y_I")};
  return inertial == InertialForce{} ? body : body.with_inertial(inertial);
}

Vector2 read_current_input(const Values& v) { return Vector2(v.real("V_cx"), v.real("V_cy")); }

Currents make_currents(const Values& v) {
  const int model = v.integer("current_model");
  const int seed = v.integer("current_seed");
  if (seed < 0) throw InvalidArgument("current_seed", "must be >= 0, got " + std::to_string(seed));
  const std::map<std::string, std::string> names = {
      {"speed", "current_speed"},
      {"direction", "current_direction"},
      {"mean_speed", "current_speed"},
      {"mean_direction", "current_direction"},
      {"mu_speed", "current_gm_mu_speed"},
      {"sigma_speed", "current_gm_sigma_speed"},
      {"mu_direction", "current_gm_mu_direction"},
      {"sigma_direction", "current_gm_sigma_direction"},
      {"speed_min", "current_gm_speed_min"},
      {"speed_max", "current_gm_speed_max"},
      {"speed_bounds", "current_gm_speed_min, current_gm_speed_max"},
      {"sample_interval", "current_gm_sample_interval"},
      {"seed", "current_seed"}};
  CurrentPtr current;
  try {
    switch (model) {
      case 0:
        return {};
      case 1:
        current =
            std::make_shared<ConstantCurrent>(v.real("current_speed"), v.real("current_direction"));
        break;
      case 2: {
        GaussMarkovParams p;
        p.mean_speed = v.real("current_speed");
        p.mean_direction = v.real("current_direction");
        p.mu_speed = v.real("current_gm_mu_speed");
        p.sigma_speed = v.real("current_gm_sigma_speed");
        p.mu_direction = v.real("current_gm_mu_direction");
        p.sigma_direction = v.real("current_gm_sigma_direction");
        p.speed_min = v.real("current_gm_speed_min");
        const double speed_max = v.real("current_gm_speed_max");
        if (speed_max != 0.0) p.speed_max = speed_max;  // 0 = unbounded
        p.sample_interval = v.real("current_gm_sample_interval");
        p.seed = static_cast<std::uint64_t>(seed);
        current = std::make_shared<GaussMarkovCurrent>(p);
        break;
      }
      default:
        throw InvalidArgument(
            "current_model",
            "must be 0 (none), 1 (constant) or 2 (Gauss-Markov), got " + std::to_string(model));
    }
  } catch (const InvalidArgument& e) {
    rethrow_renamed(v, e, names);
  }
  return {current, v.boolean("current_known") ? current : nullptr};
}

SampleWriter::SampleWriter(const ModelInfo& info, bool state, bool forces, bool reference,
                           bool errors, bool water) {
  auto lookup = [&](const auto& names) {
    std::vector<unsigned> out;
    for (const auto& n : names) out.push_back(info.vr(n));
    return out;
  };
  if (state) state_ = lookup(kStateNames);
  if (forces) forces_ = lookup(std::array<const char*, 2>{"F_u", "F_r"});
  if (reference) reference_ = lookup(suffixed("_R"));
  if (errors) errors_ = lookup(suffixed("_e"));
  if (water) water_ = lookup(std::array<const char*, 4>{"u_r", "v_r", "V_cx", "V_cy"});
}

void SampleWriter::write(const Sample& s, Values& v) const {
  for (std::size_t i = 0; i < state_.size(); ++i) v[state_[i]] = s.state[static_cast<int>(i)];
  if (!forces_.empty()) {
    v[forces_[0]] = s.forces.F_u;
    v[forces_[1]] = s.forces.F_r;
  }
  if (!reference_.empty()) {
    const ReferencePoint& r = s.reference;
    const double ref[6] = {r.x, r.y, r.psi, r.u, r.v, r.r};
    for (std::size_t i = 0; i < 6; ++i) v[reference_[i]] = ref[i];
  }
  for (std::size_t i = 0; i < errors_.size(); ++i) v[errors_[i]] = s.errors[static_cast<int>(i)];
  if (!water_.empty()) {
    v[water_[0]] = s.relative_velocity[0];
    v[water_[1]] = s.relative_velocity[1];
    v[water_[2]] = s.current[0];
    v[water_[3]] = s.current[1];
  }
}

void require_size(const std::vector<double>& numbers, std::size_t n, const char* model) {
  if (numbers.size() != n)
    throw InvalidArgument("FMUstate", std::string("an ") + model + " state has " +
                                          std::to_string(n) + " numbers, got " +
                                          std::to_string(numbers.size()));
}

}  // namespace auvtrack::fmu
