// The Cholesky wrapper's own supernodal solves. Small supernodes are stored
// inverted ([L_d^-1; L_o L_d^-1]), so every path of that solve (one and
// several right-hand sides, loops and BLAS, one and two threads) is held to
// A x = b and the far field to a simplicial factor solved by CHOLMOD itself.
// And the solves on a part of the rows: a far-field continuation asks for the
// heat beyond its frontier only, and the backward solve then skips the
// supernodes no wanted row depends on. Those rows must come out exactly as in
// a full solve, whichever solve path the factor takes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "cholmod_solver.h"
#include "heatgeo/generators.h"
#include "heatgeo/operators.h"

namespace heatgeo::core::detail {
namespace {

// M + m h² L on a 200 × 200 grid (40k vertices): the heat system of a query.
SparseMatrix heatSystem(double m = 1.0) {
  const Mesh mesh = grid(199, 199, 1.0, 1.0);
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
  const CholeskyConfig plain_config{.supernodal = false, .parallel_solves = false};
  const CholeskySymbolic plain_symbolic(lower, plain_config);
  const CholeskyFactor plain(plain_symbolic, lower);

  // 8 columns: unit heat at one vertex (a query), 20 vertices, and dense
  // random values; solved one by one (k = 1) and all at once (k = 8).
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

  for (const bool two_threads : {true, false}) {
    SCOPED_TRACE(two_threads ? "two threads" : "one thread");
    const CholeskyConfig config{.supernodal = true, .parallel_solves = two_threads};
    const CholeskySymbolic symbolic(lower, config);
    const CholeskyFactor factor(symbolic, lower);
    ASSERT_EQ(factor.parallel(), two_threads);
    Eigen::MatrixXd batched(n, k), single(n, k);
    factor.solve(b.data(), batched.data(), static_cast<std::size_t>(k));
    for (Eigen::Index c = 0; c < k; ++c) factor.solve(b.col(c).data(), single.col(c).data(), 1);
    for (const Eigen::MatrixXd* x : {&batched, &single}) {
      for (Eigen::Index c = 0; c < k; ++c) {
        SCOPED_TRACE(c);
        EXPECT_LT((full * x->col(c) - b.col(c)).norm() / b.col(c).norm(), 1e-12);
        // Relative agreement wherever the value is a normal double.
        double worst = 0;
        for (Eigen::Index v = 0; v < n; ++v) {
          const double r = reference(v, c);
          if (r > 1e-300) worst = std::max(worst, std::abs((*x)(v, c) - r) / r);
        }
        EXPECT_LT(worst, 1e-9);
      }
    }
  }
}

struct Path {
  const char* name;
  CholeskyConfig config;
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

  Path paths[4];
  paths[0] = {"supernodal, two threads", {.supernodal = true, .parallel_solves = true}};
  paths[1] = {"supernodal, one thread", {.supernodal = true, .parallel_solves = false}};
  paths[2] = {"supernodal with simplicial solves",
              {.supernodal = true, .simplicial_solves = true, .parallel_solves = false}};
  paths[3] = {"simplicial", {.supernodal = false, .parallel_solves = false}};
  for (const Path& path : paths) {
    SCOPED_TRACE(path.name);
    const CholeskySymbolic symbolic(lower, path.config);
    const CholeskyFactor factor(symbolic, lower);
    if (path.config.supernodal && path.config.parallel_solves) {
      ASSERT_TRUE(factor.parallel());  // the two-thread schedule is exercised
    }
    Eigen::MatrixXd x_full(b.rows(), b.cols()), x_part(b.rows(), b.cols());
    factor.solve(b.data(), x_full.data(), k);
    factor.solve(b.data(), x_part.data(), k, wanted);

    // The full solve is right (independent of the factor: A x = b)...
    EXPECT_LT((full * x_full - b).norm() / b.norm(), 1e-10);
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

}  // namespace
}  // namespace heatgeo::core::detail
