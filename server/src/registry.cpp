#include "heatgeo/server/registry.h"

#include "heatgeo/error.h"
#include "heatgeo/server/api_error.h"
#include "heatgeo/server/metrics.h"

namespace heatgeo::server {

Registry::Registry(MeshStore& store, SolverCache& cache, PrepareRunner runner, Metrics* metrics)
    : store_(store), cache_(cache), metrics_(metrics), runner_(std::move(runner)) {}

std::size_t Registry::loadIndex(std::vector<std::string>* skipped) {
  auto metas = store_.list(skipped);
  std::lock_guard lock(mutex_);
  for (auto& m : metas) index_[m.id] = std::move(m);
  if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
  return index_.size();
}

SolverPtr Registry::prepareTimed(const core::Mesh& mesh, const MeshOptions& options,
                                 std::string_view reason, Clock::time_point deadline, double* ms) {
  SolverPtr solver;
  double seconds = 0;
  auto work = [&] {
    const auto t0 = Clock::now();
    solver = core::HeatSolver::prepare(mesh, options.prepareOptions());
    seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  };
  runner_(work, deadline);
  if (metrics_ != nullptr) metrics_->observePrepare(reason, seconds);
  if (ms != nullptr) *ms = seconds * 1e3;
  return solver;
}

UploadOutcome Registry::upload(const core::Mesh& mesh, const MeshOptions& options,
                               const nlohmann::json& report, Clock::time_point deadline) {
  const std::string canonical = canonicalMeshBytes(mesh);
  return upload(mesh, canonical, meshId(canonical, options), options, report, deadline);
}

UploadOutcome Registry::upload(const core::Mesh& mesh, const std::string& canonical,
                               const std::string& id, const MeshOptions& options,
                               const nlohmann::json& report, Clock::time_point deadline) {
  std::shared_future<UploadOutcome> pending;
  std::promise<UploadOutcome> promise;
  {
    std::lock_guard lock(mutex_);
    if (auto it = index_.find(id); it != index_.end()) {
      UploadOutcome out{it->second, false, cache_.bytesOf(id).value_or(0), 0};
      return out;
    }
    if (auto it = uploading_.find(id); it != uploading_.end()) {
      pending = it->second;
    } else {
      uploading_.emplace(id, promise.get_future().share());
    }
  }
  if (pending.valid()) {
    if (pending.wait_until(deadline) != std::future_status::ready) {
      throw overloaded("the same mesh is being prepared by another upload; retry shortly");
    }
    UploadOutcome out = pending.get();  // rethrows the first upload's failure
    out.created = false;
    out.prepare_ms = 0;
    return out;
  }

  try {
    UploadOutcome out;
    if (auto existing = store_.getMeta(id)) {
      // Written by another replica sharing the data directory.
      out = {*existing, false, 0, 0};
    } else {
      auto solver = prepareTimed(mesh, options, "upload", deadline, &out.prepare_ms);
      out.bytes_held = solver->bytesHeld();
      if (out.bytes_held > cache_.budget()) {
        throw ApiError(413, core::errorCodeName(core::ErrorCode::kTooLarge),
                       "the prepared mesh needs " + std::to_string(out.bytes_held) +
                           " bytes, more than the whole cache budget of " +
                           std::to_string(cache_.budget()) + " bytes (--cache-mb)");
      }
      StoredMeta meta;
      meta.id = id;
      meta.options = options;
      meta.report = report;
      meta.mesh_bytes = canonical.size();
      meta.vertices = mesh.numVertices();
      meta.faces = mesh.numFaces();
      meta.created_at = utcNow();
      store_.put(meta, canonical);  // durable before the upload is acknowledged
      cache_.insert(id, std::move(solver));
      out.meta = std::move(meta);
      out.created = true;
    }
    {
      std::lock_guard lock(mutex_);
      index_[id] = out.meta;
      uploading_.erase(id);
      if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
    }
    promise.set_value(out);
    return out;
  } catch (...) {
    {
      std::lock_guard lock(mutex_);
      uploading_.erase(id);
    }
    promise.set_exception(std::current_exception());
    throw;
  }
}

std::optional<StoredMeta> Registry::find(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = index_.find(id); it != index_.end()) return it->second;
  }
  // Not known here: another replica sharing the directory may have stored it.
  auto meta = store_.getMeta(id);
  if (meta) {
    std::lock_guard lock(mutex_);
    index_.emplace(id, *meta);
    if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
  }
  return meta;
}

std::vector<StoredMeta> Registry::list() {
  // Rescan: with a data directory shared by several replicas, others add and
  // remove meshes; the directory, not this process's memory, is the truth.
  auto metas = store_.list();
  std::lock_guard lock(mutex_);
  index_.clear();
  for (auto& m : metas) index_[m.id] = std::move(m);
  if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
  std::vector<StoredMeta> out;
  out.reserve(index_.size());
  for (const auto& [id, meta] : index_) out.push_back(meta);
  return out;
}

bool Registry::remove(const std::string& id) {
  bool known = false;
  {
    std::lock_guard lock(mutex_);
    known = index_.erase(id) > 0;
    if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
  }
  cache_.erase(id);
  const bool on_disk = store_.remove(id);
  return known || on_disk;
}

SolverCache::Lookup Registry::solver(const std::string& id, Clock::time_point deadline) {
  auto meta = find(id);
  if (!meta) throw notFound("no mesh with id " + id);
  auto lookup = cache_.get(
      id,
      [&]() -> SolverPtr {
        std::string bytes;
        try {
          bytes = store_.readMesh(id);
        } catch (const core::Error&) {
          // Deleted meanwhile (here or by another replica).
          std::lock_guard lock(mutex_);
          index_.erase(id);
          throw notFound("no mesh with id " + id);
        }
        if (meshId(bytes, meta->options) != id) {
          throw core::Error(core::ErrorCode::kIo, "stored mesh " + id + " fails its checksum");
        }
        const core::Mesh mesh = meshFromCanonicalBytes(bytes);
        return prepareTimed(mesh, meta->options, "reload", deadline, nullptr);
      },
      deadline);
  {
    // Deleted while it was being prepared: do not keep it in memory.
    std::lock_guard lock(mutex_);
    if (index_.count(id) == 0 && lookup.loaded) cache_.erase(id);
  }
  return lookup;
}

}  // namespace heatgeo::server
