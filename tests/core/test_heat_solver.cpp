// The prepared solver's contract: zeros at sources, symmetry, the triangle
// inequality, components, surface points, batches, threads, errors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "heatgeo/error.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/operators.h"
#include "test_support.h"

namespace heatgeo::core {
namespace {

std::vector<double> from(const HeatSolver& solver, std::vector<Source> sources) {
  return solver.distance(sources);
}

// `solver`'s single and batched fields equal `ref`'s single ones to
// `tolerance` (+inf exactly) for every set.
void expectSameFields(const HeatSolver& ref, const HeatSolver& solver,
                      const std::vector<std::vector<Source>>& sets, double tolerance = 1e-9) {
  const auto batch = solver.distanceBatch(sets);
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const auto expect = ref.distance(sets[k]);
    const auto single = solver.distance(sets[k]);
    for (std::size_t v = 0; v < expect.size(); ++v) {
      if (std::isinf(expect[v])) {
        EXPECT_EQ(single[v], expect[v]);
        EXPECT_EQ(batch[k][v], expect[v]);
        continue;
      }
      EXPECT_NEAR(single[v], expect[v], tolerance) << "set " << k << " vertex " << v;
      EXPECT_NEAR(batch[k][v], expect[v], tolerance) << "set " << k << " vertex " << v;
    }
  }
}

void expectNoNaN(const std::vector<double>& d) {
  for (double x : d) ASSERT_FALSE(std::isnan(x));
}

// The flips alone, for tests of the solver's machinery on meshes in the
// range the default refines: a larger solver there tests no further step.
PrepareOptions flipsOnly() {
  PrepareOptions options;
  options.laplacian = LaplacianKind::kIntrinsicDelaunay;
  return options;
}

TEST(HeatSolver, ZeroAtSourceAndPositiveElsewhere) {
  const Mesh mesh = torus(40, 20);
  const auto solver = HeatSolver::prepare(mesh);
  for (std::uint32_t s : {0u, 123u, 555u}) {
    const auto d = from(*solver, {Source::atVertex(s)});
    EXPECT_EQ(d[s], 0.0);
    expectNoNaN(d);
    for (std::size_t v = 0; v < d.size(); ++v) {
      if (v != s) {
        EXPECT_GT(d[v], 0.0);
      }
    }
  }
}

// The solver keeps the input as given, even when it solves on an intrinsic
// or refined triangulation: paths and closest points are on the input.
TEST(HeatSolver, KeepsTheInputMesh) {
  const Mesh mesh = torus(12, 8);
  PrepareOptions options;
  options.laplacian = LaplacianKind::kIntrinsicDelaunayRefined;
  const auto solver = HeatSolver::prepare(mesh, options);
  EXPECT_GT(solver->stats().inserted_vertices, 0u);
  EXPECT_EQ(solver->mesh().vertices, mesh.vertices);
  EXPECT_EQ(solver->mesh().faces, mesh.faces);
}

TEST(HeatSolver, ApproximatelySymmetric) {
  // The heat method is not exactly symmetric; on a fine regular mesh
  // d(a,b) and d(b,a) agree to within the discretization error (~1%).
  const Mesh mesh = icosphere(4);
  const auto solver = HeatSolver::prepare(mesh);
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::uint32_t> pick(
      0, static_cast<std::uint32_t>(mesh.numVertices() - 1));
  for (int trial = 0; trial < 5; ++trial) {
    const std::uint32_t a = pick(rng), b = pick(rng);
    const double ab = from(*solver, {Source::atVertex(a)})[b];
    const double ba = from(*solver, {Source::atVertex(b)})[a];
    EXPECT_NEAR(ab, ba, 0.01 * std::max(ab, 0.1)) << a << " " << b;
  }
}

TEST(HeatSolver, TriangleInequality) {
  // d(a,c) <= d(a,b) + d(b,c), up to the discretization error.
  const Mesh mesh = irregularSquare(30, 1.0, 0.3, 2);
  const auto solver = HeatSolver::prepare(mesh);
  std::mt19937 rng(9);
  std::uniform_int_distribution<std::uint32_t> pick(
      0, static_cast<std::uint32_t>(mesh.numVertices() - 1));
  for (int trial = 0; trial < 10; ++trial) {
    const std::uint32_t a = pick(rng), b = pick(rng);
    const auto da = from(*solver, {Source::atVertex(a)});
    const auto db = from(*solver, {Source::atVertex(b)});
    for (std::size_t c = 0; c < da.size(); c += 7) {
      EXPECT_LE(da[c], da[b] + db[c] + 0.02) << a << " " << b << " " << c;
    }
  }
}

TEST(HeatSolver, UnreachableComponentsAreInfinite) {
  Mesh mesh = concatenate(icosphere(2), torus(16, 8));
  mesh.vertices.push_back({5, 5, 5});  // unreferenced: its own component
  const auto solver = HeatSolver::prepare(mesh);
  EXPECT_EQ(solver->stats().components, 3u);
  const std::size_t sphere_n = icosphere(2).numVertices();
  const auto d = from(*solver, {Source::atVertex(0)});
  for (std::size_t v = 0; v < d.size(); ++v) {
    if (v < sphere_n) {
      EXPECT_TRUE(std::isfinite(d[v]));
    } else {
      EXPECT_EQ(d[v], INFINITY);
    }
  }
  // Each component's distances are those of the component alone, with the
  // same time step (t follows the mean edge length of the whole mesh).
  PrepareOptions same_t;
  const double h_alone = meanEdgeLength(icosphere(2));
  same_t.time_factor = solver->stats().time_step / (h_alone * h_alone);
  const auto alone = from(*HeatSolver::prepare(icosphere(2), same_t), {Source::atVertex(0)});
  for (std::size_t v = 0; v < sphere_n; ++v) EXPECT_NEAR(d[v], alone[v], 1e-9);
  // Sources in two components: both finite, the lone vertex still unreachable.
  const auto both =
      from(*solver, {Source::atVertex(0), Source::atVertex(static_cast<std::uint32_t>(sphere_n))});
  EXPECT_TRUE(std::isfinite(both[sphere_n + 5]));
  EXPECT_EQ(both[sphere_n], 0.0);
  EXPECT_EQ(both.back(), INFINITY);
  // A source at the lone vertex: 0 there, unreachable elsewhere.
  const auto lone =
      from(*solver, {Source::atVertex(static_cast<std::uint32_t>(mesh.numVertices() - 1))});
  EXPECT_EQ(lone.back(), 0.0);
  EXPECT_EQ(lone[0], INFINITY);
}

TEST(HeatSolver, CornerPointEqualsVertexSource) {
  const Mesh mesh = icosphere(3);
  const auto solver = HeatSolver::prepare(mesh);
  const Triangle& f = mesh.faces[17];
  const auto at_vertex = from(*solver, {Source::atVertex(f[1])});
  const auto at_point = from(*solver, {Source::atPoint(17, {0.0, 1.0, 0.0})});
  for (std::size_t v = 0; v < at_vertex.size(); ++v) EXPECT_NEAR(at_vertex[v], at_point[v], 1e-12);
  // Unnormalized weights mean the same point.
  const auto scaled = from(*solver, {Source::atPoint(17, {0.0, 3.0, 0.0})});
  for (std::size_t v = 0; v < at_vertex.size(); ++v) EXPECT_NEAR(scaled[v], at_point[v], 1e-12);
}

TEST(HeatSolver, MultiSourceIsCloseToMinimumOfSingles) {
  const Mesh mesh = icosphere(4);
  const auto solver = HeatSolver::prepare(mesh);
  const std::vector<std::uint32_t> srcs = {0, 1000, 2000};
  std::vector<Source> set;
  std::vector<double> minimum(mesh.numVertices(), INFINITY);
  for (std::uint32_t s : srcs) {
    set.push_back(Source::atVertex(s));
    const auto d = from(*solver, {Source::atVertex(s)});
    for (std::size_t v = 0; v < d.size(); ++v) minimum[v] = std::min(minimum[v], d[v]);
  }
  const auto multi = solver->distance(set);
  double sum = 0, max_err = 0, exact_sum = 0;
  for (std::size_t v = 0; v < multi.size(); ++v) {
    sum += std::abs(multi[v] - minimum[v]);
    max_err = std::max(max_err, std::abs(multi[v] - minimum[v]));
    double exact = INFINITY;
    for (std::uint32_t s : srcs) {
      exact = std::min(exact, test::greatCircle(mesh.vertices[s], mesh.vertices[v], 1.0));
    }
    exact_sum += std::abs(multi[v] - exact);
  }
  // Both fields carry the method's own error (single sources here: ~0.017
  // mean absolute on the unit sphere), and near the medial axis between
  // sources the heat method smooths the kink of the minimum. Measured: mean
  // difference 0.026, max 0.083; mean error against the exact minimum 0.019.
  EXPECT_LT(sum / multi.size(), 0.035);
  EXPECT_LT(max_err, 0.12);
  EXPECT_LT(exact_sum / multi.size(), 0.025);
  for (std::uint32_t s : srcs) EXPECT_LT(multi[s], 0.02);
}

TEST(HeatSolver, BatchEqualsSingles) {
  const Mesh mesh = torus(30, 15);
  const auto solver = HeatSolver::prepare(mesh);
  std::vector<std::vector<Source>> sets = {{Source::atVertex(3)},
                                           {Source::atVertex(100), Source::atVertex(250)},
                                           {Source::atPoint(40, {0.2, 0.3, 0.5})}};
  const auto batch = solver->distanceBatch(sets);
  ASSERT_EQ(batch.size(), 3u);
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const auto single = solver->distance(sets[k]);
    for (std::size_t v = 0; v < single.size(); ++v) EXPECT_NEAR(batch[k][v], single[v], 1e-10);
  }
}

TEST(HeatSolver, BatchesLargerThanOneChunkEqualSingles) {
  // Batches are solved 8 sets at a time; 37 sets span five chunks.
  const Mesh mesh = concatenate(torus(24, 12), disk(8));
  const auto solver = HeatSolver::prepare(mesh);
  std::vector<std::vector<Source>> sets;
  for (std::uint32_t i = 0; i < 37; ++i) {
    sets.push_back({Source::atVertex((i * 53) % static_cast<std::uint32_t>(mesh.numVertices()))});
  }
  QueryTiming timing;
  const auto batch = solver->distanceBatch(sets, &timing);
  ASSERT_EQ(batch.size(), sets.size());
  EXPECT_GT(timing.total_ms, 0);
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const auto single = solver->distance(sets[k]);
    for (std::size_t v = 0; v < single.size(); ++v) {
      if (std::isinf(single[v])) {
        EXPECT_EQ(batch[k][v], single[v]);
      } else {
        EXPECT_NEAR(batch[k][v], single[v], 1e-10) << "set " << k;
      }
    }
  }
}

TEST(HeatSolver, ConcurrentQueriesMatchSequential) {
  const Mesh mesh = icosphere(4);
  const auto solver = HeatSolver::prepare(mesh, flipsOnly());
  const int kThreads = 8, kPerThread = 6;
  std::vector<std::vector<double>> expected;
  for (int i = 0; i < kThreads * kPerThread; ++i) {
    expected.push_back(from(*solver, {Source::atVertex(static_cast<std::uint32_t>(i * 37))}));
  }
  std::vector<std::vector<std::vector<double>>> got(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        const int q = t * kPerThread + i;
        got[t].push_back(from(*solver, {Source::atVertex(static_cast<std::uint32_t>(q * 37))}));
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) {
    for (int i = 0; i < kPerThread; ++i) EXPECT_EQ(got[t][i], expected[t * kPerThread + i]);
  }
}

TEST(HeatSolver, FactorMethodsAndOrderingsAgree) {
  const Mesh mesh = disk(25);
  std::vector<double> reference;
  for (FactorMethod method : {FactorMethod::kSimplicial, FactorMethod::kSupernodal}) {
    for (Ordering ordering : {Ordering::kAmd, Ordering::kMetis}) {
      for (unsigned threads : {1u, 2u}) {  // factorizations one after another, side by side
        PrepareOptions opt = flipsOnly();
        opt.method = method;
        opt.ordering = ordering;
        opt.threads = threads;
        opt.compact_factors = false;  // to round-off (see CompactFactorsStayCloseToDoubleOnes)
        const auto solver = HeatSolver::prepare(mesh, opt);
        EXPECT_EQ(solver->stats().supernodal, method == FactorMethod::kSupernodal);
        EXPECT_EQ(solver->stats().metis, ordering == Ordering::kMetis);
        const auto d = from(*solver, {Source::atVertex(7)});
        if (reference.empty()) reference = d;
        for (std::size_t v = 0; v < d.size(); ++v) EXPECT_NEAR(d[v], reference[v], 1e-9);
      }
    }
  }
}

TEST(HeatSolver, SupernodalSolvesMatchSimplicialForBatchesAndSparseRightHandSides) {
  // The supernodal path runs heatgeo's own triangular solves (sparse forward
  // pass, BLAS-3 for batches), with every query vector in the factor's row
  // order; CHOLMOD's simplicial solve, in the mesh's order, is the reference.
  // An unreferenced vertex (its own component) between the two surfaces:
  // unreachable from the others' sources, 0 from its own.
  Mesh mesh = concatenate(disk(20), icosphere(3));
  const auto unreferenced = static_cast<std::uint32_t>(disk(20).numVertices());
  mesh.vertices.insert(mesh.vertices.begin() + unreferenced, Vec3{5, 5, 5});
  for (Triangle& f : mesh.faces) {
    for (std::uint32_t& v : f) v += v >= unreferenced ? 1 : 0;
  }
  PrepareOptions simplicial, supernodal;
  simplicial.method = FactorMethod::kSimplicial;
  supernodal.method = FactorMethod::kSupernodal;
  supernodal.ordering = Ordering::kMetis;
  supernodal.compact_factors = false;  // to round-off (see CompactFactorsStayCloseToDoubleOnes)
  const auto ref = HeatSolver::prepare(mesh, simplicial);
  const auto sup = HeatSolver::prepare(mesh, supernodal);
  ASSERT_TRUE(sup->stats().supernodal);
  const std::vector<std::vector<Source>> sets = {
      {Source::atVertex(0)},
      {Source::atVertex(30), Source::atVertex(static_cast<std::uint32_t>(mesh.numVertices() - 1))},
      {Source::atPoint(100, {0.2, 0.3, 0.5})},
      {Source::atVertex(400), Source::atPoint(7, {1, 1, 1})},
      {Source::atVertex(unreferenced)}};
  expectSameFields(*ref, *sup, sets);
  const auto d = sup->distance(sets[0]);
  EXPECT_TRUE(std::isinf(d[unreferenced]));
  const auto own = sup->distance(sets[4]);
  EXPECT_EQ(own[unreferenced], 0.0);
  EXPECT_TRUE(std::isinf(own[0]));
}

// Compact factors (PrepareOptions::compact_factors, the default) against
// double ones, the same solver otherwise: on a sphere and a disk (two
// components, a boundary, so both heat factors) and on the 4000 × 4 strip,
// whose long thin Poisson system is conditioned worst of the meshes measured
// (docs/performance-solver.md#prepare-policy). There distances moved by at most 1.6e-6 of
// the largest (4.8e-6 with cotan and no far field); the bound is 2e-5 of it,
// against the heat method's own error of ~1e-2. Compact factors hold far
// less memory. (This bounds their departure from double factors; their
// accuracy against independent truth is held by the tests that run them by
// default: HeatAccuracy.SphereErrorFallsWithRefinement's 40,962-vertex
// level and FarField.StripOf2000To1, both supernodal, and the Cholesky tests
// against plain substitution and long double.)
TEST(HeatSolver, CompactFactorsStayCloseToDoubleOnes) {
  for (const Mesh& mesh : {concatenate(icosphere(6), disk(40)), grid(4000, 4, 1000.0, 1.0)}) {
    PrepareOptions compact = flipsOnly(), plain = flipsOnly();
    compact.method = plain.method = FactorMethod::kSupernodal;
    plain.compact_factors = false;
    const auto a = HeatSolver::prepare(mesh, plain);
    const auto b = HeatSolver::prepare(mesh, compact);
    EXPECT_LT(static_cast<double>(b->bytesHeld()), 0.8 * static_cast<double>(a->bytesHeld()));
    const auto last = static_cast<std::uint32_t>(mesh.numVertices() - 1);
    const std::vector<std::vector<Source>> sets = {
        {Source::atVertex(0)},
        {Source::atVertex(last)},
        {Source::atPoint(100, {0.2, 0.3, 0.5})},
        {Source::atVertex(5000), Source::atVertex(last - 50)}};
    double largest = 0;
    for (const auto& set : sets) {
      for (double x : a->distance(set)) {
        if (std::isfinite(x)) largest = std::max(largest, x);
      }
    }
    expectSameFields(*a, *b, sets, 2e-5 * largest);
  }
}

TEST(HeatSolver, TwoThreadSolvesMatchSerialOnes) {
  // Large enough for the two-thread supernodal solve (subtrees of the
  // elimination tree on two threads), with two components so that the tree
  // is a forest; single queries, point sources and a batch.
  const Mesh mesh = concatenate(torus(200, 120), disk(40));  // 24,000 vertices and a disk
  PrepareOptions serial = flipsOnly(), parallel = flipsOnly();
  serial.method = parallel.method = FactorMethod::kSupernodal;
  serial.ordering = parallel.ordering = Ordering::kMetis;
  serial.threads = 1;
  parallel.threads = 2;
  const auto ref = HeatSolver::prepare(mesh, serial);
  const auto par = HeatSolver::prepare(mesh, parallel);
  ASSERT_EQ(ref->stats().solve_threads, 1u);
  ASSERT_EQ(par->stats().solve_threads, 2u);
  const auto last = static_cast<std::uint32_t>(mesh.numVertices() - 1);
  const std::vector<std::vector<Source>> sets = {{Source::atVertex(0)},
                                                 {Source::atVertex(last)},
                                                 {Source::atPoint(1000, {0.2, 0.3, 0.5})},
                                                 {Source::atVertex(5), Source::atVertex(last)}};
  expectSameFields(*ref, *par, sets);
}

TEST(HeatSolver, FullChunksOnLargeMeshesMatchSingles) {
  // On meshes from 20k vertices without boundary, a batch's full chunks of
  // 8 sets stay interleaved from the heat solve to φ (solveBatch); the
  // ninth set here is a chunk of its own, solved in columns. Two components
  // (one pinned vertex each in the Poisson system), and a point source.
  const Mesh mesh = concatenate(icosphere(6), icosphere(5));
  PrepareOptions two_threads;
  two_threads.threads = 2;
  const auto solver = HeatSolver::prepare(mesh, two_threads);
  ASSERT_TRUE(solver->stats().supernodal);
  ASSERT_EQ(solver->stats().solve_threads, 2u);
  std::vector<std::vector<Source>> sets;
  for (std::uint32_t i = 0; i < 8; ++i) sets.push_back({Source::atVertex(i * 5003 + 7)});
  sets[3].push_back(Source::atVertex(45000));  // reaches the second sphere too
  sets.push_back({Source::atPoint(1000, {0.2, 0.3, 0.5})});
  expectSameFields(*solver, *solver, sets);
  // Unreached components stay unreached.
  const auto batch = solver->distanceBatch(sets);
  EXPECT_TRUE(std::isinf(batch[0][45000]));
  EXPECT_TRUE(std::isfinite(batch[3][45000]));
}

TEST(HeatSolver, FullChunksOnRefinedMeshesMatchSingles) {
  // A small mesh in the range kAuto refines to about 100k vertices, with
  // directions from ∇log u, and a time step made small enough that the
  // heat underflows: the interleaved chunk logs its heat and the far-field
  // continuations' fields, as the column path (singles, the ninth set) does.
  const Mesh mesh = icosphere(4);  // 2,562 vertices
  PrepareOptions two_threads;
  two_threads.threads = 2;
  two_threads.time_factor = 0.02;
  const auto solver = HeatSolver::prepare(mesh, two_threads);
  ASSERT_EQ(solver->stats().laplacian, LaplacianKind::kIntrinsicDelaunayRefined);
  ASSERT_GT(solver->stats().inserted_vertices, 20'000u);  // above the interleaved threshold
  ASSERT_TRUE(solver->stats().supernodal);
  std::vector<std::vector<Source>> sets;
  for (std::uint32_t i = 0; i < 8; ++i) sets.push_back({Source::atVertex(i * 311 + 7)});
  sets[2].push_back(Source::atPoint(900, {0.2, 0.3, 0.5}));
  sets.push_back({Source::atVertex(2000)});
  QueryTiming timing;
  solver->distanceBatch(std::span(sets).first(8), QueryOptions{}, &timing);
  EXPECT_GT(timing.continuation_solves, 0);
  expectSameFields(*solver, *solver, sets);
}

TEST(HeatSolver, ConcurrentMetisPreparesAreDeterministic) {
  // METIS keeps its random state in globals: two orderings computed at once
  // must not interleave their draws and give different factors run to run.
  // Two prepares on two threads at once (each also running its ordering on
  // a thread of its own) must give exactly the sequential one's factor and
  // distances.
  const Mesh mesh = concatenate(icosphere(5), disk(30));
  PrepareOptions opt = flipsOnly();
  opt.ordering = Ordering::kMetis;
  const auto ref = HeatSolver::prepare(mesh, opt);
  const std::vector<Source> sources = {Source::atVertex(3), Source::atPoint(100, {0.2, 0.3, 0.5})};
  const auto expect = ref->distance(sources);
  for (int round = 0; round < 3; ++round) {
    std::shared_ptr<const HeatSolver> a, b;
    std::thread other([&] { a = HeatSolver::prepare(mesh, opt); });
    b = HeatSolver::prepare(mesh, opt);
    other.join();
    for (const auto& solver : {a, b}) {
      ASSERT_TRUE(solver->stats().metis);
      EXPECT_EQ(solver->bytesHeld(), ref->bytesHeld());
      EXPECT_EQ(solver->distance(sources), expect);
    }
  }
}

TEST(HeatSolver, TimeFactorChangesSmoothing) {
  // Under tuning::kRefineAlwaysMin vertices: kAuto keeps the flips and t = h².
  const Mesh mesh = icosphere(3);
  PrepareOptions small, large;
  small.time_factor = 1;
  large.time_factor = 100;
  const auto a = HeatSolver::prepare(mesh, small);
  const auto b = HeatSolver::prepare(mesh, large);
  EXPECT_NEAR(b->stats().time_step, 100 * a->stats().time_step, 1e-12);
  const double h = meanEdgeLength(mesh);
  EXPECT_NEAR(a->stats().time_step, h * h, 1e-15);
  const auto da = from(*a, {Source::atVertex(0)});
  const auto db = from(*b, {Source::atVertex(0)});
  double diff = 0;
  for (std::size_t v = 0; v < da.size(); ++v) diff = std::max(diff, std::abs(da[v] - db[v]));
  EXPECT_GT(diff, 1e-3);  // a larger t smooths the distance: the fields differ
}

TEST(HeatSolver, DegenerateAndSliverMeshesGiveFiniteDistances) {
  Mesh mesh = addSlivers(icosphere(3), 0.3, 4);
  // Plus an exactly collinear face and a face with coincident corners.
  const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
  const Vec3 a = mesh.vertices[0], b = mesh.vertices[1];
  mesh.vertices.push_back({(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2});
  mesh.vertices.push_back(a);
  mesh.faces.push_back({0, n, 1});
  mesh.faces.push_back({0, n + 1, 2});
  const auto solver = HeatSolver::prepare(mesh);
  EXPECT_GT(solver->stats().mollify_delta, 0);
  for (std::uint32_t s : {0u, 50u, n, n + 1}) {
    const auto d = from(*solver, {Source::atVertex(s)});
    for (double x : d) ASSERT_TRUE(std::isfinite(x));
    // Still a distance on the unit sphere: nothing beyond a half circumference
    // plus discretization slack.
    for (double x : d) EXPECT_LT(x, 3.5);
  }
}

TEST(HeatSolver, BytesHeldCoversTheFactors) {
  const Mesh mesh = icosphere(5);
  const auto solver = HeatSolver::prepare(mesh);
  // At least the gradient operator's values (6 per face) and two factors of
  // at least n nonzeros each.
  EXPECT_GT(solver->bytesHeld(),
            mesh.numFaces() * 6 * sizeof(double) + 2 * mesh.numVertices() * sizeof(double));
  EXPECT_LT(solver->bytesHeld(), std::size_t{1} << 30);
}

TEST(HeatSolver, RejectsBadInput) {
  const Mesh mesh = icosphere(1);
  const auto solver = HeatSolver::prepare(mesh);
  auto codeOf = [&](std::vector<Source> s) {
    try {
      solver->distance(s);
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::kInternal;
  };
  EXPECT_EQ(codeOf({}), ErrorCode::kInvalidInput);
  EXPECT_EQ(codeOf({Source::atVertex(42)}), ErrorCode::kOutOfRange);
  EXPECT_EQ(codeOf({Source::atPoint(80, {1, 0, 0})}), ErrorCode::kOutOfRange);
  EXPECT_EQ(codeOf({Source::atPoint(0, {NAN, 0, 0})}), ErrorCode::kInvalidInput);
  EXPECT_EQ(codeOf({Source::atPoint(0, {-0.5, 1, 0.5})}), ErrorCode::kInvalidInput);
  EXPECT_EQ(codeOf({Source::atPoint(0, {0, 0, 0})}), ErrorCode::kInvalidInput);

  PrepareOptions bad;
  bad.time_factor = 0;
  EXPECT_THROW(HeatSolver::prepare(mesh, bad), Error);
  bad.time_factor = NAN;
  EXPECT_THROW(HeatSolver::prepare(mesh, bad), Error);
  Mesh empty;
  EXPECT_THROW(HeatSolver::prepare(empty), Error);
  Mesh nan_mesh = mesh;
  nan_mesh.vertices[3][1] = NAN;
  EXPECT_THROW(HeatSolver::prepare(nan_mesh), Error);
  Mesh bad_index = mesh;
  bad_index.faces[2][0] = 1000;
  EXPECT_THROW(HeatSolver::prepare(bad_index), Error);
}

TEST(HeatSolver, DirichletFallsBackToNeumannForBoundarySources) {
  const Mesh mesh = grid(20, 20);
  PrepareOptions opt;
  opt.boundary = BoundaryCondition::kDirichlet;
  const auto dirichlet = HeatSolver::prepare(mesh, opt);
  opt.boundary = BoundaryCondition::kNeumann;
  const auto neumann = HeatSolver::prepare(mesh, opt);
  // Vertex 0 is a corner: a Dirichlet solve would zero its heat.
  const auto d = from(*dirichlet, {Source::atVertex(0)});
  const auto n = from(*neumann, {Source::atVertex(0)});
  for (std::size_t v = 0; v < d.size(); ++v) EXPECT_NEAR(d[v], n[v], 1e-12);
  const std::size_t far = mesh.numVertices() - 1;  // the opposite corner, √2 away
  EXPECT_NEAR(d[far], std::sqrt(2.0), 0.05);
}

}  // namespace
}  // namespace heatgeo::core
