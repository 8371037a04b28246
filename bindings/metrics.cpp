/// @file metrics.cpp
/// Python side of metrics.hpp: the metrics of a stored SimulationResult (the arrays fed to
/// the C++ MetricsAccumulator), their keys and units. auvtrack.metrics() (result.py)
/// takes the controller's lookahead and limits and the path from the result.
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

/// Where each array of MetricsArrays comes from: result.<name>, or result.reference.<name>.
struct ResultColumn {
  const double* MetricsArrays::* array;
  bool reference;
  const char* name;
};
constexpr std::array<ResultColumn, 11> kResultColumns = {{
    {&MetricsArrays::x, false, "x"},
    {&MetricsArrays::y, false, "y"},
    {&MetricsArrays::psi, false, "psi"},
    {&MetricsArrays::psi_e, false, "psi_e"},
    {&MetricsArrays::F_u, false, "F_u"},
    {&MetricsArrays::F_r, false, "F_r"},
    {&MetricsArrays::x_R, true, "x"},
    {&MetricsArrays::y_R, true, "y"},
    {&MetricsArrays::psi_R, true, "psi"},
    {&MetricsArrays::x_dot_R, true, "x_dot"},
    {&MetricsArrays::y_dot_R, true, "y_dot"},
}};

py::dict result_metrics(const py::object& result, const py::object& window, const py::object& band,
                        double lookahead, std::optional<double> F_u_max,
                        std::optional<double> F_r_max, std::shared_ptr<Path> path) {
  const MetricsOptions o =
      metrics_options(window, band, lookahead, ActuatorLimits{F_u_max, F_r_max}, std::move(path));

  const Array t = column(result, "t", "t", -1);
  const py::ssize_t n = t.shape(0);
  if (!py::hasattr(result, "reference"))
    throw InvalidArgument("result", "has no reference (a SimulationResult is needed)");
  const py::object ref = result.attr("reference");
  MetricsArrays a;
  a.n = static_cast<std::size_t>(n);
  a.t = t.data();
  std::vector<Array> arrays;  // keeps the (converted) arrays alive while a points into them
  arrays.reserve(kResultColumns.size());
  for (const ResultColumn& c : kResultColumns) {
    const std::string label = c.reference ? std::string("reference.") + c.name : c.name;
    arrays.push_back(column(c.reference ? ref : result, c.name, label, n));
    a.*c.array = arrays.back().data();
  }
  return metrics_dict(compute_metrics(a, o));
}

}  // namespace

MetricsOptions metrics_options(const py::object& window, const py::object& band, double lookahead,
                               const ActuatorLimits& limits, PathPtr path) {
  MetricsOptions o;
  o.window = parse_window(window);
  parse_band(band, o);
  o.lookahead = lookahead;
  o.limits = limits;
  o.path = std::move(path);
  o.validate();
  return o;
}

py::dict metrics_dict(const Metrics& m) {
  py::dict d;
  for (const auto& [key, value] : m) d[py::str(key)] = value;
  return d;
}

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
        "path"_a = py::none(),
        "The tracking metrics of a SimulationResult as a flat dict (keys METRIC_UNITS, in "
        "order), computed by the C++ metrics accumulator on its arrays "
        "(docs/guidance.md#metrics). window: None (the whole run) or (t_a, t_b) [s] inside "
        "the run; band: the settling band [m or rad], one number or {signal: band}; "
        "lookahead: L [m] > 0 of e_L; F_u_max [N], F_r_max [N m]: the controller's limits "
        "(None: unlimited); path: the run's path, whose closest point gives path_error "
        "(None, or a path without closest_point such as a CustomPath: the path_error "
        "values are NaN). auvtrack.metrics() takes lookahead, the limits and the path from "
        "the result. Raises ValueError naming the bad argument.");
}

}  // namespace auvtrack::python
