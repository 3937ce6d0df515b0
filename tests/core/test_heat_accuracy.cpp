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

// PrepareOptions::check_accuracy: where it runs, and what it finds on
// separate triangles, whose heat distances miss the side lengths the exact
// distances are (one normalized gradient a component cannot give both legs).
TEST(AccuracyCheck, RunsInItsRangeAndFindsTheHeatMethodsMisses) {
  PrepareOptions check;
  check.check_accuracy = true;
  Mesh triangles;
  for (std::uint32_t k = 0; k < 400; ++k) {
    const double x = 10.0 * k, leg = 1.0 + k / 400.0;
    triangles.vertices.insert(triangles.vertices.end(), {{x, 0, 0}, {x + 1, 0, 0}, {x, leg, 0}});
    triangles.faces.push_back({3 * k, 3 * k + 1, 3 * k + 2});
  }
  const AccuracyCheck found = HeatSolver::prepare(triangles, check)->stats().accuracy;
  EXPECT_TRUE(found.checked);
  EXPECT_EQ(found.sources, 3u);
  EXPECT_FALSE(found.within_bounds);
  // From the check's corners, against the side lengths themselves.
  const auto solver = HeatSolver::prepare(triangles);
  double worst = 0;
  for (std::uint32_t k : {100u, 347u}) {
    const Source s = Source::atVertex(3 * k);
    const std::vector<double> d = solver->distance(std::span<const Source>(&s, 1));
    const double leg = 1.0 + k / 400.0;
    worst = std::max({worst, std::abs(d[3 * k + 1] - 1.0), std::abs(d[3 * k + 2] - leg) / leg});
  }
  EXPECT_GT(worst, 0.01);
  EXPECT_GT(found.mean_relative_error, 0.008);

  // Out of its range, off, or for another Laplacian, it does not run.
  EXPECT_FALSE(HeatSolver::prepare(icosphere(3), check)->stats().accuracy.checked);  // 642
  EXPECT_FALSE(solver->stats().accuracy.checked);
  PrepareOptions cotan = check;
  cotan.laplacian = LaplacianKind::kCotan;
  const AccuracyCheck none = HeatSolver::prepare(triangles, cotan)->stats().accuracy;
  EXPECT_FALSE(none.checked);
  EXPECT_TRUE(none.within_bounds);
}

}  // namespace
}  // namespace heatgeo::core
