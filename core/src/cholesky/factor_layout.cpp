#include "factor_layout.h"

#include <algorithm>
#include <cstring>

#include "blas.h"
#include "range_check.h"
#include "tuning.h"

namespace heatgeo::core::detail {
namespace {

using tuning::kInverseMaxCols;
using tuning::kInvertLoopsMaxCols;

// x_j -= x_q l_q for q = 0..count-1 in order, x_q at x + q stride, m rows:
// four columns a pass, x_j read and written once for the four, the
// operations and their order those of one column at a time, so that results
// are bit for bit the same. The inversion's loops (invertSupernodes) spend
// most of their time here (docs/performance-factor.md#inverted-supernodes).
void subtractColumns(double* __restrict xj, const double* __restrict x, std::ptrdiff_t stride,
                     const double* __restrict l, int count, int m) {
  int q = 0;
  for (; q + 4 <= count; q += 4) {
    const double* x0 = x + q * stride;
    const double* x1 = x0 + stride;
    const double* x2 = x1 + stride;
    const double* x3 = x2 + stride;
    const double l0 = l[q], l1 = l[q + 1], l2 = l[q + 2], l3 = l[q + 3];
    for (int i = 0; i < m; ++i) {
      xj[i] = (((xj[i] - x0[i] * l0) - x1[i] * l1) - x2[i] * l2) - x3[i] * l3;
    }
  }
  for (; q < count; ++q) {
    const double* xq = x + q * stride;
    const double lq = l[q];
    for (int i = 0; i < m; ++i) xj[i] -= xq[i] * lq;
  }
}

}  // namespace

// Plain loops up to kInvertLoopsMaxCols columns, dtrsm above; the range
// check is fed column by column as the loops reach them (the data is then
// in cache).
void invertSupernodes(cholmod_factor* f, std::vector<char>& inverted, bool& in_range,
                      std::vector<int>& nonzeros) {
  const auto nsuper = static_cast<std::ptrdiff_t>(f->nsuper);
  const int* super = static_cast<const int*>(f->super);
  const int* pi = static_cast<const int*>(f->pi);
  const int* px = static_cast<const int*>(f->px);
  double* lx = static_cast<double*>(f->x);
  inverted.assign(static_cast<std::size_t>(nsuper), 0);
  std::vector<double> inverse;  // L_d^-1, nscol × nscol, column-major
  InverseCheck check;
  for (std::ptrdiff_t sn = 0; sn < nsuper; ++sn) {
    const int nscol = super[sn + 1] - super[sn], nsrow = pi[sn + 1] - pi[sn], m = nsrow - nscol;
    if (nscol > kInverseMaxCols) continue;
    double* block = lx + px[sn];
    auto at = [&](int i, int j) -> double& {
      return block[static_cast<std::ptrdiff_t>(j) * nsrow + i];
    };
    if (in_range) check.start(nscol, nsrow);
    int* column_nonzeros = in_range ? nonzeros.data() + super[sn] : nullptr;
    const bool blas = nscol > kInvertLoopsMaxCols;
    // L_o L_d^-1 first, while L_d is still there: X L_d = L_o. With BLAS
    // (dtrsm, in place) the range check reads every column of L before and
    // every column of X after; with loops, X's columns from the last
    // (column j of X needs the later ones), each in place, the check fed
    // column by column as the loops reach them (the data is then in cache).
    const double one = 1.0;
    if (blas) {
      for (int j = nscol - 1; j >= 0 && in_range; --j) {
        in_range = check.column(&at(0, j), j, column_nonzeros[j]);
      }
      if (m > 0) dtrsm_("R", "L", "N", "N", &m, &nscol, &one, block, &nsrow, &at(nscol, 0), &nsrow);
      for (int j = nscol - 1; j >= 0 && in_range; --j) {
        in_range = check.outerInRange(&at(nscol, j), j);
      }
    } else {
      for (int j = nscol - 1; j >= 0; --j) {
        double* xj = &at(nscol, j);
        if (in_range) in_range = check.column(&at(0, j), j, column_nonzeros[j]);
        if (j + 1 < nscol) {
          subtractColumns(xj, &at(nscol, j + 1), nsrow, &at(j + 1, j), nscol - j - 1, m);
        }
        const double d = at(j, j);
        for (int i = 0; i < m; ++i) xj[i] /= d;
        if (in_range) in_range = check.outerInRange(xj, j);
      }
    }
    // L_d^-1 (L_d X = I: dtrsm, or the loops column by column), then over
    // L_d, zeros above the diagonal.
    inverse.assign(static_cast<std::size_t>(nscol) * static_cast<std::size_t>(nscol), 0.0);
    for (int c = 0; c < nscol; ++c) inverse[static_cast<std::size_t>(c) * nscol + c] = 1.0;
    if (blas) {
      dtrsm_("L", "L", "N", "N", &nscol, &nscol, &one, block, &nsrow, inverse.data(), &nscol);
    } else {
      for (int c = 0; c < nscol; ++c) {
        double* x = inverse.data() + static_cast<std::ptrdiff_t>(c) * nscol;
        for (int j = c; j < nscol; ++j) {
          x[j] /= at(j, j);
          for (int i = j + 1; i < nscol; ++i) x[i] -= at(i, j) * x[j];
        }
      }
    }
    for (int j = 0; j < nscol; ++j) {
      for (int i = 0; i < nscol; ++i) {
        at(i, j) = i < j ? 0.0 : inverse[static_cast<std::size_t>(j) * nscol + i];
      }
    }
    inverted[static_cast<std::size_t>(sn)] = 1;
    if (in_range) in_range = check.diagonalInRange(block);
  }
}

void compactValues(cholmod_factor* f, Values& values, cholmod_common& c) {
  const auto nsuper = static_cast<std::size_t>(f->nsuper);
  const int* super = static_cast<const int*>(f->super);
  const int* pi = static_cast<const int*>(f->pi);
  const int* px = static_cast<const int*>(f->px);
  auto* bytes = static_cast<unsigned char*>(f->x);
  std::size_t out = 0;  // in words
  for (std::size_t sn = 0; sn < nsuper; ++sn) {
    const int nscol = super[sn + 1] - super[sn], nsrow = pi[sn + 1] - pi[sn];
    const unsigned char* from = bytes + static_cast<std::size_t>(px[sn]) * sizeof(double);
    if (!values.inverted[sn]) {
      out += out & 1;
      values.offset[sn] = out;
      const std::size_t size = static_cast<std::size_t>(nscol) * static_cast<std::size_t>(nsrow);
      std::memmove(bytes + out * 4, from, size * sizeof(double));
      out += 2 * size;
      continue;
    }
    values.offset[sn] = out;
    for (int j = 0; j < nscol; ++j) {
      for (int i = j; i < nsrow; ++i) {
        double v;
        std::memcpy(&v, from + (static_cast<std::size_t>(j) * nsrow + i) * sizeof(double),
                    sizeof v);
        const std::uint32_t w = narrow(v);
        std::memcpy(bytes + out * 4, &w, sizeof w);
        ++out;
      }
    }
  }
  const std::size_t doubles = std::max<std::size_t>((out + 1) / 2, 1);
  // Should shrinking fail, CHOLMOD returns the block as it was, which
  // holds the same values.
  if (doubles < f->xsize) f->x = cholmod_realloc(doubles, sizeof(double), f->x, &f->xsize, &c);
  c.status = CHOLMOD_OK;
  values.compact = true;
}

std::size_t factorBytes(const cholmod_factor* f) {
  const std::size_t n = f->n;
  std::size_t bytes = 2 * n * sizeof(int);  // Perm, ColCount
  if (f->is_super) {
    bytes += f->xsize * sizeof(double) + f->ssize * sizeof(int) + 3 * (f->nsuper + 1) * sizeof(int);
  } else {
    bytes += f->nzmax * (sizeof(double) + sizeof(int)) + (n + 1) * sizeof(int) +
             3 * n * sizeof(int) + 2 * sizeof(int);  // nz, next, prev
  }
  return bytes;
}

std::vector<int> supernodeParents(const cholmod_factor* f) {
  const auto nsuper = static_cast<int>(f->nsuper);
  const int* super = static_cast<const int*>(f->super);
  const int* pi = static_cast<const int*>(f->pi);
  const int* ls = static_cast<const int*>(f->s);
  std::vector<int> owner(f->n);
  for (int sn = 0; sn < nsuper; ++sn) {
    for (int j = super[sn]; j < super[sn + 1]; ++j) owner[static_cast<std::size_t>(j)] = sn;
  }
  std::vector<int> parent(static_cast<std::size_t>(nsuper), -1);
  for (int sn = 0; sn < nsuper; ++sn) {
    const int nscol = super[sn + 1] - super[sn], nsrow = pi[sn + 1] - pi[sn];
    if (nsrow > nscol) parent[static_cast<std::size_t>(sn)] = owner[ls[pi[sn] + nscol]];
  }
  return parent;
}

}  // namespace heatgeo::core::detail
