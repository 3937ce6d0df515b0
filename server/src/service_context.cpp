#include "heatgeo/server/service_context.h"

#include <algorithm>

#include "heatgeo/server/domain_error.h"

namespace heatgeo::server {

namespace {
// Each of the prepare pool's workers factors with an equal share of the
// solve threads, so that concurrent preparations together use at most
// --solve-threads (and a lone one on the default settings all of them
// when prepare_threads is 1).
unsigned prepareUnits(const Config& c) {
  return static_cast<unsigned>(std::max<std::size_t>(1, c.solve_threads / c.prepare_threads));
}
}  // namespace

ServiceContext::ServiceContext(Config c, FileOps ops)
    : config(normalized(std::move(c))),
      store(config.data_dir, ops),
      query_threads(config.solve_threads, config.max_queue),
      batch_pool(config.solve_threads, config.max_queue, config.batch_nice,
                 "too many queries in progress"),
      prepare_pool(config.prepare_threads, config.max_prepare_queue, config.prepare_nice),
      cache(config.cacheBytes(), &metrics),
      registry(
          store, cache,
          [this](const std::string& client, const std::function<void()>& work,
                 Clock::time_point deadline) { prepare_pool.run(client, work, deadline); },
          prepareUnits(config), &metrics),
      namespaces(config.data_dir, registry, std::move(ops)) {}

Clock::time_point ServiceContext::deadlineFrom(Clock::time_point start) const {
  return start + std::chrono::duration_cast<Clock::duration>(
                     std::chrono::duration<double>(config.limits.request_timeout_s));
}

MeshRef ServiceContext::resolveOwn(const std::string& id, const Principal& who) {
  auto ref = namespaces.resolve(who.name, id);
  if (!ref) {
    // Perhaps deleted through another replica sharing the directory: if so,
    // release its solver here now rather than at eviction (docs/deployment.md).
    registry.dropDeleted();
    throw DomainError(Fault::kNotFound, "no mesh with id " + id);
  }
  return *ref;
}

nlohmann::json ServiceContext::replicaName() const {
  return config.replica_name.empty() ? nlohmann::json() : nlohmann::json(config.replica_name);
}

AdmittedQuery ServiceContext::admitQuery(const MeshRef& ref, const Principal& who,
                                         Clock::time_point deadline) {
  const std::size_t inflight = who.limits.max_inflight_queries;
  if (!queries.tryEnter(who.name, inflight)) {
    throw DomainError(Fault::kConcurrencyLimit, "this client already has " +
                                                    std::to_string(inflight) +
                                                    " queries in progress (max_inflight_queries)");
  }
  AdmittedQuery out;
  out.in_progress = std::make_shared<ClientCounters::Guard>(queries, who.name);
  try {
    out.lookup = registry.solver(who.name, ref.content_id, deadline);
  } catch (const DomainError& e) {
    // The API ID, not the content ID, is what the client knows.
    if (e.fault() == Fault::kNotFound) throw DomainError(Fault::kNotFound, "no mesh with id " + ref.id);
    throw;
  }
  return out;
}

}  // namespace heatgeo::server
