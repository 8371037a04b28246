/// @file path.cpp
/// Python side of path.hpp: Path, Circle, FigureEight, StraightLine, WaypointPath and
/// CustomPath (a Python callable behind auvtrack::FunctionPath).
#include "common.hpp"

#include <sstream>

namespace auvtrack::python {
namespace {

/// A path given by a Python callable fn(t) -> 2x4 array-like. Composition over
/// FunctionPath (which checks finiteness); keeps the callable for `.fn` and pickling.
class CustomPath final : public Path {
 public:
  explicit CustomPath(py::object fn)
      : fn_(std::make_shared<PyCallable>(std::move(fn), "CustomPath fn")),
        inner_(make_function(fn_), "CustomPath(" + fn_->repr() + ")") {}

  PathDerivatives evaluate(double t) const override { return inner_.evaluate(t); }
  std::string repr() const override { return inner_.repr(); }
  /// Needs the GIL.
  py::object fn() const { return fn_->object(); }

 private:
  static FunctionPath::Function make_function(const PyCallablePtr& fn) {
    if (!PyCallable_Check(fn->object().ptr()))
      throw InvalidArgument("CustomPath fn", "must be callable, got " + fn->repr());
    return [fn](double t) -> PathDerivatives {
      py::gil_scoped_acquire gil;
      py::object value = fn->object()(t);
      auto a = as_float_array(value, "CustomPath fn(t)");
      if (a.ndim() != 2 || a.shape(0) != 2 || a.shape(1) != 4) {
        std::ostringstream os;
        os << "must return a 2x4 array [[x, x', x'', x'''], [y, y', y'', y''']], got shape "
           << shape_string(a) << " at t = " << t;
        throw InvalidArgument("CustomPath fn(t)", os.str());
      }
      auto r = a.unchecked<2>();
      PathDerivatives d;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 4; ++j) d(i, j) = r(i, j);
      return d;
    };
  }

  PyCallablePtr fn_;
  FunctionPath inner_;
};

Eigen::Vector2d point_arg(py::handle obj, const char* name) {
  return to_fixed<2>(obj, name, "(x, y) [m]");
}

py::tuple point_tuple(const Eigen::Vector2d& p) { return py::make_tuple(p[0], p[1]); }

/// Any (N, 2) array-like of numbers as waypoints (the constructor checks the values).
WaypointPath::Waypoints waypoints_arg(py::handle obj) {
  auto a = as_float_array(obj, "waypoints");
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw InvalidArgument(
        "waypoints", "must be an (N, 2) array-like of (x, y) [m], got shape " + shape_string(a));
  auto r = a.unchecked<2>();
  WaypointPath::Waypoints w(r.shape(0), 2);
  for (py::ssize_t i = 0; i < r.shape(0); ++i) {
    w(i, 0) = r(i, 0);
    w(i, 1) = r(i, 1);
  }
  return w;
}

/// The waypoints as a tuple of (x, y) tuples (pickle state, equality, hash).
py::tuple waypoints_tuple(const WaypointPath::Waypoints& w) {
  py::tuple t(w.rows());
  for (Eigen::Index i = 0; i < w.rows(); ++i) t[i] = py::make_tuple(w(i, 0), w(i, 1));
  return t;
}

}  // namespace

void bind_path(py::module_& m) {
  using namespace py::literals;
  const char* evaluate_doc =
      "The derivative table at time t [s]: a (2, 4) array [[x, x', x'', x'''], [y, y', y'', "
      "y''']] in m, m/s, m/s^2, m/s^3.";

  py::class_<Path, std::shared_ptr<Path>>(
      m, "Path", R"doc(A smooth (C^3) planar reference path (x_R(t), y_R(t)); base class.

Built-in: Circle, FigureEight, StraightLine, WaypointPath; user paths: CustomPath(fn).)doc")
      .def("evaluate", &Path::evaluate, "t"_a, evaluate_doc)
      .def(
          "closest_point",
          [](const Path& p, double x, double y, std::optional<double> s_guess) {
            const ClosestPoint c = p.closest_point(x, y, s_guess);
            return py::make_tuple(c.s, c.cross_track, c.x_p, c.y_p, c.tangent_angle);
          },
          "x"_a, "y"_a, "s_guess"_a = py::none(),
          R"doc(The point of the path closest to (x, y) [m].

Returns (s, cross_track, x_p, y_p, tangent_angle): s [m] the arc length from the path
point at t = 0, increasing in the direction of travel; cross_track [m] the signed
distance, positive to the left of the direction of travel; (x_p, y_p) [m] the point;
tangent_angle [rad] = atan2(y', x') there.

Without s_guess: the global closest point (periodic paths: s in [0, one period's
length)). With s_guess [m]: the local minimum of the distance nearest to s_guess, on
the branch of the guess (not wrapped), as a guidance law following a moving point
needs. A CustomPath has no closest point (ValueError).)doc")
      .def("__repr__", &Path::repr);

  py::class_<Circle, Path, std::shared_ptr<Circle>> circle(
      m, "Circle",
      R"doc(Circle x = cx + R sin(theta), y = cy + R cos(theta), theta = rate t + phase.

Circle(radius=10, rate=0.01, center=(0, 0), phase=0)

radius R [m] > 0; rate [rad/s] != 0 (positive: clockwise, as the paper's eq. 23;
negative: counter-clockwise); center (cx, cy) [m]; phase [rad]. The path speed is
v_P = R |rate| and the turn rate omega = -rate.)doc");
  circle
      .def(py::init([](double radius, double rate, const py::object& center, double phase) {
             return std::make_shared<Circle>(radius, rate, point_arg(center, "center"), phase);
           }),
           "radius"_a = 10.0, "rate"_a = 0.01, "center"_a = py::make_tuple(0.0, 0.0),
           "phase"_a = 0.0)
      .def_property_readonly("radius", &Circle::radius, "radius [m]")
      .def_property_readonly("rate", &Circle::rate, "rate of theta [rad/s]")
      .def_property_readonly(
          "center", [](const Circle& c) { return point_tuple(c.center()); }, "center (x, y) [m]")
      .def_property_readonly("phase", &Circle::phase, "theta at t = 0 [rad]");
  auto circle_state = [](const Circle& c) {
    return py::make_tuple(c.radius(), c.rate(), point_tuple(c.center()), c.phase());
  };
  circle.def(py::pickle(circle_state, [](const py::tuple& state) {
    const StateTuple t(state, 4, "Circle");
    return std::make_shared<Circle>(t.number(0, "radius"), t.number(1, "rate"),
                                    point_arg(t[2], "center"), t.number(3, "phase"));
  }));
  value_semantics<Circle>(circle, circle_state);

  py::class_<FigureEight, Path, std::shared_ptr<FigureEight>> eight(
      m, "FigureEight",
      R"doc(Figure eight x = cx + A sin(theta), y = cy + A sin(theta) cos(theta), theta = rate t + phase.

FigureEight(amplitude=20, rate=0.01, center=(0, 0), phase=0)

amplitude A [m] > 0; rate [rad/s] != 0 (negative reverses the direction); center [m];
phase [rad]. The curvature changes sign (omega = 0 at theta = 0, pi, ...).)doc");
  eight
      .def(py::init([](double amplitude, double rate, const py::object& center, double phase) {
             return std::make_shared<FigureEight>(amplitude, rate, point_arg(center, "center"),
                                                  phase);
           }),
           "amplitude"_a = 20.0, "rate"_a = 0.01, "center"_a = py::make_tuple(0.0, 0.0),
           "phase"_a = 0.0)
      .def_property_readonly("amplitude", &FigureEight::amplitude, "amplitude [m]")
      .def_property_readonly("rate", &FigureEight::rate, "rate of theta [rad/s]")
      .def_property_readonly(
          "center", [](const FigureEight& c) { return point_tuple(c.center()); },
          "center (x, y) [m]")
      .def_property_readonly("phase", &FigureEight::phase, "theta at t = 0 [rad]");
  auto eight_state = [](const FigureEight& c) {
    return py::make_tuple(c.amplitude(), c.rate(), point_tuple(c.center()), c.phase());
  };
  eight.def(py::pickle(eight_state, [](const py::tuple& state) {
    const StateTuple t(state, 4, "FigureEight");
    return std::make_shared<FigureEight>(t.number(0, "amplitude"), t.number(1, "rate"),
                                         point_arg(t[2], "center"), t.number(3, "phase"));
  }));
  value_semantics<FigureEight>(eight, eight_state);

  py::class_<StraightLine, Path, std::shared_ptr<StraightLine>> line(
      m, "StraightLine", R"doc(Straight line (x, y) = start + speed t (cos(heading), sin(heading)).

StraightLine(start=(0, 0), heading=0, speed=0.2)

start [m]; heading [rad] (counter-clockwise from the x axis); speed [m/s] > 0.)doc");
  line.def(py::init([](const py::object& start, double heading, double speed) {
             return std::make_shared<StraightLine>(point_arg(start, "start"), heading, speed);
           }),
           "start"_a = py::make_tuple(0.0, 0.0), "heading"_a = 0.0, "speed"_a = 0.2)
      .def_property_readonly(
          "start", [](const StraightLine& l) { return point_tuple(l.start()); },
          "position at t = 0 (x, y) [m]")
      .def_property_readonly("heading", &StraightLine::heading, "direction [rad]")
      .def_property_readonly("speed", &StraightLine::speed, "speed [m/s]");
  auto line_state = [](const StraightLine& l) {
    return py::make_tuple(point_tuple(l.start()), l.heading(), l.speed());
  };
  line.def(py::pickle(line_state, [](const py::tuple& state) {
    const StateTuple t(state, 3, "StraightLine");
    return std::make_shared<StraightLine>(point_arg(t[0], "start"), t.number(1, "heading"),
                                          t.number(2, "speed"));
  }));
  value_semantics<StraightLine>(line, line_state);

  py::class_<WaypointPath, Path, std::shared_ptr<WaypointPath>> wp(
      m, "WaypointPath", R"doc(A path through waypoints, travelled at constant speed.

WaypointPath(waypoints, speed, closed=False, degree=5)

waypoints: (N, 2) array-like of (x, y) [m], finite, no two consecutive equal, N >= 2
(closed: >= 3 distinct; a last point equal to the first is accepted and dropped);
speed [m/s] > 0; degree: odd, 5 <= degree <= 15.

The curve is the interpolating spline of the given degree (C^(degree-1)) through the
waypoints with chord-length knots. Open: at each end the first derivative is the unit
direction of the end chord and the derivatives of order 2 .. (degree - 1) / 2 are zero
(the path starts and ends straight); defined for t in [0, duration], a time outside
raises ValueError. Closed: periodic through the first waypoint, periodic in t. The
path is parameterized by arc length (s = speed t), so its speed is exactly `speed`
and its time derivatives up to third order are analytic. See
docs/theory.md#paths.)doc");
  wp.def(py::init([](const py::object& waypoints, double speed, bool closed, int degree) {
           return std::make_shared<WaypointPath>(waypoints_arg(waypoints), speed, closed, degree);
         }),
         "waypoints"_a, "speed"_a, "closed"_a = false, "degree"_a = 5)
      .def_property_readonly(
          "waypoints",
          [](const WaypointPath& p) {
            const auto& w = p.waypoints();
            py::array_t<double> a({py::ssize_t(w.rows()), py::ssize_t(2)});
            auto r = a.mutable_unchecked<2>();
            for (Eigen::Index i = 0; i < w.rows(); ++i) {
              r(i, 0) = w(i, 0);
              r(i, 1) = w(i, 1);
            }
            return a;
          },
          "The waypoints as given, an (N, 2) array [m] (a copy).")
      .def_property_readonly("speed", &WaypointPath::speed, "speed [m/s]")
      .def_property_readonly("closed", &WaypointPath::closed, "whether the path is a loop")
      .def_property_readonly("degree", &WaypointPath::degree, "degree of the spline")
      .def_property_readonly("length", &WaypointPath::length,
                             "arc length [m] (closed: of one loop)")
      .def_property_readonly("duration", &WaypointPath::duration, "length / speed [s]")
      .def_property_readonly("max_curvature", &WaypointPath::max_curvature,
                             "max |curvature| over the path [1/m]")
      .def_property_readonly(
          "waypoint_arc_lengths",
          [](const WaypointPath& p) { return to_numpy(p.waypoint_arc_lengths()); },
          "arc length s [m] of each distinct waypoint (0 for the first)")
      .def("curvature", &WaypointPath::curvature, "s"_a,
           "Signed curvature [1/m] at arc length s [m] (positive turning left); open paths: "
           "s in [0, length], closed: periodic.");
  auto wp_state = [](const WaypointPath& p) {
    return py::make_tuple(waypoints_tuple(p.waypoints()), p.speed(), p.closed(), p.degree());
  };
  wp.def(py::pickle(wp_state, [](const py::tuple& state) {
    const StateTuple t(state, 4, "WaypointPath");
    return std::make_shared<WaypointPath>(waypoints_arg(t[0]), t.number(1, "speed"),
                                          t.as<bool>(2, "closed"), t.as<int>(3, "degree"));
  }));
  value_semantics<WaypointPath>(wp, wp_state);

  py::class_<CustomPath, Path, std::shared_ptr<CustomPath>>(m, "CustomPath",
                                                            R"doc(A path given by a Python callable.

CustomPath(fn)

fn(t) takes the time t [s] and returns a 2x4 array-like
[[x, x', x'', x'''], [y, y', y'', y''']] (m, m/s, m/s^2, m/s^3); the path must be C^3
and have non-zero speed. A wrong shape or a non-finite entry raises ValueError naming
CustomPath; an exception raised by fn propagates unchanged. fn is called with the GIL
held (simulations release it otherwise). Picklable when fn is (a module-level function).)doc")
      .def(py::init([](const py::object& fn) { return std::make_shared<CustomPath>(fn); }), "fn"_a)
      .def_property_readonly("fn", &CustomPath::fn, "The callable fn(t).")
      .def(py::pickle([](const CustomPath& p) { return py::make_tuple(p.fn()); },
                      [](const py::tuple& state) {
                        return std::make_shared<CustomPath>(py::reinterpret_borrow<py::object>(
                            StateTuple(state, 1, "CustomPath")[0]));
                      }));
}

}  // namespace auvtrack::python
