// The point-cloud Laplacian (Sharp & Crane 2020, Sec. 5) on the vertices of
// real meshes, against CGAL's exact geodesics on the mesh itself: mean
// relative error within each case's bound (all under the 2.5% target), and
// with Gaussian noise of 0.1 × the mean spacing added to the points at most
// 1.5 times the noiseless error (the target), as a mean over five draws.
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

// The five spread sources bench/cloud_accuracy.sh takes, and the exact
// distances from each on `mesh`.
struct Truth {
  std::vector<std::vector<Source>> sources;
  std::vector<std::vector<double>> distances;
};
Truth exactTruth(const Mesh& mesh) {
  ExactGeodesics exact(mesh);
  Truth t;
  const std::size_t n = mesh.numVertices(), count = 5;
  for (std::size_t i = 0; i < count; ++i) {
    t.sources.push_back({Source::atVertex(static_cast<std::uint32_t>(i * n / count))});
    t.distances.push_back(exact.distances(t.sources.back()));
  }
  return t;
}

// Mean relative error over the sources of the cloud `points` against exact
// distances on the mesh whose vertices the points stand for.
double cloudError(const Truth& truth, const Mesh& cloud) {
  const auto solver = HeatSolver::prepare(cloud);
  double sum = 0;
  for (std::size_t i = 0; i < truth.sources.size(); ++i) {
    const auto e = compareDistances(solver->distance(truth.sources[i]), truth.distances[i]);
    EXPECT_EQ(e.nan, 0u);
    EXPECT_EQ(e.mismatched_infinite, 0u);
    sum += e.mean_relative;
  }
  return sum / static_cast<double>(truth.sources.size());
}

struct CloudCase {
  const char* file;
  double tolerance;    // on the noiseless cloud's mean relative error
  double noise_ratio;  // on the noisy cloud's error over the noiseless one
  const char* why;
};

std::ostream& operator<<(std::ostream& os, const CloudCase& c) {
  return os << c.file;
}

// Measured (points fitted to a quadratic of their 24 nearest; k = 30 for
// the triangulations, 12 for the tangent planes; the cover refined to about
// 20k vertices without loops, t = 0.15 h'², ∇log u; five sources, the noisy
// error the mean over five draws): each bound is the measured error plus
// about a seventh, all under the 2.5% target, and every noisy error is
// within the 1.5 target of its noiseless one.
const CloudCase kCases[] = {
    {"fandisk.off", 0.013, 1.5, "creases, 6.5k points: 1.14%, noisy 1.66%"},
    {"sphere966.off", 0.0105, 1.5, "irregular vertices: 0.91%, noisy 1.15%"},
    {"bull.off", 0.023, 1.5,
     "6.2k points whose spacing varies tenfold: 2.00%, noisy 2.15% (3.06% with the flips "
     "alone)"},
    {"elephant.off", 0.014, 1.5,
     "2.8k points with thin trunk, legs and ears a few spacings across: 1.21%, noisy 1.59% "
     "(2.79% with the flips alone)"},
};

class CloudAccuracy : public ::testing::TestWithParam<CloudCase> {};

TEST_P(CloudAccuracy, MeshVerticesAsCloudMatchExactGeodesics) {
  const CloudCase& c = GetParam();
  const Mesh mesh =
      heatgeo::core::readMeshFile(std::filesystem::path(HEATGEO_MESH_DIR) / c.file).mesh;
  const Truth truth = exactTruth(mesh);
  const Mesh cloud{mesh.vertices, {}};
  const double clean = cloudError(truth, cloud);

  // One draw of noise moves a cloud's error by up to a factor of two
  // (fandisk: 1.00% to 2.34% over five seeds): the mean over the five
  // seeds bench/cloud_accuracy.sh draws.
  const double spacing = heatgeo::core::pointSpacing(cloud.vertices).mean;
  double with_noise = 0;
  const unsigned seeds = 5;
  for (unsigned seed = 1; seed <= seeds; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.1 * spacing);
    Mesh noisy = cloud;
    for (auto& p : noisy.vertices) {
      for (double& x : p) x += noise(rng);
    }
    with_noise += cloudError(truth, noisy) / seeds;
  }
  std::printf("%s as a cloud: %.3f%%, with 0.1-spacing noise %.3f%% (mean relative vs exact)\n",
              c.file, 100 * clean, 100 * with_noise);
  EXPECT_LE(clean, c.tolerance) << c.why;
  EXPECT_LE(with_noise, c.noise_ratio * clean) << c.why;
}

INSTANTIATE_TEST_SUITE_P(Meshes, CloudAccuracy, ::testing::ValuesIn(kCases),
                         [](const auto& param_info) {
                           std::string s = param_info.param.file;
                           return s.substr(0, s.find('.'));
                         });

}  // namespace
