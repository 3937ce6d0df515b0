#include "cholmod_solver.h"

#include <cholmod.h>
#include <dlfcn.h>
#include <immintrin.h>
#include <metis.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <mutex>
#include <numeric>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "heatgeo/error.h"
#include "work_pool.h"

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

// CHOLMOD's OpenMP regions, run by the caller alone. They must run on one
// thread anyway (see useSingleThreadedLibraries), but libgomp still builds
// and frees a team for each region it runs that way (an aligned malloc that
// consolidates the heap, and the team's set-up), and the supernodal
// factorization opens several regions per supernode: measured (one
// factorization at a time, minimum of 8), 41-55 -> 27 ms at 44k vertices
// and 25 -> 18 ms at 26k with this definition, which the dynamic linker
// binds CHOLMOD's calls to ahead of libgomp's. Results are bit for bit the
// same: CHOLMOD's regions are `parallel for` loops with the static schedule
// (it imports GOMP_parallel, omp_get_num_threads and omp_get_thread_num
// only), which a caller outside any team runs whole as thread 0 of 1. No
// other code in the process uses OpenMP; one that did would run serially.
extern "C" void GOMP_parallel(void (*fn)(void*), void* data, unsigned /*num_threads*/,
                              unsigned /*flags*/) {
  fn(data);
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
// The same for several right-hand sides (dtrsm and dgemm amortize a call
// over the columns, so they pay from smaller supernodes on; below it our
// loops run over each row's k contiguous values).
constexpr int kBlasBlockBatch = 256;

// A solve goes parallel (two threads) from this many factor entries (8 bytes
// each), and only when the longer thread's share plus the serial top of the
// tree is at most this fraction of the whole. Below it, starting a thread
// costs more than it saves.
constexpr double kParallelSolveEntries = 5.0e5;
constexpr double kParallelSolveMaxSpan = 0.75;

// Supernodes of at most this many columns are stored for the solve as
// B = [L_d^-1; L_o L_d^-1] in place of [L_d; L_o] (L_d the dense triangle of
// the supernode's columns, L_o the rows below, L_d^-1 lower triangular with
// zeros above its diagonal). A forward step y_d = L_d^-1 b_d, b_o -= L_o y_d
// is then t = B b_d, and a backward step z_d = L_d^-T (y_d - L_o' z_o) is
// z_d = B' [y_d; -z_o]: one matrix-vector product each, whose rows are all
// independent, where the triangle was a chain of dependent divisions and
// updates down its columns. Most of a surface mesh's factor lies in such
// supernodes (at 711k vertices, 71% of the entries in supernodes of 9-64
// columns). Measured on that factor, one thread, the two storages alternating
// in one process (minimum of 15 passes): forward 39.8-46.2 -> 39.5-42.6 ms,
// backward 49.9-57.3 -> 43.2-49.1 ms.
//
// Accuracy: for the heat system (an M-matrix: L_d^-1 >= 0, L_o <= 0) every
// product and sum in B and in both steps is of terms of one sign, as in
// plain substitution, so tiny far-field values keep their relative accuracy.
// Larger supernodes keep L: inverting costs c³/6 per supernode of c columns
// at prepare, and a large inverse's far entries (heat
// carried along a long separator) may underflow where substitution never
// forms them; the range check finds that out (fullRange). The bound was 64
// columns until compact factors (FactorOptions::compact), which store only
// inverted blocks compact. Raised to 1024, which inverts every supernode of
// elephant-s4 (its largest has 999 columns) and all but fandisk-s4's root
// (2274): at 711k vertices 545 -> 444 MB held, 68.0 -> 61.6 and 68.4 ->
// 62.2 ms a query (minima of 25, one process, alternating), prepare 0.2-0.4
// s slower (of 6); elephant-s4 and fandisk-s3 still pass the range check.
constexpr int kInverseMaxCols = 1024;
// Every supernode kept as L then has more entries than either BLAS
// threshold, so its solve steps are BLAS calls only.
static_assert((kInverseMaxCols + 1) * (kInverseMaxCols + 1) >= kBlasBlock &&
              kBlasBlock >= kBlasBlockBatch);

// The range check (CholeskyFactor::fullRange). Off the diagonal, an
// M-matrix's factor L is <= 0 and every entry is a sum of terms of one sign
// (A_ij minus products L_ik L_jk): no cancellation, so an entry nonzero in
// exact arithmetic can come out zero or subnormal only by underflow, and
// then the far heat that it carries is lost or imprecise. (An entry that
// comes out 0 by cancellation, possible only next to one of nearMMatrix's
// tiny positive entries, fails the check too: conservative.) Nothing underflows
// in practice: the smallest nonzero entry of the 711k-vertex elephant-s4's
// heat factor is 7e-193.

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

// Whether `nonzeros` (each column's, from its diagonal down) are the
// counts of entries nonzero in exact arithmetic: CHOLMOD's symbolic column
// counts, or where A has entries that are exactly 0 (a Delaunay edge whose
// opposite angles sum to pi has cotan weight 0), those of A's pattern
// without them, from a symbolic analysis of its own (in the factor's own,
// final, column order). Relaxed supernodes' padding is never counted: it is
// an exact 0. Run last, so that a factor already out of range (a subnormal
// entry) never pays for that analysis (the 1.66M-vertex fandisk-s4's would
// have added 100 MB to its prepare's peak).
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

// x_j -= x_q l_q for q = 0..count-1 in order, x_q at x + q stride, m rows:
// four columns a pass, x_j read and written once for the four, the
// operations and their order those of one column at a time, so that results
// are bit for bit the same. The inversion's loops (invertSupernodes) spend
// most of their time here: 44k vertices, inverting a factor's supernodes
// 13.2-13.4 -> 10.8-11.0 ms (minima of 10; an AVX2 form gained nothing
// more).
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

// Supernodes of more columns are inverted with BLAS (dtrsm), fewer with
// plain loops (below). At 1.66M vertices, where supernodes of up to 1024
// columns are inverted, loops throughout took 1.8 s on the Poisson factor
// and 5.3 s on the heat factor with the range check (its word loops, now
// skipped on dense blocks): fandisk-s4's prepare 25.0 s, 20.4 s with this.
constexpr int kInvertLoopsMaxCols = 64;

// Replaces the blocks of supernodes of at most kInverseMaxCols columns by B
// (see above), in place; flags them in `inverted`. Plain loops up to
// kInvertLoopsMaxCols columns: two BLAS calls (dtrsm) per supernode, most
// of which have a few columns, were dearer there. Prepare, medians of 5-9
// alternating with the dtrsm version: 26k
// vertices 67-71 -> 63-68 ms, 44k 115-147 -> 107-121 ms, 178k 652-703 ->
// 567-635 ms. With `in_range` true on entry, it records each inverted
// column's nonzeros in `nonzeros`, and stays true only if every inverted
// block passes InverseCheck.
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

// A compact entry (FactorOptions::compact): the upper 32 bits of a double
// (sign, 11 exponent bits, 20 of the 52 fraction bits), rounded to nearest
// (ties away from zero) by adding half of the dropped part. Rounding keeps
// the sign and, but for a carry into the next power of two, the exponent: a
// normal double stays normal and nonzero, so the one-sign sums and the
// range check hold for compact factors as they do for double ones.
inline std::uint32_t narrow(double v) {
  return static_cast<std::uint32_t>((std::bit_cast<std::uint64_t>(v) + 0x80000000ULL) >> 32);
}
inline double widen(std::uint32_t compact) {
  return std::bit_cast<double>(std::uint64_t{compact} << 32);
}

// Where a supernodal factor's values are, in the factor's value array read
// as 32-bit words: supernode s from offset[s]. A double block (CHOLMOD's
// column-major nsrow × nscol, or its inverted form) starts at an even word.
// With `compact`, every inverted supernode is instead stored compact: its
// columns from the diagonal down, one word per entry (see compactValues).
struct Values {
  std::vector<std::size_t> offset;
  std::vector<char> inverted;  // per supernode: stored as [L_d^-1; L_o L_d^-1]
  bool compact = false;
  std::size_t max_inverted = 0;  // the most entries of an inverted block, nsrow × nscol
};

// Rewrites f's values in place as `values` describes them, and shrinks the
// array to its new size. In place, so that no second copy of a factor of
// hundreds of MB is ever held: supernodes are rewritten in order, and each
// lands at or before where it was read from (every block before it shrank or
// kept its size), each entry read before its bytes can be overwritten.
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

}  // namespace

// CHOLMOD's supernodal kernels call BLAS on each supernode. A threaded BLAS
// (Debian's OpenBLAS) spawns its own threads for each of those calls, which
// on top of our own parallelism (the numeric factorizations run side by side,
// and a server answers queries on many threads) oversubscribes the cores:
// measured here, single-query solves ran 2.5-3x slower with OpenBLAS threads
// than without. So BLAS runs single-threaded in this process; parallelism
// comes from our threads. The symbol is looked up at run time, since the BLAS
// behind libblas.so.3 is whichever the system's alternatives select.
//
// Debian's CHOLMOD is also built with OpenMP: its supernodal factorization
// opens a parallel region of num_threads(4) to assemble each large enough
// supernode, whose threads then spin-wait on the very cores the other
// factorization runs on. No OpenMP region is ours, so nesting depth 0 turns
// them all into plain loops (measured: two 11k-vertex factorizations side by
// side, 34 ms with the regions, 27 ms without). GOMP_parallel above now runs
// them without libgomp; this stays for a process where the dynamic linker
// binds them to libgomp after all (a library loaded with RTLD_DEEPBIND).
void useSingleThreadedLibraries() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (const char* name : {"openblas_set_num_threads", "goto_set_num_threads"}) {
      if (void* sym = dlsym(RTLD_DEFAULT, name)) {
        reinterpret_cast<void (*)(int)>(sym)(1);
        break;
      }
    }
    // That leaves OpenBLAS's thread pool, created when the library loaded,
    // spinning on sched_yield until its timeout (2^28 clock ticks, ~0.1 s
    // here) after the process starts: on two cores it took one from the
    // first prepares (an 11k-vertex prepare, median of the first 5 in a
    // process, 8 processes: 23-35 ms, 17-24 ms with this, 20-21 with
    // OPENBLAS_NUM_THREADS=1). Its
    // own shutdown joins the threads (its fork handler does the same); with
    // one thread set, no call starts them again.
    if (void* sym = dlsym(RTLD_DEFAULT, "blas_thread_shutdown_")) {
      reinterpret_cast<int (*)()>(sym)();
    }
    if (void* sym = dlsym(RTLD_DEFAULT, "omp_set_max_active_levels")) {
      reinterpret_cast<void (*)(int)>(sym)(0);
    }
  });
}

// How a supernodal solve is split over two threads. The supernodes are in
// postorder (CHOLMOD postorders the tree), so every subtree is a contiguous
// range of supernodes, and of columns. Each thread takes a set of disjoint
// subtrees; `top` holds the rest, all of them ancestors of those subtrees.
// Forward, the two threads solve their subtrees at once (the second in a
// buffer of its own, since both update rows of common ancestors, summed
// afterwards), then `top` runs in order. Backward, `top` runs first, then
// each thread solves its subtrees, reading only rows of ancestors (final by
// then) and writing only its own columns.
struct SolveSchedule {
  std::array<std::vector<std::pair<int, int>>, 2> ranges;  // [first, last] supernodes, ascending
  std::vector<int> top;                                    // ascending
};

namespace {
std::optional<SolveSchedule> buildSchedule(const cholmod_factor* f, const std::vector<int>& parent);

// Each supernode's parent in the elimination tree (-1 at a root): the
// supernode holding the first row below its own columns.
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

// The matrix that CHOLMOD's numeric factorizations read, P A P' (P the
// factor's final order), laid out once per symbolic analysis: the upper
// triangle for the simplicial factorization (cholmod_rowfac), the lower for
// the supernodal one (cholmod_super_numeric), each column's rows ascending.
// cholmod_factorize forms that matrix by transposing A with P once
// (simplicial) or twice (supernodal) per factorization; all of a prepare's
// systems share one pattern, so here each is one pass that checks every
// entry's place and copies its value. Supernodal factors come out bit for
// bit as cholmod_factorize's (distances compared on fandisk-s1, elephant-s2
// and the 4000 x 4 strip); simplicial ones within round-off, rowfac's sums
// following the order of a column's entries, which its transpose left
// unsorted (elephant-s1: distances within 2e-14). Measured, medians of 31
// prepares (9 at 44k, 5 at 178k), alternating with cholmod_factorize:
// 11k vertices, each factorization 7.8 -> 7.3 ms, but the layout adds 0.5
// ms to the analysis (even); 44k 114-117 -> 113-116 ms a prepare, 178k
// 593-615 -> 581-586 ms. The layout's arrays live as long as the analysis,
// within prepare.
struct PermutedPattern {
  std::vector<int> p, i;   // the permuted triangle, compressed columns
  std::vector<int> dest;   // entry k of A's lower triangle is entry dest[k] there
  std::vector<int> iperm;  // row r of A is row iperm[r] of P A P'
  bool upper = false;
};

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

// The values of `lower` in the permuted triangle, into x; false (x partly
// written) unless `lower` has exactly the analyzed pattern: every entry
// lands in its own column at its own row.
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

}  // namespace

struct CholeskySymbolic::State {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
  PermutedPattern permuted;
};

struct CholeskyFactor::State {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
  std::optional<SolveSchedule> schedule;  // two-thread supernodal solves, if worth it
  std::vector<int> iperm;                 // supernodal: row j of A is row iperm[j] of L
  Values values;             // supernodal: where the values are and how they are stored
  std::size_t max_rows = 1;  // supernodal: the most rows of any supernode
  std::vector<int> parent;   // supernodal: each supernode's parent in the elimination tree, or -1
};

CholeskySymbolic::CholeskySymbolic(const SparseMatrix& lower, const CholeskyConfig& config,
                                   const std::vector<int>* ordering)
    : config_(config), state_(std::make_unique<State>()) {
  useSingleThreadedLibraries();
  cholmod_common& c = state_->common;
  cholmod_start(&c);
  configure(c, config);
  cholmod_sparse a = viewLower(lower);
  // Always our ordering (see fillReducingOrdering): CHOLMOD's own METIS call
  // would bypass the lock that keeps METIS deterministic.
  std::vector<int> computed;
  if (ordering == nullptr) {
    try {
      computed = fillReducingOrdering(lower, config);
    } catch (...) {
      cholmod_finish(&c);
      throw;
    }
    ordering = &computed;
  }
  if (ordering->size() != a.nrow) {
    cholmod_finish(&c);
    throw Error(ErrorCode::kSolverFailure, "ordering does not match the matrix size");
  }
  c.method[0].ordering = CHOLMOD_GIVEN;
  state_->factor = cholmod_analyze_p(&a, const_cast<int*>(ordering->data()), nullptr, 0, &c);
  if (state_->factor == nullptr || c.status < CHOLMOD_OK) {
    const std::string why = statusText(c.status);
    if (state_->factor) cholmod_free_factor(&state_->factor, &c);
    cholmod_finish(&c);
    throw Error(ErrorCode::kSolverFailure, "symbolic analysis failed: " + why);
  }
  state_->permuted = permutedPattern(lower, state_->factor);
}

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
// entry, is deterministic. Ordering the two halves of the first separator
// on two threads had taken 711k vertices from 3.8 s to 2.5 s; it is not done.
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

CholeskySymbolic::~CholeskySymbolic() {
  cholmod_free_factor(&state_->factor, &state_->common);
  cholmod_finish(&state_->common);
}

CholeskyFactor::CholeskyFactor(const CholeskySymbolic& symbolic, const SparseMatrix& lower,
                               FactorOptions options)
    : n_(static_cast<std::size_t>(lower.rows())), state_(std::make_unique<State>()) {
  cholmod_common& c = state_->common;
  cholmod_start(&c);
  configure(c, symbolic.config());
  // Each numeric factor starts from its own copy of the shared symbolic one,
  // so two factorizations can run at once.
  state_->factor = cholmod_copy_factor(symbolic.state().factor, &c);
  bool ok = state_->factor != nullptr;
  std::vector<double> permuted_values;
  if (ok && fillPermuted(symbolic.state().permuted, lower, permuted_values)) {
    // What cholmod_factorize does after its transposes (final_asis: no
    // conversion after), on the matrix laid out already.
    const PermutedPattern& pp = symbolic.state().permuted;
    cholmod_sparse s{};
    s.nrow = s.ncol = n_;
    s.nzmax = permuted_values.size();
    s.p = const_cast<int*>(pp.p.data());
    s.i = const_cast<int*>(pp.i.data());
    s.x = permuted_values.data();
    s.stype = pp.upper ? 1 : -1;
    s.itype = CHOLMOD_INT;
    s.xtype = CHOLMOD_REAL;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = 1;
    s.packed = 1;
    double beta[2] = {0, 0};
    cholmod_factor* f = state_->factor;
    if (f->is_super) {
      ok = cholmod_super_numeric(&s, nullptr, beta, f, &c) != 0;
    } else {
      const std::size_t grow2 = c.grow2;
      f->is_ll = c.final_ll ? 1 : 0;
      if (f->xtype == CHOLMOD_PATTERN && c.final_pack) c.grow2 = 0;  // allocate L exactly
      ok = cholmod_rowfac(&s, nullptr, beta, 0, n_, f, &c) != 0;
      c.grow2 = grow2;
    }
    ok = ok && c.status == CHOLMOD_OK;
  } else if (ok) {
    cholmod_sparse a = viewLower(lower);
    ok = cholmod_factorize(&a, state_->factor, &c) && c.status == CHOLMOD_OK;
  }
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
  // The range check (see fullRange), in three parts: subnormals in L's
  // large supernodes (or all of a simplicial L) and each column's count of
  // nonzeros here, the small ones' as they are inverted, then the counts.
  std::vector<int> nonzeros;
  if (options.check_range && nearMMatrix(lower)) {
    nonzeros.assign(n_, 0);
    full_range_ = scanColumns(state_->factor, nonzeros);
  }
  cholmod_factor* f = state_->factor;
  if (f->is_super) {
    const int* perm = static_cast<const int*>(f->Perm);
    state_->iperm.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      state_->iperm[perm ? static_cast<std::size_t>(perm[i]) : i] = static_cast<int>(i);
    }
    Values& values = state_->values;
    invertSupernodes(f, values.inverted, full_range_, nonzeros);
    const int* super = static_cast<const int*>(f->super);
    const int* pi = static_cast<const int*>(f->pi);
    const int* px = static_cast<const int*>(f->px);
    values.offset.resize(f->nsuper);
    for (std::size_t sn = 0; sn < f->nsuper; ++sn) {
      const auto nsrow = static_cast<std::size_t>(pi[sn + 1] - pi[sn]);
      state_->max_rows = std::max(state_->max_rows, nsrow);
      if (values.inverted[sn]) {
        values.max_inverted = std::max(values.max_inverted,
                                       nsrow * static_cast<std::size_t>(super[sn + 1] - super[sn]));
      }
      values.offset[sn] = 2 * static_cast<std::size_t>(px[sn]);
    }
    if (options.compact) compactValues(f, values, c);
    state_->parent = supernodeParents(f);
  }
  bytes_ = factorBytes(f) + state_->iperm.size() * sizeof(int) +
           state_->parent.size() * sizeof(int) + state_->values.offset.size() * sizeof(std::size_t);
  if (full_range_) full_range_ = countsExact(lower, f, nonzeros);
  if (state_->factor->is_super && symbolic.config().solve_threads > 1 &&
      std::thread::hardware_concurrency() >= 2) {
    state_->schedule = buildSchedule(state_->factor, state_->parent);
  }
}

CholeskyFactor::~CholeskyFactor() {
  cholmod_free_factor(&state_->factor, &state_->common);
  cholmod_finish(&state_->common);
}

unsigned CholeskyFactor::solveThreads() const {
  return state_->schedule.has_value() ? 2 : 1;
}

void CholeskyFactor::solve(const double* b, double* x, std::size_t ncols,
                           unsigned threads) const {
  if (ncols == 0) return;
  if (state_->factor->is_super) {
    // Always ours: the values of small supernodes are stored inverted (see
    // invertSupernodes), which CHOLMOD's own solve does not know.
    solveSupernodal(b, x, ncols, nullptr, false, false, threads);
    return;
  }
  if (state_->factor->is_ll && ncols > 1) {
    solveSimplicialInterleaved(b, x, ncols);
    return;
  }
  if (state_->factor->is_ll) {
    const std::size_t nonzeros =
        static_cast<std::size_t>(std::count_if(b, b + n_ * ncols, [](double v) { return v != 0; }));
    if (nonzeros * 8 < n_ * ncols) {
      solveSimplicialSparse(b, x, ncols);
      return;
    }
  }
  cholmodSolve(CHOLMOD_A, state_->factor, b, x, n_, ncols);
}

void CholeskyFactor::solve(const double* b, double* x, std::size_t ncols,
                           const std::vector<char>& wanted, unsigned threads) const {
  if (ncols == 0) return;
  if (state_->factor->is_super) {
    solveSupernodal(b, x, ncols, &wanted, false, false, threads);
    return;
  }
  solve(b, x, ncols, threads);
  for (std::size_t c = 0; c < ncols; ++c) {
    for (std::size_t i = 0; i < n_; ++i) {
      if (!wanted[i]) x[c * n_ + i] = 0;
    }
  }
}

const int* CholeskyFactor::supernodalOrder() const {
  if (!state_->factor->is_super) return nullptr;
  return static_cast<const int*>(state_->factor->Perm);
}

void CholeskyFactor::solveInFactorOrder(const double* b, double* x, std::size_t ncols,
                                        const std::vector<char>* wanted, unsigned threads) const {
  if (!state_->factor->is_super) {
    throw Error(ErrorCode::kSolverFailure, "a solve in factor order needs a supernodal factor");
  }
  if (ncols > 0) solveSupernodal(b, x, ncols, wanted, true, false, threads);
}

void CholeskyFactor::solveInterleavedInFactorOrder(double* y, std::size_t ncols,
                                                   const std::vector<char>* wanted,
                                                   unsigned threads) const {
  if (!state_->factor->is_super) {
    throw Error(ErrorCode::kSolverFailure, "a solve in factor order needs a supernodal factor");
  }
  if (ncols > 0) solveSupernodal(y, y, ncols, wanted, true, true, threads);
}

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

// Several right-hand sides on a simplicial LL' factor, eight at a time with
// their rows interleaved (a row's eight values one cache line, on a line):
// each entry of L is read once for the eight, and each update is one short
// vector operation, where CHOLMOD's solve (cholmod_solve) takes four columns
// a pass, and allocates its result and workspace on every call. The
// forward solve skips rows still zero in all eight, as solveSimplicialSparse
// does; columns past the last right-hand side are zero. Single right-hand
// sides stay with solveSimplicialSparse and CHOLMOD (batches match them to
// rounding). Batches of 16, per set, alternating in one process (medians of
// 60): 11k vertices 1.30 -> 1.02 ms (fastest 0.82 -> 0.44), 2.8k 0.27 ->
// 0.20 ms. x may be b: each group of eight columns is read in full before
// it is written.
void CholeskyFactor::solveSimplicialInterleaved(const double* b, double* x,
                                                std::size_t ncols) const {
  const auto n = static_cast<std::ptrdiff_t>(n_);
  const SimplicialView ll(state_->factor);
  constexpr std::size_t kw = 8;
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

// Our own solve on CHOLMOD's supernodal LL' factor, for three reasons.
// (1) The forward solve skips every supernode whose part of the right-hand
//     side is still zero when it is reached: a heat query's right-hand side
//     has a few nonzeros, so only the supernodes on their elimination-tree
//     paths to the root are touched, and the forward half of the heat solve
//     (a full pass over a factor of hundreds of MB on large meshes) all but
//     disappears. (2) No workspace is allocated per supernode and single
//     right-hand sides use plain loops rather than BLAS-2 calls, whose
//     per-call overhead dominates on the many small supernodes of a surface
//     mesh. Several right-hand sides use BLAS-3 (dtrsm, dgemm) per supernode.
//     (3) Disjoint subtrees of the elimination tree are independent, so the
//     solve runs on two threads (see buildSchedule): a triangular solve reads
//     each factor entry once, and one core alone does not saturate memory.
// Layout (CHOLMOD's supernodal factor): supernode s holds columns
// [super[s], super[s+1]) as a dense column-major block of nsrow rows (the
// first nscol of which are those columns), nsrow = pi[s+1] - pi[s], row
// indices at s[pi[s]]; its values where Values::offset says (CHOLMOD's
// x[px[s]] unless compactValues moved them).
namespace {

inline double value(double v) {
  return v;
}
inline double value(std::uint32_t compact) {
  return widen(compact);
}

// The sum of a[i] b[i] over [from, to), in four partial sums: one running
// sum is a chain of dependent adds (no vectorizing without reassociation), a
// few cycles per entry.
template <class Entry>
inline double dot(const Entry* a, const double* b, int from, int to) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  int i = from;
  for (; i + 4 <= to; i += 4) {
    s0 += value(a[i]) * b[i];
    s1 += value(a[i + 1]) * b[i + 1];
    s2 += value(a[i + 2]) * b[i + 2];
    s3 += value(a[i + 3]) * b[i + 3];
  }
  for (; i < to; ++i) s0 += value(a[i]) * b[i];
  return (s0 + s1) + (s2 + s3);
}

// The compact kernels of one right-hand side, compactDot and compactAxpy,
// take AVX2 where the CPU has it (the library is built for x86-64's SSE2
// baseline): four entries widened per instruction pair instead of two, and
// no FMA, with dot's four partial sums in its four lanes, so that both give
// the same results bit for bit. 711k vertices, minima of 31 queries in one
// process, alternating: 71.1 -> 67.6 and 68.0 -> 64.5 ms a query.
// HEATGEO_NO_AVX2 in the environment keeps the baseline (a CTest entry runs
// the Cholesky tests so).
// Four compact entries widened (widen, four at once).
__attribute__((target("avx2"))) inline __m256d widen4(const std::uint32_t* p) {
  const __m128i w = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  return _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_cvtepu32_epi64(w), 32));
}
__attribute__((target("avx2"))) double compactDotAvx2(const std::uint32_t* a, const double* b,
                                                      int size) {
  __m256d sum = _mm256_setzero_pd();
  int i = 0;
  for (; i + 4 <= size; i += 4) {
    sum = _mm256_add_pd(sum, _mm256_mul_pd(widen4(a + i), _mm256_loadu_pd(b + i)));
  }
  alignas(32) double s[4];
  _mm256_store_pd(s, sum);
  for (; i < size; ++i) s[0] += widen(a[i]) * b[i];
  return (s[0] + s[1]) + (s[2] + s[3]);
}
__attribute__((target("avx2"))) void compactAxpyAvx2(double* w, const std::uint32_t* c, double y,
                                                     int size) {
  const __m256d yv = _mm256_set1_pd(y);
  int i = 0;
  for (; i + 4 <= size; i += 4) {
    _mm256_storeu_pd(w + i,
                     _mm256_add_pd(_mm256_loadu_pd(w + i), _mm256_mul_pd(widen4(c + i), yv)));
  }
  for (; i < size; ++i) w[i] += widen(c[i]) * y;
}
const bool kAvx2 = std::getenv("HEATGEO_NO_AVX2") == nullptr && __builtin_cpu_supports("avx2");
inline double compactDot(const std::uint32_t* a, const double* b, int size) {
  return kAvx2 ? compactDotAvx2(a, b, size) : dot(a, b, 0, size);
}
inline void compactAxpy(double* w, const std::uint32_t* c, double y, int size) {
  if (kAvx2) {
    compactAxpyAvx2(w, c, y, size);
    return;
  }
  for (int i = 0; i < size; ++i) w[i] += widen(c[i]) * y;
}

// Eight right-hand sides on a compact inverted block, with AVX2 and FMA
// where the CPU has them: the blocks read as they are stored, four columns
// at a time, each row's eight values two registers. Batches are solved
// eight sets at a time (kBatchChunk in heat_solver.cpp). Without these, a
// compact block is decoded into doubles for one dgemm (or loops over
// doubles), which wrote and read each entry again as a double, and with
// both solve threads calling OpenBLAS, each call took its buffer lock.
// Batches of 16 per set, against the decoding path (HEATGEO_NO_AVX2):
// 178k vertices heat 2.04-2.18 -> 1.70-1.85 ms, Poisson 2.63-2.90 ->
// 2.19-2.27 ms (means of 20); 711k heat 8.8-9.4 -> 6.7 ms, Poisson
// 11.6-12.6 -> 8.9-9.1 ms (medians of 4). Results differ from the decoding
// path's at round-off (FMA, and the order of the sums).
// work: nsrow rows of 8 doubles. Column j of the block holds rows j..nsrow-1.
// A compact entry widened into all four lanes: the 32 bits broadcast to
// every half of every lane straight from memory (a load, no shuffle), then
// each lane shifted up by 32. (Widening in a general register and moving it
// over took two shuffle-port operations per entry, the kernels' bottleneck.)
__attribute__((target("avx2,fma"))) inline __m256d broadcastWide(const std::uint32_t* p) {
  return _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_set1_epi32(static_cast<int>(*p)), 32));
}

// t = B b_d into work (nsrow × 8), B's columns from their diagonals down.
__attribute__((target("avx2,fma"))) void compactTimes8(const std::uint32_t* c, int nscol, int nsrow,
                                                       const double* yd, double* work) {
  const __m256d zero = _mm256_setzero_pd();
  for (int i = 0; i < nsrow; ++i) {
    _mm256_storeu_pd(work + 8 * i, zero);
    _mm256_storeu_pd(work + 8 * i + 4, zero);
  }
  int j = 0;
  for (; j + 4 <= nscol; j += 4) {
    const std::uint32_t* c0 = c;
    const std::uint32_t* c1 = c0 + (nsrow - j);
    const std::uint32_t* c2 = c1 + (nsrow - j - 1);
    const std::uint32_t* c3 = c2 + (nsrow - j - 2);
    c = c3 + (nsrow - j - 3);
    const double* y = yd + 8 * j;
    const __m256d a0 = _mm256_loadu_pd(y), b0 = _mm256_loadu_pd(y + 4);
    const __m256d a1 = _mm256_loadu_pd(y + 8), b1 = _mm256_loadu_pd(y + 12);
    const __m256d a2 = _mm256_loadu_pd(y + 16), b2 = _mm256_loadu_pd(y + 20);
    const __m256d a3 = _mm256_loadu_pd(y + 24), b3 = _mm256_loadu_pd(y + 28);
    // Rows j..j+2: the top of the four columns' triangle.
    for (int i = j; i < j + 3; ++i) {
      double* w = work + 8 * i;
      __m256d lo = _mm256_loadu_pd(w), hi = _mm256_loadu_pd(w + 4);
      const __m256d l0 = broadcastWide(&c0[i - j]);
      lo = _mm256_fmadd_pd(l0, a0, lo);
      hi = _mm256_fmadd_pd(l0, b0, hi);
      if (i >= j + 1) {
        const __m256d l1 = broadcastWide(&c1[i - j - 1]);
        lo = _mm256_fmadd_pd(l1, a1, lo);
        hi = _mm256_fmadd_pd(l1, b1, hi);
      }
      if (i >= j + 2) {
        const __m256d l2 = broadcastWide(&c2[i - j - 2]);
        lo = _mm256_fmadd_pd(l2, a2, lo);
        hi = _mm256_fmadd_pd(l2, b2, hi);
      }
      _mm256_storeu_pd(w, lo);
      _mm256_storeu_pd(w + 4, hi);
    }
    for (int i = j + 3; i < nsrow; ++i) {
      double* w = work + 8 * i;
      __m256d lo = _mm256_loadu_pd(w), hi = _mm256_loadu_pd(w + 4);
      const __m256d l0 = broadcastWide(&c0[i - j]), l1 = broadcastWide(&c1[i - j - 1]);
      const __m256d l2 = broadcastWide(&c2[i - j - 2]), l3 = broadcastWide(&c3[i - j - 3]);
      lo = _mm256_fmadd_pd(l0, a0, lo);
      hi = _mm256_fmadd_pd(l0, b0, hi);
      lo = _mm256_fmadd_pd(l1, a1, lo);
      hi = _mm256_fmadd_pd(l1, b1, hi);
      lo = _mm256_fmadd_pd(l2, a2, lo);
      hi = _mm256_fmadd_pd(l2, b2, hi);
      lo = _mm256_fmadd_pd(l3, a3, lo);
      hi = _mm256_fmadd_pd(l3, b3, hi);
      _mm256_storeu_pd(w, lo);
      _mm256_storeu_pd(w + 4, hi);
    }
  }
  for (; j < nscol; ++j) {
    const __m256d a = _mm256_loadu_pd(yd + 8 * j), b = _mm256_loadu_pd(yd + 8 * j + 4);
    for (int i = j; i < nsrow; ++i) {
      double* w = work + 8 * i;
      const __m256d l = broadcastWide(&c[i - j]);
      _mm256_storeu_pd(w, _mm256_fmadd_pd(l, a, _mm256_loadu_pd(w)));
      _mm256_storeu_pd(w + 4, _mm256_fmadd_pd(l, b, _mm256_loadu_pd(w + 4)));
    }
    c += nsrow - j;
  }
}

// z_d = B' w, w nsrow × 8 (work), into yd (nscol × 8).
__attribute__((target("avx2,fma"))) void compactTransposeTimes8(const std::uint32_t* c, int nscol,
                                                                int nsrow, const double* work,
                                                                double* yd) {
  int j = 0;
  for (; j + 4 <= nscol; j += 4) {
    const std::uint32_t* c0 = c;
    const std::uint32_t* c1 = c0 + (nsrow - j);
    const std::uint32_t* c2 = c1 + (nsrow - j - 1);
    const std::uint32_t* c3 = c2 + (nsrow - j - 2);
    c = c3 + (nsrow - j - 3);
    __m256d a0 = _mm256_setzero_pd(), b0 = a0, a1 = a0, b1 = a0, a2 = a0, b2 = a0, a3 = a0, b3 = a0;
    for (int i = j; i < j + 3; ++i) {
      const __m256d lo = _mm256_loadu_pd(work + 8 * i), hi = _mm256_loadu_pd(work + 8 * i + 4);
      const __m256d l0 = broadcastWide(&c0[i - j]);
      a0 = _mm256_fmadd_pd(l0, lo, a0);
      b0 = _mm256_fmadd_pd(l0, hi, b0);
      if (i >= j + 1) {
        const __m256d l1 = broadcastWide(&c1[i - j - 1]);
        a1 = _mm256_fmadd_pd(l1, lo, a1);
        b1 = _mm256_fmadd_pd(l1, hi, b1);
      }
      if (i >= j + 2) {
        const __m256d l2 = broadcastWide(&c2[i - j - 2]);
        a2 = _mm256_fmadd_pd(l2, lo, a2);
        b2 = _mm256_fmadd_pd(l2, hi, b2);
      }
    }
    for (int i = j + 3; i < nsrow; ++i) {
      const __m256d lo = _mm256_loadu_pd(work + 8 * i), hi = _mm256_loadu_pd(work + 8 * i + 4);
      const __m256d l0 = broadcastWide(&c0[i - j]), l1 = broadcastWide(&c1[i - j - 1]);
      const __m256d l2 = broadcastWide(&c2[i - j - 2]), l3 = broadcastWide(&c3[i - j - 3]);
      a0 = _mm256_fmadd_pd(l0, lo, a0);
      b0 = _mm256_fmadd_pd(l0, hi, b0);
      a1 = _mm256_fmadd_pd(l1, lo, a1);
      b1 = _mm256_fmadd_pd(l1, hi, b1);
      a2 = _mm256_fmadd_pd(l2, lo, a2);
      b2 = _mm256_fmadd_pd(l2, hi, b2);
      a3 = _mm256_fmadd_pd(l3, lo, a3);
      b3 = _mm256_fmadd_pd(l3, hi, b3);
    }
    double* z = yd + 8 * j;
    _mm256_storeu_pd(z, a0);
    _mm256_storeu_pd(z + 4, b0);
    _mm256_storeu_pd(z + 8, a1);
    _mm256_storeu_pd(z + 12, b1);
    _mm256_storeu_pd(z + 16, a2);
    _mm256_storeu_pd(z + 20, b2);
    _mm256_storeu_pd(z + 24, a3);
    _mm256_storeu_pd(z + 28, b3);
  }
  for (; j < nscol; ++j) {
    // Two sums for every other row: one chain of FMAs waited on each
    // row's latency.
    __m256d a = _mm256_setzero_pd(), b = a, a2 = a, b2 = a;
    int i = j;
    for (; i + 1 < nsrow; i += 2) {
      const __m256d l = broadcastWide(&c[i - j]), l2 = broadcastWide(&c[i + 1 - j]);
      a = _mm256_fmadd_pd(l, _mm256_loadu_pd(work + 8 * i), a);
      b = _mm256_fmadd_pd(l, _mm256_loadu_pd(work + 8 * i + 4), b);
      a2 = _mm256_fmadd_pd(l2, _mm256_loadu_pd(work + 8 * i + 8), a2);
      b2 = _mm256_fmadd_pd(l2, _mm256_loadu_pd(work + 8 * i + 12), b2);
    }
    if (i < nsrow) {
      const __m256d l = broadcastWide(&c[i - j]);
      a = _mm256_fmadd_pd(l, _mm256_loadu_pd(work + 8 * i), a);
      b = _mm256_fmadd_pd(l, _mm256_loadu_pd(work + 8 * i + 4), b);
    }
    _mm256_storeu_pd(yd + 8 * j, _mm256_add_pd(a, a2));
    _mm256_storeu_pd(yd + 8 * j + 4, _mm256_add_pd(b, b2));
    c += nsrow - j;
  }
}
const bool kAvx2Fma = kAvx2 && __builtin_cpu_supports("fma");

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
  // so BLAS pays for it whatever k (see the static_assert below).
  // With `top`, the updates of rows from `bound` on go there rather than
  // into y (the second thread of a two-thread solve: see solveSupernodal).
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
    // The backward pass visits the supernodes in descending order, each
    // block's entries in ascending order: every block starts with a jump
    // back that the hardware's stream prefetchers do not follow (most blocks
    // are 1-2 KB), so each began with a wait on memory. Prefetching the next
    // one's block while this one runs: at 711k vertices, minima of 25
    // queries, one process, alternating, 71.4 -> 65.1 and 72.5 -> 66.5 ms a
    // query. (The forward pass walks up, which the prefetchers follow:
    // prefetching there gained nothing, nor did prefetching the next block's
    // row indices.)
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
      if (nscol * nsrow >= kBlasBlock) {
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
    if (nscol * nsrow >= kBlasBlockBatch) {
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
      if (nscol * nsrow >= kBlasBlock) {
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
    if (nscol * nsrow >= kBlasBlockBatch) {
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

namespace {

// Subtrees of the elimination tree are split off from the top while that
// shortens the longer thread's share of the work (entries read); the best
// split found is kept. Returns an empty schedule when the factor is too
// small for a second thread to pay for itself, or the split is poor.
std::optional<SolveSchedule> buildSchedule(const cholmod_factor* f,
                                           const std::vector<int>& parent) {
  const auto nsuper = static_cast<int>(f->nsuper);
  const int* super = static_cast<const int*>(f->super);
  const int* pi = static_cast<const int*>(f->pi);
  const std::size_t size = parent.size();
  std::vector<int> first(size), count(size, 1);
  std::vector<double> work(size), subtree(size);
  std::vector<std::vector<int>> children(size);
  std::vector<int> roots;
  double total = 0;
  for (int sn = 0; sn < nsuper; ++sn) {
    const int nscol = super[sn + 1] - super[sn], nsrow = pi[sn + 1] - pi[sn];
    work[static_cast<std::size_t>(sn)] = static_cast<double>(nscol) * nsrow;
    total += work[static_cast<std::size_t>(sn)];
    first[static_cast<std::size_t>(sn)] = sn;
  }
  if (total < kParallelSolveEntries) return std::nullopt;
  for (int sn = 0; sn < nsuper; ++sn) {
    const auto s = static_cast<std::size_t>(sn);
    subtree[s] += work[s];
    const int p = parent[s];
    if (p < 0) {
      roots.push_back(sn);
      continue;
    }
    if (p <= sn) return std::nullopt;  // not postordered: no contiguous subtrees
    const auto ps = static_cast<std::size_t>(p);
    subtree[ps] += subtree[s];
    first[ps] = std::min(first[ps], first[s]);
    count[ps] += count[s];
    children[ps].push_back(sn);
  }
  for (int sn = 0; sn < nsuper; ++sn) {  // every subtree is [first, root]
    const auto s = static_cast<std::size_t>(sn);
    if (count[s] != sn - first[s] + 1) return std::nullopt;
  }

  std::vector<int> tasks = roots, top;
  double top_work = 0;
  double best = total;
  SolveSchedule best_schedule;
  for (int step = 0; step < 256 && !tasks.empty(); ++step) {
    // Longest-processing-time assignment of the current subtrees.
    std::sort(tasks.begin(), tasks.end(), [&](int a, int b) {
      return subtree[static_cast<std::size_t>(a)] > subtree[static_cast<std::size_t>(b)];
    });
    std::array<double, 2> load{0, 0};
    SolveSchedule schedule;
    for (int t : tasks) {
      const int side = load[0] <= load[1] ? 0 : 1;
      load[static_cast<std::size_t>(side)] += subtree[static_cast<std::size_t>(t)];
      schedule.ranges[static_cast<std::size_t>(side)].emplace_back(
          first[static_cast<std::size_t>(t)], t);
    }
    const double span = std::max(load[0], load[1]) + top_work;
    if (span < best) {
      best = span;
      schedule.top = top;
      best_schedule = std::move(schedule);
    }
    // Split the largest subtree: its root joins the top.
    const int t = tasks.front();
    tasks.erase(tasks.begin());
    top.push_back(t);
    top_work += work[static_cast<std::size_t>(t)];
    for (int c : children[static_cast<std::size_t>(t)]) tasks.push_back(c);
    if (top_work > 0.25 * total) break;
  }
  if (best > kParallelSolveMaxSpan * total) return std::nullopt;
  for (auto& r : best_schedule.ranges) std::sort(r.begin(), r.end());
  std::sort(best_schedule.top.begin(), best_schedule.top.end());
  return best_schedule;
}

}  // namespace

void CholeskyFactor::solveSupernodal(const double* b, double* x, std::size_t ncols,
                                     const std::vector<char>* wanted, bool factor_order,
                                     bool interleaved, unsigned threads) const {
  const cholmod_factor* f = state_->factor;
  // Two to seven right-hand sides on compact blocks are solved as eight,
  // the rest zero: the eight-column kernels (compactTimes8) then serve
  // them, where their own count would decode every compact block for dgemm
  // (a far-field continuation solves as many as the sets it continues, and
  // a batch's last chunk has what is left).
  const std::size_t padded =
      !interleaved && ncols > 1 && ncols < 8 && state_->values.compact && kAvx2Fma ? 8 : ncols;
  const SupernodalView view(f, state_->values, padded, state_->max_rows);
  const auto n = static_cast<std::ptrdiff_t>(n_);
  const auto k = static_cast<std::ptrdiff_t>(padded);  // y's row stride
  const auto k_real = static_cast<std::ptrdiff_t>(ncols);
  // In factor order B and X are already permuted: P is the identity.
  const int* perm = factor_order ? nullptr : static_cast<const int*>(f->Perm);
  const auto nsuper = static_cast<std::ptrdiff_t>(f->nsuper);
  const std::size_t work_size =
      state_->max_rows * padded +
      (padded > 1 && state_->values.compact ? state_->values.max_inverted : 0);

  const SolveSchedule* schedule =
      state_->schedule && threads >= 2 ? &*state_->schedule : nullptr;
  // The permutations are passes of random accesses over all n rows (at 711k
  // vertices about 3 ms each for one right-hand side, 15-20 ms for 8), and
  // in factor order several right-hand sides are still interleaved and
  // back: where the solve runs on two threads, so do these passes, each on
  // half of the rows.
  constexpr std::ptrdiff_t kRowBlock = 64;
  auto overRows = [&](const auto& pass) {  // pass(j0, j1) over [0, n)
    if (schedule == nullptr) {
      pass(std::ptrdiff_t{0}, n);
      return;
    }
    const std::ptrdiff_t mid = (n / 2) / kRowBlock * kRowBlock;
    std::thread second([&] { pass(mid, n); });
    pass(std::ptrdiff_t{0}, mid);
    second.join();
  };

  // y = P b, interleaved: the k values of row i at y[i k .. i k + k). Each
  // factor entry then meets k contiguous values (for one right-hand side
  // this is the plain layout).
  // With several right-hand sides, rows are taken in blocks: each column of
  // B and X is read or written in order within a block, and the block's rows
  // of y (one random access each, a cache line for k = 8) stay in cache
  // across the columns, rather than k random accesses per row.
  // Uninitialized: the permutation writes every entry. (A zeroed vector
  // costs a pass of its own, and at 711k vertices and k = 8 it is 45 MB,
  // fresh pages from the system on every solve.)
  // Without a permutation one right-hand side is solved in x itself.
  const bool in_place = interleaved || (k == 1 && perm == nullptr);
  std::optional<PooledMatrix> y_buffer;
  if (!in_place) y_buffer.emplace(n * k, 1);
  double* const y = in_place ? x : (*y_buffer)->data();
  const int* const iperm_of_a = state_->iperm.data();
  auto yRow = [iperm_of_a, perm](std::ptrdiff_t j) -> std::ptrdiff_t {  // y's row for B's row j
    return perm ? iperm_of_a[j] : j;
  };
  if (in_place) {
    if (b != x) std::copy(b, b + n * k, x);
  } else if (k == 1) {
    overRows([&](std::ptrdiff_t i0, std::ptrdiff_t i1) {
      for (std::ptrdiff_t i = i0; i < i1; ++i) y[i] = b[perm ? perm[i] : i];
    });
  } else {
    overRows([&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (std::ptrdiff_t j0 = r0; j0 < r1; j0 += kRowBlock) {
        const std::ptrdiff_t j1 = std::min(r1, j0 + kRowBlock);
        for (std::ptrdiff_t c = 0; c < k_real; ++c) {
          const double* bc = b + c * n;
          for (std::ptrdiff_t j = j0; j < j1; ++j) y[yRow(j) * k + c] = bc[j];
        }
        for (std::ptrdiff_t c = k_real; c < k; ++c) {
          for (std::ptrdiff_t j = j0; j < j1; ++j) y[yRow(j) * k + c] = 0.0;
        }
      }
    });
  }
  auto unpermuteInto = [&] {  // x = P' z
    if (in_place) {
      if (wanted == nullptr) return;
      for (std::ptrdiff_t j = 0; j < n; ++j) {
        if (!(*wanted)[static_cast<std::size_t>(j)]) std::fill(x + j * k, x + (j + 1) * k, 0.0);
      }
      return;
    }
    overRows([&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (std::ptrdiff_t j0 = r0; j0 < r1; j0 += kRowBlock) {
        const std::ptrdiff_t j1 = std::min(r1, j0 + kRowBlock);
        for (std::ptrdiff_t c = 0; c < k_real; ++c) {
          double* xc = x + c * n;
          for (std::ptrdiff_t j = j0; j < j1; ++j) {
            const bool keep = wanted == nullptr || (*wanted)[static_cast<std::size_t>(j)];
            xc[j] = keep ? y[yRow(j) * k + c] : 0.0;
          }
        }
      }
    });
  };
  // With `wanted`, the backward solve visits the supernodes holding a wanted
  // row and their ancestors (whose values those rows read); a supernode's
  // parent comes later (postorder), so one ascending pass marks them all.
  std::vector<char> needed;
  if (wanted != nullptr) {
    needed.assign(static_cast<std::size_t>(nsuper), 0);
    for (std::ptrdiff_t sn = 0; sn < nsuper; ++sn) {
      for (int j = view.super[sn]; j < view.super[sn + 1]; ++j) {
        if ((*wanted)[static_cast<std::size_t>(perm ? perm[j] : j)]) {
          needed[static_cast<std::size_t>(sn)] = 1;
          break;
        }
      }
    }
    for (std::ptrdiff_t sn = 0; sn < nsuper; ++sn) {
      const int parent = state_->parent[static_cast<std::size_t>(sn)];
      if (needed[static_cast<std::size_t>(sn)] && parent >= 0) {
        needed[static_cast<std::size_t>(parent)] = 1;
      }
    }
  }
  auto backwardOne = [&view, &needed](std::ptrdiff_t sn, double* yy, double* w) {
    if (needed.empty() || needed[static_cast<std::size_t>(sn)]) view.backward(sn, yy, w);
  };
  // Uninitialized, as work1 below: every kernel writes its part before
  // reading it. With compact blocks and several right-hand sides it holds
  // the largest inverted block decoded (8 MB at 711k vertices), and zeroing
  // it on every solve had cost a batch of 16 there 47.9 -> 45.6 ms a set
  // (medians of 16 chunks, alternating processes).
  const AlignedDoubles work_buffer(work_size);
  double* const work = work_buffer.data();
  if (schedule == nullptr) {
    for (std::ptrdiff_t sn = 0; sn < nsuper; ++sn) view.forward(sn, y, work);
    for (std::ptrdiff_t sn = nsuper - 1; sn >= 0; --sn) backwardOne(sn, y, work);
    unpermuteInto();
    return;
  }

  // Forward: both threads work in y on their own subtrees' rows, and the
  // second sends its updates of the top's rows (which both update) to a
  // buffer of its own, zeroed, then summed. (It had worked wholly in the
  // buffer, its rows copied in and back: at 1.66M vertices and 8 right-hand
  // sides 53 MB each way, on every solve.) A subtree's own rows end where
  // its supernodes' columns do: the rows of a supernode beyond them are its
  // ancestors', in the top.
  const int* super = view.super;
  // Not from the pool: only the top's rows are ever touched, and a pooled
  // matrix, touched in full by earlier uses, would hold all of its pages.
  const AlignedDoubles y1_buffer(static_cast<std::size_t>(n * k));
  double* const y1 = y1_buffer.data();
  const AlignedDoubles work1_buffer(work_size);
  double* const work1 = work1_buffer.data();
  auto rowsOf = [&](int lo, int hi) {
    return std::pair(static_cast<std::ptrdiff_t>(super[lo]) * k,
                     static_cast<std::ptrdiff_t>(super[hi + 1]) * k);
  };
  for (int sn : schedule->top) {
    const auto [from, end] = rowsOf(sn, sn);
    std::fill(y1 + from, y1 + end, 0.0);
  }
  auto forwardRanges = [&view, super, y](const std::vector<std::pair<int, int>>& ranges, double* w,
                                         double* top) {
    for (const auto& [lo, hi] : ranges) {
      for (int sn = lo; sn <= hi; ++sn) view.forward(sn, y, w, top, super[hi + 1]);
    }
  };
  {
    std::thread second(forwardRanges, std::cref(schedule->ranges[1]), work1, y1);
    forwardRanges(schedule->ranges[0], work, nullptr);
    second.join();
  }
  for (int sn : schedule->top) {
    const auto [from, end] = rowsOf(sn, sn);
    for (std::ptrdiff_t i = from; i < end; ++i) y[i] += y1[i];
  }
  for (int sn : schedule->top) view.forward(sn, y, work);

  // Backward: the top first, then both threads on the shared vector.
  for (auto it = schedule->top.rbegin(); it != schedule->top.rend(); ++it) {
    backwardOne(*it, y, work);
  }
  auto backwardRanges = [&backwardOne](const std::vector<std::pair<int, int>>& ranges, double* yy,
                                       double* w) {
    for (auto it = ranges.rbegin(); it != ranges.rend(); ++it) {
      for (int sn = it->second; sn >= it->first; --sn) backwardOne(sn, yy, w);
    }
  };
  {
    std::thread second(backwardRanges, std::cref(schedule->ranges[1]), y, work1);
    backwardRanges(schedule->ranges[0], y, work);
    second.join();
  }
  unpermuteInto();
}

}  // namespace heatgeo::core::detail
