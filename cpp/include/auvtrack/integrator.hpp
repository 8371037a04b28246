#pragma once
/// @file integrator.hpp
/// The one wrapper around SUNDIALS CVODE. No installed header includes a SUNDIALS header.
///
/// RAII over the CVODE memory, context, vector and solvers; Adams-Moulton or BDF, both
/// with Newton iteration on a dense direct solver (difference-quotient Jacobian).
/// Output is CVODE's dense interpolant: advance(t) integrates in CV_NORMAL mode past t and
/// interpolates, so an output grid costs no restarts. Exceptions thrown by the
/// right-hand side are caught in the C trampoline, reported to CVODE as an unrecoverable
/// failure and rethrown by advance() once CVODE has returned.

#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace auvtrack {

enum class Method { Adams, BDF };
/// "adams" / "bdf"; throws InvalidArgument("method", ...) otherwise.
Method parse_method(const std::string& name);
std::string to_string(Method m);

struct SolverOptions {
  double rtol = 1e-8;   ///< relative tolerance, > 0
  double atol = 1e-10;  ///< absolute tolerance, > 0
  Method method = Method::Adams;
  long max_steps = 100000;  ///< internal steps allowed between two outputs
  double max_step = 0.0;    ///< largest internal step [s]; 0 = unlimited
  void validate() const;
};

/// Counters accumulated over the life of an integrator (across restarts).
struct SolverStats {
  long steps = 0;
  long rhs_evaluations = 0;
  long error_test_failures = 0;
  long nonlinear_iterations = 0;
  long nonlinear_failures = 0;
  long jacobian_evaluations = 0;  ///< difference-quotient Jacobians (8 RHS calls each for 8 states)
  long linear_solver_setups = 0;  ///< factorizations of I - gamma J
  long restarts = 0;
  double last_step = 0.0;
  std::map<std::string, double> as_map() const;
};

class Integrator {
 public:
  /// ydot = f(t, y); y and ydot have `size` entries.
  using Rhs = std::function<void(double t, const double* y, double* ydot)>;

  Integrator(int size, Rhs rhs, const SolverOptions& options);
  ~Integrator();
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  /// (Re)start at (t0, y0). The first call initializes, later calls reinitialize.
  void reset(double t0, const double* y0);
  /// Integrate to tout (>= time()) and write y(tout) to yout. CVODE never evaluates the
  /// right-hand side beyond `stop_time` (>= tout; default: no limit), e.g. the end of the
  /// interval on which the right-hand side is defined. Otherwise it steps past tout and
  /// interpolates, which costs no restart on an output grid.
  void advance(double tout, double* yout, double stop_time = kNoStopTime);
  /// The same with stop_time = tout when `stop_exactly` (where the right-hand side has a
  /// kink at tout, e.g. piecewise-linear inputs).
  void advance(double tout, double* yout, bool stop_exactly) {
    advance(tout, yout, stop_exactly ? tout : kNoStopTime);
  }
  static constexpr double kNoStopTime = std::numeric_limits<double>::infinity();
  /// Right after a (re)start, an advance over at most kShortAdvance * max(|t|, 1 s), or
  /// kShortAdvanceToStop * max(|t|, 1 s) when the stop time lies that close too (CVODE's
  /// first step is unreliable over so short an interval), is integrated by classical
  /// Runge-Kutta steps (order 4, step doubling to the solver tolerance) from the last
  /// output; CVODE then starts from where it stood at the next advance.
  static constexpr double kShortAdvance = 4 * std::numeric_limits<double>::epsilon();
  static constexpr double kShortAdvanceToStop = 1000 * std::numeric_limits<double>::epsilon();

  double time() const noexcept { return t_; }
  int size() const noexcept { return n_; }
  const SolverOptions& options() const noexcept { return options_; }
  SolverStats stats() const;

 private:
  bool advance_too_short_to_start(double tout, double* yout, double stop_time);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int n_;
  double t_ = 0.0;
  SolverOptions options_;
  SolverStats accumulated_;
};

}  // namespace auvtrack
