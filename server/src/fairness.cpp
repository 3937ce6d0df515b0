#include "heatgeo/server/fairness.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

#include "heatgeo/server/api_error.h"

namespace heatgeo::server {

namespace {
thread_local std::string t_client;
thread_local bool t_on_pool_thread = false;
}  // namespace

const std::string& currentClient() {
  return t_client;
}

ClientScope::ClientScope(std::string name) : previous_(std::move(t_client)) {
  t_client = std::move(name);
}
ClientScope::~ClientScope() {
  t_client = std::move(previous_);
}

FairSlots::FairSlots(std::size_t slots, std::size_t max_waiting)
    : slots_(std::max<std::size_t>(1, slots)), max_waiting_(max_waiting) {}

bool FairSlots::acquire(const std::string& key, Clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  if (used_ < slots_ && queue_.empty()) {
    ++used_;
    return true;
  }
  if (queue_.size() >= max_waiting_) return false;
  Waiter w;
  queue_.push(key, &w);
  if (!w.cv.wait_until(lock, deadline, [&] { return w.granted; })) {
    queue_.remove(key, &w);
    return false;
  }
  return true;
}

void FairSlots::release() {
  std::lock_guard lock(mutex_);
  if (!queue_.empty()) {
    // The slot passes straight to the next client in turn: used_ stays.
    Waiter* w = queue_.pop();
    w->granted = true;
    w->cv.notify_one();
    return;
  }
  --used_;
}

std::size_t FairSlots::inUse() const {
  std::lock_guard lock(mutex_);
  return used_;
}

std::size_t FairSlots::waiting() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

PreparePool::PreparePool(std::size_t threads, std::size_t max_queued, int nice,
                         std::string full_message)
    : max_queued_(max_queued), full_message_(std::move(full_message)) {
  threads = std::max<std::size_t>(1, threads);
  workers_.reserve(threads);
  for (std::size_t i = 0; i < threads; ++i) workers_.emplace_back([this, nice] { loop(nice); });
}

PreparePool::~PreparePool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void PreparePool::loop(int nice) {
  if (nice != 0) {
    // Linux: the nice value is per thread, and threads this one starts (the
    // core's parallel factorizations) inherit it. Failure only costs fairness.
    const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
    errno = 0;
    const int current = ::getpriority(PRIO_PROCESS, tid);
    if (errno == 0) ::setpriority(PRIO_PROCESS, tid, std::min(19, current + nice));
  }
  t_on_pool_thread = true;
  std::unique_lock lock(mutex_);
  while (true) {
    work_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, and nothing left
    Job* job = queue_.pop();
    job->started = true;
    job->cv.notify_all();
    ++running_;
    lock.unlock();
    std::exception_ptr error;
    try {
      (*job->work)();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    --running_;
    job->error = error;
    job->done = true;
    job->cv.notify_all();
  }
}

void PreparePool::run(const std::string& key, const std::function<void()>& work,
                      Clock::time_point deadline) {
  // Work started from pool work (an upload job preparing its mesh) is part of
  // that job: queueing it again could wait for the thread it runs on.
  if (t_on_pool_thread) return work();
  Job job;
  job.work = &work;
  std::unique_lock lock(mutex_);
  if (stopping_) throw ApiError(503, codes::kUnavailable, "shutting down").withRetryAfter(1);
  // Idle workers take queued jobs at once: those do not count as waiting.
  const std::size_t idle = workers_.size() - std::min(workers_.size(), running_ + queue_.size());
  if (idle == 0 && queue_.size() >= max_queued_) throw overloaded(full_message_);
  queue_.push(key, &job);
  work_cv_.notify_one();
  if (!job.cv.wait_until(lock, deadline, [&] { return job.started; })) {
    queue_.remove(key, &job);
    throw overloaded("no preparation thread became free within the request timeout");
  }
  job.cv.wait(lock, [&] { return job.done; });
  if (job.error) std::rethrow_exception(job.error);
}

std::size_t PreparePool::queued() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

std::size_t PreparePool::running() const {
  std::lock_guard lock(mutex_);
  return running_;
}

}  // namespace heatgeo::server
