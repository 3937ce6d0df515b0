// Failures of the layers under the handlers (registry, solver cache, storage,
// pools, thread budget, namespaces, quotas), stated in the domain's terms.
// They know nothing of HTTP: api_error.cpp's toApiError() is the one place
// that turns a Fault (or a core::Error code) into a status and a stable code.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace heatgeo::server {

enum class Fault {
  kNotFound,           // no such mesh (or not the caller's)
  kBusy,               // no thread, slot or preparation became free in time: retry
  kShuttingDown,       // the service is stopping
  kTooLarge,           // the prepared solver exceeds the whole cache budget
  kQuotaExceeded,      // a client's stored meshes, bytes or vertices limit
  kConcurrencyLimit,   // a client's uploads or queries in progress
  kRateLimited,        // a client's requests per second
  kStoredMeshCorrupt,  // a stored mesh fails its checksum
  kOutOfSpace,         // the data directory's file system is full (ENOSPC, EDQUOT)
  kMeshPreparing,      // the mesh's preparation did not finish by the deadline: retry
  kExactTimeout,       // an exact query ran past --exact-timeout-ms
  kDeadlineExceeded,   // a request's own work (tracing paths) ran past --request-timeout
};

class DomainError : public std::runtime_error {
 public:
  DomainError(Fault fault, const std::string& message, double retry_after_s = 0)
      : std::runtime_error(message), fault_(fault), retry_after_s_(retry_after_s) {}
  Fault fault() const noexcept { return fault_; }
  // When the condition is expected to clear (kRateLimited, kMeshPreparing), in
  // seconds; 0: unknown.
  double retryAfterSeconds() const noexcept { return retry_after_s_; }

 private:
  Fault fault_;
  double retry_after_s_;
};

// The Fault's name for logs and tests ("not_found", ...).
std::string_view faultName(Fault fault);

}  // namespace heatgeo::server
