// See heatgeo/process_init.h. This file is the only place in heatgeo that
// touches OpenBLAS's or libgomp's process-wide state.
#include "heatgeo/process_init.h"

#include <dlfcn.h>

#include <atomic>
#include <mutex>

namespace {

// Set once initProcessThreading has run: from then on GOMP_parallel runs
// regions on the calling thread.
std::atomic<bool> serial_regions{false};

using GompParallel = void (*)(void (*)(void*), void*, unsigned, unsigned);

GompParallel nextGompParallel() {
  static const auto next = reinterpret_cast<GompParallel>(dlsym(RTLD_NEXT, "GOMP_parallel"));
  return next;
}

}  // namespace

// libgomp's entry for `#pragma omp parallel`, interposed (see the header).
extern "C" void GOMP_parallel(void (*fn)(void*), void* data, unsigned num_threads, unsigned flags) {
  if (!serial_regions.load(std::memory_order_acquire)) {
    if (const GompParallel next = nextGompParallel()) {
      next(fn, data, num_threads, flags);
      return;
    }
  }
  fn(data);
}

namespace heatgeo::core {

void initProcessThreading() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (const char* name : {"openblas_set_num_threads", "goto_set_num_threads"}) {
      if (void* sym = dlsym(RTLD_DEFAULT, name)) {
        reinterpret_cast<void (*)(int)>(sym)(1);
        break;
      }
    }
    // OpenBLAS's own shutdown joins its pool's threads (its fork handler
    // does the same); with one thread set, no call starts them again.
    if (void* sym = dlsym(RTLD_DEFAULT, "blas_thread_shutdown_")) {
      reinterpret_cast<int (*)()>(sym)();
    }
    // For a process where libgomp's GOMP_parallel is bound after all (a
    // library loaded with RTLD_DEEPBIND): its regions then run serially too.
    if (void* sym = dlsym(RTLD_DEFAULT, "omp_set_max_active_levels")) {
      reinterpret_cast<void (*)(int)>(sym)(0);
    }
    serial_regions.store(true, std::memory_order_release);
  });
}

}  // namespace heatgeo::core
