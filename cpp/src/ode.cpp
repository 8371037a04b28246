// The single CVODE wrapper. This is the only file of the project that includes SUNDIALS.
#include <auvtrack/errors.hpp>
#include <auvtrack/ode.hpp>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>
#include <sundials/sundials_version.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <exception>
#include <algorithm>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <type_traits>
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

// ---------------------------------------------------------------- small-vector kernels
//
// CVODE's cost on this library's problems (2, 6 or 8 states) is dominated by its per-step
// vector arithmetic, not by the model: Adams' predictor alone is q(q+1)/2 N_VLinearSum
// calls per step (q up to 12), and the dense interpolation on an output grid is one
// N_VLinearCombination per point. SUNDIALS' serial kernels loop over a run-time length
// behind several special-case branches, and its fused operations are off by default (the
// generic fallback then chains N_VScale/N_VLinearSum). The vectors here stay ordinary
// serial vectors (same content, N_VGetArrayPointer works, clones copy the ops table); only
// the hot arithmetic entries of their ops table are replaced by the loops below, compiled
// for the fixed lengths the library uses (N > 0) or a run-time length (N == 0). They
// compute the same formulas as the serial kernels; sums may be rounded in another order.
namespace {
namespace kernels {

template <int N>
inline sunindextype length(N_Vector v) {
  if constexpr (N > 0) {
    (void)v;
    return N;
  } else {
    return NV_LENGTH_S(v);
  }
}
inline sunrealtype* data(N_Vector v) { return NV_DATA_S(v); }

/// z[i] = f(x[i]) (z may be x).
template <int N, class F>
inline void map1(N_Vector x, N_Vector z, F f) {
  const sunrealtype* xp = data(x);
  sunrealtype* zp = data(z);
  const sunindextype n = length<N>(x);
  for (sunindextype i = 0; i < n; ++i) zp[i] = f(xp[i]);
}

/// z[i] = f(x[i], y[i]) (z may be x or y).
template <int N, class F>
inline void map2(N_Vector x, N_Vector y, N_Vector z, F f) {
  const sunrealtype* xp = data(x);
  const sunrealtype* yp = data(y);
  sunrealtype* zp = data(z);
  const sunindextype n = length<N>(x);
  for (sunindextype i = 0; i < n; ++i) zp[i] = f(xp[i], yp[i]);
}

template <int N>
void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  map2<N>(x, y, z, [a, b](sunrealtype xi, sunrealtype yi) { return a * xi + b * yi; });
}

template <int N>
void constant(sunrealtype c, N_Vector z) {
  map1<N>(z, z, [c](sunrealtype) { return c; });
}

template <int N>
void prod(N_Vector x, N_Vector y, N_Vector z) {
  map2<N>(x, y, z, [](sunrealtype xi, sunrealtype yi) { return xi * yi; });
}

template <int N>
void div(N_Vector x, N_Vector y, N_Vector z) {
  map2<N>(x, y, z, [](sunrealtype xi, sunrealtype yi) { return xi / yi; });
}

template <int N>
void scale(sunrealtype c, N_Vector x, N_Vector z) {
  map1<N>(x, z, [c](sunrealtype xi) { return c * xi; });
}

template <int N>
void abs(N_Vector x, N_Vector z) {
  map1<N>(x, z, [](sunrealtype xi) { return std::abs(xi); });
}

template <int N>
void inv(N_Vector x, N_Vector z) {
  map1<N>(x, z, [](sunrealtype xi) { return 1.0 / xi; });
}

template <int N>
void add_const(N_Vector x, sunrealtype b, N_Vector z) {
  map1<N>(x, z, [b](sunrealtype xi) { return xi + b; });
}

/// f(...f(f(init, x[0], y[0]), x[1], y[1])..., x[n-1], y[n-1]).
template <int N, class F>
inline sunrealtype reduce2(N_Vector x, N_Vector y, sunrealtype init, F f) {
  const sunrealtype* xp = data(x);
  const sunrealtype* yp = data(y);
  const sunindextype n = length<N>(x);
  sunrealtype acc = init;
  for (sunindextype i = 0; i < n; ++i) acc = f(acc, xp[i], yp[i]);
  return acc;
}

template <int N>
sunrealtype dot(N_Vector x, N_Vector y) {
  return reduce2<N>(x, y, 0.0, [](sunrealtype s, sunrealtype xi, sunrealtype yi) {
    return s + xi * yi;
  });
}

template <int N>
sunrealtype max_norm(N_Vector x) {
  return reduce2<N>(x, x, 0.0, [](sunrealtype m, sunrealtype xi, sunrealtype) {
    return std::max(m, std::abs(xi));
  });
}

template <int N>
sunrealtype weighted_square_sum(N_Vector x, N_Vector w) {
  return reduce2<N>(x, w, 0.0, [](sunrealtype s, sunrealtype xi, sunrealtype wi) {
    return s + (xi * wi) * (xi * wi);
  });
}

template <int N>
sunrealtype wrms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(weighted_square_sum<N>(x, w) / sunrealtype(length<N>(x)));
}

template <int N>
sunrealtype min_value(N_Vector x) {
  return reduce2<N>(x, x, data(x)[0], [](sunrealtype m, sunrealtype xi, sunrealtype) {
    return std::min(m, xi);
  });
}

// z = sum_j c[j] X[j]; z may be X[0] (as in CVODE), not another X[j] (as in SUNDIALS'
// own kernels).
template <int N>
int linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  if (nvec < 1) return -1;
  const sunindextype n = length<N>(z);
  sunrealtype* zp = data(z);
  {
    const sunrealtype* xp = data(X[0]);
    for (sunindextype i = 0; i < n; ++i) zp[i] = c[0] * xp[i];
  }
  for (int j = 1; j < nvec; ++j) {
    const sunrealtype* xp = data(X[j]);
    const sunrealtype cj = c[j];
    for (sunindextype i = 0; i < n; ++i) zp[i] += cj * xp[i];
  }
  return 0;
}

// Z[j] = a[j] x + Y[j].
template <int N>
int scale_add_multi(int nvec, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const sunrealtype* xp = data(x);
  const sunindextype n = length<N>(x);
  for (int j = 0; j < nvec; ++j) {
    const sunrealtype* yp = data(Y[j]);
    sunrealtype* zp = data(Z[j]);
    const sunrealtype aj = a[j];
    for (sunindextype i = 0; i < n; ++i) zp[i] = aj * xp[i] + yp[i];
  }
  return 0;
}

// Z[j] = c[j] X[j].
template <int N>
int scale_vector_array(int nvec, sunrealtype* c, N_Vector* X, N_Vector* Z) {
  for (int j = 0; j < nvec; ++j) scale<N>(c[j], X[j], Z[j]);
  return 0;
}

// Z[j] = a X[j] + b Y[j].
template <int N>
int linear_sum_vector_array(int nvec, sunrealtype a, N_Vector* X, sunrealtype b, N_Vector* Y,
                            N_Vector* Z) {
  for (int j = 0; j < nvec; ++j) linear_sum<N>(a, X[j], b, Y[j], Z[j]);
  return 0;
}

template <int N>
int const_vector_array(int nvec, sunrealtype c, N_Vector* Z) {
  for (int j = 0; j < nvec; ++j) constant<N>(c, Z[j]);
  return 0;
}

template <int N>
int wrms_norm_vector_array(int nvec, N_Vector* X, N_Vector* W, sunrealtype* norms) {
  for (int j = 0; j < nvec; ++j) norms[j] = wrms_norm<N>(X[j], W[j]);
  return 0;
}

template <int N>
void install(N_Vector v) {
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = &linear_sum<N>;
  ops->nvconst = &constant<N>;
  ops->nvprod = &prod<N>;
  ops->nvdiv = &div<N>;
  ops->nvscale = &scale<N>;
  ops->nvabs = &abs<N>;
  ops->nvinv = &inv<N>;
  ops->nvaddconst = &add_const<N>;
  ops->nvdotprod = &dot<N>;
  ops->nvdotprodlocal = &dot<N>;
  ops->nvmaxnorm = &max_norm<N>;
  ops->nvmaxnormlocal = &max_norm<N>;
  ops->nvwrmsnorm = &wrms_norm<N>;
  ops->nvwsqrsumlocal = &weighted_square_sum<N>;
  ops->nvmin = &min_value<N>;
  ops->nvminlocal = &min_value<N>;
  ops->nvlinearcombination = &linear_combination<N>;
  ops->nvscaleaddmulti = &scale_add_multi<N>;
  ops->nvscalevectorarray = &scale_vector_array<N>;
  ops->nvlinearsumvectorarray = &linear_sum_vector_array<N>;
  ops->nvconstvectorarray = &const_vector_array<N>;
  ops->nvwrmsnormvectorarray = &wrms_norm_vector_array<N>;
}

// The two dense-matrix operations of every linear-solver setup (CVLS: A = saved J, then
// A = I - gamma A through SUNMatScaleAddI(-gamma, A)), on the contiguous column-major data
// of SUNDIALS' dense matrix; SUNDIALS' versions index through column pointers. Installed on
// the Newton matrix A; A's clone (CVLS's saved Jacobian) gets them too.
template <int N>
inline sunindextype entries(SUNMatrix A) {
  if constexpr (N > 0) {
    (void)A;
    return N * N;
  } else {
    return SM_ROWS_D(A) * SM_COLUMNS_D(A);
  }
}

template <int N>
int matrix_copy(SUNMatrix A, SUNMatrix B) noexcept {  // B = A
  const sunrealtype* a = SM_DATA_D(A);
  std::copy(a, a + entries<N>(A), SM_DATA_D(B));
  return 0;
}

template <int N>
int matrix_scale_add_identity(sunrealtype c, SUNMatrix A) noexcept {  // A = c A + I
  const sunindextype n = N > 0 ? N : SM_ROWS_D(A);
  sunrealtype* a = SM_DATA_D(A);
  for (sunindextype k = 0; k < n * n; ++k) a[k] *= c;
  for (sunindextype i = 0; i < n; ++i) a[i * n + i] += 1.0;
  return 0;
}

template <int N>
void install_matrix(SUNMatrix A);

template <int N>
SUNMatrix matrix_clone(SUNMatrix A) {
  SUNMatrix B = SUNMatClone_Dense(A);
  if (B) install_matrix<N>(B);
  return B;
}

template <int N>
void install_matrix(SUNMatrix A) {
  A->ops->clone = &matrix_clone<N>;
  A->ops->copy = &matrix_copy<N>;
  A->ops->scaleaddi = &matrix_scale_add_identity<N>;
}

/// f(std::integral_constant<int, N>{}) with N = n for the lengths compiled as fixed (the
/// library's 2, 6 and 8 states), N = 0 (run-time length) otherwise.
template <class F>
void with_length(int n, F&& f) {
  switch (n) {
    case 2: f(std::integral_constant<int, 2>{}); break;
    case 6: f(std::integral_constant<int, 6>{}); break;
    case 8: f(std::integral_constant<int, 8>{}); break;
    default: f(std::integral_constant<int, 0>{}); break;
  }
}

/// Replace the hot entries of a square dense matrix's ops table (clones inherit them).
void install_for_matrix(SUNMatrix A, int n) {
  with_length(n, [A](auto N) { install_matrix<decltype(N)::value>(A); });
}

/// Replace the hot entries of a serial vector's ops table (clones inherit them).
void install_for_length(N_Vector v, int n) {
  with_length(n, [v](auto N) { install<decltype(N)::value>(v); });
}

// ---------------------------------------------------------------- small dense direct solver
//
// A SUNDIALS direct linear solver for the Newton systems M x = b, M = I - gamma J, of
// CVODE's dense-matrix interface. Setup (one per few steps: CVODE reuses M while gamma
// changes little) inverts the n x n column-major M that CVLS forms, by Gauss-Jordan
// elimination with partial pivoting; each solve (one per Newton iteration) is then a
// single matrix-vector product, with no division and no dependency chain. SUNDIALS'
// dense solver factors and solves through column-pointer arrays, whose indexing dominates
// the arithmetic on n <= 8. The inverse is as accurate as an LU solve for these matrices
// (M is within O(gamma |J|) of the identity), and the Newton iteration converges on the
// residual, not on the solve.
struct SmallInverse {
  explicit SmallInverse(int size)
      : n(size),
        work(std::size_t(size) * size),
        inverse(std::size_t(size) * size),
        scratch(std::size_t(size)) {}
  int n;
  std::vector<sunrealtype> work;     // column-major copy of M, reduced to the identity
  std::vector<sunrealtype> inverse;  // column-major M^-1
  std::vector<sunrealtype> scratch;  // n values (multipliers, the solve's result)
  int last_flag = 0;                 // 0, or k + 1 if column k had no nonzero pivot
};

/// inverse = M^-1 (column-major, n x n); returns 0, or k + 1 for a singular M.
template <int N>
int invert(SmallInverse& s, const sunrealtype* M) noexcept {
  const int n = N > 0 ? N : s.n;
  sunrealtype* a = s.work.data();
  sunrealtype* b = s.inverse.data();
  std::copy(M, M + n * n, a);
  std::fill(b, b + n * n, 0.0);
  for (int i = 0; i < n; ++i) b[i * n + i] = 1.0;
  sunrealtype* f = s.scratch.data();
  for (int k = 0; k < n; ++k) {
    const sunrealtype* ck = a + k * n;
    int p = k;
    sunrealtype best = std::abs(ck[k]);
    for (int i = k + 1; i < n; ++i)
      if (std::abs(ck[i]) > best) {
        best = std::abs(ck[i]);
        p = i;
      }
    if (!(best > 0.0)) return k + 1;
    if (p != k)
      for (int j = 0; j < n; ++j) {
        std::swap(a[j * n + k], a[j * n + p]);
        std::swap(b[j * n + k], b[j * n + p]);
      }
    const sunrealtype r = 1.0 / ck[k];
    for (int i = 0; i < n; ++i) f[i] = ck[i];  // multipliers of the unscaled pivot row
    f[k] = 0.0;
    // Row k /= pivot; row i -= f[i] * row k (i != k): column by column, contiguous.
    // Columns j < k of the work matrix are already unit vectors and stay so.
    for (int j = k; j < n; ++j) {
      sunrealtype* c = a + j * n;
      const sunrealtype akj = c[k] * r;
      for (int i = 0; i < n; ++i) c[i] -= f[i] * akj;
      c[k] = akj;
    }
    for (int j = 0; j < n; ++j) {
      sunrealtype* c = b + j * n;
      const sunrealtype bkj = c[k] * r;
      for (int i = 0; i < n; ++i) c[i] -= f[i] * bkj;
      c[k] = bkj;
    }
  }
  return 0;
}

template <int N>
struct InverseOps {
  // Called from CVODE's C frames: allocation-free, nothing throws.
  static int setup(SUNLinearSolver S, SUNMatrix A) noexcept {
    auto& s = *static_cast<SmallInverse*>(S->content);
    s.last_flag = invert<N>(s, SUNDenseMatrix_Data(A));
    if (s.last_flag == 0) return 0;
#ifdef SUNLS_LUFACT_FAIL
    return SUNLS_LUFACT_FAIL;  // recoverable: CVODE retries with a smaller step
#else
    return 808;
#endif
  }
  static int solve(SUNLinearSolver S, SUNMatrix, N_Vector x, N_Vector b, sunrealtype) noexcept {
    auto& s = *static_cast<SmallInverse*>(S->content);
    const int n = N > 0 ? N : s.n;
    const sunrealtype* bp = NV_DATA_S(b);
    const sunrealtype* inv = s.inverse.data();
    sunrealtype* y = s.scratch.data();
    std::fill(y, y + n, 0.0);
    for (int j = 0; j < n; ++j) {  // y = M^-1 b, column by column (x may alias b)
      const sunrealtype bj = bp[j];
      const sunrealtype* col = inv + j * n;
      for (int i = 0; i < n; ++i) y[i] += col[i] * bj;
    }
    std::copy(y, y + n, NV_DATA_S(x));
    return 0;
  }
};

SUNLinearSolver_Type solver_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID solver_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int solver_initialize(SUNLinearSolver) { return 0; }
sunindextype solver_last_flag(SUNLinearSolver S) {
  return static_cast<SmallInverse*>(S->content)->last_flag;
}
int solver_free(SUNLinearSolver S) {
  if (!S) return 0;
  delete static_cast<SmallInverse*>(S->content);
  S->content = nullptr;
  SUNLinSolFreeEmpty(S);
  return 0;
}

/// A new small direct solver for n x n dense matrices (nullptr if SUNDIALS cannot allocate
/// it; std::bad_alloc for the content, before anything is owned by SUNDIALS).
SUNLinearSolver new_small_solver(int n, SUNContext ctx) {
  auto content = std::make_unique<SmallInverse>(n);
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return nullptr;
  S->content = content.release();
  S->ops->gettype = &solver_type;
  S->ops->getid = &solver_id;
  S->ops->initialize = &solver_initialize;
  S->ops->lastflag = &solver_last_flag;
  S->ops->free = &solver_free;
  with_length(n, [S](auto N) {
    S->ops->setup = &InverseOps<decltype(N)::value>::setup;
    S->ops->solve = &InverseOps<decltype(N)::value>::solve;
  });
  return S;
}

}  // namespace kernels
}  // namespace

// ---------------------------------------------------------------- kernel self-check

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

std::map<std::string, double> detail::integrator_kernel_discrepancies(int n, unsigned seed) {
  if (n <= 0) throw InvalidArgument("n", "must be > 0");
  ContextGuard guard;
  VectorSet ref, fast;  // SUNDIALS' serial kernels (fused ones enabled) / this file's kernels
  for (int i = 0; i < VectorSet::kCount; ++i) {
    ref.v[i] = N_VNew_Serial(n, guard.ctx);
    if (!ref.v[i]) throw Error("N_VNew_Serial failed");
    N_VEnableFusedOps_Serial(ref.v[i], 1);
  }
  fast.v[0] = N_VNew_Serial(n, guard.ctx);
  if (!fast.v[0]) throw Error("N_VNew_Serial failed");
  kernels::install_for_length(fast.v[0], n);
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
  // Every fast vector, clones included, must carry this file's kernels, and the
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
        vector_op("linear_sum", {z}, [&](VectorSet& s) {
          N_VLinearSum(a, s.v[0], b, s.v[1], s.v[z]);
        });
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
      kernels::install_for_matrix(F, n);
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
  SUNLinearSolver small = kernels::new_small_solver(n, guard.ctx);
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
  std::string last_message;    // last message of CVODE's error handler
  std::vector<double> last;    // state at the integrator's current output time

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
      // up to one large step later).
      self->infeasible = std::make_unique<InfeasibleReference>(e);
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
    return 0;
  }

#if SUNDIALS_VERSION_MAJOR >= 7
  static void on_error(int, const char* func, const char*, const char* msg, SUNErrCode,
                       void* data, SUNContext) {
    auto* self = static_cast<Impl*>(data);
    self->last_message = std::string(func ? func : "") + ": " + (msg ? msg : "");
  }
#else
  static void on_error(int, const char* module, const char* function, char* msg, void* data) {
    auto* self = static_cast<Impl*>(data);
    self->last_message =
        std::string(module ? module : "") + "::" + (function ? function : "") + ": " +
        (msg ? msg : "");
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
  kernels::install_for_length(impl_->y, size);  // CVODE's vectors are clones of y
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
    if (impl_->A) kernels::install_for_matrix(impl_->A, n_);
    impl_->LS = kernels::new_small_solver(n_, impl_->ctx);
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
  if (stop_time != impl_->tstop) {
    // A stop time stays active after CVODE returns at it (SUNDIALS 6.4) and across
    // CVodeReInit, so the active value is tracked and replaced when it changes; an
    // infinite stop time never binds (6.4 has no CVodeClearStopTime).
    check(CVodeSetStopTime(impl_->mem, stop_time), "CVodeSetStopTime", t_);
    impl_->tstop = stop_time;
  }
  sunrealtype tret = t_;
  impl_->pending = nullptr;
  impl_->infeasible.reset();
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
