// What CholeskySymbolic and CholeskyFactor hold behind their pointers.
#pragma once

#include <cholmod.h>

#include <cstddef>
#include <optional>
#include <vector>

#include "cholmod_solver.h"
#include "factor_layout.h"
#include "permuted_pattern.h"
#include "solve_schedule.h"

namespace heatgeo::core::detail {

struct CholeskySymbolic::State {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
  PermutedPattern permuted;
};

struct CholeskyFactor::State {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
  std::optional<SolveSchedule> schedule;  // multi-threaded supernodal solves, if worth it
  std::vector<int> iperm;                 // supernodal: row j of A is row iperm[j] of L
  Values values;             // supernodal: where the values are and how they are stored
  std::size_t max_rows = 1;  // supernodal: the most rows of any supernode
  std::vector<int> parent;   // supernodal: each supernode's parent in the elimination tree, or -1
};

}  // namespace heatgeo::core::detail
