#include "heatgeo/server/query_service.h"

#include "heatgeo/error.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/exact_query.h"
#include "heatgeo/server/mesh_id.h"
#include "heatgeo/server/responses.h"

namespace heatgeo::server {

namespace {
double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
}  // namespace

HttpResponse QueryService::handle(const DistanceRequest& req, Clock::time_point received,
                                  const Principal& who) {
  return handleOn(ctx_.resolveOwn(req.mesh_id, who), req, received, who);
}

HttpResponse QueryService::handleOn(const MeshRef& ref, const DistanceRequest& req,
                                    Clock::time_point received, const Principal& who) {
  const auto deadline = ctx_.deadlineFrom(received);
  const AdmittedQuery admitted = ctx_.admitQuery(ref, who, deadline);
  const SolverCache::Lookup& lookup = admitted.lookup;
  const core::HeatSolver& solver = *lookup.solver;
  checkAgainstMesh(req, solver);
  const Limits& limits = ctx_.config.limits;
  const bool exact = resolveExact(req.method, solver, limits);

  DistanceFields out;
  const auto queued = Clock::now();
  Clock::time_point solve_start;
  Clock::time_point solve_end;
  auto solve = [&] {
    // An exact run is single-threaded: it takes one unit.
    const std::size_t units =
        ctx_.query_threads.acquire(who.name, exact ? 1 : ctx_.config.query_threads, deadline);
    // Counted in heatgeo_overloaded_total once, where the response is encoded.
    if (units == 0) throw DomainError(Fault::kBusy, "too many queries in progress");
    ThreadBudget::Lease lease(ctx_.query_threads, units);
    const core::QueryOptions options{.threads = static_cast<unsigned>(units)};
    solve_start = Clock::now();
    if (exact) {
      out.fields = exactFields(solver, req.sets, limits.exact_timeout_ms);
    } else if (req.batched) {
      out.fields = solver.distanceBatch(req.sets, options, nullptr);
    } else {
      out.fields.push_back(solver.distance(req.sets.front(), options, nullptr));
    }
    solve_end = Clock::now();
  };
  if (req.sets.size() > 1) {
    // Bulk work: on the batch pool's threads, at a lower priority than single queries.
    ctx_.batch_pool.run(who.name, solve, deadline);
  } else {
    solve();
  }
  if (req.has_targets) {
    const std::vector<core::Source> targets = solver.resolve(req.targets);  // positions snapped
    for (auto& field : out.fields) {
      std::vector<double> at;
      at.reserve(targets.size());
      for (const auto& t : targets) {
        at.push_back(t.kind == core::Source::Kind::kVertex ? field[t.vertex]
                                                           : solver.evaluate(field, t.point));
      }
      field = std::move(at);
    }
  }
  out.method.exact = exact;
  out.method.automatic = req.method == DistanceMethod::kAuto;
  if (!exact) {
    out.method.laplacian = std::string(laplacianName(solver.stats().laplacian));
    out.method.time_step = solver.stats().time_step;
  }
  out.id = ref.id;
  out.vertices = solver.numVertices();
  out.batched = req.batched;
  out.cache_hit = lookup.hit;
  out.prepare_ms = lookup.wait_ms;
  out.queue_ms = msBetween(queued, solve_start);
  out.solve_ms = msBetween(solve_start, solve_end);
  out.total_ms = msBetween(received, Clock::now());
  return req.binary ? binaryDistanceResponse(out) : jsonDistanceResponse(out);
}

}  // namespace heatgeo::server
