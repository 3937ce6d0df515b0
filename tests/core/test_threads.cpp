// The thread budget (PrepareOptions::threads, QueryOptions::threads) changes
// how a query's work is split, never what it computes: on meshes large
// enough that every parallel path runs (solves, field steps, far-field
// scans, chunks side by side, read-out: from 20k vertices, tuning.h's
// kParallelSolveMin and kSupernodalThreshold), every budget gives the one-thread
// result to round-off. The reference is the same solver on one thread, so
// this holds the splitting, not the method (the accuracy tests hold that).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"

namespace heatgeo::core {
namespace {

// Round-off only: the splits reorder sums (field step buffers, solve
// schedules), nothing else.
constexpr double kRelative = 1e-12;
// One and two threads, an odd count, and more threads than this machine or
// the work has parts for.
constexpr unsigned kBudgets[] = {1, 2, 3, 8};

// Deterministic source sets spread over the mesh: single vertices, a vertex
// with a surface point, and every fifth set a vertex in each half of the
// vertex range (on concatenated meshes, in each component).
std::vector<std::vector<Source>> sourceSets(const Mesh& mesh, std::size_t count) {
  const auto nv = static_cast<std::uint32_t>(mesh.numVertices());
  const auto nf = static_cast<std::uint32_t>(mesh.numFaces());
  std::vector<std::vector<Source>> sets;
  for (std::uint32_t k = 0; k < count; ++k) {
    std::vector<Source> set{Source::atVertex((k * 7919u + 13u) % nv)};
    if (k % 3 == 1) set.push_back(Source::atPoint((k * 104729u) % nf, {0.2, 0.3, 0.5}));
    if (k % 5 == 4) set.push_back(Source::atVertex(nv - 1 - (k * 31u) % (nv / 2)));
    sets.push_back(set);
  }
  return sets;
}

// got equals want to kRelative of want's largest finite value; unreached
// vertices (+inf) match exactly.
void expectClose(const std::vector<double>& want, const std::vector<double>& got,
                 const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  double largest = 0, worst = 0;
  std::size_t inf_mismatches = 0;
  for (std::size_t v = 0; v < want.size(); ++v) {
    if (std::isinf(want[v]) || std::isinf(got[v])) {
      inf_mismatches += std::isinf(want[v]) != std::isinf(got[v]);
      continue;
    }
    largest = std::max(largest, std::abs(want[v]));
    worst = std::max(worst, std::abs(got[v] - want[v]));
  }
  EXPECT_EQ(inf_mismatches, 0u) << what;
  EXPECT_GT(largest, 0) << what;
  EXPECT_LE(worst, kRelative * largest) << what << ": " << worst / largest << " of the largest";
}

// Single queries and batches of 1, 7 (a part chunk, in columns) and 24 sets
// (three full chunks, side by side) at every budget against the same
// solver's one-thread results for the same call.
void expectBudgetsAgree(const HeatSolver& solver, const Mesh& mesh) {
  const auto sets = sourceSets(mesh, 24);
  const QueryOptions one{.threads = 1};
  const std::vector<double> single = solver.distance(sets[1], one);
  for (unsigned threads : kBudgets) {
    const QueryOptions options{.threads = threads};
    const std::string budget = std::to_string(threads) + " threads";
    expectClose(single, solver.distance(sets[1], options), budget + ", single query");
  }
  for (std::size_t size : {1, 7, 24}) {
    const auto batch = std::span(sets).first(size);
    const auto want = solver.distanceBatch(batch, one);
    for (unsigned threads : kBudgets) {
      const auto got = solver.distanceBatch(batch, QueryOptions{.threads = threads});
      ASSERT_EQ(got.size(), size);
      for (std::size_t k = 0; k < size; ++k) {
        expectClose(want[k], got[k],
                    std::to_string(threads) + " threads, batch of " + std::to_string(size) +
                        ", set " + std::to_string(k));
      }
    }
  }
}

// The flips alone: these meshes are in the range the default refines, which
// would make each solver larger without putting another step in play.
PrepareOptions withThreads(unsigned threads) {
  PrepareOptions options;
  options.laplacian = LaplacianKind::kIntrinsicDelaunay;
  options.threads = threads;
  return options;
}

TEST(Threads, ClosedSurface) {
  // No boundary: Neumann heat alone, full chunks kept interleaved.
  const Mesh mesh = torus(200, 120);  // 24,000 vertices
  const auto solver = HeatSolver::prepare(mesh, withThreads(8));
  ASSERT_TRUE(solver->stats().supernodal);
  ASSERT_GE(solver->stats().solve_threads, 2u);
  EXPECT_EQ(solver->stats().threads, 8u);
  expectBudgetsAgree(*solver, mesh);
}

TEST(Threads, BoundaryAndComponents) {
  // Two components, one with boundary: Neumann and Dirichlet heat solved
  // side by side, one pinned vertex per component, and sets that reach one
  // component only (the other stays +inf).
  const Mesh mesh = concatenate(torus(120, 100), grid(110, 110));  // 12,000 + 12,321
  const auto solver = HeatSolver::prepare(mesh, withThreads(8));
  ASSERT_TRUE(solver->stats().supernodal);
  ASSERT_EQ(solver->stats().components, 2u);
  ASSERT_GT(solver->stats().boundary_vertices, 0u);
  expectBudgetsAgree(*solver, mesh);
}

TEST(Threads, FarFieldContinuation) {
  // A small time step: the heat underflows far from the sources, and the
  // continuation's scans and solves run, in columns and in interleaved chunks.
  const Mesh mesh = torus(200, 120);
  PrepareOptions options = withThreads(8);
  options.time_factor = 0.001;
  const auto solver = HeatSolver::prepare(mesh, options);
  QueryTiming timing;
  const auto sets = sourceSets(mesh, 16);
  solver->distanceBatch(sets, QueryOptions{.threads = 1}, &timing);
  ASSERT_GT(timing.continuation_solves, 0);
  expectBudgetsAgree(*solver, mesh);
}

TEST(Threads, SimplicialFactors) {
  // CHOLMOD's own simplicial solves, in the operators' order (no query
  // order): the field step and read-out still split.
  const Mesh mesh = grid(160, 140);  // 22,701 vertices, with boundary
  PrepareOptions options = withThreads(8);
  options.method = FactorMethod::kSimplicial;
  const auto solver = HeatSolver::prepare(mesh, options);
  ASSERT_FALSE(solver->stats().supernodal);
  expectBudgetsAgree(*solver, mesh);
}

TEST(Threads, PrepareBudgetsAgree) {
  // Prepare on 1, 2, 3 and 8 threads (factorizations one after another or
  // side by side, solve schedules for that many), each solver queried on its own
  // budget: the distances of the one-thread solver. A mesh with boundary and
  // a far field, so that every step is in play.
  const Mesh mesh = grid(170, 140, 17.0, 14.0);  // 24,111 vertices
  PrepareOptions options = withThreads(1);
  options.time_factor = 0.02;
  const auto reference = HeatSolver::prepare(mesh, options);
  const auto sets = sourceSets(mesh, 16);
  QueryTiming timing;
  const auto want_batch = reference->distanceBatch(sets, &timing);
  ASSERT_GT(timing.continuation_solves, 0);
  const auto want_single = reference->distance(sets[0]);
  for (unsigned threads : kBudgets) {
    if (threads == 1) continue;  // the reference
    options.threads = threads;
    const auto solver = HeatSolver::prepare(mesh, options);
    EXPECT_EQ(solver->stats().threads, threads);
    const std::string budget = "prepared on " + std::to_string(threads) + " threads";
    expectClose(want_single, solver->distance(sets[0]), budget + ", single query");
    const auto got = solver->distanceBatch(sets);
    for (std::size_t k = 0; k < sets.size(); ++k) {
      expectClose(want_batch[k], got[k], budget + ", set " + std::to_string(k));
    }
  }
}

}  // namespace
}  // namespace heatgeo::core
