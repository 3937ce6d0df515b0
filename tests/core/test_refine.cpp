// Intrinsic Delaunay refinement: after it every interior edge is Delaunay,
// every angle is at least the bound except where a guard says why, the
// surface (its area, its boundary length) is unchanged, the Laplacian stays
// symmetric with zero row sums, it terminates on degenerate input, and the
// solver reports results at the input's vertices only.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "heatgeo/error.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/intrinsic.h"
#include "heatgeo/operators.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

double boundaryLength(const std::vector<Triangle>& faces, const EdgeLengths& lengths) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<int, double>> edges;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = faces[f][(k + 1) % 3], b = faces[f][(k + 2) % 3];
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      ++e.first;
      e.second = lengths.lengths[f][k];
    }
  }
  double sum = 0;
  for (const auto& [key, e] : edges) {
    if (e.first == 1) sum += e.second;
  }
  return sum;
}

std::size_t leftFaces(const IntrinsicTriangulation& t) {
  return t.left_small_cone + t.left_small + t.left_trace + t.left_budget;
}

// The invariants every refinement must keep, whatever the input.
void expectRefinedInvariants(const Mesh& mesh, const IntrinsicTriangulation& r,
                             const RefineOptions& opt) {
  const EdgeLengths lengths = edgeLengths(mesh);
  ASSERT_EQ(r.num_vertices, mesh.vertices.size() + r.inserted);
  for (const Triangle& t : r.faces) {
    for (std::uint32_t v : t) ASSERT_LT(v, r.num_vertices);
    EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[2] != t[0]);
  }
  EXPECT_EQ(r.non_delaunay_edges, 0u);
  for (double s : interiorCotanSums(r.faces, r.lengths)) EXPECT_GE(s, -1e-9);
  // Faces below the bounds: exactly those the guards left (counted once each).
  std::size_t below = 0;
  const std::vector<double> angles = minimumAngles(r.lengths);
  for (std::size_t f = 0; f < r.faces.size(); ++f) {
    const auto& l = r.lengths.lengths[f];
    const double radius = l[0] * l[1] * l[2] / (4 * triangleArea(l[0], l[1], l[2]));
    below += angles[f] < opt.min_angle_degrees * kDegree ||
             (opt.max_circumradius > 0 && radius > opt.max_circumradius * lengths.mean_edge_length);
  }
  EXPECT_EQ(below, leftFaces(r));
  // Insertions and flips re-tile the same flat pieces: area and boundary
  // length are unchanged up to round-off of the layouts.
  const double area = faceAreas(lengths).sum();
  EXPECT_NEAR(faceAreas(r.lengths).sum(), area, 1e-9 * area);
  const double boundary = boundaryLength(mesh.faces, lengths);
  EXPECT_NEAR(boundaryLength(r.faces, r.lengths), boundary, 1e-9 * (1 + boundary));
  // The Laplacian on the refined triangulation.
  Mesh op;
  op.vertices.resize(r.num_vertices, Vec3{0, 0, 0});
  op.faces = r.faces;
  const SparseMatrix laplacian = cotanLaplacian(op, r.lengths);
  const SparseMatrix diff = laplacian - SparseMatrix(laplacian.transpose());
  EXPECT_LE(diff.norm(), 1e-12 * laplacian.norm());
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(laplacian.rows());
  EXPECT_LE((laplacian * ones).lpNorm<Eigen::Infinity>(), 1e-10 * laplacian.norm());
}

TEST(Refine, FlatSliverSquareReachesTheBound) {
  const Mesh mesh = addSlivers(irregularSquare(16, 1.0, 0.45, 3), 0.5, 8);
  RefineOptions opt;
  opt.budget = 10;
  const IntrinsicTriangulation r = intrinsicDelaunayRefined(mesh, edgeLengths(mesh), opt);
  std::printf(
      "square: %zu inserted (%zu on the boundary); left: %zu small cone, %zu small, "
      "%zu trace, %zu budget\n",
      r.inserted, r.inserted_on_boundary.size(), r.left_small_cone, r.left_small, r.left_trace,
      r.left_budget);
  EXPECT_GT(r.inserted, 10u);
  EXPECT_GT(r.inserted_on_boundary.size(), 0u);
  expectRefinedInvariants(mesh, r, opt);
  // Flat, the square's corners (90°) are its only cones under 2π, none
  // under 60°, and the budget is ample: every face left below the bound is
  // one the size floor left, near a sliver vertex closer than 0.04 h to
  // the boundary (addSlivers puts them up to 1e-4 of a face's height away).
  EXPECT_EQ(r.left_small_cone + r.left_budget + r.left_trace, 0u);
  EXPECT_LE(r.left_small, r.faces.size() / 20);
}

TEST(Refine, ClosedSliverSphere) {
  const Mesh mesh = addSlivers(icosphere(3), 0.5, 9);
  RefineOptions opt;
  opt.budget = 10;
  const IntrinsicTriangulation r = intrinsicDelaunayRefined(mesh, edgeLengths(mesh), opt);
  EXPECT_GT(r.inserted, 10u);
  EXPECT_EQ(r.inserted_on_boundary.size(), 0u);
  expectRefinedInvariants(mesh, r, opt);
  EXPECT_EQ(r.left_budget + r.left_trace, 0u);
}

TEST(Refine, SizeBoundRefinesEverywhere) {
  const Mesh mesh = disk(8);
  RefineOptions opt;
  opt.max_circumradius = 0.4;
  opt.budget = 20;
  const EdgeLengths lengths = edgeLengths(mesh);
  const IntrinsicTriangulation r = intrinsicDelaunayRefined(mesh, lengths, opt);
  expectRefinedInvariants(mesh, r, opt);
  // A flat disk with no small angle: both bounds are met everywhere, with
  // about the vertex count that circumradius 0.4 h asks for (equilateral
  // faces of circumradius 0.4 h have 0.48 h² of area each; the disk has
  // room for about 3x its input vertices).
  EXPECT_EQ(leftFaces(r), 0u);
  EXPECT_GT(r.inserted, mesh.vertices.size());
  EXPECT_LT(r.inserted, 6 * mesh.vertices.size());
}

TEST(Refine, BudgetCapsInsertions) {
  const Mesh mesh = addSlivers(icosphere(3), 0.5, 9);
  RefineOptions opt;
  opt.budget = 0.1;
  const IntrinsicTriangulation r = intrinsicDelaunayRefined(mesh, edgeLengths(mesh), opt);
  EXPECT_EQ(r.inserted,
            static_cast<std::size_t>(0.1 * static_cast<double>(mesh.vertices.size())) + 16);
  EXPECT_GT(r.left_budget, 0u);
  expectRefinedInvariants(mesh, r, opt);
}

// Cones under 60° are left alone (Chew's algorithm would insert vertices
// around them forever): a thin cone, apex angle ~23°.
TEST(Refine, SharpConeIsLeftAlone) {
  Mesh mesh;
  mesh.vertices.push_back({0, 0, 4});  // apex
  const int ring = 12;
  for (int i = 0; i < ring; ++i) {
    const double a = 2 * 3.14159265358979323846 * i / ring;
    mesh.vertices.push_back({0.2 * std::cos(a), 0.2 * std::sin(a), 0});
  }
  mesh.vertices.push_back({0, 0, 0});  // base center
  for (std::uint32_t i = 0; i < ring; ++i) {
    const std::uint32_t a = 1 + i, b = 1 + (i + 1) % ring;
    mesh.faces.push_back({0, a, b});
    mesh.faces.push_back({static_cast<std::uint32_t>(ring + 1), b, a});
  }
  RefineOptions opt;
  opt.budget = 50;
  const IntrinsicTriangulation r = intrinsicDelaunayRefined(mesh, edgeLengths(mesh), opt);
  expectRefinedInvariants(mesh, r, opt);
  EXPECT_GT(r.left_small_cone, 0u);
  EXPECT_EQ(r.left_budget, 0u);  // terminated by the guards, not the budget
}

// Solver-level: n' > n internally, results at the input's n vertices.
std::shared_ptr<const HeatSolver> prepareWith(const Mesh& mesh, LaplacianKind kind,
                                              double refine_size = 0.5) {
  PrepareOptions opt;
  opt.laplacian = kind;
  opt.refine_size = refine_size;
  return HeatSolver::prepare(mesh, opt);
}

std::vector<double> from(const HeatSolver& solver, Source s) {
  return solver.distance(std::span<const Source>(&s, 1));
}

TEST(RefinedSolver, ReportsInputVerticesOnly) {
  const Mesh mesh = addSlivers(irregularSquare(12, 1.0, 0.4, 5), 0.5, 6);
  const auto flips = prepareWith(mesh, LaplacianKind::kIntrinsicDelaunay);
  const auto refined = prepareWith(mesh, LaplacianKind::kIntrinsicDelaunayRefined);
  const PrepareStats& st = refined->stats();
  EXPECT_GT(st.inserted_vertices, mesh.vertices.size() / 2);
  EXPECT_EQ(st.laplacian, LaplacianKind::kIntrinsicDelaunayRefined);
  EXPECT_GT(st.refine_ms, 0.0);
  EXPECT_GE(st.intrinsic_ms, st.refine_ms);
  EXPECT_EQ(refined->numVertices(), mesh.vertices.size());
  EXPECT_EQ(refined->numFaces(), mesh.faces.size());
  // The extra vertices are held: factors, face data and labels grow.
  EXPECT_GT(refined->bytesHeld(), flips->bytesHeld());
  // t from the refined triangulation's (shorter) edges.
  EXPECT_LT(st.time_step, flips->stats().time_step);

  const auto d = from(*refined, Source::atVertex(7));
  ASSERT_EQ(d.size(), mesh.vertices.size());
  EXPECT_EQ(d[7], 0.0);
  // Flat square: the truth is the straight-line distance.
  std::vector<double> truth(d.size());
  for (std::size_t v = 0; v < d.size(); ++v) {
    truth[v] = test::distance3(mesh.vertices[7], mesh.vertices[v]);
  }
  const auto e_ref = test::compare(d, truth, 0.05);
  const auto e_flip = test::compare(from(*flips, Source::atVertex(7)), truth, 0.05);
  std::printf("flat sliver square: flips mean rel %.4f max %.4f, refined mean rel %.4f max %.4f\n",
              e_flip.mean_relative, e_flip.max_absolute, e_ref.mean_relative, e_ref.max_absolute);
  EXPECT_LT(e_ref.mean_relative, e_flip.mean_relative);

  // A surface point at a face's corner is that vertex (the heat goes to the
  // input face's corners, and the shift reads them back), bit for bit.
  const Triangle& f = mesh.faces[20];
  EXPECT_EQ(from(*refined, Source::atPoint(20, {1, 0, 0})), from(*refined, Source::atVertex(f[0])));
  // An interior point: the source is at 0, the rest finite, and evaluate()
  // reads the input face.
  const auto dp = from(*refined, Source::atPoint(20, {0.2, 0.3, 0.5}));
  ASSERT_EQ(dp.size(), mesh.vertices.size());
  // At the point itself the interpolated distance is within the method's
  // error of 0 (vertex values under the sources' level are clamped to 0, so
  // it is not exactly 0): a fifth of an edge (h ≈ 0.08 here).
  const double at_point = refined->evaluate(dp, SurfacePoint{20, {0.2, 0.3, 0.5}});
  EXPECT_GE(at_point, 0.0);
  EXPECT_LT(at_point, 0.2 * edgeLengths(mesh).mean_edge_length);
  for (double x : dp) EXPECT_TRUE(std::isfinite(x));
  // A batch is its single queries (same arithmetic per column, up to the
  // solver's round-off in a multi-column solve).
  const std::vector<std::vector<Source>> sets{{Source::atVertex(7)},
                                              {Source::atVertex(3), Source::atVertex(40)}};
  const auto batch = refined->distanceBatch(sets);
  ASSERT_EQ(batch.size(), 2u);
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const auto single = refined->distance(sets[k]);
    ASSERT_EQ(batch[k].size(), mesh.vertices.size());
    for (std::size_t v = 0; v < single.size(); ++v) EXPECT_NEAR(batch[k][v], single[v], 1e-10);
  }
  // Vertex indices past the input's are not sources, even though the solver
  // has them internally.
  EXPECT_THROW(from(*refined, Source::atVertex(static_cast<std::uint32_t>(mesh.vertices.size()))),
               Error);
}

TEST(RefinedSolver, GoodMeshUnchangedWithoutSizeBound) {
  // icosphere(3) has no angle under 25°: angle-only refinement inserts
  // nothing and gives exactly the flips' (= cotan's) distances.
  const Mesh mesh = icosphere(3);
  const auto refined = prepareWith(mesh, LaplacianKind::kIntrinsicDelaunayRefined, 0.0);
  EXPECT_EQ(refined->stats().inserted_vertices, 0u);
  const auto flips = prepareWith(mesh, LaplacianKind::kIntrinsicDelaunay);
  EXPECT_EQ(from(*refined, Source::atVertex(5)), from(*flips, Source::atVertex(5)));
}

TEST(RefinedSolver, GoodMeshCloseToUnrefined) {
  // With the size bound a good mesh is refined too, and its results move
  // toward the truth, not away: both within 2.5% mean relative error of the
  // great circles (measured: flips 2.0%, refined 0.62% at level 3), and the
  // refined field's worst error no larger than the flips'.
  const Mesh mesh = icosphere(3);
  const auto refined = prepareWith(mesh, LaplacianKind::kIntrinsicDelaunayRefined);
  EXPECT_GT(refined->stats().inserted_vertices, 0u);
  const auto flips = prepareWith(mesh, LaplacianKind::kIntrinsicDelaunay);
  const auto a = from(*refined, Source::atVertex(5));
  const auto b = from(*flips, Source::atVertex(5));
  std::vector<double> truth(a.size());
  for (std::size_t v = 0; v < a.size(); ++v) {
    truth[v] = test::greatCircle(mesh.vertices[5], mesh.vertices[v], 1.0);
  }
  const auto ea = test::compare(a, truth, 0.05), eb = test::compare(b, truth, 0.05);
  std::printf("icosphere(3): flips mean rel %.4f max %.4f, refined %.4f max %.4f\n",
              eb.mean_relative, eb.max_absolute, ea.mean_relative, ea.max_absolute);
  EXPECT_LT(ea.mean_relative, 0.025);
  EXPECT_LT(eb.mean_relative, 0.025);
  EXPECT_LE(ea.max_absolute, eb.max_absolute);
}

// The default, kAuto: the flips alone where few faces are bad (no cost on
// Delaunay-quality meshes), the refinement where many are; either way
// bit-identical to asking for that Laplacian.
TEST(RefinedSolver, AutoPicksByTheShareOfBadFaces) {
  PrepareOptions def;
  ASSERT_EQ(def.laplacian, LaplacianKind::kAuto);
  const Mesh good = icosphere(3);  // no angle under 25°
  const auto a = HeatSolver::prepare(good);
  EXPECT_EQ(a->stats().laplacian, LaplacianKind::kIntrinsicDelaunay);
  EXPECT_EQ(a->stats().inserted_vertices, 0u);
  EXPECT_EQ(from(*a, Source::atVertex(5)),
            from(*prepareWith(good, LaplacianKind::kIntrinsicDelaunay), Source::atVertex(5)));
  const Mesh bad = addSlivers(icosphere(3), 0.5, 9);  // a third of the faces under 25°
  const auto b = HeatSolver::prepare(bad);
  EXPECT_EQ(b->stats().laplacian, LaplacianKind::kIntrinsicDelaunayRefined);
  EXPECT_GT(b->stats().inserted_vertices, 0u);
  EXPECT_EQ(from(*b, Source::atVertex(5)),
            from(*prepareWith(bad, LaplacianKind::kIntrinsicDelaunayRefined), Source::atVertex(5)));
}

// Degenerate input: refinement terminates, and every reachable input vertex
// gets a finite distance.
void expectFiniteAndTerminates(const Mesh& mesh, std::uint32_t source, std::size_t components) {
  const auto solver = prepareWith(mesh, LaplacianKind::kIntrinsicDelaunayRefined);
  EXPECT_EQ(solver->stats().components, components);
  const auto d = from(*solver, Source::atVertex(source));
  ASSERT_EQ(d.size(), mesh.vertices.size());
  std::size_t finite = 0;
  for (double x : d) {
    EXPECT_FALSE(std::isnan(x));
    finite += std::isfinite(x);
  }
  EXPECT_GT(finite, 1u);
  const RefineOptions opt;
  const IntrinsicTriangulation r = intrinsicDelaunayRefined(mesh, edgeLengths(mesh), opt);
  EXPECT_EQ(r.non_delaunay_edges, 0u);
  for (const Triangle& t : r.faces) EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[2] != t[0]);
}

TEST(RefinedSolver, NeedlesAndZeroAreaFaces) {
  const Mesh mesh = test::degenerateSliverGrid();
  expectFiniteAndTerminates(mesh, 60, 1);
}

TEST(RefinedSolver, NonmanifoldAndInconsistentlyOriented) {
  // A fin: a third face on an interior edge of a grid, and a flipped face.
  Mesh mesh = addSlivers(grid(8, 8), 0.5, 4);
  const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.push_back({0.3, 0.3, 0.5});
  const Triangle t = mesh.faces[30];
  mesh.faces.push_back({t[0], t[1], n});
  std::swap(mesh.faces[10][0], mesh.faces[10][1]);
  expectFiniteAndTerminates(mesh, 5, 1);
}

TEST(RefinedSolver, ComponentsAndBoundary) {
  const Mesh disk_part = addSlivers(disk(10), 0.5, 4);
  const Mesh mesh = concatenate(disk_part, addSlivers(icosphere(2), 0.5, 5));
  const auto solver = prepareWith(mesh, LaplacianKind::kIntrinsicDelaunayRefined);
  EXPECT_EQ(solver->stats().components, 2u);
  EXPECT_GT(solver->stats().inserted_vertices, 0u);
  const auto d = from(*solver, Source::atVertex(0));
  ASSERT_EQ(d.size(), mesh.vertices.size());
  for (std::size_t v = 0; v < d.size(); ++v) {
    if (v < disk_part.numVertices()) {
      // On the flat unit disk the distance from the center is the radius
      // (the same bound as the flips' test, test_intrinsic.cpp).
      EXPECT_NEAR(d[v], test::norm(mesh.vertices[v]), 0.08) << v;
    } else {
      EXPECT_EQ(d[v], INFINITY);
    }
  }
}

}  // namespace
}  // namespace heatgeo::core
