// The Cholesky wrapper's own supernodal solves. Small supernodes are stored
// inverted ([L_d^-1; L_o L_d^-1]), so every path of that solve (one and
// several right-hand sides, loops and BLAS, one and several threads) is held to
// A x = b and the far field to a simplicial factor solved by CHOLMOD itself,
// with double entries and with compact ones (FactorOptions::compact).
// And the solves on a part of the rows: a far-field continuation asks for the
// heat beyond its frontier only, and the backward solve then skips the
// supernodes no wanted row depends on. Those rows must come out exactly as in
// a full solve, whichever solve path the factor takes.
#include <gtest/gtest.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <random>
#include <vector>

#include "cholmod_solver.h"
#include "heatgeo/generators.h"
#include "heatgeo/operators.h"

namespace heatgeo::core::detail {
namespace {

// M + m h² L on `mesh`, by default a 200 × 200 grid (40k vertices): the heat
// system of a query.
SparseMatrix heatSystem(double m = 1.0, const Mesh& mesh = grid(199, 199, 1.0, 1.0)) {
  const EdgeLengths lengths = edgeLengths(mesh);
  const SparseMatrix laplacian = cotanLaplacian(mesh, lengths);
  const Eigen::VectorXd mass = lumpedMass(mesh, lengths);
  const double t = m * lengths.mean_edge_length * lengths.mean_edge_length;
  SparseMatrix lower = SparseMatrix(laplacian * t).triangularView<Eigen::Lower>();
  for (int col = 0; col < lower.outerSize(); ++col) {
    for (SparseMatrix::InnerIterator it(lower, col); it; ++it) {
      if (it.row() == col) it.valueRef() += mass[col];
    }
  }
  lower.makeCompressed();
  return lower;
}

// A heat system's solution falls by hundreds of decades across the grid (at
// m = 0.05 from a corner to below 1e-250, as on a large mesh's far field at m = 1);
// CHOLMOD's simplicial solve does plain substitution, and on this M-matrix
// neither it nor the inverted blocks subtract, so both keep tiny values to
// round-off relative to themselves.
TEST(CholeskyFactor, SupernodalSolvesMatchPlainSubstitution) {
  const SparseMatrix lower = heatSystem(0.05);
  const auto n = static_cast<Eigen::Index>(lower.rows());
  const SparseMatrix full = SparseMatrix(lower.selfadjointView<Eigen::Lower>());
  const CholeskyConfig plain_config{.supernodal = false, .solve_threads = 1};
  const CholeskySymbolic plain_symbolic(lower, plain_config);
  const CholeskyFactor plain(plain_symbolic, lower);

  // 8 columns: unit heat at one vertex (a query), 20 vertices, and dense
  // random values; solved one by one (k = 1), all at once (k = 8), and the
  // first three at once.
  const Eigen::Index k = 8;
  std::mt19937 rng(11);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, k);
  b(n / 2 + 100, 0) = 1.0;
  b(3, 1) = 1.0;
  for (int i = 0; i < 20; ++i) b(static_cast<Eigen::Index>(rng() % n), 2) = 1.0;
  for (Eigen::Index c = 3; c < k; ++c) {
    for (Eigen::Index v = 0; v < n; ++v) b(v, c) = (rng() % 1000) / 1000.0;
  }
  Eigen::MatrixXd reference(n, k);
  plain.solve(b.data(), reference.data(), static_cast<std::size_t>(k));
  double smallest = 1.0;
  for (Eigen::Index v = 0; v < n; ++v) {
    if (reference(v, 1) > 0) smallest = std::min(smallest, reference(v, 1));
  }
  ASSERT_LT(smallest, 1e-250);  // the far field is exercised

  std::size_t double_bytes = 0;
  for (const auto& [two_threads, compact] :
       {std::pair{true, false}, {false, false}, {true, true}, {false, true}}) {
    SCOPED_TRACE(two_threads ? "two threads" : "one thread");
    SCOPED_TRACE(compact ? "compact" : "double");
    const CholeskyConfig config{.supernodal = true, .solve_threads = two_threads ? 2u : 1u};
    const unsigned threads = two_threads ? 2 : 1;
    const CholeskySymbolic symbolic(lower, config);
    const CholeskyFactor factor(symbolic, lower, {.compact = compact});
    ASSERT_EQ(factor.solveThreads(), threads);
    if (compact) {
      EXPECT_LT(static_cast<double>(factor.bytes()), 0.7 * static_cast<double>(double_bytes));
    } else {
      double_bytes = factor.bytes();
    }
    Eigen::MatrixXd batched(n, k), single(n, k), three(n, 3);
    factor.solve(b.data(), batched.data(), static_cast<std::size_t>(k), threads);
    for (Eigen::Index c = 0; c < k; ++c) {
      factor.solve(b.col(c).data(), single.col(c).data(), 1, threads);
    }
    // Three at once (solved as eight, five of them zero, on compact
    // blocks): the batch's first three columns, to round-off.
    factor.solve(b.data(), three.data(), 3, threads);
    for (Eigen::Index c = 0; c < 3; ++c) {
      SCOPED_TRACE(c);
      EXPECT_LT((three.col(c) - batched.col(c)).norm(), 1e-12 * batched.col(c).norm());
    }
    // In the factor's own row order (how HeatSolver's queries solve): the
    // same solves without the permutations, so the same values bit for bit.
    const int* order = factor.supernodalOrder();
    ASSERT_NE(order, nullptr);
    Eigen::MatrixXd b_ordered(n, k), batched_ordered(n, k), single_ordered(n, k);
    for (Eigen::Index i = 0; i < n; ++i) b_ordered.row(i) = b.row(order[i]);
    factor.solveInFactorOrder(b_ordered.data(), batched_ordered.data(), static_cast<std::size_t>(k),
                              nullptr, threads);
    for (Eigen::Index c = 0; c < k; ++c) {
      factor.solveInFactorOrder(b_ordered.col(c).data(), single_ordered.col(c).data(), 1, nullptr,
                                threads);
    }
    std::size_t differ = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index c = 0; c < k; ++c) {
        differ += batched_ordered(i, c) != batched(order[i], c);
        differ += single_ordered(i, c) != single(order[i], c);
      }
    }
    EXPECT_EQ(differ, 0u);
    for (const Eigen::MatrixXd* x : {&batched, &single}) {
      for (Eigen::Index c = 0; c < k; ++c) {
        SCOPED_TRACE(c);
        const double residual = (full * x->col(c) - b.col(c)).norm() / b.col(c).norm();
        // Relative agreement wherever the value is a normal double.
        double worst = 0;
        for (Eigen::Index v = 0; v < n; ++v) {
          const double r = reference(v, c);
          if (r > 1e-300) worst = std::max(worst, std::abs((*x)(v, c) - r) / r);
        }
        // Compact entries are rounded to 2^-21 (4.8e-7) relative: the
        // residual of a backward error of that order (measured 3-5e-7), and
        // relative errors of a few times it down to 1e-250 (measured 1.6e-6
        // at most), since no sum cancels.
        EXPECT_LT(residual, compact ? 2e-6 : 1e-12);
        EXPECT_LT(worst, compact ? 2e-5 : 1e-9);
      }
    }
  }
}

struct Path {
  const char* name;
  CholeskyConfig config;
  bool compact = false;
};

TEST(CholeskyFactor, WantedRowsMatchTheFullSolve) {
  const SparseMatrix lower = heatSystem();
  const auto n = static_cast<std::size_t>(lower.rows());
  const SparseMatrix full = SparseMatrix(lower.selfadjointView<Eigen::Lower>());

  // Three right-hand sides with a few nonzeros each (a continuation's
  // frontier is sparse), and the rows of one side of the grid wanted.
  const std::size_t k = 3;
  std::mt19937 rng(7);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), k);
  for (Eigen::Index c = 0; c < static_cast<Eigen::Index>(k); ++c) {
    for (int i = 0; i < 20; ++i) b(static_cast<Eigen::Index>(rng() % n), c) = 1.0;
  }
  std::vector<char> wanted(n, 0);
  std::size_t wanted_count = 0;
  for (std::size_t v = 0; v < n; ++v) {
    wanted[v] = (v % 200) > 140 || rng() % 100 == 0;  // x > 0.7 and scattered rows
    wanted_count += wanted[v];
  }
  ASSERT_GT(wanted_count, n / 5);
  ASSERT_LT(wanted_count, n / 2);

  Path paths[5];
  paths[0] = {"supernodal, two threads", {.supernodal = true, .solve_threads = 2}};
  paths[1] = {"supernodal, one thread", {.supernodal = true, .solve_threads = 1}};
  paths[2] = {"supernodal with simplicial solves",
              {.supernodal = true, .simplicial_solves = true, .solve_threads = 1}};
  paths[3] = {"simplicial", {.supernodal = false, .solve_threads = 1}};
  paths[4] = {"supernodal, compact", {.supernodal = true, .solve_threads = 2}, true};
  for (const Path& path : paths) {
    SCOPED_TRACE(path.name);
    const CholeskySymbolic symbolic(lower, path.config);
    const CholeskyFactor factor(symbolic, lower, {.compact = path.compact});
    const unsigned threads = path.config.solve_threads;
    if (path.config.supernodal && threads > 1) {
      ASSERT_EQ(factor.solveThreads(), threads);  // the two-thread schedule is exercised
    }
    Eigen::MatrixXd x_full(b.rows(), b.cols()), x_part(b.rows(), b.cols());
    factor.solve(b.data(), x_full.data(), k, threads);
    factor.solve(b.data(), x_part.data(), k, wanted, threads);

    // The full solve is right (independent of the factor: A x = b; see
    // SupernodalSolvesMatchPlainSubstitution for compact entries)...
    EXPECT_LT((full * x_full - b).norm() / b.norm(), path.compact ? 2e-6 : 1e-10);
    // ...and the partial one equals it bit for bit where wanted, 0 elsewhere.
    std::size_t mismatches = 0, nonzero_elsewhere = 0;
    for (Eigen::Index c = 0; c < static_cast<Eigen::Index>(k); ++c) {
      for (std::size_t v = 0; v < n; ++v) {
        const auto r = static_cast<Eigen::Index>(v);
        if (wanted[v]) {
          mismatches += x_part(r, c) != x_full(r, c);
        } else {
          nonzero_elsewhere += x_part(r, c) != 0.0;
        }
      }
    }
    EXPECT_EQ(mismatches, 0u);
    EXPECT_EQ(nonzero_elsewhere, 0u);
  }
}

// The full-range solve (CholeskyFactor::fullRange, tuning::kHeatPeak): a right-hand side scaled to peak near 1e290 keeps full
// relative precision down to 1e-280, 570 orders of magnitude below the
// peak, where the threshold relative to the peak stops at 295. The truth is
// independent: Eigen's own simplicial Cholesky in long double, whose
// exponent reaches 1e-4951, so nothing it computes here underflows. A strip
// 2000 edges long and 20 wide: the heat falls by ~e^-1 an edge along it (to
// ~1e-870), while the factor, whose dense blocks span the strip's width,
// keeps every entry far above underflow (fullRange holds).
TEST(CholeskyFactor, FullRangeSolvesKeepPrecisionFarBelowThePeak) {
  SparseMatrix lower = heatSystem(1.0, grid(2000, 20, 200.0, 2.0));
  const double mean_diagonal = lower.diagonal().mean();
  lower /= mean_diagonal;  // factor entries of order 1, as the heat solver's
  const auto n = static_cast<Eigen::Index>(lower.rows());
  using LongMatrix = Eigen::SparseMatrix<long double>;
  const LongMatrix lower_long = lower.cast<long double>();
  const Eigen::SimplicialLLT<LongMatrix, Eigen::Lower> reference(lower_long);
  ASSERT_EQ(reference.info(), Eigen::Success);

  const Eigen::Index k = 2;               // heat at a corner, and in the middle of a long side
  const double scale = std::exp2(960.0);  // ~1e289
  const Eigen::Index sources[k] = {0, 1000};
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, k);
  for (Eigen::Index c = 0; c < k; ++c) b(sources[c], c) = scale;
  for (const auto& [two_threads, compact] :
       {std::pair{true, false}, {false, false}, {true, true}, {false, true}}) {
    SCOPED_TRACE(two_threads ? "two threads" : "one thread");
    SCOPED_TRACE(compact ? "compact" : "double");
    const CholeskyConfig config{.supernodal = true, .solve_threads = two_threads ? 2u : 1u};
    const unsigned threads = two_threads ? 2 : 1;
    const CholeskySymbolic symbolic(lower, config);
    const CholeskyFactor factor(symbolic, lower, {.check_range = true, .compact = compact});
    ASSERT_TRUE(factor.fullRange());
    ASSERT_EQ(factor.solveThreads(), threads);
    Eigen::MatrixXd batched(n, k), single(n, k);
    factor.solve(b.data(), batched.data(), static_cast<std::size_t>(k), threads);
    for (Eigen::Index c = 0; c < k; ++c) {
      factor.solve(b.col(c).data(), single.col(c).data(), 1, threads);
    }
    for (Eigen::Index c = 0; c < k; ++c) {
      SCOPED_TRACE(c);
      Eigen::Matrix<long double, Eigen::Dynamic, 1> unit =
          Eigen::Matrix<long double, Eigen::Dynamic, 1>::Zero(n);
      unit(sources[c]) = 1;
      const Eigen::Matrix<long double, Eigen::Dynamic, 1> truth = reference.solve(unit);
      const long double peak = truth.maxCoeff();
      for (const Eigen::MatrixXd* x : {&batched, &single}) {
        double worst = 0;
        long double lowest = 1;  // relative to the peak, among the values compared
        for (Eigen::Index v = 0; v < n; ++v) {
          const long double r = truth(v) * scale;
          if (r < 1e-280L) continue;
          lowest = std::min(lowest, truth(v) / peak);
          worst = std::max(worst, static_cast<double>(std::abs((*x)(v, c) - r) / r));
        }
        // Compact: the entries' rounding adds up along the heat's path
        // (2000 edges here; measured 5.3e-6 and 7.9e-6).
        EXPECT_LT(worst, compact ? 1e-4 : 1e-9);
        EXPECT_LT(lowest, c == 0 ? 1e-400L : 1e-200L);  // past a relative threshold's 1e-295
      }
    }
  }
}

// fullRange is false wherever its argument does not hold: a factor entry
// (or an inverted block's) that underflowed, or a positive entry off the
// diagonal; and unless it was asked for.
SparseMatrix lowerOf(int n, const std::vector<std::array<double, 3>>& entries) {
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 1.0);
  for (const auto& [i, j, v] : entries) t.emplace_back(static_cast<int>(i), static_cast<int>(j), v);
  SparseMatrix lower(n, n);
  lower.setFromTriplets(t.begin(), t.end());
  lower.makeCompressed();
  return lower;
}

TEST(CholeskyFactor, FullRangeIsCheckedNotAssumed) {
  const std::vector<int> identity3{0, 1, 2}, identity4{0, 1, 2, 3};
  const CholeskyConfig supernodal{.supernodal = true, .solve_threads = 1};
  const CholeskyConfig simplicial{.supernodal = false, .solve_threads = 1};
  auto check = [](const SparseMatrix& lower, const CholeskyConfig& config,
                  const std::vector<int>& order, bool check_range = true) {
    const CholeskySymbolic symbolic(lower, config, &order);
    return CholeskyFactor(symbolic, lower, {.check_range = check_range}).fullRange();
  };
  // A path 0-1-2, couplings -1e-170. L's entries are all normal, but the
  // three columns form one supernode, inverted, whose entry (2, 0) is their
  // product, ~1e-340: zero in double, not in exact arithmetic.
  const SparseMatrix path = lowerOf(3, {{1, 0, -1e-170}, {2, 1, -1e-170}});
  EXPECT_TRUE(check(path, simplicial, identity3));
  EXPECT_FALSE(check(path, supernodal, identity3));
  // A 4-cycle, couplings -1e-200: eliminating vertex 0 first fills (3, 1)
  // with a product ~1e-400 in L itself.
  const SparseMatrix cycle =
      lowerOf(4, {{1, 0, -1e-200}, {3, 0, -1e-200}, {2, 1, -1e-200}, {3, 2, -1e-200}});
  EXPECT_FALSE(check(cycle, simplicial, identity4));
  EXPECT_FALSE(check(cycle, supernodal, identity4));
  // The same cycle with couplings of a heat system: in range...
  const SparseMatrix heat_cycle =
      lowerOf(4, {{1, 0, -0.2}, {3, 0, -0.2}, {2, 1, -0.2}, {3, 2, -0.2}});
  EXPECT_TRUE(check(heat_cycle, simplicial, identity4));
  EXPECT_TRUE(check(heat_cycle, supernodal, identity4));
  EXPECT_FALSE(check(heat_cycle, supernodal, identity4, false));  // not asked
  // ...but not once one coupling is positive (still positive definite).
  const SparseMatrix signed_cycle =
      lowerOf(4, {{1, 0, -0.2}, {3, 0, 0.2}, {2, 1, -0.2}, {3, 2, -0.2}});
  EXPECT_FALSE(check(signed_cycle, simplicial, identity4));
  EXPECT_FALSE(check(signed_cycle, supernodal, identity4));
  // One supernode of 100 columns, past one 64-bit word of the check's bit
  // sets: paths with couplings between i and i + step, the full lower
  // triangle as their pattern (explicit zeros), couplings -0.1 but for the
  // two from 80 (at -1e-170 the inverted block's entry (80 + 2 step, 80) is
  // ~1e-340; at -1e-100 every entry is normal, (99, 0) at least ~1e-297).
  // Step 2 makes two interleaved paths, where no column reaches the next one
  // and the check follows reachability word by word; step 1 one dense path,
  // whose columns it finds reaching every later row without the words.
  auto paths = [](int step, double middle) {
    std::vector<std::array<double, 3>> entries;
    for (int i = 1; i < 100; ++i) {
      for (int j = 0; j < i; ++j) {
        const double coupling = i == 80 + step || i == 80 + 2 * step ? middle : -0.1;
        entries.push_back(
            {static_cast<double>(i), static_cast<double>(j), j == i - step ? coupling : 0.0});
      }
    }
    return lowerOf(100, entries);
  };
  std::vector<int> identity100(100);
  for (int i = 0; i < 100; ++i) identity100[static_cast<std::size_t>(i)] = i;
  for (const int step : {2, 1}) {
    SCOPED_TRACE(step);
    EXPECT_TRUE(check(paths(step, -1e-170), simplicial, identity100));
    EXPECT_FALSE(check(paths(step, -1e-170), supernodal, identity100));
    EXPECT_TRUE(check(paths(step, -1e-100), supernodal, identity100));
  }
}

// Each factorization reads its matrix permuted as the symbolic analysis laid
// it out (see core/src/cholesky/permuted_pattern.h), which holds only for
// a matrix of exactly the analyzed pattern; any other goes through
// cholmod_factorize. Either way a factor must solve its own matrix (A x = b
// to round-off): the analyzed heat system; the same with a tenth of its
// couplings removed (fewer entries); and on four vertices, a matrix with
// as many entries as the analyzed one, column by column, but one of them at
// another row, (3, 1) rather than (2, 1) (fill of the analyzed pattern, so
// within the factor's), which must not be read as if it were where the
// analyzed pattern had its entry.
TEST(CholeskyFactor, FactorsItsOwnMatrixWhateverThePattern) {
  const SparseMatrix heat = heatSystem(1.0, grid(59, 59, 1.0, 1.0));
  SparseMatrix fewer = heat;
  int count = 0;
  fewer.prune([&](Eigen::Index i, Eigen::Index j, double) { return i == j || ++count % 10 != 0; });
  fewer.makeCompressed();
  ASSERT_LT(fewer.nonZeros(), heat.nonZeros());
  const SparseMatrix analyzed4 = lowerOf(4, {{1, 0, -0.3}, {3, 0, -0.3}, {2, 1, -0.3}});
  const SparseMatrix moved4 = lowerOf(4, {{1, 0, -0.3}, {3, 0, -0.3}, {3, 1, -0.3}});
  ASSERT_EQ(analyzed4.nonZeros(), moved4.nonZeros());
  const std::vector<int> identity4{0, 1, 2, 3};
  for (const bool supernodal : {false, true}) {
    SCOPED_TRACE(supernodal ? "supernodal" : "simplicial");
    const CholeskyConfig config{.supernodal = supernodal, .solve_threads = 1};
    for (const auto& [matrix, analyzed] : {std::pair{&heat, &heat},
                                           {&fewer, &heat},
                                           {&analyzed4, &analyzed4},
                                           {&moved4, &analyzed4}}) {
      const CholeskySymbolic symbolic(*analyzed, config,
                                      analyzed == &analyzed4 ? &identity4 : nullptr);
      const CholeskyFactor factor(symbolic, *matrix);
      const auto n = static_cast<Eigen::Index>(matrix->rows());
      std::mt19937 rng(5);
      Eigen::VectorXd b(n), x(n);
      for (Eigen::Index v = 0; v < n; ++v) b[v] = 0.5 + (rng() % 1000) / 1000.0;
      factor.solve(b.data(), x.data(), 1);
      const SparseMatrix full = SparseMatrix(matrix->selfadjointView<Eigen::Lower>());
      // Diagonally dominant, entries of order 1: well conditioned.
      EXPECT_LT((full * x - b).lpNorm<Eigen::Infinity>(), 1e-12 * b.lpNorm<Eigen::Infinity>());
    }
  }
}

// Solves on any number of threads agree with the serial solve to round-off,
// whatever the thread count the schedule was built for: the threads sum the
// updates of the tree's top rows in another order, nothing else. Every
// supernodal solve (plain, wanted rows, factor order, interleaved), double
// and compact factors, one, three and eight right-hand sides.
double relativeDifference(const Eigen::MatrixXd& x, const Eigen::MatrixXd& reference) {
  double worst = 0;
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    worst = std::max(worst, (x.col(c) - reference.col(c)).norm() / reference.col(c).norm());
  }
  return worst;
}

// Solves with schedules built for each of `builts` threads, called with each
// of `widths` threads, against a factor without a schedule: plain,
// wanted-rows (exact zeros elsewhere), factor-order and interleaved solves
// of `ks` right-hand sides, double and compact factors.
void expectSchedulesMatchSerial(std::initializer_list<unsigned> builts,
                                std::initializer_list<unsigned> widths,
                                std::initializer_list<Eigen::Index> ks) {
  const SparseMatrix lower = heatSystem(1.0, grid(149, 149, 1.0, 1.0));  // 22.5k vertices
  const auto n = static_cast<Eigen::Index>(lower.rows());
  std::mt19937 rng(3);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, 8);
  for (Eigen::Index c = 0; c < 4; ++c) {  // sparse: a few sources each
    for (int i = 0; i < 5; ++i) b(static_cast<Eigen::Index>(rng() % n), c) = 1.0;
  }
  for (Eigen::Index c = 4; c < 8; ++c) {  // dense
    for (Eigen::Index v = 0; v < n; ++v) b(v, c) = 0.5 + (rng() % 1000) / 1000.0;
  }
  std::vector<char> wanted(static_cast<std::size_t>(n));
  for (auto& w : wanted) w = rng() % 3 == 0;

  for (const bool compact : {false, true}) {
    SCOPED_TRACE(compact ? "compact" : "double");
    // The serial reference: a factor without a schedule.
    const CholeskySymbolic serial_symbolic(lower, {.supernodal = true, .solve_threads = 1});
    const CholeskyFactor serial(serial_symbolic, lower, {.compact = compact});
    ASSERT_EQ(serial.solveThreads(), 1u);
    const int* order = serial.supernodalOrder();
    Eigen::MatrixXd b_ordered(n, 8);
    for (Eigen::Index i = 0; i < n; ++i) b_ordered.row(i) = b.row(order[i]);
    for (const unsigned built : builts) {
      SCOPED_TRACE(built);
      const CholeskySymbolic symbolic(lower, {.supernodal = true, .solve_threads = built});
      const CholeskyFactor factor(symbolic, lower, {.compact = compact});
      // The schedule splits the tree into as many parts as threads (at
      // most), and into more than two where more threads are allowed.
      ASSERT_LE(factor.solveThreads(), built);
      ASSERT_GE(factor.solveThreads(), std::min(built, 3u));
      ASSERT_TRUE(std::equal(order, order + n, factor.supernodalOrder()));  // one order
      for (const Eigen::Index k : ks) {
        SCOPED_TRACE(k);
        Eigen::MatrixXd plain(n, k), part(n, k), ordered(n, k);
        serial.solve(b.data(), plain.data(), static_cast<std::size_t>(k));
        serial.solve(b.data(), part.data(), static_cast<std::size_t>(k), wanted);
        serial.solveInFactorOrder(b_ordered.data(), ordered.data(), static_cast<std::size_t>(k));
        for (const unsigned threads : widths) {
          SCOPED_TRACE(threads);
          Eigen::MatrixXd x(n, k), x_part(n, k), x_ordered(n, k);
          factor.solve(b.data(), x.data(), static_cast<std::size_t>(k), threads);
          EXPECT_LT(relativeDifference(x, plain), 1e-12);
          factor.solve(b.data(), x_part.data(), static_cast<std::size_t>(k), wanted, threads);
          EXPECT_LT(relativeDifference(x_part, part), 1e-12);
          std::size_t nonzero_elsewhere = 0;
          for (Eigen::Index v = 0; v < n; ++v) {
            for (Eigen::Index c = 0; c < k; ++c) {
              nonzero_elsewhere += !wanted[static_cast<std::size_t>(v)] && x_part(v, c) != 0.0;
            }
          }
          EXPECT_EQ(nonzero_elsewhere, 0u);
          factor.solveInFactorOrder(b_ordered.data(), x_ordered.data(), static_cast<std::size_t>(k),
                                    nullptr, threads);
          EXPECT_LT(relativeDifference(x_ordered, ordered), 1e-12);
          // Interleaved in factor order: row i's k values in a row.
          Eigen::MatrixXd y = b_ordered.leftCols(k).transpose();  // k × n, column i = row i
          factor.solveInterleavedInFactorOrder(y.data(), static_cast<std::size_t>(k), nullptr,
                                               threads);
          EXPECT_LT(relativeDifference(Eigen::MatrixXd(y.transpose()), ordered), 1e-12);
        }
      }
    }
  }
}

// Schedules for 1, 2, 3 and 8 threads (one, two, an odd count, more than
// the tree's top parts) called at each of those widths. Not in
// the ThreadSanitizer stage (its name avoids the concurrency label): the
// instrumented factorizations take minutes there, and the same wide
// schedules run under it through tests/core/test_threads.cpp's prepares.
TEST(CholeskyFactor, AnyScheduleAndCallWidthMatchTheSerialSolve) {
  expectSchedulesMatchSerial({1u, 2u, 3u, 8u}, {1u, 2u, 3u, 8u}, {1, 3, 8});
}

}  // namespace
}  // namespace heatgeo::core::detail
