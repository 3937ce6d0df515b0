#include "cholmod_solver.h"
#include "cholmod_util.h"
#include "factor_state.h"
#include "heatgeo/error.h"

namespace heatgeo::core::detail {

CholeskySymbolic::CholeskySymbolic(const SparseMatrix& lower, const CholeskyConfig& config,
                                   const std::vector<int>* ordering)
    : config_(config), state_(std::make_unique<State>()) {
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

CholeskySymbolic::~CholeskySymbolic() {
  cholmod_free_factor(&state_->factor, &state_->common);
  cholmod_finish(&state_->common);
}

}  // namespace heatgeo::core::detail
