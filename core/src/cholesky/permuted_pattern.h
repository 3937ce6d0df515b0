// The matrix that CHOLMOD's numeric factorizations read, P A P' (P the
// factor's final order), laid out once per symbolic analysis: the upper
// triangle for the simplicial factorization (cholmod_rowfac), the lower for
// the supernodal one (cholmod_super_numeric), each column's rows ascending.
// All of a prepare's systems share one pattern, so each factorization is
// then one pass that checks every entry's place and copies its value, where
// cholmod_factorize transposes A once or twice. Supernodal factors come out
// bit for bit as cholmod_factorize's, simplicial ones within round-off.
// Evidence: docs/performance-factor.md#permuted-pattern.
#pragma once

#include <cholmod.h>

#include <vector>

#include "heatgeo/operators.h"

namespace heatgeo::core::detail {

struct PermutedPattern {
  std::vector<int> p, i;   // the permuted triangle, compressed columns
  std::vector<int> dest;   // entry k of A's lower triangle is entry dest[k] there
  std::vector<int> iperm;  // row r of A is row iperm[r] of P A P'
  bool upper = false;
};

PermutedPattern permutedPattern(const SparseMatrix& lower, const cholmod_factor* f);

// The values of `lower` in the permuted triangle, into x; false (x partly
// written) unless `lower` has exactly the analyzed pattern: every entry
// lands in its own column at its own row.
bool fillPermuted(const PermutedPattern& pp, const SparseMatrix& lower, std::vector<double>& x);

}  // namespace heatgeo::core::detail
