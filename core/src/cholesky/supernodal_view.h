// One supernode's step of the supernodal solves, forward (L y = b) and
// backward (L' z = y), for each way a block is stored (as L, inverted,
// compact; see factor_layout.h) and for one or k interleaved right-hand
// sides: row r's k values at y[r k .. r k + k). Single right-hand sides
// on small blocks run plain loops, larger ones BLAS-2; several take
// BLAS-3 per block from tuning::kSolveBlasMinEntriesBatch entries.
// Included by supernodal_solve.cpp only: the steps inline into its passes.
#pragma once

#include <cholmod.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "blas.h"
#include "compact_kernels.h"
#include "factor_layout.h"
#include "tuning.h"

namespace heatgeo::core::detail {
// Internal linkage, as for code local to its one includer.
namespace {  // NOLINT(google-build-namespaces, cert-dcl59-cpp)

using tuning::kInverseMaxCols;
using tuning::kSolveBlasMinEntries;
using tuning::kSolveBlasMinEntriesBatch;

// Every supernode kept as L has more entries than either BLAS threshold,
// so its solve steps are BLAS calls only.
static_assert((kInverseMaxCols + 1) * (kInverseMaxCols + 1) >= kSolveBlasMinEntries &&
              kSolveBlasMinEntries >= kSolveBlasMinEntriesBatch);

struct SupernodalView {
  const int* super;
  const int* pi;
  const int* ls;
  const std::uint32_t* words;  // the values: supernode s's from words + offset[s] (see Values)
  const std::size_t* offset;
  const char* inverted;    // per supernode: stored as B (see invertSupernodes)
  bool compact;            // inverted supernodes are stored compact
  std::ptrdiff_t k;        // right-hand sides, interleaved: row r of all of them at y[r * k]
  std::size_t scratch_at;  // work + scratch_at: room for a compact block, decoded (k > 1)

  SupernodalView(const cholmod_factor* f, const Values& values, std::size_t ncols,
                 std::size_t max_rows)
      : super(static_cast<const int*>(f->super)),
        pi(static_cast<const int*>(f->pi)),
        ls(static_cast<const int*>(f->s)),
        words(static_cast<const std::uint32_t*>(f->x)),
        offset(values.offset.data()),
        inverted(values.inverted.data()),
        compact(values.compact),
        k(static_cast<std::ptrdiff_t>(ncols)),
        scratch_at(max_rows * ncols) {}

  // Where a forward step's updates go: the supernode's i-th row (row index
  // `row`, k values) into y, or from its `split`-th row on into `top`.
  struct Out {
    double* y;
    double* top;
    int split;
    double* row(int i, int row, std::ptrdiff_t k) const { return (i < split ? y : top) + row * k; }
  };

  // The doubles of a supernode that is not compact, column-major, nsrow × nscol.
  const double* block(std::ptrdiff_t sn) const {
    return reinterpret_cast<const double*>(words + offset[sn]);
  }
  // A compact block as doubles (zeros above the diagonal), in the scratch
  // after `work`.
  const double* decoded(std::ptrdiff_t sn, int nscol, int nsrow, double* work) const {
    const std::uint32_t* c = words + offset[sn];
    double* to = work + scratch_at;
    for (int j = 0; j < nscol; ++j) {
      double* col = to + static_cast<std::ptrdiff_t>(j) * nsrow;
      std::fill(col, col + j, 0.0);
      for (int i = j; i < nsrow; ++i) col[i] = widen(*c++);
    }
    return to;
  }

  // One supernode of L y = b. `work` holds (most rows of a supernode) × k
  // doubles, then (k > 1 with compact blocks) a scratch of the largest
  // inverted block. A supernode kept as L has over kInverseMaxCols columns,
  // so BLAS pays for it whatever k (see the static_assert above).
  // With `top`, the updates of rows from `bound` on go there rather than
  // into y (a thread's private buffer of top rows: see solve_schedule.h).
  void forward(std::ptrdiff_t sn, double* y, double* work, double* top = nullptr,
               int bound = 0) const {
    const int k1 = super[sn], k2 = super[sn + 1];
    const int nscol = k2 - k1, nsrow = pi[sn + 1] - pi[sn], m = nsrow - nscol;
    const int* rows = ls + pi[sn];
    double* yd = y + k1 * k;  // nscol rows of k values
    if (std::all_of(yd, yd + nscol * k, [](double v) { return v == 0; })) {
      return;  // nothing flows out of this supernode
    }
    // Rows ascend: those from `split` on are the top's.
    const Out out{
        y, top ? top : y,
        top ? static_cast<int>(std::lower_bound(rows + nscol, rows + nsrow, bound) - rows) : nsrow};
    if (inverted[sn] && compact) {
      if (k == 1) {
        forwardCompact(words + offset[sn], rows, nscol, nsrow, yd, out, work);
      } else if (k == 8 && kAvx2Fma) {
        compactTimes8(words + offset[sn], nscol, nsrow, yd, work);
        std::copy(work, work + nscol * 8, yd);
        for (int i = nscol; i < nsrow; ++i) {
          double* yr = out.row(i, rows[i], 8);
          const double* w = work + i * 8;
          for (int c = 0; c < 8; ++c) yr[c] -= w[c];
        }
      } else {
        forwardInverted(decoded(sn, nscol, nsrow, work), rows, nscol, nsrow, yd, out, work);
      }
      return;
    }
    const double* block = this->block(sn);
    if (inverted[sn]) {
      forwardInverted(block, rows, nscol, nsrow, yd, out, work);
      return;
    }
    const double one = 1.0, zero = 0.0;
    if (k == 1) {
      const int inc = 1;
      dtrsv_("L", "N", "N", &nscol, block, &nsrow, yd, &inc);
      if (m == 0) return;
      dgemv_("N", &m, &nscol, &one, block + nscol, &nsrow, yd, &inc, &zero, work, &inc);
      for (int i = 0; i < m; ++i) *out.row(nscol + i, rows[nscol + i], 1) -= work[i];
      return;
    }
    // In BLAS terms the k right-hand sides of a row are a column of a k × n
    // matrix: solve Y_d L_d' = B_d, then W = Y_d L_off'.
    const int kk = static_cast<int>(k);
    dtrsm_("R", "L", "T", "N", &kk, &nscol, &one, block, &nsrow, yd, &kk);
    if (m == 0) return;
    dgemm_("N", "T", &kk, &m, &nscol, &one, yd, &kk, block + nscol, &nsrow, &zero, work, &kk);
    for (int i = 0; i < m; ++i) {
      double* yr = out.row(nscol + i, rows[nscol + i], k);
      const double* w = work + i * k;
      for (std::ptrdiff_t c = 0; c < k; ++c) yr[c] -= w[c];
    }
  }

  // One supernode of L' z = y, in place.
  void backward(std::ptrdiff_t sn, double* y, double* work) const {
    // The pass walks the blocks downward, each block upward: every block
    // starts with a jump back that the stream prefetchers do not follow, so
    // the next block is prefetched while this one runs
    // (docs/performance-factor.md#backward-prefetch).
    if (sn > 0) {
      const auto* from = reinterpret_cast<const char*>(words + offset[sn - 1]);
      const auto* to = reinterpret_cast<const char*>(words + offset[sn]);
      for (const char* p = from; p < to; p += 64) __builtin_prefetch(p);
    }
    const int k1 = super[sn], k2 = super[sn + 1];
    const int nscol = k2 - k1, nsrow = pi[sn + 1] - pi[sn], m = nsrow - nscol;
    const int* rows = ls + pi[sn];
    double* yd = y + k1 * k;
    if (inverted[sn] && compact) {
      if (k == 1) {
        backwardCompact(words + offset[sn], rows, nscol, nsrow, yd, y, work);
      } else if (k == 8 && kAvx2Fma) {
        std::copy(yd, yd + nscol * 8, work);
        for (int i = nscol; i < nsrow; ++i) {
          const double* yr = y + rows[i] * 8;
          double* w = work + i * 8;
          for (int c = 0; c < 8; ++c) w[c] = -yr[c];
        }
        compactTransposeTimes8(words + offset[sn], nscol, nsrow, work, yd);
      } else {
        backwardInverted(decoded(sn, nscol, nsrow, work), rows, nscol, nsrow, yd, y, work);
      }
      return;
    }
    const double* block = this->block(sn);
    if (inverted[sn]) {
      backwardInverted(block, rows, nscol, nsrow, yd, y, work);
      return;
    }
    const double one = 1.0, minus_one = -1.0;
    if (k == 1) {
      const int inc = 1;
      if (m > 0) {
        for (int i = 0; i < m; ++i) work[i] = y[rows[nscol + i]];
        dgemv_("T", &m, &nscol, &minus_one, block + nscol, &nsrow, work, &inc, &one, yd, &inc);
      }
      dtrsv_("L", "T", "N", &nscol, block, &nsrow, yd, &inc);
      return;
    }
    // Z_d = (Y_d - Y_off L_off) L_d^-1, rows as columns of a k × n matrix.
    const int kk = static_cast<int>(k);
    if (m > 0) {
      for (int i = 0; i < m; ++i) {
        const double* yr = y + rows[nscol + i] * k;
        std::copy(yr, yr + k, work + i * k);
      }
      dgemm_("N", "N", &kk, &nscol, &m, &minus_one, work, &kk, block + nscol, &nsrow, &one, yd,
             &kk);
    }
    dtrsm_("R", "L", "N", "N", &kk, &nscol, &one, block, &nsrow, yd, &kk);
  }

  // t = B b_d (B = [L_d^-1; L_o L_d^-1], nsrow × nscol, zero above the
  // diagonal of its top square): y_d = t's first nscol rows, the rows below
  // go out as updates.
  void forwardInverted(const double* block, const int* rows, int nscol, int nsrow, double* yd,
                       const Out& out, double* work) const {
    const int m = nsrow - nscol;
    if (k == 1) {
      if (nscol * nsrow >= kSolveBlasMinEntries) {
        const int inc = 1;
        const double one = 1.0, zero = 0.0;
        dgemv_("N", &nsrow, &nscol, &one, block, &nsrow, yd, &inc, &zero, work, &inc);
      } else {
        std::fill(work, work + nsrow, 0.0);
        for (int j = 0; j < nscol; ++j) {  // from row j: zeros above
          const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow;
          const double yj = yd[j];
          for (int i = j; i < nsrow; ++i) work[i] += col[i] * yj;
        }
      }
      std::copy(work, work + nscol, yd);
      for (int i = 0; i < m; ++i) *out.row(nscol + i, rows[nscol + i], 1) -= work[nscol + i];
      return;
    }
    // Several right-hand sides: W = Y_d B', rows as columns of a k × n matrix.
    if (nscol * nsrow >= kSolveBlasMinEntriesBatch) {
      const int kk = static_cast<int>(k);
      const double one = 1.0, zero = 0.0;
      dgemm_("N", "T", &kk, &nsrow, &nscol, &one, yd, &kk, block, &nsrow, &zero, work, &kk);
    } else {
      std::fill(work, work + static_cast<std::ptrdiff_t>(nsrow) * k, 0.0);
      for (int j = 0; j < nscol; ++j) {
        const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow;
        const double* yj = yd + j * k;
        for (int i = j; i < nsrow; ++i) {
          const double l = col[i];
          double* wi = work + i * k;
          for (std::ptrdiff_t c = 0; c < k; ++c) wi[c] += l * yj[c];
        }
      }
    }
    std::copy(work, work + nscol * k, yd);
    for (int i = 0; i < m; ++i) {
      double* yr = out.row(nscol + i, rows[nscol + i], k);
      const double* w = work + (nscol + i) * k;
      for (std::ptrdiff_t c = 0; c < k; ++c) yr[c] -= w[c];
    }
  }

  // forwardInverted for one right-hand side on a compact block: column j
  // of B from its diagonal down, nsrow - j entries.
  static void forwardCompact(const std::uint32_t* c, const int* rows, int nscol, int nsrow,
                             double* yd, const Out& out, double* work) {
    std::fill(work, work + nsrow, 0.0);
    for (int j = 0; j < nscol; ++j) {
      const double yj = yd[j];
      double* w = work + j;
      const int size = nsrow - j;
      compactAxpy(w, c, yj, size);
      c += size;
    }
    std::copy(work, work + nscol, yd);
    for (int i = nscol; i < nsrow; ++i) *out.row(i, rows[i], 1) -= work[i];
  }

  // backwardInverted for one right-hand side on a compact block.
  static void backwardCompact(const std::uint32_t* c, const int* rows, int nscol, int nsrow,
                              double* yd, const double* y, double* work) {
    std::copy(yd, yd + nscol, work);
    for (int i = nscol; i < nsrow; ++i) work[i] = -y[rows[i]];
    for (int j = 0; j < nscol; ++j) {
      const int size = nsrow - j;
      yd[j] = compactDot(c, work + j, size);
      c += size;
    }
  }

  // z_d = B' [y_d; -z_o].
  void backwardInverted(const double* block, const int* rows, int nscol, int nsrow, double* yd,
                        const double* y, double* work) const {
    const int m = nsrow - nscol;
    std::copy(yd, yd + nscol * k, work);
    for (int i = 0; i < m; ++i) {
      const double* yr = y + rows[nscol + i] * k;
      double* w = work + (nscol + i) * k;
      for (std::ptrdiff_t c = 0; c < k; ++c) w[c] = -yr[c];
    }
    if (k == 1) {
      if (nscol * nsrow >= kSolveBlasMinEntries) {
        const int inc = 1;
        const double one = 1.0, zero = 0.0;
        dgemv_("T", &nsrow, &nscol, &one, block, &nsrow, work, &inc, &zero, yd, &inc);
        return;
      }
      for (int j = 0; j < nscol; ++j) {  // from row j: zeros above
        const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow;
        yd[j] = dot(col, work, j, nsrow);
      }
      return;
    }
    if (nscol * nsrow >= kSolveBlasMinEntriesBatch) {
      const int kk = static_cast<int>(k);
      const double one = 1.0, zero = 0.0;
      dgemm_("N", "N", &kk, &nscol, &nsrow, &one, work, &kk, block, &nsrow, &zero, yd, &kk);
      return;
    }
    for (int j = 0; j < nscol; ++j) {
      const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow;
      double* yj = yd + j * k;
      std::fill(yj, yj + k, 0.0);
      for (int i = j; i < nsrow; ++i) {
        const double l = col[i];
        const double* wi = work + i * k;
        for (std::ptrdiff_t c = 0; c < k; ++c) yj[c] += l * wi[c];
      }
    }
  }
};

}  // namespace
}  // namespace heatgeo::core::detail
