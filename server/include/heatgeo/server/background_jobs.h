// Work that outlives the request that started it (asynchronous uploads'
// preparations): each job on a thread of its own, which mostly waits for
// the prepare pool, so the pool's fairness and queue bound still apply.
// The destructor waits for every job, so the owner must be destroyed before
// what the jobs use (ServiceContext declares it last).
#pragma once

#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <thread>

namespace heatgeo::server {

class BackgroundJobs {
 public:
  BackgroundJobs() = default;
  ~BackgroundJobs();
  BackgroundJobs(const BackgroundJobs&) = delete;
  BackgroundJobs& operator=(const BackgroundJobs&) = delete;

  // Runs `job` on a new thread; it must not throw (what it throws is
  // dropped). Joins the threads of jobs that have finished.
  void start(std::function<void()> job);
  std::size_t running() const;

 private:
  struct Slot {
    std::thread thread;
    bool done = false;
  };
  void reapLocked();

  mutable std::mutex mutex_;
  std::list<Slot> slots_;
};

}  // namespace heatgeo::server
