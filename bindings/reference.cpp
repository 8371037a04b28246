/// @file reference.cpp
/// Python side of reference.hpp: ReferencePoint and ReferenceGenerator.
#include "common.hpp"

#include <mutex>
#include <sstream>

namespace auvtrack::python {

namespace {

/// A ReferencePoint built from Python values: every field finite (ValueError naming it).
ReferencePoint checked_point(const ReferencePoint& p) {
  for (const ReferenceField& f : reference_fields()) detail::require_finite(f.name, p.*(f.member));
  return p;
}

py::tuple point_tuple(const ReferencePoint& p) {
  const auto& fields = reference_fields();
  py::tuple t(fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) t[i] = p.*(fields[i].member);
  return t;
}

ReferencePoint point_from_kwargs(const py::dict& kwargs) {
  ReferencePoint p;
  for (auto item : kwargs) {
    const auto key = item.first.cast<std::string>();
    bool found = false;
    for (const ReferenceField& f : reference_fields())
      if (key == f.name) {
        p.*(f.member) = to_number(item.second, f.name);
        found = true;
      }
    if (!found) throw InvalidArgument(key, "is not a ReferencePoint field");
  }
  return p;
}

/// ReferenceGenerator with its construction arguments (for properties, repr and pickle)
/// and a mutex: methods run with the GIL released, so two Python threads may call them.
/// The mutex is always taken after the GIL is released (a callback of the thread that
/// holds it re-takes the GIL).
class PyReferenceGenerator {
 public:
  PyReferenceGenerator(const VehicleParams& params, std::shared_ptr<Path> path,
                       const std::string& formulation, std::optional<double> gamma0,
                       std::optional<double> u_R0, double t0, const SolverOptions& options,
                       std::shared_ptr<Current> current)
      : path_(std::move(path)),
        current_(std::move(current)),
        start_{gamma0, u_R0},
        gen_(params, as_path(path_), parse_formulation(formulation), start_, t0, options, current_),
        options_(options) {}

  /// f(generator) with the GIL released, under the re-entrancy-guarded mutex; `call`
  /// names the method ("ReferenceGenerator.at").
  template <class F>
  auto locked(const char* call, F&& f) {
    return run_locked(mutex_, "ReferenceGenerator", call, gen_, std::forward<F>(f));
  }

  const ReferenceGenerator& generator() const { return gen_; }
  const std::shared_ptr<Path>& path() const { return path_; }
  const std::shared_ptr<Current>& current() const { return current_; }
  const ReferenceStart& start() const { return start_; }
  const SolverOptions& options() const { return options_; }

 private:
  std::shared_ptr<Path> path_;
  std::shared_ptr<Current> current_;
  ReferenceStart start_;
  GuardedMutex mutex_;
  ReferenceGenerator gen_;
  SolverOptions options_;
};

const char* kGeneratorDoc =
    R"doc(The reference generator (docs/theory.md#reference-generator): feasible heading, body velocities, accelerations and open-loop forces for a path.

ReferenceGenerator(params, path, formulation="sideslip", gamma0=None, u_R0=None, t0=0.0,
                   *, rtol=1e-8, atol=1e-10, method="adams", current=None)

params: the (controller's) VehicleParams, m11 < m22 required. path: a Path.
formulation: "sideslip" (integrates the side-slip angle gamma; smooth through curvature
sign changes) or "paper" (integrates u_R with the paper's sign switch; cannot start where
omega(t0) = 0). Start: the quasi-steady root of gamma' = 0 at t0 by default, or gamma0
[rad] (|gamma0| < pi/2), or u_R0 [m/s] (0 < u_R0 <= v_P(t0)); at most one.
t0 [s]: start time. rtol, atol: CVODE tolerances; method "adams" or "bdf".
current: the known ocean current (docs/theory.md#ocean-current): None, a Current or a
callable t -> (V_cx, V_cy) [m/s]. With one, the reference follows the path velocity over
the water w = p_R' - V_c (v_P, omega, beta, gamma and u, v are those of w; the points
carry V_cx, V_cy and their rates); |w| reaching 0 is an InfeasibleReferenceError.

at(t) answers for any t >= t0 in any order (an earlier t restarts from t0); sample(t_end,
dt) on the grid t0, t0 + dt, ..., t_end. Both release the GIL. Raises ValueError for bad
arguments, auvtrack.InfeasibleReferenceError (with .time) when u_R reaches zero.)doc";

}  // namespace

SolverOptions solver_options(double rtol, double atol, const std::string& method) {
  SolverOptions o;
  o.rtol = rtol;
  o.atol = atol;
  o.method = parse_method(method);
  o.validate();
  return o;
}

void bind_reference(py::module_& m) {
  using namespace py::literals;

  py::class_<ReferencePoint> point(m, "ReferencePoint",
                                   "All reference signals at one time (SI units; angles in "
                                   "rad, continuous). ReferencePoint(**fields) builds one by "
                                   "hand (missing fields are 0).");
  point.def(
      py::init([](const py::kwargs& kwargs) { return checked_point(point_from_kwargs(kwargs)); }));
  py::tuple names(reference_fields().size());
  py::dict units;
  std::size_t i = 0;
  for (const ReferenceField& f : reference_fields()) {
    auto member = f.member;
    const std::string doc = std::string(f.description) + " [" + f.unit + "]";
    point.def_property_readonly(
        f.name, [member](const ReferencePoint& p) { return p.*member; }, doc.c_str());
    names[i++] = f.name;
    units[f.name] = f.unit;
  }
  py::dict descriptions;
  for (const ReferenceField& f : reference_fields()) descriptions[f.name] = f.description;
  m.attr("REFERENCE_SIGNALS") = names;
  m.attr("REFERENCE_UNITS") = units;
  m.attr("REFERENCE_DESCRIPTIONS") = descriptions;
  point
      .def(
          "to_dict",
          [](const ReferencePoint& p) {
            py::dict d;
            for (const ReferenceField& f : reference_fields()) d[f.name] = p.*(f.member);
            return d;
          },
          "The fields as a dict {name: value}.")
      .def(
          "__eq__",
          [](const ReferencePoint& a, const ReferencePoint& b) {
            return point_tuple(a).equal(point_tuple(b));
          },
          py::is_operator())
      .def("__repr__",
           [](const ReferencePoint& p) {
             std::ostringstream os;
             os.precision(12);
             os << "ReferencePoint(";
             bool first = true;
             for (const ReferenceField& f : reference_fields()) {
               os << (first ? "" : ", ") << f.name << "=" << p.*(f.member);
               first = false;
             }
             os << ")";
             return os.str();
           })
      .def(py::pickle([](const ReferencePoint& p) { return point_tuple(p); },
                      [](const py::tuple& state) {
                        const auto& fields = reference_fields();
                        const StateTuple t(state, fields.size(), "ReferencePoint");
                        ReferencePoint p;
                        for (std::size_t k = 0; k < fields.size(); ++k)
                          p.*(fields[k].member) = t.number(k, fields[k].name);
                        return checked_point(p);
                      }));

  py::class_<PyReferenceGenerator>(m, "ReferenceGenerator", kGeneratorDoc)
      .def(py::init([](const VehicleParams& params, std::shared_ptr<Path> path,
                       const std::string& formulation, std::optional<double> gamma0,
                       std::optional<double> u_R0, double t0, double rtol, double atol,
                       const std::string& method, const py::object& current) {
             return std::make_unique<PyReferenceGenerator>(
                 params, std::move(path), formulation, gamma0, u_R0, t0,
                 solver_options(rtol, atol, method), to_current(current, "current"));
           }),
           "params"_a, "path"_a, "formulation"_a = "sideslip", "gamma0"_a = py::none(),
           "u_R0"_a = py::none(), "t0"_a = 0.0, py::kw_only(), "rtol"_a = 1e-8, "atol"_a = 1e-10,
           "method"_a = "adams", "current"_a = py::none())
      .def(
          "at",
          [](PyReferenceGenerator& g, double t) {
            return g.locked("ReferenceGenerator.at",
                            [t](ReferenceGenerator& gen) { return gen.at(t); });
          },
          "t"_a, "The ReferencePoint at time t [s] >= t0 (GIL released).")
      .def(
          "sample",
          [](PyReferenceGenerator& g, double t_end, double dt) {
            // The streaming ReferenceGenerator::sample(), written straight into the rows of
            // one numpy block, with Ctrl-C checks.
            const std::size_t n = time_grid_size(g.generator().t0(), t_end, dt);
            SignalBlock block(reference_fields().size(), static_cast<py::ssize_t>(n), "sample");
            g.locked("ReferenceGenerator.sample", [&](ReferenceGenerator& gen) {
              gen.sample(t_end, dt, [&block](const ReferencePoint& p) {
                block.write_reference(0, block.next(), p);
              });
              return 0;
            });
            block.require_complete();
            return result_class("ReferenceTrajectory")(**block.reference_views(0));
          },
          "t_end"_a, "dt"_a,
          "The reference on the grid t0, t0 + dt, ..., t_end [s] (t_end itself last) as an "
          "auvtrack.ReferenceTrajectory: the ReferencePoint fields as numpy arrays (views of "
          "one block). The GIL is released while CVODE runs; Ctrl-C is honoured every 2000 "
          "points and at least every 0.1 s.")
      .def_property_readonly(
          "params", [](const PyReferenceGenerator& g) { return g.generator().model().params(); },
          "The VehicleParams the reference is built from.")
      .def_property_readonly("path", &PyReferenceGenerator::path, "The Path.")
      .def_property_readonly("current", &PyReferenceGenerator::current,
                             "The known current (a Current) or None.")
      .def_property_readonly(
          "formulation",
          [](const PyReferenceGenerator& g) {
            return to_string(g.generator().model().formulation());
          },
          "\"sideslip\" or \"paper\".")
      .def_property_readonly(
          "t0", [](const PyReferenceGenerator& g) { return g.generator().t0(); }, "start time [s]")
      .def_property_readonly(
          "gamma0", [](const PyReferenceGenerator& g) { return g.start().gamma0; },
          "the given initial side-slip angle [rad] or None")
      .def_property_readonly(
          "u_R0", [](const PyReferenceGenerator& g) { return g.start().u_R0; },
          "the given initial surge velocity [m/s] or None")
      .def_property_readonly(
          "rtol", [](const PyReferenceGenerator& g) { return g.options().rtol; },
          "relative tolerance")
      .def_property_readonly(
          "atol", [](const PyReferenceGenerator& g) { return g.options().atol; },
          "absolute tolerance")
      .def_property_readonly(
          "method", [](const PyReferenceGenerator& g) { return to_string(g.options().method); },
          "\"adams\" or \"bdf\"")
      .def("__repr__",
           [](const PyReferenceGenerator& g) {
             const ReferenceGenerator& gen = g.generator();
             std::ostringstream os;
             os.precision(17);
             os << "ReferenceGenerator(" << gen.model().params().repr() << ", " << g.path()->repr()
                << ", formulation='" << to_string(gen.model().formulation())
                << "', gamma0=" << optional_repr(g.start().gamma0)
                << ", u_R0=" << optional_repr(g.start().u_R0) << ", t0=" << gen.t0()
                << ", rtol=" << g.options().rtol << ", atol=" << g.options().atol << ", method='"
                << to_string(g.options().method) << "'";
             if (g.current()) os << ", current=" << g.current()->repr();
             os << ")";
             return os.str();
           })
      .def(py::pickle(
          [](const PyReferenceGenerator& g) {
            const ReferenceGenerator& gen = g.generator();
            return py::make_tuple(gen.model().params(), g.path(),
                                  to_string(gen.model().formulation()), g.start().gamma0,
                                  g.start().u_R0, gen.t0(), g.options().rtol, g.options().atol,
                                  to_string(g.options().method), g.current());
          },
          [](const py::tuple& state) {
            const StateTuple t(state, 10, "ReferenceGenerator");
            return std::make_unique<PyReferenceGenerator>(
                t.as<VehicleParams>(0, "params"), t.as<std::shared_ptr<Path>>(1, "path"),
                t.text(2, "formulation"), t.optional_number(3, "gamma0"),
                t.optional_number(4, "u_R0"), t.number(5, "t0"),
                solver_options(t.number(6, "rtol"), t.number(7, "atol"), t.text(8, "method")),
                to_current(py::reinterpret_borrow<py::object>(t[9]), "current"));
          }));
}

}  // namespace auvtrack::python
