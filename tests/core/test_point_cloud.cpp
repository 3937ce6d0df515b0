// The point-cloud Laplacian (Sharp & Crane 2020, Sec. 5) under the heat
// method: sphere samples against great-circle distances, plane samples
// against Euclidean ones, separated clouds unreachable, bad clouds refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "heatgeo/error.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/point_cloud.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A Fibonacci spiral: n nearly uniform points on the unit sphere.
Mesh fibonacciSphere(std::size_t n) {
  Mesh cloud;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (static_cast<double>(i) + 0.5) / static_cast<double>(n);
    const double r = std::sqrt(1.0 - z * z), a = golden * static_cast<double>(i);
    cloud.vertices.push_back({r * std::cos(a), r * std::sin(a), z});
  }
  return cloud;
}

// Random points on the unit sphere with density growing 4x from the south
// pole to the north pole (rejection sampling).
Mesh nonuniformSphere(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  Mesh cloud;
  while (cloud.vertices.size() < n) {
    Vec3 p{g(rng), g(rng), g(rng)};
    const double len = test::norm(p);
    if (!(len > 1e-9)) continue;
    for (double& c : p) c /= len;
    if (u(rng) * 4.0 > 1.0 + 1.5 * (p[2] + 1.0)) continue;
    cloud.vertices.push_back(p);
  }
  return cloud;
}

std::vector<double> fromPoint(const Mesh& cloud, std::uint32_t source,
                              PrepareStats* stats = nullptr) {
  const auto solver = HeatSolver::prepare(cloud);
  if (stats) *stats = solver->stats();
  const Source s = Source::atVertex(source);
  return solver->distance(std::span<const Source>(&s, 1));
}

test::ErrorStats sphereError(const Mesh& cloud, std::uint32_t source) {
  const std::vector<double> d = fromPoint(cloud, source);
  std::vector<double> truth(d.size());
  for (std::size_t v = 0; v < d.size(); ++v) {
    EXPECT_TRUE(std::isfinite(d[v])) << v;
    truth[v] = test::greatCircle(cloud.vertices[source], cloud.vertices[v], 1.0);
  }
  return test::compare(d, truth, 0.2);
}

// Tolerances: about 1.2-1.5x what these samples give on the refined cover
// (printed; 1.2% uniform, 0.68% nonuniform, 0.63% plane; with the flips
// alone 1.6%, 2.1% and 1.1%): a regression in the normals, the local
// triangulations, the cover or its refinement shows as a percent or more.
TEST(PointCloud, UniformSphereMatchesGreatCircles) {
  const Mesh cloud = fibonacciSphere(4000);
  PrepareStats stats;
  (void)fromPoint(cloud, 0, &stats);
  EXPECT_EQ(stats.laplacian, LaplacianKind::kTufted);
  EXPECT_GT(stats.inserted_vertices, 4000u);  // refined: under kCloudRefineVertices points
  EXPECT_EQ(stats.boundary_vertices, 0u);
  EXPECT_EQ(stats.components, 1u);
  double worst = 0;
  for (std::uint32_t s : {0u, 1234u, 3999u}) {
    const auto e = sphereError(cloud, s);
    std::printf("uniform sphere, source %u: mean relative %.3f%%\n", s, 100 * e.mean_relative);
    worst = std::max(worst, e.mean_relative);
  }
  EXPECT_LT(worst, 0.015);
}

TEST(PointCloud, NonuniformSphereMatchesGreatCircles) {
  const Mesh cloud = nonuniformSphere(4000, 7);
  double worst = 0;
  for (std::uint32_t s : {0u, 2000u}) {
    const auto e = sphereError(cloud, s);
    std::printf("nonuniform sphere, source %u: mean relative %.3f%%\n", s, 100 * e.mean_relative);
    worst = std::max(worst, e.mean_relative);
  }
  EXPECT_LT(worst, 0.01);
}

TEST(PointCloud, JitteredPlaneMatchesEuclidean) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  Mesh cloud;
  const int n = 50;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      cloud.vertices.push_back({(i + jitter(rng)) / n, (j + jitter(rng)) / n, 0.0});
    }
  }
  const std::uint32_t source = (n / 2) * n + n / 2;  // near the middle
  const std::vector<double> d = fromPoint(cloud, source);
  std::vector<double> truth(d.size());
  for (std::size_t v = 0; v < d.size(); ++v) {
    truth[v] = test::distance3(cloud.vertices[source], cloud.vertices[v]);
  }
  const auto e = test::compare(d, truth, 0.1);
  std::printf("plane: mean relative %.3f%%, max abs %.4f\n", 100 * e.mean_relative, e.max_absolute);
  EXPECT_LT(e.mean_relative, 0.009);
  // The largest errors sit at the square's corners, where Neumann heat
  // bends the gradient: within 4 spacings (0.050 measured).
  EXPECT_LT(e.max_absolute, 0.065);
}

// The surface fit against the sphere it samples: a clean sample stays on
// it (a quadratic fits a sphere's cap to its fourth-order term), noise
// along the normals shrinks (one narrow-weighted step: by about a third),
// and a plane's points stay in their plane exactly.
TEST(PointCloud, SurfaceFitTakesNoiseOffASphere) {
  const Mesh clean = fibonacciSphere(4000);
  const double spacing = pointSpacing(clean.vertices).mean;
  auto offSphere = [](const std::vector<Vec3>& points) {
    double sum = 0;
    for (const Vec3& p : points) sum += std::abs(test::norm(p) - 1.0);
    return sum / static_cast<double>(points.size());
  };
  EXPECT_LT(offSphere(fitPointsToSurface(clean.vertices)), 1e-3 * spacing);

  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1 * spacing);
  std::vector<Vec3> noisy = clean.vertices;
  for (Vec3& p : noisy) {
    const double r = 1.0 + noise(rng);  // along the normal only
    for (double& c : p) c *= r;
  }
  const double before = offSphere(noisy), after = offSphere(fitPointsToSurface(noisy, 2));
  std::printf("mean distance off the sphere: noisy %.4g, fitted %.4g (spacing %.4g)\n", before,
              after, spacing);
  EXPECT_LT(after, 0.8 * before);  // measured: by about a third

  std::vector<Vec3> plane;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 500; ++i) plane.push_back({u(rng), u(rng), 0.25});
  for (const Vec3& p : fitPointsToSurface(plane)) EXPECT_NEAR(p[2], 0.25, 1e-12);
}

TEST(PointCloud, SeparatedCloudsAreUnreachableNeverNan) {
  Mesh cloud = fibonacciSphere(500);
  const std::size_t half = cloud.vertices.size();
  for (std::size_t v = 0; v < half; ++v) {
    const Vec3 p = cloud.vertices[v];
    cloud.vertices.push_back({p[0] + 10, p[1], p[2]});
  }
  PrepareStats stats;
  const std::vector<double> d = fromPoint(cloud, 0, &stats);
  EXPECT_EQ(stats.components, 2u);
  for (std::size_t v = 0; v < d.size(); ++v) {
    ASSERT_FALSE(std::isnan(d[v])) << v;
    if (v < half) {
      EXPECT_TRUE(std::isfinite(d[v])) << v;
    } else {
      EXPECT_TRUE(std::isinf(d[v])) << v;
    }
  }
}

TEST(PointCloud, CoincidentPointsNeverNan) {
  Mesh cloud = fibonacciSphere(800);
  for (std::size_t v = 0; v < 100; ++v) cloud.vertices.push_back(cloud.vertices[v * 7]);
  const std::vector<double> d = fromPoint(cloud, 0);
  for (double x : d) EXPECT_FALSE(std::isnan(x));
}

TEST(PointCloud, BadCloudsAreRefused) {
  auto code = [](const Mesh& cloud) {
    try {
      (void)HeatSolver::prepare(cloud);
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::kInternal;
  };
  Mesh nan = fibonacciSphere(50);
  nan.vertices[7][1] = std::nan("");
  EXPECT_EQ(code(nan), ErrorCode::kInvalidMesh);
  EXPECT_EQ(code(Mesh{{{0, 0, 0}, {1, 0, 0}}, {}}), ErrorCode::kInvalidMesh);
  EXPECT_EQ(code(Mesh{}), ErrorCode::kInvalidMesh);
  Mesh line;
  for (int i = 0; i < 20; ++i) line.vertices.push_back({static_cast<double>(i), 0, 0});
  EXPECT_EQ(code(line), ErrorCode::kInvalidMesh);
}

TEST(PointCloud, SpacingOfAGrid) {
  Mesh cloud;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) cloud.vertices.push_back({0.5 * i, 0.5 * j, 0});
  }
  const PointSpacing s = pointSpacing(cloud.vertices);
  EXPECT_NEAR(s.mean, 0.5, 1e-12);
  EXPECT_NEAR(s.min, 0.5, 1e-12);
  EXPECT_NEAR(s.max, 0.5, 1e-12);
  // Every grid point's nearest four are its axis neighbours.
  const auto nb = nearestNeighbors(cloud.vertices, 4);
  EXPECT_EQ(nb[55].size(), 4u);
  for (std::uint32_t j : nb[55]) {
    EXPECT_NEAR(test::distance3(cloud.vertices[55], cloud.vertices[j]), 0.5, 1e-12);
  }
}

}  // namespace
}  // namespace heatgeo::core
