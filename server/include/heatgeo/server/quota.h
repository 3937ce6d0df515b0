// Per-client request rate (token buckets) and concurrency bounds.
// State is keyed by client name, so it survives key-file reloads; the limits
// come from the current key table on every call.
#pragma once

#include <chrono>
#include <cstddef>
#include <map>
#include <mutex>
#include <optional>
#include <string>

namespace heatgeo::server {

class RateLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  // Takes one token from `name`'s bucket (rate tokens/s, holding at most
  // `burst`, full at first use). Returns nullopt when allowed, else the
  // seconds until a token is available. rate <= 0: unlimited.
  std::optional<double> take(const std::string& name, double rate, double burst,
                             Clock::time_point now = Clock::now());

 private:
  struct Bucket {
    double tokens = 0;
    Clock::time_point last;
  };
  std::mutex mutex_;
  std::map<std::string, Bucket> buckets_;
};

// How many requests of one kind each client has in progress.
class ClientCounters {
 public:
  // Counts one more for `name` unless it already has `limit` (0: unlimited).
  bool tryEnter(const std::string& name, std::size_t limit);
  void leave(const std::string& name);
  std::size_t current(const std::string& name) const;

  class Guard {
   public:
    Guard(ClientCounters& c, std::string name) : c_(&c), name_(std::move(name)) {}
    Guard(const Guard&) = delete;
    Guard& operator=(const Guard&) = delete;
    ~Guard() { c_->leave(name_); }

   private:
    ClientCounters* c_;
    std::string name_;
  };

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::size_t> counts_;
};

}  // namespace heatgeo::server
