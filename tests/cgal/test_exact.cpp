// heatgeo's exact geodesics (core/src/exact/) against CGAL's
// Surface_mesh_shortest_path on CGAL's demo meshes and on generated meshes
// with boundary, slivers, obtuse triangles and saddle vertices: both are
// exact, so they must agree to 1e-9 relative at every vertex.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <limits>
#include <string>
#include <vector>

#include "../core/exact_meshes.h"
#include "exact_geodesics.h"
#include "heatgeo/exact_geodesics.h"
#include "heatgeo/generators.h"
#include "heatgeo/io.h"
#include "heatgeo/mesh.h"

namespace {

using heatgeo::core::ExactStats;
using heatgeo::core::Mesh;
using heatgeo::core::Source;
using Oracle = heatgeo::cgal_oracle::ExactGeodesics;
using Ours = heatgeo::core::ExactGeodesics;

constexpr double kTolerance = 1e-9;

Mesh loadMesh(const std::string& name) {
  return heatgeo::core::readMeshFile(std::filesystem::path(HEATGEO_MESH_DIR) / name).mesh;
}

// The largest relative difference over all vertices (absolute below a
// distance of 1e-3 of the largest, where relative means little); both
// infinite counts as equal.
double worstDifference(const std::vector<double>& a, const std::vector<double>& e) {
  double scale = 0;
  for (double x : e) {
    if (std::isfinite(x)) scale = std::max(scale, x);
  }
  double worst = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (std::isinf(e[i]) || std::isinf(a[i])) {
      if (std::isinf(e[i]) != std::isinf(a[i]) || std::isnan(a[i])) return std::numeric_limits<double>::infinity();
      continue;
    }
    worst = std::max(worst, std::abs(a[i] - e[i]) / std::max(e[i], 1e-3 * scale));
  }
  return worst;
}

void expectMatchesCgal(const Mesh& mesh, const std::vector<std::vector<Source>>& sets) {
  Ours ours(mesh);
  Oracle oracle(mesh);
  for (std::size_t k = 0; k < sets.size(); ++k) {
    ExactStats stats;
    const std::vector<double> got = ours.distance(sets[k], {}, &stats);
    const std::vector<double> want = oracle.distances(sets[k]);
    ASSERT_EQ(got.size(), want.size());
    EXPECT_TRUE(std::none_of(got.begin(), got.end(), [](double x) { return std::isnan(x); }));
    const double worst = worstDifference(got, want);
    EXPECT_LE(worst, kTolerance) << "source set " << k;
    // Not a vacuous comparison: most vertices are reached and compared.
    const auto finite = std::count_if(want.begin(), want.end(), [](double x) { return x > 0 && std::isfinite(x); });
    EXPECT_GT(finite, static_cast<std::ptrdiff_t>(want.size() / 4)) << "source set " << k;
    std::printf("  set %zu: %zu vertices, %td compared, largest relative difference %.3g, %zu windows\n",
                k, want.size(), finite, worst, stats.windows_propagated);
  }
}

std::vector<Source> vertices(std::initializer_list<std::uint32_t> vs) {
  std::vector<Source> out;
  for (std::uint32_t v : vs) out.push_back(Source::atVertex(v));
  return out;
}

}  // namespace

TEST(ExactVsCgal, ElephantVertexSources) {
  const Mesh mesh = loadMesh("elephant.off");
  const auto n = static_cast<std::uint32_t>(mesh.numVertices());
  expectMatchesCgal(mesh, {vertices({0}), vertices({n / 2}), vertices({n / 3, 2 * n / 3}),
                           vertices({1, n / 4, n - 1})});
}

TEST(ExactVsCgal, ElephantSurfacePoints) {
  const Mesh mesh = loadMesh("elephant.off");
  const auto nf = static_cast<std::uint32_t>(mesh.numFaces());
  expectMatchesCgal(mesh, {{Source::atPoint(7, {0.2, 0.3, 0.5})},
                           {Source::atPoint(nf / 2, {0.5, 0.5, 0.0})},  // on an edge
                           {Source::atPoint(nf / 3, {0.6, 0.1, 0.3}), Source::atVertex(5)}});
}

TEST(ExactVsCgal, FandiskCreases) {
  const Mesh mesh = loadMesh("fandisk.off");
  const auto n = static_cast<std::uint32_t>(mesh.numVertices());
  expectMatchesCgal(mesh, {vertices({n / 5}), vertices({0, n / 2, n - 1})});
}

TEST(ExactVsCgal, BoundaryHoles) {
  // Boundary vertices are pseudo-sources; geodesics wrap around the holes.
  const Mesh mesh = loadMesh("elephant-with-holes.off");
  const auto n = static_cast<std::uint32_t>(mesh.numVertices());
  expectMatchesCgal(mesh, {vertices({n / 3}), {Source::atPoint(11, {0.1, 0.8, 0.1})}});
}

TEST(ExactVsCgal, FlatGridWithHoles) {
  // A nonconvex flat domain: paths bend at the holes' corners.
  const Mesh grid = heatgeo::core::grid(24, 24);
  Mesh mesh;
  mesh.vertices = grid.vertices;
  for (std::size_t f = 0; f < grid.numFaces(); ++f) {
    const std::size_t cell = f / 2, x = cell % 24, y = cell / 24;
    const bool hole = (x >= 5 && x < 9 && y >= 3 && y < 18) || (x >= 14 && x < 20 && y >= 8);
    if (!hole) mesh.faces.push_back(grid.faces[f]);
  }
  expectMatchesCgal(mesh, {vertices({0}), vertices({24, 600}), {Source::atPoint(3, {1, 2, 3})}});
}

TEST(ExactVsCgal, SliversAndObtuseTriangles) {
  const Mesh mesh = heatgeo::core::addSlivers(loadMesh("elephant.off"), 0.5, 7);
  const auto n = static_cast<std::uint32_t>(mesh.numVertices());
  expectMatchesCgal(mesh, {vertices({n / 7}), {Source::atPoint(100, {0.05, 0.9, 0.05})}});
}

TEST(ExactVsCgal, NonconvexPolyhedronSaddles) {
  // The L-shaped prism and a cube with a notch cut out of one edge: saddle
  // vertices along the reflex edges.
  const Mesh prism = heatgeo::core::subdivide(heatgeo::core::subdivide(heatgeo::test::lPrism()));
  expectMatchesCgal(prism, {vertices({0}), vertices({5, 40}), {Source::atPoint(17, {1, 1, 1})}});
  std::set<heatgeo::test::Cell> notched;
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y)
      for (int z = 0; z < 3; ++z)
        if (!(x == 2 && z == 2)) notched.insert({x, y, z});
  const Mesh notch = heatgeo::core::subdivide(heatgeo::test::voxelSurface(notched, 0.5));
  expectMatchesCgal(notch, {vertices({3}), vertices({1, 77, 150})});
}

TEST(ExactVsCgal, SeveralComponents) {
  const Mesh mesh = loadMesh("blobby_3cc.off");
  expectMatchesCgal(mesh, {vertices({0}), {Source::atPoint(50, {0.3, 0.3, 0.4})}});
}

TEST(ExactVsCgal, NearlyFlatSaddles) {
  // A plate with shallow bumps and dips: many interior vertices are saddles
  // whose angle sum exceeds 2π only a little, so geodesics graze them from
  // every direction and each emits only into its narrow cone.
  Mesh mesh = heatgeo::core::irregularSquare(40, 1.0, 0.3, 5);
  for (auto& p : mesh.vertices) {
    p[2] = 0.02 * std::sin(13 * p[0]) * std::sin(11 * p[1]) +
           0.004 * std::sin(41 * p[0] + 29 * p[1]);
  }
  const auto n = static_cast<std::uint32_t>(mesh.numVertices());
  expectMatchesCgal(mesh, {vertices({n / 2 + 20}), vertices({3, n - 5}),
                           {Source::atPoint(700, {0.2, 0.3, 0.5})}});
  // The torus' inner half is all saddles of large excess.
  const Mesh torus = heatgeo::core::torus(48, 24, 1.0, 0.4);
  expectMatchesCgal(torus, {vertices({0}), vertices({30, 600})});
}
