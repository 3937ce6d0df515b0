// Small pieces shared by the factor code: CHOLMOD views and settings, its
// status as text, its own solve, and permutation passes.
#pragma once

#include <cholmod.h>

#include <cstddef>
#include <string>

#include "cholmod_solver.h"

namespace heatgeo::core::detail {

// A non-owning CHOLMOD view of an Eigen compressed lower triangle.
cholmod_sparse viewLower(const SparseMatrix& lower);

// Our settings of a CHOLMOD workspace for `config`.
void configure(cholmod_common& c, const CholeskyConfig& config);

std::string statusText(int status);

// Solves `sys` (CHOLMOD_A, CHOLMOD_Lt, ...) for n × ncols right-hand sides
// (column-major, leading dimension n) into `out`, in a workspace of its own.
// CHOLMOD takes the factor by non-const pointer but only reads it here.
void cholmodSolve(int sys, cholmod_factor* factor, const double* b, double* out, std::size_t n,
                  std::size_t ncols);

// y = P b and x = P' y, column by column; a null `perm` is the identity.
void permute(const double* b, double* y, const int* perm, std::size_t n, std::size_t ncols);
void unpermute(const double* y, double* x, const int* perm, std::size_t n, std::size_t ncols);

}  // namespace heatgeo::core::detail
