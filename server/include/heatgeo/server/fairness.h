// Fair sharing of the CPU between clients. The client ("" in the auth-off
// mode) is always passed in by the caller: nothing here knows who a thread
// works for.
//
// ThreadBudget: the queries' thread units (--solve-threads). A query takes
// between one and --query-threads units and runs that many threads, so the
// threads of all running queries never exceed the budget. Waiters queue per
// client and are served round-robin over the clients that wait, so a client
// with many queued requests delays another client by at most one turn, not
// by its whole queue.
//
// PreparePool: bulk work on dedicated threads at a lower CPU priority (nice),
// with the same per-client round-robin queue. The service has two: uploads
// and preparations (seconds of CPU on large meshes) at nice +10, and batched
// queries at +5 (which then take their units from the ThreadBudget like any
// query). Single queries, the interactive work, never queue behind bulk work
// for a worker, and when they compete for cores the kernel gives the
// interactive threads most of the CPU. Work never queues more work on its
// own pool (run() refuses it), so a pool cannot wait for itself.
#pragma once

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace heatgeo::server {

// Round-robin over per-key FIFO queues.
template <class T>
class FairQueue {
 public:
  void push(const std::string& key, T item) {
    auto& q = queues_[key];
    if (q.empty()) order_.push_back(key);
    q.push_back(std::move(item));
    ++size_;
  }
  // Precondition: !empty().
  T pop() {
    const std::string key = order_.front();
    order_.pop_front();
    auto it = queues_.find(key);
    T item = std::move(it->second.front());
    it->second.pop_front();
    if (it->second.empty()) {
      queues_.erase(it);
    } else {
      order_.push_back(key);
    }
    --size_;
    return item;
  }
  // Removes the first element equal to `item` from `key`'s queue.
  bool remove(const std::string& key, const T& item) {
    auto it = queues_.find(key);
    if (it == queues_.end()) return false;
    auto& q = it->second;
    for (auto i = q.begin(); i != q.end(); ++i) {
      if (*i == item) {
        q.erase(i);
        --size_;
        if (q.empty()) {
          queues_.erase(it);
          order_.erase(std::find(order_.begin(), order_.end(), key));
        }
        return true;
      }
    }
    return false;
  }
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }

 private:
  std::map<std::string, std::deque<T>> queues_;
  std::deque<std::string> order_;
  std::size_t size_ = 0;
};

class ThreadBudget {
 public:
  using Clock = std::chrono::steady_clock;
  // `units` thread units (at least one); at most `max_waiting` callers wait.
  ThreadBudget(std::size_t units, std::size_t max_waiting);

  // Waits, in `client`'s turn, until a unit is free, then takes as many free
  // units as there are, up to `max_units` (at least 1). Returns how many it
  // took; 0 when `max_waiting` callers already wait or at the deadline.
  std::size_t acquire(const std::string& client, std::size_t max_units, Clock::time_point deadline);
  void release(std::size_t units);

  std::size_t units() const { return units_; }
  std::size_t inUse() const;
  std::size_t waiting() const;

  // Holds units taken by acquire() and gives them back.
  class Lease {
   public:
    Lease(ThreadBudget& budget, std::size_t units) : budget_(&budget), units_(units) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() { budget_->release(units_); }
    std::size_t units() const { return units_; }

   private:
    ThreadBudget* budget_;
    std::size_t units_;
  };

 private:
  struct Waiter {
    std::size_t want = 1;
    std::size_t granted = 0;
    std::condition_variable cv;
  };
  void grantLocked();

  const std::size_t units_;
  const std::size_t max_waiting_;
  mutable std::mutex mutex_;
  std::size_t used_ = 0;
  FairQueue<Waiter*> queue_;
};

class PreparePool {
 public:
  using Clock = std::chrono::steady_clock;
  // `threads` workers at `nice` (added to the process's; 0 keeps it). More
  // than `max_queued` jobs waiting for a busy pool is 503 with `full_message`.
  PreparePool(std::size_t threads, std::size_t max_queued, int nice,
              std::string full_message = "too many preparations waiting (--max-prepare-queue)");
  ~PreparePool();
  PreparePool(const PreparePool&) = delete;
  PreparePool& operator=(const PreparePool&) = delete;

  // Runs `work` on a pool thread in `key`'s turn and waits for it. Throws
  // DomainError kBusy when the queue is full or `deadline` passes before the
  // work starts (it is then dropped), kShuttingDown when stopping; once
  // started it runs to the end. Rethrows the work's exception. Must not be
  // called from the pool's own work (std::logic_error): the work would wait
  // for the thread it runs on.
  void run(const std::string& key, const std::function<void()>& work, Clock::time_point deadline);

  std::size_t queued() const;
  std::size_t running() const;
  std::size_t threads() const { return workers_.size(); }

 private:
  struct Job {
    const std::function<void()>* work = nullptr;
    std::condition_variable cv;
    bool started = false;
    bool done = false;
    std::exception_ptr error;
  };
  void loop(int nice);

  const std::size_t max_queued_;
  const std::string full_message_;
  mutable std::mutex mutex_;
  std::condition_variable work_cv_;
  FairQueue<Job*> queue_;
  std::size_t running_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace heatgeo::server
