/// @file current.cpp
/// Python side of current.hpp: Current, ConstantCurrent, GaussMarkovCurrent,
/// TabulatedCurrent and CustomCurrent (a Python callable behind auvtrack::FunctionCurrent),
/// and the parsing of the `current` / `known_current` arguments of the other bindings.
#include "common.hpp"

#include <cmath>
#include <sstream>

namespace auvtrack::python {
namespace {

/// A current given by a Python callable: fn(t) -> (V_cx, V_cy), derivatives by central
/// differences, or fn(t) -> 2x3 table. Composition over FunctionCurrent (which checks
/// finiteness); keeps the callable for `.fn` and pickling.
class CustomCurrent final : public Current {
 public:
  CustomCurrent(py::object fn, bool table, double step)
      : fn_(std::make_shared<PyCallable>(std::move(fn), "CustomCurrent fn")),
        table_(table),
        step_(step),
        inner_(make_inner(fn_, table, step)) {}

  CurrentDerivatives derivatives(double t) const override { return inner_->derivatives(t); }
  std::string repr() const override { return inner_->repr(); }
  /// Needs the GIL.
  py::object fn() const { return fn_->object(); }
  bool table() const noexcept { return table_; }
  double step() const noexcept { return step_; }

 private:
  static std::shared_ptr<FunctionCurrent> make_inner(const PyCallablePtr& fn, bool table,
                                                     double step) {
    if (!PyCallable_Check(fn->object().ptr()))
      throw InvalidArgument("CustomCurrent fn", "must be callable, got " + fn->repr());
    // Checked with derivatives=True too, where it is not used: the value is kept (the step
    // property, pickling) and an invalid one must not be accepted silently.
    detail::require_positive("step", step);
    std::ostringstream description;
    description.precision(17);
    description << "CustomCurrent(" << fn->repr();
    if (table) {
      description << ", derivatives=True)";
      return FunctionCurrent::from_derivatives(
          [fn](double t) -> CurrentDerivatives {
            py::gil_scoped_acquire gil;
            py::object value = fn->object()(t);
            auto a = as_float_array(value, "CustomCurrent fn(t)");
            if (a.ndim() != 2 || a.shape(0) != 2 || a.shape(1) != 3) {
              std::ostringstream os;
              os << "must return a 2x3 array [[V_cx, V_cx', V_cx''], [V_cy, V_cy', V_cy'']], "
                    "got shape "
                 << shape_string(a) << " at t = " << t;
              throw InvalidArgument("CustomCurrent fn(t)", os.str());
            }
            auto r = a.unchecked<2>();
            CurrentDerivatives d;
            for (int i = 0; i < 2; ++i)
              for (int j = 0; j < 3; ++j) d(i, j) = r(i, j);
            return d;
          },
          description.str());
    }
    if (step != FunctionCurrent::kDefaultStep) description << ", step=" << step;
    description << ")";
    return FunctionCurrent::from_velocity(
        [fn](double t) -> Eigen::Vector2d {
          py::gil_scoped_acquire gil;
          py::object value = fn->object()(t);
          return to_fixed<2>(value, "CustomCurrent fn(t)", "(V_cx, V_cy) [m/s]");
        },
        description.str(), step);
  }

  PyCallablePtr fn_;
  bool table_;
  double step_;
  std::shared_ptr<FunctionCurrent> inner_;
};

/// seed: an integer (int, numpy integer; not bool) in [0, 2**64).
std::uint64_t seed_arg(const py::object& obj) {
  const auto bad = [&obj]() {
    return InvalidArgument(
        "seed", "must be an integer in [0, 2**64), got " + py::repr(obj).cast<std::string>());
  };
  if (PyBool_Check(obj.ptr())) throw bad();
  PyObject* index = PyNumber_Index(obj.ptr());
  if (!index) {
    PyErr_Clear();
    throw bad();
  }
  const unsigned long long v = PyLong_AsUnsignedLongLong(index);
  Py_DECREF(index);
  if (v == static_cast<unsigned long long>(-1) && PyErr_Occurred()) {
    PyErr_Clear();
    throw bad();
  }
  return static_cast<std::uint64_t>(v);
}

/// speed_bounds: (min, max) [m/s], max may be inf.
std::pair<double, double> bounds_arg(const py::object& obj) {
  auto a = as_float_array(obj, "speed_bounds");
  if (a.ndim() != 1 || a.shape(0) != 2)
    throw InvalidArgument(
        "speed_bounds",
        "must be two numbers (speed_min, speed_max) [m/s], got shape " + shape_string(a));
  // Their values (finite minimum, ordering, containing the mean) are checked by
  // GaussMarkovParams::validate(), which names speed_bounds too.
  return {a.at(0), a.at(1)};
}

std::shared_ptr<GaussMarkovCurrent> make_gauss_markov(double mean_speed, double mean_direction,
                                                      double mu_speed, double sigma_speed,
                                                      double mu_direction, double sigma_direction,
                                                      const py::object& speed_bounds,
                                                      double sample_interval,
                                                      const py::object& seed) {
  GaussMarkovParams p;
  p.mean_speed = mean_speed;
  p.mean_direction = mean_direction;
  p.mu_speed = mu_speed;
  p.sigma_speed = sigma_speed;
  p.mu_direction = mu_direction;
  p.sigma_direction = sigma_direction;
  std::tie(p.speed_min, p.speed_max) = bounds_arg(speed_bounds);
  p.sample_interval = sample_interval;
  p.seed = seed_arg(seed);
  return std::make_shared<GaussMarkovCurrent>(p);
}

py::tuple gauss_markov_state(const GaussMarkovCurrent& c) {
  const GaussMarkovParams& p = c.params();
  return py::make_tuple(p.mean_speed, p.mean_direction, p.mu_speed, p.sigma_speed, p.mu_direction,
                        p.sigma_direction, py::make_tuple(p.speed_min, p.speed_max),
                        p.sample_interval, py::int_(p.seed));
}

std::vector<double> series_arg(const py::object& obj, const char* name) {
  auto a = as_float_array(obj, name);
  if (a.ndim() != 1)
    throw InvalidArgument(name, "must be a 1-D sequence of numbers, got shape " + shape_string(a));
  return std::vector<double>(a.data(), a.data() + a.shape(0));
}

py::tuple tabulated_state(const TabulatedCurrent& c) {
  return py::make_tuple(to_numpy(c.t()), to_numpy(c.V_cx()), to_numpy(c.V_cy()));
}

const char* kCurrentDoc =
    R"doc(A spatially uniform ocean current V_c(t) = (V_cx, V_cy) [m/s] in the inertial frame; base class (docs/theory.md#ocean-current).

Built-in: ConstantCurrent, GaussMarkovCurrent, TabulatedCurrent; user currents:
CustomCurrent(fn), or a plain callable fn(t) -> (V_cx, V_cy) wherever a current is
accepted. A direction is where the water flows toward, counter-clockwise from the x axis.
Immutable and thread-safe.)doc";

const char* kGaussMarkovDoc =
    R"doc(Speed and direction as first-order Gauss-Markov processes (docs/theory.md#ocean-current).

GaussMarkovCurrent(mean_speed, mean_direction, mu_speed, sigma_speed, mu_direction,
                   sigma_direction, speed_bounds=(0.0, inf), sample_interval=1.0, seed=0)

Both processes X (speed U [m/s], direction D [rad]) are sampled exactly on t_k = k h
(h = sample_interval [s] > 0), starting at their means:
    X_{k+1} = mean + exp(-mu h) (X_k - mean) + sigma sqrt((1 - exp(-2 mu h)) / (2 mu)) xi_k
with mu [1/s] > 0 (the inverse correlation time), sigma >= 0 (m/s^1.5 for the speed,
rad/s^0.5 for the direction), the speed clipped to speed_bounds = (min, max) [m/s]
(0 <= min <= mean_speed <= max, max may be inf), and xi_k standard normals drawn by a
generator implemented in the C++ core from seed (an integer in [0, 2**64)): the same seed
gives the same current on every platform. U(t) and D(t) are the uniform cubic B-splines
of the samples (twice continuously differentiable, within the bounds), and
V_c = U (cos D, sin D). Samples are generated on demand (at most 10^7).)doc";

}  // namespace

std::shared_ptr<Current> to_current(const py::object& obj, const char* name) {
  if (obj.is_none()) return nullptr;
  if (py::isinstance<Current>(obj)) return obj.cast<std::shared_ptr<Current>>();
  if (PyCallable_Check(obj.ptr()) && !py::isinstance<py::type>(obj))
    return std::make_shared<CustomCurrent>(obj, false, FunctionCurrent::kDefaultStep);
  throw InvalidArgument(name,
                        "must be None, a current (ConstantCurrent, GaussMarkovCurrent, "
                        "TabulatedCurrent, CustomCurrent) or a callable t -> (V_cx, V_cy), got " +
                            py::repr(obj).cast<std::string>());
}

std::shared_ptr<Current> to_known_current(const py::object& obj,
                                          const std::shared_ptr<Current>& plant) {
  if (py::isinstance<py::str>(obj)) {
    const auto s = obj.cast<std::string>();
    if (s == "exact") return plant;
    throw InvalidArgument("known_current",
                          "must be None, \"exact\" (the plant's current), a current or a "
                          "callable t -> (V_cx, V_cy), got \"" +
                              s + "\"");
  }
  return to_current(obj, "known_current");
}

void bind_current(py::module_& m) {
  using namespace py::literals;

  py::class_<Current, std::shared_ptr<Current>>(m, "Current", kCurrentDoc)
      .def(
          "velocity", [](const Current& c, double t) -> Eigen::Vector2d { return c.velocity(t); },
          "t"_a, py::call_guard<py::gil_scoped_release>(),
          "(V_cx, V_cy) [m/s] at time t [s], shape (2,).")
      .def("derivatives", &Current::derivatives, "t"_a, py::call_guard<py::gil_scoped_release>(),
           "The table at time t [s]: a (2, 3) array [[V_cx, V_cx', V_cx''], [V_cy, V_cy', "
           "V_cy'']] in m/s, m/s^2, m/s^3.")
      .def("__repr__", &Current::repr);

  py::class_<ConstantCurrent, Current, std::shared_ptr<ConstantCurrent>> constant(
      m, "ConstantCurrent", R"doc(A constant current V_c = speed (cos(direction), sin(direction)).

ConstantCurrent(speed, direction)

speed [m/s] finite and >= 0; direction [rad] finite: where the water flows toward,
counter-clockwise from the x axis.)doc");
  constant
      .def(py::init([](double speed, double direction) {
             return std::make_shared<ConstantCurrent>(speed, direction);
           }),
           "speed"_a, "direction"_a)
      .def_property_readonly("speed", &ConstantCurrent::speed, "speed [m/s]")
      .def_property_readonly("direction", &ConstantCurrent::direction,
                             "direction the water flows toward [rad]");
  auto constant_state = [](const ConstantCurrent& c) {
    return py::make_tuple(c.speed(), c.direction());
  };
  constant.def(py::pickle(constant_state, [](const py::tuple& state) {
    const StateTuple t(state, 2, "ConstantCurrent");
    return std::make_shared<ConstantCurrent>(t.number(0, "speed"), t.number(1, "direction"));
  }));
  value_semantics<ConstantCurrent>(constant, constant_state);

  py::class_<GaussMarkovCurrent, Current, std::shared_ptr<GaussMarkovCurrent>> gm(
      m, "GaussMarkovCurrent", kGaussMarkovDoc);
  gm.def(py::init(&make_gauss_markov), "mean_speed"_a, "mean_direction"_a, "mu_speed"_a,
         "sigma_speed"_a, "mu_direction"_a, "sigma_direction"_a,
         "speed_bounds"_a = py::make_tuple(0.0, std::numeric_limits<double>::infinity()),
         "sample_interval"_a = 1.0, "seed"_a = 0);
  const auto gm_field = [&gm](const char* name, double GaussMarkovParams::* member,
                              const char* doc) {
    gm.def_property_readonly(
        name, [member](const GaussMarkovCurrent& c) { return c.params().*member; }, doc);
  };
  gm_field("mean_speed", &GaussMarkovParams::mean_speed, "mean speed [m/s]");
  gm_field("mean_direction", &GaussMarkovParams::mean_direction, "mean direction [rad]");
  gm_field("mu_speed", &GaussMarkovParams::mu_speed, "speed process rate mu [1/s]");
  gm_field("sigma_speed", &GaussMarkovParams::sigma_speed, "speed process sigma [m/s^1.5]");
  gm_field("mu_direction", &GaussMarkovParams::mu_direction, "direction process rate mu [1/s]");
  gm_field("sigma_direction", &GaussMarkovParams::sigma_direction,
           "direction process sigma [rad/s^0.5]");
  gm_field("sample_interval", &GaussMarkovParams::sample_interval, "sample interval h [s]");
  gm.def_property_readonly(
        "speed_bounds",
        [](const GaussMarkovCurrent& c) {
          return py::make_tuple(c.params().speed_min, c.params().speed_max);
        },
        "(speed_min, speed_max) [m/s]")
      .def_property_readonly(
          "seed", [](const GaussMarkovCurrent& c) { return py::int_(c.params().seed); },
          "the generator's seed (int)")
      .def_property_readonly("max_time", &GaussMarkovCurrent::max_time,
                             "The last time [s] velocity() and derivatives() accept: (10**7 - 3) "
                             "sample_interval (at most 10**7 samples)")
      .def(
          "samples",
          [](const GaussMarkovCurrent& c, py::ssize_t n) {
            if (n < 0) throw InvalidArgument("n", "must be >= 0, got " + std::to_string(n));
            if (static_cast<std::size_t>(n) > GaussMarkovCurrent::kMaxSamples)
              throw InvalidArgument("n", "must be at most " +
                                             std::to_string(GaussMarkovCurrent::kMaxSamples) +
                                             ", got " + std::to_string(n));
            std::vector<Eigen::Vector2d> s;
            {
              py::gil_scoped_release release;
              s = c.samples(static_cast<std::size_t>(n));
            }
            py::array_t<double> a({n, py::ssize_t{2}});
            auto w = a.mutable_unchecked<2>();
            for (py::ssize_t i = 0; i < n; ++i) w(i, 0) = s[i][0], w(i, 1) = s[i][1];
            return a;
          },
          "n"_a,
          "The first n samples (U_k [m/s], D_k [rad]) at t_k = k sample_interval, shape (n, 2).")
      .def(py::pickle(&gauss_markov_state, [](const py::tuple& state) {
        const StateTuple t(state, 9, "GaussMarkovCurrent");
        return make_gauss_markov(
            t.number(0, "mean_speed"), t.number(1, "mean_direction"), t.number(2, "mu_speed"),
            t.number(3, "sigma_speed"), t.number(4, "mu_direction"), t.number(5, "sigma_direction"),
            py::reinterpret_borrow<py::object>(t[6]), t.number(7, "sample_interval"),
            py::reinterpret_borrow<py::object>(t[8]));
      }));
  value_semantics<GaussMarkovCurrent>(gm, &gauss_markov_state);

  py::class_<TabulatedCurrent, Current, std::shared_ptr<TabulatedCurrent>> tab(
      m, "TabulatedCurrent", R"doc(A current through data: a natural cubic spline per component.

TabulatedCurrent(t, V_cx, V_cy)

t [s]: at least 4 strictly increasing times; V_cx, V_cy [m/s]: the components there
(the same length); all finite. Defined on [t[0], t[-1]] only: outside, velocity() and
derivatives() (and a simulation reaching there) raise ValueError naming t. simulate()
may run up to t[-1]; a Stepper needs stop_time=t[-1] for that (its solver steps ahead).)doc");
  tab.def(py::init([](const py::object& t, const py::object& V_cx, const py::object& V_cy) {
            return std::make_shared<TabulatedCurrent>(series_arg(t, "t"), series_arg(V_cx, "V_cx"),
                                                      series_arg(V_cy, "V_cy"));
          }),
          "t"_a, "V_cx"_a, "V_cy"_a)
      .def_property_readonly(
          "t", [](const TabulatedCurrent& c) { return to_numpy(c.t()); }, "times [s] (a copy)")
      .def_property_readonly(
          "V_cx", [](const TabulatedCurrent& c) { return to_numpy(c.V_cx()); },
          "x components [m/s] (a copy)")
      .def_property_readonly(
          "V_cy", [](const TabulatedCurrent& c) { return to_numpy(c.V_cy()); },
          "y components [m/s] (a copy)")
      .def(py::pickle(&tabulated_state, [](const py::tuple& state) {
        const StateTuple t(state, 3, "TabulatedCurrent");
        return std::make_shared<TabulatedCurrent>(
            series_arg(py::reinterpret_borrow<py::object>(t[0]), "t"),
            series_arg(py::reinterpret_borrow<py::object>(t[1]), "V_cx"),
            series_arg(py::reinterpret_borrow<py::object>(t[2]), "V_cy"));
      }));
  value_semantics<TabulatedCurrent>(tab, [](const TabulatedCurrent& c) {
    return py::make_tuple(py::tuple(py::cast(c.t())), py::tuple(py::cast(c.V_cx())),
                          py::tuple(py::cast(c.V_cy())));
  });

  py::class_<CustomCurrent, Current, std::shared_ptr<CustomCurrent>>(
      m, "CustomCurrent", R"doc(A current given by a Python callable.

CustomCurrent(fn, derivatives=False, step=0.01)

derivatives=False: fn(t) takes the time t [s] and returns (V_cx, V_cy) [m/s]; the first
and second time derivatives are fourth-order central differences with step h = step [s]
(fn is called at t, t +- h, t +- 2h; error O(h^4)):
    V'  = (-V(t+2h) + 8 V(t+h) - 8 V(t-h) + V(t-2h)) / (12 h)
    V'' = (-V(t+2h) + 16 V(t+h) - 30 V(t) + 16 V(t-h) - V(t-2h)) / (12 h^2)
derivatives=True: fn(t) returns the whole table [[V_cx, V_cx', V_cx''], [V_cy, V_cy',
V_cy'']] (exact derivatives; step is not used, but must still be finite and > 0). The
current must be twice continuously differentiable. A plain callable passed where a
current is expected is wrapped as CustomCurrent(fn). A wrong shape or a non-finite value
raises ValueError naming CustomCurrent; an exception raised by fn propagates unchanged.
fn is called with the GIL held (simulations release it otherwise). Picklable when fn is
(a module-level function).)doc")
      .def(py::init([](const py::object& fn, bool derivatives, double step) {
             return std::make_shared<CustomCurrent>(fn, derivatives, step);
           }),
           "fn"_a, "derivatives"_a = false, "step"_a = FunctionCurrent::kDefaultStep)
      .def_property_readonly("fn", &CustomCurrent::fn, "The callable fn(t).")
      .def_property_readonly("has_derivatives", &CustomCurrent::table,
                             "True when fn gives the whole table (derivatives=True).")
      .def_property_readonly("step", &CustomCurrent::step, "difference step h [s]")
      .def(py::pickle(
          [](const CustomCurrent& c) { return py::make_tuple(c.fn(), c.table(), c.step()); },
          [](const py::tuple& state) {
            const StateTuple t(state, 3, "CustomCurrent");
            return std::make_shared<CustomCurrent>(py::reinterpret_borrow<py::object>(t[0]),
                                                   t.as<bool>(1, "derivatives"),
                                                   t.number(2, "step"));
          }));
}

}  // namespace auvtrack::python
