#include "heatgeo/server/api_error.h"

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

ApiError badRequest(const std::string& message) {
  return ApiError(400, core::errorCodeName(core::ErrorCode::kInvalidInput), message);
}
ApiError notFound(const std::string& message) {
  return ApiError(404, codes::kNotFound, message);
}
ApiError tooLargeForCache(std::size_t bytes, std::uint64_t budget) {
  return ApiError(413, core::errorCodeName(core::ErrorCode::kTooLarge),
                  "the prepared mesh needs " + std::to_string(bytes) +
                      " bytes, more than the whole cache budget of " + std::to_string(budget) +
                      " bytes (--cache-mb)");
}

ApiError overloaded(const std::string& message) {
  return ApiError(503, codes::kOverloaded, message).withRetryAfter(1);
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
  } catch (const core::Error& e) {
    const int status = httpStatus(e.code());
    const auto code = core::errorCodeName(e.code());
    if (status >= 500) return {ApiError(status, code, genericMessage(status)), e.what()};
    return {ApiError(status, code, e.what()), {}};
  } catch (const std::bad_alloc&) {
    return {overloaded("out of memory for this request, retry later"), "std::bad_alloc"};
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
