#include "heatgeo/server/background_jobs.h"

#include <spdlog/spdlog.h>

#include <exception>

namespace heatgeo::server {

BackgroundJobs::~BackgroundJobs() {
  std::list<Slot> all;
  {
    std::lock_guard lock(mutex_);
    all.swap(slots_);
  }
  for (auto& slot : all) slot.thread.join();
}

void BackgroundJobs::start(std::function<void()> job) {
  std::lock_guard lock(mutex_);
  reapLocked();
  slots_.emplace_back();
  Slot* slot = &slots_.back();  // list nodes stay put
  slot->thread = std::thread([this, slot, job = std::move(job)] {
    try {
      job();
    } catch (const std::exception& e) {
      spdlog::error("background job failed: {}", e.what());
    } catch (...) {
      spdlog::error("background job failed");
    }
    std::lock_guard done_lock(mutex_);
    slot->done = true;
  });
}

void BackgroundJobs::reapLocked() {
  for (auto it = slots_.begin(); it != slots_.end();) {
    if (it->done) {
      it->thread.join();  // done: the thread is past its last use of the lock
      it = slots_.erase(it);
    } else {
      ++it;
    }
  }
}

std::size_t BackgroundJobs::running() const {
  std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const auto& slot : slots_) n += slot.done ? 0 : 1;
  return n;
}

}  // namespace heatgeo::server
