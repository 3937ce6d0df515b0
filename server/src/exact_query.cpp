#include "heatgeo/server/exact_query.h"

#include <chrono>
#include <string>

#include "heatgeo/error.h"
#include "heatgeo/exact_geodesics.h"
#include "heatgeo/server/domain_error.h"

namespace heatgeo::server {

using Clock = std::chrono::steady_clock;

void checkExactAllowed(const core::HeatSolver& solver, const Limits& limits) {
  if (solver.numFaces() == 0) {
    throw core::Error(core::ErrorCode::kInvalidInput,
                      "method exact: exact geodesics run on a triangle mesh's faces; this is a "
                      "point cloud (use the heat method)");
  }
  if (solver.numVertices() > limits.exact_max_vertices) {
    throw core::Error(core::ErrorCode::kTooLarge,
                      "method exact: the mesh has " + std::to_string(solver.numVertices()) +
                          " vertices, more than the limit of " +
                          std::to_string(limits.exact_max_vertices) + " (--exact-max-vertices)");
  }
}

bool resolveExact(DistanceMethod method, const core::HeatSolver& solver, const Limits& limits) {
  switch (method) {
    case DistanceMethod::kExact:
      checkExactAllowed(solver, limits);
      return true;
    case DistanceMethod::kHeat:
      return false;
    case DistanceMethod::kAuto: {
      const core::AccuracyCheck& check = solver.stats().accuracy;
      return check.checked && !check.within_bounds && solver.numFaces() > 0 &&
             solver.numVertices() <= limits.exact_max_vertices;
    }
  }
  return false;
}

nlohmann::json accuracyJson(const core::HeatSolver& solver, const Limits& limits) {
  const core::AccuracyCheck& check = solver.stats().accuracy;
  const bool exact = resolveExact(DistanceMethod::kAuto, solver, limits);
  nlohmann::json out{{"checked", check.checked}, {"default_method", exact ? "exact" : "heat"}};
  if (check.checked) {
    out["sources"] = check.sources;
    out["heat_mean_relative_error"] = check.mean_relative_error;
    out["heat_max_error"] = check.max_error;
  }
  return out;
}

// The ExactGeodesics is built per request rather than cached:
// its preparation is O(F) (about 40 ms at 44k vertices), a few percent of
// the query it serves, and it then holds no cache bytes.
std::vector<std::vector<double>> exactFields(const core::HeatSolver& solver,
                                             const std::vector<std::vector<core::Source>>& sets,
                                             double timeout_ms) {
  const ExactRuns runs(solver, timeout_ms);
  std::vector<std::vector<double>> out;
  for (const auto& set : sets) out.push_back(runs.field(set));
  return out;
}

ExactRuns::ExactRuns(const core::HeatSolver& solver, double timeout_ms)
    : solver_(solver),
      timeout_ms_(timeout_ms),
      stop_at_(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double, std::milli>(timeout_ms))),
      exact_(solver.mesh()) {}

std::vector<double> ExactRuns::field(const std::vector<core::Source>& set) const {
  core::ExactOptions options;
  options.poll = [this] {
    if (Clock::now() > stop_at_) {
      throw DomainError(Fault::kExactTimeout, "exact query ran past --exact-timeout-ms (" +
                                                  std::to_string(timeout_ms_) + " ms)");
    }
  };
  return exact_.distance(solver_.resolve(set), options);
}

}  // namespace heatgeo::server
