#pragma once

#include <sys/mman.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <mutex>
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
// they empty. So the pool takes blocks from kPoolMinBytes (n × 8 doubles
// from 131k vertices), and any block of kAdviseMinBytes or more is advised
// (where it lies in the heap, the advice splits the heap's mapping in up to
// three, which costs nothing measurable). On an AMD EPYC VM where each page
// fault was dear (its handler 14% of a profile), 32 MiB -> these limits,
// with the solve's second buffer, a far-field continuation's fields and the
// distances advised too: 414k vertices, batches of 16, 16.5 -> 10.4 ms a
// set; 1.66M 196 -> 111 ms.
constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
constexpr std::size_t kAdviseMinBytes = std::size_t{4} << 20;
constexpr std::size_t kPoolMinBytes = std::size_t{8} << 20;

// Advice only (failure is harmless), for the whole 2 MiB pages inside.
inline void adviseHugePages(void* p, std::size_t bytes) {
  if (bytes < kAdviseMinBytes) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHugePageBytes - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

// Large work matrices (kAdviseMinBytes and more) kept after use, up to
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

  // An uninitialized rows × cols matrix: an idle one of the same size if
  // the pool holds one (resized in place: no allocation), else a new one.
  // Give it back with the bytes this returned it at (see live_bytes_).
  Eigen::MatrixXd take(Eigen::Index rows, Eigen::Index cols) {
    const std::size_t bytes = sizeof(double) * static_cast<std::size_t>(rows * cols);
    if (bytes >= kPoolMinBytes) {
      std::vector<Eigen::MatrixXd> freed;  // freed outside the lock
      {
        const std::lock_guard lock(mutex_);
        live_bytes_ += bytes;
        for (auto it = idle_.rbegin(); it != idle_.rend(); ++it) {
          if (it->size() == rows * cols) {
            Eigen::MatrixXd m = std::move(*it);
            idle_.erase(std::next(it).base());
            idle_bytes_ -= bytes;
            m.resize(rows, cols);
            return m;
          }
        }
        peak_live_bytes_ = std::max(peak_live_bytes_, live_bytes_);
        trim(freed);
      }
    }
    Eigen::MatrixXd m(rows, cols);
    adviseHugePages(m.data(), bytes);
    return m;
  }

  // Keeps `m`'s memory for a later take; `taken_bytes` is what take()
  // handed out (m may have been resized since). Small ones are simply freed.
  void give(Eigen::MatrixXd&& m, std::size_t taken_bytes) {
    const std::size_t bytes = sizeof(double) * static_cast<std::size_t>(m.size());
    std::vector<Eigen::MatrixXd> freed;  // freed outside the lock
    const std::lock_guard lock(mutex_);
    if (taken_bytes >= kPoolMinBytes) live_bytes_ -= std::min(live_bytes_, taken_bytes);
    if (bytes >= kPoolMinBytes && bytes <= kWorkPoolBytes) {
      idle_.push_back(std::move(m));
      idle_bytes_ += bytes;
    }
    trim(freed);
  }

  // Bytes held by idle matrices.
  std::size_t idleBytes() {
    const std::lock_guard lock(mutex_);
    return idle_bytes_;
  }

 private:
  // Frees idle matrices, oldest first, until idle and live ones together
  // take no more than the most the live ones ever took: no more memory than
  // without the pool at its peak, by construction, where idle matrices of
  // sizes not wanted at the moment (a field step's, during the Poisson
  // solve) would otherwise stay beside the live ones. (Measured on a batch
  // of 64 on 1.66M vertices, the rule alone moved the peak RSS within noise,
  // 4.13e9 -> 4.17e9 bytes; returning each step's matrices early, in
  // solveBatch, is what lowered it.)
  void trim(std::vector<Eigen::MatrixXd>& freed) {
    const std::size_t room = std::min(kWorkPoolBytes, peak_live_bytes_ - live_bytes_);
    while (idle_bytes_ > room) {
      idle_bytes_ -= sizeof(double) * static_cast<std::size_t>(idle_.front().size());
      freed.push_back(std::move(idle_.front()));
      idle_.erase(idle_.begin());
    }
  }

  std::mutex mutex_;
  std::vector<Eigen::MatrixXd> idle_;  // oldest first
  std::size_t idle_bytes_ = 0;
  std::size_t live_bytes_ = 0;       // large matrices handed out and not yet given back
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

// A work matrix from the pool, returned to it when it goes out of scope.
class PooledMatrix {
 public:
  PooledMatrix(Eigen::Index rows, Eigen::Index cols)
      : m_(WorkPool::instance().take(rows, cols)),
        taken_bytes_(sizeof(double) * static_cast<std::size_t>(rows * cols)) {}
  ~PooledMatrix() { WorkPool::instance().give(std::move(m_), taken_bytes_); }
  PooledMatrix(const PooledMatrix&) = delete;
  PooledMatrix& operator=(const PooledMatrix&) = delete;

  Eigen::MatrixXd& operator*() { return m_; }
  Eigen::MatrixXd* operator->() { return &m_; }

 private:
  Eigen::MatrixXd m_;
  std::size_t taken_bytes_;
};

}  // namespace heatgeo::core::detail
