// Errors as the API reports them: an HTTP status, a stable snake_case code and
// a message, sent as {"error": {"code": ..., "message": ...}}. Core error codes
// keep the core's spelling (core::errorCodeName); the server adds its own.
// toApiError() is the one place mapping exceptions to statuses: core::Error
// codes (httpStatus) and the lower layers' DomainError faults (faultStatus).
// ApiError itself is thrown only by the HTTP-facing code (routing, request
// parsing, authentication), which speaks in statuses anyway.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "heatgeo/error.h"
#include "heatgeo/server/domain_error.h"

namespace heatgeo::server {

// Server-side codes, beside the core's (invalid_input, invalid_mesh,
// out_of_range, too_large, unsupported_format, solver_failure, io_error, internal).
namespace codes {
inline constexpr std::string_view kNotFound = "not_found";
inline constexpr std::string_view kMethodNotAllowed = "method_not_allowed";
inline constexpr std::string_view kUnsupportedEncoding = "unsupported_encoding";
inline constexpr std::string_view kOverloaded = "overloaded";
inline constexpr std::string_view kUnavailable = "unavailable";
// Keys, roles, quotas, rates.
inline constexpr std::string_view kUnauthorized = "unauthorized";
inline constexpr std::string_view kForbidden = "forbidden";
inline constexpr std::string_view kQuotaExceeded = "quota_exceeded";
inline constexpr std::string_view kRateLimited = "rate_limited";
inline constexpr std::string_view kConcurrencyLimit = "concurrency_limit";
inline constexpr std::string_view kInsufficientStorage = "insufficient_storage";
inline constexpr std::string_view kStoredMeshCorrupt = "stored_mesh_corrupt";
inline constexpr std::string_view kMeshPreparing = "mesh_preparing";
inline constexpr std::string_view kExactTimeout = "exact_timeout";
inline constexpr std::string_view kDeadlineExceeded = "deadline_exceeded";
}  // namespace codes

class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string_view code, const std::string& message)
      : std::runtime_error(message), status_(status), code_(code) {}
  int status() const noexcept { return status_; }
  const std::string& code() const noexcept { return code_; }
  // Seconds for Retry-After on 503, 0 for none.
  int retryAfter() const noexcept { return retry_after_; }
  ApiError& withRetryAfter(int seconds) {
    retry_after_ = seconds;
    return *this;
  }
  // Further response headers (e.g. WWW-Authenticate on 401).
  const std::vector<std::pair<std::string, std::string>>& headers() const noexcept {
    return headers_;
  }
  ApiError& withHeader(std::string name, std::string value) {
    headers_.emplace_back(std::move(name), std::move(value));
    return *this;
  }

 private:
  int status_;
  std::string code_;
  int retry_after_ = 0;
  std::vector<std::pair<std::string, std::string>> headers_;
};

// The HTTP status of a core error code.
int httpStatus(core::ErrorCode code);

// What a DomainError's fault becomes. `public_message` replaces the
// exception's text for 5xx faults whose text may name files; empty: the
// exception's text is safe to send.
struct FaultStatus {
  int status;
  std::string_view code;
  int retry_after_s;  // Retry-After; 0: none (kRateLimited, kMeshPreparing: from the error)
  std::string_view public_message;
};
FaultStatus faultStatus(Fault fault);

ApiError badRequest(const std::string& message);  // 400 invalid_input
ApiError notFound(const std::string& message);    // 404 not_found (routing)

// Maps any exception to what the client sees. For 5xx the message is a
// generic text: the caller logs `internal_detail` (the real what()) once with
// the request ID and never sends it.
struct MappedError {
  ApiError error;
  std::string internal_detail;  // empty for 4xx
};
MappedError toApiError(std::exception_ptr ep);

// {"error": {"code": ..., "message": ...}}
std::string errorBody(std::string_view code, std::string_view message);

}  // namespace heatgeo::server
