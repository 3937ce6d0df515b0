// makeReport: counts carried from the reader, geometry computed by hand here.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "heatgeo/generators.h"
#include "heatgeo/io.h"
#include "heatgeo/report.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

TEST(Report, HandMadeMesh) {
  // A unit square of two triangles plus a collinear sliver (0, 1, 4).
  Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}, {0, 4, 1}};
  ReadStats stats;
  stats.format = MeshFormat::kStl;
  stats.welded_vertices = 5;
  stats.dropped_faces = 2;
  stats.polygons_triangulated = 1;
  const MeshReport r = makeReport(m, stats);
  EXPECT_EQ(r.format, MeshFormat::kStl);
  EXPECT_EQ(r.vertices, 5u);
  EXPECT_EQ(r.faces, 3u);
  EXPECT_EQ(r.welded_vertices, 5u);
  EXPECT_EQ(r.dropped_faces, 2u);
  EXPECT_EQ(r.polygons_triangulated, 1u);
  EXPECT_EQ(r.degenerate_faces, 1u);
  EXPECT_EQ(r.bbox_min, (Vec3{0, 0, 0}));
  EXPECT_EQ(r.bbox_max, (Vec3{2, 1, 0}));
  // Unique edges: 01 12 20 23 30 (four of length 1, one of sqrt 2), 04 (2), 41 (1).
  EXPECT_NEAR(r.mean_edge_length, (5.0 + std::sqrt(2.0) + 2.0) / 7.0, 1e-15);
  EXPECT_EQ(r.topology.components, 1u);
}

TEST(Report, DegenerateTestIsScaleInvariantAndCountsCoincidentCorners) {
  Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0},    {5, 5, 5}, {5, 5, 5},
                {5, 5, 5}, {0, 0, 1}, {1e-7, 0, 1}, {3, 0, 1}};
  m.faces = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};  // good, a point, a needle of zero area
  for (double scale : {1.0, 1e-9, 1e9}) {
    Mesh s = m;
    for (Vec3& v : s.vertices)
      for (double& c : v) c *= scale;
    EXPECT_EQ(makeReport(s).degenerate_faces, 2u) << scale;
  }
  // A thin but honest triangle is not degenerate: area/longest² = 1e-6/2.
  Mesh thin;
  thin.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, 1e-6, 0}};
  thin.faces = {{0, 1, 2}};
  EXPECT_EQ(makeReport(thin).degenerate_faces, 0u);
}

TEST(Report, IcosphereMatchesAnIndependentComputation) {
  const Mesh m = icosphere(2);
  const MeshReport r = makeReport(m);
  EXPECT_EQ(r.vertices, 162u);
  EXPECT_EQ(r.faces, 320u);
  EXPECT_EQ(r.degenerate_faces, 0u);
  EXPECT_EQ(r.topology.boundary_edges, 0u);
  EXPECT_EQ(r.topology.components, 1u);
  std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (const Triangle& f : m.faces)
    for (int k = 0; k < 3; ++k) edges.insert(std::minmax(f[k], f[(k + 1) % 3]));
  EXPECT_EQ(edges.size(), 480u);  // E = 3F/2 on a closed mesh
  double sum = 0;
  for (auto [a, b] : edges) {
    const Vec3 &p = m.vertices[a], &q = m.vertices[b];
    sum += std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
  }
  EXPECT_NEAR(r.mean_edge_length, sum / 480.0, 1e-12);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r.bbox_min[k], -1.0, 1e-12);
    EXPECT_NEAR(r.bbox_max[k], 1.0, 1e-12);
  }
}

TEST(Report, RealMeshes) {
  const std::string dir = HEATGEO_MESH_DIR;
  ReadResult cube = readMeshFile(dir + "/cube_quad.off");
  MeshReport r = makeReport(cube.mesh, cube.stats);
  EXPECT_EQ(r.format, MeshFormat::kOff);
  EXPECT_EQ(r.polygons_triangulated, 6u);
  EXPECT_EQ(r.bbox_min, (Vec3{-1, -1, -1}));
  EXPECT_EQ(r.bbox_max, (Vec3{1, 1, 1}));
  // 12 cube edges of length 2 and 6 face diagonals of length 2·sqrt 2.
  EXPECT_NEAR(r.mean_edge_length, (12 * 2.0 + 6 * 2 * std::sqrt(2.0)) / 18, 1e-12);
  EXPECT_EQ(r.topology.boundary_edges, 0u);
  EXPECT_EQ(r.topology.components, 1u);

  ReadResult holes = readMeshFile(dir + "/elephant-with-holes.off");
  r = makeReport(holes.mesh, holes.stats);
  EXPECT_GT(r.topology.boundary_loops, 0u);
  EXPECT_GT(r.topology.boundary_edges, 0u);

  ReadResult blobby = readMeshFile(dir + "/blobby_3cc.off");
  EXPECT_EQ(makeReport(blobby.mesh).topology.components, 3u);  // "3cc": three components
}

TEST(Report, RejectsAnInvalidMesh) {
  Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}};
  m.faces = {{0, 1, 2}};
  testing::expectError([&] { makeReport(m); }, ErrorCode::kInvalidMesh, "vertex 2");
}

}  // namespace
}  // namespace heatgeo::core
