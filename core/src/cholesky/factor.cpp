// CholeskyFactor: the numeric factorization, its layout for our solves
// (factor_layout.h) and the range check (range_check.h), and the choice of
// solve for each call.
#include <algorithm>
#include <string>

#include "cholmod_solver.h"
#include "cholmod_util.h"
#include "factor_state.h"
#include "heatgeo/error.h"
#include "range_check.h"

namespace heatgeo::core::detail {
namespace {

// The numeric factorization of `lower` into f (a copy of the symbolic
// factor): from the permuted layout where `lower` has the analyzed pattern
// (permuted_pattern.h), else by cholmod_factorize.
bool numericFactor(const PermutedPattern& pp, const SparseMatrix& lower, cholmod_factor* f,
                   cholmod_common& c) {
  const auto n = static_cast<std::size_t>(lower.rows());
  bool ok = true;
  std::vector<double> permuted_values;
  if (fillPermuted(pp, lower, permuted_values)) {
    // What cholmod_factorize does after its transposes (final_asis: no
    // conversion after), on the matrix laid out already.
    cholmod_sparse s{};
    s.nrow = s.ncol = n;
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
    if (f->is_super) {
      ok = cholmod_super_numeric(&s, nullptr, beta, f, &c) != 0;
    } else {
      const std::size_t grow2 = c.grow2;
      f->is_ll = c.final_ll ? 1 : 0;
      if (f->xtype == CHOLMOD_PATTERN && c.final_pack) c.grow2 = 0;  // allocate L exactly
      ok = cholmod_rowfac(&s, nullptr, beta, 0, n, f, &c) != 0;
      c.grow2 = grow2;
    }
    ok = ok && c.status == CHOLMOD_OK;
  } else {
    cholmod_sparse a = viewLower(lower);
    ok = cholmod_factorize(&a, f, &c) && c.status == CHOLMOD_OK;
  }
  return ok;
}

}  // namespace

CholeskyFactor::CholeskyFactor(const CholeskySymbolic& symbolic, const SparseMatrix& lower,
                               FactorOptions options)
    : n_(static_cast<std::size_t>(lower.rows())), state_(std::make_unique<State>()) {
  cholmod_common& c = state_->common;
  cholmod_start(&c);
  configure(c, symbolic.config());
  // Each numeric factor starts from its own copy of the shared symbolic one,
  // so two factorizations can run at once.
  state_->factor = cholmod_copy_factor(symbolic.state().factor, &c);
  const bool ok = state_->factor != nullptr &&
                  numericFactor(symbolic.state().permuted, lower, state_->factor, c);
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
  if (f->is_super) {
    state_->schedule = buildSchedule(f, state_->parent, symbolic.config().solve_threads);
  }
}

CholeskyFactor::~CholeskyFactor() {
  cholmod_free_factor(&state_->factor, &state_->common);
  cholmod_finish(&state_->common);
}

unsigned CholeskyFactor::solveThreads() const {
  return state_->schedule ? state_->schedule->parts() : 1;
}

void CholeskyFactor::solve(const double* b, double* x, std::size_t ncols, unsigned threads) const {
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
  solve(b, x, ncols);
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

}  // namespace heatgeo::core::detail
