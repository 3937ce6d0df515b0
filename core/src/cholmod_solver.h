// A small wrapper that keeps CHOLMOD out of the algorithm code (after
// geometry-central's PositiveDefiniteSolver), with two things it lacks:
// one symbolic analysis can serve several numeric factorizations of matrices
// with the same pattern, and solve() is const and thread-safe. The
// implementation lives in core/src/cholesky/ (one file per part: orderings,
// symbolic analysis, numeric factor and its layout, range check, solve
// kernels, solve schedule, simplicial solves). It never changes a
// process-wide setting; see heatgeo/process_init.h for those.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "heatgeo/operators.h"

namespace heatgeo::core::detail {

struct CholeskyConfig {
  bool supernodal = false;  // supernodal numeric factorization (dense BLAS-3 blocks)
  bool metis = false;
  // After a supernodal factorization, convert the factor to simplicial LL'
  // for the solves (a copy): supernodal factors fast, simplicial solves single
  // right-hand sides fast on small meshes.
  bool simplicial_solves = false;
  // The most threads a supernodal solve may run on; the factor's solve
  // schedule is built for it (cholesky/solve_schedule.h), when the factor is
  // large enough to pay for threads. 0 or 1: serial solves only.
  unsigned solve_threads = 1;
};

// The fill-reducing ordering and elimination structure of a sparsity pattern.
class CholeskySymbolic {
 public:
  // `lower` holds the lower triangle (diagonal included) in compressed
  // column form; only its pattern is used. With `ordering` (from
  // fillReducingOrdering, possibly of a similar pattern) only the symbolic
  // factorization runs; without it the configured ordering is computed too.
  CholeskySymbolic(const SparseMatrix& lower, const CholeskyConfig& config,
                   const std::vector<int>* ordering = nullptr);
  ~CholeskySymbolic();
  CholeskySymbolic(const CholeskySymbolic&) = delete;
  CholeskySymbolic& operator=(const CholeskySymbolic&) = delete;

  const CholeskyConfig& config() const { return config_; }
  struct State;
  State& state() const { return *state_; }

 private:
  CholeskyConfig config_;
  std::unique_ptr<State> state_;
};

// The fill-reducing permutation the configured ordering (AMD or METIS)
// chooses for the pattern of `lower`, as CholeskySymbolic would use it. The
// expensive part of an analysis: computed on its own, it can run while the
// matrix itself is still being assembled.
std::vector<int> fillReducingOrdering(const SparseMatrix& lower, const CholeskyConfig& config);

struct FactorOptions {
  // Find out whether fullRange() holds.
  bool check_range = false;
  // Supernodal factors only: the supernodes stored inverted (those of up
  // to tuning::kInverseMaxCols columns, see cholesky/factor_layout.h:
  // nearly all of a surface mesh's factor) keep their entries from the diagonal down in 32
  // bits each, a double's upper half rounded to nearest: the double's full
  // exponent range, 21 significant bits (relative error at most 2^-21 per
  // entry), and half the bytes that a solve reads. The factored matrix is
  // then perturbed by about 2^-21 relative: for solutions that need a few
  // digits only (docs/accuracy.md has what it costs the heat method).
  bool compact = false;
};

// A numeric Cholesky factorization A = P'LL'P of a symmetric positive
// definite matrix whose lower triangle has the symbolic's pattern (or a
// subset of it).
class CholeskyFactor {
 public:
  // Throws Error(kSolverFailure) if A is not positive definite or memory runs
  // out.
  CholeskyFactor(const CholeskySymbolic& symbolic, const SparseMatrix& lower,
                 FactorOptions options = {});
  ~CholeskyFactor();
  CholeskyFactor(const CholeskyFactor&) = delete;
  CholeskyFactor& operator=(const CholeskyFactor&) = delete;

  // Solves A X = B for `ncols` right-hand sides stored column-major with
  // leading dimension n (B and X may alias). Cheaper when B is sparse (see
  // cholesky/supernodal_solve.cpp). Const and safe to call from many threads
  // at once: every call works in its own buffers (and CHOLMOD workspace),
  // and only reads the factor. A supernodal solve runs on up to `threads`
  // threads (at most solveThreads(); 0 counts as 1); results agree with the
  // serial solve's to round-off whatever the count.
  void solve(const double* b, double* x, std::size_t ncols, unsigned threads = 1) const;
  // The same where only the rows marked in `wanted` (n entries) are needed:
  // X is exact there and 0 on every other row. A supernodal factor's
  // backward solve then visits only the supernodes that hold a wanted row
  // and their ancestors (a far-field continuation needs the heat beyond its
  // frontier only).
  void solve(const double* b, double* x, std::size_t ncols, const std::vector<char>& wanted,
             unsigned threads = 1) const;

  // A supernodal factor's row order: row i of L is row order[i] of A. Null
  // for a simplicial factor (whose solves always take A's order).
  const int* supernodalOrder() const;
  // solve() with B, X and `wanted` in that order instead of A's (row i of B
  // is row supernodalOrder()[i] of A's right-hand side): no permutation
  // passes. Supernodal factors only.
  void solveInFactorOrder(const double* b, double* x, std::size_t ncols,
                          const std::vector<char>* wanted = nullptr, unsigned threads = 1) const;
  // solveInFactorOrder in place on right-hand sides interleaved as the
  // supernodal solve works on them: row i's ncols values at y[i ncols ..
  // i ncols + ncols). No passes in or out. With `wanted`, as solve's.
  void solveInterleavedInFactorOrder(double* y, std::size_t ncols,
                                     const std::vector<char>* wanted = nullptr,
                                     unsigned threads = 1) const;

  std::size_t rows() const { return n_; }
  // Bytes held by the factor's arrays.
  std::size_t bytes() const { return bytes_; }
  // The most threads a solve can use: the parts of the factor's solve
  // schedule, at most CholeskyConfig::solve_threads; 1 without a schedule
  // (simplicial, small, or solve_threads <= 1).
  unsigned solveThreads() const;
  // Checked at construction if asked (else false): A is an M-matrix (no
  // positive entry off its diagonal beyond round-off) and no entry of the
  // stored factor that is nonzero in exact arithmetic came out zero or
  // subnormal. Then a solve with a nonnegative right-hand side adds terms of
  // one sign only, and every value of its result that is at least ~1e4
  // times the smallest normal double has the relative precision of the
  // stored entries (compact ones included: rounding keeps their sign and
  // exponent), whatever its ratio to the largest (see tuning::kTrustFloor).
  bool fullRange() const { return full_range_; }

  struct State;

 private:
  void solveSupernodal(const double* b, double* x, std::size_t ncols,
                       const std::vector<char>* wanted, bool factor_order, bool interleaved,
                       unsigned threads) const;
  void solveSimplicialSparse(const double* b, double* x, std::size_t ncols) const;
  void solveSimplicialInterleaved(const double* b, double* x, std::size_t ncols) const;

  std::size_t n_ = 0;
  std::size_t bytes_ = 0;
  bool full_range_ = false;
  std::unique_ptr<State> state_;
};

}  // namespace heatgeo::core::detail
