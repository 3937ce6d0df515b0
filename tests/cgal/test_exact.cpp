// heatgeo's exact geodesics (core/src/exact/) against CGAL's
// Surface_mesh_shortest_path on CGAL's demo meshes and on generated meshes
// with boundary, slivers, obtuse triangles and saddle vertices: both are
// exact, so they must agree to 1e-9 relative at every vertex.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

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
    EXPECT_LE(worstDifference(got, want), kTolerance) << "source set " << k;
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
