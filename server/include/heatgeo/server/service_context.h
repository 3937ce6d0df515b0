// What the endpoint handlers share: the configuration, the stores, the
// caches and the CPU budget. Built once by Service; each handler group
// (upload_service.h, query_service.h, admin_service.h) holds a reference.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "heatgeo/server/auth.h"
#include "heatgeo/server/background_jobs.h"
#include "heatgeo/server/config.h"
#include "heatgeo/server/fairness.h"
#include "heatgeo/server/file_io.h"
#include "heatgeo/server/metrics.h"
#include "heatgeo/server/namespaces.h"
#include "heatgeo/server/placement.h"
#include "heatgeo/server/quota.h"
#include "heatgeo/server/registry.h"
#include "heatgeo/server/solver_cache.h"
#include "heatgeo/server/storage.h"

namespace heatgeo::server {

// A query let in: one of its client's queries in progress (held until the
// last holder of `in_progress` lets go: a streamed table keeps it to its end)
// and the prepared solver of its mesh.
struct AdmittedQuery {
  std::shared_ptr<ClientCounters::Guard> in_progress;
  SolverCache::Lookup lookup;
};

struct ServiceContext {
  // Opens (creating) the data directory; files are written through `ops`.
  ServiceContext(Config c, FileOps ops);

  Config config;
  Metrics metrics;
  MeshStore store;
  // The queries' thread units: --solve-threads in all, 1 to --query-threads each.
  ThreadBudget query_threads;
  PreparePool batch_pool;    // batched queries, at --batch-nice
  PreparePool prepare_pool;  // uploads and preparations, at --prepare-nice
  SolverCache cache;
  Registry registry;
  Namespaces namespaces;
  ClientCounters prepares;               // uploads in progress per client
  ClientCounters queries;                // distance queries in progress per client
  std::unique_ptr<Placement> placement;  // null: uploads are prepared where they arrive
  // Asynchronous uploads' preparations. Last: destroyed first, it waits for
  // them while the pools and the registry they use still exist.
  BackgroundJobs background;

  Clock::time_point deadlineFrom(Clock::time_point start) const;
  // The caller's mesh; DomainError kNotFound (the same as for an ID that
  // never existed) otherwise.
  MeshRef resolveOwn(const std::string& id, const Principal& who);
  nlohmann::json replicaName() const;  // --replica-name, or null
  // Lets a query on `ref` in: DomainError kConcurrencyLimit past the
  // client's max_inflight_queries, kNotFound (naming the API ID) for a mesh
  // no longer stored; waits for its preparation up to `deadline`.
  AdmittedQuery admitQuery(const MeshRef& ref, const Principal& who, Clock::time_point deadline);
};

}  // namespace heatgeo::server
