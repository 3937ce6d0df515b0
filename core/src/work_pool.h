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

#include "tuning.h"

namespace heatgeo::core::detail {

// Work memory of the queries. A query's work matrices on a large mesh are
// n × k doubles, tens of MB each, and fresh memory is dear: the kernel
// faults in and clears every page on first touch. So large blocks are kept
// for reuse in one process-wide pool (WorkPool), blocks from
// tuning::kMapMinBytes are mappings of their own (so that malloc's moving
// thresholds never hand out fresh pages), and new memory is advised for
// transparent huge pages before its first touch
// (docs/performance-solver.md#work-memory).
constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
using tuning::kAdviseMinBytes;
using tuning::kMapMinBytes;
using tuning::kPoolMinBytes;
using tuning::kWorkPoolBytes;

// Advice only (failure is harmless), for the whole 2 MiB pages inside.
inline void adviseHugePages(void* p, std::size_t bytes) {
  if (bytes < kAdviseMinBytes) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHugePageBytes - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

// Work memory starts on a cache line: a batch chunk's interleaved work
// vectors hold a vertex's eight values in one 64-byte row.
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
// kWorkPoolBytes in all, most recently returned first out. Whatever is idle
// beyond the limit, or beyond what the live ones ever took at once, goes
// back to the system.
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
  // take no more than the most the live ones ever took: at its peak the
  // process holds no more than it would without the pool, where idle blocks
  // of sizes not wanted at the moment would otherwise stay beside the live
  // ones.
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
