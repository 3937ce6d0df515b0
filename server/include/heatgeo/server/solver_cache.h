// Prepared solvers in memory, bounded by a byte budget (HeatSolver::bytesHeld),
// least recently used evicted first. A miss runs the loader once per ID even
// when many requests miss together (single flight): the others wait for the
// same result, or give up at their deadline without cancelling it.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "heatgeo/heat_solver.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/single_flight.h"

namespace heatgeo::server {

class Metrics;

using SolverPtr = std::shared_ptr<const core::HeatSolver>;
using Clock = std::chrono::steady_clock;

// DomainError kTooLarge: a prepared solver of `bytes` exceeds the whole budget.
DomainError tooLargeForCache(std::size_t bytes, std::uint64_t budget);

class SolverCache {
 public:
  using Loader = std::function<SolverPtr()>;

  struct Lookup {
    SolverPtr solver;
    bool hit = false;     // found prepared, no wait
    bool loaded = false;  // this call ran the loader
    double wait_ms = 0;   // time spent loading or waiting for another load
  };

  enum class State { kAbsent, kLoading, kCached };

  SolverCache(std::uint64_t budget_bytes, Metrics* metrics);

  // The solver for `id`: from memory, or from `load` (run by exactly one
  // caller at a time per ID). Rethrows the loader's exception to every waiter.
  // Throws DomainError kMeshPreparing when `deadline` passes while waiting for
  // another load.
  Lookup get(const std::string& id, const Loader& load, Clock::time_point deadline);

  // Puts a freshly prepared solver in (most recently used), evicting others.
  void insert(const std::string& id, SolverPtr solver);
  void erase(const std::string& id);
  // Re-reads the cached solver's bytesHeld() (it grows when a lazily built
  // part, such as its path tracer, appears) and evicts others past the budget.
  void recount(const std::string& id);

  State state(const std::string& id) const;
  // The cached solver, if any, without touching its recency.
  SolverPtr peek(const std::string& id) const;
  std::optional<std::size_t> bytesOf(const std::string& id) const;
  std::uint64_t bytesHeld() const;
  std::vector<std::string> cachedIds() const;  // most recently used first
  std::size_t entries() const;
  std::uint64_t budget() const { return budget_; }

 private:
  struct Entry {
    std::string id;
    SolverPtr solver;
    std::size_t bytes;
  };
  using Lru = std::list<Entry>;  // front: most recently used

  // The cached solver, marked most recently used; null when absent.
  SolverPtr touch(const std::string& id);
  void insertLocked(const std::string& id, SolverPtr solver);
  void publishLocked();

  const std::uint64_t budget_;
  Metrics* metrics_;
  mutable std::mutex mutex_;
  Lru lru_;
  std::unordered_map<std::string, Lru::iterator> index_;
  SingleFlight<std::string, SolverPtr> loading_;
  std::uint64_t bytes_ = 0;
};

}  // namespace heatgeo::server
