// One computation per key at a time: concurrent callers with the same key
// share the first caller's result (or its exception) instead of repeating
// the work. Used for preparing a solver (SolverCache) and storing an upload
// (Registry), where repeating means seconds of CPU or a second write.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <utility>

namespace heatgeo::server {

template <class Key, class Value>
class SingleFlight {
 public:
  using Clock = std::chrono::steady_clock;

  struct Result {
    Value value;
    bool ran = false;  // this caller ran `work`; false: it shared another's
  };

  // Runs `work()` unless a call with the same key is in flight, in which case
  // it waits for that call's outcome. Rethrows the outcome's exception to
  // every caller. nullopt when `deadline` passes while waiting (the running
  // call is not cancelled). `work` runs on the calling thread.
  template <class Work>
  std::optional<Result> run(const Key& key, Work&& work, Clock::time_point deadline) {
    std::shared_future<Value> pending;
    std::promise<Value> promise;
    std::uint64_t serial = 0;
    {
      std::lock_guard lock(mutex_);
      if (auto it = flights_.find(key); it != flights_.end()) {
        pending = it->second.outcome;
        serial = it->second.serial;
        ++it->second.waiters;
      } else {
        flights_.emplace(key, Flight{promise.get_future().share(), 0, ++serials_});
      }
    }
    if (pending.valid()) {
      const bool ready = pending.wait_until(deadline) == std::future_status::ready;
      {
        std::lock_guard lock(mutex_);
        if (auto it = flights_.find(key); it != flights_.end() && it->second.serial == serial) {
          --it->second.waiters;
        }
      }
      if (!ready) return std::nullopt;
      return Result{pending.get(), false};
    }
    try {
      Value value = work();
      land(key);
      promise.set_value(value);
      return Result{std::move(value), true};
    } catch (...) {
      land(key);
      promise.set_exception(std::current_exception());
      throw;
    }
  }

  bool inFlight(const Key& key) const {
    std::lock_guard lock(mutex_);
    return flights_.count(key) != 0;
  }
  // Callers waiting for the call in flight for `key`.
  std::size_t waiters(const Key& key) const {
    std::lock_guard lock(mutex_);
    auto it = flights_.find(key);
    return it == flights_.end() ? 0 : it->second.waiters;
  }

 private:
  void land(const Key& key) {
    std::lock_guard lock(mutex_);
    flights_.erase(key);
  }

  struct Flight {
    std::shared_future<Value> outcome;
    std::size_t waiters = 0;
    std::uint64_t serial = 0;  // tells a later flight of the same key apart
  };
  mutable std::mutex mutex_;
  std::map<Key, Flight> flights_;
  std::uint64_t serials_ = 0;
};

}  // namespace heatgeo::server
