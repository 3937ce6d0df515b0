// The point-cloud Laplacian (Sharp & Crane 2020, Sec. 5) on the vertices of
// real meshes, against CGAL's exact geodesics on the mesh itself: mean
// relative error within each case's bound (the 2.5% target where it is met),
// and with Gaussian noise of 0.1 × the mean spacing added to the points at
// most 1.5 × the noiseless error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/mesh.h"
#include "heatgeo/point_cloud.h"

namespace {

using heatgeo::cgal_oracle::compareDistances;
using heatgeo::cgal_oracle::ExactGeodesics;
using heatgeo::core::HeatSolver;
using heatgeo::core::Mesh;
using heatgeo::core::Source;

// Mean relative error over five spread sources of the cloud `points`
// against exact distances on `mesh` (whose vertices the points stand for),
// the sources bench/cloud_accuracy.sh takes.
double cloudError(const Mesh& mesh, ExactGeodesics& exact, const Mesh& cloud) {
  const auto solver = HeatSolver::prepare(cloud);
  double sum = 0;
  const std::size_t n = mesh.numVertices();
  const int count = 5;
  for (int i = 0; i < count; ++i) {
    const std::vector<Source> set{Source::atVertex(static_cast<std::uint32_t>(i * n / count))};
    const auto e = compareDistances(solver->distance(set), exact.distances(set));
    EXPECT_EQ(e.nan, 0u);
    EXPECT_EQ(e.mismatched_infinite, 0u);
    sum += e.mean_relative;
  }
  return sum / count;
}

struct CloudCase {
  const char* file;
  double tolerance;  // on the noiseless cloud's mean relative error
  const char* why;
};

std::ostream& operator<<(std::ostream& os, const CloudCase& c) {
  return os << c.file;
}

// Measured (k = 30 for the triangulations, 12 for the tangent planes, t =
// h², each triangle once, loop flips in the cover; five sources): each bound
// is the measured error plus about a seventh. fandisk and sphere966 meet the
// 2.5% target; bull and elephant do not.
const CloudCase kCases[] = {
    {"fandisk.off", 0.020, "creases, 6.5k points: 1.73% (the mesh itself: 1.20%)"},
    {"sphere966.off", 0.020, "irregular vertices: 1.74% (the mesh: 0.79%)"},
    {"bull.off", 0.035,
     "6.2k points whose spacing varies tenfold: 3.06%, over the target (7.4% with the "
     "cover's obtuse pockets left non-Delaunay; the mesh: 1.11%)"},
    {"elephant.off", 0.032,
     "2.8k points with thin trunk, legs and ears a few spacings across: 2.80% (the mesh: "
     "2.91%), over the 2.5% target"},
};

class CloudAccuracy : public ::testing::TestWithParam<CloudCase> {};

TEST_P(CloudAccuracy, MeshVerticesAsCloudMatchExactGeodesics) {
  const CloudCase& c = GetParam();
  const Mesh mesh =
      heatgeo::core::readMeshFile(std::filesystem::path(HEATGEO_MESH_DIR) / c.file).mesh;
  ExactGeodesics exact(mesh);
  const Mesh cloud{mesh.vertices, {}};
  const double clean = cloudError(mesh, exact, cloud);

  const double spacing = heatgeo::core::pointSpacing(cloud.vertices).mean;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1 * spacing);
  Mesh noisy = cloud;
  for (auto& p : noisy.vertices) {
    for (double& x : p) x += noise(rng);
  }
  const double with_noise = cloudError(mesh, exact, noisy);
  std::printf("%s as a cloud: %.3f%%, with 0.1-spacing noise %.3f%% (mean relative vs exact)\n",
              c.file, 100 * clean, 100 * with_noise);
  EXPECT_LE(clean, c.tolerance) << c.why;
  EXPECT_LE(with_noise, 1.5 * clean);
}

INSTANTIATE_TEST_SUITE_P(Meshes, CloudAccuracy, ::testing::ValuesIn(kCases),
                         [](const auto& param_info) {
                           std::string s = param_info.param.file;
                           return s.substr(0, s.find('.'));
                         });

}  // namespace
