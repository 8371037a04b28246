#pragma once
/// @file dense_solver.hpp (private, not installed)
/// A small inverse-based direct linear solver for CVODE's Newton systems.
///
/// A SUNDIALS direct linear solver for the Newton systems M x = b, M = I - gamma J, of
/// CVODE's dense-matrix interface. Setup (one per few steps: CVODE reuses M while gamma
/// changes little) inverts the n x n column-major M that CVLS forms, by Gauss-Jordan
/// elimination with partial pivoting; each solve (one per Newton iteration) is then a
/// single matrix-vector product, with no division and no dependency chain. SUNDIALS'
/// dense solver factors and solves through column-pointer arrays, whose indexing dominates
/// the arithmetic on n <= 8. The inverse is as accurate as an LU solve for these matrices
/// (M is within O(gamma |J|) of the identity), and the Newton iteration converges on the
/// residual, not on the solve. A singular M fails the setup recoverably (CVODE retries
/// with a smaller step); the last flag is then k + 1 for the first column k without a
/// nonzero pivot, as for SUNDIALS' dense LU.

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

namespace auvtrack::detail {

/// A new small direct solver for n x n dense matrices (nullptr if SUNDIALS cannot allocate
/// it; std::bad_alloc for the content, before anything is owned by SUNDIALS).
SUNLinearSolver new_small_solver(int n, SUNContext ctx);

}  // namespace auvtrack::detail
