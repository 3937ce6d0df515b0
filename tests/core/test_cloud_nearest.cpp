// HeatSolver::nearest on a point cloud: the nearest cloud point of each
// query against a brute-force scan (squared distances summed in the same
// order, so the comparison is exact), ties to the lowest index included;
// and a cloud's triangulation computed once for its report and prepare.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "heatgeo/error.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/point_cloud.h"
#include "heatgeo/report.h"

namespace heatgeo::core {
namespace {

// Random points on the unit sphere, every 50th a copy of an earlier one
// (coincident points: every query ties between the copies).
Mesh sphereWithDuplicates(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Mesh cloud;
  while (cloud.vertices.size() < n) {
    if (cloud.vertices.size() % 50 == 49) {
      cloud.vertices.push_back(cloud.vertices[cloud.vertices.size() / 2]);
      continue;
    }
    Vec3 p{g(rng), g(rng), g(rng)};
    const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (!(len > 1e-9)) continue;
    for (double& c : p) c /= len;
    cloud.vertices.push_back(p);
  }
  return cloud;
}

struct Brute {
  std::uint32_t index = 0;
  double squared = std::numeric_limits<double>::infinity();
};

Brute bruteNearest(const Mesh& cloud, const Vec3& q) {
  Brute best;
  for (std::uint32_t i = 0; i < cloud.vertices.size(); ++i) {
    const Vec3& p = cloud.vertices[i];
    double s = 0;
    for (int d = 0; d < 3; ++d) s += (q[d] - p[d]) * (q[d] - p[d]);
    if (s < best.squared) best = {i, s};
  }
  return best;
}

TEST(CloudNearest, MatchesBruteForceWithTies) {
  const Mesh cloud = sphereWithDuplicates(3000, 7);
  const auto solver = HeatSolver::prepare(cloud);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> box(-1.5, 1.5);
  std::vector<Vec3> queries;
  for (int i = 0; i < 600; ++i) queries.push_back({box(rng), box(rng), box(rng)});
  // Exactly at cloud points, duplicated ones among them (distance 0, a tie).
  for (std::size_t v = 0; v < cloud.vertices.size(); v += 7) queries.push_back(cloud.vertices[v]);
  for (std::size_t v = 49; v < cloud.vertices.size(); v += 50) {
    queries.push_back(cloud.vertices[v]);
    const Vec3& p = cloud.vertices[v];
    queries.push_back({p[0] * 1.01, p[1] * 1.01, p[2] * 1.01});
  }
  queries.push_back({0, 0, 0});  // the centre: nearly every point nearly as near
  for (unsigned threads : {1u, 2u}) {
    const std::vector<ClosestPoint> found = solver->nearest(queries, threads);
    ASSERT_EQ(found.size(), queries.size());
    for (std::size_t i = 0; i < queries.size(); ++i) {
      const Brute truth = bruteNearest(cloud, queries[i]);
      ASSERT_TRUE(found[i].vertex.has_value()) << i;
      EXPECT_EQ(*found[i].vertex, truth.index) << "query " << i;
      EXPECT_EQ(found[i].distance, std::sqrt(truth.squared)) << "query " << i;
      EXPECT_EQ(found[i].xyz, cloud.vertices[truth.index]) << "query " << i;
    }
  }
}

TEST(CloudNearest, SnapsPositionSourcesToTheSamePoint) {
  const Mesh cloud = sphereWithDuplicates(1000, 3);
  const auto solver = HeatSolver::prepare(cloud);
  const Vec3 q{0.3, -0.7, 0.8};
  const std::vector<Source> resolved = solver->resolve(std::vector{Source::atPosition(q)});
  const std::vector<ClosestPoint> found = solver->nearest(std::vector{q});
  ASSERT_EQ(resolved[0].kind, Source::Kind::kVertex);
  EXPECT_EQ(resolved[0].vertex, *found[0].vertex);
  EXPECT_EQ(resolved[0].vertex, bruteNearest(cloud, q).index);
}

TEST(CloudNearest, BadCoordinatesAreRefused) {
  const auto solver = HeatSolver::prepare(sphereWithDuplicates(500, 5));
  for (const Vec3& bad : {Vec3{std::nan(""), 0, 0}, Vec3{0, 1e31, 0},
                          Vec3{0, 0, std::numeric_limits<double>::infinity()}}) {
    try {
      (void)solver->nearest(std::vector{Vec3{0, 0, 0}, bad});
      ADD_FAILURE() << "accepted a bad coordinate";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find("point 1"), std::string::npos) << e.what();
    }
  }
}

TEST(CloudNearest, MeshResultsCarryNoVertex) {
  const auto solver = HeatSolver::prepare(icosphere(2));
  const std::vector<ClosestPoint> found = solver->nearest(std::vector{Vec3{0.1, 0.2, 2.0}});
  EXPECT_FALSE(found[0].vertex.has_value());
}

// A triangulation handed to prepare (as an upload that reported on the cloud
// does) gives the same solver as prepare's own; another cloud's is refused.
TEST(CloudTriangulation, HandedOnGivesTheSameDistances) {
  const Mesh cloud = sphereWithDuplicates(2000, 9);
  const auto tri = triangulateCloud(cloud, 2);
  const MeshReport report = makeReport(cloud, {}, tri.get());
  EXPECT_EQ(report.topology.components, makeReport(cloud).topology.components);
  EXPECT_EQ(report.topology.components, 1u);
  PrepareOptions given;
  given.cloud = tri;
  const auto a = HeatSolver::prepare(cloud);
  const auto b = HeatSolver::prepare(cloud, given);
  const Source s = Source::atVertex(17);
  EXPECT_EQ(a->distance(std::span(&s, 1)), b->distance(std::span(&s, 1)));
  EXPECT_EQ(a->bytesHeld(), b->bytesHeld());

  PrepareOptions wrong;
  wrong.cloud = triangulateCloud(sphereWithDuplicates(2000, 10));
  try {
    (void)HeatSolver::prepare(cloud, wrong);
    ADD_FAILURE() << "accepted another cloud's triangulation";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
  }
}

// The tufted cover doubles every face; the solver merges each face's
// congruent copies into one for its queries. On a closed manifold mesh the
// cover's Laplacian is the intrinsic Delaunay one (Sharp & Crane 2020), so
// the same mesh on the flips alone, which keeps every face, gives the same
// distances to round-off, with half the faces held.
TEST(CloudTriangulation, MergedFacesGiveTheUnmergedDistances) {
  const Mesh mesh = icosphere(4);
  PrepareOptions tufted, flips;
  tufted.laplacian = LaplacianKind::kTufted;
  flips.laplacian = LaplacianKind::kIntrinsicDelaunay;
  const auto merged = HeatSolver::prepare(mesh, tufted);
  const auto full = HeatSolver::prepare(mesh, flips);
  EXPECT_EQ(merged->stats().merged_faces, mesh.faces.size());  // one of each pair
  EXPECT_EQ(full->stats().merged_faces, 0u);
  for (std::uint32_t v : {0u, 1234u, 2561u}) {
    const Source s = Source::atVertex(v);
    const std::vector<double> a = merged->distance(std::span(&s, 1));
    const std::vector<double> b = full->distance(std::span(&s, 1));
    ASSERT_EQ(a.size(), b.size());
    double most = 0, diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      most = std::max(most, b[i]);
      diff = std::max(diff, std::abs(a[i] - b[i]));
    }
    EXPECT_GT(most, 3.0);  // across the unit sphere
    EXPECT_LT(diff, 1e-9 * most) << "source " << v;
  }
}

// A cloud's soup keeps each local triangle once; its cover's copies merge
// (with the flips alone: a refinement inserts different vertices on each).
TEST(CloudTriangulation, CloudCoverCopiesMerge) {
  const Mesh cloud = sphereWithDuplicates(3000, 21);
  const auto tri = triangulateCloud(cloud);
  PrepareOptions flips;
  flips.laplacian = LaplacianKind::kTufted;
  const auto solver = HeatSolver::prepare(cloud, flips);
  EXPECT_GT(solver->stats().merged_faces, tri->soup.faces.size() / 2);
}

}  // namespace
}  // namespace heatgeo::core
