// Where each stored mesh's preparation stands, for GET /v1/meshes/{id} and
// for queries that meet a mesh still preparing: preparing (the phase and the
// share done) or failed (the exception, which toApiError maps like any
// other). A mesh with no entry is ready: prepared, or prepared on demand.
#pragma once

#include <chrono>
#include <exception>
#include <map>
#include <mutex>
#include <string>

namespace heatgeo::server {

class PrepareStatusBoard {
 public:
  using Clock = std::chrono::steady_clock;

  enum class State { kReady, kPreparing, kFailed };
  struct Status {
    State state = State::kReady;
    std::string phase;           // kPreparing: "queued", "reading" or a core::preparePhaseName
    double progress = 0;         // kPreparing: estimated share done, [0, 1]
    std::exception_ptr failure;  // kFailed
    // kFailed: the failure may pass (the pool was full, the server stopping,
    // memory ran out, the stored copy damaged), so the next query prepares
    // again; otherwise (the mesh's own: a failed factorization, a solver
    // over the cache budget) queries answer with the failure itself rather
    // than repeat a doomed preparation.
    bool transient = false;
  };

  // `id` is preparing, now in `phase` with `progress` done (never lowered
  // while it runs). Starts the clock of retryAfterSeconds on first call.
  void update(const std::string& id, const std::string& phase, double progress);
  // The preparation of `id` succeeded, or `id` is gone: no entry.
  void clear(const std::string& id);
  void fail(const std::string& id, std::exception_ptr failure);

  Status get(const std::string& id) const;
  // A failure queries must report instead of preparing again; null otherwise.
  std::exception_ptr stickyFailure(const std::string& id) const;
  // Seconds until a preparing `id` should be done, from its rate so far, in
  // [1, 60]; 1 when unknown.
  int retryAfterSeconds(const std::string& id) const;

 private:
  struct Entry {
    Status status;
    Clock::time_point started;
  };
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};

// "ready", "preparing", "failed".
const char* prepareStateName(PrepareStatusBoard::State state);

}  // namespace heatgeo::server
