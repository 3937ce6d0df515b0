// Exact distances for a query ("method": "exact" on /distance and /path):
// the exact method's own limits (--exact-max-vertices, --exact-timeout-ms)
// and its runs, shared by the handlers that offer it.
#pragma once

#include <vector>

#include "heatgeo/heat_solver.h"
#include "heatgeo/server/config.h"

namespace heatgeo::server {

// Throws core::Error for a point cloud (no faces to propagate on, 400) and
// for a mesh over --exact-max-vertices (413).
void checkExactAllowed(const core::HeatSolver& solver, const Limits& limits);

// Exact distances for each set (positions snapped as the solver snaps
// them), on one thread, within `timeout_ms` for all of them together; past
// it, DomainError(kExactTimeout).
std::vector<std::vector<double>> exactFields(const core::HeatSolver& solver,
                                             const std::vector<std::vector<core::Source>>& sets,
                                             double timeout_ms);

}  // namespace heatgeo::server
