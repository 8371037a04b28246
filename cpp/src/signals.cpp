#include <auvtrack/errors.hpp>
#include <auvtrack/signals.hpp>

namespace auvtrack {

const std::vector<SampleSignal>& sample_signals() {
  using P = SampleSignal::Part;
  static const std::vector<SampleSignal> table = {
      {"t", "s", "time", P::Time, 0},
      {"x", "m", "inertial x position", P::State, 0},
      {"y", "m", "inertial y position", P::State, 1},
      {"psi", "rad", "heading psi (counter-clockwise from the x axis, continuous, not wrapped)",
       P::State, 2},
      {"u", "m/s", "surge velocity u", P::State, 3},
      {"v", "m/s", "sway velocity v", P::State, 4},
      {"r", "rad/s", "yaw rate r", P::State, 5},
      {"F_u", "N", "surge force commanded by the controller", P::Forces, 0},
      {"F_r", "N m", "yaw torque commanded by the controller", P::Forces, 1},
      {"x_e", "m", "tracking error x - x_R", P::Errors, 0},
      {"y_e", "m", "tracking error y - y_R", P::Errors, 1},
      {"psi_e", "rad", "tracking error psi - psi_R wrapped to (-pi, pi]", P::Errors, 2},
      {"u_e", "m/s", "tracking error u - u_R", P::Errors, 3},
      {"v_e", "m/s", "tracking error v - v_R", P::Errors, 4},
      {"r_e", "rad/s", "tracking error r - r_R", P::Errors, 5},
      {"X_ext", "N", "body-frame disturbance force, surge", P::Disturbance, 0},
      {"Y_ext", "N", "body-frame disturbance force, sway", P::Disturbance, 1},
      {"N_ext", "N m", "body-frame disturbance torque, yaw", P::Disturbance, 2},
      {"u_r", "m/s", "surge velocity relative to the water u_r = u - u_c", P::Relative, 0},
      {"v_r", "m/s", "sway velocity relative to the water v_r = v - v_c", P::Relative, 1},
      {"V_cx", "m/s", "current felt by the vehicle, inertial x component", P::Current, 0},
      {"V_cy", "m/s", "current felt by the vehicle, inertial y component", P::Current, 1},
  };
  return table;
}

const std::vector<ReferenceSignal>& reference_signals() {
  using R = ReferencePoint;
  static const std::vector<ReferenceSignal> table = {
      {"t", "s", "time", &R::t},
      {"x", "m", "path position x_R", &R::x},
      {"y", "m", "path position y_R", &R::y},
      {"x_dot", "m/s", "path velocity x_R'", &R::x_dot},
      {"y_dot", "m/s", "path velocity y_R'", &R::y_dot},
      {"x_ddot", "m/s^2", "path acceleration x_R''", &R::x_ddot},
      {"y_ddot", "m/s^2", "path acceleration y_R''", &R::y_ddot},
      {"psi", "rad", "reference heading psi_R = beta - gamma (continuous)", &R::psi},
      {"u", "m/s", "reference surge velocity u_R", &R::u},
      {"v", "m/s", "reference sway velocity v_R", &R::v},
      {"r", "rad/s", "reference yaw rate r_R = omega - gamma'", &R::r},
      {"u_dot", "m/s^2", "u_R'", &R::u_dot},
      {"v_dot", "m/s^2", "v_R'", &R::v_dot},
      {"r_dot", "rad/s^2", "r_R'", &R::r_dot},
      {"gamma", "rad", "side-slip angle gamma (body x axis to velocity)", &R::gamma},
      {"gamma_dot", "rad/s", "gamma'", &R::gamma_dot},
      {"beta", "rad", "path direction beta (over the water with a known current; continuous)",
       &R::beta},
      {"v_P", "m/s", "path speed v_P (over the water with a known current)", &R::v_P},
      {"v_P_dot", "m/s^2", "v_P'", &R::v_P_dot},
      {"omega", "rad/s", "path turn rate omega = beta'", &R::omega},
      {"omega_dot", "rad/s^2", "omega'", &R::omega_dot},
      {"F_u", "N", "open-loop surge force F_uR", &R::F_u},
      {"F_r", "N m", "open-loop yaw torque F_rR", &R::F_r},
      {"V_cx", "m/s", "known current, inertial x component (0 when none is known)", &R::V_cx},
      {"V_cy", "m/s", "known current, inertial y component (0 when none is known)", &R::V_cy},
      {"V_cx_dot", "m/s^2", "rate of the known current V_cx'", &R::V_cx_dot},
      {"V_cy_dot", "m/s^2", "rate of the known current V_cy'", &R::V_cy_dot},
  };
  return table;
}

namespace {
template <class Table>
const typename Table::value_type& find(const Table& table, const std::string& name,
                                       const char* what) {
  for (const auto& entry : table)
    if (name == entry.name) return entry;
  throw InvalidArgument("signal", "\"" + name + "\" is not a " + what);
}
}  // namespace

const SampleSignal& sample_signal(const std::string& name) {
  return find(sample_signals(), name, "closed-loop signal");
}

const ReferenceSignal& reference_signal(const std::string& name) {
  return find(reference_signals(), name, "reference signal");
}

}  // namespace auvtrack
