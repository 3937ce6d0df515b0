#include "heatgeo/server/registry.h"

#include <spdlog/spdlog.h>

#include "heatgeo/error.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/metrics.h"

namespace heatgeo::server {

namespace {

// The metadata of a mesh about to be stored for the first time.
StoredMeta newMeta(const std::string& id, const core::Mesh& mesh, const std::string& canonical,
                   const MeshOptions& options, const nlohmann::json& report) {
  StoredMeta meta;
  meta.id = id;
  meta.options = options;
  meta.report = report;
  meta.mesh_bytes = canonical.size();
  meta.vertices = mesh.numVertices();
  meta.faces = mesh.numFaces();
  meta.created_at = utcNow();
  return meta;
}

}  // namespace

Registry::Registry(MeshStore& store, SolverCache& cache, PrepareRunner runner,
                   unsigned prepare_threads, Metrics* metrics)
    : store_(store),
      cache_(cache),
      metrics_(metrics),
      runner_(std::move(runner)),
      prepare_threads_(prepare_threads) {}

std::size_t Registry::loadIndex(std::vector<std::string>* skipped) {
  auto metas = store_.list(skipped);
  std::lock_guard lock(mutex_);
  for (auto& m : metas) index_[m.id] = std::move(m);
  if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
  return index_.size();
}

SolverPtr Registry::prepareTimed(const std::string& client, const std::string& id,
                                 const core::Mesh& mesh, const MeshOptions& options,
                                 std::string_view reason, Clock::time_point deadline, double* ms,
                                 const CloudPtr& cloud) {
  SolverPtr solver;
  double seconds = 0;
  core::PrepareOptions prepare_options = options.prepareOptions();
  prepare_options.threads = prepare_threads_;
  prepare_options.cloud = cloud;
  // Method "auto" answers exactly where the heat method misses its bounds.
  prepare_options.check_accuracy = true;
  status_.update(id, "queued", 0.0);
  prepare_options.progress = [this, &id](core::PreparePhase phase, double fraction) {
    status_.update(id, core::preparePhaseName(phase), fraction);
  };
  auto work = [&] {
    const auto t0 = Clock::now();
    solver = core::HeatSolver::prepare(mesh, prepare_options);
    seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  };
  runner_(client, work, deadline);
  if (metrics_ != nullptr) metrics_->observePrepare(reason, seconds);
  if (ms != nullptr) *ms = seconds * 1e3;
  return solver;
}

UploadOutcome Registry::upload(const std::string& client, const core::Mesh& mesh,
                               const std::string& canonical, const std::string& id,
                               const MeshOptions& options, const nlohmann::json& report,
                               Clock::time_point deadline, const CloudPtr& cloud) {
  // find() checks the shared directory, so a mesh deleted by another replica
  // is stored again rather than reported as already there.
  if (auto existing = find(id)) return {*existing, false, cache_.bytesOf(id).value_or(0), 0};
  auto flight = uploading_.run(
      id,
      [&] {
        {
          // Committed by a flight that landed after the find() above.
          std::lock_guard lock(mutex_);
          if (auto it = index_.find(id); it != index_.end()) {
            return UploadOutcome{it->second, false, cache_.bytesOf(id).value_or(0), 0};
          }
        }
        return storeNew(client, mesh, canonical, id, options, report, deadline, cloud);
      },
      deadline);
  if (!flight) {
    throw DomainError(Fault::kBusy,
                      "the same mesh is being prepared by another upload; retry shortly");
  }
  UploadOutcome out = std::move(flight->value);
  if (!flight->ran) {
    out.created = false;
    out.prepare_ms = 0;
  }
  return out;
}

UploadOutcome Registry::storeNew(const std::string& client, const core::Mesh& mesh,
                                 const std::string& canonical, const std::string& id,
                                 const MeshOptions& options, const nlohmann::json& report,
                                 Clock::time_point deadline, const CloudPtr& cloud) {
  UploadOutcome out;
  if (auto existing = store_.getMeta(id)) {
    // Written by another replica sharing the data directory.
    out = {*existing, false, 0, 0};
  } else {
    SolverPtr solver;
    try {
      solver = prepareTimed(client, id, mesh, options, "upload", deadline, &out.prepare_ms, cloud);
    } catch (...) {
      status_.clear(id);  // nothing is stored: no state to show
      throw;
    }
    status_.clear(id);
    out.bytes_held = solver->bytesHeld();
    if (out.bytes_held > cache_.budget()) {
      throw tooLargeForCache(out.bytes_held, cache_.budget());
    }
    StoredMeta meta = newMeta(id, mesh, canonical, options, report);
    // In the cache before it is committed, so a query arriving right after
    // the commit finds it instead of preparing it a second time.
    cache_.insert(id, std::move(solver));
    try {
      out.created = store_.put(meta, canonical);  // durable before the upload is acknowledged
    } catch (...) {
      cache_.erase(id);
      throw;
    }
    if (!out.created) {
      // Another replica committed the same ID a moment earlier: its metadata is the truth.
      if (auto theirs = store_.getMeta(id)) meta = std::move(*theirs);
    }
    out.meta = std::move(meta);
  }
  std::lock_guard lock(mutex_);
  index_[id] = out.meta;
  if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
  return out;
}

StoreOutcome Registry::store(const core::Mesh& mesh, const std::string& canonical,
                             const std::string& id, const MeshOptions& options,
                             const nlohmann::json& report) {
  if (auto existing = find(id)) return {*existing, false};
  StoredMeta meta = newMeta(id, mesh, canonical, options, report);
  const bool created = store_.put(meta, canonical);
  if (!created) {
    if (auto theirs = store_.getMeta(id)) meta = std::move(*theirs);
  }
  std::lock_guard lock(mutex_);
  index_[id] = meta;
  if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
  return {std::move(meta), created};
}

void Registry::forget(const std::string& id) {
  status_.clear(id);
  {
    std::lock_guard lock(mutex_);
    index_.erase(id);
    if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
  }
  cache_.erase(id);
}

std::optional<StoredMeta> Registry::find(const std::string& id) {
  std::optional<StoredMeta> known;
  {
    std::lock_guard lock(mutex_);
    if (auto it = index_.find(id); it != index_.end()) known = it->second;
  }
  if (known) {
    // The shared directory, not this process's memory, is the truth: another
    // replica may have deleted the mesh. One stat() per lookup (see README,
    // "Replicas") makes that visible to the next request.
    if (store_.isCommitted(id)) return known;
    forget(id);
    return std::nullopt;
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
  std::vector<std::string> vanished;
  std::vector<StoredMeta> out;
  {
    std::lock_guard lock(mutex_);
    std::map<std::string, StoredMeta> fresh;
    for (auto& m : metas) fresh.emplace(m.id, std::move(m));
    for (const auto& [id, meta] : index_) {
      if (fresh.count(id) == 0) vanished.push_back(id);
    }
    index_ = std::move(fresh);
    if (metrics_ != nullptr) metrics_->setMeshesStored(index_.size());
    out.reserve(index_.size());
    for (const auto& [id, meta] : index_) out.push_back(meta);
  }
  // Deleted elsewhere: release their memory now rather than at eviction.
  for (const auto& id : vanished) cache_.erase(id);
  return out;
}

std::size_t Registry::dropDeleted() {
  std::size_t dropped = 0;
  for (const auto& id : cache_.cachedIds()) {
    if (store_.isCommitted(id)) continue;
    forget(id);
    ++dropped;
  }
  return dropped;
}

bool Registry::remove(const std::string& id) {
  status_.clear(id);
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

void Registry::markQueued(const std::string& id) {
  status_.update(id, "queued", 0.0);
}

void Registry::failPreparation(const std::string& id, std::exception_ptr failure) {
  status_.fail(id, std::move(failure));
}

std::string Registry::readVerified(const std::string& id, const MeshOptions& options) {
  std::string bytes;
  try {
    bytes = store_.readMesh(id);
  } catch (const core::Error&) {
    // Deleted meanwhile (here or by another replica).
    std::lock_guard lock(mutex_);
    index_.erase(id);
    throw DomainError(Fault::kNotFound, "no mesh with id " + id);
  }
  if (meshId(bytes, options) != id) {
    const std::string file = store_.meshPath(id).string();
    spdlog::error("stored mesh {} fails its checksum: file={}", id, file);
    throw DomainError(Fault::kStoredMeshCorrupt, "stored mesh " + id + " fails its checksum");
  }
  return bytes;
}

SolverCache::Lookup Registry::solver(const std::string& client, const std::string& id,
                                     Clock::time_point deadline, std::string_view reason,
                                     const CloudPtr& cloud) {
  auto meta = find(id);
  if (!meta) throw DomainError(Fault::kNotFound, "no mesh with id " + id);
  if (auto failure = status_.stickyFailure(id);
      failure && cache_.state(id) != SolverCache::State::kCached) {
    std::rethrow_exception(failure);
  }
  SolverCache::Lookup lookup;
  try {
    lookup = cache_.get(
        id,
        [&]() -> SolverPtr {
          try {
            status_.update(id, "reading", 0.0);
            const core::Mesh mesh = meshFromCanonicalBytes(readVerified(id, meta->options));
            SolverPtr solver =
                prepareTimed(client, id, mesh, meta->options, reason, deadline, nullptr, cloud);
            status_.clear(id);
            return solver;
          } catch (...) {
            status_.fail(id, std::current_exception());
            throw;
          }
        },
        deadline);
  } catch (const DomainError& e) {
    if (e.fault() != Fault::kMeshPreparing) throw;
    // Waited for another call's preparation: when to come back, from its progress.
    throw DomainError(Fault::kMeshPreparing, e.what(), status_.retryAfterSeconds(id));
  }
  {
    // Deleted while it was being prepared: do not keep it in memory.
    std::lock_guard lock(mutex_);
    if (index_.count(id) == 0 && lookup.loaded) cache_.erase(id);
  }
  return lookup;
}

}  // namespace heatgeo::server
