#include "heatgeo/server/solver_cache.h"

#include <condition_variable>

#include "heatgeo/server/api_error.h"
#include "heatgeo/server/metrics.h"

namespace heatgeo::server {

namespace {
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace

SolverCache::SolverCache(std::uint64_t budget_bytes, Metrics* metrics)
    : budget_(budget_bytes), metrics_(metrics) {}

SolverCache::Lookup SolverCache::get(const std::string& id, const Loader& load,
                                     Clock::time_point deadline) {
  const auto t0 = Clock::now();
  std::shared_future<SolverPtr> pending;
  std::promise<SolverPtr> promise;
  {
    std::lock_guard lock(mutex_);
    if (auto it = index_.find(id); it != index_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second);
      if (metrics_ != nullptr) metrics_->cacheHit();
      return {it->second->solver, true, false, 0.0};
    }
    if (metrics_ != nullptr) metrics_->cacheMiss();
    if (auto it = loading_.find(id); it != loading_.end()) {
      pending = it->second;
    } else {
      loading_.emplace(id, promise.get_future().share());
    }
  }
  if (pending.valid()) {
    if (pending.wait_until(deadline) != std::future_status::ready) {
      throw overloaded("the mesh is being prepared; retry shortly");
    }
    return {pending.get(), false, false, msSince(t0)};  // rethrows a failed load
  }
  SolverPtr solver;
  try {
    solver = load();
  } catch (...) {
    std::lock_guard lock(mutex_);
    loading_.erase(id);
    promise.set_exception(std::current_exception());
    throw;
  }
  {
    std::lock_guard lock(mutex_);
    insertLocked(id, solver);
    loading_.erase(id);
  }
  promise.set_value(solver);
  return {solver, false, true, msSince(t0)};
}

void SolverCache::insert(const std::string& id, SolverPtr solver) {
  std::lock_guard lock(mutex_);
  insertLocked(id, std::move(solver));
}

void SolverCache::insertLocked(const std::string& id, SolverPtr solver) {
  if (auto it = index_.find(id); it != index_.end()) {
    bytes_ -= it->second->bytes;
    lru_.erase(it->second);
    index_.erase(it);
  }
  const std::size_t bytes = solver->bytesHeld();
  if (bytes > budget_) {
    // Larger than the whole budget (uploads refuse these; a smaller budget
    // after a restart can still meet one): serve it, never cache it.
    publishLocked();
    return;
  }
  lru_.push_front(Entry{id, std::move(solver), bytes});
  index_[id] = lru_.begin();
  bytes_ += bytes;
  while (bytes_ > budget_ && lru_.size() > 1) {
    Entry& victim = lru_.back();
    bytes_ -= victim.bytes;
    index_.erase(victim.id);
    lru_.pop_back();  // in-flight queries keep their shared_ptr
    if (metrics_ != nullptr) metrics_->cacheEviction();
  }
  publishLocked();
}

void SolverCache::erase(const std::string& id) {
  std::lock_guard lock(mutex_);
  if (auto it = index_.find(id); it != index_.end()) {
    bytes_ -= it->second->bytes;
    lru_.erase(it->second);
    index_.erase(it);
  }
  publishLocked();
}

void SolverCache::publishLocked() {
  if (metrics_ != nullptr) metrics_->setCacheState(bytes_, lru_.size());
}

SolverCache::State SolverCache::state(const std::string& id) const {
  std::lock_guard lock(mutex_);
  if (index_.count(id) != 0) return State::kCached;
  if (loading_.count(id) != 0) return State::kLoading;
  return State::kAbsent;
}

std::optional<std::size_t> SolverCache::bytesOf(const std::string& id) const {
  std::lock_guard lock(mutex_);
  if (auto it = index_.find(id); it != index_.end()) return it->second->bytes;
  return std::nullopt;
}

std::uint64_t SolverCache::bytesHeld() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

std::vector<std::string> SolverCache::cachedIds() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> out;
  out.reserve(lru_.size());
  for (const auto& e : lru_) out.push_back(e.id);
  return out;
}

std::size_t SolverCache::entries() const {
  std::lock_guard lock(mutex_);
  return lru_.size();
}

Slots::Slots(std::size_t slots, std::size_t max_waiting)
    : slots_(slots == 0 ? 1 : slots), max_waiting_(max_waiting) {}

bool Slots::acquire(Clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  if (used_ < slots_) {
    ++used_;
    return true;
  }
  if (waiting_ >= max_waiting_) return false;
  ++waiting_;
  const bool got = cv_.wait_until(lock, deadline, [&] { return used_ < slots_; });
  --waiting_;
  if (got) ++used_;
  return got;
}

void Slots::release() {
  {
    std::lock_guard lock(mutex_);
    --used_;
  }
  cv_.notify_one();
}

std::size_t Slots::inUse() const {
  std::lock_guard lock(mutex_);
  return used_;
}

std::size_t Slots::waiting() const {
  std::lock_guard lock(mutex_);
  return waiting_;
}

}  // namespace heatgeo::server
