#pragma once

#include <sys/mman.h>

#include <Eigen/Dense>
#include <cstddef>
#include <cstdint>

namespace heatgeo::core::detail {

// A query's work matrices on a large mesh are n × k doubles, 45 MB each at
// 711k vertices and k = 8. glibc's malloc hands out blocks of 32 MiB and more
// as fresh mappings (below that, it reuses freed heap memory once its mmap
// threshold has adapted), so every such matrix met a page fault per 4 KiB on
// first touch; and a zeroed one (malloc + memset is compiled into calloc,
// which skips the memset on fresh pages) met two: one mapping the shared zero
// page on the first read, one copying it on the first write, with a TLB
// shootdown between the query's threads each time. Measured at 711k
// vertices, batch of 16: the field step, whose scatter into the divergence
// is the first touch, took 630-800 ms against 320-380 ms in heap memory.
//
// Such blocks are advised for transparent huge pages (where the system
// enables them for madvise'd memory, Debian's default) before their first
// touch: a fault per 2 MiB. Smaller blocks are left alone: they come from the
// reused heap, and advice there would split its mapping.
constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
constexpr std::size_t kAdviseMinBytes = std::size_t{32} << 20;

// Advice only (failure is harmless), for the whole 2 MiB pages inside.
inline void adviseHugePages(void* p, std::size_t bytes) {
  if (bytes < kAdviseMinBytes) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHugePageBytes - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

// rows × cols, uninitialized, advised before anything touches it.
inline Eigen::MatrixXd largeMatrix(Eigen::Index rows, Eigen::Index cols) {
  Eigen::MatrixXd m(rows, cols);
  adviseHugePages(m.data(), sizeof(double) * static_cast<std::size_t>(m.size()));
  return m;
}

// The same, zeroed by writing (see above).
inline Eigen::MatrixXd largeZeroMatrix(Eigen::Index rows, Eigen::Index cols) {
  Eigen::MatrixXd m = largeMatrix(rows, cols);
  m.setZero();
  return m;
}

}  // namespace heatgeo::core::detail
