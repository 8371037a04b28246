#pragma once
/// @file kernel_check.hpp
/// Test support for the Integrator's private numerics (cpp/src/vector_kernels.cpp,
/// cpp/src/dense_solver.cpp); linked into the tests only, never into the library.

#include <map>
#include <string>

namespace auvtrack::test_support {

/// On random data of length n (seeded), the largest relative difference of each replaced
/// vector kernel ("linear_sum", "wrms_norm", "linear_combination", ...) and of the small
/// direct solver ("linear_solve", on I - gamma J with random J) from SUNDIALS' own serial
/// and dense implementations, and of the Newton matrix's copy and scale-add-identity
/// ("matrix_copy_scale_add_identity"), each a few rounding errors; and failure counts
/// that must be 0: "vectors_without_kernels" and "matrices_without_kernels" (objects,
/// clones included, not carrying the replacements) and "singular_matrix" (setup on a
/// singular matrix not failing recoverably at its column). Throws InvalidArgument for
/// n <= 0.
std::map<std::string, double> integrator_kernel_discrepancies(int n, unsigned seed);

}  // namespace auvtrack::test_support
