// The pool of large query work matrices (core/src/work_pool.h): a matrix
// given back is the one handed out next for the same size (its memory, not a
// fresh mapping), small ones are never kept, the pool holds at most
// kWorkPoolBytes, and idle and live matrices together never take more than
// the live ones ever did at once (what the process would have held without
// the pool), idle ones freed oldest first.
#include <gtest/gtest.h>

#include <vector>

#include "work_pool.h"

namespace heatgeo::core::detail {
namespace {

// Rows of n × 8 doubles at the pool's size threshold (kPoolMinBytes), and bytes.
constexpr Eigen::Index kLargeRows = static_cast<Eigen::Index>(kPoolMinBytes / (8 * 8));
constexpr std::size_t kLarge = kPoolMinBytes;

void giveBack(WorkPool& pool, Eigen::MatrixXd& m) {
  const std::size_t bytes = sizeof(double) * static_cast<std::size_t>(m.size());
  pool.give(std::move(m), bytes);
}

TEST(WorkPool, ReusesAReturnedMatrixOfTheSameSize) {
  WorkPool pool;
  Eigen::MatrixXd a = pool.take(kLargeRows, 8);
  const double* memory = a.data();
  giveBack(pool, a);
  EXPECT_EQ(pool.idleBytes(), kLarge);
  // The same element count in another shape is the same memory, resized.
  Eigen::MatrixXd b = pool.take(kLargeRows * 2, 4);
  EXPECT_EQ(b.data(), memory);
  EXPECT_EQ(b.rows(), kLargeRows * 2);
  EXPECT_EQ(b.cols(), 4);
  EXPECT_EQ(pool.idleBytes(), 0u);
}

TEST(WorkPool, KeepsNoSmallMatrices) {
  WorkPool pool;
  Eigen::MatrixXd small = pool.take(kLargeRows - 1, 8);
  giveBack(pool, small);
  EXPECT_EQ(pool.idleBytes(), 0u);
}

TEST(WorkPool, IdleAndLiveStayWithinTheLivePeak) {
  WorkPool pool;
  // In units of L = kLarge bytes:
  Eigen::MatrixXd x = pool.take(kLargeRows, 8);  // L
  Eigen::MatrixXd y = pool.take(kLargeRows, 9);  // 9/8 L: the live peak is 17/8 L
  const double* x_memory = x.data();
  giveBack(pool, x);
  giveBack(pool, y);
  EXPECT_EQ(pool.idleBytes(), kLarge + kLarge / 8 * 9);
  // y's size again: x stays idle beside it (L + 9/8 L is the peak).
  Eigen::MatrixXd y2 = pool.take(kLargeRows, 9);
  EXPECT_EQ(pool.idleBytes(), kLarge);
  // A second 9/8 L one raises the live peak to 18/8 L: x would take it to
  // 26/8 L, so x is freed first.
  Eigen::MatrixXd y3 = pool.take(kLargeRows, 9);
  EXPECT_EQ(pool.idleBytes(), 0u);
  EXPECT_NE(y3.data(), x_memory);
  giveBack(pool, y2);
  giveBack(pool, y3);
  EXPECT_EQ(pool.idleBytes(), 2 * (kLarge / 8 * 9));
}

TEST(WorkPool, HoldsAtMostItsLimitFreeingTheOldest) {
  WorkPool pool;
  const std::size_t count = kWorkPoolBytes / kLarge + 2;
  std::vector<Eigen::MatrixXd> taken;
  std::vector<const double*> memory;
  for (std::size_t i = 0; i < count; ++i) {
    taken.push_back(pool.take(kLargeRows, 8));
    memory.push_back(taken.back().data());
  }
  for (Eigen::MatrixXd& m : taken) giveBack(pool, m);
  EXPECT_EQ(pool.idleBytes(), kWorkPoolBytes);
  // Most recently given first out, and the two given first were freed: the
  // idle ones come back newest to oldest, down to the third given.
  std::vector<Eigen::MatrixXd> again;
  for (std::size_t i = 0; i + 2 < count; ++i) {
    again.push_back(pool.take(kLargeRows, 8));
    EXPECT_EQ(again.back().data(), memory[count - 1 - i]);
  }
  EXPECT_EQ(pool.idleBytes(), 0u);
}

TEST(PooledMatrix, GoesBackToThePoolWhenItGoesOutOfScope) {
  const double* memory = nullptr;
  {
    PooledMatrix m(kLargeRows, 8);
    memory = m->data();
  }
  PooledMatrix again(kLargeRows, 8);
  EXPECT_EQ(again->data(), memory);
}

}  // namespace
}  // namespace heatgeo::core::detail
