#pragma once
/// @file vector_kernels.hpp (private, not installed)
/// Fixed-length arithmetic for SUNDIALS' serial vectors and dense matrices.
///
/// CVODE's cost on this library's problems (2, 6 or 8 states) is dominated by its per-step
/// vector arithmetic, not by the model: Adams' predictor alone is q(q+1)/2 N_VLinearSum
/// calls per step (q up to 12), and the dense interpolation on an output grid is one
/// N_VLinearCombination per point. SUNDIALS' serial kernels loop over a run-time length
/// behind several special-case branches, and its fused operations are off by default (the
/// generic fallback then chains N_VScale/N_VLinearSum). The vectors stay ordinary serial
/// vectors (same content, N_VGetArrayPointer works, clones copy the ops table); only the
/// hot arithmetic entries of their ops table are replaced by loops compiled for the fixed
/// lengths the library uses or a run-time length. They compute the same formulas as the
/// serial kernels; sums may be rounded in another order.

#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <type_traits>

namespace auvtrack::detail {

/// f(std::integral_constant<int, N>{}) with N = n for the lengths compiled as fixed (the
/// library's 2, 6 and 8 states), N = 0 (run-time length) otherwise.
template <class F>
void with_length(int n, F&& f) {
  switch (n) {
    case 2:
      f(std::integral_constant<int, 2>{});
      break;
    case 6:
      f(std::integral_constant<int, 6>{});
      break;
    case 8:
      f(std::integral_constant<int, 8>{});
      break;
    default:
      f(std::integral_constant<int, 0>{});
      break;
  }
}

/// Replace the hot entries of a serial vector's ops table (linear sum, scale, norms, the
/// fused linear combination and scale-add, ...) by loops for length n; clones inherit them.
void install_vector_kernels(N_Vector v, int n);

/// Replace the two dense-matrix operations of every linear-solver setup (copy, and
/// scale-add-identity A = c A + I) of an n x n dense matrix by loops over its contiguous
/// column-major data; clones (CVLS's saved Jacobian) inherit them.
void install_matrix_kernels(SUNMatrix A, int n);

}  // namespace auvtrack::detail
