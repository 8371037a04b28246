#include <auvtrack/adaptive.hpp>
#include <auvtrack/errors.hpp>
#include <auvtrack/metrics.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace auvtrack {
namespace {

constexpr std::array<MetricSignal, kNumMetricSignals> kSignals = {
    MetricSignal::e_p,         MetricSignal::e_L,        MetricSignal::along_track,
    MetricSignal::cross_track, MetricSignal::path_error, MetricSignal::psi_e};
constexpr std::array<const char*, 7> kErrorStatistics = {"iae", "ise",   "itae",    "rms",
                                                         "max", "final", "settling"};
constexpr std::array<const char*, 5> kEffortStatistics = {"abs_int", "sq_int", "tv", "peak",
                                                          "saturated_fraction"};
constexpr std::array<const char*, 2> kEfforts = {"F_u", "F_r"};
constexpr std::size_t kPsiE = static_cast<std::size_t>(MetricSignal::psi_e);
constexpr std::size_t kPathError = static_cast<std::size_t>(MetricSignal::path_error);
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string number(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::string signal_names() {
  std::string s;
  for (MetricSignal m : kSignals) s += std::string(s.empty() ? "" : ", ") + to_string(m);
  return s;
}

}  // namespace

const char* to_string(MetricSignal s) {
  switch (s) {
    case MetricSignal::e_p:
      return "e_p";
    case MetricSignal::e_L:
      return "e_L";
    case MetricSignal::along_track:
      return "along_track";
    case MetricSignal::cross_track:
      return "cross_track";
    case MetricSignal::path_error:
      return "path_error";
    case MetricSignal::psi_e:
      return "psi_e";
  }
  return "";
}

MetricsInput MetricsInput::of(const Sample& s) {
  MetricsInput in;
  in.t = s.t;
  in.x = s.state[0];
  in.y = s.state[1];
  in.psi = s.state[2];
  in.psi_e = s.errors[2];
  in.F_u = s.forces.F_u;
  in.F_r = s.forces.F_r;
  in.x_R = s.reference.x;
  in.y_R = s.reference.y;
  in.psi_R = s.reference.psi;
  in.x_dot_R = s.reference.x_dot;
  in.y_dot_R = s.reference.y_dot;
  return in;
}

// ------------------------------------------------------------------ options

void MetricsOptions::set_band(double band) { bands.fill(band); }

void MetricsOptions::set_band(const std::string& signal, double band) {
  for (std::size_t i = 0; i < kNumMetricSignals; ++i)
    if (signal == to_string(kSignals[i])) {
      bands[i] = band;
      return;
    }
  throw InvalidArgument("band",
                        "has no signal '" + signal + "' (the signals are " + signal_names() + ")");
}

void MetricsOptions::validate() const {
  if (window) {
    const auto [t_a, t_b] = *window;
    if (!std::isfinite(t_a) || !std::isfinite(t_b) || !(t_a < t_b))
      throw InvalidArgument("window", "(t_a, t_b) must be finite with t_a < t_b, got (" +
                                          number(t_a) + ", " + number(t_b) + ")");
  }
  if (!std::isfinite(lookahead) || !(lookahead > 0))
    throw InvalidArgument("lookahead", "must be finite and > 0 [m], got " + number(lookahead));
  for (std::size_t i = 0; i < kNumMetricSignals; ++i)
    if (!std::isfinite(bands[i]) || !(bands[i] > 0))
      throw InvalidArgument("band", std::string("of ") + to_string(kSignals[i]) +
                                        " must be finite and > 0, got " + number(bands[i]));
  limits.validate();
}

MetricsOptions MetricsOptions::for_controller(const Controller& controller,
                                              double default_lookahead) {
  return for_controller(controller, nullptr, default_lookahead);
}

MetricsOptions MetricsOptions::for_controller(const Controller& controller, PathPtr path,
                                              double default_lookahead) {
  MetricsOptions o;
  o.limits = controller.limits();
  o.lookahead = point_lookahead(controller).value_or(default_lookahead);
  o.path = std::move(path);
  return o;
}

std::optional<double> point_lookahead(const Controller& controller) {
  if (const auto* c = dynamic_cast<const InverseDynamicsController*>(&controller))
    return c->lookahead();
  if (const auto* c = dynamic_cast<const AdaptiveInverseDynamicsController*>(&controller))
    return c->lookahead();
  return std::nullopt;
}

const std::vector<std::pair<std::string, std::string>>& metric_units() {
  static const std::vector<std::pair<std::string, std::string>> table = [] {
    std::vector<std::pair<std::string, std::string>> t;
    for (MetricSignal s : kSignals) {
      const std::string u = s == MetricSignal::psi_e ? "rad" : "m";
      const std::string name = to_string(s);
      const std::array<std::string, 7> units = {u + " s", u + "^2 s", u + " s^2", u, u, u, "s"};
      for (std::size_t k = 0; k < kErrorStatistics.size(); ++k)
        t.emplace_back(name + "_" + kErrorStatistics[k], units[k]);
    }
    for (std::size_t e = 0; e < kEfforts.size(); ++e) {
      const std::string u = e == 0 ? "N" : "N m";
      const std::string u2 = e == 0 ? "N^2" : "N^2 m^2";
      const std::array<std::string, 5> units = {u + " s", u2 + " s", u, u, "1"};
      for (std::size_t k = 0; k < kEffortStatistics.size(); ++k)
        t.emplace_back(std::string(kEfforts[e]) + "_" + kEffortStatistics[k], units[k]);
    }
    return t;
  }();
  return table;
}

// ------------------------------------------------------------------ accumulator

MetricsAccumulator::MetricsAccumulator(const MetricsOptions& options)
    : options_(options),
      has_closest_point_(options.path != nullptr),
      circle_(dynamic_cast<const Circle*>(options.path.get())) {
  options_.validate();
}

double MetricsAccumulator::path_error(double x, double y) {
  if (!has_closest_point_) return kNaN;
  if (circle_) {
    // A circle's closest point is radial, on every branch: its cross_track is the radial
    // offset |p - c| - R, outwards to the left of a clockwise (rate > 0) travel. The same
    // as Circle::closest_point(...).cross_track to rounding, without its arctangent and
    // the sine and cosine of the point it returns.
    const Eigen::Vector2d c = circle_->center();
    const double outward = std::hypot(x - c[0], y - c[1]) - circle_->radius();
    return circle_->rate() > 0 ? outward : -outward;
  }
  ClosestPoint c;
  if (path_s_) {
    c = options_.path->closest_point(x, y, *path_s_);
  } else {
    try {
      c = options_.path->closest_point(x, y);
    } catch (const InvalidArgument& e) {
      // Path's default closest_point: a path without one (FunctionPath). Any other error
      // (a bad query point) is the caller's.
      if (e.parameter() != "path") throw;
      has_closest_point_ = false;
      return kNaN;
    }
  }
  path_s_ = c.s;
  return c.cross_track;
}

MetricsAccumulator::Point MetricsAccumulator::point_of(const MetricsInput& in) {
  const double L = options_.lookahead;
  const double dx = in.x - in.x_R, dy = in.y - in.y_R;
  // (cos b, sin b) of b = atan2(y_R', x_R'): the unit path velocity, without the
  // arctangent and its sine and cosine (the same to an ulp or two); atan2's value where the
  // velocity is zero or not finite.
  double cb, sb;
  const double speed = std::hypot(in.x_dot_R, in.y_dot_R);
  if (speed > 0 && std::isfinite(speed)) {
    cb = in.x_dot_R / speed;
    sb = in.y_dot_R / speed;
  } else {
    const double b = std::atan2(in.y_dot_R, in.x_dot_R);
    cb = std::cos(b);
    sb = std::sin(b);
  }
  const double lx = dx + L * (std::cos(in.psi) - std::cos(in.psi_R));
  const double ly = dy + L * (std::sin(in.psi) - std::sin(in.psi_R));
  Point p;
  p.t = in.t;
  p.v[static_cast<std::size_t>(MetricSignal::e_p)] = std::hypot(dx, dy);
  p.v[static_cast<std::size_t>(MetricSignal::e_L)] = std::hypot(lx, ly);
  p.v[static_cast<std::size_t>(MetricSignal::along_track)] = dx * cb + dy * sb;
  p.v[static_cast<std::size_t>(MetricSignal::cross_track)] = -dx * sb + dy * cb;
  p.v[kPathError] = path_error(in.x, in.y);
  p.v[kPsiE] = in.psi_e;
  p.v[kNumMetricSignals] = in.F_u;
  p.v[kNumMetricSignals + 1] = in.F_r;
  return p;
}

namespace {
/// The point at time t between a (earlier) and b: every value linear in time, psi_e along
/// the shorter arc (wrapped again).
template <class P>
P interpolate(const P& a, const P& b, double t) {
  const double f = (t - a.t) / (b.t - a.t);
  P p;
  p.t = t;
  for (std::size_t i = 0; i < p.v.size(); ++i) p.v[i] = a.v[i] + f * (b.v[i] - a.v[i]);
  p.v[kPsiE] = wrap_angle(a.v[kPsiE] + f * wrap_angle(b.v[kPsiE] - a.v[kPsiE]));
  return p;
}
}  // namespace

void MetricsAccumulator::add(const MetricsInput& in) {
  if (!std::isfinite(in.t)) throw InvalidArgument("t", "must be finite, got " + number(in.t));
  if (added_ > 0 && !(in.t > last_.t))
    throw InvalidArgument("t",
                          "the output points must be added in strictly increasing time "
                          "order, got t = " +
                              number(in.t) + " after t = " + number(last_.t));
  if (window_done_) {  // past t_b: only the time is still needed (order, result()'s range)
    ++added_;
    last_.t = in.t;
    return;
  }
  const Point p = point_of(in);
  if (added_ == 0) first_t_ = p.t;
  ++added_;
  const Point previous = last_;
  last_ = p;
  if (!options_.window) {
    feed(p);
    return;
  }
  const auto [t_a, t_b] = *options_.window;
  if (p.t < t_a || first_t_ > t_a)
    return;  // before the window; or it starts before the
             // run (result() reports that)
  if (fed_ == 0 && p.t > t_a) feed(interpolate(previous, p, t_a));
  if (p.t <= t_b) {
    feed(p);
    window_done_ = p.t == t_b;
  } else {
    // fed_ > 0 here: t_a < t_b < p.t, so the window's start was fed above.
    feed(interpolate(previous, p, t_b));
    window_done_ = true;
  }
}

void MetricsAccumulator::feed(const Point& p) {
  const bool first = fed_ == 0;
  if (first) t_start_ = p.t;
  const Point& q = last_fed_;
  const double dt = first ? 0.0 : p.t - q.t;
  const double tp = p.t - t_start_, tq = first ? 0.0 : q.t - t_start_;
  for (std::size_t i = 0; i < kNumMetricSignals; ++i) {
    ErrorStats& s = errors_[i];
    const double a = std::abs(p.v[i]);
    const double b = first ? a : std::abs(q.v[i]);
    s.iae += 0.5 * (a + b) * dt;
    s.ise += 0.5 * (a * a + b * b) * dt;
    s.itae += 0.5 * (tp * a + tq * b) * dt;
    s.max = first ? a : std::max(s.max, a);
    s.final = a;
    if (a > options_.bands[i]) {
      s.outside = true;
    } else if (s.outside) {
      s.outside = false;
      s.settling = p.t;
    }
  }
  for (std::size_t e = 0; e < 2; ++e) {
    EffortStats& s = effort_[e];
    const std::size_t k = kNumMetricSignals + e;
    const double f = p.v[k], g = first ? f : q.v[k];
    const std::optional<double>& limit = e == 0 ? options_.limits.F_u_max : options_.limits.F_r_max;
    const auto saturated = [&limit](double x) {
      return limit && std::abs(x) >= *limit ? 1.0 : 0.0;
    };
    s.abs_int += 0.5 * (std::abs(f) + std::abs(g)) * dt;
    s.sq_int += 0.5 * (f * f + g * g) * dt;
    s.tv += std::abs(f - g);
    s.peak = first ? std::abs(f) : std::max(s.peak, std::abs(f));
    s.saturated += 0.5 * (saturated(f) + saturated(g)) * dt;
  }
  last_fed_ = p;
  ++fed_;
}

Metrics MetricsAccumulator::result() const {
  if (added_ < 2)
    throw InvalidArgument("window",
                          "needs at least two output points, got " + std::to_string(added_));
  if (options_.window) {
    const auto [t_a, t_b] = *options_.window;
    if (t_a < first_t_ || t_b > last_.t)
      throw InvalidArgument("window", "(t_a, t_b) = (" + number(t_a) + ", " + number(t_b) +
                                          ") must lie inside the run [" + number(first_t_) + ", " +
                                          number(last_.t) + "] s");
  }
  const double length = last_fed_.t - t_start_;
  Metrics m;
  m.reserve(metric_units().size());
  for (std::size_t i = 0; i < kNumMetricSignals; ++i) {
    const ErrorStats& s = errors_[i];
    const std::string name = to_string(kSignals[i]);
    std::array<double, 7> values = {s.iae,
                                    s.ise,
                                    s.itae,
                                    std::sqrt(s.ise / length),
                                    s.max,
                                    s.final,
                                    s.outside ? kNaN : s.settling};
    if (i == kPathError && !has_closest_point_) values.fill(kNaN);  // no path to measure
    for (std::size_t k = 0; k < values.size(); ++k)
      m.emplace_back(name + "_" + kErrorStatistics[k], values[k]);
  }
  for (std::size_t e = 0; e < 2; ++e) {
    const EffortStats& s = effort_[e];
    const std::array<double, 5> values = {s.abs_int, s.sq_int, s.tv, s.peak, s.saturated / length};
    for (std::size_t k = 0; k < values.size(); ++k)
      m.emplace_back(std::string(kEfforts[e]) + "_" + kEffortStatistics[k], values[k]);
  }
  return m;
}

// ------------------------------------------------------------------ stored arrays

namespace {
/// Each field of MetricsInput with the array of MetricsArrays that holds it.
struct ArrayField {
  double MetricsInput::* input;
  const double* MetricsArrays::* array;
};
constexpr std::array<ArrayField, 12> kArrayFields = {{
    {&MetricsInput::t, &MetricsArrays::t},
    {&MetricsInput::x, &MetricsArrays::x},
    {&MetricsInput::y, &MetricsArrays::y},
    {&MetricsInput::psi, &MetricsArrays::psi},
    {&MetricsInput::psi_e, &MetricsArrays::psi_e},
    {&MetricsInput::F_u, &MetricsArrays::F_u},
    {&MetricsInput::F_r, &MetricsArrays::F_r},
    {&MetricsInput::x_R, &MetricsArrays::x_R},
    {&MetricsInput::y_R, &MetricsArrays::y_R},
    {&MetricsInput::psi_R, &MetricsArrays::psi_R},
    {&MetricsInput::x_dot_R, &MetricsArrays::x_dot_R},
    {&MetricsInput::y_dot_R, &MetricsArrays::y_dot_R},
}};
}  // namespace

Metrics compute_metrics(const MetricsArrays& a, const MetricsOptions& options) {
  MetricsAccumulator acc(options);
  for (std::size_t i = 0; i < a.n; ++i) {
    MetricsInput in;
    for (const ArrayField& f : kArrayFields) in.*f.input = (a.*f.array)[i];
    acc.add(in);
  }
  return acc.result();
}

Metrics compute_metrics(const std::vector<Sample>& samples, const MetricsOptions& options) {
  MetricsAccumulator acc(options);
  for (const Sample& s : samples) acc.add(s);
  return acc.result();
}

MetricsRun simulate_metrics(const VehicleParams& plant, PathPtr path, ControllerPtr controller,
                            double t_end, double dt, const MetricsOptions& options,
                            const InitialCondition& initial, const SimulationSetup& setup,
                            const Disturbance& disturbance, const PointObserver& observer) {
  MetricsAccumulator acc(options);  // validates the options before the run
  MetricsRun run;
  // Only what the accumulator reads (ClosedLoopStepper::core_at: the same numbers as the
  // full sample), not the whole Sample of each point.
  const auto sink = [&acc, &observer](const ClosedLoopStepper& st) {
    const double t = st.time();
    if (observer) observer(t);
    const ClosedLoopStepper::Core c = st.core_at(t, st.integrated());
    MetricsInput in;
    in.t = t;
    in.x = c.state[0];
    in.y = c.state[1];
    in.psi = c.state[2];
    in.psi_e = c.psi_e;
    in.F_u = c.forces.F_u;
    in.F_r = c.forces.F_r;
    in.x_R = c.reference.x;
    in.y_R = c.reference.y;
    in.psi_R = c.reference.psi;
    in.x_dot_R = c.reference.x_dot;
    in.y_dot_R = c.reference.y_dot;
    acc.add(in);
  };
  run.stats = simulate_grid(sink, plant, std::move(path), std::move(controller), t_end, dt, initial,
                            setup, disturbance)
                  ->stats();
  run.metrics = acc.result();
  return run;
}

}  // namespace auvtrack
