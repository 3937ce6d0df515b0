// One stored mesh as GET /v1/meshes/{id} shows it (proto/schemas/mesh.json),
// its preparation state included; also the body of an asynchronous upload's 202.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "heatgeo/server/config.h"
#include "heatgeo/server/namespaces.h"
#include "heatgeo/server/prepare_status.h"
#include "heatgeo/server/solver_cache.h"
#include "heatgeo/server/storage.h"

namespace heatgeo::server {

// {"state": "cached" | "preparing" | "on_disk", "bytes_held": ...} of the solver cache.
nlohmann::json cacheStateJson(const SolverCache& cache, const std::string& content_id);

// Adds "state" ("ready" | "preparing" | "failed") to `record`, with "phase"
// and "progress" while preparing, "error" ({"code", "message"}, as the
// API's error bodies) and "error_status" (the HTTP status a query gets)
// once failed.
void addPrepareState(nlohmann::json& record, const PrepareStatusBoard::Status& status);

// With "accuracy" (accuracyJson, exact_query.h) while the solver is cached here.
nlohmann::json meshRecordJson(const MeshRef& ref, const StoredMeta& meta, const SolverCache& cache,
                              const PrepareStatusBoard& board, const Limits& limits);

}  // namespace heatgeo::server
