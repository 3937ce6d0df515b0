// Exact distances for a query ("method": "exact" on /distance, /path and /table):
// the exact method's own limits (--exact-max-vertices, --exact-timeout-ms)
// and its runs, shared by the handlers that offer it.
#pragma once

#include <nlohmann/json.hpp>

#include <chrono>
#include <memory>
#include <vector>

#include "heatgeo/exact_geodesics.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/server/config.h"
#include "heatgeo/server/requests.h"

namespace heatgeo::server {

// Throws core::Error for a point cloud (no faces to propagate on, 400) and
// for a mesh over --exact-max-vertices (413).
void checkExactAllowed(const core::HeatSolver& solver, const Limits& limits);

// Whether `method` computes exactly on this solver's mesh: kExact always
// (after checkExactAllowed), kHeat never, kAuto where the prepare's accuracy
// check (core::AccuracyCheck) found the heat method outside its bounds and
// the exact method's limits allow the mesh.
bool resolveExact(DistanceMethod method, const core::HeatSolver& solver, const Limits& limits);

// The mesh's accuracy check and the method kAuto takes on it, as the mesh
// resource reports them (proto/schemas/accuracy.json).
nlohmann::json accuracyJson(const core::HeatSolver& solver, const Limits& limits);

// Exact distances for each set (positions snapped as the solver snaps
// them), on one thread, within `timeout_ms` for all of them together; past
// it, DomainError(kExactTimeout).
std::vector<std::vector<double>> exactFields(const core::HeatSolver& solver,
                                             const std::vector<std::vector<core::Source>>& sets,
                                             double timeout_ms);

// Exact runs on one mesh sharing one preparation and one deadline, for a
// request that asks for many fields one at a time (/table's rows). The
// clock starts at construction; field() is const and thread-safe.
class ExactRuns {
 public:
  ExactRuns(const core::HeatSolver& solver, double timeout_ms);

  // The exact field of `set` (positions snapped); past the deadline,
  // DomainError(kExactTimeout).
  std::vector<double> field(const std::vector<core::Source>& set) const;

 private:
  const core::HeatSolver& solver_;
  double timeout_ms_;
  std::chrono::steady_clock::time_point stop_at_;
  core::ExactGeodesics exact_;
};

}  // namespace heatgeo::server
