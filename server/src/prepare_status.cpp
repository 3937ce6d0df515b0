#include "heatgeo/server/prepare_status.h"

#include <algorithm>
#include <cmath>
#include <new>

#include "heatgeo/error.h"
#include "heatgeo/server/domain_error.h"

namespace heatgeo::server {

namespace {
// Whether a preparation that failed with `failure` may succeed when tried
// again unchanged.
bool isTransient(const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const DomainError& e) {
    // Of the lower layers' faults only a solver too large for the cache is
    // the mesh's own; the rest (a full pool, stopping, a full disk, a
    // damaged stored copy an operator may restore) is worth another try.
    return e.fault() != Fault::kTooLarge;
  } catch (const core::Error& e) {
    return e.code() == core::ErrorCode::kIo || e.code() == core::ErrorCode::kInternal;
  } catch (const std::bad_alloc&) {
    return true;
  } catch (...) {
    return true;
  }
}
}  // namespace

const char* prepareStateName(PrepareStatusBoard::State state) {
  switch (state) {
    case PrepareStatusBoard::State::kReady:
      return "ready";
    case PrepareStatusBoard::State::kPreparing:
      return "preparing";
    case PrepareStatusBoard::State::kFailed:
      return "failed";
  }
  return "ready";
}

void PrepareStatusBoard::update(const std::string& id, const std::string& phase, double progress) {
  std::lock_guard lock(mutex_);
  Entry& e = entries_[id];
  if (e.status.state != State::kPreparing) {
    e = Entry{Status{State::kPreparing, phase, 0.0, nullptr, false}, Clock::now()};
  }
  e.status.phase = phase;
  e.status.progress = std::clamp(std::max(e.status.progress, progress), 0.0, 1.0);
}

void PrepareStatusBoard::clear(const std::string& id) {
  std::lock_guard lock(mutex_);
  entries_.erase(id);
}

void PrepareStatusBoard::fail(const std::string& id, std::exception_ptr failure) {
  const bool transient = isTransient(failure);
  std::lock_guard lock(mutex_);
  Entry& e = entries_[id];
  e.status = Status{State::kFailed, {}, 0.0, std::move(failure), transient};
}

PrepareStatusBoard::Status PrepareStatusBoard::get(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = entries_.find(id);
  return it == entries_.end() ? Status{} : it->second.status;
}

std::exception_ptr PrepareStatusBoard::stickyFailure(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = entries_.find(id);
  if (it == entries_.end() || it->second.status.state != State::kFailed ||
      it->second.status.transient) {
    return nullptr;
  }
  return it->second.status.failure;
}

int PrepareStatusBoard::retryAfterSeconds(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = entries_.find(id);
  if (it == entries_.end() || it->second.status.state != State::kPreparing) return 1;
  const double p = it->second.status.progress;
  const double elapsed = std::chrono::duration<double>(Clock::now() - it->second.started).count();
  if (!(p > 0.01)) return 1;
  const double left = elapsed * (1 - p) / p;
  return static_cast<int>(std::clamp(std::ceil(left), 1.0, 60.0));
}

}  // namespace heatgeo::server
