#include "heatgeo/server/mesh_record.h"

#include "heatgeo/server/api_error.h"
#include "heatgeo/server/exact_query.h"
#include "heatgeo/server/responses.h"

namespace heatgeo::server {

using nlohmann::json;

json cacheStateJson(const SolverCache& cache, const std::string& content_id) {
  const auto state = cache.state(content_id);
  const auto bytes = cache.bytesOf(content_id);
  return {{"state", state == SolverCache::State::kCached    ? "cached"
                    : state == SolverCache::State::kLoading ? "preparing"
                                                            : "on_disk"},
          {"bytes_held", bytes ? json(*bytes) : json(nullptr)}};
}

void addPrepareState(json& record, const PrepareStatusBoard::Status& status) {
  record["state"] = prepareStateName(status.state);
  if (status.state == PrepareStatusBoard::State::kPreparing) {
    record["phase"] = status.phase;
    record["progress"] = status.progress;
  } else if (status.state == PrepareStatusBoard::State::kFailed) {
    const MappedError mapped = toApiError(status.failure);
    record["error"] = {{"code", mapped.error.code()}, {"message", mapped.error.what()}};
    record["error_status"] = mapped.error.status();
  }
}

json meshRecordJson(const MeshRef& ref, const StoredMeta& meta, const SolverCache& cache,
                    const PrepareStatusBoard& board, const Limits& limits) {
  json record{{"id", ref.id},
              {"vertices", meta.vertices},
              {"faces", meta.faces},
              {"options", optionsJson(meta.options)},
              {"report", meta.report},
              {"stored_bytes", meta.mesh_bytes},
              {"created_at", ref.created_at},
              {"cache", cacheStateJson(cache, ref.content_id)}};
  addPrepareState(record, board.get(ref.content_id));
  if (const SolverPtr solver = cache.peek(ref.content_id)) {
    record["accuracy"] = accuracyJson(*solver, limits);
  }
  return record;
}

}  // namespace heatgeo::server
