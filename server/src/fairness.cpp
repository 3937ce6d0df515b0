#include "heatgeo/server/fairness.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>

#include "heatgeo/server/domain_error.h"

namespace heatgeo::server {

ThreadBudget::ThreadBudget(std::size_t units, std::size_t max_waiting)
    : units_(std::max<std::size_t>(1, units)), max_waiting_(max_waiting) {}

std::size_t ThreadBudget::acquire(const std::string& client, std::size_t max_units,
                                  Clock::time_point deadline) {
  const std::size_t want = std::clamp<std::size_t>(max_units, 1, units_);
  std::unique_lock lock(mutex_);
  if (used_ < units_ && queue_.empty()) {
    const std::size_t take = std::min(want, units_ - used_);
    used_ += take;
    return take;
  }
  if (queue_.size() >= max_waiting_) return 0;
  Waiter w;
  w.want = want;
  queue_.push(client, &w);
  if (!w.cv.wait_until(lock, deadline, [&] { return w.granted != 0; })) {
    queue_.remove(client, &w);
    return 0;
  }
  return w.granted;
}

void ThreadBudget::release(std::size_t units) {
  std::lock_guard lock(mutex_);
  used_ -= std::min(units, used_);
  grantLocked();
}

void ThreadBudget::grantLocked() {
  // Free units pass straight to the waiters in turn, so a newcomer never
  // overtakes a queued client.
  while (used_ < units_ && !queue_.empty()) {
    Waiter* w = queue_.pop();
    w->granted = std::min(w->want, units_ - used_);
    used_ += w->granted;
    w->cv.notify_one();
  }
}

std::size_t ThreadBudget::inUse() const {
  std::lock_guard lock(mutex_);
  return used_;
}

std::size_t ThreadBudget::waiting() const {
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
  const auto self = std::this_thread::get_id();
  for (const auto& t : workers_) {
    if (t.get_id() == self) throw std::logic_error("PreparePool::run called from its own work");
  }
  Job job;
  job.work = &work;
  std::unique_lock lock(mutex_);
  if (stopping_) throw DomainError(Fault::kShuttingDown, "shutting down");
  // Idle workers take queued jobs at once: those do not count as waiting.
  const std::size_t idle = workers_.size() - std::min(workers_.size(), running_ + queue_.size());
  if (idle == 0 && queue_.size() >= max_queued_) throw DomainError(Fault::kBusy, full_message_);
  queue_.push(key, &job);
  work_cv_.notify_one();
  if (!job.cv.wait_until(lock, deadline, [&] { return job.started; })) {
    queue_.remove(key, &job);
    throw DomainError(Fault::kBusy, "no worker thread became free within the request timeout");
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
