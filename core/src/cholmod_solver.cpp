#include "cholmod_solver.h"

#include <cholmod.h>

#include <dlfcn.h>

#include <cstring>
#include <mutex>
#include <string>

#include "heatgeo/error.h"

namespace heatgeo::core::detail {
namespace {

// A non-owning CHOLMOD view of an Eigen compressed lower triangle.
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

// CHOLMOD's supernodal kernels call BLAS on each supernode. A threaded BLAS
// (Debian's OpenBLAS) spawns its own threads for each of those calls, which
// on top of our own parallelism (the numeric factorizations run side by side,
// and a server answers queries on many threads) oversubscribes the cores:
// measured here, single-query solves ran 2.5-3x slower with OpenBLAS threads
// than without. So BLAS runs single-threaded in this process; parallelism
// comes from our threads. The symbol is looked up at run time, since the BLAS
// behind libblas.so.3 is whichever the system's alternatives select.
void useSingleThreadedBlas() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (const char* name : {"openblas_set_num_threads", "goto_set_num_threads"}) {
      if (void* sym = dlsym(RTLD_DEFAULT, name)) {
        reinterpret_cast<void (*)(int)>(sym)(1);
        return;
      }
    }
  });
}

}  // namespace

struct CholeskySymbolic::State {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
};

struct CholeskyFactor::State {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
};

CholeskySymbolic::CholeskySymbolic(const SparseMatrix& lower, const CholeskyConfig& config)
    : config_(config), state_(std::make_unique<State>()) {
  useSingleThreadedBlas();
  cholmod_start(&state_->common);
  configure(state_->common, config);
  cholmod_sparse a = viewLower(lower);
  state_->factor = cholmod_analyze(&a, &state_->common);
  if (state_->factor == nullptr || state_->common.status < CHOLMOD_OK) {
    const std::string why = statusText(state_->common.status);
    if (state_->factor) cholmod_free_factor(&state_->factor, &state_->common);
    cholmod_finish(&state_->common);
    throw Error(ErrorCode::kSolverFailure, "symbolic analysis failed: " + why);
  }
}

CholeskySymbolic::~CholeskySymbolic() {
  cholmod_free_factor(&state_->factor, &state_->common);
  cholmod_finish(&state_->common);
}

CholeskyFactor::CholeskyFactor(const CholeskySymbolic& symbolic, const SparseMatrix& lower)
    : n_(static_cast<std::size_t>(lower.rows())), state_(std::make_unique<State>()) {
  cholmod_common& c = state_->common;
  cholmod_start(&c);
  configure(c, symbolic.config());
  // Each numeric factor starts from its own copy of the shared symbolic one,
  // so two factorizations can run at once.
  state_->factor = cholmod_copy_factor(symbolic.state().factor, &c);
  cholmod_sparse a = viewLower(lower);
  const bool ok = state_->factor != nullptr && cholmod_factorize(&a, state_->factor, &c) &&
                  c.status == CHOLMOD_OK;
  if (!ok) {
    const std::string why =
        c.status == CHOLMOD_OK ? std::string("factorization failed") : statusText(c.status);
    if (state_->factor) cholmod_free_factor(&state_->factor, &c);
    cholmod_finish(&c);
    throw Error(ErrorCode::kSolverFailure, "Cholesky factorization failed: " + why);
  }
  cholmod_free_work(&c);
  bytes_ = factorBytes(state_->factor);
}

CholeskyFactor::~CholeskyFactor() {
  cholmod_free_factor(&state_->factor, &state_->common);
  cholmod_finish(&state_->common);
}

void CholeskyFactor::solve(const double* b, double* x, std::size_t ncols) const {
  if (ncols == 0) return;
  cholmod_common c{};
  cholmod_start(&c);
  c.print = 0;
  c.error_handler = nullptr;
  cholmod_dense rhs{};
  rhs.nrow = n_;
  rhs.ncol = ncols;
  rhs.nzmax = n_ * ncols;
  rhs.d = n_;
  rhs.x = const_cast<double*>(b);  // read only
  rhs.xtype = CHOLMOD_REAL;
  rhs.dtype = CHOLMOD_DOUBLE;
  // CHOLMOD takes the factor by non-const pointer but only reads it here.
  cholmod_dense* sol = cholmod_solve(CHOLMOD_A, state_->factor, &rhs, &c);
  if (sol == nullptr) {
    const int status = c.status;
    cholmod_finish(&c);
    throw Error(ErrorCode::kSolverFailure, "triangular solve failed: " + statusText(status));
  }
  std::memcpy(x, sol->x, n_ * ncols * sizeof(double));
  cholmod_free_dense(&sol, &c);
  cholmod_finish(&c);
}

}  // namespace heatgeo::core::detail
