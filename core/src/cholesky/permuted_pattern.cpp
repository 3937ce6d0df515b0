#include "permuted_pattern.h"

#include <algorithm>
#include <utility>

namespace heatgeo::core::detail {

PermutedPattern permutedPattern(const SparseMatrix& lower, const cholmod_factor* f) {
  PermutedPattern out;
  const auto n = static_cast<std::size_t>(lower.cols());
  const int* perm = static_cast<const int*>(f->Perm);
  out.upper = !f->is_super;
  out.iperm.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    out.iperm[perm ? static_cast<std::size_t>(perm[k]) : k] = static_cast<int>(k);
  }
  const int* outer = lower.outerIndexPtr();
  const int* inner = lower.innerIndexPtr();
  const auto nnz = static_cast<std::size_t>(outer[n]);
  // Entry k's place (row, col) in the permuted triangle; a counting sort by
  // row, then one (stable) by column, leaves each column's rows ascending.
  auto place = [&](std::size_t j, int k) {
    const int a = out.iperm[static_cast<std::size_t>(inner[k])];
    const int b = out.iperm[j];
    return out.upper ? std::pair{std::min(a, b), std::max(a, b)}
                     : std::pair{std::max(a, b), std::min(a, b)};
  };
  std::vector<int> column_of(nnz);  // A's column of entry k
  std::vector<int> start(n + 1, 0);
  for (std::size_t j = 0; j < n; ++j) {
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      column_of[static_cast<std::size_t>(k)] = static_cast<int>(j);
      ++start[static_cast<std::size_t>(place(j, k).first) + 1];
    }
  }
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<int> by_row(nnz);
  for (std::size_t j = 0; j < n; ++j) {
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      by_row[static_cast<std::size_t>(start[static_cast<std::size_t>(place(j, k).first)]++)] = k;
    }
  }
  out.p.assign(n + 1, 0);
  for (std::size_t j = 0; j < n; ++j) {
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      ++out.p[static_cast<std::size_t>(place(j, k).second) + 1];
    }
  }
  for (std::size_t v = 0; v < n; ++v) out.p[v + 1] += out.p[v];
  std::copy(out.p.begin(), out.p.end() - 1, start.begin());
  out.i.resize(nnz);
  out.dest.resize(nnz);
  for (int k : by_row) {
    const auto [row, col] =
        place(static_cast<std::size_t>(column_of[static_cast<std::size_t>(k)]), k);
    const int q = start[static_cast<std::size_t>(col)]++;
    out.i[static_cast<std::size_t>(q)] = row;
    out.dest[static_cast<std::size_t>(k)] = q;
  }
  return out;
}

bool fillPermuted(const PermutedPattern& pp, const SparseMatrix& lower, std::vector<double>& x) {
  const auto n = static_cast<std::size_t>(lower.cols());
  if (!lower.isCompressed() || pp.iperm.size() != n ||
      static_cast<std::size_t>(lower.nonZeros()) != pp.dest.size()) {
    return false;
  }
  const int* outer = lower.outerIndexPtr();
  const int* inner = lower.innerIndexPtr();
  const double* values = lower.valuePtr();
  x.resize(pp.dest.size());
  for (std::size_t j = 0; j < n; ++j) {
    const int b = pp.iperm[j];
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      const int a = pp.iperm[static_cast<std::size_t>(inner[k])];
      const int r = pp.upper ? std::min(a, b) : std::max(a, b);
      const int c = pp.upper ? std::max(a, b) : std::min(a, b);
      const int q = pp.dest[static_cast<std::size_t>(k)];
      if (q < pp.p[static_cast<std::size_t>(c)] || q >= pp.p[static_cast<std::size_t>(c) + 1] ||
          pp.i[static_cast<std::size_t>(q)] != r) {
        return false;
      }
      x[static_cast<std::size_t>(q)] = values[k];
    }
  }
  return true;
}

}  // namespace heatgeo::core::detail
