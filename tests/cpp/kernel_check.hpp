#pragma once
/// @file kernel_check.hpp
/// Test support for the Integrator's private numerics (cpp/src/vector_kernels.cpp,
/// cpp/src/dense_solver.cpp); linked into the tests only, never into the library.

#include <auvtrack/integrator.hpp>

#include <map>
#include <string>
#include <utility>
#include <vector>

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

/// CVODE itself, set up as Integrator::reset sets it up (the method, tolerances and step
/// limits of `options`, Newton with the small dense solver, the replaced kernels), started
/// at (t0, y0) and called for each (tout, stop_time) of `calls` in order as
/// Integrator::advance calls it: CVodeSetStopTime when the stop time differs from the
/// previous call's, then CVode(tout, CV_NORMAL). Returns the n values after each call, or
/// none for a call whose stop time CVODE rejects (behind its internal time; CVODE is left
/// as it was, as by Integrator::advance's SolverError). Throws Error when another SUNDIALS
/// call fails.
std::vector<std::vector<double>> cvode_normal_outputs(
    int n, const Integrator::Rhs& rhs, const SolverOptions& options, double t0,
    const std::vector<double>& y0, const std::vector<std::pair<double, double>>& calls);

}  // namespace auvtrack::test_support
