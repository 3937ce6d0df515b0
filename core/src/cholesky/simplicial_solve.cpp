// The solves on a simplicial LL' factor that CHOLMOD's own solve does not
// do as well: sparse right-hand sides, and several right-hand sides at once.
#include <algorithm>
#include <cstddef>
#include <vector>

#include "cholmod_solver.h"
#include "cholmod_util.h"
#include "factor_state.h"
#include "tuning.h"
#include "work_pool.h"

namespace heatgeo::core::detail {
namespace {

// A simplicial factor's arrays: column j of L holds nz[j] entries from
// p[j], the diagonal first, rows at i and values at x; perm is the fill-
// reducing permutation (null: none).
struct SimplicialView {
  const int* perm;
  const int* p;
  const int* i;
  const int* nz;
  const double* x;
  explicit SimplicialView(const cholmod_factor* f)
      : perm(static_cast<const int*>(f->Perm)),
        p(static_cast<const int*>(f->p)),
        i(static_cast<const int*>(f->i)),
        nz(static_cast<const int*>(f->nz)),
        x(static_cast<const double*>(f->x)) {}
};

}  // namespace

// A simplicial LL' factor with sparse right-hand sides: the column-oriented
// forward solve skips every column whose entry is still zero, so only the
// elimination-tree paths of the nonzeros are visited.
void CholeskyFactor::solveSimplicialSparse(const double* b, double* x, std::size_t ncols) const {
  const auto n = static_cast<std::ptrdiff_t>(n_);
  const SimplicialView ll(state_->factor);
  std::vector<double> y(static_cast<std::size_t>(n) * ncols);
  permute(b, y.data(), ll.perm, n_, ncols);
  for (std::size_t c = 0; c < ncols; ++c) {
    double* yc = y.data() + c * n_;
    for (std::ptrdiff_t j = 0; j < n; ++j) {
      if (yc[j] == 0) continue;
      const int p = ll.p[j], end = ll.p[j] + ll.nz[j];
      const double yj = yc[j] / ll.x[p];
      yc[j] = yj;
      for (int q = p + 1; q < end; ++q) yc[ll.i[q]] -= ll.x[q] * yj;
    }
  }
  // The backward solve is dense: CHOLMOD's (which unrolls chains of columns)
  // does it, then x = P' z.
  std::vector<double> z(y.size());
  cholmodSolve(CHOLMOD_Lt, state_->factor, y.data(), z.data(), n_, ncols);
  unpermute(z.data(), x, ll.perm, n_, ncols);
}

// Several right-hand sides on a simplicial LL' factor, kSimplicialInterleave
// at a time with their rows interleaved (a row's eight values one cache line,
// on a line): each entry of L is read once for the group, and each update is
// one short vector operation, where CHOLMOD's solve takes four columns a pass
// and allocates its result and workspace on every call
// (docs/performance-factor.md#simplicial-solves). The forward solve skips
// rows still zero in the whole group, as solveSimplicialSparse does; columns
// past the last right-hand side are zero. Single right-hand sides stay with
// solveSimplicialSparse and CHOLMOD (batches match them to rounding). x may
// be b: each group of columns is read in full before it is written.
void CholeskyFactor::solveSimplicialInterleaved(const double* b, double* x,
                                                std::size_t ncols) const {
  const auto n = static_cast<std::ptrdiff_t>(n_);
  const SimplicialView ll(state_->factor);
  constexpr std::size_t kw = tuning::kSimplicialInterleave;
  PooledMatrix y_buffer(static_cast<Eigen::Index>(kw), n);
  double* const y = y_buffer->data();
  for (std::size_t c0 = 0; c0 < ncols; c0 += kw) {
    const std::size_t cols = std::min(kw, ncols - c0);
    for (std::ptrdiff_t i = 0; i < n; ++i) {  // y = P b
      double* row = y + i * static_cast<std::ptrdiff_t>(kw);
      const std::ptrdiff_t from = ll.perm ? ll.perm[i] : i;
      for (std::size_t c = 0; c < kw; ++c) row[c] = c < cols ? b[(c0 + c) * n_ + from] : 0.0;
    }
    for (std::ptrdiff_t j = 0; j < n; ++j) {  // L y' = y
      double* yj = y + j * static_cast<std::ptrdiff_t>(kw);
      bool zero = true;
      for (std::size_t c = 0; c < kw; ++c) zero &= yj[c] == 0;
      if (zero) continue;
      const int p = ll.p[j], end = ll.p[j] + ll.nz[j];
      const double d = ll.x[p];
      for (std::size_t c = 0; c < kw; ++c) yj[c] /= d;
      for (int q = p + 1; q < end; ++q) {
        const double l = ll.x[q];
        double* yi = y + static_cast<std::ptrdiff_t>(ll.i[q]) * static_cast<std::ptrdiff_t>(kw);
        for (std::size_t c = 0; c < kw; ++c) yi[c] -= l * yj[c];
      }
    }
    for (std::ptrdiff_t j = n - 1; j >= 0; --j) {  // L' z = y'
      double* yj = y + j * static_cast<std::ptrdiff_t>(kw);
      const int p = ll.p[j], end = ll.p[j] + ll.nz[j];
      for (int q = p + 1; q < end; ++q) {
        const double l = ll.x[q];
        const double* zi =
            y + static_cast<std::ptrdiff_t>(ll.i[q]) * static_cast<std::ptrdiff_t>(kw);
        for (std::size_t c = 0; c < kw; ++c) yj[c] -= l * zi[c];
      }
      const double d = ll.x[p];
      for (std::size_t c = 0; c < kw; ++c) yj[c] /= d;
    }
    for (std::ptrdiff_t i = 0; i < n; ++i) {  // x = P' z
      const double* row = y + i * static_cast<std::ptrdiff_t>(kw);
      const std::ptrdiff_t to = ll.perm ? ll.perm[i] : i;
      for (std::size_t c = 0; c < cols; ++c) x[(c0 + c) * n_ + to] = row[c];
    }
  }
}

}  // namespace heatgeo::core::detail
