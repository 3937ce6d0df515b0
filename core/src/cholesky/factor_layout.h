// The supernodal factor's layout for our solves. Supernode s of CHOLMOD's
// factor holds columns [super[s], super[s+1]) as a dense column-major block
// of nsrow rows, its first nscol rows those columns (L_d, lower triangular),
// the rest L_o below them; nsrow = pi[s+1] - pi[s], row indices at
// s[pi[s]]. Its values are where Values::offset says (CHOLMOD's x[px[s]]
// unless compactValues moved them).
//
// Supernodes of at most tuning::kInverseMaxCols columns are stored inverted,
// B = [L_d^-1; L_o L_d^-1] (zeros above the diagonal of L_d^-1). A forward
// step y_d = L_d^-1 b_d, b_o -= L_o y_d is then t = B b_d, and a backward
// step z_d = L_d^-T (y_d - L_o' z_o) is z_d = B' [y_d; -z_o]: one
// matrix-vector product each, all rows independent. For an M-matrix
// (L_d^-1 >= 0, L_o <= 0) every product and sum in B and in both steps has
// terms of one sign, as in plain substitution, so tiny values keep their
// relative accuracy. Larger supernodes keep L. Evidence:
// docs/performance-factor.md#inverted-supernodes.
//
// Compact factors (FactorOptions::compact) store inverted blocks in 32 bits
// an entry (see narrow). Evidence and error bound:
// docs/performance-factor.md#compact-factors.
#pragma once

#include <cholmod.h>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace heatgeo::core::detail {

// A compact entry (FactorOptions::compact): the upper 32 bits of a double
// (sign, 11 exponent bits, 20 of the 52 fraction bits), rounded to nearest
// (ties away from zero) by adding half of the dropped part. Rounding keeps
// the sign and, but for a carry into the next power of two, the exponent: a
// normal double stays normal and nonzero, so the one-sign sums and the
// range check hold for compact factors as they do for double ones.
inline std::uint32_t narrow(double v) {
  return static_cast<std::uint32_t>((std::bit_cast<std::uint64_t>(v) + 0x80000000ULL) >> 32);
}
inline double widen(std::uint32_t compact) {
  return std::bit_cast<double>(std::uint64_t{compact} << 32);
}

// Where a supernodal factor's values are, in the factor's value array read
// as 32-bit words: supernode s from offset[s]. A double block (CHOLMOD's
// column-major nsrow × nscol, or its inverted form) starts at an even word.
// With `compact`, every inverted supernode is instead stored compact: its
// columns from the diagonal down, one word per entry (see compactValues).
struct Values {
  std::vector<std::size_t> offset;
  std::vector<char> inverted;  // per supernode: stored as [L_d^-1; L_o L_d^-1]
  bool compact = false;
  std::size_t max_inverted = 0;  // the most entries of an inverted block, nsrow × nscol
};

// Replaces the blocks of supernodes of at most kInverseMaxCols columns by B,
// in place, and flags them in `inverted`. With `in_range` true on entry, it
// records each inverted column's nonzeros in `nonzeros`, and stays true only
// if every inverted block passes InverseCheck (range_check.h).
void invertSupernodes(cholmod_factor* f, std::vector<char>& inverted, bool& in_range,
                      std::vector<int>& nonzeros);

// Rewrites f's values in place as `values` describes them, and shrinks the
// array to its new size. In place, so that no second copy of a factor of
// hundreds of MB is ever held: supernodes are rewritten in order, and each
// lands at or before where it was read from (every block before it shrank or
// kept its size), each entry read before its bytes can be overwritten.
void compactValues(cholmod_factor* f, Values& values, cholmod_common& c);

// Bytes held by the factor's arrays.
std::size_t factorBytes(const cholmod_factor* f);

// Each supernode's parent in the elimination tree (-1 at a root): the
// supernode holding the first row below its own columns.
std::vector<int> supernodeParents(const cholmod_factor* f);

}  // namespace heatgeo::core::detail
