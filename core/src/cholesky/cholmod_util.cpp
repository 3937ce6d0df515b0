#include "cholmod_util.h"

#include <cstring>

#include "heatgeo/error.h"

namespace heatgeo::core::detail {

cholmod_sparse viewLower(const SparseMatrix& lower) {
  cholmod_sparse a{};
  a.nrow = static_cast<std::size_t>(lower.rows());
  a.ncol = static_cast<std::size_t>(lower.cols());
  a.nzmax = static_cast<std::size_t>(lower.nonZeros());
  a.p = const_cast<int*>(lower.outerIndexPtr());
  a.i = const_cast<int*>(lower.innerIndexPtr());
  a.x = const_cast<double*>(lower.valuePtr());
  a.stype = -1;  // symmetric, lower triangle stored
  a.itype = CHOLMOD_INT;
  a.xtype = CHOLMOD_REAL;
  a.dtype = CHOLMOD_DOUBLE;
  a.sorted = 1;
  a.packed = 1;
  return a;
}

void configure(cholmod_common& c, const CholeskyConfig& config) {
  c.supernodal = config.supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
  c.final_ll = 1;  // LL' rather than LDL': one triangular structure for both solves
  c.nmethods = 1;
  c.method[0].ordering = config.metis ? CHOLMOD_METIS : CHOLMOD_AMD;
  c.postorder = 1;
  c.print = 0;
  c.error_handler = nullptr;
}

std::string statusText(int status) {
  switch (status) {
    case CHOLMOD_NOT_POSDEF:
      return "matrix is not positive definite";
    case CHOLMOD_OUT_OF_MEMORY:
      return "out of memory";
    case CHOLMOD_TOO_LARGE:
      return "problem too large";
    default:
      return "CHOLMOD status " + std::to_string(status);
  }
}

void cholmodSolve(int sys, cholmod_factor* factor, const double* b, double* out, std::size_t n,
                  std::size_t ncols) {
  cholmod_common c{};
  cholmod_start(&c);
  c.print = 0;
  c.error_handler = nullptr;
  cholmod_dense rhs{};
  rhs.nrow = n;
  rhs.ncol = ncols;
  rhs.nzmax = n * ncols;
  rhs.d = n;
  rhs.x = const_cast<double*>(b);  // read only
  rhs.xtype = CHOLMOD_REAL;
  rhs.dtype = CHOLMOD_DOUBLE;
  cholmod_dense* sol = cholmod_solve(sys, factor, &rhs, &c);
  if (sol == nullptr) {
    const int status = c.status;
    cholmod_finish(&c);
    throw Error(ErrorCode::kSolverFailure, "triangular solve failed: " + statusText(status));
  }
  std::memcpy(out, sol->x, n * ncols * sizeof(double));
  cholmod_free_dense(&sol, &c);
  cholmod_finish(&c);
}

void permute(const double* b, double* y, const int* perm, std::size_t n, std::size_t ncols) {
  for (std::size_t c = 0; c < ncols; ++c) {
    for (std::size_t i = 0; i < n; ++i) y[c * n + i] = b[c * n + (perm ? perm[i] : i)];
  }
}
void unpermute(const double* y, double* x, const int* perm, std::size_t n, std::size_t ncols) {
  for (std::size_t c = 0; c < ncols; ++c) {
    for (std::size_t i = 0; i < n; ++i) x[c * n + (perm ? perm[i] : i)] = y[c * n + i];
  }
}

}  // namespace heatgeo::core::detail
