// Fixed-length vector and dense-matrix kernels installed in SUNDIALS' ops tables (see
// vector_kernels.hpp).
#include "vector_kernels.hpp"

#include <algorithm>
#include <cmath>

namespace auvtrack::detail {
namespace {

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
  return reduce2<N>(x, y, 0.0,
                    [](sunrealtype s, sunrealtype xi, sunrealtype yi) { return s + xi * yi; });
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
  return reduce2<N>(x, x, data(x)[0],
                    [](sunrealtype m, sunrealtype xi, sunrealtype) { return std::min(m, xi); });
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
// of SUNDIALS' dense matrix; SUNDIALS' versions index through column pointers.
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

}  // namespace

void install_matrix_kernels(SUNMatrix A, int n) {
  with_length(n, [A](auto N) { install_matrix<decltype(N)::value>(A); });
}

void install_vector_kernels(N_Vector v, int n) {
  with_length(n, [v](auto N) { install<decltype(N)::value>(v); });
}

}  // namespace auvtrack::detail
