// The pool of large query work blocks (core/src/work_pool.h): a block
// given back is the one handed out next for the same size (its memory, not a
// fresh mapping), small ones are never kept, the pool holds at most
// kWorkPoolBytes, and idle and live blocks together never take more than
// the live ones ever did at once (what the process would have held without
// the pool), idle ones freed oldest first. Every block starts on a cache
// line, and from kMapMinBytes is a mapping of its own, gone when it is freed.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <vector>

#include "work_pool.h"

namespace heatgeo::core::detail {
namespace {

// Doubles in a block at the pool's size threshold (kPoolMinBytes), and bytes.
constexpr std::size_t kLargeSize = kPoolMinBytes / 8;
constexpr std::size_t kLarge = kPoolMinBytes;

bool onCacheLine(const double* p) {
  return reinterpret_cast<std::uintptr_t>(p) % kCacheLine == 0;
}

TEST(WorkPool, ReusesAReturnedBlockOfTheSameSize) {
  WorkPool pool;
  AlignedDoubles a = pool.take(kLargeSize);
  const double* memory = a.data();
  EXPECT_TRUE(onCacheLine(memory));
  pool.give(std::move(a));
  EXPECT_EQ(pool.idleBytes(), kLarge);
  AlignedDoubles b = pool.take(kLargeSize);
  EXPECT_EQ(b.data(), memory);
  EXPECT_EQ(b.size(), kLargeSize);
  EXPECT_EQ(pool.idleBytes(), 0u);
}

TEST(WorkPool, KeepsNoSmallBlocks) {
  WorkPool pool;
  AlignedDoubles small = pool.take(kLargeSize - 8);
  EXPECT_TRUE(onCacheLine(small.data()));
  pool.give(std::move(small));
  EXPECT_EQ(pool.idleBytes(), 0u);
}

TEST(AlignedDoubles, EverySizeStartsOnACacheLine) {
  // malloc aligns to 16 bytes: sizes that leave its blocks at 16, 32 and 48
  // bytes past a line, held at once so that none reuses another's memory.
  std::vector<AlignedDoubles> blocks;
  for (std::size_t size : {1, 2, 3, 5, 6, 7, 9, 100, 1001, 100003}) {
    blocks.emplace_back(size);
    EXPECT_TRUE(onCacheLine(blocks.back().data())) << size;
    EXPECT_EQ(blocks.back().size(), size);
  }
}

// Whether the page at p is mapped (mincore fails with ENOMEM where not).
bool pageMapped(const double* p) {
  unsigned char resident = 0;
  errno = 0;
  const int rc = mincore(const_cast<double*>(p), 1, &resident);
  return rc == 0 || errno != ENOMEM;
}

TEST(AlignedDoubles, FromTheMapThresholdIsAMappingOfItsOwn) {
  // Not malloc's: a malloc'd block starts 16 bytes or more into a page (its
  // chunk header), and its memory stays in the heap when freed.
  const auto page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
  for (std::size_t size : {kMapMinBytes / 8, kMapMinBytes / 8 + 1, 3 * kMapMinBytes / 8 + 5}) {
    const double* memory = nullptr;
    {
      AlignedDoubles block(size);
      memory = block.data();
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(memory) % page, 0u) << size;
      EXPECT_TRUE(pageMapped(memory)) << size;
    }
    EXPECT_FALSE(pageMapped(memory)) << size;
  }
}

TEST(WorkPool, IdleAndLiveStayWithinTheLivePeak) {
  WorkPool pool;
  // In units of L = kLarge bytes:
  AlignedDoubles x = pool.take(kLargeSize);          // L
  AlignedDoubles y = pool.take(kLargeSize / 8 * 9);  // 9/8 L: the live peak is 17/8 L
  const double* x_memory = x.data();
  pool.give(std::move(x));
  pool.give(std::move(y));
  EXPECT_EQ(pool.idleBytes(), kLarge + kLarge / 8 * 9);
  // y's size again: x stays idle beside it (L + 9/8 L is the peak).
  AlignedDoubles y2 = pool.take(kLargeSize / 8 * 9);
  EXPECT_EQ(pool.idleBytes(), kLarge);
  // A second 9/8 L one raises the live peak to 18/8 L: x would take it to
  // 26/8 L, so x is freed first.
  AlignedDoubles y3 = pool.take(kLargeSize / 8 * 9);
  EXPECT_EQ(pool.idleBytes(), 0u);
  EXPECT_NE(y3.data(), x_memory);
  pool.give(std::move(y2));
  pool.give(std::move(y3));
  EXPECT_EQ(pool.idleBytes(), 2 * (kLarge / 8 * 9));
}

TEST(WorkPool, HoldsAtMostItsLimitFreeingTheOldest) {
  WorkPool pool;
  const std::size_t count = kWorkPoolBytes / kLarge + 2;
  std::vector<AlignedDoubles> taken;
  std::vector<const double*> memory;
  for (std::size_t i = 0; i < count; ++i) {
    taken.push_back(pool.take(kLargeSize));
    memory.push_back(taken.back().data());
  }
  for (AlignedDoubles& block : taken) pool.give(std::move(block));
  EXPECT_EQ(pool.idleBytes(), kWorkPoolBytes);
  // Most recently given first out, and the two given first were freed: the
  // idle ones come back newest to oldest, down to the third given.
  std::vector<AlignedDoubles> again;
  for (std::size_t i = 0; i + 2 < count; ++i) {
    again.push_back(pool.take(kLargeSize));
    EXPECT_EQ(again.back().data(), memory[count - 1 - i]);
  }
  EXPECT_EQ(pool.idleBytes(), 0u);
}

TEST(PooledMatrix, GoesBackToThePoolWhenItGoesOutOfScope) {
  const double* memory = nullptr;
  {
    PooledMatrix m(static_cast<Eigen::Index>(kLargeSize / 8), 8);
    memory = m->data();
    EXPECT_TRUE(onCacheLine(memory));
    EXPECT_EQ(m->rows(), static_cast<Eigen::Index>(kLargeSize / 8));
    EXPECT_EQ(m->cols(), 8);
  }
  PooledMatrix again(static_cast<Eigen::Index>(kLargeSize / 8), 8);
  EXPECT_EQ(again->data(), memory);
}

}  // namespace
}  // namespace heatgeo::core::detail
