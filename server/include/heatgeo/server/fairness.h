// Fair sharing of the CPU between clients (issue 8).
//
// FairSlots: the query slots. Waiters queue per client and slots are handed
// out round-robin over the clients that wait, so a client with many queued
// requests delays another client by at most one turn, not by its whole queue.
//
// PreparePool: bulk work on dedicated threads at a lower CPU priority (nice),
// with the same per-client round-robin queue. The service has two: uploads
// and preparations (seconds of CPU on large meshes) at nice +10, and batched
// queries at +5. Single queries, the interactive work, never wait behind
// bulk work for a slot, and when they compete for cores the kernel gives the
// interactive threads most of the CPU.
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

// The client on whose behalf this thread works ("" in the auth-off mode):
// set by the service for the duration of a request, read by the pools to
// queue work per client without threading a name through every layer.
const std::string& currentClient();
class ClientScope {
 public:
  explicit ClientScope(std::string name);
  ~ClientScope();
  ClientScope(const ClientScope&) = delete;
  ClientScope& operator=(const ClientScope&) = delete;

 private:
  std::string previous_;
};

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

class FairSlots {
 public:
  using Clock = std::chrono::steady_clock;
  FairSlots(std::size_t slots, std::size_t max_waiting);
  // False when `max_waiting` requests already wait, or at the deadline.
  bool acquire(const std::string& key, Clock::time_point deadline);
  void release();
  std::size_t inUse() const;
  std::size_t waiting() const;

  class Guard {
   public:
    explicit Guard(FairSlots& s) : s_(&s) {}
    Guard(const Guard&) = delete;
    Guard& operator=(const Guard&) = delete;
    ~Guard() { s_->release(); }

   private:
    FairSlots* s_;
  };

 private:
  struct Waiter {
    std::condition_variable cv;
    bool granted = false;
  };
  const std::size_t slots_;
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
  // ApiError 503 when the queue is full or `deadline` passes before the work
  // starts (it is then dropped); once started it runs to the end. Rethrows
  // the work's exception.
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
