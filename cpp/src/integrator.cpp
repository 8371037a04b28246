// The single CVODE wrapper: the only code of the project that calls CVODE. Its private
// numerics (fixed-length vector kernels, the small direct solver) are in
// vector_kernels.cpp and dense_solver.cpp.
#include <auvtrack/errors.hpp>
#include <auvtrack/integrator.hpp>

#include "dense_solver.hpp"
#include "vector_kernels.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>
#include <sundials/sundials_version.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#if SUNDIALS_VERSION_MAJOR < 6
#error "auvtrack needs SUNDIALS 6 or newer"
#endif

namespace auvtrack {

Method parse_method(const std::string& name) {
  if (name == "adams") return Method::Adams;
  if (name == "bdf") return Method::BDF;
  throw InvalidArgument("method", "must be \"adams\" or \"bdf\" (got \"" + name + "\")");
}

std::string to_string(Method m) { return m == Method::Adams ? "adams" : "bdf"; }

void SolverOptions::validate() const {
  detail::require_positive("rtol", rtol);
  detail::require_positive("atol", atol);
  if (max_steps <= 0) throw InvalidArgument("max_steps", "must be > 0");
  detail::require_non_negative("max_step", max_step);
}

std::map<std::string, double> SolverStats::as_map() const {
  return {{"steps", double(steps)},
          {"rhs_evaluations", double(rhs_evaluations)},
          {"error_test_failures", double(error_test_failures)},
          {"nonlinear_iterations", double(nonlinear_iterations)},
          {"nonlinear_failures", double(nonlinear_failures)},
          {"jacobian_evaluations", double(jacobian_evaluations)},
          {"linear_solver_setups", double(linear_solver_setups)},
          {"restarts", double(restarts)},
          {"last_step", last_step}};
}

namespace {
/// Relative width (of max(|t|, 1 s)) below which the time a path becomes infeasible is
/// located: far above the rounding of t (about 4500 units), far below any path's time
/// scale.
constexpr double kInfeasibleBracket = 1e-12;
}  // namespace

struct Integrator::Impl {
  Rhs rhs;
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  bool initialized = false;
  double tstop = kNoStopTime;  // the stop time active in CVODE
  bool failed = false;         // the last advance failed: CVODE's state is past t_
  std::exception_ptr pending;  // exception thrown by the right-hand side
  std::unique_ptr<InfeasibleReference> infeasible;  // last one seen during this advance
  // The bracket of a path-caused infeasibility during this advance: the latest time the
  // right-hand side succeeded at, and the earliest later time the path failed at.
  double feasible_until = -std::numeric_limits<double>::infinity();
  double infeasible_from = std::numeric_limits<double>::infinity();
  std::string last_message;  // last message of CVODE's error handler
  std::vector<double> last;  // state at the integrator's current output time

  ~Impl() {
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }

  static int trampoline(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    const double* yp = N_VGetArrayPointer(y);
    double* dp = N_VGetArrayPointer(ydot);
    const auto n = N_VGetLength(y);
    try {
      self->rhs(double(t), yp, dp);
    } catch (const InfeasibleReference& e) {
      if (e.cause() == InfeasibleReference::Cause::Reference) {
        self->pending = std::current_exception();
        return -1;
      }
      // The path itself stops being feasible at some time (independent of the state):
      // recoverable, so CVODE retries with smaller steps and closes in on that time, where
      // advance() reports it (else the time would be that of the first evaluation past it,
      // up to one large step later). Once the last feasible time and this one are within
      // kInfeasibleBracket of each other the time is located: unrecoverable from then on
      // (CVODE would otherwise keep stepping at rounding-sized steps below it, up to
      // max_steps, since t + h rounds to t there).
      self->infeasible = std::make_unique<InfeasibleReference>(e);
      const double t_fail = double(t);
      if (t_fail > self->feasible_until) {
        self->infeasible_from = std::min(self->infeasible_from, t_fail);
        const double scale = std::max(std::abs(t_fail), 1.0);
        if (self->infeasible_from - self->feasible_until <= kInfeasibleBracket * scale) {
          self->pending = std::make_exception_ptr(
              InfeasibleReference(self->feasible_until, e.reason(), e.cause()));
          return -1;
        }
      }
      return 1;
    } catch (const NonFiniteValue&) {
      // A non-finite value in the model's functions (a trial state or its forces
      // overflowing): the same as a non-finite derivative below.
      return 1;
    } catch (...) {
      // Never let a C++ exception cross CVODE's C frames: remember it, fail unrecoverably.
      self->pending = std::current_exception();
      return -1;
    }
    for (decltype(N_VGetLength(y)) i = 0; i < n; ++i)
      if (!std::isfinite(dp[i])) return 1;  // recoverable: CVODE retries with a smaller step
    // Feasible at t: a path failure at or before it was not a barrier in time.
    self->feasible_until = std::max(self->feasible_until, double(t));
    if (double(t) >= self->infeasible_from)
      self->infeasible_from = std::numeric_limits<double>::infinity();
    return 0;
  }

#if SUNDIALS_VERSION_MAJOR >= 7
  static void on_error(int, const char* func, const char*, const char* msg, SUNErrCode, void* data,
                       SUNContext) {
    auto* self = static_cast<Impl*>(data);
    self->last_message = std::string(func ? func : "") + ": " + (msg ? msg : "");
  }
#else
  static void on_error(int, const char* module, const char* function, char* msg, void* data) {
    auto* self = static_cast<Impl*>(data);
    self->last_message = std::string(module ? module : "") + "::" + (function ? function : "") +
                         ": " + (msg ? msg : "");
  }
#endif
};

namespace {
/// CVODE's name of a return flag. CVodeGetReturnFlagName returns a malloc'ed string that
/// the caller owns.
std::string flag_name_of(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string out = name ? name : "CV_UNKNOWN";
  std::free(name);
  return out;
}

void check(int flag, const char* what, double t) {
  if (flag < 0) throw SolverError(flag, flag_name_of(flag), t, std::string("in ") + what);
}
}  // namespace

Integrator::Integrator(int size, Rhs rhs, const SolverOptions& options)
    : impl_(std::make_unique<Impl>()), n_(size), options_(options) {
  if (size <= 0) throw InvalidArgument("size", "must be > 0");
  if (!rhs) throw InvalidArgument("rhs", "must be callable");
  options.validate();
  impl_->rhs = std::move(rhs);
#if SUNDIALS_VERSION_MAJOR >= 7
  if (SUNContext_Create(SUN_COMM_NULL, &impl_->ctx) != 0) throw Error("SUNContext_Create failed");
  SUNContext_ClearErrHandlers(impl_->ctx);
  SUNContext_PushErrHandler(impl_->ctx, &Impl::on_error, impl_.get());
#else
  if (SUNContext_Create(nullptr, &impl_->ctx) != 0) throw Error("SUNContext_Create failed");
#endif
  impl_->y = N_VNew_Serial(size, impl_->ctx);
  if (!impl_->y) throw Error("N_VNew_Serial failed");
  detail::install_vector_kernels(impl_->y, size);  // CVODE's vectors are clones of y
  N_VConst(0.0, impl_->y);
  impl_->mem = CVodeCreate(options.method == Method::Adams ? CV_ADAMS : CV_BDF, impl_->ctx);
  if (!impl_->mem) throw Error("CVodeCreate failed");
#if SUNDIALS_VERSION_MAJOR < 7
  CVodeSetErrHandlerFn(impl_->mem, &Impl::on_error, impl_.get());
#endif
}

Integrator::~Integrator() = default;

void Integrator::reset(double t0, const double* y0) {
  detail::require_finite("t0", t0);
  for (int i = 0; i < n_; ++i)
    if (!std::isfinite(y0[i])) throw InvalidArgument("initial state", "must be finite");
  double* yp = N_VGetArrayPointer(impl_->y);
  for (int i = 0; i < n_; ++i) yp[i] = y0[i];
  impl_->last.assign(y0, y0 + n_);
  impl_->failed = false;
  // After a (re)start the stop time is set again by the next advance (NaN equals nothing):
  // one left from before may lie behind the new start time.
  impl_->tstop = std::numeric_limits<double>::quiet_NaN();
  void* mem = impl_->mem;
  if (!impl_->initialized) {
    check(CVodeInit(mem, &Impl::trampoline, t0, impl_->y), "CVodeInit", t0);
    check(CVodeSStolerances(mem, options_.rtol, options_.atol), "CVodeSStolerances", t0);
    check(CVodeSetUserData(mem, impl_.get()), "CVodeSetUserData", t0);
    check(CVodeSetMaxNumSteps(mem, options_.max_steps), "CVodeSetMaxNumSteps", t0);
    if (options_.max_step > 0)
      check(CVodeSetMaxStep(mem, options_.max_step), "CVodeSetMaxStep", t0);
    // Newton iteration with a dense direct solver (difference-quotient Jacobian) for both
    // methods. The closed loop is mildly stiff (gain poles at |lambda| = sqrt(K_P) = 5 /s,
    // forces of kN in the transient): with fixed-point iteration Adams is held to steps of
    // ~0.05 s by corrector divergence; with Newton it takes ~4.6x fewer steps at the same
    // local error control (benchmarks/, docs/performance.md).
    impl_->A = SUNDenseMatrix(n_, n_, impl_->ctx);
    if (impl_->A) detail::install_matrix_kernels(impl_->A, n_);
    impl_->LS = detail::new_small_solver(n_, impl_->ctx);
    if (!impl_->A || !impl_->LS) throw Error("dense linear solver creation failed");
    check(CVodeSetLinearSolver(mem, impl_->LS, impl_->A), "CVodeSetLinearSolver", t0);
    impl_->initialized = true;
  } else {
    accumulated_ = stats();
    accumulated_.restarts += 1;
    check(CVodeReInit(mem, t0, impl_->y), "CVodeReInit", t0);
  }
  t_ = t0;
}

void Integrator::advance(double tout, double* yout, double stop_time) {
  if (!impl_->initialized) throw Error("Integrator::advance called before reset");
  detail::require_finite("t", tout);
  if (tout < t_) throw InvalidArgument("t", "must be >= the current time " + detail::exact(t_));
  if (tout == t_) {  // nothing to integrate: the last output (or y0 after a reset)
    for (int i = 0; i < n_; ++i) yout[i] = impl_->last[i];
    return;
  }
  if (impl_->failed) {
    // After a failure CVODE's internal time may lie beyond t_ (an exception thrown from the
    // right-hand side mid-step): continue from the last good output instead.
    const std::vector<double> y_last = impl_->last;
    reset(t_, y_last.data());
  }
  if (!(stop_time >= tout))
    throw InvalidArgument("stop_time", "must be >= the output time " + detail::exact(tout));
  if (advance_too_short_to_start(tout, yout, stop_time)) return;
  if (stop_time != impl_->tstop) {
    // CVODE refuses a stop time behind its internal time, which may lie past the last
    // output (its last step went beyond it): such a stop time is reached from the last
    // output, after a restart there.
    sunrealtype t_n = t_;
    if (CVodeGetCurrentTime(impl_->mem, &t_n) == CV_SUCCESS && stop_time < double(t_n)) {
      const std::vector<double> y_last = impl_->last;
      reset(t_, y_last.data());
    }
    // A stop time stays active after CVODE returns at it (SUNDIALS 6.4) and across
    // CVodeReInit, so the active value is tracked and replaced when it changes; an
    // infinite stop time never binds (6.4 has no CVodeClearStopTime).
    check(CVodeSetStopTime(impl_->mem, stop_time), "CVodeSetStopTime", t_);
    impl_->tstop = stop_time;
  }
  sunrealtype tret = t_;
  impl_->pending = nullptr;
  impl_->infeasible.reset();
  impl_->feasible_until = -std::numeric_limits<double>::infinity();
  impl_->infeasible_from = std::numeric_limits<double>::infinity();
  impl_->last_message.clear();
  const int flag = CVode(impl_->mem, tout, impl_->y, &tret, CV_NORMAL);
  if (impl_->pending) {
    auto e = impl_->pending;
    impl_->pending = nullptr;
    impl_->failed = true;
    std::rethrow_exception(e);
  }
  if (flag < 0) {
    impl_->failed = true;
    sunrealtype tcur = tret;
    CVodeGetCurrentTime(impl_->mem, &tcur);
    // CVODE could not get past a time beyond which the reference is infeasible: that is
    // the error, at the last time it reached (the infeasibility lies within one failed
    // step of it).
    if (impl_->infeasible)
      throw InfeasibleReference(std::max(double(tcur), t_), impl_->infeasible->reason(),
                                impl_->infeasible->cause());
    throw SolverError(flag, flag_name_of(flag), double(tcur), impl_->last_message);
  }
  t_ = tout;
  const double* yp = N_VGetArrayPointer(impl_->y);
  for (int i = 0; i < n_; ++i) yout[i] = impl_->last[i] = yp[i];
}

bool Integrator::advance_too_short_to_start(double tout, double* yout, double stop_time) {
  // CVODE's first step after a (re)start needs an interval of many roundings of the time:
  // below two it refuses (CV_TOO_CLOSE); from t = 0 its first-step estimate underflows
  // below about 1e-283 s and the corrector fails; and below about a hundred, with the stop
  // time that close, it returns there before its first step has covered the interval.
  // Such an interval is integrated here instead, by classical Runge-Kutta steps (order 4)
  // from the last output, each accepted when it agrees with two half steps to the solver
  // tolerance (so a fast mode, h |lambda| large, is resolved by shorter steps, not
  // amplified). CVODE stays where it started and integrates from there at the next
  // advance, as it would have.
  long cvode_steps = 0;
  sunrealtype t_start = t_;
  if (CVodeGetNumSteps(impl_->mem, &cvode_steps) != CV_SUCCESS || cvode_steps != 0 ||
      CVodeGetCurrentTime(impl_->mem, &t_start) != CV_SUCCESS)
    return false;
  const double scale = std::max({std::abs(double(t_start)), std::abs(tout), 1.0});
  const bool stop_near = stop_time - double(t_start) <= kShortAdvanceToStop * scale;
  if (tout - double(t_start) > (stop_near ? kShortAdvanceToStop : kShortAdvance) * scale)
    return false;

  const auto n = std::size_t(n_);
  // A failure of the right-hand side within the interval is the error, as it is: CVODE
  // would meet it there too (a non-finite derivative, which CVODE would retry with a
  // smaller step, is a solver error at its time). Nothing changes before the interval is
  // done: the integrator stays at the last output.
  const auto fail = [](int flag, double t, const std::string& what) {
    return SolverError(flag, flag_name_of(flag), t,
                       what +
                           " (in the Runge-Kutta steps over an interval too short for "
                           "CVODE to start over)");
  };
  std::vector<double> k1(n), k2(n), k3(n), k4(n), stage(n);
  const auto evaluate = [&](double t, const std::vector<double>& at, std::vector<double>& k) {
    accumulated_.rhs_evaluations += 1;
    try {
      impl_->rhs(t, at.data(), k.data());
    } catch (const NonFiniteValue& e) {
      throw fail(CV_RHSFUNC_FAIL, t, e.what());
    }
    for (double d : k)
      if (!std::isfinite(d)) throw fail(CV_RHSFUNC_FAIL, t, "the right-hand side is not finite");
  };
  const auto rk4 = [&](double t0, const std::vector<double>& y0, double t1) {
    const double h = t1 - t0, t_half = t0 + 0.5 * h;
    const auto stage_at = [&](const std::vector<double>& k,
                              double c) -> const std::vector<double>& {
      for (std::size_t i = 0; i < n; ++i) stage[i] = y0[i] + c * h * k[i];
      return stage;
    };
    evaluate(t0, y0, k1);
    evaluate(t_half, stage_at(k1, 0.5), k2);
    evaluate(t_half, stage_at(k2, 0.5), k3);
    evaluate(t1, stage_at(k3, 1.0), k4);
    std::vector<double> y1(n);
    for (std::size_t i = 0; i < n; ++i)
      y1[i] = y0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return y1;
  };
  double t = t_, h = tout - t_;
  std::vector<double> y = impl_->last;
  long steps = 0;
  while (t < tout) {
    if (++steps > options_.max_steps)
      throw fail(CV_TOO_MUCH_WORK, t,
                 "more than max_steps = " + std::to_string(options_.max_steps) + " steps");
    const double t_next = tout - t <= h ? tout : t + h;
    const double t_mid = t + 0.5 * (t_next - t);
    std::vector<double> full = rk4(t, y, t_next);
    if (!(t_mid > t && t_mid < t_next)) {  // the times leave no shorter step
      y = std::move(full);
      t = t_next;
      continue;
    }
    std::vector<double> two = rk4(t_mid, rk4(t, y, t_mid), t_next);
    double error = 0.0;  // CVODE's weights, in the max norm
    for (std::size_t i = 0; i < n; ++i)
      error = std::max(
          error, std::abs(two[i] - full[i]) / (options_.rtol * std::abs(two[i]) + options_.atol));
    if (error <= 1.0) {
      y = std::move(two);
      h = 2.0 * (t_next - t);
      t = t_next;
    } else {
      h = 0.5 * (t_next - t);
    }
  }
  for (std::size_t i = 0; i < n; ++i) yout[i] = impl_->last[i] = y[i];
  t_ = tout;
  return true;
}

SolverStats Integrator::stats() const {
  SolverStats s = accumulated_;
  if (!impl_->initialized) return s;
  long v = 0;
  void* mem = impl_->mem;
  if (CVodeGetNumSteps(mem, &v) == CV_SUCCESS) s.steps += v;
  if (CVodeGetNumRhsEvals(mem, &v) == CV_SUCCESS) s.rhs_evaluations += v;
  if (CVodeGetNumErrTestFails(mem, &v) == CV_SUCCESS) s.error_test_failures += v;
  if (CVodeGetNumNonlinSolvIters(mem, &v) == CV_SUCCESS) s.nonlinear_iterations += v;
  if (CVodeGetNumNonlinSolvConvFails(mem, &v) == CV_SUCCESS) s.nonlinear_failures += v;
  sunrealtype h = 0;
  if (CVodeGetLastStep(mem, &h) == CV_SUCCESS && h != 0) s.last_step = double(h);
  if (impl_->LS) {
    long fe_ls = 0;
    if (CVodeGetNumLinRhsEvals(mem, &fe_ls) == CV_SUCCESS) s.rhs_evaluations += fe_ls;
    if (CVodeGetNumJacEvals(mem, &v) == CV_SUCCESS) s.jacobian_evaluations += v;
    if (CVodeGetNumLinSolvSetups(mem, &v) == CV_SUCCESS) s.linear_solver_setups += v;
  }
  return s;
}

}  // namespace auvtrack
