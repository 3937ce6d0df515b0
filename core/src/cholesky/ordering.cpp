// Fill-reducing orderings: METIS's nested dissection (under one process-wide
// lock, see nodeNd) or CHOLMOD's AMD.
#include <metis.h>

#include <mutex>

#include "cholmod_solver.h"
#include "cholmod_util.h"
#include "heatgeo/error.h"

namespace heatgeo::core::detail {
namespace {

static_assert(sizeof(idx_t) == sizeof(int), "Debian's METIS is built with 32-bit indices");

// An undirected graph in METIS's compressed form (no self loops).
struct Graph {
  std::vector<idx_t> xadj{0};
  std::vector<idx_t> adjncy;
  idx_t size() const { return static_cast<idx_t>(xadj.size()) - 1; }
};

Graph graphOfLower(const SparseMatrix& lower) {
  const auto n = static_cast<std::size_t>(lower.cols());
  std::vector<idx_t> degree(n + 1, 0);
  for (Eigen::Index j = 0; j < lower.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(lower, j); it; ++it) {
      if (it.row() > j) {
        ++degree[static_cast<std::size_t>(it.row()) + 1];
        ++degree[static_cast<std::size_t>(j) + 1];
      }
    }
  }
  Graph g;
  g.xadj.resize(n + 1);
  for (std::size_t v = 0; v < n; ++v) degree[v + 1] += degree[v];
  std::copy(degree.begin(), degree.end(), g.xadj.begin());
  g.adjncy.resize(static_cast<std::size_t>(degree[n]));
  for (Eigen::Index j = 0; j < lower.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(lower, j); it; ++it) {
      if (it.row() > j) {
        g.adjncy[static_cast<std::size_t>(degree[static_cast<std::size_t>(it.row())]++)] =
            static_cast<idx_t>(j);
        g.adjncy[static_cast<std::size_t>(degree[static_cast<std::size_t>(j)]++)] =
            static_cast<idx_t>(it.row());
      }
    }
  }
  return g;
}

// METIS's nested dissection; perm[k] is the vertex eliminated k-th (CHOLMOD's
// convention too). False if METIS fails.
//
// METIS keeps its random number generator's state in globals: two calls at
// once (the two halves of a dissection on two threads, or two meshes
// prepared at once) draw from one sequence in whatever order the threads
// interleave, and produce different orderings run to run (a data race, and
// factors whose size varied by 0.3% between identical runs). So every METIS
// call in the process runs under one lock, and each, seeding itself on
// entry, is deterministic (docs/performance-factor.md#orderings).
bool nodeNd(Graph& g, std::vector<idx_t>& perm) {
  static std::mutex metis_mutex;
  idx_t n = g.size();
  perm.resize(static_cast<std::size_t>(n));
  if (n == 0) return true;
  std::vector<idx_t> iperm(static_cast<std::size_t>(n));
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_NUMBERING] = 0;
  const std::lock_guard lock(metis_mutex);
  return METIS_NodeND(&n, g.xadj.data(), g.adjncy.data(), nullptr, options, perm.data(),
                      iperm.data()) == METIS_OK;
}

// Nested dissection ordering of the pattern of `lower`, or empty if METIS
// fails (the caller falls back to AMD).
std::vector<int> metisOrdering(const SparseMatrix& lower) {
  Graph g = graphOfLower(lower);
  std::vector<idx_t> perm;
  if (!nodeNd(g, perm)) return {};
  return {perm.begin(), perm.end()};
}

}  // namespace

std::vector<int> fillReducingOrdering(const SparseMatrix& lower, const CholeskyConfig& config) {
  // The ordering alone (what cholmod_analyze computes first), without the
  // symbolic factorization: that part runs later on the real pattern, and
  // holding two symbolic factors at once would raise the prepare's peak.
  if (config.metis) {
    std::vector<int> perm = metisOrdering(lower);
    if (perm.size() == static_cast<std::size_t>(lower.rows())) return perm;
  }
  cholmod_common c{};
  cholmod_start(&c);
  configure(c, config);
  cholmod_sparse a = viewLower(lower);
  std::vector<int> perm(a.nrow);
  const int ok = cholmod_amd(&a, nullptr, 0, perm.data(), &c);
  const int status = c.status;
  cholmod_finish(&c);
  if (!ok || status < CHOLMOD_OK) {
    throw Error(ErrorCode::kSolverFailure, "fill-reducing ordering failed: " + statusText(status));
  }
  return perm;
}

}  // namespace heatgeo::core::detail
