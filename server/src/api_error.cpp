#include "heatgeo/server/api_error.h"

#include <algorithm>
#include <cmath>
#include <new>
#include <nlohmann/json.hpp>

namespace heatgeo::server {

int httpStatus(core::ErrorCode code) {
  using core::ErrorCode;
  switch (code) {
    case ErrorCode::kInvalidInput:
      return 400;
    case ErrorCode::kInvalidMesh:
    case ErrorCode::kOutOfRange:
      return 422;
    case ErrorCode::kTooLarge:
      return 413;
    case ErrorCode::kUnsupportedFormat:
      return 415;
    case ErrorCode::kSolverFailure:
      // A mesh that parses and validates but whose systems cannot be factored
      // is a property of the input, not a server fault: the client can act on it.
      return 422;
    case ErrorCode::kIo:
    case ErrorCode::kInternal:
      return 500;
  }
  return 500;
}

std::string_view faultName(Fault fault) {
  return faultStatus(fault).code;
}

FaultStatus faultStatus(Fault fault) {
  switch (fault) {
    case Fault::kNotFound:
      return {404, codes::kNotFound, 0, {}};
    case Fault::kBusy:
      return {503, codes::kOverloaded, 1, {}};
    case Fault::kShuttingDown:
      return {503, codes::kUnavailable, 1, {}};
    case Fault::kTooLarge:
      return {413, core::errorCodeName(core::ErrorCode::kTooLarge), 0, {}};
    case Fault::kQuotaExceeded:
      return {413, codes::kQuotaExceeded, 0, {}};
    case Fault::kConcurrencyLimit:
      return {429, codes::kConcurrencyLimit, 1, {}};
    case Fault::kRateLimited:
      return {429, codes::kRateLimited, 1, {}};
    case Fault::kStoredMeshCorrupt:
      // The server's copy is damaged, not the request: a server error, but one
      // the client can act on (delete the mesh and upload it again).
      return {500, codes::kStoredMeshCorrupt, 0,
              "the stored copy of this mesh fails its checksum; delete it and upload it again"};
    case Fault::kExactTimeout:
      // Retrying the same query cannot help: no Retry-After.
      return {504, codes::kExactTimeout, 0,
              "the exact computation ran past this server's time limit (--exact-timeout-ms); "
              "use method heat, or a smaller mesh"};
    case Fault::kDeadlineExceeded:
      // The same request would take as long again: no Retry-After.
      return {504, codes::kDeadlineExceeded, 0,
              "the request ran past this server's time limit (--request-timeout); "
              "ask for fewer targets at a time"};
    case Fault::kOutOfSpace:
      return {507, codes::kInsufficientStorage, 0,
              "the server's storage is full; nothing was stored, retry later"};
    case Fault::kMeshPreparing:
      return {503, codes::kMeshPreparing, 1, {}};
  }
  return {500, core::errorCodeName(core::ErrorCode::kInternal), 0, {}};
}

ApiError badRequest(const std::string& message) {
  return ApiError(400, core::errorCodeName(core::ErrorCode::kInvalidInput), message);
}
ApiError notFound(const std::string& message) {
  return ApiError(404, codes::kNotFound, message);
}
namespace {
const char* genericMessage(int status) {
  return status == 503 ? "the service is unavailable, retry later"
                       : "internal error; see the server log for this request ID";
}
}  // namespace

MappedError toApiError(std::exception_ptr ep) {
  try {
    std::rethrow_exception(ep);
  } catch (const ApiError& e) {
    if (e.status() >= 500 && e.code() != codes::kOverloaded && e.code() != codes::kUnavailable) {
      ApiError generic(e.status(), e.code(), genericMessage(e.status()));
      return {generic, e.what()};
    }
    return {e, {}};
  } catch (const DomainError& e) {
    const FaultStatus fs = faultStatus(e.fault());
    int retry = fs.retry_after_s;
    if (e.retryAfterSeconds() > 0)
      retry = std::max(1, static_cast<int>(std::ceil(e.retryAfterSeconds())));
    if (!fs.public_message.empty()) {
      return {ApiError(fs.status, fs.code, std::string(fs.public_message)).withRetryAfter(retry),
              e.what()};
    }
    return {ApiError(fs.status, fs.code, e.what()).withRetryAfter(retry), {}};
  } catch (const core::Error& e) {
    const int status = httpStatus(e.code());
    const auto code = core::errorCodeName(e.code());
    if (status >= 500) return {ApiError(status, code, genericMessage(status)), e.what()};
    return {ApiError(status, code, e.what()), {}};
  } catch (const std::bad_alloc&) {
    return {ApiError(503, codes::kOverloaded, "out of memory for this request, retry later")
                .withRetryAfter(1),
            "std::bad_alloc"};
  } catch (const std::exception& e) {
    return {ApiError(500, core::errorCodeName(core::ErrorCode::kInternal), genericMessage(500)),
            e.what()};
  } catch (...) {
    return {ApiError(500, core::errorCodeName(core::ErrorCode::kInternal), genericMessage(500)),
            "unknown exception"};
  }
}

std::string errorBody(std::string_view code, std::string_view message) {
  nlohmann::json j;
  j["error"]["code"] = code;
  // Invalid UTF-8 from a client (e.g. echoed in a parse error) must not throw.
  j["error"]["message"] = message;
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace heatgeo::server
