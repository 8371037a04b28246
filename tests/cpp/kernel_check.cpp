// Test support for the Integrator's private numerics: each replaced kernel against
// SUNDIALS' own serial and dense implementations on random data (see kernel_check.hpp).
#include "kernel_check.hpp"

#include "dense_solver.hpp"
#include "vector_kernels.hpp"

#include <auvtrack/errors.hpp>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_version.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <random>
#include <string>

namespace auvtrack::test_support {

namespace {
/// A SUNDIALS context owned for the duration of a scope.
struct ContextGuard {
  SUNContext ctx = nullptr;
  ContextGuard() {
#if SUNDIALS_VERSION_MAJOR >= 7
    if (SUNContext_Create(SUN_COMM_NULL, &ctx) != 0) throw Error("SUNContext_Create failed");
#else
    if (SUNContext_Create(nullptr, &ctx) != 0) throw Error("SUNContext_Create failed");
#endif
  }
  ~ContextGuard() { SUNContext_Free(&ctx); }
  ContextGuard(const ContextGuard&) = delete;
  ContextGuard& operator=(const ContextGuard&) = delete;
};

/// Five vectors of length n, destroyed with the scope.
struct VectorSet {
  static constexpr int kCount = 5;
  N_Vector v[kCount] = {};
  ~VectorSet() {
    for (N_Vector x : v)
      if (x) N_VDestroy(x);
  }
};
}  // namespace

std::map<std::string, double> integrator_kernel_discrepancies(int n, unsigned seed) {
  if (n <= 0) throw InvalidArgument("n", "must be > 0");
  ContextGuard guard;
  VectorSet ref, fast;  // SUNDIALS' serial kernels (fused ones enabled) / auvtrack's kernels
  for (int i = 0; i < VectorSet::kCount; ++i) {
    ref.v[i] = N_VNew_Serial(n, guard.ctx);
    if (!ref.v[i]) throw Error("N_VNew_Serial failed");
    N_VEnableFusedOps_Serial(ref.v[i], 1);
  }
  fast.v[0] = N_VNew_Serial(n, guard.ctx);
  if (!fast.v[0]) throw Error("N_VNew_Serial failed");
  detail::install_vector_kernels(fast.v[0], n);
  for (int i = 1; i < VectorSet::kCount; ++i) fast.v[i] = N_VClone(fast.v[0]);  // as CVODE does

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), pos(0.5, 2.0);
  // v0, v1: values in [-1, 1]; v2: weights in [0.5, 2]; v3: signed, |.| in [0.5, 2]
  // (divisors); v4: output.
  auto fill = [&]() {
    for (int i = 0; i < n; ++i) {
      const double a = uni(rng), b = uni(rng), w = pos(rng), d = (uni(rng) < 0 ? -1 : 1) * pos(rng);
      const double values[4] = {a, b, w, d};
      for (int k = 0; k < 4; ++k) {
        NV_DATA_S(ref.v[k])[i] = values[k];
        NV_DATA_S(fast.v[k])[i] = values[k];
      }
    }
  };
  std::map<std::string, double> out;
  // Largest |difference| of vector k between the two sets, relative to max(1, |ref|).
  auto vector_diff = [&](int k) {
    double d = 0.0, scale = 1.0;
    for (int i = 0; i < n; ++i) {
      d = std::max(d, std::abs(NV_DATA_S(ref.v[k])[i] - NV_DATA_S(fast.v[k])[i]));
      scale = std::max(scale, std::abs(NV_DATA_S(ref.v[k])[i]));
    }
    return d / scale;
  };
  auto scalar_diff = [](double a, double b) {
    return std::abs(a - b) / std::max(1.0, std::abs(a));
  };
  auto record = [&out](const std::string& name, double d) {
    out[name] = std::max(out.count(name) ? out[name] : 0.0, d);
  };
  // op(set) writes the vectors listed in `results` (v4, or for in-place forms v0, v1...).
  auto vector_op = [&](const std::string& name, std::initializer_list<int> results, auto&& op) {
    fill();
    op(ref);
    op(fast);
    for (int k : results) record(name, vector_diff(k));
  };
  // Every fast vector, clones included, must carry auvtrack's kernels, and the
  // reference vectors SUNDIALS' own (else the comparison is of a kernel with itself).
  {
    int missing = 0;
    for (int i = 0; i < VectorSet::kCount; ++i) {
      const N_Vector_Ops f = fast.v[i]->ops, r = ref.v[i]->ops;
      if (f->nvlinearsum == r->nvlinearsum || f->nvwrmsnorm == r->nvwrmsnorm ||
          f->nvlinearcombination == r->nvlinearcombination ||
          f->nvlinearsum != fast.v[0]->ops->nvlinearsum)
        ++missing;
    }
    out["vectors_without_kernels"] = missing;
  }
  auto scalar_op = [&](const std::string& name, auto&& op) {
    fill();
    record(name, scalar_diff(op(ref), op(fast)));
  };
  for (double a : {1.0, -1.0, 0.75}) {
    for (double b : {1.0, -1.0, -0.3}) {
      for (int z : {4, 0, 1})  // a separate result, z == x, z == y
        vector_op("linear_sum", {z},
                  [&](VectorSet& s) { N_VLinearSum(a, s.v[0], b, s.v[1], s.v[z]); });
    }
  }
  vector_op("const", {4}, [](VectorSet& s) { N_VConst(0.37, s.v[4]); });
  vector_op("prod", {4}, [](VectorSet& s) { N_VProd(s.v[0], s.v[1], s.v[4]); });
  vector_op("div", {4}, [](VectorSet& s) { N_VDiv(s.v[0], s.v[3], s.v[4]); });
  vector_op("scale", {4}, [](VectorSet& s) { N_VScale(-1.7, s.v[0], s.v[4]); });
  vector_op("scale", {0}, [](VectorSet& s) { N_VScale(1.0, s.v[0], s.v[0]); });
  vector_op("abs", {4}, [](VectorSet& s) { N_VAbs(s.v[0], s.v[4]); });
  vector_op("inv", {4}, [](VectorSet& s) { N_VInv(s.v[3], s.v[4]); });
  vector_op("add_const", {4}, [](VectorSet& s) { N_VAddConst(s.v[0], 0.5, s.v[4]); });
  scalar_op("dot", [](VectorSet& s) { return double(N_VDotProd(s.v[0], s.v[1])); });
  scalar_op("max_norm", [](VectorSet& s) { return double(N_VMaxNorm(s.v[0])); });
  scalar_op("wrms_norm", [](VectorSet& s) { return double(N_VWrmsNorm(s.v[0], s.v[2])); });
  scalar_op("weighted_square_sum",
            [](VectorSet& s) { return double(N_VWSqrSumLocal(s.v[0], s.v[2])); });
  scalar_op("min", [](VectorSet& s) { return double(N_VMin(s.v[0])); });
  for (int nvec = 1; nvec <= 4; ++nvec) {
    sunrealtype c[4] = {0.5, -1.25, 2.0, 0.125};
    vector_op("linear_combination", {4}, [&](VectorSet& s) {
      N_Vector X[4] = {s.v[0], s.v[1], s.v[2], s.v[3]};
      N_VLinearCombination(nvec, c, X, s.v[4]);
    });
    vector_op("linear_combination", {0}, [&](VectorSet& s) {  // z = X[0], as CVODE uses it
      N_Vector X[4] = {s.v[0], s.v[1], s.v[2], s.v[3]};
      N_VLinearCombination(nvec, c, X, s.v[0]);
    });
  }
  vector_op("scale_add_multi", {4, 2}, [](VectorSet& s) {  // Z[1] == Y[1], as in CVODE
    sunrealtype a[2] = {0.5, -2.0};
    N_Vector Y[2] = {s.v[1], s.v[2]}, Z[2] = {s.v[4], s.v[2]};
    N_VScaleAddMulti(2, a, s.v[0], Y, Z);
  });
  vector_op("scale_vector_array", {4, 1}, [](VectorSet& s) {
    sunrealtype c[2] = {3.0, -0.5};
    N_Vector X[2] = {s.v[0], s.v[1]}, Z[2] = {s.v[4], s.v[1]};
    N_VScaleVectorArray(2, c, X, Z);
  });
  vector_op("linear_sum_vector_array", {4, 1}, [](VectorSet& s) {
    N_Vector X[2] = {s.v[0], s.v[1]}, Y[2] = {s.v[2], s.v[3]}, Z[2] = {s.v[4], s.v[1]};
    N_VLinearSumVectorArray(2, 0.25, X, -1.5, Y, Z);
  });
  vector_op("const_vector_array", {4, 1}, [](VectorSet& s) {
    N_Vector Z[2] = {s.v[4], s.v[1]};
    N_VConstVectorArray(2, -0.8, Z);
  });
  {
    fill();
    sunrealtype a[2], b[2];
    N_Vector Xr[2] = {ref.v[0], ref.v[1]}, Wr[2] = {ref.v[2], ref.v[2]};
    N_Vector Xf[2] = {fast.v[0], fast.v[1]}, Wf[2] = {fast.v[2], fast.v[2]};
    N_VWrmsNormVectorArray(2, Xr, Wr, a);
    N_VWrmsNormVectorArray(2, Xf, Wf, b);
    record("wrms_norm_vector_array", std::max(scalar_diff(a[0], b[0]), scalar_diff(a[1], b[1])));
  }

  // The dense-matrix operations of a setup against SUNDIALS' own: clone, copy into the
  // clone (as CVLS saves and restores J), scale-add-identity.
  {
    SUNMatrix R = SUNDenseMatrix(n, n, guard.ctx);
    SUNMatrix F = SUNDenseMatrix(n, n, guard.ctx);
    SUNMatrix Rc = nullptr, Fc = nullptr;
    double d = std::numeric_limits<double>::infinity();
    int missing = 1;
    if (R && F) {
      detail::install_matrix_kernels(F, n);
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) SM_ELEMENT_D(R, i, j) = SM_ELEMENT_D(F, i, j) = uni(rng);
      Rc = SUNMatClone(R);
      Fc = SUNMatClone(F);
    }
    if (Rc && Fc) {
      missing = (F->ops->copy == R->ops->copy || Fc->ops->copy != F->ops->copy ||
                 Fc->ops->scaleaddi != F->ops->scaleaddi)
                    ? 1
                    : 0;
      SUNMatCopy(R, Rc);
      SUNMatCopy(F, Fc);
      SUNMatScaleAddI(-0.3, Rc);
      SUNMatScaleAddI(-0.3, Fc);
      d = 0.0;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          d = std::max(d, std::abs(SM_ELEMENT_D(Rc, i, j) - SM_ELEMENT_D(Fc, i, j)));
    }
    for (SUNMatrix M : {Fc, Rc, F, R})
      if (M) SUNMatDestroy(M);
    out["matrix_copy_scale_add_identity"] = d;
    out["matrices_without_kernels"] = missing;
  }

  // The direct solver against SUNDIALS' dense LU on well-conditioned systems (so that
  // both solutions are within a few rounding errors of the exact one): M = I - gamma J
  // with J random, as CVODE forms it, and a row permutation of (n + 1) I + J, on which
  // partial pivoting must reorder every row (its diagonal is zero: without pivoting the
  // elimination fails at once).
  SUNMatrix A = SUNDenseMatrix(n, n, guard.ctx);
  SUNMatrix B = SUNDenseMatrix(n, n, guard.ctx);
  SUNLinearSolver dense = SUNLinSol_Dense(ref.v[0], A, guard.ctx);
  SUNLinearSolver small = detail::new_small_solver(n, guard.ctx);
  double worst = 0.0;
  if (A && B && dense && small) {
    for (int kind = 0; kind < 3; ++kind) {
      fill();
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const double Jij = uni(rng);
          double m;
          if (kind < 2) {
            m = (i == j ? 1.0 : 0.0) - (kind == 0 ? 0.05 : 0.3) * Jij;
          } else {  // row i holds row (i + 1) mod n of (n + 1) I + J, zero diagonal
            m = ((i + 1) % n) == j ? double(n + 1) + Jij : (i == j ? 0.0 : Jij);
          }
          SM_ELEMENT_D(A, i, j) = m;
          SM_ELEMENT_D(B, i, j) = m;
        }
      if (SUNLinSolSetup(dense, A) != 0 || SUNLinSolSetup(small, B) != 0) {
        worst = std::numeric_limits<double>::infinity();
        continue;
      }
      SUNLinSolSolve(dense, A, ref.v[4], ref.v[0], 0.0);
      SUNLinSolSolve(small, B, fast.v[4], fast.v[0], 0.0);
      worst = std::max(worst, vector_diff(4));
    }
    // A singular matrix (column n/2 zero): setup must fail recoverably, naming the same
    // column as SUNDIALS' LU (last flag k + 1).
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double m = j == n / 2 ? 0.0 : (i == j ? 2.0 : 0.0) + 0.1 * uni(rng);
        SM_ELEMENT_D(A, i, j) = m;
        SM_ELEMENT_D(B, i, j) = m;
      }
    const int dense_flag = SUNLinSolSetup(dense, A);
    const int small_flag = SUNLinSolSetup(small, B);
    out["singular_matrix"] = (dense_flag > 0 && small_flag == dense_flag &&
                              SUNLinSolLastFlag(small) == SUNLinSolLastFlag(dense) &&
                              SUNLinSolLastFlag(small) == n / 2 + 1)
                                 ? 0.0
                                 : 1.0;
  } else {
    worst = std::numeric_limits<double>::infinity();
  }
  if (small) SUNLinSolFree(small);
  if (dense) SUNLinSolFree(dense);
  if (B) SUNMatDestroy(B);
  if (A) SUNMatDestroy(A);
  out["linear_solve"] = worst;
  return out;
}

namespace {
/// CVODE's memory, vector, matrix and solver of cvode_normal_outputs, freed with the scope.
struct CvodeRun {
  void* mem = nullptr;
  N_Vector y = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  ~CvodeRun() {
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
  }
};

#if SUNDIALS_VERSION_MAJOR < 7
void ignore_error(int, const char*, const char*, char*, void*) {}
#endif

int call_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* data) {
  (*static_cast<const Integrator::Rhs*>(data))(double(t), N_VGetArrayPointer(y),
                                               N_VGetArrayPointer(ydot));
  return 0;
}

void require_success(int flag, const char* what) {
  if (flag < 0) throw Error(std::string(what) + " failed with flag " + std::to_string(flag));
}
}  // namespace

std::vector<std::vector<double>> cvode_normal_outputs(
    int n, const Integrator::Rhs& rhs, const SolverOptions& options, double t0,
    const std::vector<double>& y0, const std::vector<std::pair<double, double>>& calls) {
  if (n <= 0 || static_cast<int>(y0.size()) != n)
    throw InvalidArgument("y0", "must have n > 0 values");
  ContextGuard guard;
#if SUNDIALS_VERSION_MAJOR >= 7
  SUNContext_ClearErrHandlers(guard.ctx);  // a rejected stop time is expected, not printed
#endif
  CvodeRun run;
  run.y = N_VNew_Serial(n, guard.ctx);
  if (!run.y) throw Error("N_VNew_Serial failed");
  detail::install_vector_kernels(run.y, n);
  std::copy(y0.begin(), y0.end(), N_VGetArrayPointer(run.y));
  run.mem = CVodeCreate(options.method == Method::Adams ? CV_ADAMS : CV_BDF, guard.ctx);
  if (!run.mem) throw Error("CVodeCreate failed");
#if SUNDIALS_VERSION_MAJOR < 7
  CVodeSetErrHandlerFn(run.mem, &ignore_error, nullptr);
#endif
  require_success(CVodeInit(run.mem, &call_rhs, t0, run.y), "CVodeInit");
  require_success(CVodeSStolerances(run.mem, options.rtol, options.atol), "CVodeSStolerances");
  require_success(CVodeSetUserData(run.mem, const_cast<Integrator::Rhs*>(&rhs)),
                  "CVodeSetUserData");
  require_success(CVodeSetMaxNumSteps(run.mem, options.max_steps), "CVodeSetMaxNumSteps");
  if (options.max_step > 0)
    require_success(CVodeSetMaxStep(run.mem, options.max_step), "CVodeSetMaxStep");
  run.A = SUNDenseMatrix(n, n, guard.ctx);
  if (run.A) detail::install_matrix_kernels(run.A, n);
  run.LS = detail::new_small_solver(n, guard.ctx);
  if (!run.A || !run.LS) throw Error("dense linear solver creation failed");
  require_success(CVodeSetLinearSolver(run.mem, run.LS, run.A), "CVodeSetLinearSolver");
  std::vector<std::vector<double>> out;
  double stop = std::numeric_limits<double>::quiet_NaN();
  for (const auto& [tout, stop_time] : calls) {
    if (stop_time != stop) {
      if (CVodeSetStopTime(run.mem, stop_time) < 0) {  // behind CVODE's time: no call
        out.emplace_back();
        continue;
      }
      stop = stop_time;
    }
    sunrealtype tret = 0;
    require_success(CVode(run.mem, tout, run.y, &tret, CV_NORMAL), "CVode");
    const double* yp = N_VGetArrayPointer(run.y);
    out.emplace_back(yp, yp + n);
  }
  return out;
}

}  // namespace auvtrack::test_support
