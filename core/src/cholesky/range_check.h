// The range check behind CholeskyFactor::fullRange. Off the diagonal, an
// M-matrix's factor L is <= 0 and every entry is a sum of terms of one sign
// (A_ij minus products L_ik L_jk): no cancellation, so an entry nonzero in
// exact arithmetic can come out zero or subnormal only by underflow, and
// then the far heat that it carries is lost or imprecise. (An entry that
// comes out 0 by cancellation, possible only next to one of nearMMatrix's
// tiny positive entries, fails the check too: conservative.)
#pragma once

#include <cholmod.h>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "heatgeo/operators.h"

namespace heatgeo::core::detail {

// An M-matrix up to round-off (see kRoundoffPositive in range_check.cpp).
bool nearMMatrix(const SparseMatrix& lower);

// Whether `nonzeros` (each column's, from its diagonal down) are the
// counts of entries nonzero in exact arithmetic: CHOLMOD's symbolic column
// counts, or where A has entries that are exactly 0 (a Delaunay edge whose
// opposite angles sum to pi has cotan weight 0), those of A's pattern
// without them, from a symbolic analysis of its own (in the factor's own,
// final, column order). Relaxed supernodes' padding is never counted: it is
// an exact 0. Run last, so that a factor already out of range (a subnormal
// entry) never pays for that analysis, which adds to a prepare's peak
// memory.
bool countsExact(const SparseMatrix& lower, const cholmod_factor* f,
                 const std::vector<int>& nonzeros);

// Tests on a double's bits (integer operations, branch-free, so that the
// check's loops, which read the whole factor once, run at memory speed):
// nonzero, and zero or subnormal (exponent field 0).
inline std::uint64_t bitsOf(double v) {
  return std::bit_cast<std::uint64_t>(v);
}
inline bool isNonzero(std::uint64_t bits) {
  return (bits & 0x7fffffffffffffffULL) != 0;
}
inline bool isTiny(std::uint64_t bits) {
  return (bits & 0x7ff0000000000000ULL) == 0;
}

// One column of L from its diagonal down: its count of nonzeros, and
// whether one of them is subnormal.
struct ColumnScan {
  int nonzero = 0;
  bool subnormal = false;
};
inline ColumnScan scanColumn(const double* v, int size) {
  int nonzero = 0, subnormal = 0;
  for (int i = 0; i < size; ++i) {
    const std::uint64_t b = bitsOf(v[i]);
    nonzero += static_cast<int>(isNonzero(b));
    subnormal |= static_cast<int>(isNonzero(b) & isTiny(b));
  }
  return {nonzero, subnormal != 0};
}

// Records each column's count of nonzeros (from the diagonal down) in
// `nonzeros`; false if one of them is subnormal. Supernodes of at most
// kInverseMaxCols columns are left to invertSupernodes, which reads
// them anyway.
bool scanColumns(const cholmod_factor* f, std::vector<int>& nonzeros);

// For one supernode being inverted (L_d of nscol columns, L_o below): each
// of its columns of L (scanColumns' record and test), and where
// B = [L_d^-1; L_o L_d^-1] is nonzero in exact arithmetic and whether it
// came out normal there. B_d(i, j) is nonzero iff column j reaches row i
// through nonzeros of L_d (bit i of reach(j)); (L_o L_d^-1)(r, j) iff row r
// of L_o has a nonzero in a column that j reaches. Bit sets of nscol bits,
// `words` 64-bit words each. Fed column by column from the last, as the
// inversion reaches them (the data is then in cache): each column of L
// before it changes, then its column of L_o L_d^-1.
class InverseCheck {
 public:
  void start(int nscol, int nsrow) {
    nscol_ = nscol;
    nsrow_ = nsrow;
    words_ = (static_cast<std::size_t>(nscol) + 63) / 64;
    reach_.assign(static_cast<std::size_t>(nscol) * words_, 0);
    row_mask_.assign(static_cast<std::size_t>(nsrow - nscol) * words_, 0);
    full_.assign(static_cast<std::size_t>(nscol), 0);
  }
  // Column j of [L_d; L_o]: its nonzeros into `nonzero`; false if one is
  // subnormal.
  bool column(const double* col, int j, int& nonzero) {
    std::uint64_t* r = reach(j);
    // Full: reach(j) is all of [j, nscol). The last column's is, and so is
    // every column's whose next row is nonzero and whose next column's is
    // full (a dense block, as the top separators are: no word loops there).
    if (j == nscol_ - 1 ||
        (full_[static_cast<std::size_t>(j) + 1] != 0 && isNonzero(bitsOf(col[j + 1])))) {
      full_[static_cast<std::size_t>(j)] = 1;
      for (std::size_t w = static_cast<std::size_t>(j) / 64; w < words_; ++w) {
        r[w] = ~std::uint64_t{0};
      }
      r[j / 64] &= ~std::uint64_t{0} << (j % 64);
    } else {
      r[j / 64] |= std::uint64_t{1} << (j % 64);
      for (int i = j + 1; i < nscol_; ++i) {
        if (!isNonzero(bitsOf(col[i]))) continue;
        const std::uint64_t* ri = reach(i);
        for (std::size_t w = 0; w < words_; ++w) r[w] |= ri[w];
      }
    }
    const int m = nsrow_ - nscol_;
    const double* below = col + nscol_;
    const std::size_t word = static_cast<std::size_t>(j) / 64;
    const auto shift = static_cast<unsigned>(j % 64);
    for (int i = 0; i < m; ++i) {
      row_mask_[static_cast<std::size_t>(i) * words_ + word] |=
          static_cast<std::uint64_t>(isNonzero(bitsOf(below[i]))) << shift;
    }
    const ColumnScan scan = scanColumn(col + j, nsrow_ - j);
    nonzero = scan.nonzero;
    return !scan.subnormal;
  }
  bool outerInRange(const double* x, int j) {  // column j of L_o L_d^-1
    const std::uint64_t* r = reach(j);
    int bad = 0;
    for (int i = 0; i < nsrow_ - nscol_; ++i) {
      const std::uint64_t* mask = row_mask_.data() + static_cast<std::size_t>(i) * words_;
      std::uint64_t reached = 0;
      for (std::size_t w = 0; w < words_; ++w) reached |= mask[w] & r[w];
      bad |= static_cast<int>(reached != 0) & static_cast<int>(isTiny(bitsOf(x[i])));
    }
    return bad == 0;
  }
  bool diagonalInRange(const double* block) {  // L_d^-1, stored over L_d
    int bad = 0;
    for (int j = 0; j < nscol_; ++j) {
      const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow_;
      const std::uint64_t* r = reach(j);
      for (int i = j; i < nscol_; ++i) {
        bad |=
            static_cast<int>(r[i / 64] >> (i % 64) & 1) & static_cast<int>(isTiny(bitsOf(col[i])));
      }
    }
    return bad == 0;
  }

 private:
  std::uint64_t* reach(int j) { return reach_.data() + static_cast<std::size_t>(j) * words_; }

  int nscol_ = 0, nsrow_ = 0;
  std::size_t words_ = 1;
  std::vector<std::uint64_t> reach_, row_mask_;
  std::vector<char> full_;
};

}  // namespace heatgeo::core::detail
