#include "heatgeo/server/quota.h"

#include <algorithm>

namespace heatgeo::server {

std::optional<double> RateLimiter::take(const std::string& name, double rate, double burst,
                                        Clock::time_point now) {
  if (rate <= 0) return std::nullopt;
  const double capacity = burst > 0 ? burst : std::max(1.0, rate);
  std::lock_guard lock(mutex_);
  auto [it, fresh] = buckets_.try_emplace(name);
  Bucket& b = it->second;
  if (fresh) {
    b.tokens = capacity;
  } else {
    const double elapsed = std::chrono::duration<double>(now - b.last).count();
    b.tokens = std::min(capacity, b.tokens + std::max(0.0, elapsed) * rate);
  }
  b.last = now;
  if (b.tokens >= 1.0) {
    b.tokens -= 1.0;
    return std::nullopt;
  }
  return (1.0 - b.tokens) / rate;
}

bool ClientCounters::tryEnter(const std::string& name, std::size_t limit) {
  std::lock_guard lock(mutex_);
  auto& n = counts_[name];
  if (limit != 0 && n >= limit) return false;
  ++n;
  return true;
}

void ClientCounters::leave(const std::string& name) {
  std::lock_guard lock(mutex_);
  auto it = counts_.find(name);
  if (it == counts_.end()) return;
  if (--it->second == 0) counts_.erase(it);
}

std::size_t ClientCounters::current(const std::string& name) const {
  std::lock_guard lock(mutex_);
  auto it = counts_.find(name);
  return it == counts_.end() ? 0 : it->second;
}

}  // namespace heatgeo::server
