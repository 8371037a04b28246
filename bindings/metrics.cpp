/// @file metrics.cpp
/// Python side of metrics.hpp: the metrics of a stored SimulationResult (the arrays fed to
/// the C++ MetricsAccumulator), their keys and units. auvtrack.metrics() (metrics.py)
/// takes the controller's lookahead and limits from the result.
#include "common.hpp"

namespace auvtrack::python {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::optional<std::pair<double, double>> parse_window(const py::object& window) {
  if (window.is_none()) return std::nullopt;
  const Eigen::VectorXd w = to_vector(window, "window", 2, "(t_a, t_b) [s]");
  return std::make_pair(w[0], w[1]);
}

/// One band [m or rad]: a real number (not a bool; the C++ options check its range).
double band_number(const py::object& value, const std::string& name) {
  const auto bad = [&](const std::string& what) {
    return InvalidArgument(name, "must be a number or a dict {signal: band}, got " + what);
  };
  if (py::isinstance<py::bool_>(value)) throw bad(py::repr(value).cast<std::string>());
  const Array a = as_float_array(value, name);
  if (a.ndim() != 0) throw bad("an array of shape " + shape_string(a));
  return *a.data();
}

/// band: one number for every signal, or a dict {signal name: band} (the others keep the
/// default).
void parse_band(const py::object& band, MetricsOptions& o) {
  if (!py::isinstance<py::dict>(band)) {
    o.set_band(band_number(band, "band"));
    return;
  }
  for (const auto& item : band.cast<py::dict>()) {
    if (!py::isinstance<py::str>(item.first))
      throw InvalidArgument(
          "band", "keys must be signal names, got " + py::repr(item.first).cast<std::string>());
    const std::string name = item.first.cast<std::string>();
    o.set_band(name,
               band_number(py::reinterpret_borrow<py::object>(item.second), "band[" + name + "]"));
  }
}

/// The 1-D float array result.<name> (or result.reference.<name>), of length n.
Array column(const py::object& owner, const char* name, const std::string& label, py::ssize_t n) {
  if (!py::hasattr(owner, name))
    throw InvalidArgument("result", "has no signal " + label + " (a SimulationResult is needed)");
  Array a = as_float_array(owner.attr(name), "result." + label);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n))
    throw InvalidArgument("result", "signal " + label + " has shape " + shape_string(a) +
                                        ", expected (" + std::to_string(n) + ",)");
  return a;
}

py::dict result_metrics(const py::object& result, const py::object& window, const py::object& band,
                        double lookahead, std::optional<double> F_u_max,
                        std::optional<double> F_r_max) {
  MetricsOptions o;
  o.window = parse_window(window);
  parse_band(band, o);
  o.lookahead = lookahead;
  o.limits = ActuatorLimits{F_u_max, F_r_max};
  o.validate();

  const Array t = column(result, "t", "t", -1);
  const py::ssize_t n = t.shape(0);
  if (!py::hasattr(result, "reference"))
    throw InvalidArgument("result", "has no reference (a SimulationResult is needed)");
  const py::object ref = result.attr("reference");
  const Array x = column(result, "x", "x", n), y = column(result, "y", "y", n),
              psi = column(result, "psi", "psi", n), psi_e = column(result, "psi_e", "psi_e", n),
              F_u = column(result, "F_u", "F_u", n), F_r = column(result, "F_r", "F_r", n),
              x_R = column(ref, "x", "reference.x", n), y_R = column(ref, "y", "reference.y", n),
              psi_R = column(ref, "psi", "reference.psi", n),
              x_dot_R = column(ref, "x_dot", "reference.x_dot", n),
              y_dot_R = column(ref, "y_dot", "reference.y_dot", n);
  MetricsArrays a;
  a.n = static_cast<std::size_t>(n);
  a.t = t.data();
  a.x = x.data();
  a.y = y.data();
  a.psi = psi.data();
  a.psi_e = psi_e.data();
  a.F_u = F_u.data();
  a.F_r = F_r.data();
  a.x_R = x_R.data();
  a.y_R = y_R.data();
  a.psi_R = psi_R.data();
  a.x_dot_R = x_dot_R.data();
  a.y_dot_R = y_dot_R.data();
  const Metrics m = compute_metrics(a, o);
  py::dict d;
  for (const auto& [key, value] : m) d[py::str(key)] = value;
  return d;
}

}  // namespace

void bind_metrics(py::module_& m) {
  using namespace py::literals;
  py::dict units;
  for (const auto& [key, unit] : metric_units()) units[py::str(key)] = unit;
  m.attr("METRIC_UNITS") = units;
  py::tuple signals(kNumMetricSignals);
  for (std::size_t i = 0; i < kNumMetricSignals; ++i)
    signals[i] = to_string(static_cast<MetricSignal>(i));
  m.attr("METRIC_SIGNALS") = signals;
  m.def("result_metrics", &result_metrics, "result"_a, "window"_a = py::none(), "band"_a = 0.01,
        "lookahead"_a = 1.0, "F_u_max"_a = py::none(), "F_r_max"_a = py::none(),
        "The tracking metrics of a SimulationResult as a flat dict (keys METRIC_UNITS, in "
        "order), computed by the C++ metrics accumulator on its arrays "
        "(docs/guidance.md#metrics). window: None (the whole run) or (t_a, t_b) [s] inside "
        "the run; band: the settling band [m or rad], one number or {signal: band}; "
        "lookahead: L [m] > 0 of e_L; F_u_max [N], F_r_max [N m]: the controller's limits "
        "(None: unlimited). auvtrack.metrics() takes lookahead and the limits from the "
        "result. Raises ValueError naming the bad argument.");
}

}  // namespace auvtrack::python
