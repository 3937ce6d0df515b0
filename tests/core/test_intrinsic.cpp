// Intrinsic Delaunay triangulation: flips make every interior edge Delaunay,
// preserve area, change nothing on Delaunay input, and bring sliver-heavy
// meshes closer to exact distances.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/intrinsic.h"
#include "heatgeo/operators.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

std::vector<double> distances(const Mesh& mesh, LaplacianKind kind, std::uint32_t src,
                              PrepareStats* stats = nullptr) {
  PrepareOptions opt;
  opt.laplacian = kind;
  const auto solver = HeatSolver::prepare(mesh, opt);
  if (stats) *stats = solver->stats();
  const Source s = Source::atVertex(src);
  return solver->distance(std::span<const Source>(&s, 1));
}

TEST(Intrinsic, FlippedLaplacianIsDelaunaySymmetricWithZeroRowSums) {
  const Mesh mesh = addSlivers(irregularSquare(20, 1.0, 0.45, 3), 0.5, 8);
  const EdgeLengths lengths = edgeLengths(mesh);
  const auto before = interiorCotanSums(mesh.faces, lengths);
  const double worst_before = *std::min_element(before.begin(), before.end());
  EXPECT_LT(worst_before, -1.0);  // the input really is far from Delaunay

  const IntrinsicTriangulation idt = intrinsicDelaunay(mesh, lengths);
  EXPECT_GT(idt.flips, 100u);
  EXPECT_EQ(idt.non_delaunay_edges, 0u);
  for (double s : interiorCotanSums(idt.faces, idt.lengths)) EXPECT_GE(s, -1e-9);

  Mesh flipped{mesh.vertices, idt.faces};
  const SparseMatrix laplacian = cotanLaplacian(flipped, idt.lengths);
  const SparseMatrix diff = laplacian - SparseMatrix(laplacian.transpose());
  EXPECT_LT(diff.norm(), 1e-12 * laplacian.norm());
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(laplacian.rows());
  EXPECT_LT((laplacian * ones).lpNorm<Eigen::Infinity>(), 1e-10 * laplacian.norm());
  // Nonnegative interior edge weights: every off-diagonal entry of L = -Lc
  // is <= 0, except on boundary edges (one face, never flipped, whose single
  // opposite angle may be obtuse).
  std::map<std::pair<int, int>, int> edge_faces;
  for (const Triangle& t : idt.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = static_cast<int>(t[k]), b = static_cast<int>(t[(k + 1) % 3]);
      ++edge_faces[{std::min(a, b), std::max(a, b)}];
    }
  }
  int checked = 0;
  for (int k = 0; k < laplacian.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(laplacian, k); it; ++it) {
      const int a = static_cast<int>(std::min(it.row(), it.col()));
      const int b = static_cast<int>(std::max(it.row(), it.col()));
      if (a == b || edge_faces[{a, b}] == 1) continue;
      EXPECT_LE(it.value(), 1e-9) << a << "," << b;
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
  // Flips re-tile the same flat quads: the total area is unchanged.
  EXPECT_NEAR(faceAreas(idt.lengths).sum(), faceAreas(lengths).sum(), 1e-9);
}

TEST(Intrinsic, DelaunayInputIsUnchanged) {
  const Mesh mesh = icosphere(4);
  PrepareStats stats;
  const auto idt = distances(mesh, LaplacianKind::kIntrinsicDelaunay, 5, &stats);
  EXPECT_EQ(stats.flips, 0u);
  const auto cot = distances(mesh, LaplacianKind::kCotan, 5);
  EXPECT_EQ(idt, cot);
}

TEST(Intrinsic, SliverMeshCloserToExact) {
  const Mesh mesh = addSlivers(icosphere(4), 0.6, 21);
  std::vector<double> truth(mesh.numVertices());
  for (std::size_t v = 0; v < truth.size(); ++v) {
    truth[v] = test::greatCircle(mesh.vertices[0], mesh.vertices[v], 1.0);
  }
  PrepareStats stats;
  const auto e_cot = test::compare(distances(mesh, LaplacianKind::kCotan, 0), truth, 0.05);
  const auto e_idt =
      test::compare(distances(mesh, LaplacianKind::kIntrinsicDelaunay, 0, &stats), truth, 0.05);
  std::printf(
      "slivers: cotan mean rel %.4f max %.4f; intrinsic Delaunay mean rel %.4f max %.4f "
      "(%zu flips)\n",
      e_cot.mean_relative, e_cot.max_absolute, e_idt.mean_relative, e_idt.max_absolute,
      stats.flips);
  EXPECT_LT(e_idt.mean_relative, e_cot.mean_relative);
  EXPECT_GT(stats.flips, 0u);
}

TEST(Intrinsic, TerminatesOnDegenerateInput) {
  const Mesh mesh = test::degenerateSliverGrid();
  PrepareStats stats;
  const auto d = distances(mesh, LaplacianKind::kIntrinsicDelaunay, 60, &stats);
  for (double x : d) ASSERT_TRUE(std::isfinite(x));
  EXPECT_EQ(stats.laplacian, LaplacianKind::kIntrinsicDelaunay);
}

TEST(Intrinsic, BoundaryAndComponentsKept) {
  const Mesh mesh = concatenate(addSlivers(disk(12), 0.5, 4), addSlivers(icosphere(2), 0.5, 5));
  PrepareStats stats;
  const auto d = distances(mesh, LaplacianKind::kIntrinsicDelaunay, 0, &stats);
  EXPECT_EQ(stats.components, 2u);
  const std::size_t disk_n = addSlivers(disk(12), 0.5, 4).numVertices();
  for (std::size_t v = 0; v < d.size(); ++v) {
    if (v < disk_n) {
      EXPECT_TRUE(std::isfinite(d[v]));
      // On the flat unit disk the distance from the center is the radius.
      EXPECT_NEAR(d[v], test::norm(mesh.vertices[v]), 0.08);
    } else {
      EXPECT_EQ(d[v], INFINITY);
    }
  }
}

}  // namespace
}  // namespace heatgeo::core
