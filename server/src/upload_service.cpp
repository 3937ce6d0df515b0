#include "heatgeo/server/upload_service.h"

#include <spdlog/spdlog.h>

#include "heatgeo/error.h"
#include "heatgeo/io.h"
#include "heatgeo/report.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/exact_query.h"
#include "heatgeo/server/mesh_record.h"
#include "heatgeo/server/responses.h"

namespace heatgeo::server {

namespace {

using nlohmann::json;

json reportJson(const core::MeshReport& r) {
  const auto& t = r.topology;
  json spacing;  // null for a mesh
  if (r.point_cloud) {
    spacing = {{"mean", r.spacing.mean}, {"min", r.spacing.min}, {"max", r.spacing.max}};
  }
  return {{"format", core::formatName(r.format)},
          {"kind", r.point_cloud ? "point_cloud" : "mesh"},
          {"spacing", spacing},
          {"vertices", r.vertices},
          {"faces", r.faces},
          {"welded_vertices", r.welded_vertices},
          {"dropped_faces", r.dropped_faces},
          {"degenerate_faces", r.degenerate_faces},
          {"polygons_triangulated", r.polygons_triangulated},
          {"topology",
           {{"components", t.components},
            {"unreferenced_vertices", t.unreferenced_vertices},
            {"boundary_edges", t.boundary_edges},
            {"boundary_loops", t.boundary_loops},
            {"nonmanifold_edges", t.nonmanifold_edges},
            {"nonmanifold_vertices", t.nonmanifold_vertices},
            {"duplicate_faces", t.duplicate_faces}}},
          {"bbox", {{"min", r.bbox_min}, {"max", r.bbox_max}}},
          {"mean_edge_length", r.mean_edge_length}};
}

// How long an asynchronous upload's preparation may wait for a prepare pool
// thread: far longer than any queue of preparations, short of a clock overflow.
constexpr auto kBackgroundWait = std::chrono::hours(24);

// An asynchronous upload's preparation, on a BackgroundJobs thread: through
// Registry::solver, so it shares the single flight, the prepare pool's
// fairness and the status board with every other preparation. Its failure
// is on the board (solver() records it). Takes only the context: the job
// may outlive the UploadService, never the context.
void prepareInBackground(ServiceContext& ctx, const std::string& client,
                         const std::string& content_id, const CloudPtr& cloud) {
  try {
    const auto lookup =
        ctx.registry.solver(client, content_id, Clock::now() + kBackgroundWait, "upload", cloud);
    const std::size_t bytes = lookup.solver->bytesHeld();
    if (bytes > ctx.cache.budget()) {
      // Kept stored (a later DELETE removes it); its state says why it cannot be queried.
      ctx.registry.failPreparation(
          content_id, std::make_exception_ptr(tooLargeForCache(bytes, ctx.cache.budget())));
    } else if (lookup.loaded) {
      ctx.metrics.observePlacement("local");
    }
  } catch (const std::exception& e) {
    spdlog::warn("mesh={} async prepare failed: {}", content_id, sanitizeForLog(e.what()));
  }
}

}  // namespace

struct UploadService::Parsed {
  core::Mesh mesh;
  json report;
  // A point cloud's local triangulations: found once for the report's
  // components and handed on to the preparation, which would otherwise
  // triangulate the cloud a second time.
  CloudPtr cloud;
};

HttpResponse UploadService::handle(const UploadRequest& req, const Principal& who) {
  const auto start = Clock::now();
  const auto deadline = ctx_.deadlineFrom(start);
  const std::size_t most = who.limits.max_concurrent_prepares;
  if (!ctx_.prepares.tryEnter(who.name, most)) {
    throw DomainError(Fault::kConcurrencyLimit,
                      "this client already has " + std::to_string(most) +
                          " upload(s) in progress (max_concurrent_prepares)");
  }
  if (req.respond_async && !ctx_.placement) return handleAsync(req, who, deadline);
  ClientCounters::Guard in_progress(ctx_.prepares, who.name);
  const Parsed parsed = parse(req, who, deadline);
  // Stored here, on the request thread; the preparation is a job of its own
  // on the prepare pool (Registry's runner). Behind a balancer the owner
  // prepares it (placeUpload): here it is only stored.
  const NamespacedUpload out = ctx_.namespaces.upload(
      who.name, parsed.mesh, req.options, parsed.report, deadline,
      [&](std::uint64_t stored_bytes) { admitStored(who, stored_bytes); },
      /*prepare=*/!ctx_.placement, parsed.cloud);
  if (ctx_.placement) return placeUpload(out, who, req.authorization, start);
  // content.created: this upload stored the blob, and so prepared it.
  if (out.content.created) ctx_.metrics.observePlacement("local");
  const SolverPtr solver = ctx_.cache.peek(out.ref.content_id);
  return uploadResponse(out, out.content.bytes_held, out.content.prepare_ms,
                        out.content.created ? "local" : "none",
                        out.content.created ? ctx_.replicaName() : json(),
                        solver ? accuracyJson(*solver, ctx_.config.limits) : json());
}

HttpResponse UploadService::handleAsync(const UploadRequest& req, const Principal& who,
                                        Clock::time_point deadline) {
  // The prepare slot handle() entered: left here unless the job takes it.
  bool slot_passed = false;
  struct Leave {
    ClientCounters& counters;
    const std::string& name;
    const bool& passed;
    ~Leave() {
      if (!passed) counters.leave(name);
    }
  } leave{ctx_.prepares, who.name, slot_passed};
  // Read, validated and stored before the answer: a malformed file is its
  // 4xx at once, and an accepted upload is on disk (fsync'd), so a restart
  // loses nothing; only the preparation is left to do.
  const Parsed parsed = parse(req, who, deadline);
  const NamespacedUpload out = ctx_.namespaces.upload(
      who.name, parsed.mesh, req.options, parsed.report, deadline,
      [&](std::uint64_t stored_bytes) { admitStored(who, stored_bytes); },
      /*prepare=*/false);
  const std::string& cid = out.ref.content_id;
  const auto status = ctx_.registry.status().get(cid);
  const bool doomed = status.state == PrepareStatusBoard::State::kFailed && !status.transient;
  if (ctx_.cache.state(cid) == SolverCache::State::kAbsent && !doomed) {
    ctx_.registry.markQueued(cid);
    ServiceContext& ctx = ctx_;
    try {
      ctx_.background.start([&ctx, client = who.name, cid, cloud = parsed.cloud] {
        prepareInBackground(ctx, client, cid, cloud);
        ctx.prepares.leave(client);
      });
    } catch (...) {
      // No thread (resources exhausted): stored, not preparing; a query prepares it.
      ctx_.registry.failPreparation(cid, std::current_exception());
      throw;
    }
    slot_passed = true;
  }
  nlohmann::json body =
      meshRecordJson(out.ref, out.content.meta, ctx_.cache, ctx_.registry.status(),
                     ctx_.config.limits);
  body["created"] = out.created;
  HttpResponse res = jsonResponse(202, body);
  res.setHeader("Location", "/v1/meshes/" + out.ref.id);
  res.setHeader("Preference-Applied", "respond-async");
  return res;
}

UploadService::Parsed UploadService::parse(const UploadRequest& req, const Principal& who,
                                           Clock::time_point deadline) {
  // On the prepare pool: a client uploading large meshes spends pool time
  // at low priority, not the CPU that other clients' queries need.
  std::optional<Parsed> parsed;
  ctx_.prepare_pool.run(
      who.name,
      [&] {
        const Limits& server = ctx_.config.limits;
        core::ReadLimits limits;
        limits.max_bytes = server.max_upload_bytes;
        limits.max_vertices = server.max_vertices;
        limits.max_faces = std::min<std::uint64_t>(limits.max_faces, 4 * server.max_vertices);
        limits.point_clouds = true;
        auto read = core::readMesh(req.body, req.format, limits);
        const std::size_t nv = read.mesh.numVertices();
        const std::size_t quota = who.limits.max_vertices;
        if (quota != 0 && nv > quota) {
          throw DomainError(Fault::kQuotaExceeded, "the mesh has " + std::to_string(nv) +
                                                       " vertices, over this client's limit of " +
                                                       std::to_string(quota) +
                                                       " vertices per mesh (max_vertices)");
        }
        CloudPtr cloud;
        if (read.mesh.faces.empty()) {
          cloud =
              core::triangulateCloud(read.mesh, static_cast<unsigned>(ctx_.config.prepare_threads));
        }
        json report = reportJson(core::makeReport(read.mesh, read.stats, cloud.get()));
        parsed.emplace(Parsed{std::move(read.mesh), std::move(report), std::move(cloud)});
      },
      deadline);
  return std::move(*parsed);
}

void UploadService::admitStored(const Principal& who, std::uint64_t stored_bytes) {
  const ClientLimits& quota = who.limits;
  if (quota.max_meshes == 0 && quota.max_stored_bytes == 0) return;
  const auto used = ctx_.namespaces.usage(who.name);
  if (quota.max_meshes != 0 && used.meshes + 1 > quota.max_meshes) {
    throw DomainError(Fault::kQuotaExceeded,
                      "this client holds " + std::to_string(used.meshes) +
                          " meshes, its limit (max_meshes); delete some first");
  }
  if (quota.max_stored_bytes != 0 && used.stored_bytes + stored_bytes > quota.max_stored_bytes) {
    throw DomainError(Fault::kQuotaExceeded, "storing this mesh (" + std::to_string(stored_bytes) +
                                                 " bytes) would take this client to " +
                                                 std::to_string(used.stored_bytes + stored_bytes) +
                                                 " bytes, over its limit of " +
                                                 std::to_string(quota.max_stored_bytes) +
                                                 " (max_stored_bytes)");
  }
}

HttpResponse UploadService::uploadResponse(const NamespacedUpload& out, std::size_t bytes_held,
                                           double prepare_ms, std::string_view placement,
                                           const json& prepared_by, const json& accuracy) const {
  const StoredMeta& meta = out.content.meta;
  json body{{"id", out.ref.id},
            {"created", out.created},
            {"options", optionsJson(meta.options)},
            {"vertices", meta.vertices},
            {"faces", meta.faces},
            {"report", meta.report},
            {"stored_bytes", meta.mesh_bytes},
            {"bytes_held", bytes_held},
            {"prepare_ms", prepare_ms},
            {"placement", placement},
            {"prepared_by", prepared_by}};
  if (!accuracy.is_null()) body["accuracy"] = accuracy;
  HttpResponse res = jsonResponse(out.created ? 201 : 200, body);
  res.setHeader("Location", "/v1/meshes/" + out.ref.id);
  return res;
}

HttpResponse UploadService::placeUpload(const NamespacedUpload& out, const Principal& who,
                                        const std::string& authorization, Clock::time_point start) {
  // Stored first, so that the owner (any replica) can read it from the shared
  // directory; acknowledged only once it is prepared, on the owner or here.
  // The call carries the client's own Authorization: the owner resolves the
  // ID in the same namespace, with the same key.
  const RemotePrepare remote = ctx_.placement->prepare(out.ref.id, authorization);
  switch (remote.outcome) {
    case RemotePrepare::Outcome::kPrepared: {
      ctx_.metrics.observePlacement("owner");
      const json& b = remote.body;
      return uploadResponse(out, b["bytes_held"].get<std::size_t>(), b["prepare_ms"].get<double>(),
                            "owner", b.contains("replica") ? b["replica"] : json(),
                            b.contains("accuracy") && b["accuracy"].is_object() ? b["accuracy"]
                                                                                : json());
    }
    case RemotePrepare::Outcome::kRefused:
      // The owner cannot prepare this mesh (too large for the cache budget,
      // a failed factorization): an upload that is refused keeps nothing.
      if (out.created) ctx_.namespaces.remove(who.name, out.ref.id);
      return jsonResponse(remote.status, remote.body);
    case RemotePrepare::Outcome::kFailed:
      break;
  }
  spdlog::warn("mesh={} placement=fallback reason=\"{}\": preparing on this replica", out.ref.id,
               sanitizeForLog(remote.detail));
  ctx_.metrics.observePlacement("fallback");
  SolverCache::Lookup lookup;
  try {
    lookup =
        ctx_.registry.solver(who.name, out.ref.content_id, ctx_.deadlineFrom(start), "fallback");
  } catch (const core::Error& e) {
    // A mesh that cannot be prepared is not kept. Anything else (503, I/O)
    // leaves it stored: another upload of it may already be acknowledged.
    const bool unusable =
        e.code() == core::ErrorCode::kSolverFailure || e.code() == core::ErrorCode::kInvalidMesh;
    if (out.created && unusable) ctx_.namespaces.remove(who.name, out.ref.id);
    throw;
  }
  const std::size_t bytes = lookup.solver->bytesHeld();
  if (bytes > ctx_.cache.budget()) {
    if (out.created) ctx_.namespaces.remove(who.name, out.ref.id);
    throw tooLargeForCache(bytes, ctx_.cache.budget());
  }
  return uploadResponse(out, bytes, lookup.wait_ms, "fallback", ctx_.replicaName(),
                        accuracyJson(*lookup.solver, ctx_.config.limits));
}

}  // namespace heatgeo::server
