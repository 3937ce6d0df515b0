// The pool of large query work matrices (core/src/work_pool.h): a matrix
// given back is the one handed out next for the same size (its memory, not a
// fresh mapping), small ones are never kept, and the pool holds at most
// kWorkPoolBytes, freeing the oldest first, and frees idle memory of at least
// a new matrix's size before allocating it.
#include <gtest/gtest.h>

#include <vector>

#include "work_pool.h"

namespace heatgeo::core::detail {
namespace {

// Rows of n × 8 doubles at the pool's size threshold, and just under it.
constexpr Eigen::Index kLargeRows = static_cast<Eigen::Index>(kAdviseMinBytes / (8 * 8));

TEST(WorkPool, ReusesAReturnedMatrixOfTheSameSize) {
  WorkPool pool;
  Eigen::MatrixXd a = pool.take(kLargeRows, 8);
  const double* memory = a.data();
  pool.give(std::move(a));
  EXPECT_EQ(pool.idleBytes(), kAdviseMinBytes);
  // The same element count in another shape is the same memory, resized.
  Eigen::MatrixXd b = pool.take(kLargeRows * 2, 4);
  EXPECT_EQ(b.data(), memory);
  EXPECT_EQ(b.rows(), kLargeRows * 2);
  EXPECT_EQ(b.cols(), 4);
  EXPECT_EQ(pool.idleBytes(), 0u);
  // Another size is not served from it; the idle one is freed first, so
  // idle and live memory together stay within what the live alone need.
  pool.give(std::move(b));
  const Eigen::MatrixXd c = pool.take(kLargeRows, 9);
  EXPECT_EQ(c.size(), kLargeRows * 9);
  EXPECT_EQ(pool.idleBytes(), 0u);
}

TEST(WorkPool, FreesOnlyWhatANewMatrixNeeds) {
  WorkPool pool;
  std::vector<Eigen::MatrixXd> taken;
  std::vector<const double*> memory;
  for (int i = 0; i < 3; ++i) {
    taken.push_back(pool.take(kLargeRows, 8));
    memory.push_back(taken.back().data());
  }
  for (Eigen::MatrixXd& m : taken) pool.give(std::move(m));
  // 1.5 times one idle matrix: the two oldest go, the newest stays.
  const Eigen::MatrixXd larger = pool.take(kLargeRows * 3, 4);
  EXPECT_EQ(pool.idleBytes(), kAdviseMinBytes);
  EXPECT_EQ(pool.take(kLargeRows, 8).data(), memory[2]);
}

TEST(WorkPool, KeepsNoSmallMatrices) {
  WorkPool pool;
  Eigen::MatrixXd small = pool.take(kLargeRows - 1, 8);
  pool.give(std::move(small));
  EXPECT_EQ(pool.idleBytes(), 0u);
}

TEST(WorkPool, HoldsAtMostItsLimitFreeingTheOldest) {
  WorkPool pool;
  const std::size_t count = kWorkPoolBytes / kAdviseMinBytes + 2;
  std::vector<Eigen::MatrixXd> taken;
  std::vector<const double*> memory;
  for (std::size_t i = 0; i < count; ++i) {
    taken.push_back(pool.take(kLargeRows, 8));
    memory.push_back(taken.back().data());
  }
  for (Eigen::MatrixXd& m : taken) pool.give(std::move(m));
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
