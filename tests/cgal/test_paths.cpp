// Geodesic path lengths against CGAL's exact polyhedral distances
// (Surface_mesh_shortest_path) on the real meshes of libcgal-demo: a path is
// a curve on the surface, so it is never shorter than the exact distance
// (beyond round-off); every segment lies on one face (path_checks.h). Every
// path is within 0.5% of exact, traced on the heat method's distances (the
// candidates' corridor checked on exact distances: docs/algorithm.md#paths)
// and on exact ones ("method": "exact").
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "../core/path_checks.h"
#include "exact_geodesics.h"
#include "heatgeo/exact_geodesics.h"
#include "heatgeo/geodesic_path.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"

namespace {

using heatgeo::cgal_oracle::ExactGeodesics;
using heatgeo::core::geodesicPaths;
using heatgeo::core::HeatSolver;
using heatgeo::core::Mesh;
using heatgeo::core::Source;

constexpr double kTarget = 1.005;       // 0.5% above exact
constexpr double kShortest = 1 - 1e-9;  // round-off

Mesh loadMesh(const std::string& name) {
  return heatgeo::core::readMeshFile(std::filesystem::path(HEATGEO_MESH_DIR) / name).mesh;
}

double meanEdge(const Mesh& m) {
  double sum = 0;
  for (const auto& t : m.faces) sum += heatgeo::test::dist3(m.vertices[t[0]], m.vertices[t[1]]);
  return sum / static_cast<double>(m.faces.size());
}

// Paths from a few sources (vertices and surface points) to vertices spread
// over the mesh, each against the exact distance from its source: traced on
// the heat method's distances, or with `exact_field` on the core's exact
// ones (what "method": "exact" on /path does).
void checkMesh(const std::string& name, bool exact_field = false) {
  const Mesh m = loadMesh(name);
  const auto solver = HeatSolver::prepare(m);
  ExactGeodesics exact(m);
  const double h = meanEdge(m);
  std::vector<Source> sources;
  for (int i = 0; i < 3; ++i) {
    sources.push_back(Source::atVertex(static_cast<std::uint32_t>(i * m.numVertices() / 3 + 1)));
    sources.push_back(Source::atPoint(static_cast<std::uint32_t>((2 * i + 1) * m.numFaces() / 6),
                                      {0.2, 0.5, 0.3}));
  }
  std::vector<Source> targets;
  for (std::size_t v = 0; v < m.numVertices();
       v += std::max<std::size_t>(1, m.numVertices() / 60)) {
    targets.push_back(Source::atVertex(static_cast<std::uint32_t>(v)));
  }
  double worst = 0, sum = 0;
  std::size_t compared = 0, over = 0;
  for (const Source& s : sources) {
    const std::vector<double> truth = exact.distances(std::span<const Source>(&s, 1));
    const auto paths =
        exact_field ? heatgeo::core::PathTracer(m).paths(
                          heatgeo::core::ExactGeodesics(m).distance(std::span<const Source>(&s, 1)),
                          s, targets)
                    : geodesicPaths(*solver, s, targets);
    const heatgeo::core::Vec3 from =
        s.kind == Source::Kind::kVertex ? m.vertices[s.vertex] : heatgeo::test::at(m, s.point);
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const double e = truth[targets[k].vertex];
      if (!std::isfinite(e)) {
        EXPECT_FALSE(paths[k].has_value());
        continue;
      }
      ASSERT_TRUE(paths[k].has_value()) << name << " target " << targets[k].vertex;
      heatgeo::test::expectValidPath(m, *paths[k], from, m.vertices[targets[k].vertex], h);
      if (e < 1e-9 * h) continue;
      const double ratio = paths[k]->length / e;
      EXPECT_GE(ratio, kShortest) << name << " target " << targets[k].vertex;
      EXPECT_LE(ratio, kTarget) << name << " target " << targets[k].vertex;
      if (ratio > kTarget) ++over;
      worst = std::max(worst, ratio - 1);
      sum += ratio - 1;
      ++compared;
    }
  }
  std::printf("%s%s: %zu paths, mean excess %.2e, max excess %.2e, %zu over 0.5%%\n", name.c_str(),
              exact_field ? " (exact field)" : "", compared, sum / static_cast<double>(compared),
              worst, over);
}

TEST(PathsVsExact, Elephant) {
  checkMesh("elephant.off");
}
TEST(PathsVsExact, Fandisk) {
  checkMesh("fandisk.off");
}
TEST(PathsVsExact, ElephantWithHoles) {
  checkMesh("elephant-with-holes.off");
}
TEST(PathsVsExact, Sphere966) {
  checkMesh("sphere966.off");
}
TEST(PathsVsExact, Cow) {
  checkMesh("cow.off");
}
TEST(PathsVsExact, OnExactDistances) {
  for (const char* name :
       {"elephant.off", "fandisk.off", "elephant-with-holes.off", "sphere966.off", "cow.off"}) {
    checkMesh(name, true);
  }
}

}  // namespace
