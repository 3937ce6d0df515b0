#include "heatgeo/server/metrics.h"

#include <prometheus/text_serializer.h>

#include "heatgeo/heat_solver.h"

namespace heatgeo::server {

namespace {
const prometheus::Histogram::BucketBoundaries& latencyBuckets() {
  static const prometheus::Histogram::BucketBoundaries b{
      0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30};
  return b;
}
const prometheus::Histogram::BucketBoundaries& prepareBuckets() {
  static const prometheus::Histogram::BucketBoundaries b{0.01, 0.05, 0.1, 0.25, 0.5, 1,
                                                         2.5,  5,    10,  30,   60,  120};
  return b;
}
}  // namespace

Metrics::Metrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      requests_(prometheus::BuildCounter()
                    .Name("heatgeo_http_requests_total")
                    .Help("HTTP requests by route template, method and status")
                    .Register(*registry_)),
      latency_(prometheus::BuildHistogram()
                   .Name("heatgeo_http_request_duration_seconds")
                   .Help("HTTP request latency by route template, method and status")
                   .Register(*registry_)),
      cache_hits_(prometheus::BuildCounter()
                      .Name("heatgeo_cache_hits_total")
                      .Help("Solver lookups served from memory")
                      .Register(*registry_)
                      .Add({})),
      cache_misses_(prometheus::BuildCounter()
                        .Name("heatgeo_cache_misses_total")
                        .Help("Solver lookups that had to prepare (or wait for a preparation)")
                        .Register(*registry_)
                        .Add({})),
      cache_evictions_(prometheus::BuildCounter()
                           .Name("heatgeo_cache_evictions_total")
                           .Help("Prepared solvers evicted to stay within the budget")
                           .Register(*registry_)
                           .Add({})),
      cache_bytes_(prometheus::BuildGauge()
                       .Name("heatgeo_cache_bytes")
                       .Help("Bytes held by cached prepared solvers")
                       .Register(*registry_)
                       .Add({})),
      cache_entries_(prometheus::BuildGauge()
                         .Name("heatgeo_cache_entries")
                         .Help("Prepared solvers in memory")
                         .Register(*registry_)
                         .Add({})),
      prepare_(prometheus::BuildHistogram()
                   .Name("heatgeo_prepare_duration_seconds")
                   .Help("Solver preparation time, by reason (upload, reload, prepare, fallback)")
                   .Register(*registry_)),
      meshes_stored_(prometheus::BuildGauge()
                         .Name("heatgeo_meshes_stored")
                         .Help("Meshes in the data directory known to this process")
                         .Register(*registry_)
                         .Add({})),
      overloaded_(
          prometheus::BuildCounter()
              .Name("heatgeo_overloaded_total")
              .Help("Requests refused with 503 because no thread or worker was free in time")
              .Register(*registry_)
              .Add({})),
      in_flight_(prometheus::BuildGauge()
                     .Name("heatgeo_http_requests_in_flight")
                     .Help("HTTP requests being handled")
                     .Register(*registry_)
                     .Add({})),
      placements_(prometheus::BuildCounter()
                      .Name("heatgeo_upload_placements_total")
                      .Help("Uploads by where their solver was prepared (local, owner, fallback)")
                      .Register(*registry_)),
      work_pool_bytes_(
          prometheus::BuildGauge()
              .Name("heatgeo_work_pool_bytes")
              .Help("Idle query work matrices kept for reuse (not in heatgeo_cache_bytes)")
              .Register(*registry_)
              .Add({})) {}

void Metrics::observeRequest(std::string_view route, std::string_view method, int status,
                             double seconds) {
  const prometheus::Labels labels{{"route", std::string(route)},
                                  {"method", std::string(method)},
                                  {"status", std::to_string(status)}};
  requests_.Add(labels).Increment();
  latency_.Add(labels, latencyBuckets()).Observe(seconds);
}

void Metrics::cacheHit() {
  cache_hits_.Increment();
}
void Metrics::cacheMiss() {
  cache_misses_.Increment();
}
void Metrics::cacheEviction() {
  cache_evictions_.Increment();
}
void Metrics::setCacheState(std::uint64_t bytes, std::size_t entries) {
  cache_bytes_.Set(static_cast<double>(bytes));
  cache_entries_.Set(static_cast<double>(entries));
}
void Metrics::observePrepare(std::string_view reason, double seconds) {
  prepare_.Add({{"reason", std::string(reason)}}, prepareBuckets()).Observe(seconds);
}
void Metrics::setMeshesStored(std::size_t n) {
  meshes_stored_.Set(static_cast<double>(n));
}
void Metrics::observePlacement(std::string_view via) {
  placements_.Add({{"via", std::string(via)}}).Increment();
}
void Metrics::overloaded() {
  overloaded_.Increment();
}
void Metrics::setInFlight(std::int64_t delta) {
  in_flight_.Increment(static_cast<double>(delta));
}

std::string Metrics::serialize() const {
  work_pool_bytes_.Set(static_cast<double>(core::workPoolIdleBytes()));
  return prometheus::TextSerializer().Serialize(registry_->Collect());
}

}  // namespace heatgeo::server
