// The one error type thrown by heatgeo's core: a stable machine-readable code
// beside a human message (after OSRM's InvalidQuery/InvalidValue/TooBig codes).
// The server maps codes to HTTP statuses in one place.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace heatgeo::core {

enum class ErrorCode {
  kInvalidInput,       // malformed file or request: a parse error (HTTP 400)
  kInvalidMesh,        // parses, but is not a usable mesh: empty, NaN, bad index (422)
  kOutOfRange,         // a source or target index outside the mesh (422)
  kTooLarge,           // a declared or actual size over a configured limit (413)
  kUnsupportedFormat,  // a format name or content we do not read (415)
  kSolverFailure,      // the factorization failed (not positive definite, out of memory)
  kIo,                 // a file could not be read or written
  kInternal,           // a broken invariant: a bug
};

// The stable spelling of a code, as it appears in API error bodies.
std::string_view errorCodeName(ErrorCode code);

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const noexcept { return code_; }

 private:
  ErrorCode code_;
};

}  // namespace heatgeo::core
