// The tufted Laplacian (Sharp & Crane 2020, Sec. 4): the operator identities
// on soups, agreement with the intrinsic Delaunay Laplacian on a closed
// manifold mesh, and distances on nonmanifold, duplicated and flipped
// versions of a sphere against great-circle distances.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "heatgeo/error.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/intrinsic.h"
#include "heatgeo/operators.h"
#include "heatgeo/tufted.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

// Every third face reversed, every tenth duplicated, and a fin (a triangle
// on an existing edge, out to a new vertex) glued on every 50th face.
Mesh soupOf(const Mesh& clean) {
  Mesh soup = clean;
  for (std::size_t f = 0; f < soup.faces.size(); f += 3)
    std::swap(soup.faces[f][1], soup.faces[f][2]);
  const std::size_t nf = soup.faces.size();
  for (std::size_t f = 0; f < nf; f += 10) soup.faces.push_back(soup.faces[f]);
  for (std::size_t f = 0; f < nf; f += 50) {
    const Triangle t = clean.faces[f];
    const Vec3 &a = clean.vertices[t[0]], &b = clean.vertices[t[1]];
    const Vec3 mid{(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
    // Straight out from the surface (the sphere's normal is the position).
    soup.vertices.push_back({mid[0] * 1.1, mid[1] * 1.1, mid[2] * 1.1});
    soup.faces.push_back({t[0], t[1], static_cast<std::uint32_t>(soup.vertices.size() - 1)});
  }
  return soup;
}

bool anyNan(const std::vector<double>& d) {
  return std::any_of(d.begin(), d.end(), [](double x) { return std::isnan(x); });
}

std::vector<double> distances(const Mesh& mesh, LaplacianKind kind, std::uint32_t src,
                              PrepareStats* stats = nullptr) {
  PrepareOptions opt;
  opt.laplacian = kind;
  const auto solver = HeatSolver::prepare(mesh, opt);
  if (stats) *stats = solver->stats();
  const Source s = Source::atVertex(src);
  return solver->distance(std::span<const Source>(&s, 1));
}

TEST(Tufted, ClosedManifoldMeshMatchesIntrinsicDelaunay) {
  const Mesh mesh = addSlivers(icosphere(3), 0.3, 4);
  const TuftedOperators tufted = tuftedLaplacian(mesh);
  const EdgeLengths lengths = edgeLengths(mesh);
  const IntrinsicTriangulation idt = intrinsicDelaunay(mesh, lengths);
  const Mesh flipped{mesh.vertices, idt.faces};
  const SparseMatrix l_idt = cotanLaplacian(flipped, idt.lengths);
  const Eigen::VectorXd m_idt = lumpedMass(flipped, idt.lengths);
  EXPECT_GT(idt.flips, 0u);
  EXPECT_LT((tufted.laplacian - l_idt).norm(), 1e-9 * l_idt.norm());
  EXPECT_LT((tufted.mass - m_idt).lpNorm<Eigen::Infinity>(), 1e-12 * m_idt.maxCoeff());
  EXPECT_FALSE(needsTufted(mesh, sortedHalfedges(mesh.faces)));
}

// Refining the flipped cover (as a small cloud's is): vertices inserted on
// both sheets, the total area (twice the mesh's) kept, fewer faces under
// the angle bound; with loops it is refused.
TEST(Tufted, RefinedCoverKeepsItsArea) {
  const Mesh mesh = addSlivers(icosphere(2), 0.3, 4);
  const EdgeLengths lengths = edgeLengths(mesh);
  RefineOptions refine;
  refine.budget = 4;
  const IntrinsicTriangulation flipped = tuftedDelaunay(mesh, lengths);
  const IntrinsicTriangulation refined = tuftedDelaunay(mesh, lengths, nullptr, false, &refine);
  EXPECT_TRUE(refined.refined);
  EXPECT_GT(refined.inserted, 0u);
  EXPECT_EQ(refined.num_vertices, mesh.vertices.size() + refined.inserted);
  const double area = faceAreas(lengths).sum();
  EXPECT_NEAR(faceAreas(refined.lengths).sum(), 2 * area, 1e-9 * area);
  auto under = [](const IntrinsicTriangulation& t) {
    std::size_t count = 0;
    for (double a : minimumAngles(t.lengths)) count += a < 25.0 * std::numbers::pi / 180 - 1e-9;
    return count;
  };
  EXPECT_LT(under(refined), under(flipped));
  try {
    tuftedDelaunay(mesh, lengths, nullptr, /*allow_loops=*/true, &refine);
    ADD_FAILURE() << "refinement with loops accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
  }
}

TEST(Tufted, SoupOperatorIdentities) {
  const Mesh soup = soupOf(icosphere(3));
  EXPECT_TRUE(needsTufted(soup, sortedHalfedges(soup.faces)));
  const TuftedOperators tufted = tuftedLaplacian(soup);
  const SparseMatrix& l = tufted.laplacian;
  EXPECT_LT((l - SparseMatrix(l.transpose())).norm(), 1e-12 * l.norm());
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(l.rows());
  EXPECT_LT((l * ones).lpNorm<Eigen::Infinity>(), 1e-10 * l.norm());
  // The cover is closed and Delaunay: every edge weight is nonnegative.
  for (int k = 0; k < l.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(l, k); it; ++it) {
      if (it.row() != it.col()) {
        EXPECT_LE(it.value(), 1e-9);
      }
    }
  }
  // Flips keep the area; halving undoes the doubling.
  EXPECT_NEAR(tufted.mass.sum(), faceAreas(edgeLengths(soup)).sum(), 1e-9);
}

TEST(Tufted, BoundaryEdgeGluesFrontToBack) {
  const Mesh mesh{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}};
  const TuftedCover cover = tuftedCover(mesh, edgeLengths(mesh));
  ASSERT_EQ(cover.faces.size(), 2u);
  for (std::size_t h = 0; h < 6; ++h) {
    const std::int64_t t = cover.twins[h];
    ASSERT_GE(t, 0);
    EXPECT_EQ(cover.twins[static_cast<std::size_t>(t)], static_cast<std::int64_t>(h));
    EXPECT_NE(h / 3, static_cast<std::size_t>(t) / 3);
  }
}

// One obtuse triangle (120° at the apex): its cover's front and back are
// glued along each side, and across the long side the two apex angles sum
// to 240°. Only a loop flip (apex to itself) makes that edge Delaunay.
TEST(Tufted, LoopFlipsCloseAnObtusePocket) {
  const double s = std::sqrt(3.0) / 2;
  const Mesh mesh{{{-s, 0, 0}, {s, 0, 0}, {0, 0.5, 0}}, {{0, 1, 2}}};
  const EdgeLengths lengths = edgeLengths(mesh);
  const IntrinsicTriangulation kept = tuftedDelaunay(mesh, lengths);
  EXPECT_EQ(kept.non_delaunay_edges, 1u);
  const IntrinsicTriangulation looped = tuftedDelaunay(mesh, lengths, nullptr, true);
  EXPECT_EQ(looped.non_delaunay_edges, 0u);
  EXPECT_EQ(looped.flips, 1u);
  ASSERT_EQ(looped.faces.size(), 2u);
  double area = 0;
  for (std::size_t f = 0; f < 2; ++f) {
    const Triangle& t = looped.faces[f];
    EXPECT_TRUE(t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) << f;  // a loop at the apex
    const auto& l = looped.lengths.lengths[f];
    const double p = 0.5 * (l[0] + l[1] + l[2]);
    area += std::sqrt(p * (p - l[0]) * (p - l[1]) * (p - l[2]));
  }
  // The flip keeps the cover's area: twice the triangle's (√3/2 · 1/2).
  EXPECT_NEAR(area, 2 * s * 0.5, 1e-9);
  // Both sides the flip moves were glued front to back, to each other:
  // every face's edges are still listed for the operators' sparsity
  // pattern (a side left out makes a factorization drop its entry).
  for (const Triangle& t : looped.faces) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = std::min(t[k], t[(k + 1) % 3]), b = std::max(t[k], t[(k + 1) % 3]);
      if (a == b) continue;  // the loop: no off-diagonal entry
      const std::uint64_t key = (std::uint64_t{a} << 32) | b;
      EXPECT_NE(std::find(looped.edges.begin(), looped.edges.end(), key), looped.edges.end())
          << a << "-" << b;
    }
  }
  // Operators on the looped cover: the loop carries no weight, L·1 = 0.
  Mesh cover{mesh.vertices, looped.faces};
  const SparseMatrix lap = cotanLaplacian(cover, looped.lengths);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(3);
  EXPECT_LT((lap * ones).cwiseAbs().maxCoeff(), 1e-12);
  for (int k = 0; k < lap.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(lap, k); it; ++it) {
      if (it.row() != it.col()) {
        EXPECT_LE(it.value(), 1e-12);  // L = -Lc: nonnegative weights
      }
    }
  }
}

TEST(Tufted, AutoPicksTuftedOnSoupAndMatchesGreatCircles) {
  const Mesh clean = icosphere(4);
  const Mesh soup = soupOf(clean);
  std::vector<double> truth(clean.numVertices());
  for (std::size_t v = 0; v < truth.size(); ++v) {
    truth[v] = test::greatCircle(clean.vertices[0], clean.vertices[v], 1.0);
  }
  PrepareStats stats;
  std::vector<double> d = distances(soup, LaplacianKind::kAuto, 0, &stats);
  EXPECT_EQ(stats.laplacian, LaplacianKind::kTufted);
  EXPECT_FALSE(anyNan(d));
  d.resize(clean.numVertices());  // the fins' tips are not on the sphere
  const auto soup_err = test::compare(d, truth, 0.1);
  const auto clean_err =
      test::compare(distances(clean, LaplacianKind::kIntrinsicDelaunay, 0), truth, 0.1);
  std::printf("sphere: clean iDT %.3f%%, soup tufted %.3f%%\n", 100 * clean_err.mean_relative,
              100 * soup_err.mean_relative);
  // The fins and duplicates add area and weight near some vertices: within
  // half a percentage point of the clean mesh.
  EXPECT_LT(soup_err.mean_relative, clean_err.mean_relative + 0.005);
}

TEST(Tufted, CleanMeshDistancesMatchIntrinsicDelaunay) {
  const Mesh mesh = addSlivers(icosphere(3), 0.3, 4);
  const auto tufted = distances(mesh, LaplacianKind::kTufted, 7);
  const auto idt = distances(mesh, LaplacianKind::kIntrinsicDelaunay, 7);
  ASSERT_EQ(tufted.size(), idt.size());
  for (std::size_t v = 0; v < idt.size(); ++v) EXPECT_NEAR(tufted[v], idt[v], 1e-6) << v;
}

TEST(Tufted, FlatGridWithBoundaryAndDisconnectedPartNeverNan) {
  Mesh mesh = concatenate(grid(12, 12), disk(4, 0.3));
  for (std::size_t f = 0; f < mesh.faces.size(); f += 3)
    std::swap(mesh.faces[f][0], mesh.faces[f][1]);
  const auto d = distances(mesh, LaplacianKind::kAuto, 0);
  EXPECT_FALSE(anyNan(d));
  const std::size_t n_grid = 13 * 13;
  double worst = 0;
  for (std::size_t v = 0; v < mesh.numVertices(); ++v) {
    if (v < n_grid) {
      const double e = test::distance3(mesh.vertices[0], mesh.vertices[v]);
      worst = std::max(worst, std::abs(d[v] - e));
    } else {
      EXPECT_TRUE(std::isinf(d[v])) << v;
    }
  }
  EXPECT_LT(worst, 0.1);  // about an edge (1/12) on a unit square
}

}  // namespace
}  // namespace heatgeo::core
