// Far-field continuation: where exp(-d/√t) underflows, the plain heat method
// has no gradient direction left; the continuation must repair exactly that
// region and leave the rest bit-identical.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

struct FieldRun {
  std::vector<double> d;
  QueryTiming timing;
  bool full_range = false;
};

// On the flips' triangulation at t = m h²: these tests are about the
// continuation, whose stages scale with √t (the default refines these
// meshes, with a t of its own).
FieldRun solve(const Mesh& mesh, std::uint32_t source, bool far_field, double m = 1.0) {
  PrepareOptions opt;
  opt.laplacian = LaplacianKind::kIntrinsicDelaunay;
  opt.far_field = far_field;
  opt.time_factor = m;
  const auto solver = HeatSolver::prepare(mesh, opt);
  FieldRun r;
  const Source s = Source::atVertex(source);
  r.d = solver->distance(std::span<const Source>(&s, 1), &r.timing);
  r.full_range = solver->stats().full_range_heat;
  return r;
}

TEST(FarField, StripOf2000To1) {
  // 2000 × 1, cells of 0.25: the far end is 8000 edge lengths from the source,
  // where exp(-d/h) is far below the smallest double.
  const Mesh mesh = grid(8000, 4, 2000.0, 1.0);
  const std::uint32_t src = 2 * 8001;  // (0, 0.5), the middle of the short side
  std::vector<double> truth(mesh.numVertices());
  for (std::size_t v = 0; v < truth.size(); ++v) {
    truth[v] = test::distance3(mesh.vertices[src], mesh.vertices[v]);
  }
  const FieldRun plain = solve(mesh, src, false);
  const FieldRun fixed = solve(mesh, src, true);
  const auto e_plain = test::compare(plain.d, truth, 1.0);
  const auto e_fixed = test::compare(fixed.d, truth, 1.0);
  std::printf(
      "strip: plain mean rel %.4f max abs %.1f; fixed mean rel %.5f max abs %.3f, %d "
      "continuation solves\n",
      e_plain.mean_relative, e_plain.max_absolute, e_fixed.mean_relative, e_fixed.max_absolute,
      fixed.timing.continuation_solves);
  // The plain method is shown to fail here...
  EXPECT_GT(e_plain.mean_relative, 0.1);
  // ...and the continuation meets the targets: mean relative error
  // at most 1%, max absolute error at most 2% of the diameter, all finite.
  EXPECT_LT(e_fixed.mean_relative, 0.01);
  EXPECT_LT(e_fixed.max_absolute, 0.02 * 2000.0);
  for (double x : fixed.d) ASSERT_TRUE(std::isfinite(x));
  // A stage trusts heat over ~580 orders of magnitude here (full range, see
  // tuning::kHeatPeak), about 1340 edge lengths: 8000 need
  // several continuations, fewer than the 10 of the 295 orders of a
  // threshold relative to the peak (5 measured).
  EXPECT_TRUE(fixed.full_range);
  EXPECT_GE(fixed.timing.continuation_solves, 4);
  EXPECT_LE(fixed.timing.continuation_solves, 6);
}

TEST(FarField, CylinderOf2000To1) {
  // A 12-gon prism tube of diameter 1 and length 2000: unrolled it is a flat
  // strip of width 12 chords, so the exact distance is a straight line there.
  const int around = 12, along = 8000;
  const double radius = 0.5, length = 2000.0;
  const Mesh mesh = cylinder(around, along, radius, length);
  const std::uint32_t src = 0;
  const double chord = 2 * radius * std::sin(3.14159265358979323846 / around);
  std::vector<double> truth(mesh.numVertices());
  for (int j = 0; j <= along; ++j) {
    for (int i = 0; i < around; ++i) {
      truth[static_cast<std::size_t>(j * around + i)] =
          std::hypot(std::min(i, around - i) * chord, length * j / along);
    }
  }
  const FieldRun plain = solve(mesh, src, false);
  const FieldRun fixed = solve(mesh, src, true);
  const auto e_plain = test::compare(plain.d, truth, 1.0);
  const auto e_fixed = test::compare(fixed.d, truth, 1.0);
  std::printf(
      "cylinder 2000:1: plain mean rel %.4f max abs %.1f; fixed mean rel %.5f max abs "
      "%.3f, %d continuation solves\n",
      e_plain.mean_relative, e_plain.max_absolute, e_fixed.mean_relative, e_fixed.max_absolute,
      fixed.timing.continuation_solves);
  EXPECT_GT(e_plain.mean_relative, 0.1);
  EXPECT_LT(e_fixed.mean_relative, 0.01);
  EXPECT_LT(e_fixed.max_absolute, 0.02 * length);
  for (double x : fixed.d) ASSERT_TRUE(std::isfinite(x));
}

// Each set's batched distances against its single query's (infinite where
// the single query's are, within 1e-9 relative elsewhere); returns the most
// continuation solves a single query took.
int expectBatchMatchesSingles(const HeatSolver& solver,
                              const std::vector<std::vector<Source>>& sets,
                              const std::vector<std::vector<double>>& batch) {
  int longest = 0;
  for (std::size_t k = 0; k < sets.size(); ++k) {
    QueryTiming timing;
    const auto single = solver.distance(sets[k], &timing);
    longest = std::max(longest, timing.continuation_solves);
    for (std::size_t v = 0; v < single.size(); ++v) {
      if (std::isinf(single[v])) {
        EXPECT_EQ(batch[k][v], single[v]);
      } else {
        EXPECT_NEAR(batch[k][v], single[v], 1e-9 * (1 + single[v]))
            << "set " << k << " vertex " << v;
      }
    }
  }
  return longest;
}

TEST(FarField, BatchedContinuationsMatchSingles) {
  // A batch runs the continuation steps of all its sets together, one
  // multi-column heat solve per step: each set's result must be its single
  // query's, and the batch must take as many steps as its longest set alone.
  // A 1000:1 strip, 4000 edge lengths (every source there needs
  // continuations, from an end several) beside a sphere (whose sources need
  // none), so that a batch mixes both kinds of sets.
  const Mesh strip = grid(4000, 4, 1000.0, 1.0);
  const Mesh mesh = concatenate(strip, icosphere(2));
  const auto sphere = static_cast<std::uint32_t>(strip.numVertices() + 5);
  const std::vector<std::vector<Source>> sets = {{Source::atVertex(2 * 4001)},
                                                 {Source::atVertex(sphere)},
                                                 {Source::atVertex(2 * 4001 + 2000)},
                                                 {Source::atVertex(4000), Source::atVertex(sphere)},
                                                 {Source::atPoint(6000, {0.2, 0.3, 0.5})}};
  const auto solver = HeatSolver::prepare(mesh);
  QueryTiming batch_timing;
  const auto batch = solver->distanceBatch(sets, &batch_timing);
  const int longest = expectBatchMatchesSingles(*solver, sets, batch);
  EXPECT_GT(longest, 1);
  EXPECT_EQ(batch_timing.continuation_solves, longest);
}

TEST(FarField, NearFieldAndUnaffectedMeshesUnchanged) {
  // On a mesh where the heat never underflows the continuation does nothing:
  // the results are bit-identical and no extra solve runs.
  const Mesh mesh = icosphere(4);
  const FieldRun plain = solve(mesh, 7, false);
  const FieldRun fixed = solve(mesh, 7, true);
  EXPECT_EQ(fixed.timing.continuation_solves, 0);
  EXPECT_EQ(plain.d, fixed.d);

  // Where it does act, the faces that stage 0 covers keep their directions,
  // so near the source the two fields agree to round-off of the Poisson solve
  // (which is global): compare within the first 100 edge lengths.
  const Mesh strip = grid(4000, 4, 1000.0, 1.0);
  const FieldRun p = solve(strip, 0, false);
  const FieldRun f = solve(strip, 0, true);
  ASSERT_GT(f.timing.continuation_solves, 0);
  double worst = 0;
  for (std::size_t v = 0; v < strip.numVertices(); ++v) {
    if (strip.vertices[v][0] < 25.0) worst = std::max(worst, std::abs(p.d[v] - f.d[v]));
  }
  // The plain solution's far-field garbage shifts the Poisson solution only by
  // a near-constant there; the near-field shape is the same.
  std::printf("near-field difference: %.3g\n", worst);
  EXPECT_LT(worst, 0.05);
}

TEST(FarField, FullRangeOffWhereTheHeatSystemIsNotAnMMatrix) {
  // Full-range trust (tuning::kHeatPeak) rests on the heat
  // system being an M-matrix. The input's own cotan Laplacian on a strip
  // with slivers has negative weights (obtuse angles): the check turns it
  // off, and the continuation with the threshold relative to the peak still
  // repairs the far field. (Its intrinsic Delaunay Laplacian keeps negative
  // weights too, on boundary edges facing an obtuse angle; it is checked the
  // same way, whichever way its check comes out.)
  const Mesh strip = addSlivers(grid(4000, 4, 1000.0, 1.0), 0.2);
  PrepareOptions cotan;
  cotan.laplacian = LaplacianKind::kCotan;
  PrepareOptions delaunay;
  delaunay.laplacian = LaplacianKind::kIntrinsicDelaunay;
  const auto plain_solver = HeatSolver::prepare(strip, cotan);
  const auto flipped_solver = HeatSolver::prepare(strip, delaunay);
  EXPECT_FALSE(plain_solver->stats().full_range_heat);
  const Source s = Source::atVertex(2 * 4001);
  for (const auto* solver : {plain_solver.get(), flipped_solver.get()}) {
    QueryTiming timing;
    const std::vector<double> d = solver->distance(std::span<const Source>(&s, 1), &timing);
    EXPECT_GT(timing.continuation_solves, 0);
    std::size_t far = 0;
    double worst = 0;
    for (std::size_t v = 0; v < strip.numVertices(); ++v) {
      ASSERT_TRUE(std::isfinite(d[v]));
      const double truth = test::distance3(strip.vertices[2 * 4001], strip.vertices[v]);
      if (truth > 500) {  // past where the first stage's heat underflows
        ++far;
        worst = std::max(worst, std::abs(d[v] - truth) / truth);
        EXPECT_NEAR(d[v], truth, 0.01 * truth) << "vertex " << v;  // 0.3% measured
      }
    }
    EXPECT_GT(far, strip.numVertices() / 3);
    std::printf("sliver strip, %s: %d continuation solves, worst far relative error %.4f\n",
                solver->stats().full_range_heat ? "full range" : "relative threshold",
                timing.continuation_solves, worst);
  }
}

// A full chunk of 8 sets on a mesh from 20k vertices without boundary
// starts out interleaved (solveBatch), and goes back to columns once a set
// needs its far field: a 40,962-vertex sphere with the time factor 0.01
// (the heat falls below the trust threshold a few dozen edges from a
// source), 8 sources.
TEST(FarField, FullChunksWithFarFieldsMatchSingles) {
  const Mesh mesh = icosphere(6);
  std::vector<std::vector<Source>> sets;
  for (std::uint32_t i = 0; i < 8; ++i) sets.push_back({Source::atVertex(5003 * i + 11)});
  PrepareOptions options;
  options.time_factor = 0.01;
  const auto solver = HeatSolver::prepare(mesh, options);
  ASSERT_TRUE(solver->stats().supernodal);
  QueryTiming batch_timing;
  const auto batch = solver->distanceBatch(sets, &batch_timing);
  EXPECT_GT(batch_timing.continuation_solves, 0);
  expectBatchMatchesSingles(*solver, sets, batch);
}

}  // namespace
}  // namespace heatgeo::core
