// The meshes this server knows: stored metadata (MeshStore) and prepared
// solvers (SolverCache); concurrent uploads of one mesh prepare and store it
// once (SingleFlight). No HTTP here: failures are DomainError or core::Error.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "heatgeo/mesh.h"
#include "heatgeo/point_cloud.h"
#include "heatgeo/server/mesh_id.h"
#include "heatgeo/server/prepare_status.h"
#include "heatgeo/server/single_flight.h"
#include "heatgeo/server/solver_cache.h"
#include "heatgeo/server/storage.h"

namespace heatgeo::server {

class Metrics;

// A point cloud's triangulation, computed for its upload report and handed
// on to its preparation (null for a mesh, or when not at hand).
using CloudPtr = std::shared_ptr<const core::CloudTriangulation>;

struct UploadOutcome {
  StoredMeta meta;
  bool created = false;        // false: the mesh was already stored (or being stored)
  std::size_t bytes_held = 0;  // of the prepared solver
  double prepare_ms = 0;       // this upload's preparation; 0 when not created
};

struct StoreOutcome {
  StoredMeta meta;
  bool created = false;  // false: already stored (by this or another replica)
};

class Registry {
 public:
  // Where preparations run (the service's prepare pool, fairness.h), in
  // `client`'s turn: the runner returns once `work` has run, or throws
  // (DomainError kBusy when no thread is free by the deadline). The runner is
  // called from request threads only, never from inside its own work.
  using PrepareRunner = std::function<void(
      const std::string& client, const std::function<void()>& work, Clock::time_point deadline)>;

  // `prepare_threads`: PrepareOptions::threads of every preparation.
  Registry(MeshStore& store, SolverCache& cache, PrepareRunner runner, unsigned prepare_threads,
           Metrics* metrics);

  // Reads the metadata of every stored mesh; returns how many.
  std::size_t loadIndex(std::vector<std::string>* skipped = nullptr);

  // Stores and prepares `mesh` (already read and validated; `canonical` is
  // canonicalMeshBytes(mesh), `id` its meshId) unless a mesh with the same
  // ID exists; `client` queues the preparation. Concurrent
  // uploads of one ID prepare it once: the others wait for the first and
  // report created = false. Throws DomainError kTooLarge when the prepared
  // solver exceeds the whole cache budget, kOutOfSpace when the disk is full
  // (nothing is stored or recorded then), core::Error from preparation.
  // `cloud`: a point cloud's triangulation, if the caller has it.
  UploadOutcome upload(const std::string& client, const core::Mesh& mesh,
                       const std::string& canonical, const std::string& id,
                       const MeshOptions& options, const nlohmann::json& report,
                       Clock::time_point deadline, const CloudPtr& cloud = {});

  // Stores `mesh` durably without preparing it (arguments as for upload):
  // for uploads whose solver is prepared by the mesh's owner replica
  // (UploadService::placeUpload). Concurrent stores of one ID, here or on
  // other replicas, commit it once.
  StoreOutcome store(const core::Mesh& mesh, const std::string& canonical, const std::string& id,
                     const MeshOptions& options, const nlohmann::json& report);

  // The stored metadata, checked against the data directory on every call:
  // a mesh stored by another replica is found, one deleted by another
  // replica is dropped from memory (index and cache) and reported absent.
  std::optional<StoredMeta> find(const std::string& id);
  std::vector<StoredMeta> list();
  // Drops every cached solver whose mesh is no longer in the data directory
  // (deleted through another replica): one stat() per cached mesh. Returns
  // how many were dropped.
  std::size_t dropDeleted();
  // Removes from memory and disk; false when unknown.
  bool remove(const std::string& id);

  // The prepared solver, preparing it from disk in `client`'s turn when it
  // is not in memory (`reason` labels that preparation in the metrics:
  // "reload" for queries, "prepare" for POST /v1/meshes/{id}/prepare,
  // "upload" for asynchronous uploads). The preparation's phase and
  // progress are on status(); its failure is recorded there and, unless
  // transient, rethrown to later calls instead of preparing again.
  // Throws DomainError kNotFound when the mesh is unknown, kBusy when no
  // prepare thread is free by the deadline, kMeshPreparing when another
  // call's preparation has not finished by then, kStoredMeshCorrupt when
  // the stored bytes fail their checksum. `cloud`: the stored point cloud's
  // triangulation, if the caller has it (an asynchronous upload's).
  SolverCache::Lookup solver(const std::string& client, const std::string& id,
                             Clock::time_point deadline, std::string_view reason = "reload",
                             const CloudPtr& cloud = {});

  // The stored canonical bytes of `id`, checked against the ID (a content
  // hash). Throws DomainError kNotFound when gone, kStoredMeshCorrupt (after
  // one error log line naming the file) when the check fails.
  std::string readVerified(const std::string& id, const MeshOptions& options);

  SolverCache& cache() { return cache_; }
  const PrepareStatusBoard& status() const { return status_; }
  // Records a failure found after the preparation itself (a solver too
  // large for the cache), as solver() records its own.
  void failPreparation(const std::string& id, std::exception_ptr failure);
  // Shows `id` as preparing ("queued") before its preparation is started
  // elsewhere (an asynchronous upload's, which then calls solver()).
  void markQueued(const std::string& id);

 private:
  // Drops a mesh deleted by another replica from the index and the cache.
  void forget(const std::string& id);
  SolverPtr prepareTimed(const std::string& client, const std::string& id, const core::Mesh& mesh,
                         const MeshOptions& options, std::string_view reason,
                         Clock::time_point deadline, double* ms, const CloudPtr& cloud);
  UploadOutcome storeNew(const std::string& client, const core::Mesh& mesh,
                         const std::string& canonical, const std::string& id,
                         const MeshOptions& options, const nlohmann::json& report,
                         Clock::time_point deadline, const CloudPtr& cloud);

  MeshStore& store_;
  SolverCache& cache_;
  Metrics* metrics_;
  PrepareRunner runner_;
  unsigned prepare_threads_;
  mutable std::mutex mutex_;
  std::map<std::string, StoredMeta> index_;
  SingleFlight<std::string, UploadOutcome> uploading_;
  PrepareStatusBoard status_;
};

}  // namespace heatgeo::server
