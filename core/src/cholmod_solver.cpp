#include "cholmod_solver.h"

#include <cholmod.h>
#include <dlfcn.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

#include "heatgeo/error.h"

// Fortran BLAS (32-bit integers, as Debian's libblas.so.3 and CHOLMOD use).
extern "C" {
void dgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
            const double* alpha, const double* a, const int* lda, const double* b, const int* ldb,
            const double* beta, double* c, const int* ldc);
void dgemv_(const char* trans, const int* m, const int* n, const double* alpha, const double* a,
            const int* lda, const double* x, const int* incx, const double* beta, double* y,
            const int* incy);
void dtrsv_(const char* uplo, const char* trans, const char* diag, const int* n, const double* a,
            const int* lda, double* x, const int* incx);
void dtrsm_(const char* side, const char* uplo, const char* transa, const char* diag, const int* m,
            const int* n, const double* alpha, const double* a, const int* lda, double* b,
            const int* ldb);
}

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

// Solves `sys` (CHOLMOD_A, CHOLMOD_Lt, ...) for n × ncols right-hand sides
// (column-major, leading dimension n) into `out`, in a workspace of its own.
// CHOLMOD takes the factor by non-const pointer but only reads it here.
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

// y = P b and x = P' y, column by column; a null `perm` is the identity.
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

// Supernodes with at least this many entries go to BLAS for single
// right-hand sides; smaller ones (most of a surface mesh's) run plain loops,
// cheaper than a BLAS call's overhead.
constexpr int kBlasBlock = 2048;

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
  if (symbolic.config().supernodal && symbolic.config().simplicial_solves) {
    // to LL', simplicial, packed, monotonic: values are copied, not recomputed.
    if (!cholmod_change_factor(CHOLMOD_REAL, 1, 0, 1, 1, state_->factor, &c)) {
      const std::string why = statusText(c.status);
      cholmod_free_factor(&state_->factor, &c);
      cholmod_finish(&c);
      throw Error(ErrorCode::kSolverFailure, "factor conversion failed: " + why);
    }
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
  if (state_->factor->is_super) {
    // A single dense right-hand side is as fast through CHOLMOD (measured:
    // within noise, ours a little slower); sparse ones and batches are
    // faster through ours.
    bool use_ours = ncols > 1;
    if (!use_ours) {
      const std::size_t nonzeros =
          static_cast<std::size_t>(std::count_if(b, b + n_, [](double v) { return v != 0; }));
      use_ours = nonzeros * 8 < n_;
    }
    if (use_ours) {
      solveSupernodal(b, x, ncols);
      return;
    }
  } else if (state_->factor->is_ll) {
    const std::size_t nonzeros =
        static_cast<std::size_t>(std::count_if(b, b + n_ * ncols, [](double v) { return v != 0; }));
    if (nonzeros * 8 < n_ * ncols) {
      solveSimplicialSparse(b, x, ncols);
      return;
    }
  }
  cholmodSolve(CHOLMOD_A, state_->factor, b, x, n_, ncols);
}

// A simplicial LL' factor with sparse right-hand sides: the column-oriented
// forward solve skips every column whose entry is still zero, so only the
// elimination-tree paths of the nonzeros are visited. Column j of L holds
// nz[j] entries from p[j], the diagonal first.
void CholeskyFactor::solveSimplicialSparse(const double* b, double* x, std::size_t ncols) const {
  const cholmod_factor* f = state_->factor;
  const auto n = static_cast<std::ptrdiff_t>(n_);
  const int* perm = static_cast<const int*>(f->Perm);
  const int* lp = static_cast<const int*>(f->p);
  const int* li = static_cast<const int*>(f->i);
  const int* lnz = static_cast<const int*>(f->nz);
  const double* lx = static_cast<const double*>(f->x);
  std::vector<double> y(static_cast<std::size_t>(n) * ncols);
  permute(b, y.data(), perm, n_, ncols);
  for (std::size_t c = 0; c < ncols; ++c) {
    double* yc = y.data() + c * n_;
    for (std::ptrdiff_t j = 0; j < n; ++j) {
      if (yc[j] == 0) continue;
      const int p = lp[j], end = lp[j] + lnz[j];
      const double yj = yc[j] / lx[p];
      yc[j] = yj;
      for (int q = p + 1; q < end; ++q) yc[li[q]] -= lx[q] * yj;
    }
  }
  // The backward solve is dense: CHOLMOD's (which unrolls chains of columns)
  // does it, then x = P' z.
  std::vector<double> z(y.size());
  cholmodSolve(CHOLMOD_Lt, state_->factor, y.data(), z.data(), n_, ncols);
  unpermute(z.data(), x, perm, n_, ncols);
}

// Our own solve on CHOLMOD's supernodal LL' factor, for two reasons.
// (1) The forward solve skips every supernode whose part of the right-hand
//     side is still zero when it is reached: a heat query's right-hand side
//     has a few nonzeros, so only the supernodes on their elimination-tree
//     paths to the root are touched, and the forward half of the heat solve
//     (a full pass over a factor of hundreds of MB on large meshes) all but
//     disappears. (2) No workspace is allocated per supernode and single
//     right-hand sides use plain loops rather than BLAS-2 calls, whose
//     per-call overhead dominates on the many small supernodes of a surface
//     mesh. Several right-hand sides use BLAS-3 (dtrsm, dgemm) per supernode.
// Layout (CHOLMOD's supernodal factor): supernode s holds columns
// [super[s], super[s+1]) as a dense column-major block of nsrow rows (the
// first nscol of which are those columns), nsrow = pi[s+1] - pi[s], values
// at x[px[s]], row indices at s[pi[s]].
void CholeskyFactor::solveSupernodal(const double* b, double* x, std::size_t ncols) const {
  const cholmod_factor* f = state_->factor;
  const auto n = static_cast<std::ptrdiff_t>(n_);
  const int* perm = static_cast<const int*>(f->Perm);
  const int* super = static_cast<const int*>(f->super);
  const int* pi = static_cast<const int*>(f->pi);
  const int* px = static_cast<const int*>(f->px);
  const int* ls = static_cast<const int*>(f->s);
  const double* lx = static_cast<const double*>(f->x);
  const auto nsuper = static_cast<std::ptrdiff_t>(f->nsuper);
  const auto k = static_cast<std::ptrdiff_t>(ncols);

  // y = P b, column by column (ld n).
  std::vector<double> y(static_cast<std::size_t>(n * k));
  permute(b, y.data(), perm, n_, ncols);
  std::vector<double> work(std::max<std::size_t>(1, f->maxesize) * ncols);
  const int ldy = static_cast<int>(n);
  const double one = 1.0, zero = 0.0, minus_one = -1.0;

  // Forward: L y = P b.
  for (std::ptrdiff_t sn = 0; sn < nsuper; ++sn) {
    const int k1 = super[sn], k2 = super[sn + 1];
    const int nscol = k2 - k1, nsrow = pi[sn + 1] - pi[sn], m = nsrow - nscol;
    const double* block = lx + px[sn];
    const int* rows = ls + pi[sn];
    bool nonzero = false;
    for (std::ptrdiff_t c = 0; c < k && !nonzero; ++c) {
      const double* yc = y.data() + c * n + k1;
      for (int j = 0; j < nscol; ++j) {
        if (yc[j] != 0) {
          nonzero = true;
          break;
        }
      }
    }
    if (!nonzero) continue;  // nothing flows out of this supernode
    if (k == 1 && nscol * nsrow >= kBlasBlock) {
      double* yd = y.data() + k1;
      const int inc = 1;
      dtrsv_("L", "N", "N", &nscol, block, &nsrow, yd, &inc);
      if (m == 0) continue;
      dgemv_("N", &m, &nscol, &one, block + nscol, &nsrow, yd, &inc, &zero, work.data(), &inc);
      for (int i = 0; i < m; ++i) y[static_cast<std::size_t>(rows[nscol + i])] -= work[i];
      continue;
    }
    if (k == 1) {
      double* yd = y.data() + k1;
      for (int j = 0; j < nscol; ++j) {  // the diagonal triangle
        const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow;
        const double yj = yd[j] / col[j];
        yd[j] = yj;
        for (int i = j + 1; i < nscol; ++i) yd[i] -= col[i] * yj;
      }
      if (m == 0) continue;
      double* w = work.data();  // the rows below, gathered once
      std::fill(w, w + m, 0.0);
      for (int j = 0; j < nscol; ++j) {
        const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow + nscol;
        const double yj = yd[j];
        for (int i = 0; i < m; ++i) w[i] += col[i] * yj;
      }
      for (int i = 0; i < m; ++i) y[static_cast<std::size_t>(rows[nscol + i])] -= w[i];
      continue;
    }
    double* yd = y.data() + k1;
    const int kk = static_cast<int>(k);
    dtrsm_("L", "L", "N", "N", &nscol, &kk, &one, block, &nsrow, yd, &ldy);
    if (m == 0) continue;
    dgemm_("N", "N", &m, &kk, &nscol, &one, block + nscol, &nsrow, yd, &ldy, &zero, work.data(),
           &m);
    for (std::ptrdiff_t c = 0; c < k; ++c) {
      double* yc = y.data() + c * n;
      const double* wc = work.data() + c * m;
      for (int i = 0; i < m; ++i) yc[rows[nscol + i]] -= wc[i];
    }
  }

  // Backward: L' z = y, in place.
  for (std::ptrdiff_t sn = nsuper - 1; sn >= 0; --sn) {
    const int k1 = super[sn], k2 = super[sn + 1];
    const int nscol = k2 - k1, nsrow = pi[sn + 1] - pi[sn], m = nsrow - nscol;
    const double* block = lx + px[sn];
    const int* rows = ls + pi[sn];
    if (k == 1 && nscol * nsrow >= kBlasBlock) {
      double* yd = y.data() + k1;
      const int inc = 1;
      if (m > 0) {
        for (int i = 0; i < m; ++i) work[i] = y[static_cast<std::size_t>(rows[nscol + i])];
        dgemv_("T", &m, &nscol, &minus_one, block + nscol, &nsrow, work.data(), &inc, &one, yd,
               &inc);
      }
      dtrsv_("L", "T", "N", &nscol, block, &nsrow, yd, &inc);
      continue;
    }
    if (k == 1) {
      double* yd = y.data() + k1;
      if (m > 0) {
        double* w = work.data();
        for (int i = 0; i < m; ++i) w[i] = y[static_cast<std::size_t>(rows[nscol + i])];
        for (int j = 0; j < nscol; ++j) {
          const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow + nscol;
          double sum = 0;
          for (int i = 0; i < m; ++i) sum += col[i] * w[i];
          yd[j] -= sum;
        }
      }
      for (int j = nscol - 1; j >= 0; --j) {  // the diagonal triangle, transposed
        const double* col = block + static_cast<std::ptrdiff_t>(j) * nsrow;
        double sum = yd[j];
        for (int i = j + 1; i < nscol; ++i) sum -= col[i] * yd[i];
        yd[j] = sum / col[j];
      }
      continue;
    }
    double* yd = y.data() + k1;
    const int kk = static_cast<int>(k);
    if (m > 0) {
      for (std::ptrdiff_t c = 0; c < k; ++c) {
        const double* yc = y.data() + c * n;
        double* wc = work.data() + c * m;
        for (int i = 0; i < m; ++i) wc[i] = yc[rows[nscol + i]];
      }
      dgemm_("T", "N", &nscol, &kk, &m, &minus_one, block + nscol, &nsrow, work.data(), &m, &one,
             yd, &ldy);
    }
    dtrsm_("L", "L", "T", "N", &nscol, &kk, &one, block, &nsrow, yd, &ldy);
  }

  unpermute(y.data(), x, perm, n_, ncols);  // x = P' z
}

}  // namespace heatgeo::core::detail
