#include "heatgeo/server/admin_service.h"

#include "heatgeo/error.h"
#include "heatgeo/server/codec.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/exact_query.h"
#include "heatgeo/server/mesh_record.h"
#include "heatgeo/server/responses.h"

namespace heatgeo::server {

extern const std::string_view kOpenApiYaml;  // generated from proto/openapi.yaml

using nlohmann::json;

HttpResponse AdminService::listMeshes(const Principal& who, bool all) {
  ctx_.registry.dropDeleted();  // the listing is what other replicas left
  json items = json::array();
  for (const auto& r : all ? ctx_.namespaces.listAll() : ctx_.namespaces.list(who.name)) {
    const auto meta = ctx_.registry.find(r.content_id);
    if (!meta) continue;  // removed meanwhile
    json item{{"id", r.id},
              {"vertices", meta->vertices},
              {"faces", meta->faces},
              {"options", optionsJson(meta->options)},
              {"created_at", r.created_at},
              {"cache", cacheStateJson(ctx_.cache, r.content_id)}};
    addPrepareState(item, ctx_.registry.status().get(r.content_id));
    if (all) item["owner"] = r.owner;
    items.push_back(std::move(item));
  }
  const auto count = items.size();
  return jsonResponse(200, {{"meshes", std::move(items)},
                            {"count", count},
                            {"cache",
                             {{"bytes_held", ctx_.cache.bytesHeld()},
                              {"budget_bytes", ctx_.cache.budget()},
                              {"entries", ctx_.cache.entries()}}}});
}

HttpResponse AdminService::getMesh(const std::string& id, const Principal& who) {
  const MeshRef ref = ctx_.resolveOwn(id, who);
  auto meta = ctx_.registry.find(ref.content_id);
  if (!meta) throw DomainError(Fault::kNotFound, "no mesh with id " + id);
  return jsonResponse(200, meshRecordJson(ref, *meta, ctx_.cache, ctx_.registry.status(), ctx_.config.limits));
}

HttpResponse AdminService::deleteMesh(const std::string& id, const Principal& who) {
  if (!ctx_.namespaces.remove(who.name, id))
    throw DomainError(Fault::kNotFound, "no mesh with id " + id);
  return noContent();
}

HttpResponse AdminService::geometry(const std::string& id, const Principal& who) {
  const MeshRef ref = ctx_.resolveOwn(id, who);
  const auto meta = ctx_.registry.find(ref.content_id);
  if (!meta) throw DomainError(Fault::kNotFound, "no mesh with id " + id);
  std::string bytes;
  try {
    bytes = ctx_.registry.readVerified(ref.content_id, meta->options);
  } catch (const DomainError& e) {
    if (e.fault() == Fault::kNotFound) throw DomainError(Fault::kNotFound, "no mesh with id " + id);
    throw;
  }
  HttpResponse res;
  res.content_type = "application/octet-stream";
  res.body = encodeRawFloat32(meshFromCanonicalBytes(bytes));
  // An ID names fixed content (owner and content hash), so the browser may
  // keep it; private, since with authentication it is one client's.
  res.setHeader("Cache-Control", "private, max-age=31536000, immutable");
  return res;
}

HttpResponse AdminService::healthz() const {
  return jsonResponse(200, {{"status", "alive"}});
}

HttpResponse AdminService::readyz() const {
  if (draining_) {
    return errorResponse(ApiError(503, codes::kUnavailable, "shutting down"));
  }
  if (!ready_) return errorResponse(ApiError(503, codes::kUnavailable, "starting"));
  return jsonResponse(200, {{"status", "ready"}});
}

HttpResponse AdminService::metricsText() const {
  HttpResponse res;
  res.content_type = "text/plain; version=0.0.4";
  res.body = ctx_.metrics.serialize();
  return res;
}

HttpResponse AdminService::openapi() {
  HttpResponse res;
  res.content_type = "application/yaml";
  res.body = std::string(kOpenApiYaml);
  return res;
}

HttpResponse AdminService::prepare(const std::string& id, Clock::time_point received,
                                   const Principal& who) {
  // Never forwards: whoever the balancer sends this to prepares, so a
  // misrouted call costs one preparation, not a loop.
  const MeshRef ref = ctx_.resolveOwn(id, who);
  SolverCache::Lookup lookup;
  try {
    lookup = ctx_.registry.solver(who.name, ref.content_id, ctx_.deadlineFrom(received), "prepare");
  } catch (const DomainError& e) {
    // Deleted meanwhile; the client knows the API ID, not the content ID.
    if (e.fault() == Fault::kNotFound) throw DomainError(Fault::kNotFound, "no mesh with id " + id);
    throw;
  }
  const std::size_t bytes = lookup.solver->bytesHeld();
  if (bytes > ctx_.cache.budget()) throw tooLargeForCache(bytes, ctx_.cache.budget());
  return jsonResponse(200, {{"id", ref.id},
                            {"cache", lookup.hit ? "hit" : "miss"},
                            {"bytes_held", bytes},
                            {"prepare_ms", lookup.wait_ms},
                            {"accuracy", accuracyJson(*lookup.solver, ctx_.config.limits)},
                            {"replica", ctx_.replicaName()}});
}

}  // namespace heatgeo::server
