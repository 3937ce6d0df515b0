// Heat-method distances against analytic geodesics: great circles on spheres,
// straight lines in the plane, unrolled prisms, and convergence under
// refinement. Each tolerance states why it is what it is; measured values
// are printed with the test's output (docs/accuracy.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "exact_meshes.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

using test::compare;
using test::ErrorStats;

std::vector<double> solveFrom(const Mesh& mesh, std::uint32_t source, PrepareOptions opt = {}) {
  const auto solver = HeatSolver::prepare(mesh, opt);
  const Source s = Source::atVertex(source);
  return solver->distance(std::span<const Source>(&s, 1));
}

TEST(HeatAccuracy, SphereErrorFallsWithRefinement) {
  double previous = INFINITY;
  for (int level = 2; level <= 6; ++level) {
    const Mesh mesh = icosphere(level, 1.0);
    // The method itself at t = h² (the default refines levels 4 to 6, with
    // a t of its own: bench/accuracy.sh measures that).
    PrepareOptions flips;
    flips.laplacian = LaplacianKind::kIntrinsicDelaunay;
    const std::vector<double> d = solveFrom(mesh, 0, flips);
    std::vector<double> truth(mesh.numVertices());
    for (std::size_t v = 0; v < truth.size(); ++v) {
      truth[v] = test::greatCircle(mesh.vertices[0], mesh.vertices[v], 1.0);
    }
    const ErrorStats e = compare(d, truth, 0.0);
    std::printf("icosphere level %d (%zu vertices): mean relative %.4f, max abs %.4f\n", level,
                mesh.numVertices(), e.mean_relative, e.max_absolute);
    // The heat method with t = h² converges at about O(h): each refinement
    // halves h. Measured: 3.8%, 2.0%, 1.1%, 0.70%, 0.49% for levels 2..6 (the
    // ratio creeps from 0.52 towards 0.7 as the icosphere's uneven triangles
    // start to dominate), so require a clear fall (at least 20%) each time.
    EXPECT_LT(e.mean_relative, 0.8 * previous) << "level " << level;
    previous = e.mean_relative;
    if (level >= 5) {
      EXPECT_LT(e.mean_relative, 0.01);
    }
    EXPECT_LT(e.max_absolute, 0.05 * std::numbers::pi);
  }
}

TEST(HeatAccuracy, IrregularPlaneMatchesEuclidean) {
  const Mesh mesh = irregularSquare(60, 1.0, 0.3, 11);
  const std::uint32_t src = test::nearestVertex(mesh, {0.5, 0.5, 0});
  const std::vector<double> d = solveFrom(mesh, src);
  std::vector<double> truth(mesh.numVertices());
  for (std::size_t v = 0; v < truth.size(); ++v) {
    truth[v] = test::distance3(mesh.vertices[src], mesh.vertices[v]);
  }
  // Relative error is measured away from the source (beyond 3 edge lengths)
  // where the smoothing of the heat kernel no longer dominates.
  const ErrorStats e = compare(d, truth, 3.0 / 60);
  std::printf("irregular square: mean relative %.4f, max abs %.4f\n", e.mean_relative,
              e.max_absolute);
  EXPECT_LT(e.mean_relative, 0.03);  // measured ~1%: jitter 0.3 makes obtuse faces
  EXPECT_LT(e.max_absolute, 0.03);   // a few percent of the diameter √2/2
}

TEST(HeatAccuracy, CylinderMatchesUnrolledPrism) {
  const int around = 64, along = 40;
  const double radius = 1.0, length = 4.0;
  const Mesh mesh = cylinder(around, along, radius, length);
  const std::uint32_t src = static_cast<std::uint32_t>(20 * around);  // middle ring, angle 0
  const std::vector<double> d = solveFrom(mesh, src);
  // The mesh is a 64-gon prism; unrolled, it is a flat strip whose width is
  // the polygon's perimeter, so geodesics are straight lines there.
  const double chord = 2 * radius * std::sin(std::numbers::pi / around);
  std::vector<double> truth(mesh.numVertices());
  for (int j = 0; j <= along; ++j) {
    for (int i = 0; i < around; ++i) {
      const int di = std::min(i, around - i);
      const double dz = length * (j - 20) / along;
      truth[static_cast<std::size_t>(j * around + i)] = std::hypot(di * chord, dz);
    }
  }
  const ErrorStats e = compare(d, truth, 0.3);
  std::printf("cylinder: mean relative %.4f, max abs %.4f\n", e.mean_relative, e.max_absolute);
  // Measured 1.7% mean, 0.11 max (3% of the largest distance, 3.7), the max
  // at the open ends, where the averaged boundary condition is least exact.
  EXPECT_LT(e.mean_relative, 0.03);
  EXPECT_LT(e.max_absolute, 0.15);
}

TEST(HeatAccuracy, DiskUnderEachBoundaryCondition) {
  const Mesh mesh = disk(30, 1.0);
  const std::uint32_t src = test::nearestVertex(mesh, {0.3, 0.2, 0});
  std::vector<double> truth(mesh.numVertices());
  for (std::size_t v = 0; v < truth.size(); ++v) {
    truth[v] = test::distance3(mesh.vertices[src], mesh.vertices[v]);
  }
  double err[3];
  const BoundaryCondition bcs[3] = {BoundaryCondition::kNeumann, BoundaryCondition::kDirichlet,
                                    BoundaryCondition::kAverage};
  for (int i = 0; i < 3; ++i) {
    PrepareOptions opt;
    opt.laplacian = LaplacianKind::kIntrinsicDelaunay;  // t = h², as in the paper
    opt.boundary = bcs[i];
    const ErrorStats e = compare(solveFrom(mesh, src, opt), truth, 0.1);
    err[i] = e.mean_relative;
    std::printf("disk, boundary %d: mean relative %.4f, max abs %.4f\n", i, e.mean_relative,
                e.max_absolute);
    EXPECT_LT(e.mean_relative, 0.05);  // every condition gives usable distances
  }
  // The paper's observation (CACM 2017, Fig. 7): Neumann bends isolines
  // toward the boundary, Dirichlet away; their average beats both.
  EXPECT_LT(err[2], err[0]);
  EXPECT_LT(err[2], err[1]);
}

TEST(HeatAccuracy, SurfacePointInsideAPlaneFaceConvergesToExact) {
  // A source inside a face of a flat grid: the distance to far vertices is
  // the Euclidean distance to that point; the error falls with refinement.
  double previous = INFINITY;
  for (int n : {16, 32, 64}) {
    const Mesh mesh = grid(n, n, 1.0, 1.0);
    // The face containing (0.5 + 0.3/n, 0.5 + 0.1/n).
    std::uint32_t face = 0;
    const double px = 0.5 + 0.3 / n, py = 0.5 + 0.1 / n;
    std::array<double, 3> bary{};
    for (std::uint32_t f = 0; f < mesh.numFaces(); ++f) {
      const auto& t = mesh.faces[f];
      const Vec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
      const double det = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
      const double l0 = ((b[1] - c[1]) * (px - c[0]) + (c[0] - b[0]) * (py - c[1])) / det;
      const double l1 = ((c[1] - a[1]) * (px - c[0]) + (a[0] - c[0]) * (py - c[1])) / det;
      const double l2 = 1 - l0 - l1;
      if (l0 >= 0 && l1 >= 0 && l2 >= 0) {
        face = f;
        bary = {l0, l1, l2};
        break;
      }
    }
    // On the flips at t = h²: a refined triangulation spreads a point's heat
    // over its input face's corners, a few of its own edges apart, so there
    // the error near the point does not fall with h (docs/accuracy.md).
    PrepareOptions flips;
    flips.laplacian = LaplacianKind::kIntrinsicDelaunay;
    const auto solver = HeatSolver::prepare(mesh, flips);
    const Source s = Source::atPoint(face, bary);
    const std::vector<double> d = solver->distance(std::span<const Source>(&s, 1));
    std::vector<double> truth(mesh.numVertices());
    for (std::size_t v = 0; v < truth.size(); ++v) {
      truth[v] = test::distance3({px, py, 0}, mesh.vertices[v]);
    }
    const ErrorStats e = compare(d, truth, 0.1);
    std::printf("grid %d, point source: mean relative %.5f\n", n, e.mean_relative);
    EXPECT_LT(e.mean_relative, previous);
    previous = e.mean_relative;
    // At the source itself the interpolated distance is 0 up to the clamping
    // of slightly negative corner values: measured 0.16 h; allow h/2.
    EXPECT_LT(solver->evaluate(d, SurfacePoint{face, bary}), 0.5 / n);
  }
  // Measured 6.4%, 3.5%, 2.1% for n = 16, 32, 64: O(h).
  EXPECT_LT(previous, 0.025);
}

// A component of a few faces (tuning::kExactComponentFaces) is answered
// exactly: a lone right triangle beside a sphere gets its side lengths from
// a corner, in single queries, batches and tables alike, and the sphere's
// distances are the heat method's from the sphere's sources alone.
TEST(TinyComponents, AnsweredExactlyBesideALargeOne) {
  Mesh mesh = icosphere(3);
  const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), {{5, 0, 0}, {5.3, 0, 0}, {5, 0.4, 0}});
  mesh.faces.push_back({n, n + 1, n + 2});
  const auto solver = HeatSolver::prepare(mesh);

  const std::vector<double> d = solver->distance(std::vector{Source::atVertex(n)});
  EXPECT_EQ(d[n], 0.0);
  EXPECT_NEAR(d[n + 1], 0.3, 1e-12);
  EXPECT_NEAR(d[n + 2], 0.4, 1e-12);
  EXPECT_TRUE(std::isinf(d[0]));

  // A set with a source on each: the sphere as alone, the triangle exact.
  const std::vector<std::vector<Source>> sets{{Source::atVertex(7), Source::atVertex(n + 1)},
                                              {Source::atPoint(20, {1, 1, 1})}};
  const auto fields = solver->distanceBatch(sets);
  const std::vector<double> from7 = solver->distance(std::vector{Source::atVertex(7)});
  for (std::uint32_t v = 0; v < n; ++v) EXPECT_NEAR(fields[0][v], from7[v], 1e-12) << v;
  EXPECT_NEAR(fields[0][n], 0.3, 1e-12);
  EXPECT_NEAR(fields[0][n + 2], 0.5, 1e-12);  // the hypotenuse
  EXPECT_TRUE(std::isinf(fields[1][n]));

  // Table rows at a vertex and at the triangle's centroid, as the fields give them.
  const std::vector<Source> targets{Source::atVertex(n + 2),
                                    Source::atPoint(static_cast<std::uint32_t>(mesh.faces.size() - 1),
                                                    {1, 1, 1})};
  const std::vector<double> table = solver->distanceTable(sets, targets);
  EXPECT_NEAR(table[0], 0.5, 1e-12);
  EXPECT_NEAR(table[1], (0.3 + 0 + 0.5) / 3, 1e-12);
  EXPECT_TRUE(std::isinf(table[2]));

  // Three triangles on one edge (a fin): not edge-manifold, so the exact
  // method would cut them apart there; they keep the heat method's answer,
  // which reaches all three from the edge's end.
  Mesh fin = mesh;
  const auto m = static_cast<std::uint32_t>(fin.vertices.size());
  fin.vertices.insert(fin.vertices.end(),
                      {{9, 0, 0}, {9, 0, 1}, {9.5, 0.5, 0.5}, {8.5, 0.5, 0.5}, {9, -0.7, 0.5}});
  for (std::uint32_t apex : {m + 2, m + 3, m + 4}) fin.faces.push_back({m, m + 1, apex});
  const auto fin_solver = HeatSolver::prepare(fin);
  const std::vector<double> f = fin_solver->distance(std::vector{Source::atVertex(m)});
  EXPECT_EQ(f[m], 0.0);
  for (std::uint32_t v = m + 1; v < m + 5; ++v) EXPECT_TRUE(std::isfinite(f[v]) && f[v] > 0) << v;
  EXPECT_NEAR(fin_solver->distance(std::vector{Source::atVertex(n)})[n + 1], 0.3, 1e-12);
}

// More tiny components than one exact solver takes (tuning::kExactGroupFaces):
// a set with a source in each of two groups gets both triangles' sides, and
// every other triangle stays unreachable.
TEST(TinyComponents, SetsAcrossGroups) {
  Mesh soup;
  const std::uint32_t count = 5000;
  for (std::uint32_t k = 0; k < count; ++k) {
    const double x = 3.0 * (k % 100), y = 3.0 * (k / 100);
    soup.vertices.insert(soup.vertices.end(), {{x, y, 0}, {x + 1, y, 0}, {x, y + 1.5, 0}});
    soup.faces.push_back({3 * k, 3 * k + 1, 3 * k + 2});
  }
  const auto solver = HeatSolver::prepare(soup);
  const std::vector<std::vector<Source>> sets{{Source::atVertex(30), Source::atVertex(3 * 4500 + 2)}};
  const std::vector<double> d = solver->distanceBatch(sets)[0];
  EXPECT_NEAR(d[31], 1.0, 1e-12);
  EXPECT_NEAR(d[32], 1.5, 1e-12);
  EXPECT_NEAR(d[3 * 4500], 1.5, 1e-12);
  EXPECT_NEAR(d[3 * 4500 + 1], std::hypot(1.0, 1.5), 1e-12);
  std::size_t reached = 0;
  for (double v : d) reached += std::isfinite(v);
  EXPECT_EQ(reached, 6u);
}

// PrepareOptions::check_accuracy: where it runs, and what it finds on sharp
// cones (test::sharpCones), whose heat distances miss the straight lines of
// their unfolded fans.
TEST(AccuracyCheck, RunsInItsRangeAndFindsTheHeatMethodsMisses) {
  PrepareOptions check;
  check.check_accuracy = true;
  const std::uint32_t count = 25;  // 1825 vertices
  const Mesh cones = test::sharpCones(count);
  const AccuracyCheck found = HeatSolver::prepare(cones, check)->stats().accuracy;
  EXPECT_TRUE(found.checked);
  EXPECT_EQ(found.sources, 3u);
  EXPECT_FALSE(found.within_bounds);
  EXPECT_GT(found.mean_relative_error, 0.008);
  // From rim vertices, against the unfolded chords.
  const auto solver = HeatSolver::prepare(cones);
  double worst = 0;
  for (std::uint32_t k : {5u, 17u}) {
    const std::uint32_t rim = test::kConeVertices * k + 1;
    const Source s = Source::atVertex(rim);
    const std::vector<double> d = solver->distance(std::span<const Source>(&s, 1));
    for (std::uint32_t j = 1; j < test::kConeSides; ++j) {
      const double truth = test::coneDistance(k, count, 0, j);
      worst = std::max(worst, std::abs(d[rim + j] - truth) / truth);
    }
  }
  EXPECT_GT(worst, 0.05);

  // Separate triangles are tiny components, answered exactly: nothing is
  // left to check, and the check passes.
  Mesh triangles;
  for (std::uint32_t k = 0; k < 400; ++k) {
    const double x = 10.0 * k, leg = 1.0 + k / 400.0;
    triangles.vertices.insert(triangles.vertices.end(), {{x, 0, 0}, {x + 1, 0, 0}, {x, leg, 0}});
    triangles.faces.push_back({3 * k, 3 * k + 1, 3 * k + 2});
  }
  const AccuracyCheck tiny = HeatSolver::prepare(triangles, check)->stats().accuracy;
  EXPECT_TRUE(tiny.checked);
  EXPECT_EQ(tiny.sources, 0u);
  EXPECT_TRUE(tiny.within_bounds) << tiny.mean_relative_error;

  // Out of its range, off, or for another Laplacian, it does not run.
  EXPECT_FALSE(HeatSolver::prepare(icosphere(3), check)->stats().accuracy.checked);  // 642
  EXPECT_FALSE(solver->stats().accuracy.checked);
  PrepareOptions cotan = check;
  cotan.laplacian = LaplacianKind::kCotan;
  const AccuracyCheck none = HeatSolver::prepare(cones, cotan)->stats().accuracy;
  EXPECT_FALSE(none.checked);
  EXPECT_TRUE(none.within_bounds);
}

}  // namespace
}  // namespace heatgeo::core
