// HeatSolver::distanceTable against the fields it samples: every row equals
// distanceBatch's field read at the targets (vertices, surface points,
// positions) and single queries to round-off, unreachable targets are +inf,
// and the table is nearly symmetric (d(a, b) ≈ d(b, a)).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "heatgeo/error.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"

namespace {

using heatgeo::core::HeatSolver;
using heatgeo::core::Mesh;
using heatgeo::core::Source;

// Targets of every kind on the first component's faces, and one vertex of
// the second component (unreachable from sources on the first).
std::vector<Source> mixedTargets(const Mesh& mesh, std::uint32_t first_faces,
                                 std::uint32_t other_vertex) {
  std::vector<Source> targets;
  for (std::uint32_t v = 0; v < 40; ++v) targets.push_back(Source::atVertex(v * 97 % other_vertex));
  for (std::uint32_t f = 0; f < 20; ++f) {
    targets.push_back(Source::atPoint(f * 131 % first_faces, {0.2, 0.3, 0.5}));
  }
  targets.push_back(Source::atPoint(7, {0.0, 0.4, 0.6}));  // on an edge: a zero weight
  const auto& t = mesh.faces[11];
  heatgeo::core::Vec3 p{};
  for (int k = 0; k < 3; ++k) {
    p[k] = (mesh.vertices[t[0]][k] + mesh.vertices[t[1]][k] + mesh.vertices[t[2]][k]) / 3 * 1.01;
  }
  targets.push_back(Source::atPosition(p));  // just off the surface
  targets.push_back(Source::atVertex(other_vertex));
  return targets;
}

// Each row of the table is distanceBatch's field read off at the targets as
// evaluate() reads it, bit for bit, and a single query's to round-off.
void checkTable(const Mesh& mesh, std::uint32_t first_faces, std::uint32_t other_vertex,
                unsigned threads) {
  heatgeo::core::PrepareOptions options;
  options.threads = threads;
  const auto solver = HeatSolver::prepare(mesh, options);
  std::vector<std::vector<Source>> sets;
  for (std::uint32_t i = 0; i < 19; ++i) sets.push_back({Source::atVertex(i * 211 % other_vertex)});
  sets.push_back({Source::atPoint(3, {0.5, 0.25, 0.25})});
  sets.push_back({Source::atVertex(2), Source::atVertex(other_vertex / 2)});  // two sources
  const std::vector<Source> targets = mixedTargets(mesh, first_faces, other_vertex);
  const std::vector<Source> snapped = solver->resolve(targets);

  const std::vector<double> table = solver->distanceTable(sets, targets, {.threads = threads});
  ASSERT_EQ(table.size(), sets.size() * targets.size());
  const auto fields = solver->distanceBatch(sets, {.threads = threads});
  for (std::size_t r = 0; r < sets.size(); ++r) {
    const std::vector<double> single = solver->distance(sets[r], {.threads = threads});
    for (std::size_t c = 0; c < targets.size(); ++c) {
      const Source& t = snapped[c];
      const double want = t.kind == Source::Kind::kVertex ? fields[r][t.vertex]
                                                          : solver->evaluate(fields[r], t.point);
      const double got = table[r * targets.size() + c];
      EXPECT_EQ(got, want) << "row " << r << " target " << c;
      const double alone = t.kind == Source::Kind::kVertex ? single[t.vertex]
                                                           : solver->evaluate(single, t.point);
      if (std::isinf(alone)) {
        EXPECT_TRUE(std::isinf(got)) << "row " << r << " target " << c;
      } else {
        EXPECT_NEAR(got, alone, 1e-9 * (1 + alone)) << "row " << r << " target " << c;
      }
    }
    EXPECT_TRUE(std::isinf(table[r * targets.size() + targets.size() - 1]))
        << "row " << r << ": the other component's vertex is unreachable";
  }
}

Mesh twoComponents(int level, std::uint32_t& first_faces, std::uint32_t& first_vertices) {
  const Mesh sphere = heatgeo::core::icosphere(level);
  first_faces = static_cast<std::uint32_t>(sphere.faces.size());
  first_vertices = static_cast<std::uint32_t>(sphere.vertices.size());
  return heatgeo::core::concatenate(sphere, heatgeo::core::torus(24, 12));
}

TEST(DistanceTable, SmallMeshMatchesFields) {
  std::uint32_t faces = 0, vertices = 0;
  const Mesh mesh = twoComponents(3, faces, vertices);
  checkTable(mesh, faces, vertices, 1);
  checkTable(mesh, faces, vertices, 2);
}

// Above the by-rows solve's threshold (its interleaved φ) and with chunks
// side by side.
TEST(DistanceTable, LargeMeshMatchesFields) {
  std::uint32_t faces = 0, vertices = 0;
  const Mesh mesh = twoComponents(6, faces, vertices);
  checkTable(mesh, faces, vertices, 2);
}

TEST(DistanceTable, NearlySymmetric) {
  const auto solver = HeatSolver::prepare(heatgeo::core::icosphere(4), {});
  std::vector<std::vector<Source>> sets;
  std::vector<Source> targets;
  for (std::uint32_t i = 0; i < 24; ++i) {
    sets.push_back({Source::atVertex(i * 101)});
    targets.push_back(Source::atVertex(i * 101));
  }
  const std::vector<double> t = solver->distanceTable(sets, targets);
  const std::size_t n = targets.size();
  for (std::size_t a = 0; a < n; ++a) {
    EXPECT_EQ(t[a * n + a], 0.0);
    for (std::size_t b = a + 1; b < n; ++b) {
      // The heat method is not exactly symmetric; on the unit sphere its
      // error is well under 1% of the largest distance, pi.
      EXPECT_NEAR(t[a * n + b], t[b * n + a], 0.02) << a << ", " << b;
    }
  }
}

TEST(DistanceTable, EmptyAndBadInput) {
  const auto solver = HeatSolver::prepare(heatgeo::core::icosphere(2), {});
  const std::vector<Source> targets{Source::atVertex(0)};
  const std::vector<std::vector<Source>> no_sets;
  EXPECT_TRUE(solver->distanceTable(no_sets, targets).empty());
  const std::vector<std::vector<Source>> sets{{Source::atVertex(1)}};
  const std::vector<Source> no_targets;
  EXPECT_TRUE(solver->distanceTable(sets, no_targets).empty());
  const std::vector<std::vector<Source>> empty_set{{}};
  EXPECT_THROW((void)solver->distanceTable(empty_set, targets), heatgeo::core::Error);
  const std::vector<Source> bad{Source::atVertex(1u << 30)};
  EXPECT_THROW((void)solver->distanceTable(sets, bad), heatgeo::core::Error);
  const std::vector<Source> nan{
      Source::atPosition({std::numeric_limits<double>::quiet_NaN(), 0, 0})};
  EXPECT_THROW((void)solver->distanceTable(sets, nan), heatgeo::core::Error);
}

}  // namespace
