#pragma once
/// @file metrics.hpp
/// Tracking metrics of a closed-loop run on its output grid (docs/guidance.md#metrics).
///
/// One MetricsAccumulator is fed the output points in time order, either as they are
/// computed (a SampleSink of simulate(): nothing stored) or from stored arrays
/// (compute_metrics): both feed the same accumulator, so they give the same numbers.
///
/// Signals, at every output point (p = (x, y), p_R = (x_R, y_R)):
///   e_p          = |p - p_R|                                        [m]
///   along_track  = (p - p_R) . (cos b, sin b)                       [m]
///   cross_track  = (p - p_R) . (-sin b, cos b), positive to the left [m]
///                  with b = atan2(y_R', x_R') the path direction at the reference point
///                  (over ground; not the reference's beta, which is over the water when
///                  a current is known)
///   path_error   = the signed distance from p to the path by its closest point,
///                  ClosestPoint::cross_track, positive to the left of the direction of
///                  travel                                           [m]
///   e_L          = |p + L (cos psi, sin psi) - p_R - L (cos psi_R, sin psi_R)|     [m]
///                  with L the controller's look-ahead distance; L = 1 m (or the
///                  MetricsOptions::lookahead given) for a controller without a look-ahead
///                  point (PaperInverseDynamicsController, LOSController: its lookahead
///                  distance Delta is a guidance parameter along the path, not a point on
///                  the vehicle)
///   psi_e        = wrap(psi - psi_R)                                [rad]
/// Statistics of each signal's absolute value over the window [t_a, t_b] (trapezoid rule
/// on the output points in the window; a window end between two output points gets the
/// linear interpolation of the signals there, psi_e interpolated along the shorter arc):
///   iae, ise, itae (time from t_a), rms = sqrt(ise / (t_b - t_a)), max, final (at t_b),
///   settling: the first point in the window from which on the value stays <= band
///   (absolute time [s]; NaN when the last point is outside the band).
/// Effort, for F_u [N] and F_r [N m]: abs_int (integral of |F|), sq_int (of F^2), tv
/// (total variation over the points), peak (max |F|), saturated_fraction (the time with
/// |F| at the controller's limit over t_b - t_a; 0 without a limit).
///
/// path_error follows the closest point along the path: the first output point takes the
/// global closest point (Path::closest_point without a guess), every later one the local
/// closest point nearest to the previous point's arc length s (s_guess), so on a
/// self-crossing path (FigureEight) it stays on the branch being travelled instead of
/// jumping to the other one where that is nearer (on a Circle every branch gives the same
/// value, the radial offset, computed in closed form). Every output point up to the window's
/// end is tracked, also those before its start. On an open WaypointPath the closest point
/// may be an end, where cross_track is the offset normal to the end tangent. Without a path
/// (MetricsOptions::path null) or with a path that has no closest_point (FunctionPath), the
/// path_error keys are present with NaN values, so the key set is always the same.

#include <auvtrack/controller.hpp>
#include <auvtrack/simulator.hpp>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace auvtrack {

/// The error signals of the metrics, in key order.
enum class MetricSignal { e_p, e_L, along_track, cross_track, path_error, psi_e };
constexpr std::size_t kNumMetricSignals = 6;
/// "e_p", "e_L", "along_track", "cross_track", "path_error", "psi_e".
const char* to_string(MetricSignal s);

/// The numbers one output point contributes (a Sample holds them all).
struct MetricsInput {
  double t = 0;
  double x = 0, y = 0, psi = 0;        ///< over-ground pose [m, m, rad]
  double psi_e = 0;                    ///< heading error, wrapped [rad]
  double F_u = 0, F_r = 0;             ///< controller output [N, N m]
  double x_R = 0, y_R = 0, psi_R = 0;  ///< reference pose [m, m, rad]
  double x_dot_R = 0, y_dot_R = 0;     ///< path velocity at the reference point [m/s]

  static MetricsInput of(const Sample& s);
};

/// The look-ahead distance L [m] of a controller that has a look-ahead point
/// (InverseDynamicsController, AdaptiveInverseDynamicsController), else none
/// (PaperInverseDynamicsController, LOSController).
std::optional<double> point_lookahead(const Controller& controller);

struct MetricsOptions {
  /// (t_a, t_b) [s] with t_a < t_b inside the run; empty: the whole run.
  std::optional<std::pair<double, double>> window;
  /// L [m] > 0 of the look-ahead-point error e_L.
  double lookahead = 1.0;
  /// The controller's limits: the saturation level of the effort metrics.
  ActuatorLimits limits{};
  /// The path of the run, for path_error (null, or a path without closest_point: the
  /// path_error keys are NaN).
  PathPtr path;
  /// Band [m or rad] > 0 of the settling time, per MetricSignal (default 0.01 m, 0.01 rad).
  std::array<double, kNumMetricSignals> bands{0.01, 0.01, 0.01, 0.01, 0.01, 0.01};

  /// The same band for every signal.
  void set_band(double band);
  /// The band of one signal by name; throws InvalidArgument("band", ...) for an unknown name.
  void set_band(const std::string& signal, double band);
  /// Throws InvalidArgument naming "window", "lookahead", "band" or the limit.
  void validate() const;

  /// The lookahead and the limits of `controller`: point_lookahead(controller), else
  /// `default_lookahead` [m]; no path (the path_error keys are NaN).
  static MetricsOptions for_controller(const Controller& controller,
                                       double default_lookahead = 1.0);
  /// The same with the path of the run (for path_error).
  static MetricsOptions for_controller(const Controller& controller, PathPtr path,
                                       double default_lookahead = 1.0);
};

/// Flat (key, value) pairs in key order: "<signal>_<statistic>" for each MetricSignal and
/// statistic (iae, ise, itae, rms, max, final, settling), then F_u_* and F_r_*
/// (abs_int, sq_int, tv, peak, saturated_fraction).
using Metrics = std::vector<std::pair<std::string, double>>;

/// Every key of Metrics in order with its SI unit ("m s", "rad", "N^2 s", "1", ...).
const std::vector<std::pair<std::string, std::string>>& metric_units();

/// Streaming metrics: add() the output points in strictly increasing time order, then
/// result(). Holds a fixed number of numbers, whatever the run's length.
class MetricsAccumulator {
 public:
  /// Throws InvalidArgument for invalid options (MetricsOptions::validate).
  explicit MetricsAccumulator(const MetricsOptions& options = {});

  /// Throws InvalidArgument("t", ...) unless t is finite and later than the previous point;
  /// an error of the path's closest_point (other than a path without one) propagates.
  void add(const MetricsInput& in);
  void add(const Sample& s) { add(MetricsInput::of(s)); }
  /// The metrics of the points so far. Throws InvalidArgument("window", ...) when the
  /// window is not inside [first t, last t] of the points, or when fewer than two points
  /// were added.
  Metrics result() const;
  const MetricsOptions& options() const noexcept { return options_; }

 private:
  static constexpr std::size_t kValues = kNumMetricSignals + 2;  // + F_u, F_r
  struct Point {
    double t = 0;
    std::array<double, kValues> v{};
  };
  struct ErrorStats {
    double iae = 0, ise = 0, itae = 0, max = 0, final = 0;
    double settling = 0;
    bool outside = true;  ///< no point inside the band since the last point outside it
  };
  struct EffortStats {
    double abs_int = 0, sq_int = 0, tv = 0, peak = 0, saturated = 0;
  };

  Point point_of(const MetricsInput& in);
  /// path_error of (x, y), tracking the closest point from the previous point's s.
  double path_error(double x, double y);
  void feed(const Point& p);

  MetricsOptions options_;
  std::size_t added_ = 0;
  Point last_{};              ///< the last point added
  Point last_fed_{};          ///< the last point inside the window
  std::size_t fed_ = 0;       ///< points inside the window so far
  bool window_done_ = false;  ///< t_b reached
  double first_t_ = 0, t_start_ = 0;
  std::array<ErrorStats, kNumMetricSignals> errors_{};
  std::array<EffortStats, 2> effort_{};
  bool has_closest_point_ = false;  ///< a path with closest_point (known after the first add)
  std::optional<double> path_s_;    ///< arc length [m] of the previous point's closest point
  const Circle* circle_ = nullptr;  ///< the path when a Circle (its closest point in closed form)
};

/// Stored arrays of n output points, one pointer per signal (all of length n).
struct MetricsArrays {
  std::size_t n = 0;
  const double *t = nullptr, *x = nullptr, *y = nullptr, *psi = nullptr, *psi_e = nullptr;
  const double *F_u = nullptr, *F_r = nullptr;
  const double *x_R = nullptr, *y_R = nullptr, *psi_R = nullptr;
  const double *x_dot_R = nullptr, *y_dot_R = nullptr;
};

/// The metrics of stored arrays: a MetricsAccumulator fed point by point.
Metrics compute_metrics(const MetricsArrays& arrays, const MetricsOptions& options = {});
/// The metrics of a stored simulation.
Metrics compute_metrics(const std::vector<Sample>& samples, const MetricsOptions& options = {});

/// Called with the time [s] of each output point of a metrics-only run.
using PointObserver = std::function<void(double t)>;

/// The metrics of a closed-loop run and its solver statistics (simulate_metrics).
struct MetricsRun {
  Metrics metrics;
  SolverStats stats;
};

/// A metrics-only run: simulate() on the grid time_grid(setup.t0, t_end, dt) with every
/// output sample fed to a MetricsAccumulator as it is computed, so no output arrays are
/// built. The same numbers, bit for bit, as compute_metrics() of the stored simulate() of
/// the same arguments (the same samples reach the same accumulator in the same order).
/// `options` as for MetricsAccumulator (MetricsOptions::for_controller(*controller, path)
/// gives the controller's lookahead and limits and the run's path). Throws what simulate()
/// throws (InvalidArgument, InfeasibleReference, SolverError) and InvalidArgument
/// ("window", ...) for a window outside the run. `observer`, when given, is called with the
/// time of every output point, before the accumulator (a progress or interrupt check; an
/// exception it throws ends the run). Only the quantities the accumulator reads are
/// evaluated at each point (ClosedLoopStepper::core_at).
MetricsRun simulate_metrics(const VehicleParams& plant, PathPtr path, ControllerPtr controller,
                            double t_end, double dt, const MetricsOptions& options,
                            const InitialCondition& initial = InitialCondition::on_reference(),
                            const SimulationSetup& setup = {}, const Disturbance& disturbance = {},
                            const PointObserver& observer = nullptr);

}  // namespace auvtrack
