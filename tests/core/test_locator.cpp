// SurfaceLocator against a brute-force loop over every face, with its own
// point-triangle distance (projection to the plane, else the closest edge),
// and positions as sources against the surface points they snap to.
#include <gtest/gtest.h>
#include <immintrin.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <random>
#include <vector>

#include "heatgeo/error.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/surface_locator.h"
#include "test_support.h"

namespace heatgeo {
namespace {

using core::Mesh;
using core::Vec3;

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

double segmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = sub(b, a);
  const double len2 = dot(ab, ab);
  const double s = len2 > 0 ? std::clamp(dot(sub(p, a), ab) / len2, 0.0, 1.0) : 0.0;
  return test::distance3(p, {a[0] + s * ab[0], a[1] + s * ab[1], a[2] + s * ab[2]});
}

// The distance from p to triangle abc: to its plane where p projects inside
// (all three edge normals agree), else to the nearest edge.
double triangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = cross(sub(b, a), sub(c, a));
  const double n2 = dot(n, n);
  if (n2 > 0) {
    const double h = dot(sub(p, a), n) / n2;
    const Vec3 q{p[0] - h * n[0], p[1] - h * n[1], p[2] - h * n[2]};
    const bool inside = dot(cross(sub(b, a), sub(q, a)), n) >= 0 &&
                        dot(cross(sub(c, b), sub(q, b)), n) >= 0 &&
                        dot(cross(sub(a, c), sub(q, c)), n) >= 0;
    if (inside) return std::abs(h) * std::sqrt(n2);
  }
  return std::min({segmentDistance(p, a, b), segmentDistance(p, b, c), segmentDistance(p, c, a)});
}

double bruteForce(const Mesh& mesh, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& f : mesh.faces) {
    best = std::min(
        best, triangleDistance(p, mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]));
  }
  return best;
}

// Query points: random in and around the bounding box (three times its
// size), every 7th vertex, edge midpoints, points pushed off faces along
// their normal, and a few far away.
std::vector<Vec3> queryPoints(const Mesh& mesh, std::size_t random_count) {
  const core::BoundingBox box = core::boundingBox(mesh);
  std::mt19937 rng(7);
  std::vector<Vec3> points;
  for (std::size_t i = 0; i < random_count; ++i) {
    Vec3 p;
    for (int k = 0; k < 3; ++k) {
      const double span = box.max[k] - box.min[k];
      p[k] = std::uniform_real_distribution<double>(box.min[k] - span, box.max[k] + span)(rng);
    }
    points.push_back(p);
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); v += 7) points.push_back(mesh.vertices[v]);
  for (std::size_t f = 0; f < mesh.faces.size(); f += 11) {
    const auto& t = mesh.faces[f];
    const Vec3& a = mesh.vertices[t[0]];
    const Vec3& b = mesh.vertices[t[1]];
    const Vec3& c = mesh.vertices[t[2]];
    points.push_back({(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2});
    const Vec3 n = cross(sub(b, a), sub(c, a));
    const double len = std::sqrt(dot(n, n));
    if (len == 0) continue;
    const double off = (f % 2 ? 0.01 : -0.003) * test::distance3(box.min, box.max) / len;
    points.push_back({(a[0] + b[0] + c[0]) / 3 + off * n[0], (a[1] + b[1] + c[1]) / 3 + off * n[1],
                      (a[2] + b[2] + c[2]) / 3 + off * n[2]});
  }
  const double far = 1e4 * test::distance3(box.min, box.max);
  points.push_back({far, 0, 0});
  points.push_back({-far, far, 3 * far});
  return points;
}

void expectExact(const Mesh& mesh, const std::vector<Vec3>& points) {
  const core::SurfaceLocator locator(mesh, 1);
  const core::BoundingBox box = core::boundingBox(mesh);
  const double scale = test::distance3(box.min, box.max);
  // Round-off of coordinate differences grows with the coordinates' size.
  double magnitude = 0;
  for (int k = 0; k < 3; ++k)
    magnitude = std::max({magnitude, std::abs(box.min[k]), std::abs(box.max[k])});
  const auto found = locator.closest(points, 1);
  ASSERT_EQ(found.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const core::ClosestPoint& c = found[i];
    const double truth = bruteForce(mesh, points[i]);
    const double tol = 1e-12 * (scale + truth) + 1e-15 * magnitude;
    EXPECT_NEAR(c.distance, truth, tol) << "point " << i;
    EXPECT_NEAR(test::distance3(c.xyz, points[i]), c.distance, tol) << "point " << i;
    ASSERT_LT(c.point.face, mesh.faces.size());
    const auto& w = c.point.bary;
    EXPECT_TRUE(w[0] >= 0 && w[1] >= 0 && w[2] >= 0) << "point " << i;
    EXPECT_NEAR(w[0] + w[1] + w[2], 1.0, 1e-12);
    // The reported face holds the point: its own distance is the best.
    const auto& f = mesh.faces[c.point.face];
    EXPECT_NEAR(
        triangleDistance(points[i], mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]),
        truth, tol);
  }
}

TEST(SurfaceLocator, MatchesBruteForceOnGeneratedMeshes) {
  expectExact(core::icosphere(4), queryPoints(core::icosphere(4), 400));  // 5120 faces
  const Mesh square = core::irregularSquare(50, 2.0, 0.3, 3);             // 5000 faces
  expectExact(square, queryPoints(square, 400));
  const Mesh torus = core::torus(60, 40, 1.0, 0.3);  // 4800 faces
  expectExact(torus, queryPoints(torus, 400));
}

TEST(SurfaceLocator, MatchesBruteForceOnDegenerateFaces) {
  const Mesh mesh = test::degenerateSliverGrid();
  expectExact(mesh, queryPoints(mesh, 400));
}

TEST(SurfaceLocator, MatchesBruteForceOnACgalDemoMesh) {
  const Mesh mesh =
      core::readMeshFile(std::filesystem::path(HEATGEO_MESH_DIR) / "elephant.off").mesh;
  ASSERT_GT(mesh.faces.size(), 5000u);
  expectExact(mesh, queryPoints(mesh, 400));
}

TEST(SurfaceLocator, FarFromTheOriginKeepsPrecision) {
  // A mesh far from the origin: single-precision bounds about 1e6 away
  // would be coarse without the locator's recentering.
  Mesh mesh = core::torus(40, 20, 1.0, 0.3);
  for (Vec3& v : mesh.vertices) v[0] += 1e6, v[1] -= 3e6;
  expectExact(mesh, queryPoints(mesh, 200));
}

TEST(SurfaceLocator, ThreadsGiveTheSameAnswers) {
  const Mesh mesh = core::icosphere(4);
  const core::SurfaceLocator locator(mesh, 2);
  const auto points = queryPoints(mesh, 2000);
  const auto one = locator.closest(points, 1);
  const auto two = locator.closest(points, 2);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(one[i].point.face, two[i].point.face);
    EXPECT_EQ(one[i].distance, two[i].distance);
  }
}

TEST(SurfaceLocator, RejectsNonFiniteAndHugeCoordinates) {
  const Mesh mesh = core::icosphere(2);
  const core::SurfaceLocator locator(mesh);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Vec3& p : {Vec3{nan, 0, 0}, Vec3{0, inf, 0}, Vec3{0, 0, 1e31}}) {
    try {
      (void)locator.closest(p);
      ADD_FAILURE() << "accepted a bad point";
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kInvalidInput);
    }
  }
  EXPECT_GT(locator.bytesHeld(), mesh.vertices.size() * 3 * sizeof(float));
}

TEST(SurfaceLocator, LeavesProcessWideStateAlone) {
  // TBB's process-wide thread cap (what Embree's "threads=" would set) and
  // this thread's floating-point control word, before and after a build on
  // two threads and a query.
  using tbb::global_control;
  const std::size_t cap = global_control::active_value(global_control::max_allowed_parallelism);
  const unsigned csr = _mm_getcsr();
  {
    const Mesh mesh = core::icosphere(4);
    const core::SurfaceLocator locator(mesh, 2);
    (void)locator.closest(Vec3{0.1, 0.2, 3.0});
    EXPECT_EQ(global_control::active_value(global_control::max_allowed_parallelism), cap);
    EXPECT_EQ(_mm_getcsr(), csr);
  }
  EXPECT_EQ(global_control::active_value(global_control::max_allowed_parallelism), cap);
  EXPECT_EQ(_mm_getcsr(), csr);
}

TEST(HeatSolverPositions, EqualTheSurfacePointsTheySnapTo) {
  const Mesh mesh = core::torus(40, 20, 1.0, 0.3);
  const auto solver = core::HeatSolver::prepare(mesh);
  const std::vector<Vec3> points{{1.5, 0.1, 0.2}, {0.0, 1.0, 0.31}, {-0.4, -0.5, -0.05}};
  const auto nearest = solver->nearest(points);
  std::vector<core::Source> as_positions, as_points;
  for (std::size_t i = 0; i < points.size(); ++i) {
    as_positions.push_back(core::Source::atPosition(points[i]));
    as_points.push_back(core::Source::atPoint(nearest[i].point.face, nearest[i].point.bary));
    EXPECT_NEAR(nearest[i].distance, bruteForce(mesh, points[i]), 1e-12);
  }
  // One set of several, and a batch of one-source sets.
  EXPECT_EQ(solver->distance(as_positions), solver->distance(as_points));
  std::vector<std::vector<core::Source>> sets_pos, sets_pt;
  for (std::size_t i = 0; i < points.size(); ++i) {
    sets_pos.push_back({as_positions[i], core::Source::atVertex(3)});
    sets_pt.push_back({as_points[i], core::Source::atVertex(3)});
  }
  EXPECT_EQ(solver->distanceBatch(sets_pos), solver->distanceBatch(sets_pt));
  const auto resolved = solver->resolve(as_positions);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(resolved[i].kind, core::Source::Kind::kPoint);
    EXPECT_EQ(resolved[i].point.face, nearest[i].point.face);
  }
  EXPECT_GT(solver->stats().locator_ms, 0.0);
}

TEST(HeatSolverPositions, NonFinitePositionIsInvalidInput) {
  const auto solver = core::HeatSolver::prepare(core::icosphere(2));
  const std::vector<core::Source> bad{
      core::Source::atPosition({0, std::numeric_limits<double>::quiet_NaN(), 0})};
  for (int call = 0; call < 2; ++call) {
    try {
      if (call == 0)
        solver->checkSources(bad);
      else
        (void)solver->distance(bad);
      ADD_FAILURE() << "accepted a NaN position";
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kInvalidInput);
    }
  }
}

TEST(HeatSolverPositions, LocatorIsCountedInBytesHeld) {
  const Mesh mesh = core::icosphere(4);
  const auto solver = core::HeatSolver::prepare(mesh);
  const core::SurfaceLocator alone(mesh);
  EXPECT_GT(alone.bytesHeld(), 0u);
  EXPECT_GT(solver->bytesHeld(), alone.bytesHeld() + mesh.vertices.size() * sizeof(Vec3));
}

}  // namespace
}  // namespace heatgeo
