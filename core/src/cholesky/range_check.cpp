#include "range_check.h"

#include <algorithm>
#include <cmath>

#include "cholmod_util.h"
#include "tuning.h"

namespace heatgeo::core::detail {

using tuning::kInverseMaxCols;

// An M-matrix up to round-off: no off-diagonal entry above
// kRoundoffPositive sqrt(a_ii a_jj). Cocircular corners (a grid's right
// angles) give cotan weights of +-1e-16 rather than 0. Such an entry is
// harmless: A = B + d (e_i + e_j)(e_i + e_j)', B an M-matrix with its
// diagonal lowered by d, changes each entry of A^-1 by at most 4 d
// max(B^-1_ii, B^-1_jj) relative to itself (Sherman-Morrison, with the path
// products b_ki b_il <= b_kl b_ii of inverse M-matrices), ~1e-15 here.
constexpr double kRoundoffPositive = 1e-13;

bool nearMMatrix(const SparseMatrix& lower) {
  const Eigen::VectorXd diagonal = lower.diagonal();
  for (int col = 0; col < lower.outerSize(); ++col) {
    if (!(diagonal[col] > 0)) return false;
    for (SparseMatrix::InnerIterator it(lower, col); it; ++it) {
      if (it.row() == col || it.value() <= 0) continue;
      if (!(it.value() <= kRoundoffPositive * std::sqrt(diagonal[col] * diagonal[it.row()]))) {
        return false;
      }
    }
  }
  return true;
}

bool countsExact(const SparseMatrix& lower, const cholmod_factor* f,
                 const std::vector<int>& nonzeros) {
  const int* counts = static_cast<const int*>(f->ColCount);
  if (std::equal(nonzeros.begin(), nonzeros.end(), counts)) return true;
  const double* values = lower.valuePtr();
  if (std::find(values, values + lower.nonZeros(), 0.0) == values + lower.nonZeros()) {
    return false;  // fewer nonzeros than the pattern has, and no zero in A: underflow
  }
  SparseMatrix without_zeros = lower;
  without_zeros.prune([](Eigen::Index, Eigen::Index, double v) { return v != 0; });
  without_zeros.makeCompressed();
  cholmod_common c{};
  cholmod_start(&c);
  configure(c, CholeskyConfig{});  // simplicial: only the column counts are wanted
  c.method[0].ordering = CHOLMOD_GIVEN;
  c.postorder = 0;  // keep the given order: the factor's own
  cholmod_sparse a = viewLower(without_zeros);
  cholmod_factor* symbolic = cholmod_analyze_p(&a, static_cast<int*>(f->Perm), nullptr, 0, &c);
  const bool exact =
      symbolic != nullptr && c.status == CHOLMOD_OK &&
      std::equal(nonzeros.begin(), nonzeros.end(), static_cast<const int*>(symbolic->ColCount));
  cholmod_free_factor(&symbolic, &c);
  cholmod_finish(&c);
  return exact;
}

bool scanColumns(const cholmod_factor* f, std::vector<int>& nonzeros) {
  const double* lx = static_cast<const double*>(f->x);
  auto column = [&](const double* v, int size, int j) {
    const ColumnScan scan = scanColumn(v, size);
    nonzeros[static_cast<std::size_t>(j)] = scan.nonzero;
    return !scan.subnormal;
  };
  if (!f->is_super) {
    const int* p = static_cast<const int*>(f->p);
    const int* nz = static_cast<const int*>(f->nz);
    for (std::size_t j = 0; j < f->n; ++j) {
      if (!column(lx + p[j], nz[j], static_cast<int>(j))) return false;
    }
    return true;
  }
  const int* super = static_cast<const int*>(f->super);
  const int* pi = static_cast<const int*>(f->pi);
  const int* px = static_cast<const int*>(f->px);
  for (std::size_t sn = 0; sn < f->nsuper; ++sn) {
    const int nscol = super[sn + 1] - super[sn], nsrow = pi[sn + 1] - pi[sn];
    if (nscol <= kInverseMaxCols) continue;
    for (int j = 0; j < nscol; ++j) {
      const double* v = lx + px[sn] + static_cast<std::ptrdiff_t>(j) * nsrow + j;
      if (!column(v, nsrow - j, super[sn] + j)) return false;
    }
  }
  return true;
}

}  // namespace heatgeo::core::detail
