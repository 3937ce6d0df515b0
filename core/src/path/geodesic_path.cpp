// Geodesic paths (geodesic_path.h): ends checked and normalized, then the
// trace (trace.cpp) and the straightening (strip.cpp) for each target.
#include "heatgeo/geodesic_path.h"

#include <algorithm>
#include <string>
#include <unordered_set>

#include "heat/solver_impl.h"
#include "heatgeo/error.h"
#include "parallel.h"
#include "path/path_internal.h"
#include "tuning.h"

namespace heatgeo::core {

struct PathTracer::Impl {
  explicit Impl(const Mesh& mesh) : topo(mesh) {}
  path::Topology topo;
};

namespace {

// The end as a face and weights; a vertex end takes the first face around
// it. nullopt for a vertex no face holds.
std::optional<path::Endpoint> endpoint(const path::Topology& topo, const Source& s) {
  path::Endpoint e;
  if (s.kind == Source::Kind::kVertex) {
    const auto around = topo.facesAround(s.vertex);
    if (around.empty()) return std::nullopt;
    e.vertex = s.vertex;
    e.face = around[0];
    e.bary = {0, 0, 0};
    e.bary[static_cast<std::size_t>(topo.cornerOf(e.face, s.vertex))] = 1;
    return e;
  }
  e.face = s.point.face;
  const double sum = s.point.bary[0] + s.point.bary[1] + s.point.bary[2];
  for (int k = 0; k < 3; ++k) e.bary[k] = s.point.bary[k] / sum;
  for (int k = 0; k < 3; ++k) {
    if (e.bary[k] >= 1 - 1e-12) {  // on a corner: a vertex end
      e.vertex = topo.mesh.faces[e.face][k];
      e.bary = {0, 0, 0};
      e.bary[k] = 1;
    }
  }
  return e;
}

// Edge chains from the target (its vertex, or a corner of its face) to the
// vertices of its first rings (a point's face corners are its first ring),
// one chain a vertex.
std::vector<std::vector<std::uint32_t>> leads(const path::Topology& topo, const path::Endpoint& t) {
  std::vector<std::vector<std::uint32_t>> out;
  std::unordered_set<std::uint32_t> seen;
  std::vector<std::vector<std::uint32_t>> ring;
  if (t.vertex != path::kNone) {
    ring.push_back({t.vertex});
    seen.insert(t.vertex);
  } else {
    for (std::uint32_t c : topo.mesh.faces[t.face]) {
      ring.push_back({c});
      out.push_back({c});
      seen.insert(c);
    }
  }
  const int rings = t.vertex != path::kNone ? tuning::kPathStartRings : tuning::kPathStartRings - 1;
  for (int depth = 0; depth < rings; ++depth) {
    std::vector<std::vector<std::uint32_t>> next;
    for (const std::vector<std::uint32_t>& chain : ring) {
      for (std::uint32_t f : topo.facesAround(chain.back())) {
        for (std::uint32_t w : topo.mesh.faces[f]) {
          if (!seen.insert(w).second) continue;
          std::vector<std::uint32_t> longer = chain;
          longer.push_back(w);
          out.push_back(longer);
          next.push_back(std::move(longer));
        }
      }
    }
    ring = std::move(next);
  }
  return out;
}

// The vertices the edge tree must settle for a path to `e`: its vertex, or
// its face's corners.
std::vector<std::uint32_t> endVertices(const path::Topology& topo, const path::Endpoint& e) {
  if (e.vertex != path::kNone) return {e.vertex};
  const Triangle& f = topo.mesh.faces[e.face];
  return {f[0], f[1], f[2]};
}

bool reachable(const path::Topology& topo, std::span<const double> field, const path::Endpoint& e) {
  if (e.vertex != path::kNone) return std::isfinite(field[e.vertex]);
  return std::all_of(topo.mesh.faces[e.face].begin(), topo.mesh.faces[e.face].end(),
                     [&](std::uint32_t v) { return std::isfinite(field[v]); });
}

}  // namespace

PathTracer::PathTracer(const Mesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {}
PathTracer::~PathTracer() = default;

std::size_t PathTracer::bytesHeld() const {
  const path::Topology& t = impl_->topo;
  auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return sizeof(Impl) + bytes(t.opposite) + bytes(t.corner_angle) + bytes(t.angle_sum) +
         bytes(t.open_fan) + bytes(t.vertex_face_start) + bytes(t.vertex_faces);
}

namespace {

// The shortest of the straightened candidate routes (the heat descents from
// the target and its neighbours, the edge-tree route) and the route exact
// distances choose on their corridor: each is a geodesic, and any can be the
// wrong way round where another is not (docs/algorithm.md#paths).
std::optional<GeodesicPath> pathBetween(const path::Topology& topo, std::span<const double> field,
                                        const Source& source, const Source& target,
                                        const path::VertexTree* shared_tree) {
  if (field.size() != topo.mesh.vertices.size()) {
    throw Error(ErrorCode::kInvalidInput,
                "path: the field has " + std::to_string(field.size()) + " values for " +
                    std::to_string(topo.mesh.vertices.size()) + " vertices");
  }
  const std::optional<path::Endpoint> s = endpoint(topo, source);
  const std::optional<path::Endpoint> t = endpoint(topo, target);
  const bool same_vertex = s && t && s->vertex != path::kNone && s->vertex == t->vertex;
  if (source.kind == Source::Kind::kVertex && target.kind == Source::Kind::kVertex &&
      source.vertex == target.vertex) {
    // One point, also for a vertex no face holds.
    GeodesicPath one;
    PathPoint p;
    if (s) p.point = SurfacePoint{s->face, s->bary};
    p.xyz = topo.mesh.vertices[source.vertex];
    one.points.push_back(p);
    return one;
  }
  if (!s || !t || !reachable(topo, field, *t) || !reachable(topo, field, *s)) return std::nullopt;
  const Vec3 ps = topo.position(s->face, s->bary), pt = topo.position(t->face, t->bary);
  if (same_vertex || path::norm(path::sub(ps, pt)) <= 1e-14 * (1 + path::norm(ps))) {
    GeodesicPath one;
    one.points.push_back({SurfacePoint{s->face, s->bary}, ps});
    return one;
  }
  std::optional<GeodesicPath> best;
  std::unordered_set<std::uint64_t> tried;         // strips already straightened, by hash
  std::vector<std::vector<std::uint32_t>> finals;  // the candidates' straightened strips
  auto consider = [&](std::vector<std::uint32_t> strip) {
    if (strip.empty()) return;
    std::reverse(strip.begin(), strip.end());
    std::uint64_t h = 1469598103934665603ull;
    for (std::uint32_t f : strip) h = (h ^ f) * 1099511628211ull;
    if (!tried.insert(h).second) return;
    GeodesicPath p = path::straighten(topo, strip, *s, *t);
    finals.push_back(std::move(strip));
    if (!best || p.length < best->length) best = std::move(p);
  };
  // Near a cut locus the heat field's error can send the descent the wrong
  // way round an obstacle: descents from the target's neighbours (two rings
  // of them), some across that locus, give the other routes.
  consider(path::traceStrip(topo, field, *s, *t));
  for (const std::vector<std::uint32_t>& lead : leads(topo, *t)) {
    consider(path::traceStrip(topo, field, *s, *t, lead));
  }
  if (shared_tree != nullptr) {
    consider(path::treeStrip(topo, *shared_tree, *s, *t));
  } else {
    consider(path::treeStrip(topo, path::edgeTree(topo, *s, endVertices(topo, *t)), *s, *t));
  }
  // The candidates differ by less than the heat field's error where routes
  // round a saddle or hole nearly tie: exact distances on their corridor
  // choose (corridor.cpp).
  if (std::optional<GeodesicPath> exact = path::corridorPath(topo, finals, *s, *t)) {
    if (!best || exact->length < best->length) best = std::move(exact);
  }
  return best;  // nullopt: apart but for a nonmanifold vertex
}

}  // namespace

std::optional<GeodesicPath> PathTracer::path(std::span<const double> field, const Source& source,
                                             const Source& target) const {
  return pathBetween(impl_->topo, field, source, target, nullptr);
}

std::vector<std::optional<GeodesicPath>> PathTracer::paths(
    std::span<const double> field, const Source& source, std::span<const Source> targets,
    unsigned threads, const std::function<void()>& poll) const {
  const path::Topology& topo = impl_->topo;
  std::vector<std::optional<GeodesicPath>> out(targets.size());
  std::optional<path::VertexTree> tree;
  if (const std::optional<path::Endpoint> s = endpoint(topo, source)) {
    std::vector<std::uint32_t> needed;
    for (const Source& target : targets) {
      if (const std::optional<path::Endpoint> t = endpoint(topo, target)) {
        const std::vector<std::uint32_t> ends = endVertices(topo, *t);
        needed.insert(needed.end(), ends.begin(), ends.end());
      }
    }
    tree = path::edgeTree(topo, *s, needed);
  }
  const std::size_t parts = std::min<std::size_t>(detail::resolveThreads(threads),
                                                  std::max<std::size_t>(1, targets.size()));
  detail::runParts(parts, [&](std::size_t part, std::size_t count) {
    const auto [begin, end] = detail::partOf(targets.size(), part, count);
    for (std::size_t i = begin; i < end; ++i) {
      if (poll) poll();
      out[i] = pathBetween(topo, field, source, targets[i], tree ? &*tree : nullptr);
    }
  });
  return out;
}

std::vector<std::optional<GeodesicPath>> geodesicPaths(const HeatSolver& solver,
                                                       const Source& source,
                                                       std::span<const Source> targets,
                                                       const QueryOptions& options) {
  if (targets.empty()) throw Error(ErrorCode::kInvalidInput, "path: no targets");
  if (solver.numFaces() == 0) {
    throw Error(ErrorCode::kInvalidInput,
                "path: geodesic paths run on a triangle mesh's faces; this is a point cloud");
  }
  solver.checkSources(std::span<const Source>(&source, 1));
  for (std::size_t i = 0; i < targets.size(); ++i) {
    try {
      solver.checkSources(targets.subspan(i, 1));
    } catch (const Error& e) {
      throw Error(e.code(), "target " + std::to_string(i) + ": " + e.what());
    }
  }
  // Positions snapped to the surface: the tracer takes vertices and surface points.
  const Source from = solver.resolve(std::span<const Source>(&source, 1)).front();
  const std::vector<Source> to = solver.resolve(targets);
  const std::vector<double> field = solver.distance(std::span<const Source>(&from, 1), options);
  return solver.pathTracer().paths(field, from, to,
                                   options.threads != 0 ? options.threads : solver.stats().threads);
}

// The solver's member, defined beside the tracer it builds: one topology per
// prepared mesh, referencing the solver's own copy of it, so it lives as
// long as the solver and every query after the first skips its O(F) build.
const PathTracer& HeatSolver::pathTracer() const {
  if (numFaces() == 0) {
    throw Error(ErrorCode::kInvalidInput,
                "path: geodesic paths run on a triangle mesh's faces; this is a point cloud");
  }
  std::call_once(impl_->path_tracer_once, [&] {
    auto tracer = std::make_shared<const PathTracer>(impl_->input);
    impl_->path_tracer_bytes.store(tracer->bytesHeld(), std::memory_order_release);
    impl_->path_tracer = std::move(tracer);
  });
  return *impl_->path_tracer;
}

}  // namespace heatgeo::core
