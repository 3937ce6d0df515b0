// Geodesic paths on the surface: for each target, a locally shortest curve
// from the source to it, found in three steps (docs/algorithm.md#paths):
//
//   (1) trace the heat method's distance field down from the target
//       (steepest descent across faces and along valley edges), collecting
//       the strip of faces it crosses until the source is reached;
//   (2) unfold the strip into the plane and take the shortest path through
//       it (the funnel algorithm of Lee & Preparata 1984, in the "simple
//       stupid funnel" form);
//   (3) where that path bends around a strip vertex whose angle on the other
//       side is below π, it is not locally shortest (Mitchell, Mount &
//       Papadimitriou 1987: a geodesic bends only at saddle or boundary
//       vertices): reroute the strip around that side of the vertex and
//       repeat. The result is a geodesic; a path through a saddle (angle of
//       at least π on both sides) or around a boundary vertex is kept.
//   (4) steps (1)-(3) run from the target and from its neighbours, and along
//       mesh edges; the candidates' faces grown by a few rings make a
//       submesh on which exact distances (exact_geodesics.h) choose the
//       route, traced and straightened there. The shortest result is kept.
//
// Every segment of the result lies on one input face, so its length is a
// true surface length: never below the exact polyhedral distance. Paths do
// not cross nonmanifold edges (three or more faces): they go round them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "heatgeo/heat_solver.h"
#include "heatgeo/mesh.h"

namespace heatgeo::core {

struct PathPoint {
  // A face holding this point and the one before it (the first point: its
  // own face), with barycentric weights in the order of that face's vertices.
  SurfacePoint point;
  Vec3 xyz{0, 0, 0};
};

struct GeodesicPath {
  double length = 0;              // sum of the 3D segment lengths
  std::vector<PathPoint> points;  // source first, target last; one point if they coincide
};

// The mesh topology paths need (face neighbours, vertex angle sums),
// prepared once for many queries. Keeps a reference to `mesh`, which must
// outlive it and pass validateMesh. Immutable: queries are const and
// thread-safe.
class PathTracer {
 public:
  explicit PathTracer(const Mesh& mesh);
  ~PathTracer();
  PathTracer(const PathTracer&) = delete;
  PathTracer& operator=(const PathTracer&) = delete;

  // The path from `source` to `target` given `field`, a per-vertex distance
  // from the source (HeatSolver::distance of {source}); nullopt when the
  // target's face or vertex is unreachable (+inf in the field). Precondition:
  // both are valid for the mesh (HeatSolver::checkSources).
  std::optional<GeodesicPath> path(std::span<const double> field, const Source& source,
                                   const Source& target) const;

  // path() for every target, on up to `threads` threads (0: every core).
  // `poll`, when set, is called before each target's trace on the thread
  // tracing it (so from several threads at once); an exception it throws
  // ends the run and is rethrown once every thread has stopped. A caller
  // bounds a request's time so.
  std::vector<std::optional<GeodesicPath>> paths(std::span<const double> field,
                                                 const Source& source,
                                                 std::span<const Source> targets,
                                                 unsigned threads = 1,
                                                 const std::function<void()>& poll = {}) const;

  // Bytes of the topology arrays (the mesh is referenced, not copied).
  std::size_t bytesHeld() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Paths from `source` to each of `targets` on the solver's input mesh: one
// distance query for all of them, then a trace per target (on
// options.threads threads) with the solver's cached tracer
// (HeatSolver::pathTracer). Throws Error(kInvalidInput) for an empty target
// list and as HeatSolver::distance does for a bad source or target.
std::vector<std::optional<GeodesicPath>> geodesicPaths(const HeatSolver& solver,
                                                       const Source& source,
                                                       std::span<const Source> targets,
                                                       const QueryOptions& options = {});

}  // namespace heatgeo::core
