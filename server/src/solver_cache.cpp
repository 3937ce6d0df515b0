#include "heatgeo/server/solver_cache.h"

#include <condition_variable>

#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/metrics.h"

namespace heatgeo::server {

namespace {
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace

DomainError tooLargeForCache(std::size_t bytes, std::uint64_t budget) {
  return DomainError(Fault::kTooLarge, "the prepared mesh needs " + std::to_string(bytes) +
                                           " bytes, more than the whole cache budget of " +
                                           std::to_string(budget) + " bytes (--cache-mb)");
}

SolverCache::SolverCache(std::uint64_t budget_bytes, Metrics* metrics)
    : budget_(budget_bytes), metrics_(metrics) {}

SolverCache::Lookup SolverCache::get(const std::string& id, const Loader& load,
                                     Clock::time_point deadline) {
  const auto t0 = Clock::now();
  if (auto cached = touch(id)) {
    if (metrics_ != nullptr) metrics_->cacheHit();
    return {std::move(cached), true, false, 0.0};
  }
  if (metrics_ != nullptr) metrics_->cacheMiss();
  bool loaded = false;
  auto flight = loading_.run(
      id,
      [&]() -> SolverPtr {
        // A load that landed between the miss above and this flight.
        if (auto cached = touch(id)) return cached;
        SolverPtr solver = load();
        loaded = true;
        std::lock_guard lock(mutex_);
        insertLocked(id, solver);
        return solver;
      },
      deadline);
  if (!flight) {
    throw DomainError(Fault::kMeshPreparing, "the mesh is still being prepared; retry shortly");
  }
  return {std::move(flight->value), false, loaded, msSince(t0)};
}

SolverPtr SolverCache::touch(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->solver;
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

void SolverCache::recount(const std::string& id) {
  std::lock_guard lock(mutex_);
  const auto it = index_.find(id);
  if (it == index_.end()) return;
  Entry& entry = *it->second;
  const std::size_t now = entry.solver->bytesHeld();
  if (now == entry.bytes) return;
  bytes_ = bytes_ - entry.bytes + now;
  entry.bytes = now;
  while (bytes_ > budget_ && lru_.size() > 1 && &lru_.back() != &entry) {
    Entry& victim = lru_.back();
    bytes_ -= victim.bytes;
    index_.erase(victim.id);
    lru_.pop_back();
    if (metrics_ != nullptr) metrics_->cacheEviction();
  }
  publishLocked();
}

void SolverCache::publishLocked() {
  if (metrics_ != nullptr) metrics_->setCacheState(bytes_, lru_.size());
}

SolverCache::State SolverCache::state(const std::string& id) const {
  std::lock_guard lock(mutex_);
  if (index_.count(id) != 0) return State::kCached;
  return loading_.inFlight(id) ? State::kLoading : State::kAbsent;
}

SolverPtr SolverCache::peek(const std::string& id) const {
  std::lock_guard lock(mutex_);
  if (auto it = index_.find(id); it != index_.end()) return it->second->solver;
  return nullptr;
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

}  // namespace heatgeo::server
