// The validation report of a mesh: what the CLI's `info` prints and what the
// server returns on upload.
#pragma once

#include <cstddef>

#include "heatgeo/io.h"
#include "heatgeo/mesh.h"
#include "heatgeo/point_cloud.h"
#include "heatgeo/topology.h"

namespace heatgeo::core {

struct MeshReport {
  MeshFormat format = MeshFormat::kAuto;
  std::size_t vertices = 0;
  std::size_t faces = 0;
  std::size_t welded_vertices = 0;
  std::size_t dropped_faces = 0;     // fewer than 3 distinct vertices, dropped on read
  std::size_t degenerate_faces = 0;  // zero (or numerically zero) area, kept
  std::size_t polygons_triangulated = 0;
  TopologyReport topology;
  Vec3 bbox_min{0, 0, 0};
  Vec3 bbox_max{0, 0, 0};
  double mean_edge_length = 0;  // 0 for a point cloud
  // A point cloud (no faces): its nearest-neighbour spacing, and in
  // topology.components the components of its local triangulations (those
  // the heat method sees; point_cloud.h). Its other topology counts are 0.
  bool point_cloud = false;
  PointSpacing spacing;
};

// A face is degenerate when its area is below this fraction of its longest
// edge squared (so the test is scale-invariant).
inline constexpr double kDegenerateAreaRatio = 1e-12;

// For a mesh (validateMesh) or a point cloud (validatePointCloud). A cloud's
// components come from `cloud` when given (triangulateCloud(mesh), which the
// caller may then hand to HeatSolver::prepare), else from triangulating it
// here, on one thread.
MeshReport makeReport(const Mesh& mesh, const ReadStats& stats = {},
                      const CloudTriangulation* cloud = nullptr);

}  // namespace heatgeo::core
