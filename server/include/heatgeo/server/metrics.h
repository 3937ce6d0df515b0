// Prometheus metrics (prometheus-cpp Registry + TextSerializer; the HTTP
// layer serves the text at /metrics). Labels are route templates, methods and
// statuses only: never mesh IDs or raw paths, so cardinality stays bounded.
#pragma once

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

namespace heatgeo::server {

class Metrics {
 public:
  Metrics();

  // One finished HTTP request. `route` is a template such as
  // "/v1/meshes/{id}/distance", or "unmatched".
  void observeRequest(std::string_view route, std::string_view method, int status, double seconds);
  void cacheHit();
  void cacheMiss();
  void cacheEviction();
  void setCacheState(std::uint64_t bytes, std::size_t entries);
  // reason: "upload" (first preparation), "reload" (a query after eviction,
  // restart, or on a replica that does not own the mesh), "prepare" (POST
  // /v1/meshes/{id}/prepare) or "fallback" (an upload whose owner was unreachable).
  void observePrepare(std::string_view reason, double seconds);
  void setMeshesStored(std::size_t n);
  // Where an upload's solver was prepared: "local" (no balancer configured),
  // "owner" (through the balancer, on the mesh's owner), "fallback" (the
  // balancer call failed, prepared here).
  void observePlacement(std::string_view via);
  void overloaded();
  void setInFlight(std::int64_t delta);

  // The Prometheus text exposition format (version 0.0.4), with the engine's
  // idle work-matrix bytes read at that moment.
  std::string serialize() const;

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>& requests_;
  prometheus::Family<prometheus::Histogram>& latency_;
  prometheus::Counter& cache_hits_;
  prometheus::Counter& cache_misses_;
  prometheus::Counter& cache_evictions_;
  prometheus::Gauge& cache_bytes_;
  prometheus::Gauge& cache_entries_;
  prometheus::Family<prometheus::Histogram>& prepare_;
  prometheus::Gauge& meshes_stored_;
  prometheus::Counter& overloaded_;
  prometheus::Gauge& in_flight_;
  prometheus::Family<prometheus::Counter>& placements_;
  prometheus::Gauge& work_pool_bytes_;
};

}  // namespace heatgeo::server
