// Point clouds: a Mesh with vertices and no faces. The heat method runs on
// the point-cloud Laplacian of Sharp & Crane, "A Laplacian for Nonmanifold
// Triangle Meshes", SGP 2020, Sec. 5: each point's k nearest neighbours
// give a tangent plane (PCA), the neighbours projected onto it a planar
// Delaunay triangulation, and that triangulation's triangles at the point
// the point's local triangles. Their union is a triangle soup over the
// points, nonmanifold everywhere, whose tufted Laplacian (tufted.h) is the
// cloud's. Before that, each point is moved onto a quadratic fit of its
// neighbourhood (fitPointsToSurface), which takes out noise. HeatSolver::
// prepare does all of this for a Mesh without faces.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "heatgeo/mesh.h"

namespace heatgeo::core {

// Checks a point cloud: no faces, at least 3 points, at most 2^32 - 1,
// finite coordinates. Throws Error(kInvalidMesh) naming the first offending
// point (Error(kTooLarge) for the count).
void validatePointCloud(const Mesh& cloud);

// The k nearest neighbours of every point (itself excluded; fewer when the
// cloud has fewer points), by nanoflann's k-d tree: neighbours[i] nearest
// first. `threads`: the budget (0: the hardware's).
std::vector<std::vector<std::uint32_t>> nearestNeighbors(const std::vector<Vec3>& points,
                                                         std::size_t k, unsigned threads = 1);

// The local triangulations' soup (Sec. 5.1): for each point, the triangles
// (point, a, b) of the Delaunay triangulation of its k nearest neighbours
// mapped to its tangent plane (PCA of the nearest
// tuning::kCloudTangentNeighbors) that have the point as a corner (the cell
// of the point in their Voronoi diagram, by clipping). A neighbour is mapped
// along its tangent direction at its 3D distance from the point, not
// orthographically: projection pulls points from across thin parts and
// creases in as false Delaunay neighbours (elephant's vertices as a cloud:
// 5.8% mean relative error projected, 3.5% mapped, k = 30). Neighbours
// within 1e-9 of the k-th neighbour's distance of the point are
// skipped (coincident points get no triangle together). Faces index
// `points`; each triangle appears once, however many of its corners find it.
Mesh localTriangulationSoup(const std::vector<Vec3>& points, std::size_t k, unsigned threads = 1);

// Each point moved along its normal (the tangent frame's) onto the
// weighted least-squares quadratic height field over its
// tuning::kCloudFitNeighbors nearest neighbours: one step of moving least
// squares, which takes out noise across the surface while curved parts keep
// their shape. Points with fewer neighbours, or a degenerate fit, stay put.
std::vector<Vec3> fitPointsToSurface(const std::vector<Vec3>& points, unsigned threads = 1);

// A cloud's local triangulations as HeatSolver::prepare solves on them
// (localTriangulationSoup with tuning::kCloudNeighbors neighbours, on the
// points fitPointsToSurface moved) and the
// number of their connected components. The most expensive step of a
// cloud's preparation that does not depend on PrepareOptions: computed
// once, it serves both the upload's report (makeReport) and the
// preparation (PrepareOptions::cloud).
struct CloudTriangulation {
  Mesh soup;  // its vertices: the cloud's points, fitted (fitPointsToSurface)
  std::size_t components = 0;
  std::uint64_t fingerprint = 0;  // of the cloud's points as given
  // Whether this is the triangulation of `points` (same count and fingerprint).
  bool isOf(const std::vector<Vec3>& points) const;
};
// Checks `cloud` (validatePointCloud, which throws as it says) and
// triangulates it on up to `threads` threads (0: every core); the result
// does not depend on the count.
std::shared_ptr<const CloudTriangulation> triangulateCloud(const Mesh& cloud, unsigned threads = 1);

struct PointSpacing {
  double mean = 0;  // mean distance from a point to its nearest other point
  double min = 0;
  double max = 0;
};
// Nearest-neighbour spacing of a cloud of at least 2 points.
PointSpacing pointSpacing(const std::vector<Vec3>& points, unsigned threads = 1);

}  // namespace heatgeo::core
