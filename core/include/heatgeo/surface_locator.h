// The closest point of a triangle mesh's surface to a point in space.
//
// A bounding volume hierarchy over the faces (Embree 3's BVH and its point
// queries, rtcPointQuery), searched with the exact point-triangle distance
// of Ericson, "Real-Time Collision Detection" (2005), Sec. 5.1.5, in double
// precision on the caller's positions. Embree's bounds are in single
// precision, so the search radius carries a margin of a few single-precision
// units of the mesh's extent: no face that could be closer is pruned, and
// the result is the exact closest point to round-off (docs/nearest.md).
//
// Building uses up to the given number of threads in a TBB arena of its own;
// no process-wide setting (TBB's global control included) is changed. A
// built locator is immutable: queries are const and safe from many threads.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "heatgeo/mesh.h"
#include "heatgeo/surface_point.h"

namespace heatgeo::core {

struct ClosestPoint {
  SurfacePoint point;   // the closest point's face and weights (sum 1)
  Vec3 xyz{0, 0, 0};    // its position
  double distance = 0;  // Euclidean distance from the query point
  // On a point cloud (HeatSolver::nearest), which has no faces: the nearest
  // cloud point's index, and `point` is unused. Unset on a mesh.
  std::optional<std::uint32_t> vertex;
};

class SurfaceLocator {
 public:
  // Indexes `mesh` (which must pass validateMesh and outlive the locator:
  // its positions are read at query time, not copied), building on up to
  // `threads` threads (0: every core). Throws Error(kInternal) if Embree
  // fails.
  explicit SurfaceLocator(const Mesh& mesh, unsigned threads = 1);
  SurfaceLocator(Mesh&&, unsigned = 1) = delete;  // it would outlive its mesh
  ~SurfaceLocator();
  SurfaceLocator(const SurfaceLocator&) = delete;
  SurfaceLocator& operator=(const SurfaceLocator&) = delete;

  // The closest surface point to `query`. Throws Error(kInvalidInput) for a
  // coordinate that is not finite or beyond kMaxCoordinate in magnitude.
  ClosestPoint closest(const Vec3& query) const;
  // closest() of each query, on up to `threads` threads (0: every core).
  std::vector<ClosestPoint> closest(std::span<const Vec3> queries, unsigned threads) const;

  // Bytes held: the BVH (as Embree reports its allocations) and the
  // single-precision vertices and face indices it is built on.
  std::size_t bytesHeld() const;

  // Coordinates beyond this lie outside single precision's range once
  // relative to the mesh; they are rejected rather than searched.
  static constexpr double kMaxCoordinate = 1e30;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The closest point of triangle (a, b, c) to p, as barycentric weights on
// a, b, c (nonnegative, sum 1); degenerate triangles are handled through
// their edges.
std::array<double, 3> closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace heatgeo::core
