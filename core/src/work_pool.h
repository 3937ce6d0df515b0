#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <iterator>
#include <memory>
#include <mutex>
#include <new>
#include <vector>

namespace heatgeo::core::detail {

// A query's work matrices on a large mesh are n × k doubles, 45 MB each at
// 711k vertices and k = 8. glibc's malloc hands out blocks of 32 MiB and more
// as fresh mappings every time (below that it reuses freed heap memory, once
// its mmap threshold has adapted), and fresh memory is dear: the kernel
// faults in and clears every page on first touch, and a zeroed matrix
// (malloc + memset is compiled into calloc, which skips the memset on fresh
// pages) met two faults a page, the shared zero page on the first read and
// its copy on the first write, with a TLB shootdown between the query's
// threads. Measured at 711k vertices, batches of 16, the field step (whose
// scatter into the divergence is the first touch) took 630-800 ms against
// 320-380 ms in reused heap memory, and with huge pages alone the kernel's
// page clearing was still the largest single cost in a profile (14%).
//
// So such matrices are kept for reuse in one process-wide pool (WorkPool),
// and the memory it does allocate is advised for transparent huge pages
// before its first touch (a fault per 2 MiB where the system enables them
// for madvise'd memory, Debian's default).
//
// Blocks under 32 MiB are not safe from fresh pages either: the main heap
// gives back what is freed above its trim threshold, and the arena of
// another thread (a batch's second chunk runs on one) shrinks its heaps as
// they empty. So any block of kAdviseMinBytes or more is advised (where it
// lies in the heap, the advice splits the heap's mapping in up to three,
// which costs nothing measurable). On an AMD EPYC VM where each page fault
// was dear (its handler 14% of a profile), with the pool then from 8 MiB
// (n × 8 doubles from 131k vertices), 32 MiB -> these limits, with the
// solve's second buffer, a far-field continuation's fields and the
// distances advised too: 414k vertices, batches of 16, 16.5 -> 10.4 ms a
// set; 1.66M 196 -> 111 ms.
//
// Below 8 MiB, whether a block met fresh pages still depended on what the
// process had freed before: glibc moves those thresholds as mapped blocks
// are freed. So work memory from kMapMinBytes on is never malloc's: each
// such block is a mapping of its own (AlignedDoubles), which the pool keeps
// for reuse (from kPoolMinBytes, the same size) and which goes back to the
// system only when the pool lets it go or, outside the pool, when it is
// freed. Measured on a 2-core AMD EPYC VM (a page fault 2-9 µs there),
// against the pool from 8 MiB with malloc's blocks below, per set, medians
// of 40 in alternating processes, four rounds:
//   11k vertices, batches of 16: 0.20-0.22 -> 0.14-0.18 ms, and 715-719
//     page faults a batch -> 35 (the simplicial solve's 700 KB buffer, four
//     a batch, had been trimmed away and faulted in again each time);
//     batches of 64: 0.22-0.24 -> 0.14-0.17 ms (3800 -> 42 faults);
//   26k, batches of 64: 0.22-0.28 -> 0.19-0.22 ms (1580 -> 152 faults);
//   44k, batches of 64: 0.45-0.47 -> 0.33-0.37 ms (5600 -> 157 faults);
//   104k, batches of 64: 1.20-1.31 -> 1.17-1.20 ms (2940 -> 420 faults);
//   batches of 16 from 26k up, and 178k-414k (two rounds), within noise.
// A single query now meets a few faults more (7-22 at 26k-104k): a
// two-thread solve's buffer for the second thread (y1 in
// cholmod_solver.cpp), touched only in its top rows, is a fresh mapping
// each time. (The pool from 128 KiB with malloc's blocks, tried before,
// had taken 104k batches of 64 to 4600 faults: blocks that malloc hands
// out and the pool never frees leave glibc's thresholds where they
// started. Mapping only the pool's blocks, with the rest malloc's as
// before, measured about the same times, and 4560 faults there.)
constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
constexpr std::size_t kAdviseMinBytes = std::size_t{4} << 20;
constexpr std::size_t kMapMinBytes = std::size_t{128} << 10;  // glibc's own default threshold
constexpr std::size_t kPoolMinBytes = kMapMinBytes;

// Advice only (failure is harmless), for the whole 2 MiB pages inside.
inline void adviseHugePages(void* p, std::size_t bytes) {
  if (bytes < kAdviseMinBytes) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHugePageBytes - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

// Work memory starts on a cache line. A batch chunk's interleaved work
// vectors hold a vertex's eight values in a row of 64 bytes, read and
// written at random (solves, field step, read-out), and malloc's 16-byte
// alignment split every such row over two lines. With those vectors
// aligned, batches of 16, per set (medians of 7-11, alternating in one
// process): 1.66M vertices 71.5 -> 63.2 ms; 711k 17.5 -> 15.1 ms (the field
// step 4.45 -> 3.27 ms).
constexpr std::size_t kCacheLine = 64;

// `size` uninitialized doubles from a cache line boundary: from
// kMapMinBytes a mapping of its own (page-aligned), below it malloc's.
class AlignedDoubles {
 public:
  AlignedDoubles() = default;
  explicit AlignedDoubles(std::size_t size) : size_(size) {
    const std::size_t bytes = std::max<std::size_t>(size, 1) * sizeof(double);
    auto roundUp = [](std::size_t v, std::size_t to) { return (v + to - 1) / to * to; };
    const std::size_t mapped =
        bytes >= kMapMinBytes ? roundUp(bytes, static_cast<std::size_t>(sysconf(_SC_PAGESIZE))) : 0;
    void* p = mapped != 0 ? mmap(nullptr, mapped, PROT_READ | PROT_WRITE,
                                 MAP_PRIVATE | MAP_ANONYMOUS, -1, 0)
                          : std::aligned_alloc(kCacheLine, roundUp(bytes, kCacheLine));
    if (p == (mapped != 0 ? MAP_FAILED : nullptr)) throw std::bad_alloc();
    data_ = std::unique_ptr<double[], Free>(static_cast<double*>(p), Free{mapped});
  }
  double* data() const { return data_.get(); }
  std::size_t size() const { return size_; }

 private:
  struct Free {
    std::size_t mapped;  // the mapping's bytes, or 0: malloc's
    void operator()(double* p) const noexcept {
      if (mapped != 0) {
        munmap(p, mapped);
      } else {
        std::free(p);
      }
    }
  };
  std::unique_ptr<double[], Free> data_;
  std::size_t size_ = 0;
};

// Large work blocks (kPoolMinBytes and more) kept after use, up to
// kWorkPoolBytes in all, most recently returned first out. A batch chunk
// holds at most four pooled n × 8 matrices at once (each step needs four of:
// the heat right-hand side, u, the divergence, φ, a triangular solve's
// buffer), 180 MB at 711k vertices, plus the field step's transposed copies. Whatever is idle
// beyond the limit, or beyond what the live ones ever took at once, goes back to the system.
constexpr std::size_t kWorkPoolBytes = std::size_t{512} << 20;

class WorkPool {
 public:
  static WorkPool& instance() {
    static WorkPool pool;
    return pool;
  }

  // `size` uninitialized doubles: an idle block of that size if the pool
  // holds one, else a new one (advised for huge pages before any touch).
  AlignedDoubles take(std::size_t size) {
    const std::size_t bytes = sizeof(double) * size;
    if (bytes >= kPoolMinBytes) {
      std::vector<AlignedDoubles> freed;  // freed outside the lock
      {
        const std::lock_guard lock(mutex_);
        live_bytes_ += bytes;
        for (auto it = idle_.rbegin(); it != idle_.rend(); ++it) {
          if (it->size() == size) {
            AlignedDoubles block = std::move(*it);
            idle_.erase(std::next(it).base());
            idle_bytes_ -= bytes;
            return block;
          }
        }
        peak_live_bytes_ = std::max(peak_live_bytes_, live_bytes_);
        trim(freed);
      }
    }
    AlignedDoubles block(size);
    adviseHugePages(block.data(), bytes);
    return block;
  }

  // Keeps a block from take() for a later take; small ones are simply freed.
  void give(AlignedDoubles&& block) {
    const std::size_t bytes = sizeof(double) * block.size();
    std::vector<AlignedDoubles> freed;  // freed outside the lock
    const std::lock_guard lock(mutex_);
    if (bytes < kPoolMinBytes) return;
    live_bytes_ -= std::min(live_bytes_, bytes);
    if (bytes <= kWorkPoolBytes) {
      idle_.push_back(std::move(block));
      idle_bytes_ += bytes;
    }
    trim(freed);
  }

  // Bytes held by idle blocks.
  std::size_t idleBytes() {
    const std::lock_guard lock(mutex_);
    return idle_bytes_;
  }

 private:
  // Frees idle blocks, oldest first, until idle and live ones together
  // take no more than the most the live ones ever took: no more memory than
  // without the pool at its peak, by construction, where idle blocks of
  // sizes not wanted at the moment (a field step's, during the Poisson
  // solve) would otherwise stay beside the live ones. (Measured on a batch
  // of 64 on 1.66M vertices, the rule alone moved the peak RSS within noise,
  // 4.13e9 -> 4.17e9 bytes; returning each step's matrices early, in
  // solveBatch, is what lowered it.)
  void trim(std::vector<AlignedDoubles>& freed) {
    const std::size_t room = std::min(kWorkPoolBytes, peak_live_bytes_ - live_bytes_);
    while (idle_bytes_ > room) {
      idle_bytes_ -= sizeof(double) * idle_.front().size();
      freed.push_back(std::move(idle_.front()));
      idle_.erase(idle_.begin());
    }
  }

  std::mutex mutex_;
  std::vector<AlignedDoubles> idle_;  // oldest first
  std::size_t idle_bytes_ = 0;
  std::size_t live_bytes_ = 0;       // large blocks handed out and not yet given back
  std::size_t peak_live_bytes_ = 0;  // the most live_bytes_ has been
};

// Room for n values in v, new memory advised for huge pages before
// anything touches it.
template <class T>
void reserveAdvised(std::vector<T>& v, std::size_t n) {
  if (v.capacity() < n) {
    v.reserve(n);
    adviseHugePages(v.data(), n * sizeof(T));
  }
}

// v resized to n values (new ones zeroed), new memory advised for huge
// pages before the zeroing touches it.
template <class T>
void resizeAdvised(std::vector<T>& v, std::size_t n) {
  reserveAdvised(v, n);
  v.resize(n);
}

// A work matrix from the pool (column-major, on a cache line), returned to
// it when it goes out of scope.
using WorkMatrix = Eigen::Map<Eigen::MatrixXd, Eigen::Aligned64>;
class PooledMatrix {
 public:
  PooledMatrix(Eigen::Index rows, Eigen::Index cols)
      : block_(WorkPool::instance().take(static_cast<std::size_t>(rows * cols))),
        m_(block_.data(), rows, cols) {}
  ~PooledMatrix() { WorkPool::instance().give(std::move(block_)); }
  PooledMatrix(const PooledMatrix&) = delete;
  PooledMatrix& operator=(const PooledMatrix&) = delete;

  WorkMatrix& operator*() { return m_; }
  WorkMatrix* operator->() { return &m_; }

 private:
  AlignedDoubles block_;
  WorkMatrix m_;
};

}  // namespace heatgeo::core::detail
