// The small inverse-based direct solver (see dense_solver.hpp).
#include "dense_solver.hpp"

#include "vector_kernels.hpp"

#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <vector>

namespace auvtrack::detail {
namespace {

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

}  // namespace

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

}  // namespace auvtrack::detail
