#include "heatgeo/server/path_service.h"

#include <optional>
#include <span>
#include <string>

#include "heatgeo/error.h"
#include "heatgeo/geodesic_path.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/exact_query.h"
#include "heatgeo/server/json_out.h"
#include "heatgeo/server/mesh_id.h"
#include "heatgeo/server/responses.h"

namespace heatgeo::server {

namespace {

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Indices against the mesh, named as in the request (422).
void checkPathAgainstMesh(const PathRequest& req, const core::HeatSolver& solver) {
  auto check = [&](const core::Source& s, const std::string& where) {
    if (s.kind == core::Source::Kind::kVertex && s.vertex >= solver.numVertices()) {
      throw core::Error(core::ErrorCode::kOutOfRange,
                        where + ": vertex " + std::to_string(s.vertex) + " is out of range (" +
                            std::to_string(solver.numVertices()) + " vertices)");
    }
    if (s.kind == core::Source::Kind::kPoint && s.point.face >= solver.numFaces()) {
      throw core::Error(core::ErrorCode::kOutOfRange,
                        where + ": face " + std::to_string(s.point.face) + " is out of range (" +
                            std::to_string(solver.numFaces()) + " faces)");
    }
  };
  check(req.source, "source");
  for (std::size_t i = 0; i < req.targets.size(); ++i) {
    check(req.targets[i], "targets[" + std::to_string(i) + "]");
  }
}

void appendPath(std::string& out, const std::optional<core::GeodesicPath>& path) {
  if (!path) {
    out += "null";
    return;
  }
  out += "{\"length\":";
  appendNumber(out, path->length);
  out += ",\"points\":[";
  for (std::size_t k = 0; k < path->points.size(); ++k) {
    const core::PathPoint& p = path->points[k];
    out += k == 0 ? "{" : ",{";
    appendSurfacePoint(out, p.point.face, p.point.bary, p.xyz);
    out += "}";
  }
  out += "]}";
}

}  // namespace

HttpResponse PathService::handleOn(const MeshRef& ref, const PathRequest& req,
                                   Clock::time_point received, const Principal& who) {
  const auto deadline = ctx_.deadlineFrom(received);
  const AdmittedQuery admitted = ctx_.admitQuery(ref, who, deadline);
  const SolverCache::Lookup& lookup = admitted.lookup;
  const core::HeatSolver& solver = *lookup.solver;
  checkPathAgainstMesh(req, solver);
  const bool exact = resolveExact(req.method, solver, ctx_.config.limits);
  solver.checkSources(std::span<const core::Source>(&req.source, 1));
  solver.checkSources(req.targets);
  if (solver.numFaces() == 0) {
    throw core::Error(core::ErrorCode::kInvalidInput,
                      "path: geodesic paths run on a triangle mesh's faces; this is a point cloud");
  }
  // Positions snapped to the surface: the tracer takes vertices and surface points.
  const core::Source source = solver.resolve(std::span<const core::Source>(&req.source, 1)).front();
  const std::vector<core::Source> targets = solver.resolve(req.targets);

  const auto queued = Clock::now();
  const std::size_t units =
      ctx_.query_threads.acquire(who.name, ctx_.config.query_threads, deadline);
  if (units == 0) throw DomainError(Fault::kBusy, "too many queries in progress");
  ThreadBudget::Lease lease(ctx_.query_threads, units);
  const core::QueryOptions options{.threads = static_cast<unsigned>(units)};
  const auto solve_start = Clock::now();
  const std::vector<double> field =
      exact ? exactFields(solver, {{source}}, ctx_.config.limits.exact_timeout_ms).front()
            : solver.distance(std::span<const core::Source>(&source, 1), options, nullptr);
  const auto trace_start = Clock::now();
  // Checked before each target: a long list stops at the request's deadline
  // instead of holding its threads to the end.
  const double timeout_s = ctx_.config.limits.request_timeout_s;
  const auto past_deadline = [deadline, timeout_s] {
    if (Clock::now() > deadline) {
      throw DomainError(Fault::kDeadlineExceeded, "path: tracing ran past the request deadline (" +
                                                      std::to_string(timeout_s) + " s)");
    }
  };
  const auto paths = solver.pathTracer().paths(field, source, targets, static_cast<unsigned>(units),
                                               past_deadline);
  const auto trace_end = Clock::now();
  ctx_.cache.recount(ref.content_id);  // the tracer's topology, built by the mesh's first path

  HttpResponse res;
  std::string& out = res.body;
  out += "{\"id\":";
  appendString(out, ref.id);
  out += ",\"count\":" + std::to_string(paths.size());
  out += ",\"paths\":[";
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (i > 0) out += ",";
    appendPath(out, paths[i]);
  }
  out += "],\"method\":";
  MethodInfo method;
  method.exact = exact;
  method.automatic = req.method == DistanceMethod::kAuto;
  if (!exact) {
    method.laplacian = std::string(laplacianName(solver.stats().laplacian));
    method.time_step = solver.stats().time_step;
  }
  out += methodJson(method).dump();
  out += ",\"cache\":";
  out += lookup.hit ? "\"hit\"" : "\"miss\"";
  out += ",\"timing\":{\"prepare_ms\":";
  appendNumber(out, lookup.wait_ms);
  out += ",\"queue_ms\":";
  appendNumber(out, msBetween(queued, solve_start));
  out += ",\"solve_ms\":";
  appendNumber(out, msBetween(solve_start, trace_start));
  out += ",\"trace_ms\":";
  appendNumber(out, msBetween(trace_start, trace_end));
  out += ",\"total_ms\":";
  appendNumber(out, msBetween(received, Clock::now()));
  out += "}}\n";
  return res;
}

}  // namespace heatgeo::server
